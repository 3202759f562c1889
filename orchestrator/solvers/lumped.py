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
   (:mod:`drillcosim.fmus.bha_ast.moreau`).

Steps 2-3 and 4 are the kernels of the bit-rock component (:mod:`drillcosim.fmus.bitrock.stepper`:
midpoint sampling, :func:`~drillcosim.fmus.bitrock.stepper.delay_law`) and of the lumped pipe, step 5
the lumped BHA's; the FMU composition (:mod:`drillcosim.systems.lumped`) runs the same
operations in its Gauss-Seidel order pipe -> bit-rock -> BHA (steps 4, 2-3, 5, which do not
depend on each other's results within a step), so the two agree bit for bit at macro step dt.

Nothing is allocated per step: the records, the per-layer sums and the delay ring buffer are
preallocated.  A run stops, keeping the results so far, on bit bounce (d_n < 0 beyond
round-off: the delay model's d_n = U_b(t) - U_b(t - t_n) (2.7) is the rock the previous
blade left only while every blade cuts, so it cannot give the rock a bit in flight left
behind; bounce is modelled with the cut-surface PDE of chapter 5), on a delay history too
short, on a non-converged contact solve or on a non-finite state; the status and a message naming the time and the state are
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
from collections import namedtuple
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from scipy.optimize import brentq

from drillcosim.fmus.bha_ast.kernels import ast_omega_L, ast_phi_L
from drillcosim.fmus.bha_ast.moreau import N_CONSTANTS, bha_constants, bha_matrices, bha_step
from drillcosim.fmus.bha_ast.spatial import disc_radii
from drillcosim.fmus.bitrock.delay import delay_init, delay_step
from drillcosim.fmus.bitrock.formation import ROW_L, Formation
from drillcosim.fmus.bitrock.laws import BIT_N, N_BIT, bit_array, bit_constants
from drillcosim.fmus.bitrock.profile import profile_for
from drillcosim.fmus.bitrock.stepper import BACKWARD_MODES, behind_cut_front, delay_law, in_bounce
from drillcosim.fmus.common.registers import frozen
from drillcosim.fmus.common.substeps import whole_steps
from drillcosim.fmus.common.validation import ParameterError, check_choice, check_range
from drillcosim.fmus.drillpipe.lumped import lumped_pipe_forces, lumped_pipe_twist_step, midpoint_interval
from drillcosim.fmus.rig.kernels import topdrive_steps
from drillcosim.analysis.dimensionless import table_2_1, table_b_1
from drillcosim.cosim.interrupts import interruptible
from drillcosim.cosim.records import run_validity
from drillcosim.presets import SystemParams
from drillcosim.systems.rig import OUTPUTS as RIG_OUTPUTS
from drillcosim.systems.rig import TopDriveArrays, loop_topdrive

DT = 2e-3
"""Default time step [s]: the chapter-2 cycle-averaged ROP and efficiency at 192 kN, 80 rpm
are within 0.5% of their dt = 2.5e-4 values (BM 0.1%, AST 0.4%; at 4e-3 the AST is 1% off),
see tests/lumped/test_lumped_performance.py::test_kpis_converge_in_dt."""

PERTURBATION = 1e-4
"""Initial dimensionless perturbation of u, u_b, phi_b (Secs. 2.3.2-2.3.3)."""

# Status codes of a run.
OK, BIT_BOUNCE, DELAY_SHORT, PROX_FAILED, NON_FINITE, BACKWARD, INTERRUPTED = range(7)
_STATUS_TEXT = {OK: "completed",
                BIT_BOUNCE: "bit bounce (d_n < 0, which the delay model 2.7 does not model)",
                DELAY_SHORT: "delay history too short (raise capacity)",
                PROX_FAILED: "contact solve did not converge", NON_FINITE: "non-finite state",
                BACKWARD: "backward rotation (Omega_b < 0, excluded by the laws 2.6 / 4.9)",
                INTERRUPTED: "interrupted by SIGINT / SIGTERM"}
CHUNK_STEPS = 1 << 16
"""Steps per call of the compiled loop (chosen: ~20-50 ms of wall time, so that SIGINT /
SIGTERM end a run within a chunk, with status INTERRUPTED and the rows so far)."""

# Recorded channels (end of step; step quantities are those held over the step).
CHANNELS = ("t", "U_b", "V_b", "Phi_b", "Omega_b", "U", "V", "Phi", "Omega",
            "W_c", "T_c", "W_f", "T_f", "W_f_max", "f_ratio",
            "lambda_T_a", "lambda_T_t", "lambda_T_ba", "lambda_T_bt",
            "d_n", "t_n", "lag", "k", "Z_b", "W_L", "T_L", "sweeps",
            "int_V_b", "int_T_c", "int_T_f", "int_W_c", "int_W_f", "int_d", "int_P_f",
            "int_T_T", "int_W_fT")
N_CHANNELS = len(CHANNELS)
TOPDRIVE_CHANNELS = RIG_OUTPUTS["topdrive"]
"""Recorded after CHANNELS with a top drive: its outputs (kernels.topdrive_steps' y), named
as the co-simulation records them."""

# Per-layer sums over the steps spent with the bit's lowest point in layer k (column j):
LAYER_SUMS = ("time", "V_b", "T_c", "T_f", "W_c", "W_f", "d", "P_f", "Omega_b", "t_enter")


# Records of a run, built once by :func:`simulate` (numba takes named tuples).  The loop
# unpacks those holding arrays once per chunk and hands the helpers arrays and scalar
# records: an array read from a record inside the loop costs a reference count each time,
# which doubled the step's cost.  The helpers are inlined by numba (inline="always"), so
# the loop compiles as one body; an inlined helper still binds each array argument to a
# variable of its own, with an atomic reference count up and down per call that numba's
# pruning does not always remove (the record row, 8 arrays, cost 70 ns per row so:
# bench/bench_lumped_pieces.py), so the loop writes the row itself.
PipeRecord = namedtuple("PipeRecord", "C_p D W_up H_0 Omega_0")
"""The lumped pipe's constants (lumped_pipe_forces) and the prescribed rig inputs (2.3)."""
BhaRecord = namedtuple("BhaRecord", "ast alpha R c")
"""The lumped BHA: model, spline ratio, stabilizer radius and the constants c of its Moreau
step (drillcosim.fmus.bha_ast.moreau.bha_step), whose matrices K = (Minv, Wc, G) travel
beside it."""
LawRecord = namedtuple("LawRecord", "no_cut rows c tab")
"""delay_law's arguments from ``no_cut`` on: the formation's rows, the bit's constants
(laws.bit_array) and the profile table."""
DelayRecord = namedtuple("DelayRecord", "blade ring_t ring_phi ring_u idx dout")
"""delay_step's blade angle 2 pi / n, ring buffer and pointers, and its output (in place)."""
LoopState = namedtuple("LoopState", "q u lam H gam f carry")
"""The BHA's q, u, lam, work arrays H, gam and input vector f (moreau.bha_step); ``carry``
= (theta, the running integrals of
V_b, T_c, T_f, W_c, W_f, d, P_f, T_T, W_fT), what passes between chunks."""
LoopOutput = namedtuple("LoopOutput", "rec acc stop")
"""The record (channel-major: CHANNELS, then TOPDRIVE_CHANNELS with a top drive), the
per-layer sums (LAYER_SUMS) and the state at a stop."""


@njit(cache=True, inline="always")
def _status(code, d, lag, no_cut):
    """The run's status after delay_step returned ``code`` with d = n d_n and the lag."""
    if code == 1:
        return DELAY_SHORT
    if code == 2:
        return NON_FINITE
    if in_bounce(d):
        return BIT_BOUNCE
    if behind_cut_front(lag) and not no_cut:
        return BACKWARD
    return OK


@njit(cache=True, inline="always")
def _stop(stop, t, U_b, V_b, Phi_b, Omega_b, dout):
    """The state a stopped run reports: time, the bit's position and velocity, d_n, t_n."""
    stop[0], stop[1], stop[2], stop[3], stop[4] = t, U_b, V_b, Phi_b, Omega_b
    stop[5], stop[6] = dout[1], dout[0]


@njit(cache=True, inline="always")
def _finite(q, u):
    finite = True
    for i in range(q.shape[0]):
        finite = finite and np.isfinite(q[i]) and np.isfinite(u[i])
    return finite


@njit(cache=True, inline="always")
def _integrate(acc, sums, s, dt, b, n, d_n, law_out, lam, u, V_b_B, Om_b_B):
    """Step s's share of the per-layer sums (LAYER_SUMS, row k - 1) and of the running
    integrals sums[1:] (``carry``); V_b_B, Om_b_B are the bit's velocities at the step's
    start."""
    ib = u.shape[0] - 2
    W_c, T_c, kk = law_out[0], law_out[1], law_out[4] - 1
    W_f, T_f = -lam[0], -lam[1]
    V_b_mean = 0.5 * (V_b_B + u[ib])
    T_T = -b.R * (lam[3] + (lam[5] if b.ast else 0.0))   # stabilizer torque magnitude
    # axial reaction of the contacts on the bit: wear-flat + the stabilizer acting on
    # U_b (BM: the stabilizer, AST: the one below the tool), W_f + lambda_Tba (2.3.1)
    W_fT = W_f - (lam[4] if b.ast else lam[2])
    P_f = T_f * u[ib + 1]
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
    acc[kk, 8] += dt * 0.5 * (Om_b_B + u[ib + 1])
    sums[1] += dt * V_b_mean
    sums[2] += dt * T_c
    sums[3] += dt * T_f
    sums[4] += dt * W_c
    sums[5] += dt * W_f
    sums[6] += dt * n * d_n
    sums[7] += dt * P_f
    sums[8] += dt * T_T
    sums[9] += dt * W_fT


@njit(cache=True)
def _run(k0, n_steps, dt, stride, pipe, bha, mats, law, delay, td, st, out):
    """Algorithm B.1 in SI units (module docstring) over steps k0 .. k0 + n_steps - 1, a
    chunk of the run, on the records of :func:`simulate` (``mats`` = K = (Minv, Wc, G)); carry
    passes the pipe twist and the running integrals between chunks.  With a top drive (a
    non-empty td.c) each step starts with one step of its controller loaded by the pipe's
    surface torque of the last step, T_0 = T_L = C_p theta (lumped_pipe_surface), and the
    twist steps with its speed: the co-simulation's order (drillcosim.systems.rig).
    Every ``stride`` steps it writes a row of the record: CHANNELS at the end of the step,
    then the top drive's outputs td_y (empty without one); written out here, not in an
    inlined helper, for the cost of binding its arrays (comment above PipeRecord), which
    makes this function longer than the others.  The BHA's and the bit's constant arrays
    are read as tuples (:mod:`drillcosim.fmus.common.registers`).  Returns (status, steps
    done in the run)."""
    q, u, lam, H, gam, f, carry = st
    c = frozen(bha.c, N_CONSTANTS)
    Minv, Wc, G = mats
    no_cut, rows, bit_c, tab = law
    c_bit = frozen(bit_c, N_BIT)
    n = c_bit[BIT_N]
    blade, ring_t, ring_phi, ring_u, idx, dout = delay
    td_s, td_u, td_c, td_y = td
    rec, acc, stop = out
    ib = q.shape[0] - 2            # index of U_b in q (BM 0, AST 1)
    theta, Omega_0 = carry[0], pipe.Omega_0
    for s in range(k0, k0 + n_steps):
        t_M = (s + 0.5) * dt
        U_b_M = q[ib] + 0.5 * dt * u[ib]
        Phi_b_M = q[ib + 1] + 0.5 * dt * u[ib + 1]
        code = delay_step(t_M, Phi_b_M, U_b_M, blade, ring_t, ring_phi, ring_u, idx, dout)
        status = _status(code, n * dout[1], dout[2], no_cut)
        if status != OK:
            _stop(stop, t_M, U_b_M, u[ib], Phi_b_M, u[ib + 1], dout)
            carry[0] = theta
            return status, s
        d_n = dout[1]
        law_out = delay_law(U_b_M, n * d_n, dout[2], no_cut, rows, c_bit, tab)
        Omega_L = ast_omega_L(bha.alpha, u[0], u[1], u[2]) if bha.ast else u[1]
        if td_c.shape[0] > 0:
            td_u[0] = pipe.C_p * theta
            topdrive_steps(1, dt, td_s, td_u, td_c, td_y)
            Omega_0 = td_y[0]
        theta = lumped_pipe_twist_step(midpoint_interval(0.0 if s == 0 else dt, dt), theta,
                                       Omega_0, Omega_L)
        W_L, T_L = lumped_pipe_forces(pipe.C_p, pipe.D, pipe.W_up, pipe.H_0, theta, u[0])
        V_b_B, Om_b_B = u[ib], u[ib + 1]
        # step 5, the Moreau step; the upper weight is in the lumped pipe's W_L (W_a = 0)
        f[0], f[1] = W_L, T_L
        f[2], f[3], f[4], f[5] = law_out[0], law_out[1], law_out[2], law_out[3]
        sweeps, _, ok = bha_step(dt, c, Minv, Wc, G, f, q, u, lam, gam, H)
        if not ok or not _finite(q, u):
            _stop(stop, t_M, q[ib], u[ib], q[ib + 1], u[ib + 1], dout)
            carry[0] = theta
            return (PROX_FAILED if not ok else NON_FINITE), s
        _integrate(acc, carry, s, dt, bha, n, d_n, law_out, lam, u, V_b_B, Om_b_B)
        if (s + 1) % stride == 0:
            r = (s + 1) // stride
            rec[0, r] = (s + 1) * dt
            rec[1, r] = q[ib]
            rec[2, r] = u[ib]
            rec[3, r] = q[ib + 1]
            rec[4, r] = u[ib + 1]
            rec[5, r] = q[0]
            rec[6, r] = u[0]
            rec[7, r] = ast_phi_L(bha.alpha, q[0], q[1], q[2]) if bha.ast else q[1]
            rec[8, r] = ast_omega_L(bha.alpha, u[0], u[1], u[2]) if bha.ast else u[1]
            rec[9, r] = law_out[0]
            rec[10, r] = law_out[1]
            rec[11, r] = -lam[0]
            rec[12, r] = -lam[1]
            rec[13, r] = law_out[2]
            rec[14, r] = law_out[3]
            rec[15, r] = lam[2]
            rec[16, r] = lam[3]
            rec[17, r] = lam[4] if bha.ast else 0.0
            rec[18, r] = lam[5] if bha.ast else 0.0
            rec[19, r] = dout[1]
            rec[20, r] = dout[0]
            rec[21, r] = dout[2]
            rec[22, r] = law_out[4]
            rec[23, r] = law_out[5]
            rec[24, r] = W_L
            rec[25, r] = T_L
            rec[26, r] = sweeps
            for j in range(9):
                rec[27 + j, r] = carry[1 + j]
            for j in range(td_y.shape[0]):
                rec[N_CHANNELS + j, r] = td_y[j]
    carry[0] = theta
    return OK, k0 + n_steps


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
        """:func:`drillcosim.cosim.records.run_validity`: completed (a bounce stops the run)
        with no step turning backwards, unless ``backward = "no_cut"`` models them."""
        return self._validity()[0]

    @property
    def verdict(self) -> str:
        """One line: "valid", or why the run is not
        (:func:`~drillcosim.cosim.records.run_validity`)."""
        return self._validity()[1]

    def _validity(self) -> tuple[bool, str]:
        return run_validity(self.ok, self.bounce_steps, self.backward_steps,
                            len(self.record["Omega_b"]), _STATUS_TEXT[self.status],
                            backward_cut_free=self.backward == "no_cut")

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


def rig_defaults(s: SystemParams, theta_0: float, dt: float) -> tuple[dict, dict]:
    """The TopDrive and Drawworks values the lumped string gives (drillcosim.systems.rig).
    The lumped pipe has no wave impedance; the top drive gets Z = sqrt(C_p I_a), the
    impedance of a uniform pipe with the stiffness C_p and the inertia lumped above the tool
    (for a uniform pipe J G / c_t = sqrt((G J / L) (rho J L))), and omega_s = sqrt(C_p /
    (I_a + I_b)), the string's one torsional mode with the top fixed; its steady start at
    the rig's Omega_0 with the initial surface torque C_p theta_0, and the step dt.  The
    drawworks: W_string = W_s, W_set = W_s - H_0 (the prescribed hook-load)."""
    C_p, bha, W_s, rig = s.pipe.C_p, s.bha, s.pipe.W_s, s.rig
    topdrive = {"Z": math.sqrt(C_p * bha.I_a), "omega_s": math.sqrt(C_p / (bha.I_a + bha.I_b)),
                "dt": dt, "Omega_init": rig.Omega_0, "T0_init": C_p * theta_0,
                "Omega_set": rig.Omega_0}
    drawworks = {"W_string": W_s, "H_max": W_s, "W_set": W_s - rig.H_0, "H_init": rig.H_0,
                 "dt": dt}
    return topdrive, drawworks


def _records(s: SystemParams, dt: float, no_cut: bool):
    """The constant records of a run for step dt: PipeRecord, BhaRecord, the BHA's matrices
(Minv, Wc, G) and LawRecord."""
    bit, bha, R = s.bitrock.bit, s.bha, s.stabilizer.R
    form = Formation.from_params(s.bitrock).arrays()
    rho_1, rho_2 = disc_radii(bha.model, s.stabilizer, bha.g)
    W_up, W_bs = weights(s)
    pipe = PipeRecord(s.pipe.C_p, s.pipe.D, W_up, s.rig.H_0, s.rig.Omega_0)
    contacts = BhaRecord(bha.model == "AST", bha.alpha, R,
                         bha_constants(bha, 0.0, W_bs, (rho_1, rho_2)))
    law = LawRecord(no_cut, form, bit_array(bit), profile_for(bit).table())
    return pipe, contacts, bha_matrices(bha, R, dt), law


def _initial_row(rec, s: SystemParams, nom: Nominal, st: LoopState, td: TopDriveArrays):
    """Row 0 of the record: the initial state with the nominal forces, the top drive's
    initial outputs."""
    q, u, bha = st.q, st.u, s.bha
    Phi_L0 = ast_phi_L(bha.alpha, q[0], q[1], q[2]) if bha.model == "AST" else q[1]
    W_up = weights(s)[0]
    rec[:, 0] = 0.0
    rec[:9, 0] = (0.0, q[-2], u[-2], q[-1], u[-1], q[0], u[0], Phi_L0, s.rig.Omega_0)
    rec[9:27, 0] = (nom.W_c0, nom.T_c0, nom.W_f0, nom.T_f0, nom.W_f0, nom.T_f0 / nom.W_f0,
                    *nom.lambda_T0, nom.d_n0, nom.t_n0, 0.0, 1, s.bitrock.bit.b,
                    W_up - s.rig.H_0 - s.pipe.D * nom.V_0, st.carry[0] * s.pipe.C_p, 0)
    rec[N_CHANNELS:, 0] = td.y


def _message(status: int, n_steps: int, dt: float, done: int, signals, record, stop) -> str:
    if status == OK:
        return f"{_STATUS_TEXT[OK]}: {n_steps} steps of {dt:g} s"
    if status == INTERRUPTED:
        return (f"interrupted by {signals[0]} at t = {done * dt:.6g} s; results kept up to "
                f"t = {record['t'][-1]:.6g} s")
    return (f"stopped at t = {stop[0]:.6g} s: {_STATUS_TEXT[status]}; U_b = {stop[1]:.6g} m, "
            f"V_b = {stop[2]:.6g} m/s, Phi_b = {stop[3]:.6g} rad, Omega_b = {stop[4]:.6g} "
            f"rad/s, d_n = {stop[5]:.6g} m, t_n = {stop[6]:.6g} s")


def simulate(s: SystemParams, t_end: float, dt: float = DT, record_every: int = 1,
             perturbation: float = PERTURBATION, U_b_start: float = 0.0,
             capacity: int = 1 << 16, backward: str = "stop",
             topdrive: dict | None = None) -> LumpedResult:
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
    ``topdrive``: None (the prescribed Omega_0) or TopDrive values (and its input
    Omega_set) over :func:`rig_defaults`, as ``systems.lumped.system_description(...,
    topdrive=...)`` takes them; its step must be dt.  It is recorded as TOPDRIVE_CHANNELS.
    """
    if s.bitrock.doc_model != "delay":
        raise ParameterError(f"BitRockParams.doc_model = {s.bitrock.doc_model!r}: the lumped "
                             f"models use the state-dependent delay; choose 'delay'")
    dt = check_range("dt", dt, 0.0, lo_open=True)
    stride = int(check_range("record_every", record_every, 1))
    check_range("U_b_start", U_b_start)
    check_choice("backward", backward, BACKWARD_MODES)
    nom = nominal_state(s)
    init = initial_state(s, nom, perturbation, U_b_start)
    pipe, bha, mats, law = _records(s, dt, backward == "no_cut")
    td = loop_topdrive(rig_defaults(s, init.theta, dt)[0], topdrive, dt)[0]
    q = init.q.copy()
    st = LoopState(q, init.u.copy(), init.lam.copy(), np.empty(q.shape[0]),
                   np.empty(mats[1].shape[1]), np.zeros(6), np.zeros(10))
    st.carry[0] = init.theta
    delay = DelayRecord(2.0 * math.pi / s.bitrock.bit.n, *(np.empty(int(capacity)) for _ in range(3)),
                        np.zeros(3, dtype=np.int64), np.empty(3))
    delay_init(0.0, 0.0, U_b_start, s.rig.Omega_0, nom.V_0, *delay)
    n_steps = whole_steps("t_end", t_end, dt)
    # channel-major, so that each recorded channel is a contiguous row of rec (returned as
    # views); the kernel writes every column up to the last step it completes
    out = LoopOutput(np.empty((N_CHANNELS + td.y.shape[0], n_steps // stride + 1)),
                     np.zeros((law.rows.shape[1] - 1, len(LAYER_SUMS))), np.zeros(7))
    _initial_row(out.rec, s, nom, st, td)
    status, done, signals = OK, 0, []
    with interruptible(signals):
        while done < n_steps and status == OK and not signals:
            status, done = _run(done, min(CHUNK_STEPS, n_steps - done), dt, stride, pipe, bha,
                                mats, law, delay, td, st, out)
    if signals:
        status = INTERRUPTED
    kept = done // stride + 1
    names = CHANNELS + (TOPDRIVE_CHANNELS if topdrive is not None else ())
    record = {name: out.rec[i, :kept] for i, name in enumerate(names)}
    groups = table_2_1(s) if len(s.bitrock.layers) == 1 else table_b_1(s)
    return LumpedResult(s, dt, record, int(status),
                        _message(status, n_steps, dt, done, signals, record, out.stop), nom,
                        out.acc, law.rows[ROW_L].copy(), U_b_start, groups["L_star"], groups["t_star"],
                        groups, backward)
