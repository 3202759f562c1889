"""The top drive alone on a constant load: a step of the speed set-point gives the response of
the closed loop J_td s^2 + kp s + ki that the PI gains predict, for each controller's gains.

With T_0 held at the steady torque, W / Omega_set = (kp s + ki) / (J_td s^2 + kp s + ki):
natural frequency w_n = sqrt(ki / J_td), damping ratio zeta = kp / (2 sqrt(ki J_td)), and the
step response (a zero at -ki / kp) y(t) = 1 - exp(-zeta w_n t) (cos w_d t - (zeta w_n / w_d)
sin w_d t), w_d = w_n sqrt(1 - zeta^2) (zeta = 1: 1 - exp(-w_n t) (1 - w_n t)).  Z-Torque
on a constant load has T_0 = Tf, so its commanded speed is the set-point and its inner loop
is the stiff one.
"""
import math

import numpy as np
import pytest

from drillcosim.fmus.rig.params import TopDriveParams
from drillcosim.fmus.rig.slave import TopDrive

T_LOAD = 10e3      # N m, the chapter-5 steady surface torque's order (T_00 = 10.7 kN m)
OMEGA_0 = 2.0 * math.pi
STEP = 0.5         # rad/s, a set-point step far below the torque limit for these gains


def analytic_step(t, zeta, w_n):
    """y(t) of the module doc (unit step)."""
    if zeta < 1.0:
        w_d = w_n * math.sqrt(1.0 - zeta * zeta)
        return 1.0 - np.exp(-zeta * w_n * t) * (np.cos(w_d * t) - zeta * w_n / w_d * np.sin(w_d * t))
    if zeta == 1.0:
        return 1.0 - np.exp(-w_n * t) * (1.0 - w_n * t)
    w_h = w_n * math.sqrt(zeta * zeta - 1.0)
    return 1.0 - np.exp(-zeta * w_n * t) * (np.cosh(w_h * t) - zeta * w_n / w_h * np.sinh(w_h * t))


def run_step(adapter, controller, dt, t_end, T_max=50e3):
    stepper, u = adapter(TopDrive, {"controller": controller, "dt": dt, "T0_init": T_LOAD,
                                    "Omega_init": OMEGA_0, "T_max": T_max})
    u[:] = (T_LOAD, OMEGA_0 + STEP)
    n = round(t_end / dt)
    W, sat = np.empty(n + 1), np.empty(n + 1)
    W[0], sat[0] = stepper.y[0], stepper.y[2]
    for k in range(n):
        ok, message = stepper.step(k * dt, dt, u)
        assert ok, message
        W[k + 1], sat[k + 1] = stepper.y[0], stepper.y[2]
    return np.arange(n + 1) * dt, W, sat


@pytest.mark.parametrize("controller", ["stiff", "softtorque", "ztorque"])
def test_a_set_point_step_follows_the_pi_loop(adapter, controller):
    p = TopDriveParams(controller=controller)
    kp, ki = p.gains()
    w_n, zeta = math.sqrt(ki / p.J_td), kp / (2.0 * math.sqrt(ki * p.J_td))
    t_end = min(6.0 / (zeta * w_n), 60.0)   # six decay times (or 60 s)
    errors = []
    for dt in (1e-3, 5e-4):
        t, W, sat = run_step(adapter, controller, dt, t_end)
        assert not sat.any()
        exact = OMEGA_0 + STEP * analytic_step(t, zeta, w_n)
        errors.append(np.max(np.abs(W - exact)))
        # Backward Euler maps each eigenvalue lambda of the loop (|lambda| = w_n) to
        # -ln(1 - lambda dt) / dt = lambda + lambda^2 dt / 2 + O(dt^2): a relative shift of
        # w_n dt / 2, whose phase error grows to w_n^2 dt t / 2 over t.  Bound: twice that
        # at t_end, for the step's amplitude (the modes' amplitudes are at most
        # 1 / sqrt(1 - zeta^2) of the step; that factor is in the 2 for zeta <= 0.86, and
        # zeta = 1 has no oscillation).
        bound = 2.0 * (w_n * dt / 2.0) * (1.0 + w_n * t_end) * STEP / math.sqrt(max(1.0 - zeta ** 2, 0.25))
        assert errors[-1] <= bound, (controller, dt, errors[-1], bound)
    # first order: halving dt halves the error, to O(dt) (ratio 2 within 10%)
    assert 1.8 <= errors[0] / errors[1] <= 2.2, errors


def test_overshoot_and_settling_of_the_softtorque_loop(adapter):
    """SoftTorque's loop is lightly damped (zeta = Z / (2 omega_s J_td), 0.033 at the
    defaults): the measured overshoot and 2 % settling time are those of the analytic
    response, to the step's discretization."""
    p = TopDriveParams(controller="softtorque")
    kp, ki = p.gains()
    w_n, zeta = math.sqrt(ki / p.J_td), kp / (2.0 * math.sqrt(ki * p.J_td))
    assert zeta == pytest.approx(p.Z / (2.0 * p.omega_s * p.J_td), rel=1e-12)
    dt, t_end = 5e-4, 6.0 / (zeta * w_n)
    t, W, _ = run_step(adapter, "softtorque", dt, t_end)
    y = (W - OMEGA_0) / STEP
    exact = analytic_step(t, zeta, w_n)
    # overshoot: the peak's relative error is the bound above over the step, at the peak time
    t_peak = t[np.argmax(exact)]
    bound = 2.0 * (w_n * dt / 2.0) * (1.0 + w_n * t_peak)
    assert abs((y.max() - 1.0) - (exact.max() - 1.0)) <= bound
    # settling: last exit from the 2 % band, to one period of the oscillation (the envelope
    # exp(-zeta w_n t) crosses 2 % between two extrema)
    last = lambda x: t[np.nonzero(np.abs(x - 1.0) > 0.02)[0][-1]]
    assert abs(last(y) - last(exact)) <= 2.0 * math.pi / w_n
    assert last(exact) == pytest.approx(-math.log(0.02 * math.sqrt(1 - zeta ** 2)) / (zeta * w_n),
                                        abs=2.0 * math.pi / w_n)


def test_the_torque_limit_clamps_and_holds_the_integral(adapter):
    """A set-point step far beyond what T_max can follow: every step saturates, the motor
    gives T_max and the rotor accelerates at (T_max - T_0) / J_td exactly (the clamped
    update of kernels.topdrive_steps), and the integral is held (no windup)."""
    T_max, dt = 12e3, 1e-3
    stepper, u = adapter(TopDrive, {"controller": "stiff", "dt": dt, "T0_init": T_LOAD,
                                    "Omega_init": OMEGA_0, "T_max": T_max})
    I_0 = stepper.s[1]
    u[:] = (T_LOAD, OMEGA_0 + 50.0)
    J = TopDriveParams().J_td
    for k in range(100):
        W = stepper.y[0]
        stepper.step(k * dt, dt, u)
        assert stepper.y[2] == 1.0 and stepper.y[1] == T_max
        assert stepper.y[0] == W + dt * (T_max - T_LOAD) / J
    assert stepper.s[1] == I_0
