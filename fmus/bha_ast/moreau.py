"""The BHA component's step: Moreau's midpoint rule with the wear-flat laws and, as an
option, the stabilizer/borehole friction, for the BM and AST models.

One step (5.36-5.39 / B.34-B.37): q^M = q^B + u^B dt/2; the free velocity
v = u^B + dt M^-1 H(q^M, u^B); the contact forces lam solve every set-valued law at
u^E = v + dt M^-1 W lam (:func:`drillcosim.fmus.bha_ast.spatial.contact_solve`: the
wear-flat laws 5.40-5.41 alone, or together with the stabilizer discs 2.18-2.26);
q^E = q^M + u^E dt/2.  The stabilizer is off when its disc radii are zero (Theta = 0,
or chapter 5, which has none): the solve is then the wear-flat prox alone.

Coordinates: BM q = [U_b, Phi_b] (5.18 / 2.3); AST q = [U_L, U_b, Phi_b] (5.22 / 2.5),
Phi_L and Omega_L from the spline (5.24, 5.46).  lam = [lambda_a, lambda_t, lambda_T_a,
lambda_T_t(, lambda_T_ba, lambda_T_bt)] (:mod:`drillcosim.fmus.bha_ast.spatial`).

Packed arguments, built once by :class:`drillcosim.fmus.bha_ast.stepper.BHAStepper`:
``K = (c, Minv, G)``, the constants c (layout below), the AST inverse mass matrix and the
Delassus matrix G = dt W^T M^-1 W of the step dt; ``S = (q, u, lam, saved, gam, used)``,
the state, the state at the start of the last step tried, work space and the W_L, T_L of
the last step tried; ``f = (W_L, T_L, W_c, T_c, W_f_max, f_ratio)``, the inputs held over
the step.

Roundings.  M^-1 is applied in one of two roundings of the same products: chapter 5 with
the Delassus entries (dt H / M, (dt / M) lambda, as 5.36-5.39 write it), the lumped models
(constant STAB) with the inverse mass matrix on the generalized forces (dt (M^-1 H), as
Algorithm B.1 writes it).  They agree to round-off (tests/lumped/test_spatial.py), but
stick-slip runs amplify round-off, and runs of each family that the tests compare with the
thesis (the chapter-4 AST harmonic, the chapter-5 wave coupling at 20 ms macro steps)
change with it; so each family keeps the rounding it was validated with.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kernels import ast_inverse_mass, ast_omega_L, ast_phi_L, wearflat_prox
from .spatial import MAX_SWEEPS, ast_contact_directions, contact_solve, delassus

# Layout of the constants c.  W_A: weight on the upper section (AST) or on the whole BHA
# (BM); chapter 5 M_a g or M g, the lumped models 0 (their pipe's W_L carries it).  W_B:
# AST, weight on the section below the tool (M_b g; lumped W_bs).  WAVE: 1 if W_L, T_L
# close the pipe's transmission line at every step (impedances Z_A, Z_T), else 0.
# STAB: 1 for the lumped models, which carry the stabilizer contacts (friction off when
# their disc radii RHO_1, RHO_2 are zero), 0 for chapter 5 (module doc, Roundings).
(ALPHA, K_B, D_B, D_PHI_A, D_PHI_B, W_A, W_B, M, I, D_PHI, R, RHO_1, RHO_2, TOL, MAX_ITER,
 SWEEPS, Z_A, Z_T, WAVE, STAB) = range(20)
N_CONSTANTS = 20


STEP_OK, STEP_BAD_INPUT, STEP_NOT_CONVERGED, STEP_NON_FINITE = 0, 1, 2, 3
"""Status codes of :func:`bha_step`."""

N_CONTRACT = 10
"""Outputs every BHA has (:func:`bha_outputs`); then prox_iter (chapter 5) or the four
stabilizer forces and the sweeps (lumped, with the stabilizer)."""


def bha_constants(p, *, W_a: float, W_b: float, stabilizer=None) -> np.ndarray:
    """The constants c of a :class:`~drillcosim.fmus.bha_ast.params.BHAParams` ``p`` (module
    doc), force coupling.  ``stabilizer``: None (chapter 5) or (R, rho_1, rho_2), the
    stabilizer radius and the disc radii of its friction (0: off).
    """
    c = np.zeros(N_CONSTANTS)
    c[[ALPHA, K_B, D_B, D_PHI_A, D_PHI_B, M, I, D_PHI]] = (
        p.alpha, p.K_b, p.D_b, p.D_phi_a, p.D_phi_b, p.M, p.I, p.D_phi)
    c[[W_A, W_B]] = W_a, W_b
    if stabilizer is not None:
        c[[STAB, R, RHO_1, RHO_2]] = 1.0, *stabilizer
    c[[TOL, MAX_ITER, SWEEPS]] = p.prox_tol, p.prox_max_iter, MAX_SWEEPS
    return c


def bha_matrices(ast: bool, c: np.ndarray, p, dt: float):
    """(Minv, G) of the step dt: the inverse mass matrix (BM: diag(1/M, 1/I) in the upper
    left corner) and the Delassus matrix of the contacts (4 x 4 BM, 6 x 6 AST), BM in the
    family's rounding (module doc, Roundings)."""
    Minv = np.zeros((3, 3))
    if ast:
        ast_inverse_mass(p.M_a, p.I_a, p.M_b, p.I_b, p.alpha, Minv)
        Wc = np.empty((3, 6))
        ast_contact_directions(c[R], c[ALPHA], Wc)
        G = np.empty((6, 6))
        delassus(dt, Minv, Wc, G)
        return Minv, G
    Minv[0, 0], Minv[1, 1] = 1.0 / c[M], 1.0 / c[I]
    if c[STAB] == 0.0:
        return Minv, bm_delassus(dt, c[M], c[I], c[R])
    Wc = np.array([[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, c[R]]])    # (2.3)
    G = np.empty((4, 4))
    delassus(dt, Minv[:2, :2].copy(), Wc, G)
    return Minv, G


