"""Drilling performance of the lumped models against the thesis (Secs. 2.3, 4.3)."""
import numpy as np
import pytest

from drillcosim.solvers.lumped import nominal_state, simulate
from drillcosim.analysis.dimensionless import table_b_1
from drillcosim.analysis.lumped_kpis import (cycle_kpis, first_harmonic, interbedded_kpis,
                                      thesis_comparison, two_layer_mean)
from drillcosim.presets import chapter2, chapter4

T_END, T_AVG = 100.0, 40.0   # s: limit cycles are reached by ~30 s at these points


def kpis(**kw):
    dt = kw.pop("dt", None)
    r = simulate(chapter2(**kw), T_END, **({} if dt is None else {"dt": dt}))
    assert r.ok, r.message
    return cycle_kpis(r, T_AVG)


def test_chapter2_nominal_point_matches_the_thesis():
    """Sec. 2.3.3, W_0 = 192 kN, 80 rpm, vertical: BM 3.94e-3 m/s and 0.28, AST 6.08e-3 m/s
    and 0.37.  Untuned parameters (docs/parameters.md, chapter 2); 5% on ROP, 0.02 on efficiency (the
    acceptance tolerances the issue sets for this comparison)."""
    bm, ast = kpis(model="BM"), kpis(model="AST")
    print("\n" + thesis_comparison([("BM ROP [m/s]", bm.rop, 3.94e-3), ("BM efficiency", bm.efficiency, 0.28),
                                    ("AST ROP [m/s]", ast.rop, 6.08e-3),
                                    ("AST efficiency", ast.efficiency, 0.37)]))
    assert bm.n_cycles >= 10 and ast.n_cycles >= 10
    assert bm.rop == pytest.approx(3.94e-3, rel=0.05)
    assert ast.rop == pytest.approx(6.08e-3, rel=0.05)
    assert abs(bm.efficiency - 0.28) <= 0.02
    assert abs(ast.efficiency - 0.37) <= 0.02


@pytest.mark.parametrize("model", ["BM", "AST"])
def test_chapter2_trends(model):
    """Figs. 2.8-2.10: ROP rises with W_0 and Omega_0; efficiency rises with W_0 and falls
    with Omega_0; spatial friction (Theta = 90 deg) changes the ROP little; Delta = 1 does at
    least as well as Delta = 0."""
    low_w, high_w = kpis(model=model, W_0=171e3), kpis(model=model, W_0=211e3)
    slow, fast = kpis(model=model, rpm=60.0), kpis(model=model, rpm=100.0)
    assert low_w.rop < high_w.rop and low_w.efficiency < high_w.efficiency
    assert slow.rop < fast.rop and slow.efficiency > fast.efficiency
    base = kpis(model=model)
    incl = [kpis(model=model, Theta_deg=90.0, Delta=d) for d in ((0.0, 1.0) if model == "AST" else (0.0,))]
    for k in incl:
        print(f"\n{model} Theta=90: ROP {k.rop:.4e} vs {base.rop:.4e}, eta {k.efficiency:.4f} vs "
              f"{base.efficiency:.4f}, stabilizer torque {k.T_T:.0f} N m")
        assert k.T_T > 0.0
        # "barely changes": the thesis's curves with and without friction nearly overlap
        assert abs(k.rop - base.rop) < 0.05 * base.rop
    if model == "AST":
        assert incl[1].rop >= incl[0].rop and incl[1].efficiency >= incl[0].efficiency


@pytest.mark.parametrize("model", ["BM", "AST"])
def test_kpis_converge_in_dt(model):
    """Observed change of the cycle KPIs under halving dt; the default 2e-3 is within 1%
    of dt = 5e-4 (printed: the differences shrink with dt)."""
    ks = {dt: kpis(model=model, dt=dt) for dt in (4e-3, 2e-3, 1e-3, 5e-4)}
    ref = ks[5e-4]
    for dt, k in ks.items():
        print(f"\n{model} dt={dt:g}: ROP {k.rop:.5e} ({k.rop / ref.rop - 1:+.2%}), "
              f"eta {k.efficiency:.4f} ({k.efficiency / ref.efficiency - 1:+.2%})")
    assert abs(ks[2e-3].rop / ref.rop - 1) < 0.01
    assert abs(ks[2e-3].efficiency / ref.efficiency - 1) < 0.01
    assert abs(ks[1e-3].rop / ref.rop - 1) <= abs(ks[4e-3].rop / ref.rop - 1)


def test_two_layer_mean_is_the_traversal_average():
    """(4.39)-(4.42): two layers of thickness H drilled at V_u, V_l take H/V_u + H/V_l."""
    H, V_u, V_l, f_u, f_l = 0.0222, 4e-3, 1.5e-3, 0.3, 0.1
    t_u, t_l = H / V_u, H / V_l
    rop, f = two_layer_mean(f_u, f_l, V_u, V_l)
    assert rop == pytest.approx(2 * H / (t_u + t_l), rel=1e-15)
    assert f == pytest.approx((f_u * t_u + f_l * t_l) / (t_u + t_l), rel=1e-15)


