"""The BHA's time step: Moreau's midpoint rule for the BM and AST models with the wear-flat
laws and, as an option, the stabilizer/borehole friction; one implementation for the
chapter-5 BHA (:mod:`drillcosim.fmus.bha_ast.slave`), the lumped BHA of chapters 2/4
(:mod:`drillcosim.fmus.bha_ast.lumped_slave`) and both monolithic solvers.

One step (5.36-5.39 / Algorithm B.1, B.34-B.37):

    q^M = q^B + u^B dt/2,   v = u^B + dt M^-1 H(q^M, u^B),
    u^E = v + dt M^-1 W lam,   q^E = q^M + u^E dt/2,

with lam solving every set-valued law at u^E: the wear-flat reactions (5.40-5.41,
2.11-2.17) alone, by :func:`drillcosim.fmus.bha_ast.kernels.wearflat_prox`, or together
with the stabilizer discs (2.18-2.26) by :func:`drillcosim.fmus.bha_ast.spatial.contact_solve`.
The stabilizer is off when both disc radii are zero (chapter 5 has none; chapters 2/4 at
Theta = 0): lam[2:] then stays zero and the step is the wear-flat step of chapter 5.

Coordinates: BM q = [U_b, Phi_b] (5.18 / 2.3); AST q = [U_L, U_b, Phi_b] (5.22 / 2.5),
Phi_L and Omega_L from the spline (5.24, 5.46).  lam = [lambda_a, lambda_t, lambda_T_a,
lambda_T_t(, lambda_T_ba, lambda_T_bt)], the contact directions W the columns of Wc
(:mod:`drillcosim.fmus.bha_ast.spatial`).  M^-1 is applied to the generalized forces,
dt (M^-1 H) and dt (M^-1 W lam), as Algorithm B.1 writes it.

Packed arguments, built once by the caller (:func:`bha_constants`, :func:`bha_matrices`):
``c`` the constants (layout below), ``K = (Minv, Wc, G)`` the inverse mass matrix, the
contact directions and the Delassus matrix G = dt Wc^T M^-1 Wc of the step dt,
``f = (W_L, T_L, W_c, T_c, W_f_max, f_ratio)`` the inputs held over the step and
``S = (q, u, lam, gam, H)`` the state and two work arrays.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kernels import ast_forces, ast_inverse_mass, ast_omega_L, ast_phi_L, wearflat_prox
from .spatial import (MAX_SWEEPS, ast_contact_directions, bm_contact_directions, contact_solve,
                      delassus)

# Layout of the constants c.  W_A: the weight the BHA carries on the section the pipe joins
# (AST: above the tool; BM: the whole BHA), W_B: AST, on the section below the tool
# (docs/architecture.md, "Interface convention").  RHO_1, RHO_2: disc radii of the
# stabilizer friction (2.18, 2.22-2.23), 0 = off.  WAVE: 1 if W_L, T_L close the pipe's
# transmission line at every step with the impedances Z_A, Z_T (:func:`bha_steps`).
(ALPHA, K_B, D_B, D_PHI_A, D_PHI_B, D_PHI, W_A, W_B, RHO_1, RHO_2, TOL, MAX_ITER,
 SWEEPS, WAVE, Z_A, Z_T) = range(16)
N_CONSTANTS = 16

STEP_OK, STEP_BAD_INPUT, STEP_NOT_CONVERGED, STEP_NON_FINITE = 0, 1, 2, 3
"""Status codes of :func:`bha_steps`."""

N_OUTPUTS = 16
"""Length of the output vector of :func:`bha_outputs`: the BHA contract (10), the prox
iterations, the four stabilizer forces and the contact-solve sweeps of the last step."""


def bha_constants(p, W_a: float, W_b: float, rho: tuple[float, float] = (0.0, 0.0),
                  wave: tuple[float, float] | None = None) -> np.ndarray:
    """The constants c of a :class:`~drillcosim.fmus.bha_ast.params.BHAParams` ``p``: the
    weights W_a, W_b the BHA carries, the disc radii ``rho`` of the stabilizer friction
    (:func:`drillcosim.fmus.bha_ast.spatial.disc_radii`; zeros: none) and, for the wave
    coupling, the pipe's impedances ``wave = (Z_a, Z_t)``."""
    c = np.zeros(N_CONSTANTS)
    c[[ALPHA, K_B, D_B, D_PHI_A, D_PHI_B, D_PHI]] = (p.alpha, p.K_b, p.D_b, p.D_phi_a,
                                                     p.D_phi_b, p.D_phi)
    c[[W_A, W_B, RHO_1, RHO_2]] = W_a, W_b, *rho
    c[[TOL, MAX_ITER, SWEEPS]] = p.prox_tol, p.prox_max_iter, MAX_SWEEPS
    if wave is not None:
        c[[WAVE, Z_A, Z_T]] = 1.0, *wave
    return c


