"""The chapter-5 statement scorers on synthetic stores whose answer is known.

``thesis_world`` builds the three grids (operating, tuning, robustness) and the nominal
point's series from closed-form KPIs that satisfy every statement as the thesis words it
(gains topping out at 18% / 20%, 12% / 15%, a 25% contact-force reduction, x3 peaks, the
optimum at 1979.2 kN/m / 30 deg ...).  Every scorer must then say "holds"; each mutation
below breaks one statement, whose scorer must then say "fails"; with every run marked
bounce / backward every scorer must say "not measurable".
"""
import json

import numpy as np
import pandas as pd
import pytest

from drillcosim.analysis import ch5_statements as cs

kN, MPa = 1e3, 1e6
H0S = (16.9, 39.6, 56.6, 73.6, 96.2)
PARAMS = json.dumps({"settings": {"t_start": 40.0}})


def _row(key, **kw):
    return dict(key=key, valid=True, bounce_steps=0, backward_steps=0, message="",
                params=PARAMS, **kw)


def _operating():
    rows = []
    for rock in (120 * MPa, 60 * MPa):
        for model in ("BM", "AST"):
            for H in H0S:
                for rpm in (30.0, 60.0, 120.0):
                    x, w = (96.2 - H) / 79.3, np.log2(rpm / 30.0) / 2.0
                    rop, eff, doc = 0.005 * (1 + x) * (1 + w), 0.6 + 0.1 * x - 0.02 * w, 1e-3 * (1 + x)
                    contact, toi = 0.4, 0.3
                    if rock == 60 * MPa and rpm != 60.0:
                        toi = 0.005
                    if model == "AST":
                        rop, eff, doc = 1.1 * rop, eff * (1.05 + 0.13 * x), doc * (1.05 + 0.15 * x)
                        contact = 0.3
                        toi = 0.02 if (rock == 60 * MPa and rpm != 60.0) else 0.03
                    rows.append(_row(f"op-{rock / MPa:g}-{model}-{H}-{rpm:g}", rock=rock, model=model,
                                     H_0=H * kN, rpm=rpm, rop=rop, efficiency=eff, doc=doc,
                                     contact_ratio=contact, toi_ratio=toi, stick_fraction=0.3,
                                     omega_b_peak=1.5))
    return pd.DataFrame(rows)


def _series(peak, freq, W_f, T_L_amp):
    t = np.arange(0.0, 80.0, 0.005)
    s = np.sin(2 * np.pi * freq * t)
    return pd.DataFrame({"t": t, "bha.V_b": peak * np.maximum(0.0, s), "bha.W_f": W_f + 0 * t,
                         "pipe.T_L": 10e3 + T_L_amp * s, "bitrock.T_c": 5e3 + 1e3 * s,
                         "bha.T_f": 1e3 + 0 * t})


def _tuning():
    rows = []
    for L in (700.0, 1000.0, 1500.0):
        for rock in (60 * MPa, 90 * MPa, 120 * MPa):
            b_opt = 15.0 if (L, rock) == (700.0, 120 * MPa) else 30.0
            for K in (456.7, 1065.7, 1522.5, 1979.2):
                for beta in (15.0, 30.0, 45.0, 60.0):
                    eff = 0.7 + 0.02 * K / 1979.2 - 1e-4 * (beta - b_opt) ** 2
                    rows.append(_row(f"tu-{L}-{rock}-{K}-{beta}", L=L, rock=rock, efficiency=eff,
                                     **{"bha.K_b": K * kN, "bha.beta_deg": beta}))
    return pd.DataFrame(rows)


