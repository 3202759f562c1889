"""The pipe kernel against a plain two-pass reference of its upwind algorithm.

The reference below applies the old-level source (5.29) / (5.31) to every node, then
transports with (5.35a/b) (see kernels.upwind_family for why the source is taken at the
departure nodes), then the boundary conditions (5.32), (5.33), written out in plain
Python with whole-array copies.  Any change of pipe_step made for speed must reproduce it bit for bit: the same
IEEE operations in the same order (no fastmath, no FMA contraction), so the comparison
uses exact equality and no tolerance.
"""
import numpy as np
import pytest

from drillcosim.fmus.drillpipe import kernels as K
from drillcosim.fmus.drillpipe.grid import pipe_grid
from drillcosim.fmus.drillpipe.params import DrillPipeParams

P = DrillPipeParams()
G = pipe_grid(P)          # C_a = 1 (exact transport), C_t = 0.99898 at L = 1000 m, dt = 1 ms
STEPS = 300


def reference_family(alpha, beta, C, dt, k):
    """Source at every node, then upwind transport (5.35a/b) of one family, in place."""
    N = len(alpha) - 1
    h = 0.5 * k * dt
    s = [h * (alpha[p] + beta[p]) for p in range(N + 1)]
    g = [alpha[p] - s[p] for p in range(N + 1)]
    b = [beta[p] - s[p] for p in range(N + 1)]
    for p in range(1, N + 1):
        alpha[p] = (1.0 - C) * g[p] + C * g[p - 1]
    for p in range(N):
        beta[p] = (1.0 - C) * b[p] + C * b[p + 1]


def reference_step(alpha_a, beta_a, alpha_t, beta_t, V_L, Omega_L, H_0, Omega_0,
                   C_a, C_t, dt, k_a, k_t, Z_a, Z_t):
    """Steps 9, 1, 8, 2 of Algorithm 5.1 as in kernels.pipe_step, in plain Python."""
    reference_family(alpha_a, beta_a, C_a, dt, k_a)
    reference_family(alpha_t, beta_t, C_t, dt, k_t)
    alpha_a[0] = beta_a[0] - 2.0 * H_0 / Z_a                         # (5.32a)
    alpha_t[0] = 2.0 * Omega_0 - beta_t[0]                           # (5.32b)
    beta_a[-1] = 2.0 * V_L - alpha_a[-1]                             # (5.33a)
    beta_t[-1] = 2.0 * Omega_L - alpha_t[-1]                         # (5.33b)
    return (0.5 * Z_a * (alpha_a[-1] - beta_a[-1]), 0.5 * Z_t * (alpha_t[-1] - beta_t[-1]),
            0.5 * Z_t * (alpha_t[0] - beta_t[0]), 0.5 * (alpha_a[0] + beta_a[0]))


@pytest.mark.parametrize("N_a, N_t", [(G.N_a, G.N_t),      # C_a = 1, C_t < 1 (default grid)
                                      (57, 101),           # both C < 1, odd remainders
                                      (3, 2)])             # shorter than one vector
def test_pipe_step_equals_reference_over_random_steps(N_a, N_t):
    grid = pipe_grid(P, N_a, N_t)
    rng = np.random.default_rng(N_a)
    state = [rng.normal(size=n) for n in (N_a + 1, N_a + 1, N_t + 1, N_t + 1)]
    fast, ref = [a.copy() for a in state], [a.copy() for a in state]
    consts = (grid.C_a, grid.C_t, grid.dt, 0.3, 0.2, P.Z_a, P.Z_t)
    for _ in range(STEPS):
        inputs = (rng.normal(0.01, 0.01), rng.normal(6.0, 2.0), rng.normal(5e4, 1e4),
                  rng.normal(6.0, 1.0))
        assert (K.pipe_step(*fast, *inputs, np.array([*consts, 0.0, 0.0, 0.0]))
                == reference_step(*ref, *inputs, *consts))
    for x, y in zip(fast, ref):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("C", [1.0, 0.999, 0.5, 0.123])
def test_upwind_family_equals_reference(C):
    rng = np.random.default_rng(3)
    alpha, beta = rng.normal(size=201), rng.normal(size=201)
    a_ref, b_ref = alpha.copy(), beta.copy()
    for _ in range(STEPS):
        K.upwind_family(alpha, beta, C, 1e-3, 0.3)
        reference_family(a_ref, b_ref, C, 1e-3, 0.3)
        alpha[0], a_ref[0] = (v := rng.normal()), v       # fresh boundary inflow each step
        beta[-1], b_ref[-1] = (v := rng.normal()), v
    np.testing.assert_array_equal(alpha, a_ref)
    np.testing.assert_array_equal(beta, b_ref)
