"""Toy component that fails once a step starts at t >= t_fail.

mode "discard": the stepper reports the failure (fmi2Discard); mode "error": it
raises (pythonfmu 0.7 turns every Python exception into fmi2Fatal).  Output y is
the end time of the last completed step; input u is echoed as u_last.
"""
import numpy as np

from drillcosim.fmus.common.fmi import SteppedSlave, Var
from drillcosim.fmus.common.state import StateFields


class FailStepper:
    inputs, outputs = ("u",), ("y", "u_last")

    def __init__(self, t_fail, mode):
        if mode not in ("discard", "error"):
            raise ValueError(f"mode = {mode!r} is not allowed; choose one of ['discard', 'error']")
        self.t_fail, self.mode = t_fail, mode
        self.y = np.zeros(2)
        self.state_fields = StateFields()   # nothing besides y

    def step(self, t, dt, u):
        if t >= self.t_fail:
            if self.mode == "error":
                raise RuntimeError(f"toy breakdown (t_fail = {self.t_fail!r} s), 100% broken")
            return False, f"toy limit reached (t_fail = {self.t_fail!r} s)"
        self.y[:] = t + dt, u[0]
        return True, ""


class ToyFail(SteppedSlave):
    description = "Fails at t >= t_fail (toy for the FMI plumbing tests)"
    variables = (
        Var.parameter("t_fail", 1.0, "s", "first step start time that fails"),
        Var.parameter("mode", "discard", "", "failure kind: discard or error"),
        Var.input("u", 0.0, "", "any input"),
        Var.output("y", 0.0, "s", "end time of the last completed step"),
        Var.output("u_last", 0.0, "", "input u of the last completed step"),
    )

    def make_stepper(self, params):
        return FailStepper(**params)