def _robustness():
    rows, cases = [], [(r, H, L, k) for r in (60.0, 120.0) for H in (56.6, 16.9)
                       for L in (700.0, 1000.0, 1500.0) for k in (60.0, 72.0, 90.0, 120.0)]
    for i, (rpm, H, L, rock) in enumerate(cases):
        z = i / (len(cases) - 1)
        soft_fast = rpm == 120.0 and rock == 60.0
        for design, eg, dg, contact, toi in (
                ("BM", 0.0, 0.0, 0.4, 0.001 if soft_fast else 0.3),
                ("standard", 0.04 + 0.08 * z, 0.05 + 0.10 * z, 0.3, 0.04),
                ("tuned", 0.06 + 0.12 * z, 0.08 + 0.12 * z, 0.25, 0.03)):
            rows.append(_row(f"ro-{i}-{design}", rpm=rpm, H_0=H * kN, L=L, rock=rock * MPa,
                             model="BM" if design == "BM" else "AST", efficiency=0.6 * (1 + eg),
                             doc=1e-3 * (1 + dg), contact_ratio=contact, toi_ratio=toi,
                             **{"tag.design": design}))
    return pd.DataFrame(rows)


def thesis_world():
    op = _operating()
    series = {op.loc[(op.model == m) & np.isclose(op.rock, 120 * MPa) & np.isclose(op.H_0, 56.6 * kN)
                     & (op.rpm == 60.0), "key"].iloc[0]: s
              for m, s in (("BM", _series(0.01, 0.5, 100e3, 3e3)),
                           ("AST", _series(0.03, 1.0, 75e3, 0.3e3)))}
    return cs.Grids({"operating": op, "tuning": _tuning(), "robustness": _robustness()},
                    {"operating": series.get})


def _at(df, **kw):
    return cs.select(df, **kw).index


def _nominal_key(g, model):
    op = g.frames["operating"]
    return op.loc[_at(op, model=model, **cs.NOMINAL), "key"].iloc[0]


def _set_series(g, model, **columns):
    key = _nominal_key(g, model)
    s = g.series["operating"](key).copy()
    for c, v in columns.items():
        s[c] = v(s)
    table = {_nominal_key(g, m): g.series["operating"](_nominal_key(g, m)) for m in ("BM", "AST")}
    table[key] = s
    g.series["operating"] = table.get


def _scale(g, grid, kpi, factor, **where):
    df = g.frames[grid]
    df.loc[_at(df, **where), kpi] *= factor


def _put(g, grid, kpi, value, **where):
    df = g.frames[grid]
    df.loc[_at(df, **where), kpi] = value


def _by_rows(g, grid, kpi, fn, **where):
    df = g.frames[grid]
    idx = _at(df, **where)
    df.loc[idx, kpi] = [fn(r) for r in df.loc[idx].to_dict("records")]


