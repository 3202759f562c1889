"""Lumped BHA kernels: the wear-flat laws (5.40-5.41) and the AST's mass, spline and forces
(5.22-5.24, 5.46), which the Moreau step (:mod:`drillcosim.fmus.bha_ast.moreau`) uses.

Signs (chapter 5): downward and clockwise positive.  W_L, T_L are the force and torque
that the drill pipe exerts on the BHA, W_c, T_c the cutting force and torque, and the
wear-flat reactions are lambda_a = -W_f in C_a = [-W_f_max, 0] and lambda_t = -T_f in
C_t(lambda_a) = [f_ratio lambda_a, -f_ratio lambda_a] (5.41), W_f_max = n sigma a l_n and
f_ratio = mu a xi / 2 for one rock layer (5.8).

Coordinates: BM q = [U_b, Phi_b], u = [V_b, Omega_b] (5.18); AST q = [U_L, U_b, Phi_b],
u = [V_L, V_b, Omega_b] (5.22), with Phi_L and Omega_L given by the spline constraint
(5.24), (5.46).  :func:`wearflat_prox` updates lam = [lambda_a, lambda_t] in place (lam
on entry is the starting guess of the iteration, e.g. the previous step's value) and
returns (iterations, converged).  When converged is False lam holds the last iterate: the
caller must treat the step as failed.
"""
from __future__ import annotations

from numba import njit


@njit(cache=True)
def prox_C_a(x, W_f_max):
    """Projection onto C_a = [-W_f_max, 0], eq. (5.41a)."""
    return min(0.0, max(-W_f_max, x))


@njit(cache=True)
def prox_C_t(x, lambda_a, f_ratio):
    """Projection onto C_t(lambda_a) = [f_ratio lambda_a, -f_ratio lambda_a], eq. (5.41b)."""
    bound = -f_ratio * lambda_a
    return min(bound, max(-bound, x))


