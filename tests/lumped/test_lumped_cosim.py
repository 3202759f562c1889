"""Chapters 2 and 4 co-simulated from the lumped pipe, bit-rock (delay) and lumped BHA FMUs.

At macro step = dt the Gauss-Seidel co-simulation (pipe -> bit-rock -> BHA) runs the
operations of the monolithic solver's step, so the two agree bit for bit; with larger
macro steps the deviation shrinks like the lag h - dt of the held inputs.
"""
import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from drillcosim.fmus.bitrock.slave import BitRockComponent
from drillcosim.fmus.bitrock.stepper import (BOUNCE_TOL, LAG_TOL, behind_cut_front, contact_rules,
                                  delay_law, in_bounce)
from drillcosim.fmus.drillpipe.lumped import lumped_pipe_twist_step, midpoint_interval
from drillcosim.solvers.lumped import simulate
from drillcosim.systems.chapter5 import write_system_file
from drillcosim.systems.lumped import FMU_FILES, MONOLITHIC_CHANNELS, system_description
from drillcosim.cosim.master import simulate as cosimulate
from drillcosim.presets import chapter2, chapter4
from drillcosim.cosim.system import load_system, parse_system

PAIRS = tuple(MONOLITHIC_CHANNELS.items())

CASES = {
    "ch2 BM, 45 deg": (chapter2("BM", Theta_deg=45.0), 1.0),
    "ch2 AST, 90 deg, Delta 0.5": (chapter2("AST", Theta_deg=90.0, Delta=0.5), 1.0),
    # starts 5 mm above the first soft/hard interface: the bit crosses it within the run
    "ch4 AST, H = b": (chapter4("AST"), 2.0),
}


def _cosim(system, fmus, t_end, **kw):
    r = cosimulate(parse_system(system_description(system, fmus, t_end, **kw)))
    assert r.ok, r.message
    return r


def test_fmus_pass_fmpy_validate(lumped_fmus):
    for name in FMU_FILES.values():
        assert validate_fmu(str(lumped_fmus / name)) == [], name


@pytest.mark.parametrize("case", CASES)
def test_cosimulation_equals_monolithic_at_macro_step_dt(lumped_fmus, case):
    system, t_end = CASES[case]
    layers = system.bitrock.layers
    start = layers[0].thickness - 5e-3 if len(layers) > 1 else 0.0
    ours = _cosim(system, lumped_fmus, t_end, U_b_start=start)
    ref = simulate(system, t_end, U_b_start=start)
    assert ref.ok, ref.message
    rec = ref.record
    np.testing.assert_array_equal(ours.time, rec["t"])
    # row 0: the monolithic record holds the nominal forces, the FMUs their initial outputs
    for fmu_name, channel in PAIRS:
        np.testing.assert_array_equal(ours.values[fmu_name][1:], rec[channel][1:], err_msg=fmu_name)
    n = system.bitrock.bit.n
    np.testing.assert_array_equal(ours.values["bitrock.d"][1:], n * rec["d_n"][1:])
    if case.startswith("ch4"):
        assert set(rec["k"]) == {1.0, 2.0}      # the interface is crossed
    if "deg" in case:
        assert np.max(np.abs(rec["lambda_T_t"])) > 0.0   # the stabilizer friction acts


def test_system_file_round_trip(lumped_fmus, tmp_path):
    """The chapter-4 system (layers as JSON, string parameters) written as TOML and read
    back runs the same co-simulation."""
    data = system_description(chapter4("BM"), lumped_fmus, 0.1)
    from_file = cosimulate(load_system(write_system_file(data, tmp_path / "ch4.toml")))
    direct = cosimulate(parse_system(data))
    assert from_file.ok and direct.ok, (from_file.message, direct.message)
    for name, values in direct.values.items():
        np.testing.assert_array_equal(from_file.values[name], values, err_msg=name)


@pytest.mark.parametrize("system", [chapter2("BM", Theta_deg=45.0), chapter4("AST")],
                         ids=["ch2 BM 45 deg", "ch4 AST"])
def test_macro_step_convergence(lumped_fmus, system):
    """Macro step h = k dt, components sub-stepping with inputs held: the deviation from
    the monolithic run over a 0.4 s transient is first order in the lag h - dt."""
    dt, t_end = 2.5e-4, 0.4
    ref = simulate(system, t_end, dt=dt)
    ks = np.array([8, 4, 2])
    errs = []
    for k in ks:
        r = _cosim(system, lumped_fmus, t_end, dt=dt, macro_step=k * dt)
        errs.append(np.max(np.abs(r.values["bha.Omega_b"] - ref.record["Omega_b"][::k])))
    slope = np.polyfit(np.log(ks - 1.0), np.log(errs), 1)[0]
    # measured 0.98 (BM) and 0.95 (AST); the band allows for the non-smooth contact
    # events inside the window, a different order (0 or 2) would fall outside it
    assert 0.8 < slope < 1.2, (errs, slope)


