"""Cut-surface transport (5.13)-(5.16) with the upwind scheme (5.44)."""
import math

import numba
import numpy as np
import pytest
from scipy.optimize import brentq

from drillcosim.fmus.bitrock.transport import (CutSurface, courant_number, depth_of_cut_per_blade,
                                    n_substeps, n_theta_courant_one, steady_depth_of_cut,
                                    steady_profile, transport_step)

N_BLADES = 6
OMEGA_0 = 2.0 * math.pi          # 60 rpm, Sec. 5.4 nominal
V_0 = 6e-3                       # m/s: d_n0 = 1 mm
D_N0 = 2.0 * math.pi * V_0 / (N_BLADES * OMEGA_0)


def courant_one_dt(omega, n_theta):
    """Time step with |C| = 1 (up to round-off)."""
    return 2.0 * math.pi / (abs(omega) * N_BLADES * n_theta)


def random_profile(n_theta, seed=0):
    y = np.random.default_rng(seed).uniform(-1e-3, 2e-3, n_theta + 1)
    y[0] = 0.0
    return y


def test_steady_depth_of_cut_is_c5():
    assert steady_depth_of_cut(V_0, OMEGA_0, N_BLADES) == pytest.approx(1e-3, rel=1e-15)


@pytest.mark.parametrize("k", [1, 7, 30])
def test_courant_one_shifts_by_one_cell_per_step(k):
    n_theta = 40
    dt = courant_one_dt(OMEGA_0, n_theta)
    y0 = np.abs(random_profile(n_theta))  # the blade cuts (Upsilon(1) >= 0): (5.14) holds
    y = y0.copy()
    for _ in range(k):
        assert transport_step(y, V_0, OMEGA_0, dt, N_BLADES) == 1
    p = np.arange(n_theta + 1)
    expected = np.where(p >= k, y0[np.maximum(p - k, 0)] + k * V_0 * dt, p * V_0 * dt)
    # C = 1 only to round-off: a few ulps of the profile per step
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-14 * k * np.abs(y0).max())


@pytest.mark.parametrize("k", [1, 7, 30])
def test_backward_courant_one_shifts_towards_theta_zero(k):
    """Regime (b): upwind from theta = 1, the blade leaves Upsilon(1) = 0 behind."""
    n_theta = 40
    dt = courant_one_dt(OMEGA_0, n_theta)
    y0 = random_profile(n_theta)
    y = y0.copy()
    for _ in range(k):
        assert transport_step(y, V_0, -OMEGA_0, dt, N_BLADES) == 1
    p = np.arange(n_theta + 1)
    q = n_theta - p
    expected = np.where(p <= n_theta - k, y0[np.minimum(p + k, n_theta)] + k * V_0 * dt,
                        q * V_0 * dt)
    # C = -1 only to round-off: a few ulps of the profile per step
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-14 * k * np.abs(y0).max())
    assert depth_of_cut_per_blade(y) == 0.0


def test_reversal_then_resume_restores_the_front_of_the_blade():
    """One cell back and one forward at |C| = 1: the uncut rock ahead of the blade returns."""
    n_theta = 40
    dt = courant_one_dt(OMEGA_0, n_theta)
    y = np.empty(n_theta + 1)
    steady_profile(y, D_N0)
    y0 = y.copy()
    transport_step(y, 0.0, -OMEGA_0, dt, N_BLADES)
    transport_step(y, 0.0, OMEGA_0, dt, N_BLADES)
    # C = +-1 only to round-off
    np.testing.assert_allclose(y, y0, rtol=0, atol=1e-15 * D_N0)


