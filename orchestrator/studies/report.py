"""A Markdown report: each study's outcome beside the thesis's statement, with its figures.

:func:`write_report` takes study stores, draws their figures (:func:`plot_store`) and, for
the built-in studies, evaluates the thesis's statements on the stored results (the
``CLAIMS`` functions: each returns rows of statement, thesis value, ours, verdict).
Runs that are not valid (stopped, failed, backward rotation:
:func:`drillcosim.cosim.records.run_validity`) are counted and left out of the checks, and
the report says how many; runs with bit bounce are valid and in the checks, and the report
gives how many bounced and their share of steps in bounce.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from drillcosim.studies.builtin import FIGURES
from drillcosim.studies.plots import optimal_designs, plot_store
from drillcosim.studies.store import Store

kN, MPa = 1e3, 1e6


def _verdict(ok) -> str:
    if ok is None:
        return "n/a"
    return "agrees" if ok else "differs"


def _share(x: np.ndarray) -> float:
    return float(np.mean(x)) if len(x) else float("nan")


def _monotone(d: pd.DataFrame, x: str, kpi: str, sign: int) -> float:
    """Share of consecutive steps along x where kpi moves in direction ``sign``."""
    d = d[d["valid"]].sort_values(x)
    return _share(np.sign(np.diff(d[kpi].to_numpy(float))) == sign)


def _sel(df, **kw):
    m = np.ones(len(df), bool)
    for k, v in kw.items():
        m &= np.isclose(df[k].astype(float), v) if isinstance(v, float) else (df[k] == v).to_numpy()
    return df[m]


def _ch2_operating(df):
    rows = []
    for kpi, x, sign, fixed, text in (
            ("rop", "W_0", 1, dict(rpm=80.0), "ROP rises with W_0"),
            ("rop", "rpm", 1, dict(W_0=171 * kN), "ROP rises with Omega_0"),
            ("efficiency", "W_0", 1, dict(rpm=80.0), "efficiency rises with W_0"),
            ("efficiency", "rpm", -1, dict(W_0=171 * kN), "efficiency falls with Omega_0")):
        shares = [_monotone(_sel(df, Theta_deg=th, model=m, Delta=de, **fixed), x, kpi, sign)
                  for th in (0.0, 45.0, 90.0) for m, de in (("BM", 0.0), ("AST", 0.0), ("AST", 1.0))]
        s = float(np.nanmean(shares))
        rows.append((text + " (Figs. 2.8-2.10)", "all curves", f"{s:.0%} of the steps", _verdict(s >= 0.9)))
    piv = df[df["valid"]].pivot_table(index=["model", "Delta", "W_0", "rpm"], columns="Theta_deg",
                                      values="rop")
    rel = (piv[90.0] / piv[0.0] - 1.0).abs()
    rows.append(("spatial friction hardly affects the ROP (Theta 90 vs 0)", "curves nearly overlap",
                 f"max |change| {rel.max():.1%}, median {rel.median():.1%}", _verdict(rel.median() < 0.05)))
    a1 = _sel(df, model="AST", Delta=1.0, Theta_deg=90.0).set_index(["W_0", "rpm"])
    a0 = _sel(df, model="AST", Delta=0.0, Theta_deg=90.0).set_index(["W_0", "rpm"])
    for kpi in ("rop", "efficiency"):
        better = _share((a1[kpi] >= a0[kpi]).to_numpy())
        rows.append((f"Theta = 90 deg: Delta = 1 gives a higher {kpi} than Delta = 0 (Fig. 2.10)",
                     "Delta = 1 higher", f"at {better:.0%} of the points", _verdict(better >= 0.9)))
    bm = _sel(df, model="BM").set_index(["Theta_deg", "W_0", "rpm"])
    ast = _sel(df, model="AST", Delta=0.0).set_index(["Theta_deg", "W_0", "rpm"])
    for kpi in ("rop", "efficiency"):
        gain = (ast[kpi] / bm[kpi]).dropna()
        rows.append((f"the AST raises the {kpi} over a broad range", "+50% ROP, +30% eta at 192 kN, 80 rpm",
                     f"higher at {_share((gain > 1).to_numpy()):.0%} of the points, median x{gain.median():.2f}",
                     _verdict(_share((gain > 1).to_numpy()) >= 0.9)))
    return rows


def _ch2_tool_design(df):
    rows = []
    ok = df[df["valid"]]
    for rpm in (50.0, 120.0):
        best = [ok[np.isclose(ok.rpm, rpm) & np.isclose(ok.Theta_deg, th)].nlargest(1, "efficiency")
                for th in (0.0, 45.0, 90.0)]
        betas = [float(b["bha.beta_deg"].iloc[0]) for b in best if len(b)]
        kbs = [float(b["bha.K_b"].iloc[0]) / kN for b in best if len(b)]
        rows.append((f"optimal lead angle at {rpm:g} rpm (Theta = 0, 45, 90 deg)", "about 30 deg",
                     f"{betas} deg (K_b {kbs} kN/m)",
                     _verdict(all(20.0 <= b <= 40.0 for b in betas))))
    d = _sel(ok, rpm=50.0, **{"bha.K_b": 1522.5 * kN})
    g = []
    for th in (0.0, 45.0, 90.0):
        e = _sel(d, Theta_deg=th).set_index("bha.beta_deg")["efficiency"]
        if 30.0 in e.index and 45.0 in e.index:
            g.append(e[30.0] / e[45.0] - 1.0)
    rows.append(("50 rpm: efficiency gained by beta 45 -> 30 deg (K_b = 1522.5 kN/m)", "2% to 7%",
                 ", ".join(f"{x:+.1%}" for x in g), _verdict(bool(g) and all(0.0 < x < 0.1 for x in g))))
    kb = sorted(ok["bha.K_b"].unique())
    d = _sel(ok, rpm=50.0, **{"bha.beta_deg": 30.0})
    lo = d[np.isclose(d["bha.K_b"], kb[0])].set_index("Theta_deg")["efficiency"]
    hi = d[np.isclose(d["bha.K_b"], kb[-1])].set_index("Theta_deg")["efficiency"]
    diff = (lo - hi).dropna()
    rows.append((f"50 rpm: a softer spring gives a higher efficiency (K_b {kb[0] / kN:g} vs "
                 f"{kb[-1] / kN:g} kN/m, beta 30 deg)", "higher, effect smaller than beta's",
                 ", ".join(f"{x:+.3f}" for x in diff), _verdict(bool(len(diff)) and (diff > 0).all())))
    return rows


def _ch4_layers(df):
    rows = []
    for H_0 in (440 * kN, 420 * kN):
        d = _sel(df, model="BM", H_0=H_0).set_index("H_over_b")
        if 1.0 in d.index and 10.0 in d.index:
            r = d.loc[1.0, "rop"] / d.loc[10.0, "rop"] - 1
            e = d.loc[1.0, "efficiency"] / d.loc[10.0, "efficiency"] - 1
            rows.append((f"BM, {H_0 / kN:g} kN: ROP and efficiency rise as H/b falls "
                         "(H/b = 1 vs 10, Fig. 4.9)", "about +88% and +85% (440 kN)",
                         f"{r:+.0%}, {e:+.0%}", _verdict(r > 0 and e > 0)))
    d = df[df["model"] == "BM"]
    between = ((d["rop"] - d["rop_soft"]) * (d["rop"] - d["rop_hard"]) < 0).to_numpy()
    rows.append(("layered ROP lies between the soft- and hard-layer ROPs", "between",
                 f"at {_share(between):.0%} of the BM runs", _verdict(_share(between) == 1.0)))
    bm = _sel(df, model="BM").set_index(["H_0", "H_over_b"])
    ast = _sel(df, model="AST").set_index(["H_0", "H_over_b"])
    for kpi, thesis in (("rop", "higher"), ("efficiency", "about 2 x"), ("Wf_ratio", "lower")):
        ratio = (ast[kpi] / bm[kpi]).dropna()
        want = ratio < 1 if kpi == "Wf_ratio" else ratio > 1
        rows.append((f"AST vs BM: {kpi} (Figs. 4.12, 4.13, B.1)", thesis,
                     f"AST/BM median x{ratio.median():.2f} (range {ratio.min():.2f}-{ratio.max():.2f})",
                     _verdict(_share(want.to_numpy()) >= 0.9)))
    n_stop = int((df["status"] != "ok").sum())
    causes = df.loc[df["status"] != "ok", "message"].str.extract(r"s: ([^(;]+)")[0].value_counts()
    rows.append(("runs completed without a stop", "all (no stop reported)",
                 f"{len(df) - n_stop}/{len(df)}; stops: "
                 + "; ".join(f"{v} x {k.strip()}" for k, v in causes.items()),
                 _verdict(n_stop == 0)))
    return rows


def _pairs(df, keys, kpi, ref="BM"):
    """AST / BM of kpi at the same keys, over pairs where both runs are valid."""
    b = df[df["model"] == ref].set_index(keys)
    a = df[df["model"] == "AST"].set_index(keys)
    both = (a["valid"] & b["valid"]).reindex(a.index).fillna(False).astype(bool)
    return (a[kpi] / b[kpi])[both], len(a), int(both.sum())


_CH5_PAIR_CLAIMS = (("rop", "AST higher everywhere", lambda r: r > 1),
                    ("efficiency", "gain up to +18%", lambda r: r > 1),
                    ("doc", "gain up to +20%", lambda r: r > 1),
                    ("contact_ratio", "AST lower", lambda r: r < 1))


def _pair_rows(d, rock, claims):
    """AST / BM claims over the valid pairs of the operating grid in one rock."""
    rows = []
    for kpi, thesis, want in claims:
        r, n, m = _pairs(d, ["rpm", "H_0"], kpi)
        rows.append((f"{rock} MPa operating grid: AST/BM {kpi} (Figs. 5.10-5.12, 5.14)", thesis,
                     f"{_share(want(r).to_numpy()):.0%} of {m} valid pairs (of {n}); "
                     f"max x{r.max():.2f}, min x{r.min():.2f}" if m else f"no valid pair of {n}",
                     _verdict(_share(want(r).to_numpy()) >= 0.9 if m else None)))
    return rows


def bounce_summary(df) -> str:
    """Runs with bit bounce (and their mean share of steps in bounce) and runs turning
    backwards (not valid, :func:`drillcosim.cosim.records.run_validity`)."""
    bounced = df["bounce_steps"] > 0
    share = df.loc[bounced, "bounce_share"].mean() if "bounce_share" in df else float("nan")
    backward = int((df["backward_steps"] > 0).sum()) if "backward_steps" in df else None
    return (f"{int(bounced.sum())}/{len(df)} runs with bit bounce (mean share of steps in "
            f"bounce {share:.1%}, modelled, valid); "
            + (f"{backward}/{len(df)} turning backwards (not valid)" if backward is not None
               else f"{int((~df['valid'].astype(bool)).sum())}/{len(df)} not valid"))


def _ch5_operating(df):
    rows = _pair_rows(_sel(df, rock=120 * MPa), 120,
                      _CH5_PAIR_CLAIMS + (("toi_ratio", "AST lower (hard rock)", lambda r: r < 1),))
    soft = _sel(df, rock=60 * MPa)
    rows.append(("60 MPa (soft rock): bit bounce and backward rotation", "not reported",
                 bounce_summary(soft), "n/a"))
    rows += _pair_rows(soft, 60, _CH5_PAIR_CLAIMS)
    for rock, d in ((120, _sel(df, rock=120 * MPa)), (60, soft)):
        trend = [_monotone(_sel(d, model=m, rpm=w), "H_0", "efficiency", -1)
                 for m in ("BM", "AST") for w in (30.0, 60.0, 120.0)]
        trend = np.array([x for x in trend if np.isfinite(x)])
        rows.append((f"{rock} MPa: efficiency rises as H_0 falls (Fig. 5.10)", "both models",
                     f"{_share(trend):.0%} mean share of falling steps along H_0 over "
                     f"{len(trend)} model x rpm series (valid runs)",
                     _verdict(_share(trend) >= 0.9 if len(trend) else None)))
    r, n, m = _pairs(soft, ["rpm", "H_0"], "toi_ratio")
    rows.append(("60 MPa, 30 rpm: BM has the lower TOI ratio (Fig. 5.15)", "BM lower at 30 rpm",
                 f"valid pairs {m}/{n}; AST/BM at 30 rpm: "
                 + ", ".join(f"{x:.2f}" for x in r[r.index.get_level_values(0) == 30.0]),
                 _verdict(bool((r[r.index.get_level_values(0) == 30.0] > 1).any()) if m else None)))
    return rows


def _ch5_tuning(df):
    rows = []
    best = optimal_designs(df, valid_only=True)
    every = optimal_designs(df, valid_only=False)
    rows.append(("tuning runs: bit bounce and backward rotation", "not reported",
                 bounce_summary(df), "n/a"))
    d = every[(np.isclose(every.L, 1000.0)) & np.isclose(every.rock, 60 * MPa)]
    if len(d):
        cell = {"bha.K_b": d.K_b.iloc[0], "bha.beta_deg": d.beta_deg.iloc[0]}
        cell_valid = bool(_sel(df, L=1000.0, rock=60 * MPa, **cell)["valid"].iloc[0])
        rows.append(("Fig. 5.17 (L = 1000 m, 60 MPa): optimal design over all runs",
                     "K_b = 1979.2 kN/m, beta = 30 deg",
                     f"K_b = {d.K_b.iloc[0] / kN:g} kN/m, beta = {d.beta_deg.iloc[0]:g} deg "
                     f"(eta {d.efficiency.iloc[0]:.3f}; that run valid: {cell_valid})",
                     _verdict(np.isclose(d.K_b.iloc[0], 1979.2 * kN) and d.beta_deg.iloc[0] == 30.0)))
    if len(best):
        text = "; ".join(f"{L:g} m/{r / MPa:g} MPa: {k / kN:g} kN/m, {b:g} deg ({nv}/{n} valid)"
                         for L, r, k, b, nv, n in zip(best.L, best.rock, best.K_b, best.beta_deg,
                                                       best.n_valid, best.n))
        share = _share((np.isclose(best.K_b, 1979.2 * kN) & (best.beta_deg == 30.0)).to_numpy())
        rows.append(("Fig. 5.18: optimal designs over L x rock (valid runs only)",
                     "K_b = 1979.2 kN/m and beta = 30 deg overall (15 deg at some)", text,
                     _verdict(share >= 0.5)))
        low_beta = _share((best.beta_deg <= 30.0).to_numpy())
        rows.append(("optimal lead angle below the standard 45 deg", "30 deg (sometimes 15)",
                     f"beta_opt <= 30 deg in {low_beta:.0%} of the cases", _verdict(low_beta >= 0.5)))
    return rows


def _ch5_robustness(df):
    rows = []
    keys = ["rpm", "H_0", "L", "rock"]
    s = df[df["tag.design"] == "standard"].set_index(keys)
    t = df[df["tag.design"] == "tuned"].set_index(keys)
    b = df[df["tag.design"] == "BM"].set_index(keys)
    valid = (s["valid"] & t["valid"] & b["valid"]).astype(bool)
    rows.append(("cases where BM, standard and tuned runs are all valid", "all cases shown",
                 f"{int(valid.sum())}/{len(valid)} (bit bounce or backward rotation elsewhere)", "n/a"))
    for kpi, thesis, sign in (("efficiency", "tuned >= standard > BM (Figs. 5.19-5.20)", 1),
                              ("doc", "tuned >= standard > BM (Figs. 5.21-5.22)", 1),
                              ("contact_ratio", "tuned <= standard < BM (Figs. 5.23-5.24)", -1),
                              ("toi_ratio", "tuned <= standard < BM (Figs. 5.25-5.26)", -1)):
        v = valid[valid]
        if not len(v):
            rows.append((kpi, thesis, "no valid case", "n/a"))
            continue
        st, tu, bm = s.loc[v.index, kpi], t.loc[v.index, kpi], b.loc[v.index, kpi]
        tuned_better = _share((sign * (tu - st) >= 0).to_numpy())
        ast_better = _share((sign * (st - bm) > 0).to_numpy())
        rows.append((f"{kpi}: tuned vs standard vs BM", thesis,
                     f"tuned at least as good as standard in {tuned_better:.0%}, standard better "
                     f"than BM in {ast_better:.0%} of {len(v)} valid cases",
                     _verdict(tuned_better >= 0.75 and ast_better >= 0.75)))
    return rows


def _rig_control(df):
    """Does the AST with a soft top drive (SoftTorque, Z-Torque) beat either alone: the AST
    on a stiff rig, and BM with the same top drive?  Compared at equal rock and operating
    point, over the points where the three runs are valid."""
    keys = ["rock", "H_0", "rpm"]
    case = lambda model, td: df[(df["model"] == model) & (df["topdrive"] == td)].set_index(keys)
    rows = []
    tool = case("AST", "stiff")
    for soft in ("softtorque", "ztorque"):
        both, rig = case("AST", soft), case("BM", soft)
        valid = (both["valid"] & tool["valid"].reindex(both.index)
                 & rig["valid"].reindex(both.index)).fillna(False).astype(bool)
        idx = valid[valid].index
        for kpi, sign in (("t0_fluctuation", -1), ("omega_b_peak", -1),
                          ("torsional_stick", -1), ("rop", 1), ("efficiency", 1)):
            b, t, r = both.loc[idx, kpi], tool.loc[idx, kpi], rig.loc[idx, kpi]
            share = _share(((sign * (b - t) > 0) & (sign * (b - r) > 0)).to_numpy())
            rows.append((f"AST + {soft} beats AST + stiff and BM + {soft}: {kpi} "
                         f"({'lower' if sign < 0 else 'higher'})", "beyond the thesis",
                         f"means {b.mean():.3g} against {t.mean():.3g} and {r.mean():.3g}; "
                         f"better than both at {share:.0%} of {len(idx)} valid points"
                         if len(idx) else "no valid point",
                         _verdict(share >= 0.75 if len(idx) else None)))
    return rows


STALL_ROP = 1e-4
"""Chosen: a run whose window ROP is below 0.1 mm/s has stalled (the drilling runs of the
deviated_layered study have 3-16 mm/s, the stalled ones below 0.01 mm/s)."""


def _deviated_layered(df):
    """Beyond the thesis: what the inclination and the AST change, per layer type, over the
    valid runs that drill (ROP above STALL_ROP)."""
    rows = []
    stalled = (df["status"] == "ok") & (df["rop"] < STALL_ROP)
    rows.append(("completed runs stalled in the first hard bed (window ROP < 0.1 mm/s)",
                 "beyond the thesis", f"{int(stalled.sum())}/{len(df)}: H_0 = "
                 + ", ".join(f"{h / kN:g}" for h in sorted(set(df.loc[stalled, "H_0"])))
                 + " kN", "n/a"))
    d = df[~stalled]
    for kpi, sign, text in (("hook_load", -1, "the hook-load falls"),
                            ("t0_mean", 1, "the mean surface torque rises")):
        shares = [_monotone(g, "inclination_deg", kpi, sign)
                  for _, g in d.groupby(["model", "H_0", "rpm"])]
        s = float(np.nanmean(shares))
        rows.append((f"{text} with the inclination (0, 30, 60, 90 deg)", "beyond the thesis",
                     f"{s:.0%} of the steps", _verdict(s >= 0.9)))
    for layer in ("soft", "hard"):
        for kpi in ("rop", "efficiency"):
            r, n, m = _pairs(d, ["inclination_deg", "H_0", "rpm"], f"{kpi}_{layer}")
            r = r.dropna()
            rows.append((f"AST/BM {kpi} in the {layer} beds", "beyond the thesis",
                         f"higher in {_share((r > 1).to_numpy()):.0%} of {len(r)} valid pairs; "
                         f"median x{r.median():.2f} (x{r.min():.2f}-x{r.max():.2f})"
                         if len(r) else "no valid pair", _verdict(None)))
    slower = (d["rop_hard"] < d["rop_soft"])[d["valid"] & d["rop_hard"].notna()]
    rows.append(("the hard beds drill slower than the soft ones", "beyond the thesis",
                 f"in {_share(slower.to_numpy()):.0%} of {len(slower)} valid runs", "n/a"))
    return rows


LAYER_TABLE = (("rop", "ROP soft / hard [mm/s]", 1e3, ".2f"),
               ("efficiency", "efficiency soft / hard", 1.0, ".3f"),
               ("t0_mean", "mean T_0 soft / hard [kN m]", 1e-3, ".1f"))


def layer_table_lines(df) -> list[str]:
    """A Markdown table of the per-layer KPIs (drillcosim.analysis.layer_kpis) of every
    run, by operating point, inclination and model; hook-load and validity beside them."""
    head = ["H_0 [kN]", "rpm", "inclination [deg]", "model"] + [h for _, h, _, _ in LAYER_TABLE]
    lines = ["| " + " | ".join(head + ["hook-load [kN]", "valid"]) + " |",
             "|" + "---|" * (len(head) + 2)]
    for _, r in df.sort_values(["H_0", "rpm", "inclination_deg", "model"]).iterrows():
        cells = [f"{r['H_0'] / kN:g}", f"{r['rpm']:g}", f"{r['inclination_deg']:g}", r["model"]]
        cells += [f"{r[kpi + '_soft'] * f:{fmt}} / {r[kpi + '_hard'] * f:{fmt}}"
                  for kpi, _, f, fmt in LAYER_TABLE]
        cells += [f"{r['hook_load'] / kN:.1f}", "yes" if r["valid"] else "no"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


CLAIMS = {"ch2_operating": _ch2_operating, "ch2_tool_design": _ch2_tool_design,
          "ch4_layers": _ch4_layers, "ch5_operating": _ch5_operating,
          "ch5_tuning": _ch5_tuning, "ch5_robustness": _ch5_robustness,
          "rig_control": _rig_control, "rig_stick_slip": _rig_control,
          "deviated_layered": _deviated_layered}


def study_section(store_path, report_dir: Path) -> str:
    """The Markdown section of one study: counts, comparison table, figures."""
    store = Store(store_path)
    spec = store.spec()
    df = store.results(spec)
    figs = plot_store(store_path)
    lines = [f"## {spec.name} ({FIGURES.get(spec.name, 'user study')})", "", spec.description, ""]
    if df.empty:
        return "\n".join(lines + ["No runs stored.", ""])
    df["valid"] = df["valid"].astype(bool)
    n_pts = len(spec.points())
    lines.append(f"{len(df)}/{n_pts} grid points stored, {int(df['valid'].sum())} valid "
                 f"(solver: {spec.solver}; run settings {dict(spec.run) or 'defaults'}).")
    lines.append("")
    if spec.name in CLAIMS and len(df) == n_pts:
        lines += ["| statement | thesis | ours | verdict |", "|---|---|---|---|"]
        for st, th, ours, v in CLAIMS[spec.name](df):
            lines.append(f"| {st} | {th} | {ours} | **{v}** |")
        lines.append("")
    elif spec.name in CLAIMS:
        lines += ["The study is incomplete: the comparison needs every grid point.", ""]
    if "rop_soft" in df and "inclination_deg" in df:
        lines += ["Per layer type (complete beds in the window; NaN: none):", ""]
        lines += layer_table_lines(df) + [""]
    for f in figs:
        lines.append(f"![{f.stem}]({os.path.relpath(f, report_dir)})")
    lines.append("")
    return "\n".join(lines)


def write_report(store_paths, out_file) -> Path:
    """Write the Markdown report of the studies in ``store_paths`` to ``out_file``."""
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    parts = ["# Studies against the thesis", "",
             "Each table puts a statement of the thesis beside the same quantity computed from "
             "this study's stored runs. Runs that are not valid (the bit turned backwards, "
             "outside the cutting law; runs that stopped or failed) are left out of the "
             "checks and drawn hollow in the figures. Runs with bit bounce (the blades "
             "lost contact and landed again, modelled by the interface law) are valid; "
             "each study says how many bounced and their share of steps in bounce.", ""]
    parts += [study_section(p, out_file.parent.resolve()) for p in store_paths]
    out_file.write_text("\n".join(parts))
    return out_file
