"""Stabilizer/borehole spatial Coulomb friction (2.18-2.26) of the lumped BM / AST models of
chapters 2 and 4 (2.2-2.5, 4.23-4.38), solved with the wear-flat laws in one contact solve
of the Moreau step (:mod:`drillcosim.fmus.bha_ast.moreau`).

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

Contact solve.  In the Moreau step (Algorithm B.1) u^E = v + dt M^-1 Wc lam, where lam
solves all inclusions (2.14, 2.15, 2.25) at u^E together: gamma^E = Wc^T v + G lam with the
constant Delassus matrix G = dt Wc^T M^-1 Wc.  :func:`contact_solve` does block
Gauss-Seidel over the contacts: the wear-flat block by
:func:`drillcosim.fmus.bha_ast.kernels.wearflat_prox` and each disc block exactly by
:func:`disc_contact`, until no multiplier changes by more than tol times the size of its set.
The disc on the bit (lam[2:4] in BM, lam[4:6] in AST) acts on the wear-flat's own velocities;
in the regimes where the sweeps between the two converge slowly, the pair is solved together
directly (:func:`_pair_candidate`) and the result kept if a sweep leaves it in place.

Uniqueness.  When both contacts stick, only their sum is fixed and the split between them is
the one the sweeps reach from the previous step's multipliers.  The velocity need not be
unique either: the wear-flat friction bound grows with its normal force (2.13), so the
stabilizer pushing the bit onto the rock (lambda_T_a > 0) can hold a bit that could also keep
turning; the solve keeps the state the sweeps reach from the previous step.
"""
from __future__ import annotations

import math

from numba import njit

from .kernels import wearflat_prox, wearflat_regime

# The helpers of the contact solve are inlined into it (inline="always"): a numba call with
# array arguments costs ~0.1 us, as much as a sweep.  The solve itself is not inlined into
# the Moreau step: inlined there it tripled the compile time of every loop that calls
# moreau.bha_step (the BHA FMU's first step in a fresh process: 27.6 s against 10.6 s)
# and gained nothing measurable (bench/bench_lumped_pieces.py, the disc cases 1.02 of
# 526a0e8 either way).

# Newton steps of the disc secular equation: monotone convergence from the left, and
# quadratic once close; 60 is far above the ~10 that 1e-15 relative accuracy takes.
DISC_MAX_ITER = 60

# Budget of block sweeps of contact_solve (chosen): without the pair finish the sweeps took
# up to 4851 in the chapter-2 studies and 38 runs ran out of 5000; with it every step of
# ch2_operating and ch2_tool_design takes at most 5 (2 in most steps).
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
def _sweep(gam, G, W_f_max, f_ratio, rho_1, rho_2, tol, max_iter, lam):
    """One block Gauss-Seidel sweep of :func:`contact_solve`, updating lam in place.

    Returns (ok, done, bit_disc_slides, iterations): ok is False if the wear-flat solve
    failed (iterations: its prox iterations); done
    when the sweep changed lambda_a by at most tol W_f_max, lambda_t by tol f_ratio W_f_max
    and each disc force by tol rho; bit_disc_slides when the disc on the bit's own
    velocities (the last block) ended on its circle.
    """
    nc = lam.shape[0]
    old_a = lam[0]
    old_t = lam[1]
    v_a = _coupled(G, gam, lam, 0, 0, 2)
    v_t = _coupled(G, gam, lam, 1, 0, 2)
    it, ok = wearflat_prox(v_a, v_t, G[0, 0], G[0, 1], G[1, 1], W_f_max, f_ratio, tol,
                           max_iter, lam)
    if not ok:
        return False, False, False, it
    done = abs(lam[0] - old_a) <= tol * W_f_max and abs(lam[1] - old_t) <= tol * f_ratio * W_f_max
    slides = False
    for o in range(2, nc, 2):
        rho = rho_1 if o == 2 else rho_2
        if rho <= 0.0:
            continue
        v0 = _coupled(G, gam, lam, o, o, 2)
        v1 = _coupled(G, gam, lam, o + 1, o, 2)
        l0, l1, steps = disc_contact(v0, v1, G[o, o], G[o, o + 1], G[o + 1, o + 1], rho)
        done = done and math.sqrt((l0 - lam[o]) ** 2 + (l1 - lam[o + 1]) ** 2) <= tol * rho
        slides = steps > 0 and o == nc - 2
        lam[o] = l0
        lam[o + 1] = l1
    return True, done, slides, it


