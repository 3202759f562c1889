"""Toy component: an affine gain with a parameter of each FMI type (for the SSP tests).

y = s n g u + b with s = -1 if ``negate`` else 1, n = ``repeat``, g = ``gain``, b =
``offset``; ``n_label`` = len(``label``).  The step size is not used, so two gains in a
loop are the same Jacobi iteration in any master.
"""
import numpy as np

from drillcosim.fmus.common.fmi import SteppedSlave, Var
from drillcosim.fmus.common.state import StateFields


class GainStepper:
    inputs, outputs = ("u",), ("y", "n_label")

    def __init__(self, gain, repeat, negate, offset, label):
        self.factor, self.offset = (-1.0 if negate else 1.0) * repeat * gain, offset
        self.y = np.array([offset, float(len(label))])
        self.state_fields = StateFields()   # nothing besides y

    def step(self, t, dt, u):
        self.y[0] = self.factor * u[0] + self.offset
        return True, ""


class ToyGain(SteppedSlave):
    description = "Affine gain with Real, Integer, Boolean and String parameters (toy)"
    variables = (
        Var.parameter("gain", 1.0, "", "gain g"),
        Var.parameter("repeat", 1, "", "integer factor n"),
        Var.parameter("negate", False, "", "sign: -1 if true"),
        Var.parameter("offset", 0.0, "", "offset b"),
        Var.parameter("label", "", "", "any text; its length is the output n_label"),
        Var.input("u", 0.0, "", "input u"),
        Var.output("y", 0.0, "", "s n g u + b"),
        Var.output("n_label", 0, "", "length of the label"),
    )

    def make_stepper(self, params):
        return GainStepper(**params)