def bm_delassus(dt: float, M: float, I: float, R: float) -> np.ndarray:
    """G = dt W^T M^-1 W of the BM contacts, W = [[1, 0, 1, 0], [0, 1, 0, R]] (2.3),
    M = diag(M, I), in chapter 5's rounding dt / M (module doc, Roundings)."""
    G = np.zeros((4, 4))
    G[0, 0] = G[0, 2] = G[2, 0] = G[2, 2] = dt / M
    G[1, 1] = dt / I
    G[1, 3] = G[3, 1] = R * dt / I
    G[3, 3] = R * R * dt / I
    return G


@njit(cache=True, inline="always")
def _wearflat(c, G, W_f_max, f_ratio, lam, v_a, v_t):
    """Chapter 5's contact forces: the wear-flat prox alone (5.40) at the free bit velocity
    (v_a, v_t); (1 sweep, prox iterations, converged)."""
    n_iter, ok = wearflat_prox(v_a, v_t, G[0, 0], G[0, 1], G[1, 1], W_f_max, f_ratio, c[TOL],
                               int(c[MAX_ITER]), lam)
    return 1, n_iter, ok


@njit(cache=True, inline="always")
def _contact_solve(c, G, W_f_max, f_ratio, lam, gam):
    """The lumped models' contact forces: every law of the step at the contact velocities
    gam (:func:`~drillcosim.fmus.bha_ast.spatial.contact_solve`); (sweeps, prox iterations,
    converged)."""
    return contact_solve(gam, G, W_f_max, f_ratio, c[RHO_1], c[RHO_2], c[TOL],
                         int(c[MAX_ITER]), int(c[SWEEPS]), lam)