@pytest.mark.parametrize("n_theta, dt", [
    (166, 1e-3),     # nominal default: C = 0.996
    (100, 1e-3),     # C = 0.6
    (50, 9e-3),      # C = 2.7: three sub-steps
])
def test_steady_profile_is_a_fixed_point(n_theta, dt):
    surface = CutSurface(n_theta, N_BLADES, D_N0)
    y0 = surface.upsilon.copy()
    for _ in range(500):
        surface.step(V_0, OMEGA_0, dt)
    # a few ulps of d_n0 per sub-step over at most 1500 sub-steps
    assert np.abs(surface.upsilon - y0).max() <= 1e-12 * D_N0
    assert surface.d_n == pytest.approx(D_N0, rel=1e-12)
    assert surface.n_backward_steps == surface.n_lift_off_steps == 0


@pytest.mark.parametrize("ratio", np.linspace(0.0, 12.0, 97))
def test_substep_count_is_minimal_and_keeps_courant_at_most_one(ratio):
    c = ratio * (1.0 + 1e-15)
    m = n_substeps(c)
    assert m >= 1
    assert c / m <= 1.0 + 1e-12      # the documented round-off slack of n_substeps
    if m > 1:
        assert c / (m - 1) > 1.0


def test_substeps_land_on_dt():
    """C = 2.5: three sub-steps of dt/3, the same as three calls with dt/3."""
    n_theta = 40
    dt = 2.5 * courant_one_dt(OMEGA_0, n_theta)
    assert courant_number(OMEGA_0, N_BLADES, dt, n_theta) == pytest.approx(2.5, rel=1e-14)
    y0 = random_profile(n_theta)
    y = y0.copy()
    assert transport_step(y, V_0, OMEGA_0, dt, N_BLADES) == 3
    y3 = y0.copy()
    for _ in range(3):
        assert transport_step(y3, V_0, OMEGA_0, dt / 3, N_BLADES) == 1
    np.testing.assert_array_equal(y, y3)


def test_integer_courant_is_an_exact_shift():
    """C = 3: three exact one-cell sub-steps, i.e. a shift by 3 cells within dt."""
    n_theta = 40
    dt = 3.0 * courant_one_dt(OMEGA_0, n_theta)
    y0 = random_profile(n_theta)
    y = y0.copy()
    assert transport_step(y, V_0, OMEGA_0, dt, N_BLADES) == 3
    p = np.arange(n_theta + 1)
    expected = np.where(p >= 3, y0[np.maximum(p - 3, 0)] + V_0 * dt, p * V_0 * dt / 3)
    # C/3 = 1 only to round-off
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-14 * np.abs(y0).max())


def test_stick_grows_depth_of_cut_by_v_dt():
    """Regime (a): Omega_b = 0, no transport; every node but theta = 0 rises by V_b dt."""
    surface = CutSurface(100, N_BLADES, D_N0)
    y0 = surface.upsilon.copy()
    dt = 1e-3
    for k in range(1, 51):
        assert surface.step(V_0, 0.0, dt) == 1
        assert surface.d_n == pytest.approx(D_N0 + k * V_0 * dt, rel=1e-14)  # round-off of k sums
    np.testing.assert_allclose(surface.upsilon[1:], y0[1:] + 50 * V_0 * dt, rtol=1e-13, atol=0)
    assert surface.upsilon[0] == 0.0


def test_bit_bounce_is_reported_not_clamped():
    """Regime (c): the bit lifts during a stick; d_n < 0 is kept and counted."""
    surface = CutSurface(100, N_BLADES, D_N0)
    dt = 1e-3
    v_up = -0.13         # d_n crosses 0 between steps 7 and 8, never exactly at a step
    for k in range(1, 21):
        surface.step(v_up, 0.0, dt)
        assert surface.d_n == pytest.approx(D_N0 + k * v_up * dt, rel=1e-13)  # round-off of k sums
    n_negative = sum(D_N0 + k * v_up * dt < 0 for k in range(1, 21))
    assert n_negative > 0
    assert surface.n_lift_off_steps == n_negative
    assert surface.upsilon.min() < 0.0


def test_backward_steps_are_counted_and_cut_nothing():
    surface = CutSurface(100, N_BLADES, D_N0)
    for omega in (OMEGA_0, -0.3 * OMEGA_0, -0.1 * OMEGA_0, OMEGA_0):
        surface.step(V_0, omega, 1e-3)
        if omega < 0:
            assert surface.d_n == 0.0
    assert surface.n_backward_steps == 2
    assert surface.upsilon[0] == 0.0


