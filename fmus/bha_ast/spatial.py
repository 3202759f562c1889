"""Stabilizer/borehole spatial Coulomb friction (2.18-2.26) and the lumped BM / AST steps of
chapters 2 and 4 (2.2-2.5, 4.23-4.38), solved with the wear-flat laws in one Moreau step.

Contacts.  All set-valued forces of a lumped model are collected in lam with generalized
directions Wc (the columns of W in 2.3 / 2.5); the contact velocities are gamma = Wc^T u:

- lam[0:2] = [lambda_a, lambda_t], the wear-flat reactions on [V_b, Omega_b], sets (2.11, 2.13)
  (or 4.15, 4.19 in layered rock: W_f_max and f_ratio come from the bit-rock law);
- lam[2:4] = [lambda_T_a, lambda_T_t], the spatial friction of the first stabilizer on its
  sliding velocity [V, R Omega] (2.21 / 2.24), in the disc |lam| <= rho_1 (2.18 / 2.22);
- lam[4:6] (AST only) = [lambda_T_ba, lambda_T_bt], the stabilizer below the AST on
  [V_b, R Omega_b], disc radius rho_2 (2.23).

BM: q = [U_b, Phi_b], rho_1 = mu_w F_N.  AST: q = [U, U_b, Phi_b] (Phi from the spline
constraint 2.4), rho_1 = Delta mu_w F_N above the AST, rho_2 = (1 - Delta) mu_w F_N below.
F_N = B_F M_BHA g sin(Theta) (2.19): Theta = 0 gives rho = 0 and the discs carry nothing.

Step (Moreau's midpoint rule, Algorithm B.1): q^M = q^B + u^B dt/2, free velocity
v = u^B + dt M^-1 H(q^M, u^B), u^E = v + dt M^-1 Wc lam, q^E = q^M + u^E dt/2, where lam
solves all inclusions (2.14, 2.15, 2.25) at u^E together: gamma^E = Wc^T v + G lam with the
constant Delassus matrix G = dt Wc^T M^-1 Wc.  :func:`contact_solve` does block
Gauss-Seidel over the contacts: the wear-flat block by
:func:`fmus.bha_ast.kernels.wearflat_prox` and each disc block exactly by
:func:`disc_contact`, until no multiplier changes by more than tol times the size of its set.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from fmus.bha_ast.kernels import ast_forces, ast_inverse_mass, wearflat_prox

# The helpers of the step kernels below are inlined into them (inline="always"): a numba
# call with array arguments costs ~0.1 us, as much as a contact sweep; this and the
# no-disc shortcut of contact_solve raised the AST ratio of bench/bench_lumped.py by ~15%.

# Newton steps of the disc secular equation: monotone convergence from the left, and
# quadratic once close; 60 is far above the ~10 that 1e-15 relative accuracy takes.
DISC_MAX_ITER = 60

# Budget of block sweeps of contact_solve (chosen): when the bit sticks axially and
# torsionally the wear-flat and stabilizer directions are parallel (2.3), their split is not
# unique and Gauss-Seidel drifts slowly to one; the Theta = 90 deg BM run of chapter 2 at
# 192 kN, 80 rpm needed 320 sweeps there (2 everywhere else).
MAX_SWEEPS = 5000


@njit(cache=True, inline="always")
def prox_disc(x0, x1, radius):
    """Projection onto the disc C_T = {|lam| <= radius}, the prox of (2.26)."""
    norm = math.sqrt(x0 * x0 + x1 * x1)
    if norm <= radius:
        return x0, x1
    s = radius / norm
    return s * x0, s * x1


@njit(cache=True, inline="always")
def disc_contact(v0, v1, g00, g01, g11, radius):
    """Exact solution of the spatial Coulomb law -gamma in N_{C_T}(lam), (2.25)-(2.26).

    gamma = v + G lam is the sliding velocity at the end of the step, affine in lam with
    the symmetric positive definite 2x2 Delassus block G = [[g00, g01], [g01, g11]].
    The inclusion is the optimality condition of min 1/2 lam^T G lam + v^T lam over the
    disc, so lam = prox_{C_T}(lam - r gamma) for every r > 0 at the solution:

    - stick: lam = -G^-1 v if it lies in the disc (then gamma = 0);
    - slip: lam = -(G + m I)^-1 v on the circle |lam| = radius, m > 0; then gamma = m lam
      points against lam.  m solves the secular equation 1/radius - 1/|lam(m)| = 0,
      concave and increasing in m, by Newton from m = 0 (monotone convergence; one step
      when G is isotropic).  The result is scaled onto the circle.

    Any direction of sliding is treated alike.  Returns (lam_0, lam_1, newton_steps).
    """
    if radius <= 0.0:
        return 0.0, 0.0, 0
    det = g00 * g11 - g01 * g01
    l0 = -(g11 * v0 - g01 * v1) / det
    l1 = -(g00 * v1 - g01 * v0) / det
    if math.sqrt(l0 * l0 + l1 * l1) <= radius:
        return l0, l1, 0
    m = 0.0
    k = 0
    for k in range(1, DISC_MAX_ITER + 1):
        a00 = g00 + m
        a11 = g11 + m
        d = a00 * a11 - g01 * g01
        l0 = -(a11 * v0 - g01 * v1) / d
        l1 = -(a00 * v1 - g01 * v0) / d
        # dlam/dm = -(G + m I)^-1 lam
        p0 = -(a11 * l0 - g01 * l1) / d
        p1 = -(a00 * l1 - g01 * l0) / d
        norm = math.sqrt(l0 * l0 + l1 * l1)
        dnorm = (l0 * p0 + l1 * p1) / norm
        phi = 1.0 / radius - 1.0 / norm
        step = -phi * norm * norm / dnorm
        m += step
        if abs(step) <= 1e-15 * m or abs(norm - radius) <= 1e-15 * radius:
            break
    s = radius / math.sqrt(l0 * l0 + l1 * l1)
    return s * l0, s * l1, k


@njit(cache=True)
def normal_force(B_F, M_BHA, g, Theta):
    """Stabilizer normal force F_N = B_F M_BHA g sin(Theta), eq. (2.19)."""
    return B_F * M_BHA * g * math.sin(Theta)


@njit(cache=True)
def delassus(dt, Minv, Wc, G):
    """Delassus matrix G = dt Wc^T M^-1 Wc of the contacts, written into G (nc x nc)."""
    ndof, nc = Wc.shape
    for i in range(nc):
        for j in range(nc):
            s = 0.0
            for a in range(ndof):
                for b in range(ndof):
                    s += Wc[a, i] * Minv[a, b] * Wc[b, j]
            G[i, j] = dt * s


@njit(cache=True)
def bm_contact_directions(R, Wc):
    """Generalized force directions W of the BM model (2.3), written into Wc (2 x 4)."""
    Wc[:, :] = 0.0
    Wc[0, 0] = 1.0
    Wc[1, 1] = 1.0
    Wc[0, 2] = 1.0
    Wc[1, 3] = R


@njit(cache=True)
def ast_contact_directions(R, alpha, Wc):
    """Generalized force directions W of the AST model (2.5), written into Wc (3 x 6).

    Columns: wear-flat on U_b and Phi_b; the stabilizer above the AST on U and on Phi,
    which the spline (2.4) spreads as R [1/alpha, -1/alpha, 1]; the one below on U_b, Phi_b.
    """
    Wc[:, :] = 0.0
    Wc[1, 0] = 1.0
    Wc[2, 1] = 1.0
    Wc[0, 2] = 1.0
    Wc[0, 3] = R / alpha
    Wc[1, 3] = -R / alpha
    Wc[2, 3] = R
    Wc[1, 4] = 1.0
    Wc[2, 5] = R


@njit(cache=True, inline="always")
def _coupled(G, gam, lam, i, o, nb):
    """gam[i] + sum of G[i, j] lam[j] over the contacts j outside the block [o, o + nb)."""
    s = gam[i]
    for j in range(lam.shape[0]):
        if j < o or j >= o + nb:
            s += G[i, j] * lam[j]
    return s


@njit(cache=True, inline="always")
def contact_solve(gam, G, W_f_max, f_ratio, rho_1, rho_2, tol, max_iter, max_sweeps, lam):
    """All set-valued laws of one step together: wear-flat (2.16-2.17) and discs (2.26).

    gam = Wc^T v (contact velocities without contact forces), G the Delassus matrix.
    Block Gauss-Seidel: the wear-flat block (lam[0:2]) with the disc forces held, by
    :func:`wearflat_prox`; then each disc block exactly by :func:`disc_contact` with the
    other forces held.  A disc of radius 0 is skipped (lam stays 0); with no disc the wear-flat solve
    alone is the answer (one sweep).  Converged when a
    sweep changes lambda_a by at most tol W_f_max, lambda_t by tol f_ratio W_f_max and a
    disc force by tol rho.  Updates lam in place (its entry value is the first guess);
    returns (sweeps, converged) after at most max_sweeps sweeps; max_iter is the budget of
    each wear-flat solve.  lam.shape[0] is 4 (BM) or 6 (AST).
    """
    nc = lam.shape[0]
    if rho_1 <= 0.0 and rho_2 <= 0.0:      # no disc: the wear-flat block alone is exact
        it, ok = wearflat_prox(gam[0], gam[1], G[0, 0], G[0, 1], G[1, 1], W_f_max, f_ratio,
                               tol, max_iter, lam)
        return 1, ok
    tol_a = tol * W_f_max
    tol_t = tol * f_ratio * W_f_max
    for k in range(1, max_sweeps + 1):
        old_a = lam[0]
        old_t = lam[1]
        v_a = _coupled(G, gam, lam, 0, 0, 2)
        v_t = _coupled(G, gam, lam, 1, 0, 2)
        it, ok = wearflat_prox(v_a, v_t, G[0, 0], G[0, 1], G[1, 1], W_f_max, f_ratio, tol,
                               max_iter, lam)
        if not ok:
            return k, False
        done = abs(lam[0] - old_a) <= tol_a and abs(lam[1] - old_t) <= tol_t
        for o in range(2, nc, 2):
            rho = rho_1 if o == 2 else rho_2
            if rho <= 0.0:
                continue
            v0 = _coupled(G, gam, lam, o, o, 2)
            v1 = _coupled(G, gam, lam, o + 1, o, 2)
            l0, l1, _ = disc_contact(v0, v1, G[o, o], G[o, o + 1], G[o + 1, o + 1], rho)
            done = done and math.sqrt((l0 - lam[o]) ** 2 + (l1 - lam[o + 1]) ** 2) <= tol * rho
            lam[o] = l0
            lam[o + 1] = l1
        if done:
            return k, True
    return max_sweeps, False


@njit(cache=True, inline="always")
def moreau_update(dt, Minv, Wc, G, H, W_f_max, f_ratio, rho_1, rho_2, tol, max_iter, max_sweeps,
                  u, lam, gam):
    """Velocity update (B.34): u <- u + dt M^-1 (H + Wc lam) with lam from :func:`contact_solve`.

    ``gam`` (nc) is work space; H is overwritten.  Returns (sweeps, converged).
    """
    ndof, nc = Wc.shape
    for a in range(ndof):
        s = 0.0
        for b in range(ndof):
            s += Minv[a, b] * H[b]
        u[a] += dt * s
    for i in range(nc):
        s = 0.0
        for a in range(ndof):
            s += Wc[a, i] * u[a]
        gam[i] = s
    sweeps, ok = contact_solve(gam, G, W_f_max, f_ratio, rho_1, rho_2, tol, max_iter,
                               max_sweeps, lam)
    for b in range(ndof):          # H now holds the contact forces Wc lam
        f = 0.0
        for i in range(nc):
            f += Wc[b, i] * lam[i]
        H[b] = f
    for a in range(ndof):
        s = 0.0
        for b in range(ndof):
            s += Minv[a, b] * H[b]
        u[a] += dt * s
    return sweeps, ok


@njit(cache=True)
def bm_lumped_step(dt, Minv, Wc, G, D_phi, W_L, T_L, W_c, T_c, W_f_max, f_ratio, rho_1,
                   tol, max_iter, max_sweeps, q, u, lam, H, gam):
    """One Moreau-midpoint step of the lumped BM model, eqs. (2.2)-(2.3) / (4.27)-(4.31).

    q = [U_b, Phi_b], u = [V_b, Omega_b], Minv = diag(1/M, 1/I), Wc from
    :func:`bm_contact_directions`, G from :func:`delassus`.  W_L, T_L: force and torque of
    the lumped pipe at (t^M, q^M, u^B) (W_s - H_0 - D V_b and C_p (Omega_0 t - Phi_b),
    :mod:`fmus.drillpipe.lumped`); H = [W_L - W_c, T_L - T_c - D_phi Omega_b] (2.3).
    H (2) and gam (4) are work space.  Returns (sweeps, converged).
    """
    h = 0.5 * dt
    q[0] += h * u[0]
    q[1] += h * u[1]
    H[0] = W_L - W_c
    H[1] = T_L - T_c - D_phi * u[1]
    sweeps, ok = moreau_update(dt, Minv, Wc, G, H, W_f_max, f_ratio, rho_1, 0.0, tol,
                               max_iter, max_sweeps, u, lam, gam)
    q[0] += h * u[0]
    q[1] += h * u[1]
    return sweeps, ok


@njit(cache=True)
def ast_lumped_step(dt, Minv, Wc, G, alpha, K_b, D_b, D_phi_a, D_phi_b, W_bs, W_L, T_L, W_c,
                    T_c, W_f_max, f_ratio, rho_1, rho_2, tol, max_iter, max_sweeps, q, u, lam,
                    H, gam):
    """One Moreau-midpoint step of the lumped AST model, eqs. (2.4)-(2.5) / (4.32)-(4.38).

    q = [U, U_b, Phi_b], u = [V, V_b, Omega_b]; Minv from
    :func:`fmus.bha_ast.kernels.ast_inverse_mass` (the mass matrix of 2.5 / 4.38a), Wc from
    :func:`ast_contact_directions`.  W_L = W_as - H_0 - D V and T_L = C_p (Omega_0 t - Phi)
    act on the upper section (Phi = Y of 2.5, from the spline), W_bs on the lower one:
    H from :func:`fmus.bha_ast.kernels.ast_forces` with W_a = 0 (the weight is in W_L).
    H (3) and gam (6) are work space.  Returns (sweeps, converged).
    """
    h = 0.5 * dt
    q[0] += h * u[0]
    q[1] += h * u[1]
    q[2] += h * u[2]
    H[0], H[1], H[2] = ast_forces(alpha, K_b, D_b, D_phi_a, D_phi_b, 0.0, W_bs, W_L, T_L, W_c,
                                  T_c, q[0] - q[1], u[0], u[1], u[2])
    sweeps, ok = moreau_update(dt, Minv, Wc, G, H, W_f_max, f_ratio, rho_1, rho_2, tol,
                               max_iter, max_sweeps, u, lam, gam)
    q[0] += h * u[0]
    q[1] += h * u[1]
    q[2] += h * u[2]
    return sweeps, ok


def disc_radii(model: str, stabilizer, g: float) -> tuple[float, float]:
    """(rho_1, rho_2) of the discs (2.18, 2.22-2.23), F = mu_w F_N with F_N from (2.19):
    BM (F, 0); AST (Delta F above the tool, (1 - Delta) F below).  ``stabilizer`` is a
    :class:`fmus.bha_ast.stabilizer_params.StabilizerParams`."""
    st = stabilizer
    F = st.mu_w * normal_force(st.B_F, st.M_BHA, g, st.Theta)
    if model == "BM":
        return F, 0.0
    return st.Delta * F, (1.0 - st.Delta) * F


def lumped_matrices(bha, R: float, dt: float):
    """(Minv, Wc, G) of the lumped BM or AST model (a BHAParams) for step dt."""
    if bha.model == "BM":
        return bm_matrices(bha.M, bha.I, R, dt)
    Minv = np.empty((3, 3))
    ast_inverse_mass(bha.M_a, bha.I_a, bha.M_b, bha.I_b, bha.alpha, Minv)
    return (Minv, *ast_matrices(Minv, R, bha.alpha, dt))


def bm_matrices(M: float, I: float, R: float, dt: float):
    """(Minv, Wc, G) of the BM model for step dt (constant over a run)."""
    Minv = np.diag([1.0 / M, 1.0 / I])
    Wc = np.empty((2, 4))
    bm_contact_directions(R, Wc)
    G = np.empty((4, 4))
    delassus(dt, Minv, Wc, G)
    return Minv, Wc, G


def ast_matrices(Minv: np.ndarray, R: float, alpha: float, dt: float):
    """(Wc, G) of the AST model for step dt, given its inverse mass matrix."""
    Wc = np.empty((3, 6))
    ast_contact_directions(R, alpha, Wc)
    G = np.empty((6, 6))
    delassus(dt, Minv, Wc, G)
    return Wc, G