def t_star():
    """Chapter 4 simulates and plots in the dimensionless time tau = t / t* (Table B.1,
    t* = 0.45 s), so its "2 Hz" and "4 Hz" (Sec. 4.3.2.1) are cycles per unit tau: a
    frequency in Hz times t*, compared to the thesis's printed (whole) digit."""
    return table_b_1(chapter4("BM"))["t_star"]


def chapter4_run(model, H_over_b, t_end=160.0):
    s = chapter4(model, H_over_b=H_over_b)
    # settle 30 s in the first (soft) layer before the layers begin (Sec. 4.3.1)
    return simulate(s, t_end, U_b_start=-30.0 * nominal_state(s).V_0)


def test_chapter4_bm_interbedded_performance():
    """Sec. 4.3.1: the layered ROP and efficiency lie between the soft and hard values and
    rise as H/b falls (Fig. 4.9).  Printed: first axial harmonic (thesis: 2 Hz)."""
    thin, thick = chapter4_run("BM", 1.0), chapter4_run("BM", 2.0)
    assert thin.ok and thick.ok
    k1, k2 = interbedded_kpis(thin), interbedded_kpis(thick)
    soft, hard = k1["per_type"]["rop"][::-1] if k1["types"][0][0] > k1["types"][1][0] else k1["per_type"]["rop"]
    f1 = first_harmonic(thin.record["t"], thin.record["V_b"], 60.0) * t_star()
    print(f"\nBM H=b: ROP {k1['rop']:.4e} (soft {soft:.4e}, hard {hard:.4e}), eta {k1['eta']:.3f}, "
          f"MSE {k1['E'] / 1e6:.0f} MPa, first axial harmonic {f1:.2f} per unit tau (thesis 2); "
          f"H=2b: ROP {k2['rop']:.4e}, eta {k2['eta']:.3f}")
    assert round(f1) == 2
    assert min(soft, hard) < k1["rop"] < max(soft, hard)
    assert k1["rop"] > k2["rop"] and k1["eta"] > k2["eta"]
    assert 0.0 < k1["Tf_ratio"] < 1.0 and k1["Wc_ratio"] + k1["Wf_ratio"] == pytest.approx(1.0)


def test_chapter4_ast_raises_rop_and_efficiency_until_it_turns_backwards():
    """Sec. 4.3.2, H = b, 440 kN, 80 rpm: the thesis's AST about doubles ROP and efficiency
    and its first axial harmonic is 4 Hz.  Here the AST's torsional oscillation grows until
    the bit turns backwards (~55 s, test_lumped_solver), so only the layers completed
    before that (no cutting behind the cut front, stop at bit bounce) are compared.  The
    band asserted for "roughly doubles" is 1.5-2.5 (chosen: the thesis's "almost 2 times"
    read as a factor, not a digit); the ratios are printed."""
    bm = interbedded_kpis(chapter4_run("BM", 1.0))
    s = chapter4("AST")
    r = simulate(s, 160.0, U_b_start=-30.0 * nominal_state(s).V_0, backward="no_cut")
    ast = interbedded_kpis(r)
    f1 = first_harmonic(r.record["t"], r.record["V_b"], 30.0) * t_star()
    print(f"\nAST H=b ({ast['n_layers']} layers before: {r.message[:40]}): ROP {ast['rop']:.4e} "
          f"= {ast['rop'] / bm['rop']:.2f} x BM, eta {ast['eta']:.3f} = {ast['eta'] / bm['eta']:.2f} x BM "
          f"(thesis ~2 x), first axial harmonic {f1:.2f} per unit tau (thesis 4)")
    assert 1.5 < ast["rop"] / bm["rop"] < 2.5 and 1.5 < ast["eta"] / bm["eta"] < 2.5
    assert round(f1) == 4


@pytest.mark.parametrize("model", ["BM", "AST"])
def test_efficiency_estimate_of_section_2_3_1(model):
    """The thesis estimates <T_f> as f_ratio <W_f + lambda_Tba> (Sec. 2.3.1): vertical, the
    axial reaction is the wear-flat force alone; at 90 deg (stabilizer on the bit's own
    coordinate: Delta = 0) the stabilizer's axial share is small, as the thesis says, and
    the estimate stays within 0.01 of the efficiency from the wear-flat torque (the
    difference is the torsional stick phases, where T_f < f_ratio W_f)."""
    vertical = simulate(chapter2(model=model), 60.0)
    r = vertical.record
    assert np.array_equal(r["int_W_fT"], r["int_W_f"])
    inclined = simulate(chapter2(model=model, Theta_deg=90.0, Delta=0.0), T_END)
    assert inclined.ok, inclined.message
    k = cycle_kpis(inclined, T_AVG)
    ri = inclined.record
    share = abs(ri["int_W_fT"][-1] - ri["int_W_f"][-1]) / ri["int_W_f"][-1]
    print(f"\n{model} 90 deg: efficiency {k.efficiency:.4f}, estimate {k.efficiency_wf:.4f}, "
          f"stabilizer share of the axial reaction {share:.2e}")
    assert share < 0.01   # chosen: "negligible" read as under 1% of the axial reaction
    # chosen: half the 0.02 the chapter-2 efficiency comparison with the thesis allows
    assert abs(k.efficiency - k.efficiency_wf) < 0.01
