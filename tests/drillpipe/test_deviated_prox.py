"""The disc step of the deviated pipe's wall friction (deviation.disc_factors and the node
passes of deviation.well_source): its Newton iteration on psi(s) = 1 against the speed
found by bisection of the secular equation, in long double, independent of the kernel.

The iteration's error bound (deviation.disc_factors): from s_0 = (|p| - G) / max(1, rho),
k Newton steps leave

    0 <= s - s_k <= q^(2^k - 1) e_0,   q = (3/8) g^2 (1 - g) (mu - 1)^3,
                                       e_0 = (1 - g) (mu - 1) |p| / max(1, rho),

g = G / |p| in (0, 1), mu = max(rho, 1 / rho), for the mass ratios rho in [0.5, 2] (a tube
has (1 + (r_pi / r_po)^2) / 2 in [0.5, 1)).  Allowances, stated before the runs: the long
double iteration and bisection round-off, 64 eps_ld |p| (a few roundings of eps_ld / 2 per
step, eps_ld = 2^-63); the float64 kernel against the converged speed, 16 eps |p| (the
bound leaves at most TRUNCATION = 2^-60 |p|; about 8 roundings of eps / 2 in the last step
and the output, times max(1, rho, 1 / rho) <= 2, doubled).
"""
import numpy as np
import pytest

from drillcosim.fmus.drillpipe import deviation as D

LD = np.longdouble
EPS_LD = float(np.finfo(LD).eps)
EPS = float(np.finfo(float).eps)


def _samples(n, rho_lo, rho_hi, g_lo=1e-8, seed=3):
    """float64 trial velocities (v_a, v_t), bounds G and the mass ratio: |p| log-uniform
    over 1e-4..10 m/s, direction uniform (plus the 1-D cases), g = G / |p| half uniform
    on (0, 1), half log-uniform from g_lo, plus the corner g = 2/3 at both ends of rho."""
    rng = np.random.default_rng(seed)
    rho = rng.uniform(rho_lo, rho_hi, n)
    rho[:4] = rho_lo, rho_hi, rho_lo, rho_hi
    p = 10.0 ** rng.uniform(-4, 1, n)
    phi = rng.uniform(0.0, 2 * np.pi, n)
    phi[4:8] = 0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi
    g = np.where(rng.random(n) < 0.5, rng.uniform(0.0, 1.0, n),
                 10.0 ** rng.uniform(np.log10(g_lo), 0.0, n))
    g[:4] = 2.0 / 3.0
    g = np.clip(g, g_lo, 1.0 - 1e-9)
    i = np.arange(n)
    v_a = np.where(np.isin(i, [5, 7]), 0.0, p * np.cos(phi))
    v_t = np.where(np.isin(i, [4, 6]), 0.0, p * np.sin(phi) / rho)
    return v_a, v_t, g * np.hypot(v_a, rho * v_t), rho


def _secular(s, v_a, v_t, G, rho):
    return (v_a / (s + G)) ** 2 + (v_t / (s + G / rho)) ** 2 - 1


def _root(v_a, v_t, G, rho):
    """The speed by 200 bisections of the secular equation (decreasing in s) on the
    bracket [(|p| - G) / max(1, rho), (|p| - G) / min(1, rho)], long double."""
    v_a, v_t, G, rho = (np.asarray(x, LD) for x in (v_a, v_t, G, rho))
    p = np.sqrt(v_a ** 2 + (rho * v_t) ** 2)
    lo = (p - G) / np.maximum(1, rho)
    hi = (p - G) / np.minimum(1, rho)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        up = _secular(mid, v_a, v_t, G, rho) > 0
        lo, hi = np.where(up, mid, lo), np.where(up, hi, mid)
    return 0.5 * (lo + hi), p


def _newton(v_a, v_t, G, rho, k):
    """k textbook Newton steps s += (1 - psi) / psi', psi' = psi^3 (v_a^2 / r_1^3 + v_t^2 /
    r_2^3), from s_0, in long double."""
    v_a, v_t, G, rho = (np.asarray(x, LD) for x in (v_a, v_t, G, rho))
    p = np.sqrt(v_a ** 2 + (rho * v_t) ** 2)
    s = (p - G) / np.maximum(1, rho)
    for _ in range(k):
        r_1, r_2 = s + G, s + G / rho
        psi = (v_a ** 2 / r_1 ** 2 + v_t ** 2 / r_2 ** 2) ** -0.5
        s = s + (1 - psi) / (psi ** 3 * (v_a ** 2 / r_1 ** 3 + v_t ** 2 / r_2 ** 3))
    return s