def bha_matrices(p, R: float, dt: float):
    """K = (Minv, Wc, G) of the BM or AST model of ``p`` for the step dt, with the
    stabilizer radius R in the disc directions (2.3 / 2.5)."""
    if p.model == "BM":
        Minv = np.diag([1.0 / p.M, 1.0 / p.I])
        Wc = np.empty((2, 4))
        bm_contact_directions(R, Wc)
    else:
        Minv = np.empty((3, 3))
        ast_inverse_mass(p.M_a, p.I_a, p.M_b, p.I_b, p.alpha, Minv)
        Wc = np.empty((3, 6))
        ast_contact_directions(R, p.alpha, Wc)
    G = np.empty((Wc.shape[1], Wc.shape[1]))
    delassus(dt, Minv, Wc, G)
    return Minv, Wc, G


@njit(cache=True)
def ast_constants(c):
    """The AST's constants in c as :func:`drillcosim.fmus.bha_ast.kernels.ast_forces` takes
    them: (alpha, K_b, D_b, D_phi_a, D_phi_b, W_a, W_b)."""
    return c[ALPHA], c[K_B], c[D_B], c[D_PHI_A], c[D_PHI_B], c[W_A], c[W_B]


@njit(cache=True, inline="always")
def add_impulse(dt, Minv, F, u):
    """u <- u + dt M^-1 F for 2 or 3 coordinates, the sums in the order of the matrix
    product's rows."""
    if u.shape[0] == 2:
        u[0] += dt * (Minv[0, 0] * F[0] + Minv[0, 1] * F[1])
        u[1] += dt * (Minv[1, 0] * F[0] + Minv[1, 1] * F[1])
    else:
        u[0] += dt * (Minv[0, 0] * F[0] + Minv[0, 1] * F[1] + Minv[0, 2] * F[2])
        u[1] += dt * (Minv[1, 0] * F[0] + Minv[1, 1] * F[1] + Minv[1, 2] * F[2])
        u[2] += dt * (Minv[2, 0] * F[0] + Minv[2, 1] * F[1] + Minv[2, 2] * F[2])


@njit(cache=True, inline="always")
def contact_update(dt, c, Minv, Wc, G, W_f_max, f_ratio, u, lam, gam, H):
    """u^B + dt M^-1 H in u -> u^E with all contacts solved together
    (:func:`drillcosim.fmus.bha_ast.spatial.contact_solve`; H is overwritten with W lam,
    gam is work space).  Returns (sweeps, prox iterations, converged)."""
    ndof, nc = Wc.shape
    for i in range(nc):
        s = 0.0
        for a in range(ndof):
            s += Wc[a, i] * u[a]
        gam[i] = s
    sweeps, n_iter, ok = contact_solve(gam, G, W_f_max, f_ratio, c[RHO_1], c[RHO_2], c[TOL],
                                       int(c[MAX_ITER]), int(c[SWEEPS]), lam)
    for b in range(ndof):
        s = 0.0
        for i in range(nc):
            s += Wc[b, i] * lam[i]
        H[b] = s
    add_impulse(dt, Minv, H, u)
    return sweeps, n_iter, ok


@njit(cache=True, inline="always")
def bm_step(dt, c, Minv, G, f, q, u, lam):
    """One Moreau midpoint step (module doc) of the BM without the stabilizer friction,
    H(q^M, u^B) = [W_L + W_A - W_c, T_L - T_c - D_phi Omega_b] (5.18b / 2.3).  The
    wear-flat reactions act on [V_b, Omega_b] = u (W the identity): the matrix products
    are written out, the same sums as over the zero entries of the stabilizer's columns.
    Returns (prox iterations, converged)."""
    h = 0.5 * dt
    q[0] += h * u[0]
    q[1] += h * u[1]
    H0 = f[0] + c[W_A] - f[2]
    H1 = f[1] - f[3] - c[D_PHI] * u[1]
    v0 = u[0] + dt * (Minv[0, 0] * H0 + Minv[0, 1] * H1)
    v1 = u[1] + dt * (Minv[1, 0] * H0 + Minv[1, 1] * H1)
    n_iter, ok = wearflat_prox(v0, v1, G[0, 0], G[0, 1], G[1, 1], f[4], f[5], c[TOL],
                               int(c[MAX_ITER]), lam)
    l0, l1 = lam[0], lam[1]
    u[0] = v0 + dt * (Minv[0, 0] * l0 + Minv[0, 1] * l1)
    u[1] = v1 + dt * (Minv[1, 0] * l0 + Minv[1, 1] * l1)
    q[0] += h * u[0]
    q[1] += h * u[1]
    return n_iter, ok