@njit(cache=True, inline="always")
def bm_step(lumped, dt, c, Minv, G, f, q, u, lam, gam):
    """One Moreau midpoint step of the BM model, eqs. (5.36)-(5.38) with (5.18) / (2.2)-(2.3).

    H = [W_L + W_A - W_c, T_L - T_c - D_phi Omega_b]; the wear-flat acts on [V_b, Omega_b],
    the stabilizer disc on [V_b, R Omega_b]; M^-1 in the family's rounding (module doc,
    Roundings).
    Returns (sweeps, prox iterations, converged).
    """
    W_L, T_L, W_c, T_c, W_f_max, f_ratio = f
    h = 0.5 * dt
    U_b_M = q[0] + h * u[0]
    Phi_b_M = q[1] + h * u[1]
    H0 = W_L + c[W_A] - W_c
    H1 = T_L - T_c - c[D_PHI] * u[1]
    if lumped:
        v_a = u[0] + dt * (Minv[0, 0] * H0)
        v_t = u[1] + dt * (Minv[1, 1] * H1)
    else:
        v_a = u[0] + dt * H0 / c[M]
        v_t = u[1] + dt * H1 / c[I]
    if lumped:
        gam[0] = v_a
        gam[1] = v_t
        gam[2] = v_a
        gam[3] = c[R] * v_t
        sweeps, n_iter, ok = _contact_solve(c, G, W_f_max, f_ratio, lam, gam)
        u[0] = v_a + dt * (Minv[0, 0] * (lam[0] + lam[2]))
        u[1] = v_t + dt * (Minv[1, 1] * (lam[1] + c[R] * lam[3]))
    else:
        sweeps, n_iter, ok = _wearflat(c, G, W_f_max, f_ratio, lam, v_a, v_t)
        u[0] = v_a + G[0, 0] * lam[0]
        u[1] = v_t + G[1, 1] * lam[1]
    q[0] = U_b_M + h * u[0]
    q[1] = Phi_b_M + h * u[1]
    return sweeps, n_iter, ok


@njit(cache=True, inline="always")
def ast_forces(c, f, s, V_L, V_b, Omega_b):
    """Generalized forces H(q^M, u^B) of the AST model, eqs. (5.22b) / (2.5) / (4.38b).

    F_s = K_b s + D_b (V_L - V_b) is the spring-damper force at the compression s = U_L - U_b
    and T_a = T_L - D_phi_a Omega_L the torque on the upper section, Omega_L from (5.46):
    H = [-F_s + W_L + W_A + T_a/alpha, F_s + W_B - W_c - T_a/alpha, T_a - T_c - D_phi_b Omega_b]
    with the section weights W_A, W_B of the constants c and f = (W_L, T_L, W_c, T_c, ...).
    """
    W_L, T_L, W_c, T_c = f[0], f[1], f[2], f[3]
    alpha = c[ALPHA]
    F_s = c[K_B] * s + c[D_B] * (V_L - V_b)
    T_a = T_L - c[D_PHI_A] * ast_omega_L(alpha, V_L, V_b, Omega_b)
    return (-F_s + W_L + c[W_A] + T_a / alpha, F_s + c[W_B] - W_c - T_a / alpha,
            T_a - T_c - c[D_PHI_B] * Omega_b)


