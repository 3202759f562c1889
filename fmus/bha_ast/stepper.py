"""State holder for the lumped BHA: calls the kernels, keeps time, reports failures."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernels, moreau
from .params import BHAParams
from .spatial import delassus
from ..common.state import StateFields


class BHAStepError(RuntimeError):
    """A BHA step failed (prox not converged, non-finite input or state); the state is kept."""


@dataclass(frozen=True)
class BHAOptions:
    """What a :class:`BHAStepper` couples to besides its parameters and initial state.

    ``weights`` (W_a, W_b): the weights the BHA carries itself (None: all its gravity
    loads, as in chapter 5); ``stabilizer`` (R, rho_1, rho_2): the stabilizer friction
    (2.18-2.26) with its radius and disc radii (None: off), ``lam_T`` its initial forces;
    ``wave`` (Z_a, Z_t): the pipe's transmission line closed at every step
    (:func:`moreau.bha_steps`; None: W_L, T_L are inputs)."""

    weights: tuple[float, float] | None = None
    stabilizer: tuple[float, float, float] | None = None
    lam_T: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    wave: tuple[float, float] | None = None


class BHAStepper:
    """Lumped BHA, BM (5.18 / 2.3) or AST (5.22-5.24 / 2.5) as chosen by ``params.model``.

    ``step(dt, W_L, T_L, W_c, T_c, W_f_max, f_ratio)`` advances one Moreau-midpoint step
    with the inputs held over it (:mod:`drillcosim.fmus.bha_ast.moreau`); ``options``
    (:class:`BHAOptions`) sets the weights, the stabilizer and the wave coupling.
    The initial state is given in physical variables; for BM U_L = U_b, V_L = V_b (5.19),
    for AST Phi_L and Omega_L follow from the spline constraint (5.24), (5.46).  W_f, T_f
    start the first contact solve (e.g. the steady state's W_f0, T_f0).  Time is
    t0 + n dt counted in whole steps (restarted from the current time when dt changes).
    A failed step raises :class:`BHAStepError` and leaves the state as before the step.
    """

    component = "bha_ast"

    def __init__(self, params: BHAParams, *, U_b: float = 0.0, Phi_b: float = 0.0,
                 V_b: float = 0.0, Omega_b: float = 0.0, U_L: float | None = None,
                 V_L: float | None = None, W_f: float = 0.0, T_f: float = 0.0,
                 t0: float = 0.0, options: BHAOptions = BHAOptions()):
        self.params = p = params
        self.ast = p.model == "AST"
        U_L = U_b if U_L is None else U_L
        V_L = V_b if V_L is None else V_L
        if self.ast:
            self.q = np.array([U_L, U_b, Phi_b], dtype=float)
            self.u = np.array([V_L, V_b, Omega_b], dtype=float)
        else:
            if U_L != U_b or V_L != V_b:
                raise ValueError(f"BM BHA: U_L = {U_L!r}, V_L = {V_L!r} must equal U_b = {U_b!r}, "
                                 f"V_b = {V_b!r} (rigid BHA, eq. 5.19)")
            self.q = np.array([U_b, Phi_b], dtype=float)
            self.u = np.array([V_b, Omega_b], dtype=float)
        n_discs = 2 if self.ast else 1
        o = options
        self.lam = np.array([-W_f, -T_f, *o.lam_T[:2 * n_discs]], dtype=float)
        W_a, W_b = (tuple(p.gravity_loads) + (0.0,))[:2] if o.weights is None else o.weights
        R, *rho = (0.0, 0.0, 0.0) if o.stabilizer is None else o.stabilizer
        self.c = moreau.bha_constants(p, W_a, W_b, tuple(rho), o.wave)
        self.Minv, self.Wc, self.G = self.K = moreau.bha_matrices(p, R, 1.0)
        self._G_dt = 1.0
        self._work = (np.empty(self.lam.shape[0]), np.empty(self.q.shape[0]))   # gam, H
        self._S = (self.q, self.u, self.lam, *self._work)
        # the state at the start of the last step tried (rows q, u, lam) and its inputs
        self._saved = np.zeros((4, 6))
        self._inputs = np.zeros(8)
        self.y = np.empty(moreau.N_OUTPUTS)
        moreau.bha_outputs(self.c, self.q, self.u, self.lam, 0, 0, self.y)
        self._t_base = float(t0)
        self._dt = 0.0
        self._n = 0
        self.converged = True

    @property
    def n_iter(self) -> int:
        """Prox iterations of the last step tried."""
        return int(self.y[10])

    @property
    def sweeps(self) -> int:
        """Contact-solve sweeps of the last step tried (1 without the stabilizer)."""
        return int(self.y[15])

    # -- stepping ---------------------------------------------------------------------
    def step(self, dt: float, W_L: float, T_L: float, W_c: float, T_c: float,
             W_f_max: float, f_ratio: float) -> None:
        """Advance one step of length dt (5.36-5.41); raise BHAStepError on failure."""
        self._inputs[:6] = W_L, T_L, W_c, T_c, W_f_max, f_ratio
        self.advance(dt, self._inputs, 1)

    def advance(self, dt: float, inputs: np.ndarray, m: int) -> None:
        """m steps of length dt with inputs = (W_L, T_L, W_c, T_c, W_f_max, f_ratio[,
        alpha_a_L, alpha_t_L]) held (:func:`moreau.bha_steps`).  The outputs ``y``
        (:func:`moreau.bha_outputs`) are current afterwards.  On failure the steps before the
        failed one are kept, the failed one is undone and BHAStepError names it."""
        self.bind(dt)
        done, status = moreau.bha_steps(m, dt, self.c, self.K, inputs, self._S, self._saved,
                                        self.y)
        if dt != self._dt:
            self._t_base, self._dt, self._n = self.t, dt, 0
        self._n += done
        self.converged = status != moreau.STEP_NOT_CONVERGED
        if status == moreau.STEP_OK:
            return
        p = self.params
        W_L, T_L, W_c, T_c, W_f_max, f_ratio = self._saved[3].tolist()
        if status == moreau.STEP_BAD_INPUT:
            self._reject(dt=dt, W_L=W_L, T_L=T_L, W_c=W_c, T_c=T_c, W_f_max=W_f_max,
                         f_ratio=f_ratio)
        if status == moreau.STEP_NOT_CONVERGED:
            self._restore()
            self._fail(f"contact solve (wear-flat prox 5.40{self._with_discs}) not converged "
                       f"in {self.n_iter} iterations, {self.sweeps} sweeps (tol {p.prox_tol:g}) "
                       f"with W_L = {W_L!r}, T_L = {T_L!r}, W_c = {W_c!r}, T_c = {T_c!r}, "
                       f"W_f_max = {W_f_max!r}, f_ratio = {f_ratio!r}, dt = {dt!r}")
        state = self._describe()
        self._restore()
        self._fail(f"non-finite state after the step ({state})")

    def bind(self, dt: float) -> tuple:
        """The state S = (q, u, lam, gam, H) of :func:`moreau.bha_step`, with the Delassus
        matrix in K written for steps of dt (in place, when dt changes): what a loop that
        steps these arrays itself passes with ``c`` and ``K``."""
        if dt != self._G_dt and dt > 0.0:
            delassus(dt, self.Minv, self.Wc, self.G)
            self._G_dt = dt
        return self._S

    @property
    def _with_discs(self) -> str:
        on = self.c[moreau.RHO_1] > 0.0 or self.c[moreau.RHO_2] > 0.0
        return " and stabilizer friction 2.26" if on else ""

    def _reject(self, **inputs):
        bad = [f"{k} = {v!r} is not finite" for k, v in inputs.items() if not math.isfinite(v)]
        if inputs["dt"] <= 0.0:
            bad.append(f"dt = {inputs['dt']!r} must be > 0")
        bad += [f"{k} = {inputs[k]!r} must be >= 0" for k in ("W_f_max", "f_ratio")
                if inputs[k] < 0.0]
        self._fail("invalid input " + ", ".join(bad))

    def _restore(self):
        """Undo the failed step (the state at its start, :func:`moreau.bha_steps`); the
        outputs keep the failed step's solver counts."""
        nq, nl = self.q.shape[0], self.lam.shape[0]
        self.q[:] = self._saved[0, :nq]
        self.u[:] = self._saved[1, :nq]
        self.lam[:] = self._saved[2, :nl]
        moreau.bha_outputs(self.c, self.q, self.u, self.lam, self.sweeps, self.n_iter, self.y)

    def _describe(self) -> str:
        names = ("U_b", "Phi_b", "U_L", "Phi_L", "V_b", "Omega_b", "V_L", "Omega_L", "W_f", "T_f")
        return ", ".join(f"{k} = {getattr(self, k)!r}" for k in names)

    def _fail(self, cause: str):
        raise BHAStepError(f"{self.component} ({self.params.model}) at t = {self.t!r} s: {cause}; "
                           f"state {self._describe()}")

    def state_fields(self) -> StateFields:
        """What a saved state holds besides ``y`` (which holds the last step's solver
        counts): positions, velocities, the multipliers (the contact solve's warm start),
        the step count and the Delassus matrix's step (``_saved``, ``_inputs`` and the
        contact solve's work arrays are written before they are read)."""
        return StateFields(arrays={"q": self.q, "u": self.u, "lam": self.lam, "G": self.G},
                           attributes={"t_base": (self, "_t_base"), "dt": (self, "_dt"),
                                       "n": (self, "_n"), "G_dt": (self, "_G_dt"),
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