@njit(cache=True, inline="always")
def ast_step(dt, c, Minv, G, f, q, u, lam):
    """One Moreau midpoint step (module doc) of the AST without the stabilizer friction,
    H(q^M, u^B) from :func:`drillcosim.fmus.bha_ast.kernels.ast_forces` (5.22b / 2.5); the
    wear-flat reactions act on the rows [V_b, Omega_b] = u[1:] (W = [[0, 0], [1, 0],
    [0, 1]]), written out as in :func:`bm_step`.  Returns (prox iterations, converged)."""
    h = 0.5 * dt
    q[0] += h * u[0]
    q[1] += h * u[1]
    q[2] += h * u[2]
    H0, H1, H2 = ast_forces(ast_constants(c), (f[0], f[1], f[2], f[3]),
                            (q[0] - q[1], u[0], u[1], u[2]))
    v0 = u[0] + dt * (Minv[0, 0] * H0 + Minv[0, 1] * H1 + Minv[0, 2] * H2)
    v1 = u[1] + dt * (Minv[1, 0] * H0 + Minv[1, 1] * H1 + Minv[1, 2] * H2)
    v2 = u[2] + dt * (Minv[2, 0] * H0 + Minv[2, 1] * H1 + Minv[2, 2] * H2)
    n_iter, ok = wearflat_prox(v1, v2, G[0, 0], G[0, 1], G[1, 1], f[4], f[5], c[TOL],
                               int(c[MAX_ITER]), lam)
    l0, l1 = lam[0], lam[1]
    u[0] = v0 + dt * (Minv[0, 1] * l0 + Minv[0, 2] * l1)
    u[1] = v1 + dt * (Minv[1, 1] * l0 + Minv[1, 2] * l1)
    u[2] = v2 + dt * (Minv[2, 1] * l0 + Minv[2, 2] * l1)
    q[0] += h * u[0]
    q[1] += h * u[1]
    q[2] += h * u[2]
    return n_iter, ok


@njit(cache=True, inline="always")
def wearflat_step(dt, c, Minv, G, f, q, u, lam):
    """The step without the stabilizer friction: :func:`bm_step` for len(q) = 2, else
    :func:`ast_step` (chapter 5, whose BHA has no stabilizer, calls this directly: a loop
    that also carries the disc branch of :func:`bha_step` runs about half as fast)."""
    if q.shape[0] == 2:
        return bm_step(dt, c, Minv, G, f, q, u, lam)
    return ast_step(dt, c, Minv, G, f, q, u, lam)


@njit(cache=True, inline="always")
def disc_step(dt, c, Minv, Wc, G, f, q, u, lam, gam, H):
    """One Moreau midpoint step with the stabilizer friction on: the free velocity of
    H(q^M, u^B) (as :func:`bm_step` / :func:`ast_step`), then every contact solved together
    (:func:`contact_update`).  Inlined into the caller: as a separate numba function called
    per step it made the chapter-2 step with the discs 1.2 times slower
    (bench/bench_lumped_pieces.py); the contact solve it calls is not inlined (see
    :mod:`drillcosim.fmus.bha_ast.spatial`).  Returns (sweeps, prox iterations, converged)."""
    nq = q.shape[0]
    h = 0.5 * dt
    for i in range(nq):
        q[i] += h * u[i]
    if nq == 2:
        H[0] = f[0] + c[W_A] - f[2]
        H[1] = f[1] - f[3] - c[D_PHI] * u[1]
    else:
        H[0], H[1], H[2] = ast_forces(ast_constants(c), (f[0], f[1], f[2], f[3]),
                                      (q[0] - q[1], u[0], u[1], u[2]))
    add_impulse(dt, Minv, H, u)
    sweeps, n_iter, ok = contact_update(dt, c, Minv, Wc, G, f[4], f[5], u, lam, gam, H)
    for i in range(nq):
        q[i] += h * u[i]
    return sweeps, n_iter, ok


@njit(cache=True, inline="always")
def bha_step(dt, c, Minv, Wc, G, f, q, u, lam, gam, H):
    """One Moreau midpoint step (module doc): :func:`disc_step` with the stabilizer
    friction on (a disc radius > 0), else :func:`wearflat_step` (lam[2:] stays 0).  K =
    (Minv, Wc, G) and S = (q, u, lam, gam, H) come unpacked (a loop unpacks them once:
    taking an array out of a tuple costs a reference count).  Returns (sweeps, prox
    iterations, converged)."""
    if c[RHO_1] > 0.0 or c[RHO_2] > 0.0:
        return disc_step(dt, c, Minv, Wc, G, f, q, u, lam, gam, H)
    n_iter, ok = wearflat_step(dt, c, Minv, G, f, q, u, lam)
    return 1, n_iter, ok


