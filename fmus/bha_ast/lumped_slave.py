"""FMU slave of the lumped BHA of chapters 2 and 4, BM (2.2-2.3) or AST (2.4-2.5), with the
stabilizer/borehole spatial Coulomb friction (2.18-2.26) solved with the wear-flat laws
in the same implicit step (:mod:`drillcosim.fmus.bha_ast.spatial`).

Parameters: the BHA (as the chapter-5 BHA FMU), the stabilizer (Theta, Delta, mu_w, R,
B_F, M_BHA; Theta = 0 switches the spatial friction off), W_bs (AST: the submerged
weight of the section below the tool), W_as (the weight of the section the pipe joins,
above the tool, BM the whole BHA, that the BHA carries itself: 0 under the lumped pipe of
chapters 2/4, whose W_L holds it; M_a g, or M g for BM, under the distributed pipe), the
internal step dt and the initial state.  Inputs and outputs as the chapter-5 BHA FMU,
plus the prox iterations, the stabilizer forces lambda_T_* and the block sweeps of the
last contact solve.
The pipe's W_L, T_L and the bit-rock law are held over the macro step (sub-steps of at
most the internal step dt, :class:`Substeps`).  The step is the chapter-5 BHA's
(:mod:`drillcosim.fmus.bha_ast.moreau`) with the stabilizer option on, so with Theta = 0
and the chapter-5 weights the two FMUs compute the same numbers.
"""
from __future__ import annotations

import numpy as np

from .params import BHAParams
from .slave import CONTRACT_INPUTS, CONTRACT_OUTPUTS
from .spatial import disc_radii
from .stabilizer_params import StabilizerParams
from .stepper import BHAOptions, BHAStepError, BHAStepper
from ..common.fmi import DefaultExperiment, SteppedSlave, Var, build_params, parameter_vars
from ..common.substeps import Substeps, warm_up
from ..common.validation import check_range
from ..common.weights import LOWER, UPPER, Weights, bha_bodies

_BHA = BHAParams()
_W_BS = StabilizerParams().B_F * _BHA.M_b * _BHA.g
W_AS_MAX = 1e6 * 30.0
"""Largest W_as [N] (chosen: 1000 t, the bound of BHAParams.M_a, at 30 m/s2, that of
BHAParams.g)."""
DT = 2e-3
"""Default internal step [s]: the step of the chapter-2/4 solver (drillcosim.solvers.lumped.DT,
where its convergence is measured)."""


class LumpedBHAComponent:
    """Stepper adapter: :class:`drillcosim.fmus.bha_ast.stepper.BHAStepper` with the
    stabilizer friction and the weights W_as, W_bs."""

    inputs = tuple(v.name for v in CONTRACT_INPUTS)
    outputs = tuple(v.name for v in CONTRACT_OUTPUTS) + (
        "prox_iter", "lambda_T_a", "lambda_T_t", "lambda_T_ba", "lambda_T_bt", "sweeps")

    def __init__(self, params: dict):
        p = build_params(BHAParams, params)
        st = build_params(StabilizerParams, params)
        self.dt = params["dt"]
        self.substeps = Substeps("bha_ast", self.dt)
        self.min_step = self.substeps.min_step
        W_as = check_range("BhaLumped.W_as", params["W_as"], 0.0, W_AS_MAX)
        ast = p.model == "AST"
        self.bha = BHAStepper(
            p, U_b=params["U_b_init"], Phi_b=params["Phi_b_init"], V_b=params["V_b_init"],
            Omega_b=params["Omega_init"],
            U_L=params["U_L_init"] if ast else None, V_L=params["V_L_init"] if ast else None,
            W_f=params["W_f_init"], T_f=params["T_f_init"],
            options=BHAOptions(
                weights=(W_as, params["W_bs"]), stabilizer=(st.R, *disc_radii(p.model, st, p.g)),
                lam_T=tuple(params[f"lambda_T_{k}_init"] for k in ("a", "t", "ba", "bt"))))
        self.y = self.bha.y   # the stepper's output vector is the component's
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


