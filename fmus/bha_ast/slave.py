"""FMU slave of the lumped BHA, BM (5.18) or AST (5.22-5.24), parameter ``model``.

Inputs: W_L, T_L (pipe -> BHA), W_c, T_c and the wear-flat bounds W_f_max, f_ratio
(bit-rock -> BHA).  Outputs: interface velocities V_L, Omega_L (BHA -> pipe), bit
kinematics V_b, Omega_b, U_b, Phi_b (BHA -> bit-rock), the realized wear-flat force and
torque W_f, T_f, the interface positions U_L, Phi_L and the prox iteration count.  The
implicit Moreau step with the prox (5.36-5.41) is solved here, with the bounds held over
the macro step (sub-steps of at most the internal step dt, :class:`Substeps`).  The
initial state (U_b = Phi_b = 0) is given by V_init, Omega_init, U_L_init (AST spring,
C.10), W_f_init, T_f_init (the steady state of Appendix C.1 plus the master's
perturbation).

Coupling to the pipe (parameter ``coupling``):

- "force" (default): the interface force and torque W_L, T_L are inputs, held over the
  macro step (the exchange of Algorithm 5.1);
- "wave": the pipe's incoming (downward) Riemann invariants alpha_a_L, alpha_t_L at x = L
  are inputs and the BHA closes the transmission line itself at every internal step,
  W_L = Z_a (alpha_a_L - V_L), T_L = Z_t (alpha_t_L - Omega_L) (5.26-5.27, 5.43), with the
  pipe's characteristic impedances Z_a = A E / c_a, Z_t = J G / c_t as parameters.  The
  pipe then acts on the BHA as a damper Z driven by the held incoming wave, valid for
  macro steps up to the travel time L / c, within which the incoming wave is already
  determined upstream.  It is only somewhat more robust than the force exchange: in
  chapter-5 BM runs of 80 s from five initial perturbations, at a 16 ms macro step the
  force exchange left the laws' validity in one run and the wave coupling in none, at
  20 ms in five and four.  At macro step = PDE step both couplings are the same
  scheme (equal to round-off).
"""
from __future__ import annotations

import numpy as np

from .params import BHAParams
from .stepper import BHAOptions, BHAStepError, BHAStepper
from ..common.fmi import DefaultExperiment, SteppedSlave, Var, build_params, parameter_vars
from ..common.substeps import Substeps, warm_up
from ..common.validation import check_choice, check_range
from ..common.weights import Weights, bha_bodies

COUPLINGS = ("force", "wave")
DT = 1e-3
"""Default internal step [s] (chosen: the drill pipe's PDE step, so that in the chapter-5
composition a macro step of one PDE step is one Moreau step)."""

# The BHA side of the architecture's signal contract, shared by every BHA variant.
CONTRACT_INPUTS = (
    Var.input("W_L", 0.0, "N", "axial force of the pipe on the BHA"),
    Var.input("T_L", 0.0, "N m", "torque of the pipe on the BHA"),
    Var.input("W_c", 0.0, "N", "cutting force"),
    Var.input("T_c", 0.0, "N m", "cutting torque"),
    Var.input("W_f_max", 0.0, "N", "largest wear-flat contact force"),
    Var.input("f_ratio", 0.0, "m", "wear-flat friction ratio"),
)
CONTRACT_OUTPUTS = (
    Var.output("V_L", 0.0, "m/s", "axial velocity at the pipe interface (5.42a / 5.45a)"),
    Var.output("Omega_L", 0.0, "rad/s", "angular velocity at the pipe interface (5.46)"),
    Var.output("V_b", 0.0, "m/s", "axial bit velocity"),
    Var.output("Omega_b", 0.0, "rad/s", "angular bit velocity"),
    Var.output("U_b", 0.0, "m", "axial bit position"),
    Var.output("Phi_b", 0.0, "rad", "bit angle"),
    Var.output("U_L", 0.0, "m", "axial position at the pipe interface"),
    Var.output("Phi_L", 0.0, "rad", "angle at the pipe interface"),
    Var.output("W_f", 0.0, "N", "wear-flat contact force -lambda_a (5.8a)"),
    Var.output("T_f", 0.0, "N m", "wear-flat friction torque -lambda_t (5.8b)"),
)