@njit(cache=True, inline="always")
def _slow_pair_regime(lam, W_f_max, f_ratio, bit_disc_slides):
    """The wear-flat regime (:func:`drillcosim.fmus.bha_ast.kernels.wearflat_regime`) if it is one in
    which Gauss-Seidel between the wear-flat and the bit's disc converges slowly, else -1.

    The bit's disc acts on [V_b, R Omega_b], the wear-flat's own velocities (2.3, 2.5).
    When the wear-flat holds exactly one of them at zero (axial stick with the torque on
    its bound, or full contact with torsional stick) and the disc is on its circle, each
    wear-flat solve takes up whatever the disc leaves along that component, and each disc
    solve sheds only the fraction m / (G_d + m) of its own share there, m = |gamma_d| / rho
    its slip multiplier (:func:`disc_contact`): the sweeps contract by G_d / (G_d + m),
    which tends to 1 at the onset of stick (thousands of sweeps at Omega_b ~ 1e-5 rad/s).
    """
    if not bit_disc_slides:
        return -1
    regime = wearflat_regime(lam[0], lam[1], W_f_max, f_ratio)
    ax = regime // 3
    tor = regime - 3 * ax
    if (ax == 2 and tor != 0) or (ax == 1 and tor == 0):
        return regime
    return -1


@njit(cache=True, inline="always")
def _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22):
    return (a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20)
            + a02 * (a10 * a21 - a11 * a20))


@njit(cache=True, inline="always")
def _pair_bound(regime, W_f_max, f_ratio):
    """(c, sig, r0, r1, h) of a slow regime (:func:`_pair_candidate`): the bit velocity c
    the wear-flat holds at zero and the bound r0 lambda_a + r1 lambda_t = h of its other
    component, belonging to a sliding velocity of sign sig."""
    ax = regime // 3
    tor = regime - 3 * ax
    if ax == 2:                 # V_b = 0; lambda_t = sig f_ratio lambda_a, Omega_b of sign sig
        sig = 1.0 if tor == 2 else -1.0
        return 0, sig, -sig * f_ratio, 1.0, 0.0
    return 1, 1.0, 1.0, 0.0, -W_f_max   # Omega_b = 0; lambda_a = -W_f_max, V_b > 0


@njit(cache=True, inline="always")
def _pair_corner(c, sig, gam, G, W_f_max, f_ratio, rho, lam):
    """Kind 2 of :func:`_pair_candidate`: the wear-flat at the corner of its set (2.11,
    2.13) next to the iterate, the bit's disc solved exactly against it, the other discs
    held.  Returns (lambda_a, lambda_t, lambda_d0, lambda_d1)."""
    o = lam.shape[0] - 2
    if c == 0:
        la = -W_f_max if lam[0] < -0.5 * W_f_max else 0.0
        lt = sig * f_ratio * la
    else:
        la = -W_f_max
        lt = f_ratio * W_f_max if lam[1] > 0.0 else -f_ratio * W_f_max
    v0 = gam[o] + G[o, 0] * la + G[o, 1] * lt
    v1 = gam[o + 1] + G[o + 1, 0] * la + G[o + 1, 1] * lt
    for j in range(2, o):
        v0 += G[o, j] * lam[j]
        v1 += G[o + 1, j] * lam[j]
    d0, d1, _ = disc_contact(v0, v1, G[o, o], G[o, o + 1], G[o + 1, o + 1], rho)
    return la, lt, d0, d1


