"""Toy component: a damped mass driven by a force input (half of a mass-spring split).

m dv/dt = F - c v, dx/dt = v, stepped with n_sub symplectic-Euler sub-steps per
communication step, F held: v += d (F - c v) / m, then x += d v, d = dt / n_sub.
"""
import numpy as np
from numba import njit

from drillcosim.fmus.common.fmi import SteppedSlave, Var
from drillcosim.fmus.common.state import StateFields


@njit(cache=True)
def mass_substeps(state, F, m, c, dt, n_sub):
    """n_sub symplectic-Euler sub-steps of m v' = F - c v, x' = v; state = [x, v] in place."""
    d = dt / n_sub
    for _ in range(n_sub):
        state[1] += d * (F - c * state[1]) / m
        state[0] += d * state[1]


class MassStepper:
    inputs, outputs = ("F",), ("x", "v")

    def __init__(self, m, c, x0, v0, n_sub):
        self.m, self.c, self.n_sub = m, c, n_sub
        self.y = np.array([x0, v0])   # the state [x, v] is the output vector
        self.state_fields = StateFields()   # nothing besides y
        mass_substeps(self.y.copy(), 0.0, m, c, 0.0, 1)  # compile (or load the cache) now

    def step(self, t, dt, u):
        mass_substeps(self.y, u[0], self.m, self.c, dt, self.n_sub)
        return True, ""


class ToyMass(SteppedSlave):
    description = "Damped mass driven by a force (toy for the FMI plumbing tests)"
    variables = (
        Var.parameter("m", 2.0, "kg", "mass"),
        Var.parameter("c", 0.5, "N s/m", "viscous damping"),
        Var.parameter("x0", 0.1, "m", "initial position"),
        Var.parameter("v0", 0.0, "m/s", "initial velocity"),
        Var.parameter("n_sub", 1, "-", "sub-steps per communication step"),
        Var.input("F", 0.0, "N", "force on the mass"),
        Var.output("x", 0.0, "m", "position"),
        Var.output("v", 0.0, "m/s", "velocity"),
    )

    def make_stepper(self, params):
        return MassStepper(**params)
