"""Toy component: a linear spring whose free end moves with a velocity input.

de/dt = v (exact over a step with v held: e += dt v), F = -k e.
"""
import numpy as np

from drillcosim.fmus.common.fmi import SteppedSlave, Var
from drillcosim.fmus.common.state import StateFields


class SpringStepper:
    inputs, outputs = ("v",), ("F", "e")

    def __init__(self, k, e0):
        self.k, self.e = k, e0
        self.y = np.array([-k * e0, e0])
        self.state_fields = StateFields(attributes={"e": (self, "e")})

    def step(self, t, dt, u):
        self.e += dt * u[0]
        self.y[:] = -self.k * self.e, self.e
        return True, ""


class ToySpring(SteppedSlave):
    description = "Linear spring driven by its end velocity (toy for the FMI plumbing tests)"
    variables = (
        Var.parameter("k", 8.0, "N/m", "stiffness"),
        Var.parameter("e0", 0.1, "m", "initial elongation"),
        Var.input("v", 0.0, "m/s", "velocity of the free end"),
        Var.output("F", 0.0, "N", "spring force on the end, -k e"),
        Var.output("e", 0.0, "m", "elongation"),
    )

    def make_stepper(self, params):
        return SpringStepper(**params)
