"""Monolithic lumped solvers of chapters 2 and 4: fixed point, delay, stops, bad input."""
import math

import numpy as np
import pytest

from drillcosim.fmus.common.validation import ParameterError
from drillcosim.solvers.lumped import BACKWARD, BIT_BOUNCE, nominal_state, simulate
from drillcosim.presets import chapter2, chapter4


@pytest.mark.parametrize("system", [chapter2("BM"), chapter2("AST"),
                                    chapter2("BM", Theta_deg=45.0),
                                    chapter2("AST", Theta_deg=90.0, Delta=0.3),
                                    chapter4("AST")], ids=["BM", "AST", "BM45", "AST90", "ch4"])
def test_nominal_solution_is_a_fixed_point(system):
    """Without the initial perturbation the nominal solution (2.32-2.34, 2.38-2.54) stays put:
    d_n = V_0 t_n0 exactly (delay exact at constant speed), forces in balance.  The nominal
    solution is unstable, so round-off grows; 50 steps keep it below 1e-12."""
    r = simulate(system, 0.1, dt=2e-3, perturbation=0.0)
    nom = r.nominal
    for name, ref in (("V_b", nom.V_0), ("V", nom.V_0), ("Omega_b", system.rig.Omega_0),
                      ("Omega", system.rig.Omega_0), ("d_n", nom.d_n0), ("t_n", nom.t_n0),
                      ("W_f", nom.W_f0)):
        np.testing.assert_allclose(r.record[name], ref, rtol=1e-12, err_msg=name)
    np.testing.assert_allclose(r.record["U_b"], nom.V_0 * r.record["t"], atol=1e-14)


def test_nominal_rop_solves_the_axial_balance():
    """(2.32) with (2.33)-(2.34): W_0 - W_f0 = (D + K_c) V_0 + mu_w F_N V_0 / |gamma|; the
    disc share Delta does not change V_0, and friction lowers it."""
    s0, s1 = chapter2("AST"), chapter2("AST", Theta_deg=90.0, Delta=0.7)
    n0, n1, n2 = nominal_state(s0), nominal_state(s1), nominal_state(chapter2("BM", Theta_deg=90.0))
    assert n1.V_0 == pytest.approx(n2.V_0, rel=1e-14)
    assert n1.V_0 < n0.V_0
    W_0 = s0.pipe.W_s - s0.rig.H_0
    K_c = 2 * math.pi * 0.108 * 0.625 * 200e6 / s0.rig.Omega_0
    assert n0.V_0 == pytest.approx((W_0 - n0.W_f0) / (s0.pipe.D + K_c), rel=1e-13)


def test_delay_grows_like_t_while_the_bit_sticks():
    """Through a torsional stick (Omega_b = 0) the root of (2.8) stays put: t_n grows by dt
    per step, and d_n follows the axial motion alone."""
    r = simulate(chapter2("BM"), 100.0, dt=2e-3)
    rec = r.record
    stick = np.abs(rec["Omega_b"]) < 1e-12
    runs = np.flatnonzero(stick[1:] & stick[:-1]) + 1
    assert runs.size > 100, "the BM response at 192 kN, 80 rpm has torsional stick phases"
    growth = rec["t_n"][runs] - rec["t_n"][runs - 1]
    # the delay sample is the step's midpoint; inside a stick it advances exactly dt
    np.testing.assert_allclose(growth, 2e-3, rtol=1e-9)
    assert rec["t_n"].max() > 3 * r.nominal.t_n0


@pytest.mark.parametrize("make", [lambda: chapter2(Theta_deg=91.0), lambda: chapter2(Theta_deg=-1.0),
                                  lambda: chapter2(Delta=1.2), lambda: chapter2(Delta=-0.1),
                                  lambda: chapter4(H_over_b=0.5)])
def test_bad_geometry_raises(make):
    with pytest.raises(ParameterError, match="allowed range"):
        make()