@njit(cache=True)
def wearflat_prox(v_a, v_t, G_aa, G_at, G_tt, W_f_max, f_ratio, tol, max_iter, lam):
    """Wear-flat inclusions as proximal-point equations, eqs. (5.40a-b) on the sets (5.41).

    The end velocities are affine in lambda: V_b^E = v_a + G_aa lambda_a + G_at lambda_t,
    Omega_b^E = v_t + G_at lambda_a + G_tt lambda_t, where v = [v_a, v_t] is the free
    (lambda = 0) end velocity of the bit and G = dt W^T M^-1 W the Delassus matrix
    (inverse effective mass over the step).  One sweep is

        lambda_a <- prox_C_a(lambda_a - r_a V_b^E(lambda))                      (5.40a)
        lambda_t <- prox_C_t(lambda_a)(lambda_t - r_t Omega_b^E(lambda))        (5.40b)

    with the torsional update using the new lambda_a (in its set and its velocity), i.e.
    the sequential (Gauss-Seidel) ordering of the thesis's JOR scheme.

    Choice of r.  r_t = 1 / G_tt makes the torsional update the exact solution of its
    scalar problem for the current lambda_a.  r_a = omega_a / G_aa.  In BM G_at = 0, so
    with omega_a = 1 one sweep is exact (the second only confirms it).  In AST the spline
    couples the bit's axial and angular accelerations (G_at > 0) and, in each contact
    regime, the sweep is a linear iteration with contraction factor
      - axial and torsional stick: 1 - omega_a (1 - c2), c2 = G_at^2 / (G_aa G_tt) < 1;
      - axial stick, torsional slip (lambda_t = -/+ f_ratio lambda_a for Omega_b >< 0):
        1 - omega_a (1 +/- kappa), kappa = f_ratio G_at / G_aa;
      - lambda_a on a bound of C_a: exact after one sweep.
    omega_a = 2 / (2 + kappa - c2) balances the first two for forward rotation to
    rho = (kappa + c2) / (2 + kappa - c2) < 1 (BM: omega_a = 1, rho = 0).  For backward
    slip (Omega_b < 0) the factor is 1 - omega_a (1 - kappa): kappa >= 1 is the
    Painlevé-type case in which V_b^E decreases with the contact force, the solution need
    not be unique and the iteration does not converge; that is reported, not hidden.

    Convergence: the change of lambda_a (lambda_t) in a sweep is at most tol times the
    size of its admissible set, W_f_max (f_ratio W_f_max).  Writes the result into lam
    and returns (iterations, converged); after max_iter sweeps without convergence lam
    holds the last iterate and converged is False.
    """
    c2 = G_at * G_at / (G_aa * G_tt)
    kappa = f_ratio * abs(G_at) / G_aa
    r_a = 2.0 / ((2.0 + kappa - c2) * G_aa)
    r_t = 1.0 / G_tt
    tol_a = tol * W_f_max
    tol_t = tol * f_ratio * W_f_max
    lambda_a = lam[0]
    lambda_t = lam[1]
    regime = -1
    for k in range(1, max_iter + 1):
        new_a = prox_C_a(lambda_a - r_a * (v_a + G_aa * lambda_a + G_at * lambda_t), W_f_max)
        new_t = prox_C_t(lambda_t - r_t * (v_t + G_at * new_a + G_tt * lambda_t), new_a, f_ratio)
        done = abs(new_a - lambda_a) <= tol_a and abs(new_t - lambda_t) <= tol_t
        lambda_a = new_a
        lambda_t = new_t
        if done:
            lam[0] = lambda_a
            lam[1] = lambda_t
            return k, True
        # Active-set finish: once two sweeps agree on the contact regime, solve that
        # regime's linear equations directly and keep the result if the sweep leaves it
        # in place (the same fixed point, reached without the linear tail).
        now = wearflat_regime(lambda_a, lambda_t, W_f_max, f_ratio)
        if now == regime:
            ok, cand_a, cand_t = _regime_solution(now, v_a, v_t, G_aa, G_at, G_tt, W_f_max,
                                                  f_ratio, lambda_a, lambda_t)
            if ok:
                chk_a = prox_C_a(cand_a - r_a * (v_a + G_aa * cand_a + G_at * cand_t), W_f_max)
                chk_t = prox_C_t(cand_t - r_t * (v_t + G_at * chk_a + G_tt * cand_t), chk_a,
                                 f_ratio)
                if abs(chk_a - cand_a) <= tol_a and abs(chk_t - cand_t) <= tol_t:
                    lam[0] = chk_a
                    lam[1] = chk_t
                    return k + 1, True
        regime = now
    lam[0] = lambda_a
    lam[1] = lambda_t
    return max_iter, False


@njit(cache=True)
def wearflat_regime(lambda_a, lambda_t, W_f_max, f_ratio):
    """Contact regime of an iterate: 3 * (axial state) + (torsional state), with axial
    0 = lift-off (lambda_a = 0), 1 = full contact (-W_f_max), 2 = stick (interior) and
    torsional 0 = stick (interior), 1 = slip on the upper bound, 2 = slip on the lower."""
    if lambda_a == 0.0:
        ax = 0
    elif lambda_a == -W_f_max:
        ax = 1
    else:
        ax = 2
    bound = -f_ratio * lambda_a
    if lambda_t == bound and bound != 0.0:
        tor = 1
    elif lambda_t == -bound and bound != 0.0:
        tor = 2
    else:
        tor = 0
    return 3 * ax + tor


@njit(cache=True)
def _regime_solution(regime, v_a, v_t, G_aa, G_at, G_tt, W_f_max, f_ratio, lambda_a, lambda_t):
    """(ok, lambda_a, lambda_t) solving the wear-flat laws in one contact regime exactly:
    the stuck components' end velocities vanish, the others sit on their bounds."""
    ax = regime // 3
    tor = regime - 3 * ax
    if ax == 0:
        return True, 0.0, 0.0
    if ax == 1:
        a = -W_f_max
        if tor == 0:
            return True, a, -(v_t + G_at * a) / G_tt
        return True, a, (-f_ratio * a if tor == 1 else f_ratio * a)
    # axial stick: V_b^E = v_a + G_aa a + G_at t = 0
    if tor == 0:   # and torsional stick: Omega_b^E = v_t + G_at a + G_tt t = 0
        det = G_aa * G_tt - G_at * G_at
        if det <= 0.0:
            return False, lambda_a, lambda_t
        return True, (-v_a * G_tt + G_at * v_t) / det, (-G_aa * v_t + G_at * v_a) / det
    s = -f_ratio if tor == 1 else f_ratio          # lambda_t = s lambda_a on its bound
    den = G_aa + G_at * s
    if den <= 0.0:
        return False, lambda_a, lambda_t
    a = -v_a / den
    return True, a, s * a


