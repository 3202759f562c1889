"""State-dependent delay (2.7)-(2.8) / (4.5)-(4.6) on a ring buffer with a moving pointer."""
import math

import numba
import numpy as np
import pytest
from scipy.optimize import brentq

from drillcosim.fmus.bitrock.delay import DelayHistory, DelayHistoryTooShort, delay_init, delay_step

N_BLADES = 6
BLADE = 2.0 * math.pi / N_BLADES
OMEGA_0 = 2.0 * math.pi          # 60 rpm, Sec. 5.4 nominal
V_0 = 6e-3                       # m/s: d_n0 = 1 mm
T_N0 = BLADE / OMEGA_0           # 1/6 s
DT = 1e-3


def test_constant_speed_delay_is_exact():
    history = DelayHistory(N_BLADES, OMEGA_0, V_0, capacity=400)
    assert history.t_n == pytest.approx(T_N0, rel=1e-15)
    for k in range(1, 2001):
        t = k * DT
        t_n, d_n = history.step(t, OMEGA_0 * t, V_0 * t)
        # round-off of angles up to 2 pi * 2 rad and their differences
        assert abs(t_n - T_N0) < 1e-12
        assert abs(d_n - V_0 * T_N0) < 1e-14
    assert history.lag == 0.0


@numba.njit
def constant_speed_error(n_steps, capacity):
    """Drive the kernel from compiled code, as the monolithic solver does."""
    ring_t, ring_phi, ring_u = np.empty(capacity), np.empty(capacity), np.empty(capacity)
    idx, out = np.zeros(3, dtype=np.int64), np.empty(3)
    delay_init(0.0, 0.0, 0.0, OMEGA_0, V_0, BLADE, ring_t, ring_phi, ring_u, idx, out)
    err = 0.0
    for k in range(1, n_steps + 1):
        t = k * DT
        if delay_step(t, OMEGA_0 * t, V_0 * t, BLADE, ring_t, ring_phi, ring_u, idx, out) != 0:
            return math.inf
        err = max(err, abs(out[0] - T_N0))
    return err


def test_compiled_caller_gets_the_exact_delay():
    assert constant_speed_error(5000, 300) < 1e-12       # round-off of angles up to 30 rad


def test_pointer_moves_at_most_once_per_sample():
    """O(1) amortized look-up: count the pointer moves, per step and in total."""
    history = DelayHistory(N_BLADES, OMEGA_0, V_0, capacity=1000)
    speeds = [OMEGA_0] * 300 + [0.0] * 200 + [3.0 * OMEGA_0] * 300 + [0.5 * OMEGA_0] * 700
    phi, moves = 0.0, []
    for k, omega in enumerate(speeds, start=1):
        phi += omega * DT
        before = history.pointer_moves
        history.step(k * DT, phi, V_0 * k * DT)
        moves.append(history.pointer_moves - before)
    samples_written = int(history.idx[0])
    assert sum(moves) <= samples_written
    assert max(moves) <= 3 + 1          # speed ratio now / then, plus one
    assert max(moves[:300]) <= 1        # steady rotation: one sample passed per step


def analytic_stick_history(t, t_a, t_b, omega_2, v_1, v_s, v_2):
    """Phi_b, U_b of: steady (Omega_0, v_1) up to t_a, stick (0, v_s) to t_b, then (omega_2, v_2)."""
    phi_s = OMEGA_0 * t_a
    u_a = v_1 * t_a
    u_b_ = u_a + v_s * (t_b - t_a)
    if t <= t_a:
        return OMEGA_0 * t, v_1 * t
    if t <= t_b:
        return phi_s, u_a + v_s * (t - t_a)
    return phi_s + omega_2 * (t - t_b), u_b_ + v_2 * (t - t_b)


def analytic_root(y, t_a, t_b, omega_2):
    """Latest s with Phi_b(s) = y for the history above."""
    phi_s = OMEGA_0 * t_a
    return y / OMEGA_0 if y < phi_s else t_b + (y - phi_s) / omega_2


@pytest.mark.parametrize("v_s", [0.0, 2e-3, -5e-3])
def test_delay_through_torsional_stick_is_analytic(v_s):
    t_a, t_b, omega_2, v_1, v_2 = 0.5, 0.9, 2.0 * OMEGA_0, V_0, 1.5 * V_0
    args = (t_a, t_b, omega_2, v_1, v_s, v_2)
    history = DelayHistory(N_BLADES, OMEGA_0, V_0, capacity=400)
    grew = []
    for k in range(1, 1501):
        t = k * DT
        phi, u = analytic_stick_history(t, *args)
        t_n, d_n = history.step(t, phi, u)
        s = analytic_root(phi - BLADE, t_a, t_b, omega_2)
        u_s = analytic_stick_history(s, *args)[1]
        # round-off of angles and positions of order 10 rad and 1e-2 m
        assert abs(t_n - (t - s)) < 1e-11, t
        assert abs(d_n - (u - u_s)) < 1e-13, t
        if t_a < t <= t_b:
            grew.append(t_n)
    assert np.all(np.diff(grew) > 0)                     # the delay grows during the stick
    assert grew[-1] == pytest.approx(t_b - t_a + T_N0, rel=1e-12)
    assert history.t_n == pytest.approx(BLADE / omega_2, rel=1e-12)