def test_hook_load_without_positive_rop_raises():
    """W_0 = W_s - H_0 at or below the wear-flat force n a sigma l_n = 155.5 kN gives V_0 <= 0."""
    with pytest.raises(ParameterError, match=r"RigInputs.H_0 = .* V_0 <= 0.*allowed range"):
        simulate(chapter2(W_0=150e3), 1.0)


def test_bad_run_arguments_raise():
    for kw in ({"dt": 0.0}, {"t_end": -1.0}, {"record_every": 0}, {"backward": "clamp"}):
        with pytest.raises(ParameterError):
            simulate(chapter2("BM"), **({"t_end": 1.0} | kw))


@pytest.mark.parametrize("mode, status, text", [("stop", BACKWARD, "backward rotation"),
                                                ("no_cut", BIT_BOUNCE, "bit bounce")])
def test_excluded_motion_stops_with_a_recorded_status(mode, status, text):
    """Chapter 4, AST, H = b, 440 kN, 80 rpm: the torsional oscillation grows until the bit
    turns backwards (t ~ 55 s); without cutting behind the cut front the bit then bounces.
    The run stops, names the time and the state, and keeps the results so far."""
    s = chapter4("AST")
    r = simulate(s, 100.0, dt=2e-3, U_b_start=-30 * nominal_state(s).V_0, backward=mode)
    assert r.status == status and not r.ok
    assert text in r.message and "stopped at t = " in r.message and "Omega_b = " in r.message
    t_stop = float(r.message.split("t = ")[1].split(" s")[0])
    assert 20.0 < t_stop < 100.0
    assert r.record["t"][-1] == pytest.approx(t_stop, abs=2e-3)
    assert np.all(np.isfinite(r.record["V_b"]))
    assert not r.valid and r.verdict == f"not valid: {r.message.split(': ', 1)[1].split(';')[0]}"
    assert (r.bounce_steps, r.backward_steps > 0) == ((0, True) if mode == "stop" else (1, True))


def test_dimensionless_coordinates():
    """Perturbation coordinates (2.28): u_b(0) = phi_b(0) = u(0) = 1e-4, tau = t / t*."""
    r = simulate(chapter2("AST"), 1.0, dt=2e-3)
    z = r.dimensionless()
    assert z["u_b"][0] == pytest.approx(1e-4, rel=1e-9)
    assert z["u"][0] == pytest.approx(1e-4, rel=1e-6)
    assert z["phi_b"][0] == pytest.approx(1e-4, rel=1e-12)
    assert z["tau"][-1] == pytest.approx(1.0 / r.t_star)
    assert r.L_star == pytest.approx(7.13e-4, rel=2e-3)    # Table 2.1, printed to 3 digits
    np.testing.assert_allclose(z["delta"], 6 * r.record["d_n"] / r.L_star)


def test_a_completed_run_is_valid():
    r = simulate(chapter2("BM"), 2.0)
    assert r.ok and r.valid and r.verdict == "valid" and r.bounce_steps == r.backward_steps == 0


def test_chunked_run_equals_one_call_and_an_interrupt_keeps_the_rows(monkeypatch, interrupt_on_call):
    """The loop runs in chunks of CHUNK_STEPS (so that a signal takes effect between them):
    chunks of 7 steps give the one-call run bit for bit (record and per-layer sums), and a
    SIGINT during the run ends it INTERRUPTED with the rows computed so far."""
    from drillcosim.solvers import lumped
    s = chapter4("AST")
    whole = simulate(s, 1.0)
    monkeypatch.setattr(lumped, "CHUNK_STEPS", 7)
    chunked = simulate(s, 1.0)
    for name in whole.record:
        np.testing.assert_array_equal(chunked.record[name], whole.record[name], err_msg=name)
    np.testing.assert_array_equal(chunked.layer_sums, whole.layer_sums)
    interrupt_on_call(lumped, "_run", 3)
    cut = simulate(s, 1.0)
    assert cut.status == lumped.INTERRUPTED and not cut.valid
    assert cut.message.startswith("interrupted by SIGINT at t = ")
    assert len(cut.record["t"]) == 3 * 7 + 1
    for name in whole.record:
        np.testing.assert_array_equal(cut.record[name], whole.record[name][:22], err_msg=name)
