"""Monolithic chapter-5 solver: fixed point, failure reports, input checks."""
import dataclasses as dc

import numpy as np
import pytest

from fmus.common.validation import ParameterError
from orchestrator.distributed import COLUMNS, initial_model, simulate
from orchestrator.presets import chapter5


def stable_case(model):
    """An operating point whose steady state is stable (checked by the decay below):
    120 rpm, high hook-load, strong wear-flat friction."""
    s = chapter5(model=model, rpm=120.0, H_0=96.2e3)
    rock = dc.replace(s.bitrock.layers[0], mu=1.3)
    return dc.replace(s, bitrock=dc.replace(s.bitrock, layers=(rock,)))


@pytest.mark.parametrize("model", ["BM", "AST"])
def test_steady_state_is_a_fixed_point(model):
    """Started exactly on the steady state of Appendix C.1 (no perturbation), the whole
    PDE-ODE-PDE scheme stays there: drift in units of round-off of each signal."""
    s = chapter5(model=model)
    m = initial_model(s, dV_b=0.0)
    ss = m.steady
    r = simulate(m, 5.0, 0.01)
    assert r.ok, r.message
    v = r.values
    eps = np.finfo(float).eps
    # 5000 steps; each step adds at most a few ulps (sums of a handful of terms)
    budget = 5000 * 16 * eps
    assert np.max(np.abs(v["bha.V_b"] / ss.V_0 - 1)) < budget
    assert np.max(np.abs(v["bha.Omega_b"] / ss.Omega_0 - 1)) < budget
    assert np.max(np.abs(v["pipe.W_L"] / ss.W_L0 - 1)) < budget
    assert np.max(np.abs(v["bitrock.W_c"] / ss.W_c0 - 1)) < budget
    assert np.max(np.abs(v["bha.W_f"] / ss.W_f0 - 1)) < budget


@pytest.mark.parametrize("model", ["BM", "AST"])
def test_perturbation_decays_where_the_steady_state_is_stable(model):
    """At a stable operating point a small perturbation dies out (the case for the fixed
    point above to be meaningful as an attractor, not only an equilibrium)."""
    s = stable_case(model)
    m = initial_model(s, dV_b=1e-4)
    r = simulate(m, 30.0, 0.01)
    assert r.ok, r.message
    dev = np.abs(r.values["bha.V_b"] - m.steady.V_0)
    early, late = dev[r.time < 2].max(), dev[r.time > 25].max()
    assert late < 1e-3 * early


def test_records_on_the_output_grid():
    r = simulate(initial_model(chapter5(model="BM")), 0.5, 0.01)
    np.testing.assert_array_equal(r.time, np.arange(51) * 0.01)
    assert set(r.values) == set(COLUMNS)


def test_failed_prox_stops_with_component_time_state_and_keeps_results():
    """A prox budget too small to converge: the run stops, says where and when, keeps rows."""
    s = chapter5(model="AST")
    s = dc.replace(s, bha=dc.replace(s.bha, prox_max_iter=1))
    r = simulate(initial_model(s, dV_b=5e-3), 2.0, 0.001)
    assert r.status == "failed"
    assert "bha_ast at t = " in r.message and "prox" in r.message and "BHA state" in r.message
    assert 0 < len(r.time) < 2001
    assert np.all(np.isfinite(r.values["bha.V_b"]))


def test_duration_must_be_whole_steps():
    m = initial_model(chapter5())
    with pytest.raises(ParameterError, match=r"t_end = 0.0105 s is not a whole number of steps"):
        simulate(m, 0.0105)


def test_off_bottom_hook_load_is_rejected():
    with pytest.raises(ParameterError, match="RigInputs.H_0"):
        initial_model(chapter5(H_0=400e3))


def test_cfl_violation_is_rejected():
    from fmus.drillpipe.grid import pipe_grid
    s = chapter5()
    with pytest.raises(ParameterError, match="axial Courant number"):
        pipe_grid(s.pipe, N_a=201)