def test_latest_root_when_the_previous_blade_stood_at_the_target_angle():
    """Binary-exact numbers: the target hits the stick angle exactly; (2.8) has an interval
    of roots and the latest one (the end of the stick) is the surface the blade left."""
    blade, omega, dt = 0.25, 2.0, 2.0 ** -6            # delay 1/8 s = 8 steps
    ring = [np.zeros(64) for _ in range(3)]
    idx, out = np.zeros(3, dtype=np.int64), np.empty(3)
    delay_init(0.0, 0.0, 0.0, omega, 1.0, blade, *ring, idx, out)
    phi, u = 0.0, 0.0
    for k in range(1, 41):                              # turn 8 steps, stick 16, turn 16
        w = 0.0 if 8 < k <= 24 else omega
        phi += w * dt
        u += (3.0 if 8 < k <= 24 else 1.0) * dt         # the bit sinks faster while it sticks
        assert delay_step(k * dt, phi, u, blade, *ring, idx, out) == 0
        if k == 32:                                     # phi - blade = the stick angle 0.25
            assert phi - blade == 0.25
            assert out[0] == 8 * dt                     # root at the end of the stick, k = 24
            assert out[1] == 8 * dt


def test_long_stick_costs_no_buffer():
    history = DelayHistory(N_BLADES, OMEGA_0, V_0, capacity=200)
    phi = 0.0
    for k in range(1, 3001):          # stick of 2.8 s = 2800 steps in a buffer of 200
        phi = OMEGA_0 * min(k, 200) * DT
        history.step(k * DT, phi, V_0 * k * DT)
    assert history.t_n == pytest.approx(3.0 - 0.2 + T_N0, rel=1e-12)
    # 2 initial samples, 200 while turning, 1 for the end of the flat run (kept updated)
    assert int(history.idx[0]) == 2 + 200 + 1


def test_backward_rotation_is_a_stick_of_the_cut_front():
    """Phi_hat = max Phi_b: backward turning and its return freeze the look-up; lag is reported."""
    history = DelayHistory(N_BLADES, OMEGA_0, V_0, capacity=400)
    phi = 0.0
    phis = []
    for k in range(1, 601):
        omega = OMEGA_0 if k <= 300 else (-0.5 * OMEGA_0 if k <= 340 else OMEGA_0)
        phi += omega * DT
        phis.append(phi)
        t = k * DT
        t_n, _ = history.step(t, phi, V_0 * t)
        phi_hat = max(phis)
        assert history.lag == pytest.approx(phi_hat - phi, abs=1e-12)
        if 300 < k <= 360:            # back 40 steps at half speed, the return takes 20
            assert history.lag > 0 or k == 360
            assert t_n == pytest.approx(t - 0.3 + T_N0, rel=1e-9)


def test_buffer_too_short_raises_with_time_and_length():
    history = DelayHistory(N_BLADES, OMEGA_0, V_0, capacity=100)
    with pytest.raises(DelayHistoryTooShort,
                       match=r"bit-rock delay: at t = 0\.099 s the delay t_n needs 101 stored "
                             r"samples but the history holds 100"):
        for k in range(1, 1000):
            history.step(k * DT, OMEGA_0 * k * DT, V_0 * k * DT)
    assert int(history.idx[0]) == 100                  # the failed step changed nothing


def test_time_must_advance():
    history = DelayHistory(N_BLADES, OMEGA_0, V_0, capacity=10)
    history.step(DT, OMEGA_0 * DT, V_0 * DT)
    with pytest.raises(ValueError, match=r"bit-rock delay: cannot record t = 0\.001 s"):
        history.step(DT, OMEGA_0 * DT, V_0 * DT)
    with pytest.raises(ValueError, match="nan"):
        history.step(2 * DT, math.nan, V_0 * DT)


# --- second-order convergence for a smooth history -----------------------------------------
# Omega_b = Omega_0 + A sin(w t), V_b = V_0 (1 + B sin(w_v t)) for t >= 0, steady before.
A, W, B, W_V = 0.6 * OMEGA_0, 2 * math.pi * 1.3, 0.5, 2 * math.pi * 2.1