HARD = dict(rock=120 * MPa)
T, S, B = ({"tag.design": d} for d in ("tuned", "standard", "BM"))
ONE = dict(rpm=60.0, H_0=56.6 * kN, L=1000.0, rock=90 * MPa)
MUTATIONS = {
    "op_rop_ast_above_bm": lambda g: _scale(g, "operating", "rop", 0.8, model="AST", H_0=39.6 * kN, rpm=30.0, **HARD),
    "op_eff_ast_above_bm": lambda g: _scale(g, "operating", "efficiency", 0.8, model="AST", H_0=96.2 * kN, rpm=30.0, **HARD),
    "op_rop_up_as_H0_falls": lambda g: _by_rows(g, "operating", "rop", lambda r: r["H_0"] * r["rpm"], **HARD),
    "op_rop_up_with_omega": lambda g: _by_rows(g, "operating", "rop", lambda r: 1.0 / r["rpm"], **HARD),
    "op_eff_up_as_H0_falls": lambda g: _by_rows(g, "operating", "efficiency", lambda r: r["H_0"], **HARD),
    "op_eff_slightly_down_with_omega": lambda g: _by_rows(g, "operating", "efficiency",
                                                         lambda r: 0.6 / r["rpm"] ** 0.3, **HARD),
    "op_eff_gain_up_to_18": lambda g: _scale(g, "operating", "efficiency", 1.3, model="AST", H_0=56.6 * kN, rpm=60.0, **HARD),
    "op_doc_gain_up_to_20": lambda g: _by_rows(g, "operating", "doc", lambda r: 1e-3 * (1 + (96.2e3 - r["H_0"]) / 79.3e3) * (1.01 if r["model"] == "AST" else 1.0), **HARD),
    "op_contact_ratio_lower": lambda g: _put(g, "operating", "contact_ratio", 0.5, model="AST", H_0=16.9 * kN, rpm=120.0, **HARD),
    "nom_contact_reduction_25": lambda g: _set_series(g, "AST", **{"bha.W_f": lambda s: 95e3 + 0 * s.t}),
    "nom_peak_vb_x3": lambda g: _set_series(g, "AST", **{"bha.V_b": lambda s: s["bha.V_b"] * 0.4}),
    "nom_higher_frequency": lambda g: _set_series(g, "AST", **{"bha.V_b": lambda s: 0.03 * np.maximum(0, np.sin(2 * np.pi * 0.25 * s.t))}),
    "nom_limit_cycles": lambda g: _put(g, "operating", "stick_fraction", 0.0, model="AST", **cs.NOMINAL),
    "nom_toi_pp": lambda g: _set_series(g, "AST", **{"pipe.T_L": lambda s: 10e3 + 3e3 * np.sin(2 * np.pi * s.t)}),
    "op_toi_lower_hard": lambda g: _put(g, "operating", "toi_ratio", 0.5, model="AST", H_0=73.6 * kN, rpm=60.0, **HARD),
    "op_toi_lower_soft_60rpm": lambda g: _put(g, "operating", "toi_ratio", 0.5, model="AST", H_0=73.6 * kN, rpm=60.0, rock=60 * MPa),
    "op_toi_higher_soft_30_120": lambda g: _put(g, "operating", "toi_ratio", 0.001, model="AST", H_0=16.9 * kN, rpm=30.0, rock=60 * MPa),
    "op_bm_toi_near_zero_soft_120": lambda g: _put(g, "operating", "toi_ratio", 0.05, model="BM", H_0=16.9 * kN, rpm=120.0, rock=60 * MPa),
    "tun_optimum_fig517": lambda g: _by_rows(g, "tuning", "efficiency", lambda r: 0.7 - r["bha.K_b"] * 1e-9, L=1000.0, rock=60 * MPa),
    "tun_optimum_Kb_fig518": lambda g: _by_rows(g, "tuning", "efficiency", lambda r: 0.7 - r["bha.K_b"] * 1e-9 - 1e-4 * (r["bha.beta_deg"] - 30) ** 2),
    "tun_optimum_beta_fig518": lambda g: _by_rows(g, "tuning", "efficiency", lambda r: 0.7 + r["bha.K_b"] * 1e-9 - 1e-4 * (r["bha.beta_deg"] - 45) ** 2),
    "rob_tuned_eff_above_standard": lambda g: _put(g, "robustness", "efficiency", 0.6, **T, **ONE),
    "rob_tuned_doc_above_standard": lambda g: _put(g, "robustness", "doc", 1e-3, **T, **ONE),
    "rob_tuned_eff_up_to_18": lambda g: _put(g, "robustness", "efficiency", 0.6 * 1.5, **T, **ONE),
    "rob_tuned_doc_up_to_20": lambda g: _put(g, "robustness", "doc", 1.01e-3, **T),
    "rob_standard_eff_up_to_12": lambda g: _put(g, "robustness", "efficiency", 0.6 * 1.3, **S, **ONE),
    "rob_standard_doc_up_to_15": lambda g: _put(g, "robustness", "doc", 1.3e-3, **S, **ONE),
    "rob_ast_eff_above_bm": lambda g: _put(g, "robustness", "efficiency", 0.55, **S, **ONE),
    "rob_tuned_contact_lowest": lambda g: _put(g, "robustness", "contact_ratio", 0.35, **T, **ONE),
    "rob_ast_contact_below_bm": lambda g: _put(g, "robustness", "contact_ratio", 0.5, **S, **ONE),
    "rob_tuned_toi_lowest_60rpm": lambda g: _put(g, "robustness", "toi_ratio", 0.045, **T, **ONE),
    "rob_tuned_toi_lowest_120rpm": lambda g: _put(g, "robustness", "toi_ratio", 0.045, rpm=120.0, **T),
    "rob_bm_toi_lowest_soft_120rpm": lambda g: _put(g, "robustness", "toi_ratio", 0.1, rpm=120.0, H_0=16.9 * kN, L=700.0, rock=60 * MPa, **B),
    "rob_ast_toi_below_005": lambda g: _put(g, "robustness", "toi_ratio", 0.06, **T, **ONE),
}
IDS = [s.id for s in cs.STATEMENTS]
BY_ID = {s.id: s for s in cs.STATEMENTS}


