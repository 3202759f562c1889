"""FMU slave of the top drive: rotor inertia J_td driven by a motor torque from a speed
controller ("stiff", "softtorque", "ztorque"; kernels.topdrive_steps), loaded by the pipe's
surface torque.

Input T_0 (the pipe's surface torque, required: it must come from the pipe or the system
file) and Omega_set (the speed set-point; its start value makes it a constant, or another
FMU drives it); outputs Omega_0 (the rotor speed, the pipe's top-drive input), T_m (motor
torque of the last internal step) and saturated (1 if the motor torque hit T_max in the
macro step).  The initial state is a steady start: W = Omega_init, I = T0_init / ki (so
T_m = T0_init at rest; I = 0 if ki = 0), Tf = T0_init.  A macro step h is taken as the
other components take it (:class:`Substeps`: k steps of dt for h = k dt, else ceil(h / dt)
equal sub-steps).
"""
from __future__ import annotations

import numpy as np

from ..common.fmi import DefaultExperiment, SteppedSlave, Var, build_params, parameter_vars
from .adapter import KernelComponent
from .kernels import topdrive_steps
from .params import TopDriveParams


class TopDriveComponent(KernelComponent):
    """Stepper adapter: the controller's state (W, I, Tf) and its constants."""

    inputs = ("T_0", "Omega_set")
    outputs = ("Omega_0", "T_m", "saturated")
    kernel = staticmethod(topdrive_steps)

    def __init__(self, params: dict):
        p = build_params(TopDriveParams, params)
        kp, ki = p.gains()
        self.c = np.array([p.J_td, kp, ki, p.T_max, p.Z, p.tau_f,
                           1.0 if p.controller == "ztorque" else 0.0])
        I_0 = p.T0_init / ki if ki > 0.0 else 0.0
        self.s = np.array([p.Omega_init, I_0, p.T0_init])
        self.y = np.array([p.Omega_init, ki * I_0, 0.0])
        self._start("rig (top drive)", p.dt, {"controller": p.controller},
                    np.array([p.T0_init, p.Omega_init]))


class TopDrive(SteppedSlave):
    description = ("Top drive: rotor inertia with a PI speed controller (stiff, SoftTorque or "
                   "Z-Torque) and a motor torque limit, loaded by the pipe's surface torque")
    # stopTime chosen: 1000 steps of the default dt (fmpy records every stepSize up to 1000
    # samples), three periods 2 pi / omega_s of the default string's stick-slip mode
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0,
                                           step_size=TopDriveParams().dt)
    variables = (
        *parameter_vars(TopDriveParams),
        Var.input("T_0", 0.0, "N m", "surface torque of the pipe, the load on the rotor",
                  required=True),
        Var.input("Omega_set", TopDriveParams().Omega_init, "rad/s",
                  "speed set-point (Sec. 5.4: 60 rpm)"),
        Var.output("Omega_0", 0.0, "rad/s", "top-drive speed, the pipe's Omega_0 (5.5b)"),
        Var.output("T_m", 0.0, "N m", "motor torque of the last internal step"),
        Var.output("saturated", 0, "-", "1 if |T_m| reached T_max in the last macro step"),
    )

    def make_stepper(self, params):
        return TopDriveComponent(params)