def test_pipe_twist_steps_are_exact_at_the_midpoints():
    """Any sequence of interface speeds, integrated by the midpoint rule (B.36): the twist
    carried from midpoint to midpoint is Omega_0 t^M - Phi_L^M."""
    rng = np.random.default_rng(1)
    h, Omega_0 = 2e-3, 8.0
    Omega = rng.uniform(-2.0, 12.0, 200)          # Omega_L at t_k
    Phi_B, theta, h_prev = 0.0, 0.0, 0.0
    for k in range(199):
        theta = lumped_pipe_twist_step(midpoint_interval(h_prev, h), theta, Omega_0, Omega[k])
        h_prev = h
        Phi_M = Phi_B + 0.5 * h * Omega[k]
        assert theta == pytest.approx(Omega_0 * (k + 0.5) * h - Phi_M, abs=1e-12)  # round-off
        Phi_B = Phi_M + 0.5 * h * Omega[k + 1]
    assert lumped_pipe_twist_step.py_func(h, 0.3, Omega_0, 1.0) == lumped_pipe_twist_step(
        h, 0.3, Omega_0, 1.0)
    assert midpoint_interval.py_func(h, h) == midpoint_interval(h, h) == h


def test_delay_law_cuts_nothing_behind_the_cut_front_with_no_cut():
    from drillcosim.fmus.bitrock.laws import bit_array
    from drillcosim.fmus.bitrock.formation import Formation
    from drillcosim.fmus.bitrock.profile import profile_for
    br = chapter4("AST").bitrock
    args = (Formation.from_params(br).arrays(), bit_array(br.bit), profile_for(br.bit).table())
    lag = 2.0 * LAG_TOL
    cut = delay_law(0.01, 1e-3, lag, False, *args)
    free = delay_law(0.01, 1e-3, lag, True, *args)
    assert cut[0] > 0.0 and cut[1] > 0.0
    assert free[:2] == (0.0, 0.0) and free[2:] == cut[2:]      # wear-flat law unchanged
    assert delay_law(0.01, 1e-3, 0.5 * LAG_TOL, True, *args) == cut
    assert delay_law.py_func(0.01, 1e-3, lag, True, *args) == free
    assert behind_cut_front(lag) and not behind_cut_front(LAG_TOL)


def test_lost_contact_rules():
    """Bounce only beyond round-off: no force and no wear-flat bound; the drift of an axial
    stick (d ~ -1e-14 m) keeps the law; behind the cut front only the cutting stops."""
    assert contact_rules(-2.0 * BOUNCE_TOL, 0.0, False, 5.0, 6.0, 7.0) == (0.0, 0.0, 0.0)
    assert contact_rules(-1e-14, 0.0, False, 5.0, 6.0, 7.0) == (5.0, 6.0, 7.0)
    assert contact_rules(1e-3, 2.0 * LAG_TOL, True, 5.0, 6.0, 7.0) == (0.0, 0.0, 7.0)
    assert contact_rules(1e-3, 2.0 * LAG_TOL, False, 5.0, 6.0, 7.0) == (5.0, 6.0, 7.0)
    assert contact_rules.py_func(-1.0, 0.0, False, 5.0, 6.0, 7.0) == (0.0, 0.0, 0.0)
    assert in_bounce(-2.0 * BOUNCE_TOL) and not in_bounce(-BOUNCE_TOL)


@pytest.mark.parametrize("mode", ["stop", "no_cut"])
def test_bitrock_component_on_backward_rotation(mode, tmp_path):
    """The bit-rock component of a chapter-2 system turned backwards: "stop" refuses the
    step naming the cause, "no_cut" takes it with no cutting force."""
    data = system_description(chapter2("AST"), tmp_path, 1.0, backward=mode)
    params = data["components"]["bitrock"]["parameters"]
    comp = BitRockComponent(params)
    dt = params["dt"]
    u = np.array([params["V_ss"], params["Omega_ss"], 0.0, 0.0, 0.0, 0.0])  # V_b, Omega_b, U_b, Phi_b, W_f, T_f
    assert comp.step(0.0, dt, u) == (True, "")
    u[1], u[2] = -1.0, params["V_ss"] * dt    # back from the angle 0
    ok, message = comp.step(dt, dt, u)
    if mode == "stop":
        assert not ok and "backward rotation" in message, message
        assert f"at t = {dt!r} s" in message
    else:
        out = dict(zip(comp.outputs, comp.y.tolist()))
        assert ok and out["lag"] > LAG_TOL
        assert out["W_c"] == out["T_c"] == 0.0 and out["W_f_max"] > 0.0
        assert math.isfinite(out["d"])
