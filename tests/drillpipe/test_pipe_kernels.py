"""Drill-pipe kernels: numba/Python parity, conversions (5.26)-(5.27), boundary conditions."""
import numba
import numpy as np
import pytest

from drillcosim.fmus.drillpipe import kernels as K
from drillcosim.fmus.drillpipe.grid import pipe_grid
from drillcosim.fmus.drillpipe.params import DrillPipeParams

P = DrillPipeParams()
G = pipe_grid(P)
RNG = np.random.default_rng(7)


def _state():
    """Random invariants of both families (values of the order of the steady state)."""
    return [RNG.normal(size=n) for n in (G.N_a + 1, G.N_a + 1, G.N_t + 1, G.N_t + 1)]


def _consts(C_a=G.C_a, C_t=G.C_t, dt=G.dt, k_a=0.3, k_t=0.2):
    """The constants c of kernels.CONSTANTS (no wall friction: the vertical pipe, which
    reads neither the mass ratio nor its Newton thresholds)."""
    return np.array([C_a, C_t, dt, k_a, k_t, P.Z_a, P.Z_t, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def _scalars():
    return (0.01, 6.0, 56.6e3, 2 * np.pi, _consts())


def _copy(arrays):
    return [a.copy() for a in arrays]


def test_parity_scalar_kernels():
    cases = [(K.velocity, (0.3, -0.7)), (K.force, (0.3, -0.7, P.Z_a)),
             (K.alpha_top_hookload, (0.2, 56.6e3, P.Z_a)), (K.velocity_end, (0.2, 0.01)),
             (K.steady_force, (-56.6e3, 0.01, 0.1, P.Z_a, P.c_a, 1000.0))]
    for f, args in cases:
        assert f(*args) == f.py_func(*args), f.__name__


def test_parity_pipe_step_and_upwind():
    # Exact equality: same IEEE operations in the same order (no fastmath), so no tolerance.
    s = _state()
    a, b = _copy(s), _copy(s)
    out_nb = K.pipe_step(*a, *_scalars())
    out_py = K.pipe_step.py_func(*b, *_scalars())
    assert out_nb == out_py
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    a, b = _copy(s[:2]), _copy(s[:2])
    K.upwind_family(*a, 0.7, G.dt, 0.3)
    K.upwind_family.py_func(*b, 0.7, G.dt, 0.3)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_parity_array_kernels():
    s = _state()
    assert K.boundary_outputs(*s, P.Z_a, P.Z_t) == K.boundary_outputs.py_func(*s, P.Z_a, P.Z_t)
    for f, args in [(K.family_energy, (s[0], s[1], P.Z_a, P.c_a, G.dx_a)),
                    (K.family_dissipation, (s[0], s[1], 0.3, P.Z_a, P.c_a, G.dx_a))]:
        assert f(*args) == f.py_func(*args), f.__name__
    outs = []
    for f in (K.steady_state, K.steady_state.py_func):
        arrays = [np.empty_like(x) for x in s]
        f(*arrays, (0.01, 56.6e3, 6.0, 1e4), (0.3, P.Z_a, P.c_a, G.dx_a), (0.2, P.Z_t, P.c_t, G.dx_t))
        outs.append(arrays)
    for x, y in zip(*outs):
        np.testing.assert_array_equal(x, y)
    v, f = RNG.normal(size=9), RNG.normal(size=9)
    res = []
    for conv in (K.to_invariants, K.to_invariants.py_func):
        al, be = np.empty(9), np.empty(9)
        conv(v, f, P.Z_a, al, be)
        res.append((al, be))
    np.testing.assert_array_equal(res[0][0], res[1][0])
    np.testing.assert_array_equal(res[0][1], res[1][1])
    for conv in (K.from_invariants, K.from_invariants.py_func):
        vv, ff = np.empty(9), np.empty(9)
        conv(res[0][0], res[0][1], P.Z_a, vv, ff)
        res.append((vv, ff))
    np.testing.assert_array_equal(res[2][0], res[3][0])
    np.testing.assert_array_equal(res[2][1], res[3][1])


def test_invariants_round_trip_and_definition():
    V, W = RNG.normal(0.01, 0.01, 50), RNG.normal(-5e4, 1e4, 50)
    al, be, V2, W2 = (np.empty(50) for _ in range(4))
    K.to_invariants(V, W, P.Z_a, al, be)
    np.testing.assert_allclose(al, V + P.c_a / (P.A * P.E) * W, rtol=1e-14)  # (5.26a)
    np.testing.assert_allclose(be, V - P.c_a / (P.A * P.E) * W, rtol=1e-14)  # (5.26b)
    K.from_invariants(al, be, P.Z_a, V2, W2)
    # V is recovered from alpha + beta with |W/Z| >> |V|, so its error is ulps of W/Z.
    atol = 8 * np.finfo(float).eps * np.abs(W / P.Z_a).max()
    np.testing.assert_allclose(V2, V, rtol=0, atol=atol)
    np.testing.assert_allclose(W2, W, rtol=1e-14)


def test_boundary_conditions_hold_on_the_new_level():
    s = _state()
    V_L, Omega_L, H_0, Omega_0 = 0.02, 5.5, 4.2e4, 6.5
    W_L, T_L, T_0, V_0 = K.pipe_step(*s, V_L, Omega_L, H_0, Omega_0, _consts())
    a_a, b_a, a_t, b_t = s
    tol = 1e-13  # a few ulps of the O(1) invariants
    assert K.force(a_a[0], b_a[0], P.Z_a) == pytest.approx(-H_0, rel=tol)          # (5.5a)
    assert K.velocity(a_t[0], b_t[0]) == pytest.approx(Omega_0, rel=tol)           # (5.5b)
    assert K.velocity(a_a[-1], b_a[-1]) == pytest.approx(V_L, abs=tol)             # (5.6a)
    assert K.velocity(a_t[-1], b_t[-1]) == pytest.approx(Omega_L, rel=tol)         # (5.6b)
    assert W_L == K.force(a_a[-1], b_a[-1], P.Z_a) == pytest.approx(P.Z_a * (a_a[-1] - V_L))
    assert T_L == K.force(a_t[-1], b_t[-1], P.Z_t)                                 # (5.43b)
    assert T_0 == K.force(a_t[0], b_t[0], P.Z_t) and V_0 == K.velocity(a_a[0], b_a[0])


def test_pipe_step_inside_an_njit_loop_equals_python_loop():
    # The monolithic solver calls pipe_step from compiled code; same numbers bit for bit.
    @numba.njit
    def run(a_a, b_a, a_t, b_t, n, c):
        W_L = 0.0
        for i in range(n):
            W_L = K.pipe_step(a_a, b_a, a_t, b_t, 0.01, 6.0, 5e4 + i, 6.0, c)[0]
        return W_L

    s = _state()
    a, b = _copy(s), _copy(s)
    W_jit = run(*a, 50, _consts())
    for i in range(50):
        W_py = K.pipe_step(*b, 0.01, 6.0, 5e4 + i, 6.0, _consts())[0]
    assert W_jit == W_py
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