def test_every_statement_has_a_mutation():
    assert sorted(MUTATIONS) == sorted(IDS)
    assert len(set(IDS)) == len(IDS)


def test_all_hold_in_the_thesis_world():
    scored = cs.score_all(thesis_world())
    bad = scored[scored.verdict != cs.HOLDS]
    assert bad.empty, bad[["id", "verdict", "measured"]].to_string()


@pytest.mark.parametrize("sid", IDS)
def test_mutation_fails(sid):
    g = thesis_world()
    MUTATIONS[sid](g)
    v = BY_ID[sid].score(g)
    assert v.verdict == cs.FAILS, v.measured


def _invalidate(g, grid, **where):
    df = g.frames[grid]
    idx = _at(df, **where) if where else df.index
    df.loc[idx, "valid"] = False
    df.loc[idx, "bounce_steps"] = 7
    df.loc[idx, "backward_steps"] = 3
    df.loc[idx, "message"] = "not valid: 3 steps turning backwards (Omega_b < 0)"


def test_all_not_measurable_when_every_run_bounces():
    g = thesis_world()
    for grid in g.frames:
        _invalidate(g, grid)
    scored = cs.score_all(g)
    assert (scored.verdict == cs.NA).all(), scored[["id", "verdict"]].to_string()
    assert cs.excluded(g.frames["operating"]) == dict(bounce=60, backward=60, other=0)


def test_missing_grids_not_measurable():
    scored = cs.score_all(cs.Grids({}))
    assert (scored.verdict == cs.NA).all()


def test_every_point_needs_every_point():
    """One invalid point (the rest satisfying) leaves an "at every point" statement not
    measurable; an invalid point next to a violating one still fails."""
    g = thesis_world()
    _invalidate(g, "operating", model="AST", H_0=39.6 * kN, rpm=30.0, **HARD)
    assert BY_ID["op_rop_ast_above_bm"].score(g).verdict == cs.NA
    _scale(g, "operating", "rop", 0.8, model="AST", H_0=16.9 * kN, rpm=30.0, **HARD)
    assert BY_ID["op_rop_ast_above_bm"].score(g).verdict == cs.FAILS


def test_up_to_fails_above_the_band_whatever_the_coverage():
    g = thesis_world()
    _invalidate(g, "operating", model="AST", rpm=30.0, **HARD)
    _invalidate(g, "operating", model="AST", rpm=120.0, **HARD)
    assert BY_ID["op_eff_gain_up_to_18"].score(g).verdict == cs.NA      # 5/15 measured
    _scale(g, "operating", "efficiency", 1.3, model="AST", H_0=56.6 * kN, rpm=60.0, **HARD)
    assert BY_ID["op_eff_gain_up_to_18"].score(g).verdict == cs.FAILS


def test_optimum_needs_the_thesis_design_valid():
    g = thesis_world()
    _invalidate(g, "tuning", L=1000.0, rock=60 * MPa, **{"bha.K_b": 1979.2 * kN, "bha.beta_deg": 30.0})
    assert BY_ID["tun_optimum_fig517"].score(g).verdict == cs.NA


