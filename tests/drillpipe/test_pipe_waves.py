"""Wave transport of the upwind scheme: exact at Courant 1, reflections, order, fixed point."""
import dataclasses

import numpy as np
import pytest

from drillcosim.fmus.drillpipe.grid import pipe_grid
from drillcosim.fmus.drillpipe.params import DrillPipeParams
from drillcosim.fmus.drillpipe.stepper import PipeStepper

EPS = np.finfo(float).eps
P0 = DrillPipeParams(k_a=0.0, k_t=0.0)  # undamped pipe: exact solutions are translations


def bump(s, width):
    """Smooth (C^3) pulse sin^4(pi s / width) on 0 <= s <= width, zero elsewhere."""
    s = np.asarray(s, float)
    return np.where((s >= 0) & (s <= width), np.sin(np.pi * s / width) ** 4, 0.0)


def test_torsional_pulse_crosses_pipe_unchanged_at_courant_one():
    # Velocity imposed at both ends: Omega_0(t) = Omega_bar + pulse, Omega_L = Omega_bar.
    p = dataclasses.replace(P0, dt=P0.L / (P0.c_t * 250))
    g = pipe_grid(p, N_t=250)
    assert g.C_t == 1.0
    N, Om, amp = g.N_t, 2 * np.pi, 0.5
    s = PipeStepper.from_state(p, np.zeros(g.N_a + 1), np.zeros(g.N_a + 1),
                               np.full(N + 1, Om), np.zeros(N + 1), grid=g)
    pulse = amp * bump(np.arange(1, 3 * N), 60)  # input at levels n = 1 .. 3N-1
    T_L, T_0 = [], []  # T_L[j], T_0[j] at level j + 1
    for m, d in enumerate(pulse, start=1):
        s.step(0.0, Om, 0.0, Om + d)
        T_L.append(s.T_L)
        T_0.append(s.T_0)
        if m == N // 2:  # the front mid-pipe: Omega(t, x_q) = Omega_0(t - x_q / c_t)
            lev = m - np.arange(N + 1)  # level at which node q's value left x = 0
            expected = Om + np.where(lev >= 1, pulse[np.maximum(lev, 1) - 1], 0.0)
            np.testing.assert_allclose(s.Omega(), expected, rtol=0, atol=8 * EPS * Om)
    T_L, T_0 = np.array(T_L), np.array(T_0)
    # Until the wave reflected at L comes back down (level 3N): the top sends
    # T_0 = Z_t * pulse, the velocity-imposed bottom sees twice that, exactly N steps later.
    # Values are copied bit for bit; tolerance: rounding of Om + pulse and of the outputs.
    tol = 8 * EPS * p.Z_t * (Om + amp)
    np.testing.assert_allclose(T_0[:2 * N - 1], p.Z_t * pulse[:2 * N - 1], rtol=0, atol=tol)
    np.testing.assert_allclose(T_L[N:], 2 * p.Z_t * pulse[:2 * N - 1], rtol=0, atol=tol)
    assert np.abs(T_L[:N]).max() <= tol


def test_axial_hookload_pulse_doubles_at_a_fixed_bottom():
    # Force imposed at the top (H_0 pulse), velocity V_L = 0 at the bottom, C_a = 1.
    g = pipe_grid(P0)
    N = g.N_a
    s = PipeStepper(P0, g)
    H = 2e4 * bump(np.arange(1, 2 * N), 40)
    W_L = np.array([s.step(0.0, 0.0, h, 0.0)[0] for h in H])
    # W_L(t) = -2 H_0(t - L / c_a): the incident and the reflected force add (same sign).
    np.testing.assert_allclose(W_L[N:], -2 * H[:N - 1], rtol=0, atol=8 * EPS * 2e4)
    assert np.abs(W_L[:N]).max() <= 8 * EPS * 2e4


def test_prescribed_bottom_motion_reaches_the_top_exactly():
    # V_L(t) imposed at x = L, free top (H_0 = 0): V_0(t) = 2 V_L(t - L / c_a) at C = 1.
    # Pairing V_L^{n+1} with alpha_N^{n+1} in (5.33a) gives this without a one-step shift.
    g = pipe_grid(P0)
    N = g.N_a
    s = PipeStepper(P0, g)
    V_L = 0.05 * bump(np.arange(1, 2 * N), 30)
    V_0 = np.array([s.step(v, 0.0, 0.0, 0.0)[3] for v in V_L])
    np.testing.assert_allclose(V_0[N:], 2 * V_L[:N - 1], rtol=0, atol=8 * EPS * 0.05)
    assert np.abs(V_0[:N]).max() <= 8 * EPS * 0.05