@njit(cache=True)
def ast_inverse_mass(M_a, I_a, M_b, I_b, alpha, Minv):
    """Inverse of the AST mass matrix (5.22a), written into the 3x3 array Minv.

    M = diag(M_a, M_b, I_b) + I_a w w^T with w = [1/alpha, -1/alpha, 1] (the upper
    section's rotation Omega_L = w . u, (5.46)), so Sherman-Morrison gives
    M^-1 = D^-1 - I_a (D^-1 w)(D^-1 w)^T / (1 + I_a w^T D^-1 w), D = diag(M_a, M_b, I_b):
    the same matrix as adj(M) / det(M) in (5.39), computed once since M is constant.
    """
    d0 = 1.0 / M_a
    d1 = 1.0 / M_b
    d2 = 1.0 / I_b
    y0 = d0 / alpha
    y1 = -d1 / alpha
    y2 = d2
    s = I_a / (1.0 + I_a * (y0 / alpha - y1 / alpha + y2))
    Minv[0, 0] = d0 - s * y0 * y0
    Minv[1, 1] = d1 - s * y1 * y1
    Minv[2, 2] = d2 - s * y2 * y2
    Minv[0, 1] = Minv[1, 0] = -s * y0 * y1
    Minv[0, 2] = Minv[2, 0] = -s * y0 * y2
    Minv[1, 2] = Minv[2, 1] = -s * y1 * y2


@njit(cache=True)
def ast_omega_L(alpha, V_L, V_b, Omega_b):
    """Angular velocity above the AST from the spline constraint, eq. (5.46)."""
    return Omega_b + (V_L - V_b) / alpha


@njit(cache=True)
def ast_phi_L(alpha, U_L, U_b, Phi_b):
    """Angle above the AST from the holonomic constraint h_b = 0, eq. (5.24)."""
    return Phi_b + (U_L - U_b) / alpha


@njit(cache=True)
def ast_forces(k, inputs, x):
    """Generalized forces H(q^M, u^B) of the AST model, eqs. (5.22b) / (2.5) / (4.38b), with
    the constants k = (alpha, K_b, D_b, D_phi_a, D_phi_b, W_a, W_b), the inputs
    (W_L, T_L, W_c, T_c) and the state x = (s, V_L, V_b, Omega_b), s = U_L - U_b (tuples of
    scalars: arrays would cost the caller a reference count each per step).

    F_s = K_b s + D_b (V_L - V_b) is the spring-damper force at the compression s
    and T_a = T_L - D_phi_a Omega_L the torque on the upper section, Omega_L from (5.46):
    H = [-F_s + W_L + W_a + T_a/alpha, F_s + W_b - W_c - T_a/alpha, T_a - T_c - D_phi_b Omega_b].
    W_a, W_b: weights of the sections above / below the tool that the BHA carries itself
    (chapter 5: M_a g, M_b g; under the lumped pipe of chapters 2/4 the upper weight is in
    W_L and W_a = 0; docs/architecture.md, "Interface convention").
    """
    alpha, K_b, D_b, D_phi_a, D_phi_b, W_a, W_b = k
    W_L, T_L, W_c, T_c = inputs
    s, V_L, V_b, Omega_b = x
    F_s = K_b * s + D_b * (V_L - V_b)
    T_a = T_L - D_phi_a * ast_omega_L(alpha, V_L, V_b, Omega_b)
    return (-F_s + W_L + W_a + T_a / alpha, F_s + W_b - W_c - T_a / alpha,
            T_a - T_c - D_phi_b * Omega_b)
