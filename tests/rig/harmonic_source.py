"""Test source: y = offset + amplitude sin(omega t) r(t), switched on smoothly over t_ramp
(r = (1 - cos(pi t / t_ramp)) / 2, then 1), evaluated at the end of each macro step: drives
the pipe's bottom speed in the reflection tests."""
import math

import numpy as np

from drillcosim.fmus.common.fmi import SteppedSlave, Var
from drillcosim.fmus.common.state import StateFields


class SourceStepper:
    inputs, outputs = (), ("y",)

    def __init__(self, offset, amplitude, omega, t_ramp):
        self.offset, self.amplitude, self.omega, self.t_ramp = offset, amplitude, omega, t_ramp
        self.y = np.array([offset])
        self.state_fields = StateFields()   # y is the whole state

    def step(self, t, h, u):
        s = t + h
        ramp = 0.5 * (1.0 - math.cos(math.pi * min(s / self.t_ramp, 1.0)))
        self.y[0] = self.offset + self.amplitude * math.sin(self.omega * s) * ramp
        return True, ""


class HarmonicSource(SteppedSlave):
    description = "Smoothly switched-on harmonic signal (reflection tests)"
    variables = (
        Var.parameter("offset", 0.0, "", "mean value"),
        Var.parameter("amplitude", 1.0, "", "amplitude"),
        Var.parameter("omega", 1.0, "rad/s", "angular frequency"),
        Var.parameter("t_ramp", 1.0, "s", "switch-on time"),
        Var.output("y", 0.0, "", "signal"),
    )

    def make_stepper(self, params):
        return SourceStepper(**params)
