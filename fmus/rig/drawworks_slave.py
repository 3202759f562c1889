"""FMU slave of the drawworks' auto-driller: the hook-load H_0 that holds a weight-on-bit
set-point ("wob": H_0 = W_string - W_set) or drives the hook speed V_0 to a rate of
penetration ("rop": PI on V_set - V_0), within [H_min, H_max] (kernels.drawworks_steps).

Inputs V_0 (the pipe's hook speed, required in "rop" mode and declared required: it must
come from the pipe or the system file), W_set and V_set (set-points with start values);
outputs H_0 (the pipe's hook-load input) and saturated (1 if H_0 was clamped in the macro
step).  Sub-steps as the other components (:class:`Substeps`).
"""
from __future__ import annotations

import numpy as np

from ..common.fmi import DefaultExperiment, SteppedSlave, Var, build_params, parameter_vars
from .adapter import KernelComponent
from .kernels import drawworks_steps
from .params import _H_0, DrawworksParams

_W_SET = DrawworksParams().W_string - _H_0   # the static weight on bit of Sec. 5.4


class DrawworksComponent(KernelComponent):
    """Stepper adapter: the PI's integral and the constants."""

    inputs = ("V_0", "W_set", "V_set")
    outputs = ("H_0", "saturated")
    kernel = staticmethod(drawworks_steps)

    def __init__(self, params: dict):
        p = build_params(DrawworksParams, params)
        self.c = np.array([1.0 if p.mode == "rop" else 0.0, p.W_string, p.kp, p.ki, p.H_min,
                           p.H_max, p.H_init])
        self.s = np.zeros(1)
        self.y = np.array([min(max(p.H_init, p.H_min), p.H_max), 0.0])
        self._start("rig (drawworks)", p.dt, {"mode": p.mode},
                    np.array([0.0, p.W_string - p.H_init, 0.0]))


class Drawworks(SteppedSlave):
    description = ("Drawworks auto-driller: hook-load for a weight-on-bit set-point or a PI "
                   "on the hook speed, with hook-load limits")
    # stopTime chosen: 1000 steps of the default dt (fmpy records every stepSize up to 1000
    # samples)
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0,
                                           step_size=DrawworksParams().dt)
    variables = (
        *parameter_vars(DrawworksParams),
        Var.input("V_0", 0.0, "m/s", "hook speed of the pipe", required=True),
        Var.input("W_set", _W_SET, "N", "weight-on-bit set-point (wob mode; default: the "
                  "static weight on bit of Sec. 5.4, W_string - 56.6 kN)"),
        Var.input("V_set", 5e-3, "m/s", "hook-speed set-point (rop mode; chosen: 18 m/h)"),
        Var.output("H_0", 0.0, "N", "hook-load, the pipe's H_0 (5.5a)"),
        Var.output("saturated", 0, "-", "1 if H_0 was clamped to [H_min, H_max] in the last "
                   "macro step"),
    )

    def make_stepper(self, params):
        return DrawworksComponent(params)