def _axial_pulse_state(p, g, direction, H_0=0.0):
    """Static pipe (V = 0, W = -H_0) plus a pulse g(x) in one invariant on nodes N/4..N/2."""
    N = g.N_a
    x = g.x_a
    f = 0.1 * bump(x - 0.25 * p.L, 0.25 * p.L)  # invariant amplitude 0.1 m/s
    V = 0.5 * f                                  # alpha = f: V = f/2, W = Z f/2 (downward)
    W = -H_0 + direction * 0.5 * p.Z_a * f       # beta = f:  V = f/2, W = -Z f/2 (upward)
    return PipeStepper.from_state(p, V, W, np.zeros(g.N_t + 1), np.zeros(g.N_t + 1), grid=g), N


def test_reflection_at_velocity_imposed_end_keeps_force_sign_flips_velocity():
    g = pipe_grid(P0)
    s, N = _axial_pulse_state(P0, g, +1)
    V0, W0 = s.V(), s.W()
    for _ in range(N):
        s.step(0.0, 0.0, 0.0, 0.0)  # V_L = 0 at the bottom
    q = np.arange(N + 1)
    src = np.clip(N - q, 0, N)  # node q now holds the reflection of node N - q
    # The pulse (nodes N/4..N/2) now lies on N/2..3N/4: W same sign, V opposite.
    np.testing.assert_allclose(s.W(), W0[src], rtol=0, atol=8 * EPS * np.abs(W0).max())
    np.testing.assert_allclose(s.V(), -V0[src], rtol=0, atol=8 * EPS * np.abs(W0).max() / P0.Z_a)


def test_reflection_at_force_imposed_top_flips_force_keeps_velocity():
    g = pipe_grid(P0)
    H_0 = 56.6e3  # held: the static tension -H_0 stays, the pulse on top of it reflects
    s, N = _axial_pulse_state(P0, g, -1, H_0)
    V0, dW0 = s.V(), s.W() + H_0
    m = N
    for _ in range(m):
        s.step(0.0, 0.0, H_0, 0.0)
    q = np.arange(N + 1)
    src = np.clip(m - q, 0, N)  # node q holds the reflection of node m - q
    # The pulse (nodes N/4..N/2) now lies on N/2..3N/4, moving down: W flipped, V kept.
    scale = H_0 + np.abs(dW0).max()  # round-off of W = -H_0 + pulse
    np.testing.assert_allclose(s.W() + H_0, -dW0[src], rtol=0, atol=16 * EPS * scale)
    np.testing.assert_allclose(s.V(), V0[src], rtol=0, atol=16 * EPS * scale / P0.Z_a)


def _torsional_error(N):
    """Max error of Omega at t = 0.5 L / c_t for a pulse injected at x = 0, C_t = 0.8."""
    C, L = 0.8, P0.L
    p = dataclasses.replace(P0, dt=C * L / (N * P0.c_t))
    g = pipe_grid(p, N_t=N)
    s = PipeStepper(p, g)
    width = 0.4 * L / p.c_t  # pulse of 400 m, on 100..500 m at the end time
    steps = round(0.5 * L / p.c_t / p.dt)
    for n in range(1, steps + 1):
        s.step(0.0, 0.0, 0.0, float(bump(n * p.dt, width)))
    exact = bump(s.t - g.x_t / p.c_t, width)  # Omega(t, x) = Omega_0(t - x / c_t)
    return np.abs(s.Omega() - exact).max(), g.dx_t


def test_first_order_convergence_below_courant_one():
    errs, dxs = zip(*(_torsional_error(N) for N in (100, 200, 400, 800)))
    slope = np.polyfit(np.log(dxs), np.log(errs), 1)[0]
    # Upwind is first order: leading error c dx (1 - C)/2 Omega_xx t.  [0.8, 1.2] leaves
    # room for the pre-asymptotic coarse grids (pulse of 40..320 cells) and no more.
    # Measured: 0.95 (pairwise 0.91, 0.96, 0.98).
    assert 0.8 <= slope <= 1.2, (slope, errs)