def test_bounds_of_about_and_up_to():
    """The written tolerances: about 25% accepts 20-30%, up to x3 accepts x2-x4."""
    assert cs.about(0.201, 0.25, "").verdict == cs.HOLDS
    assert cs.about(0.199, 0.25, "").verdict == cs.FAILS
    df = thesis_world().frames["operating"]
    s = pd.Series([1.0, 2.01])
    assert cs.up_to(s, 3.0, 2, "", df).verdict == cs.HOLDS
    assert cs.up_to(pd.Series([4.01]), 3.0, 1, "", df).verdict == cs.FAILS
    assert cs.up_to(pd.Series([1.99]), 3.0, 1, "", df).verdict == cs.FAILS


def test_nominal_grids_from_two_runs():
    """The demo's path: two short monolithic runs at the nominal point give measurable
    nominal-point statements, the same verdicts as the scorer on the run's KPIs."""
    from drillcosim.presets import chapter5
    from drillcosim.solvers.chapter5 import initial_model, simulate

    runs = {m: simulate(initial_model(chapter5(model=m)), 12.0, 1e-3) for m in ("BM", "AST")}
    g = cs.nominal_grids(runs, 6.0)
    scored = cs.score_all(g, [BY_ID[i] for i in cs.NOMINAL_IDS])
    assert set(scored.id) == set(cs.NOMINAL_IDS)
    assert set(scored.verdict) <= {cs.HOLDS, cs.FAILS}, scored.to_string()
    bm, ast = (g.series["operating"](m) for m in ("BM", "AST"))
    w = bm["t"] >= 6.0
    red = 1.0 - ast["bha.W_f"][w].mean() / bm["bha.W_f"][w].mean()
    assert f"{red:.3g}" in scored.set_index("id").loc["nom_contact_reduction_25", "measured"]


def _nominal_verdicts(**preset) -> pd.Series:
    """Verdicts of the nominal statements on chapter5(model=BM / AST, **preset) runs of
    80 s, window from 40 s (the studies' run settings)."""
    from drillcosim.presets import chapter5
    from drillcosim.solvers.chapter5 import initial_model, simulate

    runs = {m: simulate(initial_model(chapter5(model=m, **preset)), 80.0, 1e-3)
            for m in ("BM", "AST")}
    scored = cs.score_all(cs.nominal_grids(runs, 40.0), [BY_ID[i] for i in cs.NOMINAL_IDS])
    return scored.set_index("id")[["verdict", "measured"]]


def test_defaults_keep_the_nominal_statements_that_hold():
    """Today's chapter-5 defaults: the statements the calibration report says hold for them
    (README, "Chapter 5 against the thesis's statements": nom_higher_frequency,
    nom_limit_cycles, nom_toi_pp; the other 31 fail or are not measurable) hold on the
    nominal BM and AST runs of 80 s, window from 40 s (the study's run settings)."""
    v = _nominal_verdicts()
    for sid in ("nom_higher_frequency", "nom_limit_cycles", "nom_toi_pp"):
        assert v.loc[sid, "verdict"] == cs.HOLDS, v.loc[sid, "measured"]


def test_statements_calibration_keeps_its_nominal_statements():
    """chapter5(calibration="statements") (k_a = k_t = 1 1/s, mu = 0.84): the five nominal
    statements the calibration's scores say hold for it (README, "Chapter 5 against the
    thesis's statements").  The list was taken from those scores, after seeing them: it
    guards the preset against a change of the model, not the calibration itself."""
    v = _nominal_verdicts(calibration="statements")
    for sid in ("nom_contact_reduction_25", "nom_peak_vb_x3", "nom_higher_frequency",
                "nom_limit_cycles", "nom_toi_pp"):
        assert v.loc[sid, "verdict"] == cs.HOLDS, v.loc[sid, "measured"]