def test_bad_input_leaves_state_and_raises():
    y = np.empty(11)
    steady_profile(y, D_N0)
    y0 = y.copy()
    for v, w, dt in [(math.nan, 1.0, 1e-3), (0.0, math.inf, 1e-3), (0.0, 1.0, 0.0)]:
        assert transport_step(y, v, w, dt, N_BLADES) == -1
        np.testing.assert_array_equal(y, y0)
    with pytest.raises(ValueError, match=r"bit-rock cut surface.*Omega_b = nan"):
        CutSurface(10, N_BLADES, D_N0).step(0.0, math.nan, 1e-3)


def test_default_cell_count_at_nominal_speed():
    n_theta = n_theta_courant_one(OMEGA_0, N_BLADES, 1e-3)
    assert n_theta == 166
    assert courant_number(OMEGA_0, N_BLADES, 1e-3, n_theta) <= 1.0
    assert courant_number(OMEGA_0, N_BLADES, 1e-3, n_theta + 1) > 1.0
    # an exact Courant-1 grid is found despite round-off in 2 pi / (n Omega_0 dt)
    omega = 2.0 * math.pi / (N_BLADES * 1e-3 * 200)
    assert n_theta_courant_one(omega, N_BLADES, 1e-3) == 200
    assert n_substeps(courant_number(omega, N_BLADES, 1e-3, 200)) == 1


# --- first-order convergence against the characteristics ---------------------------------
# Omega_b = Omega_0 (1 + A sin^2(w t)), V_b = V_0 (1 + B sin^2(w_v t)) for t >= 0, steady
# before.  Along a characteristic Upsilon rises by the bit's descent, so the exact depth of
# cut is d_n(t) = U_b(t) - U_b(s) with Phi_b(t) - Phi_b(s) = 2 pi / n (the delay form 2.7).
A, W = 0.8, 2.0 * math.pi * 1.3
B, W_V = 0.5, 2.0 * math.pi * 2.1


@numba.njit
def omega_b(t):
    return OMEGA_0 * (1.0 + A * math.sin(W * t) ** 2) if t > 0.0 else OMEGA_0


@numba.njit
def v_b(t):
    return V_0 * (1.0 + B * math.sin(W_V * t) ** 2) if t > 0.0 else V_0


def phi_b(t):
    return OMEGA_0 * (t + A * (t / 2 - math.sin(2 * W * t) / (4 * W))) if t > 0 else OMEGA_0 * t


def u_b(t):
    return V_0 * (t + B * (t / 2 - math.sin(2 * W_V * t) / (4 * W_V))) if t > 0 else V_0 * t


def exact_d_n(t):
    t_slow = 2 * math.pi / (N_BLADES * OMEGA_0)
    s = brentq(lambda s: phi_b(t) - phi_b(s) - 2 * math.pi / N_BLADES, t - 1.01 * t_slow, t)
    return u_b(t) - u_b(s)


@numba.njit
def run_transport(n_theta, dt, n_steps, d_n0, out):
    """Drive the kernel from compiled code, as the monolithic solver does (end-of-step V, Omega)."""
    y = np.empty(n_theta + 1)
    steady_profile(y, d_n0)
    for k in range(n_steps):
        t = (k + 1) * dt
        transport_step(y, v_b(t), omega_b(t), dt, N_BLADES)
        out[k] = depth_of_cut_per_blade(y)


