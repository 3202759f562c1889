"""FMU slave of the lumped BHA of chapters 2 and 4, BM (2.2-2.3) or AST (2.4-2.5), with the
stabilizer/borehole spatial Coulomb friction (2.18-2.26) solved with the wear-flat laws
in the same implicit step (:mod:`drillcosim.fmus.bha_ast.moreau`).

Parameters: the BHA (as the chapter-5 BHA FMU), the stabilizer (Theta, Delta, mu_w, R,
B_F, M_BHA; Theta = 0 switches the spatial friction off), W_bs (AST: the submerged
weight of the section below the tool; the upper one comes with the pipe's W_L), the
internal step dt and the initial state.  Inputs and outputs as the chapter-5 BHA FMU,
plus the stabilizer forces lambda_T_* and the block sweeps of the last contact solve.
The pipe's W_L, T_L and the bit-rock law are held over the macro step (sub-stepped in
whole internal steps dt); a failed step is undone.
"""
from __future__ import annotations

import numpy as np

from .params import BHAParams
from .slave import CONTRACT_INPUTS, CONTRACT_OUTPUTS, BHAComponent
from .stabilizer_params import StabilizerParams
from .stepper import BHAStepper
from ..common.fmi import SteppedSlave, Var, build_params, parameter_vars
from ..common.substeps import Substeps, warm_up

_BHA = BHAParams()
_W_BS = StabilizerParams().B_F * _BHA.M_b * _BHA.g


class LumpedBHAComponent(BHAComponent):
    """:class:`~drillcosim.fmus.bha_ast.slave.BHAComponent` with the stabilizer friction and
    the weights of the lumped models (the same step)."""

    inputs = tuple(v.name for v in CONTRACT_INPUTS)
    outputs = tuple(v.name for v in CONTRACT_OUTPUTS) + (
        "lambda_T_a", "lambda_T_t", "lambda_T_ba", "lambda_T_bt", "sweeps")

    def __init__(self, params: dict):
        p = build_params(BHAParams, params)
        st = build_params(StabilizerParams, params)
        self.dt = params["dt"]
        self.substeps = Substeps("bha_ast", self.dt)
        ast = p.model == "AST"
        self.bha = BHAStepper(
            p, U_b=params["U_b_init"], Phi_b=params["Phi_b_init"], V_b=params["V_b_init"],
            Omega_b=params["Omega_init"], U_L=params["U_L_init"] if ast else None,
            V_L=params["V_L_init"] if ast else None, W_f=params["W_f_init"],
            T_f=params["T_f_init"],
            lam_T=[params[f"lambda_T_{k}_init"] for k in ("a", "t", "ba", "bt")],
            weights=(0.0, params["W_bs"] if ast else 0.0), stabilizer=st)
        self.y = self.bha.y   # the stepper's output vector is the component's
        warm_up(self, self.dt, np.zeros(len(self.inputs)))


def _lambda_T(name: str, where: str, unit: str) -> Var:
    return Var.output(name, 0.0, unit, f"stabilizer friction {where} (2.21-2.24)")


class BhaLumped(SteppedSlave):
    description = ("Lumped BHA of chapters 2 and 4, BM or AST, with stabilizer spatial friction; "
                   "Moreau midpoint step with the wear-flat and disc laws solved together")
    variables = (
        *parameter_vars(BHAParams),
        *parameter_vars(StabilizerParams),
        Var.parameter("W_bs", _W_BS, "N", "AST: submerged weight below the tool (4.38; default "
                      "B_F M_b g)"),
        Var.parameter("dt", 2e-3, "s", "internal time step"),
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
        _lambda_T("lambda_T_a", "(upper stabilizer, axial)", "N"),
        _lambda_T("lambda_T_t", "(upper stabilizer, tangential)", "N"),
        _lambda_T("lambda_T_ba", "(AST: lower stabilizer, axial)", "N"),
        _lambda_T("lambda_T_bt", "(AST: lower stabilizer, tangential)", "N"),
        Var.output("sweeps", 0, "", "block sweeps of the last contact solve"),
    )

    def make_stepper(self, params):
        return LumpedBHAComponent(params)
