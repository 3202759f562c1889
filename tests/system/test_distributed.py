"""Monolithic chapter-5 solver: fixed point, failure reports, input checks."""
import subprocess
import sys
import dataclasses as dc

import numpy as np
import pytest

from drillcosim.fmus.common.validation import ParameterError
from drillcosim.solvers.chapter5 import COLUMNS, initial_model, simulate
from drillcosim.presets import chapter5


def stable_case(model):
    """An operating point where the steady state is stable (the decay test below shows
    it): 480 rpm with strong distributed damping k_a = k_t = 10 1/s.  At the nominal point
    (60 rpm, k = 0.5 1/s) it is unstable: round-off grows into the limit cycle."""
    s = chapter5(model=model, rpm=480.0)
    return dc.replace(s, pipe=dc.replace(s.pipe, k_a=10.0, k_t=10.0))


@pytest.mark.parametrize("model", ["BM", "AST"])
def test_perturbation_decays_where_the_steady_state_is_stable(model):
    m = initial_model(stable_case(model), dV_b=1e-4)
    r = simulate(m, 20.0, 0.01)
    assert r.ok, r.message
    dev = np.abs(r.values["bha.V_b"] - m.steady.V_0)
    early, late = dev[r.time < 2].max(), dev[r.time > 15].max()
    assert late < 1e-6 * early


@pytest.mark.parametrize("model", ["BM", "AST"])
def test_steady_state_is_a_fixed_point(model):
    """Started exactly on the steady state of Appendix C.1 (no perturbation) at the stable
    point, the whole PDE-ODE-PDE scheme stays there to round-off."""
    m = initial_model(stable_case(model), dV_b=0.0)
    ss = m.steady
    r = simulate(m, 20.0, 0.01)
    assert r.ok, r.message
    v = r.values
    # round-off of one step is a few ulps of each signal; a stable scheme does not
    # accumulate it beyond a small multiple (no growth: 1e3 ulps over 20000 steps)
    tol = 1e3 * np.finfo(float).eps
    for name, ref in (("bha.V_b", ss.V_0), ("bha.Omega_b", ss.Omega_0), ("pipe.W_L", ss.W_L0),
                      ("pipe.T_L", ss.T_L0), ("bitrock.W_c", ss.W_c0), ("bha.W_f", ss.W_f0)):
        assert np.max(np.abs(v[name] / ref - 1.0)) < tol, name


def test_round_off_grows_where_the_steady_state_is_unstable():
    """The counter-case: at the nominal point the same exact start leaves the steady state
    (the instability of Sec. 5.4.1.1 grows from round-off into the limit cycle)."""
    m = initial_model(chapter5(model="BM"), dV_b=0.0)
    r = simulate(m, 40.0, 0.01)
    dev = np.abs(r.values["bha.V_b"] / m.steady.V_0 - 1.0)
    assert dev[r.time < 1].max() < 1e-12
    assert dev[r.time > 30].max() > 0.5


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
    from drillcosim.fmus.drillpipe.grid import pipe_grid
    s = chapter5()
    with pytest.raises(ParameterError, match="axial Courant number"):
        pipe_grid(s.pipe, N_a=201)


def test_prox_iteration_budget_in_the_ast_limit_cycle():
    """The active-set finish of the wear-flat prox: in the nominal AST limit cycle (axial
    stick-slip, spline-coupled Delassus matrix) the sweeps stay at a handful per step
    (the plain sweep contracts by ~0.33 and needed ~25 to reach tol = 1e-12)."""
    r = simulate(initial_model(chapter5(model="AST")), 20.0)
    it = r.values["bha.prox_iter"][r.time > 10]
    assert it.max() <= 6 and it.mean() < 3.5


def test_bit_spinning_beyond_the_substep_bound_fails_the_run_instead_of_hanging():
    """A BHA with K_b = 1e12 N/m diverges within milliseconds: the run stops naming the
    component and the cause instead of splitting each cut-surface step into ever more
    sub-steps (it never ended).  BHAParams refuses such a K_b, so it is set past the
    check, as a caller bypassing the validation would.  In a fresh process, so that a hang
    is caught by the timeout."""
    code = (
        "from drillcosim.presets import chapter5\n"
        "from drillcosim.solvers.chapter5 import initial_model, simulate\n"
        "s = chapter5(model='AST')\n"
        "object.__setattr__(s.bha, 'K_b', 1e12)\n"
        "r = simulate(initial_model(s), 5.0)\n"
        "print(r.status, len(r.time))\n"
        "print(r.message)\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr
    status, message = run.stdout.split("\n", 1)
    assert status.split()[0] == "failed" and int(status.split()[1]) > 1
    assert message.startswith("bitrock at t = ") and "MAX_SUBSTEPS = 1000" in message


def test_chunked_run_equals_one_call_and_an_interrupt_keeps_the_rows(monkeypatch, interrupt_on_call):
    """The run is stepped in chunks of CHUNK_STEPS (so that a signal takes effect between
    them): chunks of 7 steps give the one-call run bit for bit, and SIGINT during the run
    ends it "interrupted" with the rows computed so far."""
    from drillcosim.solvers import chapter5 as c5
    s = chapter5(model="AST")
    whole = simulate(initial_model(s), 0.2)
    monkeypatch.setattr(c5, "CHUNK_STEPS", 7)
    chunked = simulate(initial_model(s), 0.2)
    for name in whole.values:
        np.testing.assert_array_equal(chunked.values[name], whole.values[name], err_msg=name)
    assert chunked.metadata == whole.metadata
    interrupt_on_call(c5, "_run", 3)
    cut = simulate(initial_model(s), 0.2)
    assert cut.status == "interrupted" and cut.message.startswith("interrupted by SIGINT at t = ")
    assert len(cut.time) == 3 * 7 + 1
    for name in whole.values:
        np.testing.assert_array_equal(cut.values[name], whole.values[name][:22], err_msg=name)
