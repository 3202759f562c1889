"""Monolithic solvers of the lumped models: chapter 2 (BM and AST in inclined wells, spatial
friction) and chapter 4 (BM and AST in interbedded rock), Algorithm B.1 in SI units.

One njit loop steps, per time step dt (t^B = n dt, t^M = t^B + dt/2):

1. the midpoint q^M = q^B + u^B dt/2 (B.36);
2. the delay t_n and depth of cut d_n = U_b(t^M) - U_b(t^M - t_n) from the history of the
   bit's midpoint states (2.7-2.8 / B.5-B.6, :func:`drillcosim.fmus.bitrock.delay.delay_step`);
3. the layer index k*, engagement Z_b and the interface law (4.8-4.20,
   :func:`drillcosim.fmus.bitrock.formation.formation_law`; chapter 2 is one unbounded layer with the
   flat-bit laws 2.6, 2.9-2.13);
4. the lumped pipe's W_L, T_L at (t^M, q^M, u^B): the twist carried to this midpoint
   with the interface speed at t^B (:mod:`drillcosim.fmus.drillpipe.lumped`);
5. the Moreau step with the wear-flat and stabilizer laws solved together
   (:mod:`drillcosim.fmus.bha_ast.spatial`).

Steps 2-3 and 4 are the kernels of the bit-rock component (:mod:`drillcosim.fmus.bitrock.stepper`:
midpoint sampling, :func:`~drillcosim.fmus.bitrock.stepper.delay_law`) and of the lumped pipe, step 5
the lumped BHA's; the FMU composition (:mod:`drillcosim.systems.lumped`) runs the same
operations in its Gauss-Seidel order pipe -> bit-rock -> BHA (steps 4, 2-3, 5, which do not
depend on each other's results within a step), so the two agree bit for bit at macro step dt.

Nothing is allocated per step: the records, the per-layer sums and the delay ring buffer are
preallocated.  A run stops, keeping the results so far, on bit bounce (d_n < 0 beyond round-off, which the
laws of 2.6 / 4.9 exclude), on a delay history too short, on a non-converged contact solve
or on a non-finite state; the status and a message naming the time and the state are
returned.  Backward rotation stops the run or is cut-free (``backward``, one of
:data:`drillcosim.fmus.bitrock.stepper.BACKWARD_MODES`); the delay then uses the furthest angle
reached (see :mod:`drillcosim.fmus.bitrock.delay`) and its lag is recorded.

Weights.  W_s is the submerged weight of the whole string (LumpedPipeParams).  BM: all of
it on the lumped mass.  AST: W_bs = W_s M_b / (M_a + M_b) (the same buoyancy factor,
W_bs = B_f M_b g of 4.38) on the section below the AST, W_s - W_bs above, so that the
nominal weight on bit W_0 = W_s - H_0 and the nominal ROP (2.32) are the same in both
models as Sec. 2.2.4 states.  (Eq. 2.5 prints W_s on the upper row; 4.38b prints W_as.)

Initial state (Secs. 2.3.2-2.3.3, B.2): the nominal solution (steady drilling, fully engaged
in the first layer) plus the dimensionless perturbation u(0) = u_b(0) = phi_b(0) = 1e-4 with
zero velocity perturbation; the cut history before t = 0 is the nominal motion.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from scipy.optimize import brentq

from drillcosim.fmus.bha_ast.moreau import STEP_NOT_CONVERGED, STEP_OK, bha_outputs, bha_step
from drillcosim.fmus.bha_ast.spatial import disc_radii
from drillcosim.fmus.bha_ast.stepper import BHAStepper
from drillcosim.fmus.bitrock.formation import Formation
from drillcosim.fmus.bitrock.laws import bit_constants
from drillcosim.fmus.bitrock.stepper import (BACKWARD_MODES, BR_BACKWARD, BR_BAD_KINEMATICS,
                                             BR_HISTORY_SHORT, BitRockStepper, bitrock_step,
                                             in_bounce)
from drillcosim.fmus.common.substeps import whole_steps
from drillcosim.fmus.common.validation import ParameterError, check_choice, check_range
from drillcosim.fmus.drillpipe.lumped import lumped_pipe_step
from drillcosim.analysis.dimensionless import table_2_1, table_b_1
from drillcosim.presets import SystemParams

DT = 2e-3
"""Default time step [s]: the chapter-2 cycle-averaged ROP and efficiency at 192 kN, 80 rpm
are within 0.5% of their dt = 2.5e-4 values (BM 0.1%, AST 0.4%; at 4e-3 the AST is 1% off),
see tests/lumped/test_lumped_performance.py::test_kpis_converge_in_dt."""

PERTURBATION = 1e-4
"""Initial dimensionless perturbation of u, u_b, phi_b (Secs. 2.3.2-2.3.3)."""

# Status codes of a run.
OK, BIT_BOUNCE, DELAY_SHORT, PROX_FAILED, NON_FINITE, BACKWARD = 0, 1, 2, 3, 4, 5
_STATUS_TEXT = {OK: "completed", BIT_BOUNCE: "bit bounce (d_n < 0, excluded by the laws 2.6 / 4.9)",
                DELAY_SHORT: "delay history too short (raise capacity)",
                PROX_FAILED: "contact solve did not converge", NON_FINITE: "non-finite state",
                BACKWARD: "backward rotation (Omega_b < 0, excluded by the laws 2.6 / 4.9)"}

# Recorded channels (end of step; step quantities are those held over the step).
CHANNELS = ("t", "U_b", "V_b", "Phi_b", "Omega_b", "U", "V", "Phi", "Omega",
            "W_c", "T_c", "W_f", "T_f", "W_f_max", "f_ratio",
            "lambda_T_a", "lambda_T_t", "lambda_T_ba", "lambda_T_bt",
            "d_n", "t_n", "lag", "k", "Z_b", "W_L", "T_L", "sweeps",
            "int_V_b", "int_T_c", "int_T_f", "int_W_c", "int_W_f", "int_d", "int_P_f",
            "int_T_T", "int_W_fT")

# Per-layer sums over the steps spent with the bit's lowest point in layer k (column j):
LAYER_SUMS = ("time", "V_b", "T_c", "T_f", "W_c", "W_f", "d", "P_f", "Omega_b", "t_enter")


# Where the channels after "t" are read: (vector, index) with the vectors the pipe's,
# the bit-rock's and the BHA's outputs (their FMUs' output order) and the delay's
# [t_n, d_n, lag] (:func:`drillcosim.fmus.bitrock.delay.delay_step`).
_PIPE, _BITROCK, _BHA, _DELAY = range(4)
_SOURCES = np.array([
    (_BHA, 4), (_BHA, 2), (_BHA, 5), (_BHA, 3), (_BHA, 6), (_BHA, 0), (_BHA, 7), (_BHA, 1),
    (_BITROCK, 0), (_BITROCK, 1), (_BHA, 8), (_BHA, 9), (_BITROCK, 2), (_BITROCK, 3),
    (_BHA, 10), (_BHA, 11), (_BHA, 12), (_BHA, 13), (_DELAY, 1), (_DELAY, 0), (_DELAY, 2),
    (_BITROCK, 8), (_BITROCK, 9), (_PIPE, 0), (_PIPE, 1), (_BHA, 14)], dtype=np.int64)
_N_SUMS = 9


@njit(cache=True, inline="always")
def _integrate(acc, sums, s, rig, d_n, by, hy, before):
    """Add step s to the running integrals (sums, CHANNELS int_*) and to the per-layer sums
    (acc, LAYER_SUMS) of the layer k* = by[8]: the step's contact forces (hy, by), the bit
    velocities before = (V_b, Omega_b) at its start and hy at its end, the depth of cut per
    blade d_n.  rig as :func:`lumped_string_steps`."""
    dt, n, R = rig[0], rig[3], rig[4]
    ast = rig[5] != 0.0
    W_f = hy[8]
    T_f = hy[9]
    T_c = by[1]
    W_c = by[0]
    V_b_mean = 0.5 * (before[0] + hy[2])
    T_T = -R * (hy[11] + hy[13])       # stabilizer torque magnitude
    # axial reaction of the contacts on the bit: wear-flat + the stabilizer acting on
    # U_b (BM: the stabilizer, AST: the one below the tool), W_f + lambda_Tba (2.3.1)
    W_fT = W_f - (hy[12] if ast else hy[10])
    P_f = T_f * hy[3]
    kk = int(by[8]) - 1
    if acc[kk, 0] == 0.0:
        acc[kk, 9] = s * dt
    acc[kk, 0] += dt
    acc[kk, 1] += dt * V_b_mean
    acc[kk, 2] += dt * T_c
    acc[kk, 3] += dt * T_f
    acc[kk, 4] += dt * W_c
    acc[kk, 5] += dt * W_f
    acc[kk, 6] += dt * n * d_n
    acc[kk, 7] += dt * P_f
    acc[kk, 8] += dt * 0.5 * (before[1] + hy[3])
    sums[0] += dt * V_b_mean
    sums[1] += dt * T_c
    sums[2] += dt * T_f
    sums[3] += dt * W_c
    sums[4] += dt * W_f
    sums[5] += dt * n * d_n
    sums[6] += dt * P_f
    sums[7] += dt * T_T
    sums[8] += dt * W_fT


@njit(cache=True, inline="always")
def _record(rec, r, t, py, by, hy, dout, sums):
    """Column r of rec: the time, the channels of _SOURCES, the running integrals."""
    rec[0, r] = t
    for i in range(_SOURCES.shape[0]):
        k, j = _SOURCES[i, 0], _SOURCES[i, 1]
        rec[1 + i, r] = (py[j] if k == _PIPE else by[j] if k == _BITROCK else
                         hy[j] if k == _BHA else dout[j])
    for j in range(_N_SUMS):
        rec[1 + _SOURCES.shape[0] + j, r] = sums[j]


@njit(cache=True, inline="always")
def _bitrock_stop(status, d):
    """The run's status after the bit-rock step (module doc): OK or why the run stops."""
    if status == BR_HISTORY_SHORT:
        return DELAY_SHORT
    if status == BR_BAD_KINEMATICS:
        return NON_FINITE
    if in_bounce(d):
        return BIT_BOUNCE
    if status == BR_BACKWARD:
        return BACKWARD
    return OK


