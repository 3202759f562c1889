"""State holder for the lumped BHA: calls the kernels, keeps time, reports failures."""
from __future__ import annotations

import math

import numpy as np

from . import kernels
from .params import BHAParams
from ..common.state import StateFields


class BHAStepError(RuntimeError):
    """A BHA step failed (prox not converged, non-finite input or state); the state is kept."""


class BHAStepper:
    """Lumped BHA, BM (5.18) or AST (5.22-5.24) as chosen by ``params.model``.

    ``step(dt, W_L, T_L, W_c, T_c, W_f_max, f_ratio)`` advances one Moreau-midpoint step
    with the inputs held over it (signs and meaning as in :mod:`drillcosim.fmus.bha_ast.kernels`).
    The initial state is given in physical variables; for BM U_L = U_b, V_L = V_b (5.19),
    for AST Phi_L and Omega_L follow from the spline constraint (5.24), (5.46).  W_f, T_f
    start the first prox iteration (e.g. the steady state's W_f0, T_f0).  Time is
    t0 + n dt counted in whole steps (restarted from the current time when dt changes).
    A failed step raises :class:`BHAStepError` and leaves the state as before the step.
    """

    component = "bha_ast"

    def __init__(self, params: BHAParams, *, U_b: float = 0.0, Phi_b: float = 0.0,
                 V_b: float = 0.0, Omega_b: float = 0.0, U_L: float | None = None,
                 V_L: float | None = None, W_f: float = 0.0, T_f: float = 0.0,
                 t0: float = 0.0):
        self.params = params
        self.ast = params.model == "AST"
        U_L = U_b if U_L is None else U_L
        V_L = V_b if V_L is None else V_L
        if self.ast:
            self.q = np.array([U_L, U_b, Phi_b], dtype=float)
            self.u = np.array([V_L, V_b, Omega_b], dtype=float)
            self.Minv = np.empty((3, 3))
            kernels.ast_inverse_mass(params.M_a, params.I_a, params.M_b, params.I_b,
                                     params.alpha, self.Minv)
        else:
            if U_L != U_b or V_L != V_b:
                raise ValueError(f"BM BHA: U_L = {U_L!r}, V_L = {V_L!r} must equal U_b = {U_b!r}, "
                                 f"V_b = {V_b!r} (rigid BHA, eq. 5.19)")
            self.q = np.array([U_b, Phi_b], dtype=float)
            self.u = np.array([V_b, Omega_b], dtype=float)
        self.lam = np.array([-W_f, -T_f], dtype=float)
        p = params
        if self.ast:
            self._constants = np.array([p.alpha, p.K_b, p.D_b, p.D_phi_a, p.D_phi_b,
                                        *p.gravity_loads])
        else:
            self.Minv = np.zeros((3, 3))
            self._constants = np.array([p.M, p.I, p.D_phi, *p.gravity_loads])
        self._saved = np.empty((3, 3))
        self._used = np.zeros(2)
        self._inputs = np.zeros(8)
        self.y = np.empty(11)
        kernels.bha_outputs(self.ast, p.alpha, self.q, self.u, self.lam, 0, self.y)
        # the arguments of kernels.bha_steps after the inputs, bound once
        self._bound = (self._constants, self.Minv, p.prox_tol, p.prox_max_iter, self.q, self.u,
                       self.lam, self._saved, self._used, self.y)
        self._t_base = float(t0)
        self._dt = 0.0
        self._n = 0
        self.n_iter = 0
        self.converged = True

    # -- stepping ---------------------------------------------------------------------
    def step(self, dt: float, W_L: float, T_L: float, W_c: float, T_c: float,
             W_f_max: float, f_ratio: float) -> None:
        """Advance one step of length dt (5.36-5.41); raise BHAStepError on failure."""
        self._inputs[:6] = W_L, T_L, W_c, T_c, W_f_max, f_ratio
        self.advance(dt, self._inputs, 1)

    def advance(self, dt: float, inputs: np.ndarray, m: int, wave: bool = False,
                Z_a: float = 0.0, Z_t: float = 0.0) -> None:
        """m steps of length dt with inputs = (W_L, T_L, W_c, T_c, W_f_max, f_ratio[,
        alpha_a_L, alpha_t_L]) held, W_L and T_L from the transmission line if ``wave``
        (:func:`kernels.bha_steps`).  The outputs ``y`` (:func:`kernels.bha_outputs`) are
        current afterwards.  On failure the steps before the failed one are kept, the
        failed one is undone and BHAStepError names it."""
        done, status, n_iter = kernels.bha_steps(m, dt, self.ast, wave, Z_a, Z_t, inputs,
                                                 *self._bound)
        if dt != self._dt:
            self._t_base, self._dt, self._n = self.t, dt, 0
        self._n += done
        self.n_iter, self.converged = n_iter, status != kernels.STEP_NOT_CONVERGED
        if status == kernels.STEP_OK:
            return
        p = self.params
        W_L, T_L = self._used.tolist()
        W_c, T_c, W_f_max, f_ratio = inputs[2:6].tolist()
        if status == kernels.STEP_BAD_INPUT:
            self._reject(dt=dt, W_L=W_L, T_L=T_L, W_c=W_c, T_c=T_c, W_f_max=W_f_max,
                         f_ratio=f_ratio)
        if status == kernels.STEP_NOT_CONVERGED:
            self._restore()
            self._fail(f"wear-flat prox (5.40) not converged in {n_iter} iterations "
                       f"(tol {p.prox_tol:g}) with W_L = {W_L!r}, T_L = {T_L!r}, W_c = {W_c!r}, "
                       f"T_c = {T_c!r}, W_f_max = {W_f_max!r}, f_ratio = {f_ratio!r}, dt = {dt!r}")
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

    def _restore(self):
        """Undo the failed step (the state at its start, :func:`kernels.bha_steps`)."""
        nq = self.q.shape[0]
        self.q[:] = self._saved[0, :nq]
        self.u[:] = self._saved[1, :nq]
        self.lam[:] = self._saved[2, :2]
        kernels.bha_outputs(self.ast, self.params.alpha, self.q, self.u, self.lam,
                            self.n_iter, self.y)

    def _describe(self) -> str:
        names = ("U_b", "Phi_b", "U_L", "Phi_L", "V_b", "Omega_b", "V_L", "Omega_L", "W_f", "T_f")
        return ", ".join(f"{k} = {getattr(self, k)!r}" for k in names)

    def _fail(self, cause: str):
        raise BHAStepError(f"{self.component} ({self.params.model}) at t = {self.t!r} s: {cause}; "
                           f"state {self._describe()}")

    def state_fields(self) -> StateFields:
        """What a saved state holds besides ``y``: positions, velocities, the multipliers
        (the prox's warm start), the step count and the last step's prox report (``_saved``,
        ``_used``, ``_inputs`` are work space written before they are read)."""
        return StateFields(arrays={"q": self.q, "u": self.u, "lam": self.lam},
                           attributes={"t_base": (self, "_t_base"), "dt": (self, "_dt"),
                                       "n": (self, "_n"), "n_iter": (self, "n_iter"),
                                       "converged": (self, "converged")},
                           facts={"model": self.params.model})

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