@njit(cache=True, inline="always")
def interface_omega(c, u):
    """Omega_L: the spline's (5.46) for the AST, Omega_b for the rigid BM (5.19)."""
    if u.shape[0] == 3:
        return ast_omega_L(c[ALPHA], u[0], u[1], u[2])
    return u[1]


@njit(cache=True)
def bha_outputs(c, q, u, lam, sweeps, n_iter, y):
    """y = (V_L, Omega_L, V_b, Omega_b, U_b, Phi_b, U_L, Phi_L, W_f, T_f, n_iter, lambda_T_a,
    lambda_T_t, lambda_T_ba, lambda_T_bt, sweeps) of the state: interface velocities (5.42 /
    5.45a, 5.46) and positions (5.19 / 5.24), bit kinematics, realized wear-flat force and
    torque W_f = -lambda_a, T_f = -lambda_t, the stabilizer forces (2.21-2.24; BM has no
    lower one) and the last step's solver counts."""
    ast = q.shape[0] == 3
    i_b = 1 if ast else 0
    y[0] = u[0]
    y[1] = interface_omega(c, u)
    y[2] = u[i_b]
    y[3] = u[i_b + 1]
    y[4] = q[i_b]
    y[5] = q[i_b + 1]
    y[6] = q[0]
    y[7] = ast_phi_L(c[ALPHA], q[0], q[1], q[2]) if ast else q[1]
    y[8] = -lam[0]
    y[9] = -lam[1]
    y[10] = n_iter
    y[11] = lam[2]
    y[12] = lam[3]
    y[13] = lam[4] if ast else 0.0
    y[14] = lam[5] if ast else 0.0
    y[15] = sweeps


@njit(cache=True)
def bha_steps(m, dt, c, K, inp, S, saved, y):
    """m steps of :func:`bha_step` with the inputs inp = (W_L, T_L, W_c, T_c, W_f_max,
    f_ratio[, alpha_a_L, alpha_t_L]) held.

    With c[WAVE] the interface force and torque close the pipe's transmission line at every
    step with the current velocities, W_L = Z_a (alpha_a_L - V_L), T_L = Z_t (alpha_t_L -
    Omega_L) (5.26-5.27, 5.43); else W_L, T_L are the inputs.  ``saved`` (4 x 6) receives
    q, u, lam at the start of each step (the caller undoes a failed step from it) and, in
    its last row, the inputs f of the last step tried (W_L, T_L from the line).  y as
    :func:`bha_outputs`, written when the steps end.

    Returns (steps done, status); status STEP_OK, or for step ``done + 1``: STEP_BAD_INPUT
    (an input not finite, dt <= 0, W_f_max < 0 or f_ratio < 0; nothing changed),
    STEP_NOT_CONVERGED (the contact solve) or STEP_NON_FINITE (state after the step); the
    state is left as the failed step ends.
    """
    Minv, Wc, G = K
    q, u, lam, gam, H = S
    f = saved[3]
    for i in range(6):
        f[i] = inp[i]
    nq = q.shape[0]
    sweeps, n_iter = 0, 0
    status = STEP_OK
    done = 0
    while done < m:
        if c[WAVE] != 0.0:   # transmission line closed with the current velocities
            f[0] = c[Z_A] * (inp[6] - u[0])
            f[1] = c[Z_T] * (inp[7] - interface_omega(c, u))
        # one sum is finite iff every term is (an overflow to inf also lands in the check)
        if not (math.isfinite(dt + f[0] + f[1] + f[2] + f[3] + f[4] + f[5]) and dt > 0.0
                and f[4] >= 0.0 and f[5] >= 0.0):
            status = STEP_BAD_INPUT
            break
        for i in range(nq):
            saved[0, i], saved[1, i] = q[i], u[i]
        for i in range(lam.shape[0]):
            saved[2, i] = lam[i]
        sweeps, n_iter, ok = bha_step(dt, c, Minv, Wc, G, f, q, u, lam, gam, H)
        if not ok:
            status = STEP_NOT_CONVERGED
        elif not math.isfinite(q[0] + q[1] + q[nq - 1] + u[0] + u[1] + u[nq - 1]):
            status = STEP_NON_FINITE
        if status != STEP_OK:
            break
        done += 1
    bha_outputs(c, q, u, lam, sweeps, n_iter, y)
    return done, status