@pytest.mark.parametrize("c_max", [0.8, 2.5])   # 2.5: the fast phases take sub-steps
def test_first_order_convergence_of_depth_of_cut(c_max):
    t_end = 1.2
    sizes = np.array([40, 80, 160, 320])
    errors = []
    for n_theta in sizes:
        n_steps = int(math.ceil(t_end * (1 + A) * OMEGA_0 * N_BLADES * n_theta / (2 * math.pi * c_max)))
        dt = t_end / n_steps
        d_n = np.empty(n_steps)
        run_transport(n_theta, dt, n_steps, D_N0, d_n)
        times = (np.arange(n_steps) + 1) * dt
        sample = slice(n_steps // 3, None, max(1, n_steps // 200))
        exact = np.array([exact_d_n(t) for t in times[sample]])
        errors.append(np.abs(d_n[sample] - exact).max())
    slope = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    # first-order upwind: slope -1; +-0.1 for the pre-asymptotic range of these grids
    assert -1.1 < slope < -0.9, (slope, errors)
    assert errors[-1] < 0.05 * D_N0


# --- kernel parity ------------------------------------------------------------------------
@pytest.mark.parametrize("v, w, dt", [
    (V_0, OMEGA_0, 1e-3), (V_0, 4.3 * OMEGA_0, 1e-3), (V_0, 0.0, 1e-3),
    (-0.1, 0.0, 1e-3), (V_0, -0.7 * OMEGA_0, 1e-3), (V_0, -3.2 * OMEGA_0, 1e-3),
    (math.nan, OMEGA_0, 1e-3),
])
def test_transport_kernel_parity(v, w, dt):
    y_jit = random_profile(60, seed=3)
    y_py = y_jit.copy()
    assert transport_step(y_jit, v, w, dt, N_BLADES) == transport_step.py_func(y_py, v, w, dt, N_BLADES)
    np.testing.assert_array_equal(y_jit, y_py)


def test_small_kernel_parity():
    y_jit, y_py = np.empty(31), np.empty(31)
    steady_profile(y_jit, D_N0)
    steady_profile.py_func(y_py, D_N0)
    np.testing.assert_array_equal(y_jit, y_py)
    assert depth_of_cut_per_blade(y_jit) == depth_of_cut_per_blade.py_func(y_py)
    assert steady_depth_of_cut(V_0, OMEGA_0, 6) == steady_depth_of_cut.py_func(V_0, OMEGA_0, 6)
    for c in (0.0, 0.3, 1.0, 2.5, -3.0):
        assert n_substeps(c) == n_substeps.py_func(c)
        assert courant_number(c, 6, 1e-3, 166) == courant_number.py_func(c, 6, 1e-3, 166)


def test_bounce_leaves_the_rock_it_met():
    """Regime (c): a blade above the rock (Upsilon(1) < 0) cuts nothing; the surface behind
    it is the rock it met, Upsilon(0) = Upsilon(1), not new rock at its tip."""
    n_theta = 40
    dt = courant_one_dt(OMEGA_0, n_theta)
    y = np.full(n_theta + 1, -5e-4)   # the whole surface lies 0.5 mm below the blades
    y[0] = -5e-4
    for _ in range(3 * n_theta):
        transport_step(y, 0.0, OMEGA_0, dt, N_BLADES)   # no axial motion
    np.testing.assert_allclose(y, -5e-4, rtol=0, atol=1e-15)  # no rock was created
    y[:] = -5e-4
    transport_step(y, 0.0, OMEGA_0, dt, N_BLADES)
    assert y[0] == pytest.approx(-5e-4, abs=1e-15)


def test_substeps_are_bounded():
    """A bit beyond MAX_SUBSTEPS Courant numbers is refused with the state untouched (a
    diverging BHA at 3e9 rad/s made one step take hours)."""
    from drillcosim.fmus.bitrock.transport import MAX_SUBSTEPS, SubstepBoundError
    dt, n_theta = 1e-3, 166
    y = np.zeros(n_theta + 1)
    omega_limit = MAX_SUBSTEPS * 2 * np.pi / (N_BLADES * dt * n_theta)
    assert transport_step(y, V_0, (1 - 1e-9) * omega_limit, dt, N_BLADES) == MAX_SUBSTEPS
    y[:] = 0.0
    assert transport_step(y, V_0, 1.001 * omega_limit, dt, N_BLADES) == -2
    assert transport_step(y, V_0, -1.001 * omega_limit, dt, N_BLADES) == -2
    assert not y.any()
    cut = CutSurface(n_theta, N_BLADES, 0.0)
    with pytest.raises(SubstepBoundError, match=r"Courant number .* more than MAX_SUBSTEPS = 1000"):
        cut.step(V_0, 3e9, dt)


def _ground_frame_flight(schedule, n_theta, dt):
    """Independent reference of regimes (a) and (c): the rock surface in the ground frame.

    The sector between two blades is N points z_j (depth, down positive) fixed in the
    ground; the blade stands at point b with the rock it meets there, z_front, uncut.  A
    step that turns (C = 1) moves the blade to the next point, whose rock it meets, then
    cuts it down to its tip: z_b = max(z_b, U_b).  A step in stick (C = 0) only moves the
    tip, and the wear-flat crushes the rock behind it: z_b = max(z_b, U_b).  Nothing else
    removes rock and nothing adds any.  Upsilon_p = U_b - z_{b-p}, Upsilon_0 = U_b - z_b,
    Upsilon_N = U_b - z_front.  Yields (steps, the Upsilon of the reference, turning)."""
    z = np.empty(n_theta)
    b, U = 0, 0.0
    z[b] = U
    for p in range(1, n_theta):
        z[(b - p) % n_theta] = U - D_N0 * p / n_theta
    z_front = U - D_N0
    for V, turning in schedule:
        if turning:
            b = (b + 1) % n_theta
            z_front = z[b]
        U += V * dt
        z[b] = max(z[b], U)
        ref = np.array([U - z[b]] + [U - z[(b - p) % n_theta] for p in range(1, n_theta)]
                       + [U - z_front])
        yield V, turning, ref


def test_flight_lands_on_the_surface_it_left():
    """Regimes (a) and (c) over a flight: lift-off in torsional stick, a flight turning
    more than two blade periods with a stick in the air, landing and cutting again.  At
    C = 1 and C = 0 the upwind update is exact, so the cut surface must equal the rock
    surface of the ground-frame reference (:func:`_ground_frame_flight`) at every node and
    step to round-off (bound set before running: 1e-15 m on values of ~1e-3 m summed over
    a few hundred steps)."""
    n_theta = 40
    dt = courant_one_dt(OMEGA_0, n_theta)
    schedule = ([(V_0, True)] * 30 + [(0.02, False)] * 15 + [(-0.1, False)] * 40
                + [(-0.02, True)] * 50 + [(0.03, True)] * 50 + [(0.05, False)] * 20
                + [(0.05, True)] * 60 + [(V_0, True)] * 80)
    y = np.empty(n_theta + 1)
    steady_profile(y, D_N0)
    flight = turning_in_flight = 0
    landed = False
    for V, turning, ref in _ground_frame_flight(schedule, n_theta, dt):
        assert transport_step(y, V, OMEGA_0 if turning else 0.0, dt, N_BLADES) == 1
        np.testing.assert_allclose(y, ref, rtol=0, atol=1e-15)
        if y[-1] < 0.0:
            flight += 1
            turning_in_flight += turning
        elif flight:
            landed = True
    # the schedule does what its docstring says
    assert turning_in_flight > 2 * n_theta and flight > turning_in_flight and landed
    assert y[-1] > 0.0 and y[0] == 0.0


def test_below_tip_is_min_zero_bit_for_bit():
    """The select of transport.below_tip gives numba's min(0.0, x) for every kind of x:
    signed zeros, NaN, infinities, subnormals (compared as bit patterns)."""
    from drillcosim.fmus.bitrock.transport import below_tip

    @numba.njit
    def numba_min(x):
        return min(0.0, x)

    xs = [0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, -5e-324, 1e-300, -1e-300, 1.0, -2.5]
    got = np.array([below_tip(x) for x in xs])
    want = np.array([numba_min(x) for x in xs])
    np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))