def phi_b(t):
    return OMEGA_0 * t + (A / W) * (1 - math.cos(W * t)) if t > 0 else OMEGA_0 * t


def u_b(t):
    return V_0 * (t + (B / W_V) * (1 - math.cos(W_V * t))) if t > 0 else V_0 * t


def test_second_order_convergence_of_depth_of_cut():
    """Linear interpolation of the samples: error O(dt^2)."""
    t_end = 1.0
    steps = np.array([250, 500, 1000, 2000])
    errors = []
    for n_steps in steps:
        dt = t_end / n_steps
        history = DelayHistory(N_BLADES, OMEGA_0, V_0, capacity=1000)
        err = 0.0
        for k in range(1, n_steps + 1):
            t = k * dt
            _, d_n = history.step(t, phi_b(t), u_b(t))
            if k % (n_steps // 250) == 0:
                s = brentq(lambda s: phi_b(t) - phi_b(s) - BLADE, t - 1.01 * BLADE / (OMEGA_0 - A), t,
                           xtol=1e-15)
                err = max(err, abs(d_n - (u_b(t) - u_b(s))))
        errors.append(err)
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    # linear interpolation: slope -2; +-0.15 for the pre-asymptotic range of these steps
    assert -2.15 < slope < -1.85, (slope, errors)


# --- kernel parity ------------------------------------------------------------------------
def test_delay_kernel_parity():
    def fresh():
        ring = [np.zeros(400) for _ in range(3)]
        idx, out = np.zeros(3, dtype=np.int64), np.empty(3)
        return ring, idx, out

    (rj, ij, oj), (rp, ip, op) = fresh(), fresh()
    delay_init(0.0, 0.1, 0.2, OMEGA_0, V_0, BLADE, *rj, ij, oj)
    delay_init.py_func(0.0, 0.1, 0.2, OMEGA_0, V_0, BLADE, *rp, ip, op)
    rng = np.random.default_rng(1)
    phi = 0.1
    for k in range(1, 400):
        phi += rng.choice([0.0, -0.3, 1.0, 2.5]) * OMEGA_0 * DT
        t, u = k * DT, 0.2 + V_0 * k * DT
        assert delay_step(t, phi, u, BLADE, *rj, ij, oj) == delay_step.py_func(t, phi, u, BLADE, *rp, ip, op)
        np.testing.assert_array_equal(oj, op)
        np.testing.assert_array_equal(ij, ip)
    for a, b in zip(rj, rp):
        np.testing.assert_array_equal(a, b)


def _varying_run(history, k0, n):
    """n steps from step k0 at a varying speed Omega = OMEGA_0 (1 + 0.9 sin 7t) and a wavy
    descent; (t_n, d_n, lag) after each step."""
    out = []
    for k in range(k0 + 1, k0 + n + 1):
        t = k * DT
        phi = OMEGA_0 * (t - 0.9 * math.cos(7.0 * t) / 7.0)
        history.step(t, phi, V_0 * t + 1e-4 * math.sin(3.0 * t))
        out.append((history.t_n, history.d_n, history.lag))
    return out


def test_saved_history_restores_bit_for_bit_across_the_buffer_wrap():
    """save / restore (the bit-rock FMU's saved state) hold the live samples only; a
    history restored in place or into a fresh buffer continues as the saved one, also after
    the ring has wrapped several times."""
    capacity = 600   # the longest delay, about 0.4 s, fits; the ring wraps every 0.6 s
    history = DelayHistory(N_BLADES, OMEGA_0, V_0, capacity=capacity)
    _varying_run(history, 0, 1500)
    saved = history.save()
    count, j = int(history.idx[0]), int(history.idx[1])
    assert count > 2 * capacity and saved["t"].shape == (count - min(j, count - 2),)
    assert saved["t"].shape[0] < capacity   # a window, not the buffer
    ahead = _varying_run(history, 1500, 500)
    history.restore(saved)
    assert _varying_run(history, 1500, 500) == ahead
    fresh = DelayHistory(N_BLADES, OMEGA_0, V_0, capacity=capacity)
    fresh.restore(saved)
    assert _varying_run(fresh, 1500, 500) == ahead


def test_restore_refuses_a_window_that_does_not_fit_and_changes_nothing():
    history = DelayHistory(N_BLADES, OMEGA_0, V_0, capacity=600)
    _varying_run(history, 0, 300)
    saved = history.save()
    before = [a.copy() for a in (history.ring_t, history.ring_phi, history.ring_u, history.idx)]
    with pytest.raises(ValueError, match="samples of t"):
        history.restore({**saved, "t": saved["t"][1:]})
    after = (history.ring_t, history.ring_phi, history.ring_u, history.idx)
    assert all(np.array_equal(a, b) for a, b in zip(before, after))
