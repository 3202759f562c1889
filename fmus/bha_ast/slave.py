"""FMU slave of the lumped BHA, BM (5.18) or AST (5.22-5.24), parameter ``model``.

Inputs: W_L, T_L (pipe -> BHA), W_c, T_c and the wear-flat bounds W_f_max, f_ratio
(bit-rock -> BHA).  Outputs: interface velocities V_L, Omega_L (BHA -> pipe), bit
kinematics V_b, Omega_b, U_b, Phi_b (BHA -> bit-rock), the realized wear-flat force and
torque W_f, T_f, the interface positions U_L, Phi_L and the prox iteration count.  The
implicit Moreau step with the prox (5.36-5.41) is solved here, with the bounds held over
the macro step (sub-stepped in whole internal steps dt).  The initial state (U_b = Phi_b
= 0) is given by V_init, Omega_init, U_L_init (AST spring, C.10), W_f_init, T_f_init
(the steady state of Appendix C.1 plus the master's perturbation).
"""
from __future__ import annotations

from fmus.bha_ast.params import BHAParams
from fmus.bha_ast.stepper import BHAStepError, BHAStepper
from fmus.common.fmi import SteppedSlave, Var, build_params, parameter_vars
from fmus.common.substeps import substep_count, warm_up

_INPUTS = ("W_L", "T_L", "W_c", "T_c", "W_f_max", "f_ratio")


class BHAComponent:
    """Stepper adapter over :class:`fmus.bha_ast.stepper.BHAStepper`."""

    def __init__(self, params: dict):
        p = build_params(BHAParams, params)
        self.dt = params["dt"]
        V = params["V_init"]
        self.bha = BHAStepper(p, V_b=V, V_L=V, Omega_b=params["Omega_init"],
                              U_L=params["U_L_init"] if p.model == "AST" else 0.0,
                              W_f=params["W_f_init"], T_f=params["T_f_init"])
        warm_up(self, self.dt, dict.fromkeys(_INPUTS, 0.0))

    def step(self, t, dt, inputs):
        m, message = substep_count("bha_ast", t, dt, self.dt)
        if not m:
            return False, message
        args = [inputs[k] for k in _INPUTS]
        try:
            for _ in range(m):
                self.bha.step(self.dt, *args)
        except BHAStepError as err:
            return False, str(err)
        return True, ""

    def outputs(self):
        b = self.bha
        return {"V_L": b.V_L, "Omega_L": b.Omega_L, "V_b": b.V_b, "Omega_b": b.Omega_b,
                "U_b": b.U_b, "Phi_b": b.Phi_b, "U_L": b.U_L, "Phi_L": b.Phi_L,
                "W_f": b.W_f, "T_f": b.T_f, "prox_iter": int(b.n_iter)}


class BhaAst(SteppedSlave):
    description = "Lumped BHA, benchmark (BM) or with the AST; Moreau midpoint + prox wear-flat laws"
    variables = (
        *parameter_vars(BHAParams),
        Var.parameter("dt", 1e-3, "s", "internal time step"),
        Var.parameter("V_init", 0.0, "m/s", "initial axial velocity V_b = V_L"),
        Var.parameter("Omega_init", 0.0, "rad/s", "initial bit rotation speed"),
        Var.parameter("U_L_init", 0.0, "m", "initial interface position U_L (AST: C.10, U_b = 0)"),
        Var.parameter("W_f_init", 0.0, "N", "initial wear-flat force (prox start)"),
        Var.parameter("T_f_init", 0.0, "N m", "initial wear-flat torque (prox start)"),
        Var.input("W_L", 0.0, "N", "axial force of the pipe on the BHA"),
        Var.input("T_L", 0.0, "N m", "torque of the pipe on the BHA"),
        Var.input("W_c", 0.0, "N", "cutting force"),
        Var.input("T_c", 0.0, "N m", "cutting torque"),
        Var.input("W_f_max", 0.0, "N", "largest wear-flat contact force"),
        Var.input("f_ratio", 0.0, "m", "wear-flat friction ratio"),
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
        Var.output("prox_iter", 0, "", "prox iterations of the last internal step"),
    )

    def make_stepper(self, params):
        return BHAComponent(params)
