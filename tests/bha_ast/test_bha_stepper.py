"""The BHA stepper: failures reported with time and state, time counters, energy balance."""
import dataclasses

import numpy as np
import pytest

from drillcosim.fmus.bha_ast.params import BHAParams
from drillcosim.fmus.bha_ast.stepper import BHAStepError, BHAStepper

W_F_MAX, F_RATIO = 93.312e3, 0.0337


def push_into_stick(params):
    """Inputs that hold a resting bit in axial and torsional stick (0.7 W_f_max push)."""
    return dict(W_L=-params.M * params.g + 0.7 * W_F_MAX, T_L=500.0, W_c=0.0, T_c=0.0,
                W_f_max=W_F_MAX, f_ratio=F_RATIO)


def test_non_convergence_is_an_error_and_keeps_the_state():
    params = BHAParams(model="AST", prox_max_iter=1)
    st = BHAStepper(params, U_L=0.01, Phi_b=2.0)
    before = (st.q.copy(), st.u.copy(), st.lam.copy(), st.t)
    with pytest.raises(BHAStepError) as err:
        st.step(1e-3, **push_into_stick(params))
    msg = str(err.value)
    for part in ("bha_ast (AST)", "t = 0.0 s", "not converged in 1 iterations", "W_f_max = 93312.0",
                 "U_L = 0.01", "Phi_b = 2.0", "V_b = 0.0"):
        assert part in msg, (part, msg)
    assert not st.converged and st.n_iter == 1
    assert all(np.array_equal(a, b) for a, b in zip(before[:3], (st.q, st.u, st.lam)))
    assert st.t == before[3]
    # the same step with the default budget converges in more than one sweep
    ok = BHAStepper(dataclasses.replace(params, prox_max_iter=200), U_L=0.01, Phi_b=2.0)
    ok.step(1e-3, **push_into_stick(params))
    assert ok.converged and ok.n_iter > 1
    # stick: the prox stops once lambda moves less than tol W_f_max, which leaves the
    # velocities within the Delassus matrix dt Minv[1:, 1:] times that of zero
    G = 1e-3 * ok.Minv[1:, 1:]
    assert abs(ok.V_b) <= 2 * G[0].sum() * params.prox_tol * W_F_MAX
    assert abs(ok.Omega_b) <= 2 * G[1].sum() * params.prox_tol * W_F_MAX


@pytest.mark.parametrize("bad, cause", [
    (dict(W_L=float("nan")), "W_L = nan is not finite"),
    (dict(W_f_max=-1.0), "W_f_max = -1.0 must be >= 0"),
    (dict(dt=0.0), "dt = 0.0 must be > 0"),
])
def test_invalid_inputs_are_reported(bad, cause):
    st = BHAStepper(BHAParams(model="BM"))
    kw = dict(dt=1e-3, **push_into_stick(st.params))
    kw.update(bad)
    with pytest.raises(BHAStepError, match="bha_ast \\(BM\\) at t = 0.0 s: invalid input") as err:
        st.step(**kw)
    assert cause in str(err.value)


def test_non_finite_state_is_reported_and_rolled_back():
    st = BHAStepper(BHAParams(model="AST"), V_b=1.0, V_L=1.0, Omega_b=1.0)
    st.step(1e-3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    saved = (st.q.copy(), st.u.copy())
    with pytest.raises(BHAStepError, match="non-finite state after the step"):
        st.step(1e300, 1e308, 0.0, 0.0, 0.0, 0.0, 0.0)  # dt * force overflows
    assert np.array_equal(saved[0], st.q) and np.array_equal(saved[1], st.u)
    assert st.t == 1e-3


def test_time_counts_whole_steps():
    st = BHAStepper(BHAParams(model="BM"), t0=2.0)
    inputs = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for _ in range(10):
        st.step(0.1, *inputs)
    assert st.t == 2.0 + 10 * 0.1  # not the float sum 2.0 + 0.1 + ... + 0.1
    for _ in range(3):
        st.step(0.05, *inputs)
    assert st.t == (2.0 + 10 * 0.1) + 3 * 0.05


def test_interface_variables():
    bm = BHAStepper(BHAParams(model="BM"), U_b=1.0, Phi_b=2.0, V_b=0.1, Omega_b=3.0)
    assert (bm.U_L, bm.Phi_L, bm.V_L, bm.Omega_L) == (1.0, 2.0, 0.1, 3.0)  # rigid BHA (5.19)
    with pytest.raises(ValueError, match="must equal U_b"):
        BHAStepper(BHAParams(model="BM"), U_b=0.0, U_L=0.1)
    p = BHAParams(model="AST")
    ast = BHAStepper(p, U_L=0.2, U_b=0.1, Phi_b=2.0, V_L=0.3, V_b=0.1, Omega_b=3.0, W_f=5.0, T_f=1.0)
    assert ast.Phi_L == pytest.approx(2.0 + 0.1 / p.alpha, rel=1e-15)   # (5.24)
    assert ast.Omega_L == pytest.approx(3.0 + 0.2 / p.alpha, rel=1e-15)  # (5.46)
    assert (ast.W_f, ast.T_f) == (5.0, 1.0)


@pytest.mark.parametrize("model", ["BM", "AST"])
def test_energy_balance_converges_first_order(model):
    """E(T) - E(0) = int (P_ext - P_dissipated) dt, with P_ext the power of W_L, T_L, the
    weights and the cutting forces; the scheme is first order, so is the residual.  Full
    slip (V_b, Omega_b > 0 throughout, as in the kernels' convergence test)."""
    p = BHAParams(model=model)
    W_L, T_L, W_c, T_c, T = -5e4, 1.2e4, 3e4, 2e3, 0.2
    init = dict(V_b=0.5, Omega_b=10.0, W_f=W_F_MAX, T_f=F_RATIO * W_F_MAX)
    if model == "AST":
        init.update(U_L=0.05, V_L=0.3)

    def net_power(s):
        ext = (W_L + (p.M_a if s.ast else p.M) * p.g) * s.V_L + T_L * s.Omega_L \
            + ((p.M_b * p.g if s.ast else 0.0) - W_c) * s.V_b - T_c * s.Omega_b
        return ext - s.dissipated_power()

    residuals, steps = [], [50, 100, 200, 400]
    for n in steps:
        st = BHAStepper(p, **init)
        E0, P_prev, work = st.kinetic_energy() + st.spring_energy(), net_power(st), 0.0
        for _ in range(n):
            st.step(T / n, W_L, T_L, W_c, T_c, W_F_MAX, F_RATIO)
            assert st.V_b > 0.0 and st.Omega_b > 0.0 and st.friction_power() > 0.0
            P_now = net_power(st)
            work += 0.5 * (T / n) * (P_prev + P_now)
            P_prev = P_now
        residuals.append(abs(st.kinetic_energy() + st.spring_energy() - E0 - work))
    slope = np.polyfit(np.log(T / np.array(steps)), np.log(residuals), 1)[0]
    assert slope >= 0.9, (slope, residuals)  # first order (or better) in dt
    print(f"{model} energy balance residual order {slope:.3f}: {residuals}")