@njit(cache=True)
def lumped_string_steps(n_steps, stride, rig, pipe, bitrock, bha, rec, acc):
    """Algorithm B.1 (module doc): per step the bit-rock, pipe and BHA components' own step
    functions in turn, each fed the others' output vectors; then the integrals, and every
    ``stride`` steps a record column.  rig = (dt, H_0, Omega_0, n, R, ast); pipe = (c, y),
    bitrock = (st, law, y), bha = (K, S, y), the components' kernel arguments.  Returns
    (status, steps done)."""
    dt, H_0, Omega_0 = rig[0], rig[1], rig[2]
    pc, py = pipe
    (upsilon, ring_t, ring_phi, ring_u, idx, dout), law, by = bitrock
    c, L, eps, sigma, mu, u_tab, thz_tab, thx_tab = law
    (hc, Minv, G), (q, u, lam, saved, gam, used), hy = bha
    sums = np.zeros(_N_SUMS)
    for s in range(n_steps):
        before = (hy[2], hy[3])
        status = bitrock_step(False, dt, (s + 0.5) * dt, (hy[4], hy[5], hy[2], hy[3]), upsilon,
                              ring_t, ring_phi, ring_u, idx, dout, c, L, eps, sigma, mu, u_tab,
                              thz_tab, thx_tab, by)
        stop = _bitrock_stop(status, by[4])
        if stop != OK:
            return stop, s
        lumped_pipe_step(pc, 0.0 if s == 0 else dt, dt, (hy[0], hy[1], H_0, Omega_0), py)
        status, sweeps, n_iter = bha_step(True, dt, hc, Minv, G, q, u, lam, saved, gam,
                                          used, (py[0], py[1], by[0], by[1], by[2], by[3]))
        if status != STEP_OK:
            return (PROX_FAILED if status == STEP_NOT_CONVERGED else NON_FINITE), s
        bha_outputs(hc, q, u, lam, sweeps, n_iter, hy)
        _integrate(acc, sums, s, rig, dout[1], by, hy, before)
        if (s + 1) % stride == 0:
            _record(rec, (s + 1) // stride, (s + 1) * dt, py, by, hy, dout, sums)
    return OK, n_steps


@dataclass(frozen=True)
class Nominal:
    """Steady drilling in the first layer, fully engaged (2.32-2.34, 2.38-2.41, 2.48-2.54)."""

    V_0: float          # nominal ROP [m/s] (2.32)
    t_n0: float         # 2 pi / (n Omega_0) [s]
    d_n0: float         # V_0 t_n0 [m] (2.33)
    W_c0: float
    T_c0: float
    W_f0: float         # n a sigma l_n (wear-flat fully mobilized)
    T_f0: float         # f_ratio W_f0
    lambda_T0: tuple    # (lambda_T_a0, lambda_T_t0, lambda_T_ba0, lambda_T_bt0) (2.40-2.41, 2.51-2.54)
    s_0: float          # AST compression U - U_b [m] (0 for BM)
    theta_0: float      # pipe twist Omega_0 t - Phi [rad]


def weights(s: SystemParams) -> tuple[float, float]:
    """(W_up, W_bs): submerged weight on the upper lumped mass and below the AST (module doc)."""
    if s.bha.model == "BM":
        return s.pipe.W_s, 0.0
    W_bs = s.pipe.W_s * s.bha.M_b / (s.bha.M_a + s.bha.M_b)
    return s.pipe.W_s - W_bs, W_bs


def nominal_state(s: SystemParams) -> Nominal:
    """The nominal solution; ParameterError if the hook-load gives V_0 <= 0 (Sec. 2.3.2)."""
    bit, rock = s.bitrock.bit, s.bitrock.layers[0]
    c = bit_constants(bit)
    Om = s.rig.Omega_0
    rho_1, rho_2 = disc_radii(s.bha.model, s.stabilizer, s.bha.g)
    R = s.stabilizer.R
    W_f0 = c.n * c.a * c.l_n * rock.sigma
    f_ratio = 0.5 * rock.mu * c.a * c.xi
    K_c = 2.0 * math.pi * c.a * c.zeta_star * rock.epsilon / Om     # W_c0 = K_c V_0
    excess = s.pipe.W_s - s.rig.H_0 - W_f0

    def residual(V):   # axial balance of the whole string (2.32) with (2.33)-(2.34)
        return excess - (s.pipe.D + K_c) * V - (rho_1 + rho_2) * V / math.hypot(V, R * Om)

    if excess <= 0.0:
        raise ParameterError(
            f"RigInputs.H_0 = {s.rig.H_0!r} N gives a nominal ROP V_0 <= 0 (eq. 2.32): the weight "
            f"on bit W_s - H_0 = {s.pipe.W_s - s.rig.H_0:g} N does not exceed the wear-flat force "
            f"n a sigma l_n = {W_f0:g} N; allowed range [0, {s.pipe.W_s - W_f0:g}) N")
    V_hi = excess / (s.pipe.D + K_c)   # the root without wall friction, an upper bound
    # without wall friction (rho = 0) V_hi is the root itself; rounding may leave its
    # residual a hair above zero, which would break the bracket
    V_0 = V_hi if residual(V_hi) >= 0.0 else brentq(residual, 0.0, V_hi, xtol=1e-16, rtol=1e-15)
    t_n0 = 2.0 * math.pi / (c.n * Om)
    d_n0 = V_0 * t_n0
    W_c0 = c.a * c.zeta_star * rock.epsilon * c.n * d_n0
    T_c0 = 0.5 * c.a ** 2 * rock.epsilon * c.n * d_n0
    T_f0 = f_ratio * W_f0
    slide = math.hypot(V_0, R * Om)
    lT = (-rho_1 * V_0 / slide, -rho_1 * R * Om / slide,
          -rho_2 * V_0 / slide, -rho_2 * R * Om / slide)
    bha = s.bha
    if bha.model == "BM":
        theta = (T_c0 + bha.D_phi * Om + T_f0 - R * lT[1]) / s.pipe.C_p
        return Nominal(V_0, t_n0, d_n0, W_c0, T_c0, W_f0, T_f0, lT, 0.0, theta)
    _, W_bs = weights(s)
    # rows 3 and 2 of (2.5) at rest in the moving frame: torque through the spline T_a,
    # then the spring force F_s on the lower section.
    T_a = T_c0 + bha.D_phi_b * Om + T_f0 - R * lT[1] - R * lT[3]
    F_s = -W_bs + W_c0 + T_a / bha.alpha + W_f0 + R / bha.alpha * lT[1] - lT[2]
    theta = (T_a + bha.D_phi_a * Om) / s.pipe.C_p
    return Nominal(V_0, t_n0, d_n0, W_c0, T_c0, W_f0, T_f0, lT, F_s / bha.K_b, theta)


@dataclass(frozen=True)
class InitialState:
    """Initial state of a run (module doc): q, u as in :mod:`drillcosim.fmus.bha_ast.spatial`, the
    contact forces lam (the first guess of the first contact solve) and the pipe twist."""

    q: np.ndarray
    u: np.ndarray
    lam: np.ndarray
    theta: float


def initial_state(s: SystemParams, nom: Nominal, perturbation: float = PERTURBATION,
                  U_b_start: float = 0.0) -> InitialState:
    """The nominal solution at t = 0 plus the perturbation u = u_b = phi_b = perturbation
    (dimensionless, positions only); the top drive at its nominal angle, so the twist is
    the nominal one less the bit's angular perturbation."""
    dL = perturbation * (table_2_1(s) if len(s.bitrock.layers) == 1 else table_b_1(s))["L_star"]
    Omega_0 = s.rig.Omega_0
    if s.bha.model == "AST":
        q = np.array([U_b_start + nom.s_0 + dL, U_b_start + dL, perturbation])
        u = np.array([nom.V_0, nom.V_0, Omega_0])
        lam = np.array([-nom.W_f0, -nom.T_f0, *nom.lambda_T0])
    else:
        q = np.array([U_b_start + dL, perturbation])
        u = np.array([nom.V_0, Omega_0])
        lam = np.array([-nom.W_f0, -nom.T_f0, *nom.lambda_T0[:2]])
    return InitialState(q, u, lam, nom.theta_0 - perturbation)


@dataclass
class LumpedResult:
    """A run: recorded channels (SI), status, nominal solution, per-layer sums, scales."""

    system: SystemParams
    dt: float
    record: dict
    status: int
    message: str
    nominal: Nominal
    layer_sums: np.ndarray        # (K, len(LAYER_SUMS))
    interfaces: np.ndarray        # L_0..L_K [m]
    U_b_start: float
    L_star: float
    t_star: float
    scales: dict = field(default_factory=dict)
    backward: str = "stop"

    @property
    def ok(self) -> bool:
        return self.status == OK

    @property
    def bounce_steps(self) -> int:
        """Steps in bit bounce: a run stops at the first (status BIT_BOUNCE)."""
        return int(self.status == BIT_BOUNCE)

    @property
    def backward_steps(self) -> int:
        """Steps ending with the bit turning backwards: with ``backward = "stop"`` the run
        stops at the first (status BACKWARD); with "no_cut" the recorded samples with
        Omega_b < 0 (every step when the record stride is 1)."""
        if self.backward == "stop":
            return int(self.status == BACKWARD)
        return int(np.count_nonzero(self.record["Omega_b"] < 0.0))

    @property
    def valid(self) -> bool:
        """Completed with no step in the regimes the laws 2.6 / 4.9 exclude."""
        return self.ok and self.backward_steps == 0

    @property
    def verdict(self) -> str:
        """One line: "valid", or why the run is not."""
        if not self.ok:
            return f"not valid: {_STATUS_TEXT[self.status]}"
        if self.backward_steps:
            return (f"not valid: {self.backward_steps} recorded steps turning backwards "
                    f"(Omega_b < 0, excluded by the laws 2.6 / 4.9; cut-free behind the front)")
        return "valid"

    def dimensionless(self) -> dict:
        """Dimensionless coordinates: tau = t/t*, and

        - the perturbation coordinates of Sec. 2.2.4 (2.28-2.29): u_b = (U_b - U_b0)/L*,
          u = (U - U_0)/L*, phi_b = Phi_b - Phi_b0 with the nominal U_b0 = U_b(0) + V_0 t,
          U_0 = U_b0 + s_0, Phi_b0 = Omega_0 t; and delta_hat = n (d_n - d_n0)/L* (2.35-2.36);
        - the coordinates of Appendix B.1 (B.2-B.6): u_b_abs = U_b/L*, u_abs = U/L*,
          phi_b_abs = Phi_b, delta = n d_n / L*.
        """
        r, nom = self.record, self.nominal
        t = r["t"]
        U_b0 = self.U_b_start + nom.V_0 * t
        n = self.system.bitrock.bit.n
        out = {"tau": t / self.t_star,
               "u_b": (r["U_b"] - U_b0) / self.L_star,
               "phi_b": r["Phi_b"] - self.system.rig.Omega_0 * t,
               "delta_hat": n * (r["d_n"] - nom.d_n0) / self.L_star,
               "u_b_abs": r["U_b"] / self.L_star, "phi_b_abs": r["Phi_b"].copy(),
               "delta": n * r["d_n"] / self.L_star}
        if self.system.bha.model == "AST":
            out["u"] = (r["U"] - U_b0 - nom.s_0) / self.L_star
            out["u_abs"] = r["U"] / self.L_star
        return out


def simulate(s: SystemParams, t_end: float, dt: float = DT, record_every: int = 1,
             perturbation: float = PERTURBATION, U_b_start: float = 0.0,
             capacity: int = 1 << 16,
             backward: str = "stop") -> LumpedResult:
    """Run a chapter-2 or chapter-4 lumped system (presets.chapter2 / chapter4) to t_end.

    ``U_b_start``: depth of the bit's lowest point at t = 0 (negative: start inside the
    first layer, above its lower interface, so that the response settles in homogeneous
    rock before the layers begin, as Sec. 4.3.1 does).  ``record_every``: record every
    so many steps (the per-layer sums and the running integrals are exact at any stride).
    ``backward``: what to do when the bit turns backwards (its angle more than LAG_TOL
    behind the furthest angle reached), which the laws 2.6 / 4.9 exclude: "stop" the run
    with status BACKWARD, or "no_cut": no cutting force and torque while the blades are
    behind the cut front (as the transport model of chapter 5 does), the wear-flat laws
    unchanged; d_n is then the frozen value of the delay model (drillcosim.fmus.bitrock.delay).
    """
    if s.bitrock.doc_model != "delay":
        raise ParameterError(f"BitRockParams.doc_model = {s.bitrock.doc_model!r}: the lumped "
                             f"models use the state-dependent delay; choose 'delay'")
    dt = check_range("dt", dt, 0.0, lo_open=True)
    stride = int(check_range("record_every", record_every, 1))
    check_range("U_b_start", U_b_start)
    check_choice("backward", backward, BACKWARD_MODES)
    nom = nominal_state(s)
    bit, bha, rig = s.bitrock.bit, s.bha, s.rig
    ast = bha.model == "AST"
    W_up, W_bs = weights(s)
    groups = table_2_1(s) if len(s.bitrock.layers) == 1 else table_b_1(s)
    init = initial_state(s, nom, perturbation, U_b_start)
    q, u, lam = init.q, init.u, init.lam
    br = BitRockStepper(s.bitrock, nom.V_0, rig.Omega_0, U_0=U_b_start, backward=backward,
                        capacity=capacity)
    st = BHAStepper(bha, U_b=q[-2], Phi_b=q[-1], V_b=u[-2], Omega_b=u[-1],
                    U_L=q[0] if ast else None, V_L=u[0] if ast else None, W_f=-lam[0],
                    T_f=-lam[1], lam_T=lam[2:], weights=(0.0, W_bs), stabilizer=s.stabilizer)
    W_L0, T_L0 = W_up - rig.H_0 - s.pipe.D * nom.V_0, init.theta * s.pipe.C_p
    pipe = (np.array([s.pipe.C_p, s.pipe.D, W_up]),
            np.array([W_L0, T_L0, T_L0, float(u[0]), init.theta]))

    n_steps = whole_steps("t_end", t_end, dt)
    # channel-major, so that each recorded channel is a contiguous row of rec (returned as
    # views); the kernel writes every column up to the last step it completes
    rec = np.empty((len(CHANNELS), n_steps // stride + 1))
    rec[:, 0] = 0.0
    y = st.y
    rec[:9, 0] = (0.0, y[4], y[2], y[5], y[3], y[6], y[0], y[7], y[1])
    rec[9:27, 0] = (nom.W_c0, nom.T_c0, nom.W_f0, nom.T_f0, nom.W_f0, nom.T_f0 / nom.W_f0,
                    *nom.lambda_T0, nom.d_n0, nom.t_n0, 0.0, 1, bit.b, W_L0, T_L0, 0)
    acc = np.zeros((len(s.bitrock.layers), len(LAYER_SUMS)))
    rig_args = (dt, rig.H_0, rig.Omega_0, br.consts.n, s.stabilizer.R, float(ast))
    status, done = lumped_string_steps(n_steps, stride, rig_args, pipe, br.kernel_args(dt),
                                       st.kernel_args(dt), rec, acc)
    kept = done // stride + 1
    record = {name: rec[i, :kept] for i, name in enumerate(CHANNELS)}
    if status == OK:
        message = f"{_STATUS_TEXT[OK]}: {n_steps} steps of {dt:g} s"
    else:
        h = 0.5 * dt
        t_n, d_n = br.state[5][:2]
        message = (f"stopped at t = {(done + 0.5) * dt:.6g} s: {_STATUS_TEXT[status]}; U_b = "
                   f"{y[4] + h * y[2]:.6g} m, V_b = {y[2]:.6g} m/s, Phi_b = {y[5] + h * y[3]:.6g} "
                   f"rad, Omega_b = {y[3]:.6g} rad/s, d_n = {d_n:.6g} m, t_n = {t_n:.6g} s "
                   f"(the bit at the step's midpoint)")
    form = Formation.from_params(s.bitrock)
    return LumpedResult(s, dt, record, int(status), message, nom, acc, form.interfaces,
                        U_b_start, groups["L_star"], groups["t_star"], groups, backward)