class BHAComponent:
    """Stepper adapter over :class:`drillcosim.fmus.bha_ast.stepper.BHAStepper`."""

    inputs = tuple(v.name for v in CONTRACT_INPUTS) + ("alpha_a_L", "alpha_t_L")
    outputs = tuple(v.name for v in CONTRACT_OUTPUTS) + ("prox_iter",)

    def __init__(self, params: dict):
        p = build_params(BHAParams, params)
        self.wave = check_choice("bha.coupling", params["coupling"], COUPLINGS) == "wave"
        self.Z_a = check_range("bha.Z_a", params["Z_a"], 0.0, lo_open=self.wave)
        self.Z_t = check_range("bha.Z_t", params["Z_t"], 0.0, lo_open=self.wave)
        self.dt = params["dt"]
        self.substeps = Substeps("bha_ast", self.dt)
        self.min_step = self.substeps.min_step
        V = params["V_init"]
        self.bha = BHAStepper(p, V_b=V, V_L=V, Omega_b=params["Omega_init"],
                              U_L=params["U_L_init"] if p.model == "AST" else 0.0,
                              W_f=params["W_f_init"], T_f=params["T_f_init"],
                              options=BHAOptions(wave=(self.Z_a, self.Z_t) if self.wave
                                                 else None))
        # the stepper's output vector up to prox_iter is the component's
        self.y = self.bha.y[:len(self.outputs)]
        self.state_fields = self.bha.state_fields()
        warm_up(self, self.dt, np.zeros(len(self.inputs)))

    def step(self, t, dt, u):
        m, length, message = self.substeps.split(t, dt)
        if not m:
            return False, message
        try:
            self.bha.advance(length, u, m)
        except BHAStepError as err:
            return False, str(err)
        return True, ""


class BhaAst(SteppedSlave):
    description = "Lumped BHA, benchmark (BM) or with the AST; Moreau midpoint + prox wear-flat laws"
    # stopTime chosen: 1000 steps of the default dt (fmpy records every stepSize up to 1000
    # samples), 2.6 periods 2 pi sqrt(M_b / K_b) = 0.38 s of the AST spring (Table B.3)
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=DT)
    variables = (
        *parameter_vars(BHAParams),
        Var.parameter("dt", DT, "s", "internal time step"),
        Var.parameter("V_init", 0.0, "m/s", "initial axial velocity V_b = V_L"),
        Var.parameter("Omega_init", 0.0, "rad/s", "initial bit rotation speed"),
        Var.parameter("U_L_init", 0.0, "m", "initial interface position U_L (AST: C.10, U_b = 0)"),
        Var.parameter("W_f_init", 0.0, "N", "initial wear-flat force (prox start)"),
        Var.parameter("T_f_init", 0.0, "N m", "initial wear-flat torque (prox start)"),
        Var.parameter("coupling", "force", "", "pipe coupling: force (W_L, T_L inputs) or "
                      "wave (incoming Riemann invariants, see the FMU documentation)"),
        Var.parameter("Z_a", 0.0, "N s/m", "pipe axial impedance A E / c_a (wave coupling)"),
        Var.parameter("Z_t", 0.0, "N m s/rad", "pipe torsional impedance J G / c_t (wave coupling)"),
        *CONTRACT_INPUTS,
        Var.input("alpha_a_L", 0.0, "m/s", "incoming axial Riemann invariant at x = L (wave coupling)"),
        Var.input("alpha_t_L", 0.0, "rad/s", "incoming torsional invariant at x = L (wave coupling)"),
        *CONTRACT_OUTPUTS,
        Var.output("prox_iter", 0, "", "prox iterations of the last internal step"),
    )

    def make_stepper(self, params):
        return BHAComponent(params)

    @classmethod
    def interface_weights(cls, params) -> Weights:
        """Chapter 5: the BHA carries all its weights itself (BM W_g = M g, 5.18b; AST M_a g
        above and M_b g below the tool, 5.22b), so W_L must carry none."""
        p = build_params(BHAParams, params)
        return Weights("bha", dict(zip(bha_bodies(p.model), p.gravity_loads)),
                       bha_bodies(p.model), how=f"{p.model}: its own gravity loads (5.18b / 5.22b)")
