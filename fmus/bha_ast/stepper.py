"""State holder for the lumped BHA: calls the moreau kernels, keeps time, reports failures."""
from __future__ import annotations

import math

import numpy as np

from . import kernels, moreau
from .params import BHAParams
from .spatial import disc_radii


class BHAStepError(RuntimeError):
    """A BHA step failed (prox not converged, non-finite input or state); the state is kept."""


class BHAStepper:
    """Lumped BHA, BM (5.18 / 2.3) or AST (5.22-5.24 / 2.5) as chosen by ``params.model``.

    ``step(dt, W_L, T_L, W_c, T_c, W_f_max, f_ratio)`` advances one Moreau-midpoint step
    with the inputs held over it (:mod:`drillcosim.fmus.bha_ast.moreau`).  The initial
    state is given in physical variables; for BM U_L = U_b, V_L = V_b (5.19), for AST
    Phi_L and Omega_L follow from the spline constraint (5.24), (5.46).  W_f, T_f and
    ``lam_T`` (the stabilizer forces) start the first contact solve.

    ``weights`` (W_a, W_b): the section weights of the moreau constants, by default
    chapter 5's (M g for BM, M_a g and M_b g for AST); the lumped models pass (0, W_bs).
    ``stabilizer``: a :class:`~drillcosim.fmus.bha_ast.stabilizer_params.StabilizerParams`
    whose friction enters the step (2.18-2.26); the outputs y then carry its forces and
    the sweeps (:func:`~drillcosim.fmus.bha_ast.moreau.bha_outputs`).  Time is t0 + n dt
    counted in whole steps (restarted from the current time when dt changes).  A failed
    step raises :class:`BHAStepError` and leaves the state as before the step.
    """

    component = "bha_ast"

    def __init__(self, params: BHAParams, *, U_b: float = 0.0, Phi_b: float = 0.0,
                 V_b: float = 0.0, Omega_b: float = 0.0, U_L: float | None = None,
                 V_L: float | None = None, W_f: float = 0.0, T_f: float = 0.0,
                 lam_T=(0.0, 0.0, 0.0, 0.0), t0: float = 0.0, weights=None,
                 stabilizer=None):
        self.params = p = params
        self.ast = p.model == "AST"
        U_L = U_b if U_L is None else U_L
        V_L = V_b if V_L is None else V_L
        if self.ast:
            self.q = np.array([U_L, U_b, Phi_b], dtype=float)
            self.u = np.array([V_L, V_b, Omega_b], dtype=float)
            lam_T = tuple(lam_T)
        else:
            if U_L != U_b or V_L != V_b:
                raise ValueError(f"BM BHA: U_L = {U_L!r}, V_L = {V_L!r} must equal U_b = {U_b!r}, "
                                 f"V_b = {V_b!r} (rigid BHA, eq. 5.19)")
            self.q = np.array([U_b, Phi_b], dtype=float)
            self.u = np.array([V_b, Omega_b], dtype=float)
            lam_T = tuple(lam_T)[:2]
        self.lam = np.array([-W_f, -T_f, *lam_T], dtype=float)
        if weights is None:
            weights = (p.M_a * p.g, p.M_b * p.g) if self.ast else (p.M * p.g, 0.0)
        self.stabilizer = stabilizer
        contacts = None if stabilizer is None else (
            stabilizer.R, *disc_radii(p.model, stabilizer, p.g))
        self.constants = moreau.bha_constants(p, W_a=weights[0], W_b=weights[1],
                                              stabilizer=contacts)
        self._dt = 0.0
        self.Minv, self.G = moreau.bha_matrices(self.ast, self.constants, p, 1.0)
        self._saved = np.empty((3, self.lam.shape[0]))
        self._state = (self.q, self.u, self.lam, self._saved, np.empty(self.lam.shape[0]),
                       np.zeros(2))
        self.y = np.empty(moreau.N_CONTRACT + (1 if stabilizer is None else 5))
        self._t_base = float(t0)
        self._n = 0
        self.n_iter = 0
        self.sweeps = 0
        self.converged = True
        self._write_outputs()

    def kernel_args(self, dt: float):
        """(K, S, y) of the moreau kernels for steps of length dt (module doc there)."""
        if dt != self._dt:
            self._t_base, self._dt, self._n = self.t, dt, 0
            self.Minv[:], self.G[:] = moreau.bha_matrices(self.ast, self.constants, self.params, dt)
        return (self.constants, self.Minv, self.G), self._state, self.y

    def set_coupling(self, wave: bool, Z_a: float = 0.0, Z_t: float = 0.0) -> None:
        """Force coupling (W_L, T_L are inputs) or wave coupling (the BHA closes the pipe's
        transmission line with the impedances Z_a, Z_t, :func:`moreau.bha_steps`)."""
        c = self.constants
        c[moreau.Z_A], c[moreau.Z_T], c[moreau.WAVE] = Z_a, Z_t, float(wave)

    # -- stepping ---------------------------------------------------------------------
    def step(self, dt: float, W_L: float, T_L: float, W_c: float, T_c: float,
             W_f_max: float, f_ratio: float) -> None:
        """Advance one step of length dt; raise BHAStepError on failure."""
        self.advance(dt, np.array([W_L, T_L, W_c, T_c, W_f_max, f_ratio, 0.0, 0.0]), 1)

    def advance(self, dt: float, inputs: np.ndarray, m: int) -> None:
        """m steps of length dt with inputs = (W_L, T_L, W_c, T_c, W_f_max, f_ratio[,
        alpha_a_L, alpha_t_L]) held (:func:`moreau.bha_steps`).  The outputs ``y`` are
        current afterwards.  On failure the steps before the failed one are kept, the
        failed one is undone and BHAStepError names it."""
        K, S, y = self.kernel_args(dt)
        done, status, sweeps, n_iter = moreau.bha_steps(m, dt, inputs, K, S, y)
        self._n += done
        self.sweeps, self.n_iter = sweeps, n_iter
        self.converged = status != moreau.STEP_NOT_CONVERGED
        if status != moreau.STEP_OK:
            self._raise(status, dt, inputs)

    def _raise(self, status: int, dt: float, inputs: np.ndarray):
        p = self.params
        W_L, T_L = self._state[5].tolist()
        W_c, T_c, W_f_max, f_ratio = inputs[2:6].tolist()
        if status == moreau.STEP_BAD_INPUT:
            self._reject(dt=dt, W_L=W_L, T_L=T_L, W_c=W_c, T_c=T_c, W_f_max=W_f_max,
                         f_ratio=f_ratio)
        if status == moreau.STEP_NOT_CONVERGED:
            self._restore()
            what = (f"wear-flat prox (5.40) not converged in {self.n_iter} iterations"
                    if self.stabilizer is None else
                    f"contact solve (wear-flat and stabilizer laws) not converged in "
                    f"{self.sweeps} sweeps")
            self._fail(f"{what} (tol {p.prox_tol:g}) with W_L = {W_L!r}, T_L = {T_L!r}, "
                       f"W_c = {W_c!r}, T_c = {T_c!r}, W_f_max = {W_f_max!r}, "
                       f"f_ratio = {f_ratio!r}, dt = {dt!r}")
        state = self._describe()
        self._restore()
        self._fail(f"non-finite state after the step ({state})")

    def _reject(self, **inputs):
        bad = [f"{k} = {v!r} is not finite" for k, v in inputs.items() if not math.isfinite(v)]
        if inputs["dt"] <= 0.0:
            bad.append(f"dt = {inputs['dt']!r} must be > 0")
        bad += [f"{k} = {inputs[k]!r} must be >= 0" for k in ("W_f_max", "f_ratio")
                if inputs[k] < 0.0]
        self._fail("invalid input " + ", ".join(bad))

    def _write_outputs(self):
        moreau.bha_outputs(self.constants, self.q, self.u, self.lam, self.sweeps, self.n_iter,
                           self.y)

    def _restore(self):
        """Undo the failed step (the state at its start, :func:`moreau.bha_step`)."""
        nq = self.q.shape[0]
        self.q[:] = self._saved[0, :nq]
        self.u[:] = self._saved[1, :nq]
        self.lam[:] = self._saved[2]
        self._write_outputs()

    def _describe(self) -> str:
        names = ("U_b", "Phi_b", "U_L", "Phi_L", "V_b", "Omega_b", "V_L", "Omega_L", "W_f", "T_f")
        return ", ".join(f"{k} = {getattr(self, k)!r}" for k in names)

    def _fail(self, cause: str):
        raise BHAStepError(f"{self.component} ({self.params.model}) at t = {self.t!r} s: {cause}; "
                           f"state {self._describe()}")

    # -- time and state ---------------------------------------------------------------
    @property
    def t(self) -> float:
        """Time t0 + n dt of the current state [s]."""
        return self._t_base + self._n * self._dt

    @property
    def U_b(self) -> float:
        return float(self.q[1] if self.ast else self.q[0])

    @property
    def Phi_b(self) -> float:
        return float(self.q[-1])

    @property
    def V_b(self) -> float:
        return float(self.u[1] if self.ast else self.u[0])

    @property
    def Omega_b(self) -> float:
        return float(self.u[-1])

    @property
    def U_L(self) -> float:
        """Axial position at the pipe interface (AST: above the tool; BM: U_b, 5.19a)."""
        return float(self.q[0])

    @property
    def Phi_L(self) -> float:
        """Angle at the pipe interface (AST: constraint 5.24; BM: Phi_b, 5.19b)."""
        if self.ast:
            return float(kernels.ast_phi_L(self.params.alpha, self.q[0], self.q[1], self.q[2]))
        return self.Phi_b

    @property
    def V_L(self) -> float:
        """Axial velocity at the pipe interface (5.42a / 5.45a)."""
        return float(self.u[0])

    @property
    def Omega_L(self) -> float:
        """Angular velocity at the pipe interface (5.42b / 5.46)."""
        if self.ast:
            return float(kernels.ast_omega_L(self.params.alpha, self.u[0], self.u[1], self.u[2]))
        return self.Omega_b

    @property
    def W_f(self) -> float:
        """Wear-flat contact force realized by the last step, W_f = -lambda_a [N]."""
        return float(-self.lam[0])

    @property
    def T_f(self) -> float:
        """Wear-flat friction torque realized by the last step, T_f = -lambda_t [N m]."""
        return float(-self.lam[1])

    # -- energy and power -------------------------------------------------------------
    def kinetic_energy(self) -> float:
        """Kinetic energy u^T M u / 2 [J] (masses and inertias of 5.18a / 5.22a)."""
        p = self.params
        if self.ast:
            return 0.5 * (p.M_a * self.V_L ** 2 + p.I_a * self.Omega_L ** 2
                          + p.M_b * self.V_b ** 2 + p.I_b * self.Omega_b ** 2)
        return 0.5 * (p.M * self.V_b ** 2 + p.I * self.Omega_b ** 2)

    def spring_energy(self) -> float:
        """AST spring energy K_b (U_L - U_b)^2 / 2 [J] (zero for BM)."""
        if not self.ast:
            return 0.0
        return 0.5 * self.params.K_b * (self.U_L - self.U_b) ** 2

    def damper_power(self) -> float:
        """Power of the viscous dampers D_phi (BM) or D_phi_a, D_phi_b, D_b (AST) [W]."""
        p = self.params
        if self.ast:
            return (p.D_phi_a * self.Omega_L ** 2 + p.D_phi_b * self.Omega_b ** 2
                    + p.D_b * (self.V_L - self.V_b) ** 2)
        return p.D_phi * self.Omega_b ** 2

    def friction_power(self) -> float:
        """Wear-flat friction power -lambda_a V_b - lambda_t Omega_b >= 0 [W]."""
        return float(-self.lam[0] * self.V_b - self.lam[1] * self.Omega_b)

    def dissipated_power(self) -> float:
        """Dampers plus wear-flat friction [W]."""
        return self.damper_power() + self.friction_power()