@njit(cache=True, inline="always")
def ast_step(lumped, dt, c, Minv, G, f, q, u, lam, gam):
    """One Moreau midpoint step of the AST model, eqs. (5.36)-(5.39) with (5.22) / (2.4)-(2.5).

    H from :func:`ast_forces` (5.22b / 2.5 / 4.38b).  The
    generalized contact force F = W lam (2.5): wear-flat on U_b, Phi_b; the upper disc on
    U and, through the spline, R [1/alpha, -1/alpha, 1]; the lower disc on U_b, R Phi_b.
    M^-1 in the family's rounding (module doc, Roundings; chapter 5: the bit's rows of u^E
    with the Delassus entries G[0:2, 0:2] = dt Minv[1:, 1:]).  Returns (sweeps, prox
    iterations, converged).
    """
    W_f_max, f_ratio = f[4], f[5]
    h = 0.5 * dt
    U_L_M = q[0] + h * u[0]
    U_b_M = q[1] + h * u[1]
    Phi_b_M = q[2] + h * u[2]
    H0, H1, H2 = ast_forces(c, f, U_L_M - U_b_M, u[0], u[1], u[2])
    v_L = u[0] + dt * (Minv[0, 0] * H0 + Minv[0, 1] * H1 + Minv[0, 2] * H2)
    v_a = u[1] + dt * (Minv[1, 0] * H0 + Minv[1, 1] * H1 + Minv[1, 2] * H2)
    v_t = u[2] + dt * (Minv[2, 0] * H0 + Minv[2, 1] * H1 + Minv[2, 2] * H2)
    if lumped:
        R_ = c[R]
        k = R_ / c[ALPHA]
        gam[0] = v_a
        gam[1] = v_t
        gam[2] = v_L
        gam[3] = k * v_L - k * v_a + R_ * v_t
        gam[4] = v_a
        gam[5] = R_ * v_t
        sweeps, n_iter, ok = _contact_solve(c, G, W_f_max, f_ratio, lam, gam)
        F0 = lam[2] + k * lam[3]
        F1 = lam[0] - k * lam[3] + lam[4]
        F2 = lam[1] + R_ * lam[3] + R_ * lam[5]
        u[0] = v_L + dt * (Minv[0, 0] * F0 + Minv[0, 1] * F1 + Minv[0, 2] * F2)
        u[1] = v_a + dt * (Minv[1, 0] * F0 + Minv[1, 1] * F1 + Minv[1, 2] * F2)
        u[2] = v_t + dt * (Minv[2, 0] * F0 + Minv[2, 1] * F1 + Minv[2, 2] * F2)
    else:
        sweeps, n_iter, ok = _wearflat(c, G, W_f_max, f_ratio, lam, v_a, v_t)
        u[0] = v_L + dt * (Minv[0, 1] * lam[0] + Minv[0, 2] * lam[1])
        u[1] = v_a + G[0, 0] * lam[0] + G[0, 1] * lam[1]
        u[2] = v_t + G[0, 1] * lam[0] + G[1, 1] * lam[1]
    q[0] = U_L_M + h * u[0]
    q[1] = U_b_M + h * u[1]
    q[2] = Phi_b_M + h * u[2]
    return sweeps, n_iter, ok


@njit(cache=True, inline="always")
def bha_step(lumped, dt, c, Minv, G, q, u, lam, saved, gam, used, f):
    """One step of the BHA component: checks of the inputs f, the model's Moreau step,
    checks of the new state.  Returns (status, sweeps, prox iterations).

    STEP_BAD_INPUT: an input not finite, dt <= 0, W_f_max < 0 or f_ratio < 0 (nothing
    changed); STEP_NOT_CONVERGED: the contact solve; STEP_NON_FINITE: the new state.  The
    state at the start of the step is kept in ``saved`` (rows q, u, lam) to undo it.  The
    arrays of K and S (module doc) come one by one: taken from a tuple inside a stepping
    loop, each would cost a reference count per step (~10 ns each, as much as the step).
    ``lumped`` (c[STAB]) is a constant at each call, so that the other family's code is
    pruned from the caller's loop.
    """
    W_L, T_L, W_c, T_c, W_f_max, f_ratio = f
    used[0] = W_L
    used[1] = T_L
    # one sum is finite iff every term is (an overflow to inf also lands in the check)
    if not (math.isfinite(dt + W_L + T_L + W_c + T_c + W_f_max + f_ratio) and dt > 0.0
            and W_f_max >= 0.0 and f_ratio >= 0.0):
        return STEP_BAD_INPUT, 0, 0
    nq = q.shape[0]
    for i in range(nq):
        saved[0, i] = q[i]
        saved[1, i] = u[i]
    for i in range(lam.shape[0]):
        saved[2, i] = lam[i]
    if nq == 3:
        sweeps, n_iter, ok = ast_step(lumped, dt, c, Minv, G, f, q, u, lam, gam)
    else:
        sweeps, n_iter, ok = bm_step(lumped, dt, c, Minv, G, f, q, u, lam, gam)
    if not ok:
        return STEP_NOT_CONVERGED, sweeps, n_iter
    if not math.isfinite(q[0] + q[1] + q[nq - 1] + u[0] + u[1] + u[nq - 1]):
        return STEP_NON_FINITE, sweeps, n_iter
    return STEP_OK, sweeps, n_iter