@njit(cache=True, inline="always")
def _pair_on_circle(c, bound, b0, b1, G, rho, lam):
    """Kind 1 of :func:`_pair_candidate`: V_b = Omega_b = 0 (rows 0, 1 of gamma = 0, the
    bit velocities b0, b1 without the pair's forces) and the bound (r0, r1, h) give
    [lambda_a, lambda_t, lambda_d_o] affine in the disc's component lambda_d_c along the
    held velocity (Cramer); |lambda_d| = rho is then a quadratic in lambda_d_c, of which
    the root next to the iterate is taken.  Returns (ok, la, lt, d_c, d_o)."""
    r0, r1, h = bound
    o = lam.shape[0] - 2
    jc = o + c                  # the disc's component along the held velocity
    jo = o + 1 - c
    det = _det3(G[0, 0], G[0, 1], G[0, jo], G[1, 0], G[1, 1], G[1, jo], r0, r1, 0.0)
    if det == 0.0:
        return False, 0.0, 0.0, 0.0, 0.0
    f0, f1 = -b0, -b1           # right-hand side at d_c = 0, then its d_c coefficient
    g0, g1 = -G[0, jc], -G[1, jc]
    p0 = _det3(f0, G[0, 1], G[0, jo], f1, G[1, 1], G[1, jo], h, r1, 0.0) / det
    p1 = _det3(G[0, 0], f0, G[0, jo], G[1, 0], f1, G[1, jo], r0, h, 0.0) / det
    p2 = _det3(G[0, 0], G[0, 1], f0, G[1, 0], G[1, 1], f1, r0, r1, h) / det
    q0 = _det3(g0, G[0, 1], G[0, jo], g1, G[1, 1], G[1, jo], 0.0, r1, 0.0) / det
    q1 = _det3(G[0, 0], g0, G[0, jo], G[1, 0], g1, G[1, jo], r0, 0.0, 0.0) / det
    q2 = _det3(G[0, 0], G[0, 1], g0, G[1, 0], G[1, 1], g1, r0, r1, 0.0) / det
    # d_c^2 + (p2 + q2 d_c)^2 = rho^2
    A = 1.0 + q2 * q2
    B = p2 * q2
    C = p2 * p2 - rho * rho
    disc = B * B - A * C
    if disc < 0.0:
        return False, 0.0, 0.0, 0.0, 0.0
    s = -(B + math.copysign(math.sqrt(disc), B))   # roots s / A and C / s
    d_c = s / A
    if s != 0.0 and abs(C / s - lam[jc]) < abs(d_c - lam[jc]):
        d_c = C / s
    return True, p0 + q0 * d_c, p1 + q1 * d_c, d_c, p2 + q2 * d_c


@njit(cache=True, inline="always")
def _pair_candidate(kind, regime, gam, G, W_f_max, f_ratio, rho, lam):
    """The wear-flat and the bit's disc solved together in a slow regime
    (:func:`_slow_pair_regime`), the other discs held: (ok, lambda_a, lambda_t, lambda_d0,
    lambda_d1) with lambda_d the bit's disc force.

    In the regime the wear-flat holds the bit velocity c at zero (0 = V_b for axial stick,
    1 = Omega_b for torsional stick) and sits on the bound r0 lambda_a + r1 lambda_t = h of
    its other component (lambda_t = sig f_ratio lambda_a, or lambda_a = -W_f_max), which
    belongs to a sliding velocity of sign sig (:func:`_pair_bound`).  The sweeps tend to
    one of three states:

    - kind 0, sliding: the disc slides along that component only, so lambda_d = -sig rho
      there and 0 along c (2.25); gamma_c = 0 and the bound are two linear equations for
      lambda_a, lambda_t.
    - kind 1, stuck on the circle: V_b = Omega_b = 0 and the bound are three linear
      equations, affine in lambda_d[c]; |lambda_d| = rho is then a quadratic in
      lambda_d[c], of which the root next to the current iterate is taken
      (:func:`_pair_on_circle`).
    - kind 2, the held component reaches its bound too: the wear-flat at the corner of its
      set (2.11, 2.13) next to the iterate, the disc solved exactly against it
      (:func:`_pair_corner`).

    ok is False when the equations have no solution.  The caller keeps the candidate only
    if a sweep leaves it in place (then it is the fixed point the sweeps tend to).
    """
    o = lam.shape[0] - 2
    c, sig, r0, r1, h = _pair_bound(regime, W_f_max, f_ratio)
    if kind == 2:
        la, lt, d0, d1 = _pair_corner(c, sig, gam, G, W_f_max, f_ratio, rho, lam)
        return True, la, lt, d0, d1
    b0 = gam[0]                 # bit velocities without the pair's forces (2.3 / 2.5)
    b1 = gam[1]
    for j in range(2, o):
        b0 += G[0, j] * lam[j]
        b1 += G[1, j] * lam[j]
    if kind == 0:
        d_o = -sig * rho
        rhs = -((b0 if c == 0 else b1) + G[c, o + 1 - c] * d_o)
        det = G[c, 0] * r1 - G[c, 1] * r0
        if det == 0.0:
            return False, 0.0, 0.0, 0.0, 0.0
        la = (rhs * r1 - G[c, 1] * h) / det
        lt = (G[c, 0] * h - r0 * rhs) / det
        d_c = 0.0
    else:
        found, la, lt, d_c, d_o = _pair_on_circle(c, (r0, r1, h), b0, b1, G, rho, lam)
        if not found:
            return False, 0.0, 0.0, 0.0, 0.0
    if c == 0:
        return True, la, lt, d_c, d_o
    return True, la, lt, d_o, d_c