def _bound(g, rho, p, k):
    mu = np.maximum(rho, 1 / rho) - 1
    q = 0.375 * g ** 2 * (1 - g) * mu ** 3
    return q ** (2 ** k - 1) * (1 - g) * mu * p / np.maximum(1, rho)


@pytest.mark.parametrize("rho_range", [(0.5, 1.0), (1.0, 2.0)])
def test_newton_error_bound(rho_range):
    """1, 2, 3 steps: below the root and within the bound; the bound of 3 steps is at most
    1.6e-9 |p| and that of NEWTON_MAX = 4 steps at most TRUNCATION |p|."""
    v_a, v_t, G, rho = _samples(4000, *rho_range)
    s, p = _root(v_a, v_t, G, rho)
    p, g = np.asarray(p, float), np.asarray(G / p, float)
    allow = 64 * EPS_LD * p
    for k in (1, 2, 3):
        s_k = _newton(v_a, v_t, G, rho, k)
        err = np.asarray(s - s_k, float)
        assert np.all(err >= -allow), k                        # monotone from below
        assert np.all(err <= _bound(g, rho, p, k) + allow), k
    assert np.max(_bound(g, rho, p, 3) / p) <= 1.6e-9
    assert np.max(_bound(g, rho, p, D.NEWTON_MAX) / p) <= D.TRUNCATION


@pytest.mark.parametrize("rho_range", [(0.5, 1.0), (1.0, 2.0)])
def test_disc_prox_against_the_converged_speed(rho_range):
    """The float64 disc step (NEWTON_MAX steps) against the converged speed: slip to
    16 eps |p| in the momentum norm |(du_a, rho du_t)|; stick (G >= |p|) exactly 0; G = 0
    the velocity unchanged, bit for bit."""
    v_a, v_t, G, rho = _samples(4000, *rho_range, seed=5)
    s, p = _root(v_a, v_t, G, rho)
    ref_a = np.asarray(v_a * s / (s + G), float)
    ref_t = np.asarray(v_t * s / (s + G / np.asarray(rho, LD)), float)
    for i in range(v_a.size):
        a, t = D.disc_prox(v_a[i], v_t[i], G[i], rho[i])
        err = np.hypot(a - ref_a[i], rho[i] * (t - ref_t[i]))
        assert err <= 16 * EPS * float(p[i]), (i, err / float(p[i]))
        assert D.disc_prox(v_a[i], v_t[i], 1.0001 * float(p[i]), rho[i]) == (0.0, 0.0)
        assert D.disc_prox(v_a[i], v_t[i], 0.0, rho[i]) == (v_a[i], v_t[i])


@pytest.mark.parametrize("rho, g_hi, steps", [(0.5, 1.0, 4), (0.8493, 1.0, 3),
                                              (0.8493, 1e-3, 2), (1.0, 1.0, 1)])
def test_node_passes_take_the_steps_their_g_needs(rho, g_hi, steps):
    """The node passes of well_source on a record of trial velocities and bounds: the
    Newton count from newton_thresholds (4 for rho = 0.5, the worst case; 3 for the
    chapter-5 tube, rho = (1 + (0.056 / 0.067)^2) / 2 = 0.8493; 2 there when all g <= 1e-3
    > g_1; 1 for equal masses, where psi is linear) and the speed to 16 eps |p|."""
    n = 1000
    v_a, v_t, G, _ = _samples(n, rho, rho, g_lo=1e-6, seed=11)
    G = np.minimum(G, g_hi * np.hypot(v_a, rho * v_t))
    dev = np.zeros((12, n))
    dev[D.U_A], dev[D.U_T], dev[D.U_G] = v_a, v_t, G
    k = D._disc_start(dev, rho, D.newton_thresholds(rho), 0, n)
    assert k == steps
    for _ in range(k):
        D._newton_pass(dev, rho, 0, n)
    s, p = _root(v_a, v_t, G, np.full(n, rho))
    assert np.all(np.abs(dev[D.U_S] - np.asarray(s, float)) <= 16 * EPS * np.asarray(p, float))
