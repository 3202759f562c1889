"""PipeStepper: time from counters, state getters, energy and power, non-finite errors."""
import numpy as np
import pytest

from drillcosim.fmus.drillpipe.params import DrillPipeParams
from drillcosim.fmus.drillpipe.stepper import NonFiniteStateError, PipeStepper

P = DrillPipeParams()
RNG = np.random.default_rng(3)


def _random_stepper(p=P, t0=0.0):
    s0 = PipeStepper(p)
    Na, Nt = s0.grid.N_a + 1, s0.grid.N_t + 1
    V, W = RNG.normal(0.01, 0.02, Na), RNG.normal(-5e4, 2e4, Na)
    Om, T = RNG.normal(6.0, 2.0, Nt), RNG.normal(1e4, 3e3, Nt)
    return PipeStepper.from_state(p, V, W, Om, T, t0=t0), (V, W, Om, T)


def test_time_from_step_counter():
    s, _ = _random_stepper(t0=0.1)
    for _ in range(1000):
        s.step(0.0, 6.0, 5e4, 6.0)
    assert s.n == 1000 and s.t == 0.1 + 1000 * P.dt  # not a sum of 1000 rounded dt


def test_getters_return_the_state_set():
    s, (V, W, Om, T) = _random_stepper()
    # V is recovered from invariants of size W/Z: ulps of W/Z; W, Omega, T: ulps of themselves.
    np.testing.assert_allclose(s.V(), V, rtol=0, atol=8 * np.finfo(float).eps * 1e5 / P.Z_a)
    np.testing.assert_allclose(s.W(), W, rtol=1e-14)
    np.testing.assert_allclose(s.Omega(), Om, rtol=1e-14)
    np.testing.assert_allclose(s.T(), T, rtol=1e-13)
    assert (s.W_L, s.T_L, s.T_0, s.V_0) == pytest.approx((W[-1], T[-1], T[0], V[0]), rel=1e-12)


def test_stored_energy_and_dissipation_are_the_physical_integrals():
    p = DrillPipeParams(k_a=0.3, k_t=0.2)
    s, (V, W, Om, T) = _random_stepper(p)
    xa, xt = s.x_a, s.x_t
    E = (np.trapezoid(p.rho * p.A * V ** 2 / 2 + W ** 2 / (2 * p.A * p.E), xa)
         + np.trapezoid(p.rho * p.J * Om ** 2 / 2 + T ** 2 / (2 * p.J * p.G), xt))
    D = (np.trapezoid(p.k_a * p.rho * p.A * V ** 2, xa)
         + np.trapezoid(p.k_t * p.rho * p.J * Om ** 2, xt))
    assert s.stored_energy() == pytest.approx(E, rel=1e-12)  # sums of ~500 rounded terms
    assert s.dissipation() == pytest.approx(D, rel=1e-12)
    assert s.power_top() == pytest.approx(W[0] * V[0] + T[0] * Om[0], rel=1e-12)
    assert s.power_bottom() == pytest.approx(W[-1] * V[-1] + T[-1] * Om[-1], rel=1e-12)


def test_steady_state_power_balance_is_exact():
    # Uniform velocity: the trapezoidal dissipation of a constant is exact, and the force
    # drop k rho A V_0 L times V_0 is the same number.
    p = DrillPipeParams(k_a=0.3, k_t=0.2)
    s = PipeStepper.from_steady_state(p, 0.01, 56.6e3, 2 * np.pi, 12e3)
    assert s.power_top() - s.power_bottom() == pytest.approx(s.dissipation(), rel=1e-12)
    assert s.power_top() == pytest.approx(-56.6e3 * 0.01 + 12e3 * 2 * np.pi, rel=1e-12)


def test_shape_mismatch_is_rejected():
    s = PipeStepper(P)
    Na, Nt = s.grid.N_a + 1, s.grid.N_t + 1
    with pytest.raises(ValueError, match=r"Omega has shape \(5,\), the grid needs \(323,\)"):
        PipeStepper.from_state(P, np.zeros(Na), np.zeros(Na), np.zeros(5), np.zeros(Nt))


def test_non_finite_input_names_component_input_and_time():
    s = PipeStepper(P)
    s.step(0.0, 0.0, 0.0, 0.0)
    with pytest.raises(NonFiniteStateError, match=r"^drillpipe: input V_L = nan at t = 0\.002 s"):
        s.step(float("nan"), 0.0, 0.0, 0.0)
    assert s.n == 1  # the failed step did not advance


def test_non_finite_state_names_invariant_node_and_time():
    s = PipeStepper(P)
    s.beta_t[0] = np.inf  # corrupt the upgoing torsional invariant at the top node
    with pytest.raises(NonFiniteStateError,
                       match=r"^drillpipe: state alpha_t\[0\] = nan \(x = 0 m\) at t = 0\.001 s"):
        s.step(0.0, 0.0, 0.0, 0.0)


def test_non_finite_initial_state_is_rejected():
    s = PipeStepper(P)
    Na, Nt = s.grid.N_a + 1, s.grid.N_t + 1
    W = np.zeros(Na)
    W[7] = np.nan
    with pytest.raises(NonFiniteStateError,
                       match=r"state alpha_a\[7\] = nan \(x = 35 m\) at t = 0 s"):
        PipeStepper.from_state(P, np.zeros(Na), W, np.zeros(Nt), np.zeros(Nt))