@njit(cache=True, inline="always")
def interface_omega(c, u):
    """Angular velocity at the pipe interface: Omega_L (5.46) for AST, Omega_b for BM."""
    return ast_omega_L(c[ALPHA], u[0], u[1], u[2]) if u.shape[0] == 3 else u[1]


@njit(cache=True, inline="always")
def bha_outputs(c, q, u, lam, sweeps, n_iter, y):
    """y = (V_L, Omega_L, V_b, Omega_b, U_b, Phi_b, U_L, Phi_L, W_f, T_f, ...) of the state:
    interface velocities (5.42 / 5.45a, 5.46) and positions (5.19 / 5.24), bit kinematics,
    W_f = -lambda_a, T_f = -lambda_t; then y[10] = n_iter (11 outputs, chapter 5) or
    y[10:14] = the stabilizer forces, y[14] = sweeps (15 outputs, lumped)."""
    ast = q.shape[0] == 3
    i_b = 1 if ast else 0
    alpha = c[ALPHA]
    y[0] = u[0]
    y[1] = interface_omega(c, u)
    y[2] = u[i_b]
    y[3] = u[i_b + 1]
    y[4] = q[i_b]
    y[5] = q[i_b + 1]
    y[6] = q[0]
    y[7] = ast_phi_L(alpha, q[0], q[1], q[2]) if ast else q[1]
    y[8] = -lam[0]
    y[9] = -lam[1]
    if y.shape[0] == N_CONTRACT + 1:
        y[10] = n_iter
    else:
        y[10] = lam[2]
        y[11] = lam[3]
        y[12] = lam[4] if ast else 0.0
        y[13] = lam[5] if ast else 0.0
        y[14] = sweeps


@njit(cache=True)
def bha_steps(m, dt, inp, K, S, y):
    """m steps of :func:`bha_step` with inp = (W_L, T_L, W_c, T_c, W_f_max, f_ratio[,
    alpha_a_L, alpha_t_L]) held, then y by :func:`bha_outputs`.

    With the wave coupling (c[WAVE]) the interface force and torque close the pipe's
    transmission line at every step with the current velocities, W_L = Z_a (alpha_a_L -
    V_L), T_L = Z_t (alpha_t_L - Omega_L) (5.26-5.27, 5.43).  Returns (steps done, status,
    sweeps, prox iterations) of the last step tried; a failed step is step done + 1 and
    the state is left as it ends (``saved`` holds its start).
    """
    c, Minv, G = K
    q, u, lam, saved, gam, used = S
    W_L, T_L = inp[0], inp[1]
    status, sweeps, n_iter = STEP_OK, 0, 0
    done = 0
    while done < m:
        if c[WAVE] != 0.0:
            W_L = c[Z_A] * (inp[6] - u[0])
            T_L = c[Z_T] * (inp[7] - interface_omega(c, u))
        f = (W_L, T_L, inp[2], inp[3], inp[4], inp[5])
        if c[STAB] != 0.0:
            status, sweeps, n_iter = bha_step(True, dt, c, Minv, G, q, u, lam, saved, gam,
                                              used, f)
        else:
            status, sweeps, n_iter = bha_step(False, dt, c, Minv, G, q, u, lam, saved, gam,
                                              used, f)
        if status != STEP_OK:
            break
        done += 1
    bha_outputs(c, q, u, lam, sweeps, n_iter, y)
    return done, status, sweeps, n_iter