@pytest.mark.parametrize("C", [1.0, 0.6])
def test_damped_steady_state_is_a_fixed_point(C):
    p = DrillPipeParams(k_a=0.5, k_t=0.5)  # damping five times the default: large source
    g = pipe_grid(p) if C == 1.0 else pipe_grid(p, N_a=round(C * p.L / (p.c_a * p.dt)),
                                                 N_t=round(C * p.L / (p.c_t * p.dt)))
    V_0, H_0, Omega_0, T_0 = 0.01, 56.6e3, 2 * np.pi, 12e3
    s = PipeStepper.from_steady_state(p, V_0, H_0, Omega_0, T_0, grid=g)
    start = [a.copy() for a in (s.alpha_a, s.beta_a, s.alpha_t, s.beta_t)]
    # Closed forms of Appendix C.1 (with the sign of (C.7)), from rho, A, J directly.
    W_L0 = -H_0 - p.k_a * p.rho * p.A * V_0 * p.L
    T_L0 = T_0 - p.k_t * p.rho * p.J * Omega_0 * p.L
    assert (s.W_L, s.T_L) == (pytest.approx(W_L0, rel=1e-13), pytest.approx(T_L0, rel=1e-13))
    np.testing.assert_allclose(s.W(), -H_0 - p.k_a * p.rho * p.A * V_0 * g.x_a, rtol=1e-13)
    for _ in range(3000):
        s.step(V_0, Omega_0, H_0, Omega_0)
    # Each step rounds every node by an ulp or so; the scheme carries a perturbation out
    # of the pipe within N steps, so the drift is bounded by about N ulps, however long
    # the run.  Measured: a few ulps.
    for a0, a, N in zip(start, (s.alpha_a, s.beta_a, s.alpha_t, s.beta_t),
                        (g.N_a, g.N_a, g.N_t, g.N_t)):
        assert np.abs(a - a0).max() <= N * EPS * np.abs(a0).max()
    assert s.W_L == pytest.approx(W_L0, rel=1e-13) and s.V_0 == pytest.approx(V_0, rel=1e-12)


def printed_scheme_family(alpha, beta, C, dt, k):
    """(5.35a/b) as printed: the source S_p^n at the arrival node p (for the comparison)."""
    h = 0.5 * k * dt
    a, b = alpha.copy(), beta.copy()
    alpha[1:] = (1.0 - C) * a[1:] + C * a[:-1] - h * (a[1:] + b[1:])
    beta[:-1] = (1.0 - C) * b[:-1] + C * b[1:] - h * (a[:-1] + b[:-1])


def grid_scale_energy(family, C, k=5.0, dt=1e-3, N=64, steps=2000):
    """History of the sum of squares of the 2N independent invariants (alpha_1..N,
    beta_0..N-1; the ends are reflections of them) for the alternating-velocity mode."""
    p = np.arange(N + 1)
    alpha = 1e-3 * (-1.0) ** p
    beta = alpha.copy()
    alpha[0], beta[N] = -beta[0], -alpha[N]
    energy = [np.sum(alpha[1:] ** 2) + np.sum(beta[:-1] ** 2)]
    for _ in range(steps):
        family(alpha, beta, C, dt, k)
        alpha[0] = -beta[0]        # energy-free ends: V = 0 at the top ...
        beta[N] = -alpha[N]        # ... and at the bottom
        energy.append(np.sum(alpha[1:] ** 2) + np.sum(beta[:-1] ** 2))
    return np.array(energy)


@pytest.mark.parametrize("C", [1.0, 0.7])
def test_grid_scale_mode_is_not_amplified_by_damping(C):
    """The alternating-sign velocity mode with damping k: with the source at the arrival
    node (5.35 as printed) it grows at Courant 1 by 1 + k dt per step (e^{k t}); with the
    source taken where the characteristic departs the stored energy never grows."""
    from drillcosim.fmus.drillpipe.kernels import upwind_family
    energy = grid_scale_energy(upwind_family, C)
    assert np.all(np.diff(energy) <= 1e-15 * energy[0])
    assert energy[-1] < 0.5 * energy[0]
    if C == 1.0:
        printed = grid_scale_energy(printed_scheme_family, C)
        assert printed[-1] > 10.0 * printed[0]   # e^{2 k t} = e^{20}: the instability avoided