@njit(cache=True)
def contact_solve(gam, G, W_f_max, f_ratio, rho_1, rho_2, tol, max_iter, max_sweeps, lam):
    """All set-valued laws of one step together: wear-flat (2.16-2.17) and discs (2.26).

    gam = Wc^T v (contact velocities without contact forces), G the Delassus matrix.
    Block Gauss-Seidel (:func:`_sweep`): the wear-flat block (lam[0:2]) with the disc forces
    held, by :func:`wearflat_prox`; then each disc block exactly by :func:`disc_contact`
    with the other forces held.  A disc of radius 0 is skipped (lam stays 0); without any
    disc the Moreau step calls the wear-flat solve alone
    (:func:`drillcosim.fmus.bha_ast.moreau.bha_step`).  Converged when a sweep changes
    lambda_a by at most tol W_f_max, lambda_t by tol f_ratio W_f_max and a disc force by
    tol rho.

    Pair finish.  The last disc acts on the bit's own velocities [V_b, R Omega_b], so it
    and the wear-flat share their directions (2.3, 2.5) and in the regimes of
    :func:`_slow_pair_regime` the sweeps converge slowly.  Once two sweeps agree on such a
    regime, the pair is solved directly in the states the sweeps tend to
    (:func:`_pair_candidate`: sliding, stuck on the circle, or both wear-flat components on
    their bounds), and a candidate is kept if one sweep from it satisfies the
    convergence test: it is then the fixed point of the sweeps to the same tolerance, with
    every multiplier in its set (the sweep's output).  A rejected candidate leaves the
    iterate as it was.

    Updates lam in place (its entry value is the first guess); returns (sweeps, prox
    iterations of the last wear-flat solve, converged), sweeps counting the checks, after
    at most max_sweeps sweeps; max_iter is the budget of each wear-flat solve.
    lam.shape[0] is 4 (BM) or 6 (AST).
    """
    nc = lam.shape[0]
    rho_bit = rho_1 if nc == 4 else rho_2
    regime = -1
    n = 0
    for k in range(1, max_sweeps + 1):
        ok, done, slides, it = _sweep(gam, G, W_f_max, f_ratio, rho_1, rho_2, tol, max_iter,
                                      lam)
        n += 1
        if not ok or done:
            return n, it, ok
        now = _slow_pair_regime(lam, W_f_max, f_ratio, slides)
        if now >= 0 and now == regime:
            s0, s1, s2, s3 = lam[0], lam[1], lam[2], lam[3]
            s4 = lam[4] if nc == 6 else 0.0
            s5 = lam[5] if nc == 6 else 0.0
            for kind in range(3):
                found, la, lt, d0, d1 = _pair_candidate(kind, now, gam, G, W_f_max, f_ratio,
                                                        rho_bit, lam)
                if not found:
                    continue
                lam[0] = la
                lam[1] = lt
                lam[nc - 2] = d0
                lam[nc - 1] = d1
                ok, done, _, it = _sweep(gam, G, W_f_max, f_ratio, rho_1, rho_2, tol,
                                         max_iter, lam)
                n += 1
                if ok and done:
                    return n, it, True
                lam[0], lam[1], lam[2], lam[3] = s0, s1, s2, s3
                if nc == 6:
                    lam[4] = s4
                    lam[5] = s5
        regime = now
    return n, it, False


def disc_radii(model: str, stabilizer, g: float) -> tuple[float, float]:
    """(rho_1, rho_2) of the discs (2.18, 2.22-2.23), F = mu_w F_N with F_N from (2.19):
    BM (F, 0); AST (Delta F above the tool, (1 - Delta) F below).  ``stabilizer`` is a
    :class:`drillcosim.fmus.bha_ast.stabilizer_params.StabilizerParams`."""
    st = stabilizer
    F = st.mu_w * normal_force(st.B_F, st.M_BHA, g, st.Theta)
    if model == "BM":
        return F, 0.0
    return st.Delta * F, (1.0 - st.Delta) * F
