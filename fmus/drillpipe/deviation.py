r"""The pipe in a deviated well: weight along the path and soft-string wall friction.

Along a path of inclination I(s) (:mod:`.survey`) the pipe's equations (5.2b), (5.4b) gain
the axial component of the buoyed weight and the Coulomb friction of the borehole wall:

    rho A V_t + W_s = -k_a rho A V + w_b cos I - mu_s N V / |u|,
    rho J Omega_t + T_s = -k_t rho J Omega - mu_s N r_po (r_po Omega) / |u|,

u = (V, r_po Omega) the velocity of the contact point (a 2-D Coulomb disc: one friction
force of magnitude mu_s N opposing the sliding direction; for u = 0 any force of at most
mu_s N, stick).  w_b = B_F rho A g is the buoyed weight per length (buoyancy factor B_F,
as for the BHA in (2.20)).  N is the soft-string normal force per length (Johancsik,
Friesen and Dawson, "Torque and drag in directional wells - prediction and measurement",
JPT 36(6), 1984; in the vector form of Aadnoy, Fazaelizadeh and Hareland, "A 3D analytical
model for wellbore friction", JCPT 49(10), 2010): the length of the normal-plane load of
the tension T = -W in the curved path and of the weight,

    N = | T kappa - w_b sin I h | = sqrt((T kappa_h - w_b sin I)^2 + (T kappa_r)^2),

kappa_h, kappa_r the curvature in the high-side / right frame (:mod:`.survey`; for a
build kappa_h = dI/ds, and tension pulls the pipe to the high side, weight to the low
side).  The pipe's bending stiffness, buckling and the contact's position around the
hole are outside the soft-string model.

Splitting.  Each step transports the invariants as the vertical pipe does
(:func:`kernels.pipe_step`), then applies this source as an impulse that changes
the velocity only: the same increment dv on alpha and beta (5.26), so the forces W, T and
hence N and the end conditions are unchanged (Lie splitting, first order, like the
scheme).  Where w_b cos I = 0 and mu_s N = 0 the increment is 0 and the step is the
vertical pipe's.  The increment is implicit (backward Euler of the disc, a proximal step
per node): with the trial velocity u* (transported, plus the weight impulse dt w_b cos I /
(rho A)), the new velocity minimizes sum_i m_i (u_i - u*_i)^2 / 2 + dt mu_s N |u| over u,
m_a = rho A, m_t = rho J / r_po^2 (the masses of the two velocity components per length):
u = 0 if |(m_a u*_a, m_t u*_t)| <= dt mu_s N (stick, so a node whose velocity would
change sign within the step stops), else u_i = u*_i m_i s / (m_i s + dt mu_s N) with the
speed s = |u| > 0 the root of sum_i (m_i u*_i / (m_i s + dt mu_s N))^2 = 1.  The root
is found by Newton's method on the equivalent, nearly linear form psi(s) = 1 of
:func:`disc_factors`, branch-free: the cases (no wall force, stick, slip) are selects,
and the number of steps is not decided by a convergence test but by a derived error
bound, a fixed NEWTON_MAX = 4 in :func:`disc_prox` and per step in :func:`well_source`
the fewest that the largest G / |p| of the family's nodes allows
(:func:`newton_thresholds`), so that the truncation stays below 2^-60 |p|.  The nodes are
processed in passes over work rows of the records (:func:`well_source`), the ones with
square roots and divisions contiguous, so that they vectorize.

Nodes.  The source acts on the nodes whose velocity the step does not impose: axial nodes
0..N_a - 1 (the top has the hook-load, a force), torsional nodes 1..N_t - 1.  The half
cell at a velocity-imposed end (the interface, and the top for torsion) carries neither
weight nor friction: an O(dx) share of the load (w_b dx / 2 in W_L), which converges away
with the grid (tests/drillpipe/test_deviated.py).  Putting it into the end's force instead
(alpha +- dv/2, beta -+ dv/2) sends it into the pipe with the reflected invariant at the
next step and made the torsional steady state drift; so it is left out.  The two
families have their own grids; each node takes the other family's velocity and the axial
force linearly interpolated at its depth (indices and weights in the records, built
once), all from the level before the source, so the result does not depend on the order
of the nodes.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from .survey import parse_survey, sample

# Work rows of both records (one column per node), written by well_source each step:
# alpha + beta of the family, the trial contact velocity (axial, tangential), the impulse
# bound G, |p| and the speed s.
U_SUM, U_A, U_T, U_G, U_P, U_S = range(6)
# Rows of the axial record dev_a: alpha_a - beta_a (work), then data.
A_DIF, A_GCOS, A_KH, A_KR, A_WSIN, A_J, A_TH = range(6, 13)
# Rows of the torsional record dev_t: the interpolated axial force (work), then data.
T_W, T_KH, T_KR, T_WSIN, T_J, T_TH = range(6, 12)

TRUNCATION = 2.0 ** -60
"""Largest error of the Newton speed left by the step count, relative to |p| (chosen:
below the round-off of |p|, 2^-53, by a factor 128, so the fixed count adds nothing to
the round-off)."""
NEWTON_MAX = 4
"""Newton steps of :func:`disc_factors`: by its bound, enough for every G / |p| < 1 and
every mass ratio rho in [0.5, 2] (a tube has (1 + (r_pi / r_po)^2) / 2 in [0.5, 1)):
e_4 <= 18^-15 |p| = 1.5e-19 |p| <= TRUNCATION |p| at the worst case, mu = 2 and
g = 2/3, where 3 steps could leave 1.6e-9 |p| (tests/drillpipe/test_deviated_prox.py)."""


@numba.njit(cache=True, inline="always", error_model="numpy")
def _start(v_a, v_t, G, rho):
    """(|p|, s_0) of :func:`disc_factors`: |p| = |(v_a, rho v_t)| and the lower bound
    s_0 = (|p| - G) / max(1, rho) of the speed."""
    b = rho * v_t
    p = math.sqrt(v_a * v_a + b * b)
    return p, (p - G) * (1.0 / max(1.0, rho))


@numba.njit(cache=True, inline="always", error_model="numpy")
def _newton_step(s, G, l_2, a_1, a_2):
    """One Newton step on psi(s) = 1 (:func:`disc_factors`), a_i the squared velocity
    components: s + n_2 (sqrt(n_2) - r_1 r_2) / n_3, n_2 = a_1 r_2^2 + a_2 r_1^2, n_3 =
    a_1 r_2^3 + a_2 r_1^3, r_1 = s + G, r_2 = s + l_2."""
    r_1, r_2 = s + G, s + l_2
    t_1, t_2 = a_1 * r_2 * r_2, a_2 * r_1 * r_1
    n_2 = t_1 + t_2
    return s + n_2 * (math.sqrt(n_2) - r_1 * r_2) / (t_1 * r_2 + t_2 * r_1)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _factors(s, G, l_2, p):
    """(k_a, k_t) of :func:`disc_factors` from the speed s: 1 for G = 0, 0 for stick
    (|p| <= G), else s / (s + l_i); selects, and NaN for a NaN |p| (not taken as stick)."""
    r_1, r_2 = s + G, s + l_2
    k = s / (r_1 * r_2)
    k_a = 1.0 if G == 0.0 else (0.0 if p <= G else k * r_2)
    k_t = 1.0 if G == 0.0 else (0.0 if p <= G else k * r_1)
    return k_a, k_t


@numba.njit(cache=True, inline="always", error_model="numpy")
def disc_factors(v_a, v_t, G, rho):
    """Factors (k_a, k_t) of the backward-Euler step of the 2-D Coulomb disc: the new
    contact velocity is (k_a v_a, k_t v_t) (module doc).  Units of the axial mass: masses
    (1, rho), impulse bound G = dt mu_s N / m_a [m/s]; |p| = |(v_a, rho v_t)|.

    G = 0: (1, 1), the velocity unchanged.  Stick, |p| <= G: (0, 0).  Slip: k_i = s / (s +
    l_i), l_1 = G, l_2 = G / rho, with the speed s > 0 the root of psi(s) = 1,

        psi(s) = (v_a^2 / (s + l_1)^2 + v_t^2 / (s + l_2)^2)^(-1/2),

    the secular equation of the prox written, as for the trust-region step of More and
    Sorensen ("Computing a trust region step", SIAM J. Sci. Stat. Comput. 4(3), 1983), in
    the form that is nearly linear: psi is increasing and concave (psi'' = -3 psi Var(1/r)
    <= 0, r_i = s + l_i, the variance under the weights (v_i / r_i)^2 psi^2), and exactly
    linear for equal masses or one component zero.  Newton (:func:`_newton_step`) from the
    lower bound s_0 = (|p| - G) / max(1, rho) (psi(s_0) <= 1) therefore increases
    monotonically to the root, with e_{k+1} <= K e_k^2, K = sup |psi''| / (2 psi') over
    [s_0, s] <= (3/8) (l_1 - l_2)^2 / (r_min^2 r_max), r_min >= |p| / max(1, rho) there;
    with g = G / |p| and mu = max(rho, 1 / rho) that is K <= (3/8) g^2 (mu - 1)^2
    max(1, rho) / |p|, and the start is off by e_0 <= s_u - s_0 = (1 - g) (mu - 1) |p| /
    max(1, rho), s_u = (|p| - G) / min(1, rho) the upper bound, so

        e_k <= q^(2^k - 1) e_0,   q = K e_0 <= (3/8) g^2 (1 - g) (mu - 1)^3 <= (mu - 1)^3 / 18

    (the last at g = 2/3).  Here a fixed :data:`NEWTON_MAX` steps; :func:`well_source`
    takes per step the fewer that its nodes' g allow (:func:`newton_thresholds`).
    """
    p, s = _start(v_a, v_t, G, rho)
    l_2 = G * (1.0 / rho)
    a_1, a_2 = v_a * v_a, v_t * v_t
    for _ in range(NEWTON_MAX):
        s = _newton_step(s, G, l_2, a_1, a_2)
    return _factors(s, G, l_2, p)


@numba.njit(cache=True, error_model="numpy")
def disc_prox(v_a, v_t, G, rho):
    """Backward-Euler step of the 2-D Coulomb disc: the new contact velocity (v_a, v_t)
    (:func:`disc_factors`; its minimization in the module doc)."""
    k_a, k_t = disc_factors(v_a, v_t, G, rho)
    return k_a * v_a, k_t * v_t


@numba.njit(cache=True, inline="always", error_model="numpy")
def _threshold(m, k):
    """Largest G / |p| for which k Newton steps leave at most TRUNCATION |p|, m = mu - 1
    (:func:`newton_thresholds`); inf if k steps suffice for every G / |p| < 1."""
    r = (TRUNCATION / m) ** (1.0 / (2 ** k - 1)) / (0.375 * m ** 3)   # bound on g^2
    return math.inf if r >= 4.0 / 27.0 else math.sqrt(r)


@numba.njit(cache=True, error_model="numpy")
def newton_thresholds(rho):
    """(g_1, g_2, g_3): for G / |p| <= g_k, k Newton steps leave at most TRUNCATION |p|
    (the bound of :func:`disc_factors` with (1 - g) g^2 <= min(g^2, 4/27) and e_0 <= (mu -
    1) |p|: q^(2^k - 1) (mu - 1) <= TRUNCATION); inf where k steps suffice for all g.
    Above g_3, NEWTON_MAX = 4 steps, enough for rho in [0.5, 2]."""
    m = max(rho, 1.0 / rho) - 1.0
    return _threshold(m, 1), _threshold(m, 2), _threshold(m, 3)


@numba.njit(cache=True, inline="always")
def normal_force(T, kh, kr, wsin):
    """Soft-string normal force per length sqrt((T kappa_h - w_b sin I)^2 + (T kappa_r)^2)
    [N/m] (module doc), T the tension [N]."""
    x = T * kh - wsin
    y = T * kr
    return math.sqrt(x * x + y * y)


@numba.njit(cache=True)
def _sums(alpha, beta, total, difference):
    """total = alpha + beta (and difference = alpha - beta, if it has entries) on all
    nodes: the rows the interpolations read, two indexed loads per value instead of
    four."""
    for i in range(alpha.shape[0]):
        total[i] = alpha[i] + beta[i]
    for i in range(difference.shape[0]):
        difference[i] = alpha[i] - beta[i]


@numba.njit(cache=True)
def _gather_axial(sum_t, r, dev_a, n):
    """Work row U_T of dev_a: the contact velocity r_po Omega at the axial nodes 0..n - 1,
    Omega linearly interpolated from the torsional nodes (records' indices and weights),
    sum_t = alpha_t + beta_t."""
    j_row, th_row, out = dev_a[A_J], dev_a[A_TH], dev_a[U_T]
    for p in range(n):
        j = int(j_row[p])
        th = th_row[p]
        out[p] = r * 0.5 * ((1.0 - th) * sum_t[j] + th * sum_t[j + 1])


@numba.njit(cache=True)
def _gather_torsion(sum_a, dif_a, Z_a, dev_t, n):
    """Work rows U_A, T_W of dev_t: V and W at the torsional nodes 1..n - 1, linearly
    interpolated from the axial nodes (sum_a, dif_a = alpha_a +- beta_a)."""
    j_row, th_row, v_out, w_out = dev_t[T_J], dev_t[T_TH], dev_t[U_A], dev_t[T_W]
    for q in range(1, n):
        j = int(j_row[q])
        th = th_row[q]
        v_out[q] = 0.5 * ((1.0 - th) * sum_a[j] + th * sum_a[j + 1])
        w_out[q] = 0.5 * Z_a * ((1.0 - th) * dif_a[j] + th * dif_a[j + 1])


@numba.njit(cache=True)
def _interpolations(alpha_a, beta_a, alpha_t, beta_t, c, dev_a, dev_t):
    """The rows U_SUM, A_DIF of both families and the interpolated ones, U_T of dev_a and
    U_A, T_W of dev_t, of the current level (what :func:`well_source` and
    :func:`wall_power` read)."""
    _sums(alpha_a, beta_a, dev_a[U_SUM], dev_a[A_DIF])
    _sums(alpha_t, beta_t, dev_t[U_SUM], dev_t[U_SUM, :0])
    _gather_axial(dev_t[U_SUM], c[9], dev_a, alpha_a.shape[0] - 1)
    _gather_torsion(dev_a[U_SUM], dev_a[A_DIF], c[5], dev_t, alpha_t.shape[0] - 1)


@numba.njit(cache=True, error_model="numpy")
def _axial_trial(c, dev_a, n):
    """Work rows U_A (V plus the weight impulse dt B_F g cos I) and U_G (dt mu_s N / m_a)
    of the axial nodes 0..n - 1."""
    dt, dtm, hz = c[2], c[2] * c[7], -0.5 * c[5]
    gcos, kh, kr, wsin = dev_a[A_GCOS], dev_a[A_KH], dev_a[A_KR], dev_a[A_WSIN]
    total, dif, u_a, G = dev_a[U_SUM], dev_a[A_DIF], dev_a[U_A], dev_a[U_G]
    for p in range(n):
        u_a[p] = 0.5 * total[p] + dt * gcos[p]
        G[p] = dtm * normal_force(hz * dif[p], kh[p], kr[p], wsin[p])


@numba.njit(cache=True, error_model="numpy")
def _torsion_trial(c, dev_t, n):
    """Work rows U_T (r_po Omega) and U_G (dt mu_s N / m_a) of the torsional nodes
    1..n - 1, N from the interpolated force in T_W."""
    dtm, r = c[2] * c[7], c[9]
    kh, kr, wsin, W = dev_t[T_KH], dev_t[T_KR], dev_t[T_WSIN], dev_t[T_W]
    total, u_t, G = dev_t[U_SUM], dev_t[U_T], dev_t[U_G]
    for q in range(1, n):
        u_t[q] = r * 0.5 * total[q]
        G[q] = dtm * normal_force(-W[q], kh[q], kr[q], wsin[q])


@numba.njit(cache=True, error_model="numpy")
def _disc_start(dev, rho, g, lo, hi):
    """Work rows U_P, U_S (|p| and the start s_0 of :func:`disc_factors`) of the nodes
    lo..hi - 1 from U_A, U_T, U_G; returns the Newton steps they need: 1 plus the number
    of thresholds g (:func:`newton_thresholds`) that G / |p| of some slipping node
    exceeds (integer counts and row slices from 0, the loop forms that vectorize)."""
    u_a, u_t, G = dev[U_A, lo:hi], dev[U_T, lo:hi], dev[U_G, lo:hi]
    P, S = dev[U_P, lo:hi], dev[U_S, lo:hi]
    n_1 = n_2 = n_3 = 0
    for i in range(G.shape[0]):
        p, s = _start(u_a[i], u_t[i], G[i], rho)
        P[i], S[i] = p, s
        slip = p > G[i]
        n_1 += 1 if slip & (G[i] > g[0] * p) else 0
        n_2 += 1 if slip & (G[i] > g[1] * p) else 0
        n_3 += 1 if slip & (G[i] > g[2] * p) else 0
    return 1 + (n_1 > 0) + (n_2 > 0) + (n_3 > 0)


@numba.njit(cache=True, error_model="numpy")
def _newton_pass(dev, rho, lo, hi):
    """One Newton step (:func:`_newton_step`) of the speed row U_S, nodes lo..hi - 1 (row
    slices from 0: a loop from lo does not vectorize)."""
    u_a, u_t, G, S = dev[U_A, lo:hi], dev[U_T, lo:hi], dev[U_G, lo:hi], dev[U_S, lo:hi]
    inv_rho = 1.0 / rho
    for i in range(S.shape[0]):
        S[i] = _newton_step(S[i], G[i], G[i] * inv_rho, u_a[i] * u_a[i], u_t[i] * u_t[i])


@numba.njit(cache=True, error_model="numpy")
def _axial_update(alpha_a, beta_a, rho, dev_a, n):
    """The axial nodes' new velocity k_a U_A (:func:`_factors`) into alpha_a, beta_a."""
    total, u_a, G, P, S = dev_a[U_SUM], dev_a[U_A], dev_a[U_G], dev_a[U_P], dev_a[U_S]
    inv_rho = 1.0 / rho
    for p in range(n):
        k_a, _ = _factors(S[p], G[p], G[p] * inv_rho, P[p])
        dv = u_a[p] * k_a - 0.5 * total[p]
        alpha_a[p] += dv
        beta_a[p] += dv


@numba.njit(cache=True, error_model="numpy")
def _torsion_update(alpha_t, beta_t, rho, dev_t, n):
    """The torsional nodes' new velocity k_t Omega (:func:`_factors`) into alpha_t, beta_t."""
    total, G, P, S = dev_t[U_SUM], dev_t[U_G], dev_t[U_P], dev_t[U_S]
    inv_rho = 1.0 / rho
    for q in range(1, n):
        _, k_t = _factors(S[q], G[q], G[q] * inv_rho, P[q])
        d_omega = 0.5 * total[q] * (k_t - 1.0)
        alpha_t[q] += d_omega
        beta_t[q] += d_omega


@numba.njit(cache=True)
def well_source(alpha_a, beta_a, alpha_t, beta_t, c, dev_a, dev_t):
    """The weight and wall-friction source of one step in place (module doc).

    c: kernels.CONSTANTS (dt = c[2], mu_s / m_a = c[7], m_t / m_a = c[8], r_po = c[9],
    the Newton thresholds :func:`newton_thresholds` of m_t / m_a = c[10:13]).
    Each node's new velocity comes from the disc step (:func:`disc_factors`) of its trial
    velocity and goes on alpha and beta as the same increment, on the nodes whose velocity
    the step leaves free (axial 0..N_a - 1, torsional 1..N_t - 1).  In passes over the
    records' work rows, so that the ones with square roots and divisions run over
    contiguous rows and vectorize: the interpolations of each family's values at the
    other's nodes (indexed loads) and the trial velocities and bounds, all from the level
    before the source; the start of the disc's Newton iteration, with the number of steps
    the family's largest G / |p| needs (:func:`newton_thresholds`); that many Newton passes;
    the update of the state.
    """
    rho = c[8]
    N_a = alpha_a.shape[0] - 1
    N_t = alpha_t.shape[0] - 1
    _interpolations(alpha_a, beta_a, alpha_t, beta_t, c, dev_a, dev_t)
    _axial_trial(c, dev_a, N_a)
    _torsion_trial(c, dev_t, N_t)
    g = (c[10], c[11], c[12])
    for _ in range(_disc_start(dev_a, rho, g, 0, N_a)):
        _newton_pass(dev_a, rho, 0, N_a)
    for _ in range(_disc_start(dev_t, rho, g, 1, N_t)):
        _newton_pass(dev_t, rho, 1, N_t)
    _axial_update(alpha_a, beta_a, rho, dev_a, N_a)
    _torsion_update(alpha_t, beta_t, rho, dev_t, N_t)


def _interpolation(x: np.ndarray, nodes_dx: float, n_cells: int):
    """Index j of the node at or left of each x on a uniform grid of n_cells cells of size
    nodes_dx (j <= n_cells - 1) and the weight th of node j + 1."""
    j = np.minimum(np.floor(x / nodes_dx + 1e-12).astype(np.int64), n_cells - 1)
    th = np.clip(x / nodes_dx - j, 0.0, 1.0)
    return j.astype(float), th


def deviation_records(params, grid) -> tuple[np.ndarray, np.ndarray]:
    """The per-node records (dev_a, dev_t) of a pipe (DrillPipeParams) on its grid
    (PipeGrid), built once; empty (0, 0) arrays when params.survey is "" (the vertical
    pipe of (5.2b), no gravity, no wall).

    Both begin with the work rows U_SUM..U_S of :func:`well_source`.  dev_a then holds
    a work row A_DIF, B_F g cos I (the weight's acceleration), kappa_h, kappa_r, w_b sin I, the torsional
    interpolation index and weight; dev_t a work row T_W, then kappa_h, kappa_r, w_b sin I,
    the axial interpolation index and weight (DrillPipeParams has checked that the survey
    reaches L).
    """
    sv = parse_survey(params.survey, "DrillPipeParams.survey")
    if sv is None:
        return np.zeros((0, 0)), np.zeros((0, 0))
    w_b = params.B_F * params.rho * params.A * params.g
    path_a, path_t = sample(sv, grid.x_a), sample(sv, grid.x_t)
    dev_a = np.zeros((13, grid.N_a + 1))
    dev_a[A_GCOS] = params.B_F * params.g * np.cos(path_a.inc)
    dev_a[A_KH], dev_a[A_KR] = path_a.kappa_h, path_a.kappa_r
    dev_a[A_WSIN] = w_b * np.sin(path_a.inc)
    dev_a[A_J], dev_a[A_TH] = _interpolation(grid.x_a, grid.dx_t, grid.N_t)
    dev_t = np.zeros((12, grid.N_t + 1))
    dev_t[T_KH], dev_t[T_KR] = path_t.kappa_h, path_t.kappa_r
    dev_t[T_WSIN] = w_b * np.sin(path_t.inc)
    dev_t[T_J], dev_t[T_TH] = _interpolation(grid.x_t, grid.dx_a, grid.N_a)
    return dev_a, dev_t


@numba.njit(cache=True)
def wall_power(alpha_a, beta_a, alpha_t, beta_t, c, dev_a, dev_t, dx_a, dx_t):
    """(friction dissipation, weight power) of the current level [W]: the trapezoidal
    rule over the nodes the source acts on (:func:`well_source`) of mu_s N |u_i|^2 / |u|
    (the disc's force times the contact velocity, both families) and of w_b cos I V
    (axial), with the interpolations of :func:`well_source` (into the records' work
    rows).  The energy balance of the deviated pipe is dE/dt = P_top - P_bottom - D_k -
    D_wall + P_weight (tests/drillpipe/test_deviated.py)."""
    m_a = c[5] * c[2] / (c[0] * dx_a)   # rho A = Z_a / c_a, c_a = C_a dx_a / dt
    F_m = c[7] * m_a                     # mu_s
    N_a = alpha_a.shape[0] - 1
    N_t = alpha_t.shape[0] - 1
    _interpolations(alpha_a, beta_a, alpha_t, beta_t, c, dev_a, dev_t)
    D = 0.0
    P = 0.0
    for p in range(N_a):
        wgt = 0.5 * dx_a if p == 0 else dx_a
        v, v_t = 0.5 * (alpha_a[p] + beta_a[p]), dev_a[U_T, p]
        F = normal_force(-0.5 * c[5] * (alpha_a[p] - beta_a[p]), dev_a[A_KH, p],
                         dev_a[A_KR, p], dev_a[A_WSIN, p])
        speed = math.sqrt(v * v + v_t * v_t)
        if speed > 0.0:
            D += wgt * F_m * F * v * v / speed
        P += wgt * m_a * dev_a[A_GCOS, p] * v
    for q in range(1, N_t):
        v_a, w = dev_t[U_A, q], c[9] * 0.5 * (alpha_t[q] + beta_t[q])
        F = normal_force(-dev_t[T_W, q], dev_t[T_KH, q], dev_t[T_KR, q], dev_t[T_WSIN, q])
        speed = math.sqrt(v_a * v_a + w * w)
        if speed > 0.0:
            D += dx_t * F_m * F * w * w / speed
    return D, P


def steady_profile(params, grid, dev_a, dev_t, V_0: float, Omega_0: float, W_start: float,
                   T_start: float, from_top: bool) -> tuple[np.ndarray, np.ndarray]:
    """Steady sliding / rotating state of the deviated pipe: W on the axial nodes, T on the
    torsional nodes, for uniform V_0, Omega_0 (contact velocity u = (V_0, r_po Omega_0)).

    The steady equations of the module doc, dW/ds = -k_a rho A V_0 + w_b cos I - mu_s N
    V_0 / |u|, dT/ds = -k_t rho J Omega_0 - mu_s N r_po (r_po Omega_0) / |u| (the
    soft-string torque and drag of Johancsik et al. 1984), by Heun's rule node to node
    from W, T = W_start, T_start at the top (from_top) or at the bottom; the torque takes
    W interpolated at its nodes.  Not the scheme's discrete fixed point (an O(dx) start
    transient), run once per start.
    """
    p = params
    rhoA, rhoJ, r = p.rho * p.A, p.rho * p.J, p.r_po
    speed = math.hypot(V_0, r * Omega_0)
    fa = p.mu_s * V_0 / speed if speed > 0.0 else 0.0
    ft = p.mu_s * r * r * Omega_0 / speed if speed > 0.0 else 0.0

    def dW(W, i):
        N = normal_force(-W, dev_a[A_KH, i], dev_a[A_KR, i], dev_a[A_WSIN, i])
        return -p.k_a * rhoA * V_0 + rhoA * dev_a[A_GCOS, i] - fa * N

    W = np.empty(grid.N_a + 1)
    order = range(grid.N_a + 1) if from_top else range(grid.N_a, -1, -1)
    _march(W, list(order), W_start, dW, grid.dx_a if from_top else -grid.dx_a)
    j, th = dev_t[T_J].astype(np.int64), dev_t[T_TH]
    W_t = (1.0 - th) * W[j] + th * W[j + 1]

    def dT(T, i):
        N = normal_force(-W_t[i], dev_t[T_KH, i], dev_t[T_KR, i], dev_t[T_WSIN, i])
        return -p.k_t * rhoJ * Omega_0 - ft * N

    T = np.empty(grid.N_t + 1)
    order = range(grid.N_t + 1) if from_top else range(grid.N_t, -1, -1)
    _march(T, list(order), T_start, dT, grid.dx_t if from_top else -grid.dx_t)
    return W, T


def _march(f, nodes, start, rate, ds):
    """Heun's rule f[next] = f + ds/2 (rate(f, i) + rate(f + ds rate(f, i), next)) along
    the node sequence, in place."""
    f[nodes[0]] = start
    for i, k in zip(nodes[:-1], nodes[1:]):
        r0 = rate(f[i], i)
        f[k] = f[i] + 0.5 * ds * (r0 + rate(f[i] + ds * r0, k))
