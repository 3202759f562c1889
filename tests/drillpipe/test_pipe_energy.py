"""Energy of the drill-pipe scheme: conservation at Courant 1, balance with damping.

Balance of the PDEs (5.2), (5.4): dE/dt = power_top - power_bottom - dissipation.
"""
import dataclasses

import numpy as np

from drillcosim.fmus.drillpipe.grid import pipe_grid
from drillcosim.fmus.drillpipe.params import DrillPipeParams
from drillcosim.fmus.drillpipe.stepper import PipeStepper

EPS = np.finfo(float).eps
# G = E / 4 makes c_t = c_a / 2 (2500 m/s): with dt = 1e-3 s both families run at C = 1
# (N_a = 200, N_t = 400).  Chosen for these tests only; steel has irrational c_a / c_t.
P_EXACT = DrillPipeParams(G=50e9, k_a=0.0, k_t=0.0)


def bump(s, width):
    """Smooth (C^3) pulse sin^4(pi s / width) on 0 <= s <= width, zero elsewhere."""
    s = np.asarray(s, float)
    return np.where((s >= 0) & (s <= width), np.sin(np.pi * s / width) ** 4, 0.0)


def _pulsed_state(p, g):
    """Arbitrary smooth state vanishing at both ends (so V(L) = 0, W(0) = 0, Omega = 0 there)."""
    xa, xt, L = g.x_a, g.x_t, p.L
    V = 0.05 * bump(xa - 0.1 * L, 0.3 * L)
    W = 3e4 * (bump(xa - 0.5 * L, 0.3 * L) - bump(xa - 0.2 * L, 0.2 * L))
    Om = 1.0 * bump(xt - 0.3 * L, 0.5 * L)
    T = 2e3 * bump(xt - 0.6 * L, 0.2 * L)
    return PipeStepper.from_state(p, V, W, Om, T, grid=g)


def test_energy_conserved_at_courant_one_with_closed_ends():
    g = pipe_grid(P_EXACT)
    assert (g.C_a, g.C_t) == (1.0, 1.0)
    s = _pulsed_state(P_EXACT, g)
    E0 = s.stored_energy()
    for _ in range(1000):  # five axial and 2.5 torsional round trips
        s.step(0.0, 0.0, 0.0, 0.0)
    # Each step only permutes the 2N independent invariants (up to sign): the energy sum
    # changes only by the rounding of the trapezoidal sum, a few ulps per term.
    assert abs(s.stored_energy() - E0) <= (g.N_a + g.N_t) * EPS * E0


def test_energy_balance_exact_at_courant_one_with_driven_ends():
    # Undamped, C = 1: E^{n+1} - E^n = dt/2 (P^n + P^{n+1}), P = P_top - P_bottom, exactly.
    # Per step the independent invariants (alpha_1..N, beta_0..N-1) lose alpha_N, beta_0
    # and gain alpha_0, beta_N, which is dt P^n; the trapezoidal end weights add
    # dt/2 (P^{n+1} - P^n).
    g = pipe_grid(P_EXACT)
    s = _pulsed_state(P_EXACT, g)
    worst, scale = 0.0, 0.0
    for n in range(1, 600):
        E, P = s.stored_energy(), s.power_top() - s.power_bottom()
        b = float(bump(n * g.dt, 0.15))
        s.step(0.02 * b, -0.5 * b, 4e4 * b, 1.0 + b)
        flux = 0.5 * g.dt * (P + s.power_top() - s.power_bottom())
        worst = max(worst, abs(s.stored_energy() - E - flux))
        scale = max(scale, s.stored_energy())
    # Round-off of the energy sums (N ulps of E each) and of the flux.
    assert worst <= 4 * (g.N_a + g.N_t) * EPS * scale


def test_upwind_below_courant_one_never_creates_energy():
    # k = 0, closed ends, C < 1: each update is a convex combination, so the trapezoidal
    # energy cannot grow (it decays by numerical dissipation).
    p = dataclasses.replace(P_EXACT, G=77e9)
    g = pipe_grid(p, N_a=160)  # C_a = 0.8, C_t = 0.999
    s = _pulsed_state(p, g)
    E = [s.stored_energy()]
    for _ in range(800):
        s.step(0.0, 0.0, 0.0, 0.0)
        E.append(s.stored_energy())
    dE = np.diff(E)
    assert np.all(dE <= (g.N_a + g.N_t) * EPS * E[0])  # up to the rounding of the sums
    assert E[-1] < 0.99 * E[0]


def _balance_residual(dt):
    """E(T) - E(0) - sum dt (P_top - P_bottom - D) for a driven, damped pipe, and the
    energy throughput sum dt (|P_top| + |P_bottom| + D)."""
    p = DrillPipeParams(k_a=2.0, k_t=2.0, dt=dt)  # strong damping: D is a large term
    V_0, H_0, Om_0, T_0 = 0.01, 56.6e3, 2 * np.pi, 12e3
    s = PipeStepper.from_steady_state(p, V_0, H_0, Om_0, T_0)
    E0, flux, throughput = s.stored_energy(), 0.0, 0.0

    def rates():
        P_top, P_bot, D = s.power_top(), s.power_bottom(), s.dissipation()
        return P_top - P_bot - D, abs(P_top) + abs(P_bot) + D

    r = rates()
    for n in range(1, round(0.6 / dt) + 1):
        b = float(bump(n * dt, 0.2))  # hook-load and top-drive surge of 50 %
        s.step(V_0, Om_0, H_0 * (1 + 0.5 * b), Om_0 * (1 + 0.5 * b))
        r_new = rates()
        flux += 0.5 * dt * (r[0] + r_new[0])  # trapezoidal rule, exact at C = 1, k = 0
        throughput += 0.5 * dt * (r[1] + r_new[1])
        r = r_new
    return s.stored_energy() - E0 - flux, throughput


def test_damped_energy_balance_to_first_order():
    dts = np.array([1e-3, 5e-4, 2.5e-4, 1.25e-4])
    res, thr = zip(*(_balance_residual(dt) for dt in dts))
    res = np.abs(res)
    slope = np.polyfit(np.log(dts), np.log(res), 1)[0]
    # The scheme is first order (explicit source, upwind): the balance closes as O(dt).
    # Measured: slope 1.01, residual 2.2e-5 of the throughput at dt = 1e-3 s.
    assert slope >= 0.8, (slope, res)
    assert res[0] <= 1e-4 * thr[0]