def _lambda_T(name: str, where: str, unit: str) -> Var:
    return Var.output(name, 0.0, unit, f"stabilizer friction {where} (2.21-2.24)")


class BhaLumped(SteppedSlave):
    description = ("Lumped BHA of chapters 2 and 4, BM or AST, with stabilizer spatial friction; "
                   "Moreau midpoint step with the wear-flat and disc laws solved together")
    # stopTime chosen: 1000 steps of the default dt (fmpy records every stepSize up to 1000
    # samples)
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1000 * DT, step_size=DT)
    variables = (
        *parameter_vars(BHAParams),
        *parameter_vars(StabilizerParams),
        Var.parameter("W_bs", _W_BS, "N", "AST: submerged weight below the tool (4.38; default "
                      "B_F M_b g)"),
        Var.parameter("W_as", 0.0, "N", "weight of the section the pipe joins (above the tool; "
                      "BM: the whole BHA) carried by the BHA itself; 0 (chosen: chapters 2/4, the "
                      "lumped pipe's W_L holds it, 2.3 / 2.5); M_a g (BM: M g) under the "
                      "distributed pipe (5.18b / 5.22b)"),
        Var.parameter("dt", DT, "s", "internal time step"),
        Var.parameter("U_L_init", 0.0, "m", "initial position above the AST (AST only)"),
        Var.parameter("U_b_init", 0.0, "m", "initial bit position"),
        Var.parameter("Phi_b_init", 0.0, "rad", "initial bit angle"),
        Var.parameter("V_L_init", 0.0, "m/s", "initial velocity above the AST (AST only)"),
        Var.parameter("V_b_init", 0.0, "m/s", "initial axial bit velocity"),
        Var.parameter("Omega_init", 0.0, "rad/s", "initial bit rotation speed"),
        Var.parameter("W_f_init", 0.0, "N", "initial wear-flat force (first guess)"),
        Var.parameter("T_f_init", 0.0, "N m", "initial wear-flat torque (first guess)"),
        Var.parameter("lambda_T_a_init", 0.0, "N", "initial stabilizer force, axial (first guess)"),
        Var.parameter("lambda_T_t_init", 0.0, "N", "initial stabilizer force, tangential"),
        Var.parameter("lambda_T_ba_init", 0.0, "N", "AST: initial lower stabilizer force, axial"),
        Var.parameter("lambda_T_bt_init", 0.0, "N", "AST: initial lower stabilizer force, tangential"),
        *CONTRACT_INPUTS,
        *CONTRACT_OUTPUTS,
        Var.output("prox_iter", 0, "", "wear-flat prox iterations of the last internal step"),
        _lambda_T("lambda_T_a", "(upper stabilizer, axial)", "N"),
        _lambda_T("lambda_T_t", "(upper stabilizer, tangential)", "N"),
        _lambda_T("lambda_T_ba", "(AST: lower stabilizer, axial)", "N"),
        _lambda_T("lambda_T_bt", "(AST: lower stabilizer, tangential)", "N"),
        Var.output("sweeps", 0, "", "block sweeps of the last contact solve"),
    )

    def make_stepper(self, params):
        return LumpedBHAComponent(params)

    @classmethod
    def interface_weights(cls, params) -> Weights:
        """W_bs on the section below the tool (AST, 2.5 / 4.38b; BM has none) and W_as on
        the one the pipe joins when it is not 0 (0: the pipe's W_L carries it, 2.3 / 2.5)."""
        model = build_params(BHAParams, params).model
        carries = {UPPER: params["W_as"]} if params["W_as"] != 0.0 else {}
        if model == "AST":
            carries[LOWER] = params["W_bs"]
        return Weights("bha", carries, bha_bodies(model),
                       how=f"{model}: W_as = {params['W_as']!r} N, W_bs = {params['W_bs']!r} N")
