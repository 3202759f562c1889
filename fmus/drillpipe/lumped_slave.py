"""FMU slave of the lumped drill pipe of chapters 2 and 4 (eqs. 2.3, 2.5, 4.28-4.29).

The torsional spring C_p between the top drive and the pipe-BHA interface, the submerged
weight W_s and the hook-load H_0 on the lumped mass, axial damping D; the pipe's mass and
inertia belong to the BHA (see :mod:`drillcosim.fmus.drillpipe.lumped`).  Same signals as the
distributed pipe: inputs V_L, Omega_L, H_0, Omega_0; outputs W_L, T_L, T_0, V_0.

A doStep over [t, t + h] carries the twist to the step's midpoint with the inputs at t
and outputs W_L, T_L there: the forces the BHA holds over the same macro step (Moreau's
midpoint rule, B.36-B.37).  So the pipe goes first in the Gauss-Seidel order.  The step
is exact for the inputs held, so there is no internal step and any macro step is taken.
Initial state: the twist theta_init; the initial outputs use V_init and H_init.
"""
from __future__ import annotations

import numpy as np

from ..common.fmi import DefaultExperiment, SteppedSlave, Var, build_params, parameter_vars
from ..common.state import StateFields
from ..common.substeps import warm_up
from ..common.weights import UPPER, Weights
from .lumped import (lumped_pipe_forces, lumped_pipe_surface,
                                   lumped_pipe_twist_step, midpoint_interval)
from .lumped_params import LumpedPipeParams


class LumpedPipeComponent:
    """Stepper adapter: the twist at the last midpoint and the forces there."""

    inputs = ("V_L", "Omega_L", "H_0", "Omega_0")
    outputs = ("W_L", "T_L", "T_0", "V_0", "theta")

    def __init__(self, params: dict):
        self.p = build_params(LumpedPipeParams, params)
        self.theta = float(params["theta_init"])
        self.h_prev = 0.0
        self.y = np.empty(len(self.outputs))
        # a saved state's entries besides y: the twist and the previous macro step
        self.state_fields = StateFields(attributes={"theta": (self, "theta"),
                                                    "h_prev": (self, "h_prev")})
        self._forces(params["H_init"], params["V_init"])
        warm_up(self, 1e-3, np.array([params["V_init"], 0.0, params["H_init"], 0.0]))

    def _forces(self, H_0, V_L):
        p = self.p
        W_L, T_L = lumped_pipe_forces(p.C_p, p.D, p.W_s, H_0, self.theta, V_L)
        self.y[:] = (W_L, T_L, *lumped_pipe_surface(T_L, V_L), self.theta)

    def step(self, t, h, u):
        V_L, Omega_L, H_0, Omega_0 = u.tolist()
        self.theta = lumped_pipe_twist_step(midpoint_interval(self.h_prev, h), self.theta,
                                            Omega_0, Omega_L)
        self.h_prev = h
        self._forces(H_0, V_L)
        return True, ""


class LumpedPipe(SteppedSlave):
    description = ("Lumped drill pipe: torsional spring C_p to the top drive, hook-load and "
                   "submerged weight on the lumped mass, axial damping D (chapters 2 and 4)")
    # No internal step (any step is exact).  stepSize chosen: the step of the chapter-2/4
    # compositions (BhaLumped's default dt, 2 ms); stopTime: 1000 of them (fmpy records
    # every stepSize up to 1000 samples)
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=2e-3)
    variables = (
        *parameter_vars(LumpedPipeParams),
        Var.parameter("theta_init", 0.0, "rad", "initial twist Omega_0 t - Phi_L at t = 0"),
        Var.parameter("V_init", 0.0, "m/s", "initial interface velocity (initial W_L only)"),
        Var.parameter("H_init", 0.0, "N", "initial hook-load (initial W_L only)"),
        Var.input("V_L", 0.0, "m/s", "axial velocity of the lumped mass"),
        Var.input("Omega_L", 0.0, "rad/s", "angular velocity at the pipe-BHA interface"),
        Var.input("H_0", 0.0, "N", "hook-load", required=True),
        Var.input("Omega_0", 0.0, "rad/s", "top-drive speed", required=True),
        Var.output("W_L", 0.0, "N", "axial force on the BHA W_s - H_0 - D V_L (2.3 / 4.28)"),
        Var.output("T_L", 0.0, "N m", "torque on the BHA C_p theta (2.3 / 4.29)"),
        Var.output("T_0", 0.0, "N m", "surface torque (massless spring: T_L)"),
        Var.output("V_0", 0.0, "m/s", "hook speed (axially rigid: V_L)"),
        Var.output("theta", 0.0, "rad", "twist at the midpoint of the last step"),
    )

    def make_stepper(self, params):
        return LumpedPipeComponent(params)

    @classmethod
    def interface_weights(cls, params) -> Weights:
        """W_L = W_s - H_0 - D V_L (2.3 / 4.28) carries W_s, the submerged weight of the
        lumped mass the pipe is part of: the upper body (the whole string for BM; for
        AST W_s - W_bs, the string above the tool, 2.5 / 4.38)."""
        return Weights("pipe", {UPPER: params["W_s"]}, how="W_L = W_s - H_0 - D V_L (2.3)")
