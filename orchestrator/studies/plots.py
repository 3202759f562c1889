"""Figures of a study store, in the layout of the thesis's figures (PNG).

:func:`plot_store` draws the figures of the built-in study the store holds (the thesis's
figure numbers in the file names) or, for any other study, each KPI against the first
grid axis.  Runs that are not ``valid`` (stopped, failed, or turning backwards:
:func:`drillcosim.cosim.records.run_validity`) are drawn as hollow markers and listed in
the legend as such, never dropped silently; runs with bit bounce are valid (a modelled
regime) and the chapter-5 figures give their share of steps in bounce.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from drillcosim.studies.store import Store  # noqa: E402

kN, MPa = 1e3, 1e6
LABELS = {"rop": "ROP [mm/s]", "efficiency": r"efficiency $\eta$ [-]", "doc": "d [mm]",
          "contact_ratio": "contact-force ratio [-]", "toi_ratio": "TOI amplitude/mean [-]",
          "Tf_ratio": r"$\langle T_f\rangle/\langle T_b\rangle$ [-]", "P_f": r"$P_f$ [kW]",
          "Wc_ratio": r"$\langle W_c\rangle/\langle W_b\rangle$ [-]",
          "Wf_ratio": r"$\langle W_f\rangle/\langle W_b\rangle$ [-]", "E": "E [MPa]",
          "S": "S [MPa]"}
SCALE = {"rop": 1e3, "doc": 1e3, "P_f": 1e-3, "E": 1e-6, "S": 1e-6}


def _y(df: pd.DataFrame, kpi: str, scale: float | None = None) -> np.ndarray:
    return df[kpi].to_numpy(dtype=float) * (SCALE.get(kpi, 1.0) if scale is None else scale)


def _line(ax, df, x, kpi, label, color, ls="-", marker="o", xscale=1.0, yscale=None):
    """A KPI curve; invalid runs hollow (and the line broken there).  A text axis (the top
    drive's controller) is drawn as categories.  ``yscale``: the KPI's factor (default
    SCALE's)."""
    df = df.sort_values(x)
    col = df[x]
    xs = col.to_numpy(float) * xscale if pd.api.types.is_numeric_dtype(col) else col.to_numpy(str)
    ys, ok = _y(df, kpi, yscale), df["valid"].to_numpy(bool)
    ax.plot(xs, np.where(ok, ys, np.nan), ls=ls, color=color, marker=marker, ms=4, label=label)
    if (~ok).any():
        ax.plot(xs[~ok], ys[~ok], ls="none", marker=marker, ms=6, mfc="none", color=color,
                label=f"{label}: not valid")


def _save(fig, out: Path, stem: str, title: str) -> Path:
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = out / f"{stem}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _sel(df, **kw):
    m = np.ones(len(df), bool)
    for k, v in kw.items():
        col = df[k]
        m &= np.isclose(col.astype(float), v) if isinstance(v, float) else (col == v).to_numpy()
    return df[m]


def _ch2_operating(df, out):
    paths = []
    cases = (("BM", 0.0, "BM", "k"), ("AST", 0.0, r"AST $\Delta=0$", "tab:blue"),
             ("AST", 1.0, r"AST $\Delta=1$", "tab:red"))
    for fig_no, theta in (("2_8", 0.0), ("2_9", 45.0), ("2_10", 90.0)):
        fig, ax = plt.subplots(2, 2, figsize=(9, 6.5))
        for model, delta, label, c in cases:
            d = _sel(df, Theta_deg=theta, model=model, Delta=delta)
            for row, kpi in enumerate(("rop", "efficiency")):
                _line(ax[row, 0], _sel(d, rpm=80.0), "W_0", kpi, label, c, xscale=1e-3)
                _line(ax[row, 1], _sel(d, W_0=171 * kN), "rpm", kpi, label, c)
                ax[row, 0].set_ylabel(LABELS[kpi])
        for a in ax.flat:
            a.grid(alpha=0.3)
        ax[1, 0].set_xlabel(r"$W_0$ [kN] ($\Omega_0$ = 80 rpm)")
        ax[1, 1].set_xlabel(r"$\Omega_0$ [rpm] ($W_0$ = 171 kN)")
        ax[0, 0].legend(fontsize=7)
        paths.append(_save(fig, out, f"fig{fig_no}_performance_theta{int(theta)}",
                           f"Fig. {fig_no.replace('_', '.')}: BM and AST, Theta = {theta:g} deg"))
    return paths


def _surface(ax, d, x, y, kpi, xlabel, ylabel, ylog=False, yscale=1.0):
    """Filled map of a KPI over two axes, best valid point as a red dot, invalid hatched."""
    piv = d.pivot_table(index=y, columns=x, values=kpi)
    ok = d.pivot_table(index=y, columns=x, values="valid", aggfunc="min").astype(bool)
    X, Y = np.meshgrid(piv.columns.to_numpy(float), piv.index.to_numpy(float) * yscale)
    cs = ax.contourf(X, Y, piv.to_numpy(), levels=14, cmap="viridis")
    plt.colorbar(cs, ax=ax, label=LABELS.get(kpi, kpi))
    bad = ~ok.to_numpy()
    if bad.any():
        ax.plot(X[bad], Y[bad], "wx", ms=5, label="not valid")
    vals = np.where(ok.to_numpy(), piv.to_numpy(), -np.inf)
    if np.isfinite(vals).any():
        i, j = np.unravel_index(np.argmax(vals), vals.shape)
        ax.plot(X[i, j], Y[i, j], "o", color="red", ms=8,
                label=f"max {piv.to_numpy()[i, j]:.3f}")
    if ylog:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7, loc="lower right")


def _ch2_tool_design(df, out):
    paths = []
    for fig_no, rpm in (("2_12", 50.0), ("2_13", 120.0)):
        fig, ax = plt.subplots(1, 3, figsize=(14, 4))
        for a, theta in zip(ax, (0.0, 45.0, 90.0)):
            _surface(a, _sel(df, rpm=rpm, Theta_deg=theta), "bha.beta_deg", "bha.K_b",
                     "efficiency", r"lead angle $\beta$ [deg]", r"$K_b$ [kN/m]", ylog=True,
                     yscale=1e-3)
            a.set_title(f"Theta = {theta:g} deg", fontsize=9)
        paths.append(_save(fig, out, f"fig{fig_no}_tool_design_{int(rpm)}rpm",
                           f"Fig. {fig_no.replace('_', '.')}: AST efficiency, {rpm:g} rpm, "
                           f"W_0 = 201 kN"))
    return paths


def _ch4_layers(df, out):
    paths = []
    hooks = ((440 * kN, "tab:blue"), (420 * kN, "tab:red"))
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    d = _sel(df, model="BM", H_0=440 * kN)
    for a, kpi in zip(ax, ("rop", "efficiency")):
        _line(a, d, "H_over_b", kpi, "layered", "tab:blue")
        _line(a, d, "H_over_b", f"{kpi}_soft", "in the soft layers", "k", ls=":")
        _line(a, d, "H_over_b", f"{kpi}_hard", "in the hard layers", "tab:red", ls=":")
        a.set_ylabel(LABELS[kpi])
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    ax[1].set_xlabel("H/b")
    paths.append(_save(fig, out, "fig4_9_bm_layers", "Fig. 4.9: BM, H_0 = 440 kN, 80 rpm"))
    for stem, kpis, title in (("fig4_12_rop", ("rop",), "Fig. 4.12: averaged ROP"),
                              ("fig4_14_friction_torque", ("Tf_ratio",), "Fig. 4.14"),
                              ("fig4_15_friction_power", ("P_f",), "Fig. 4.15"),
                              ("figB_1_force_ratios", ("Wc_ratio", "Wf_ratio"), "Fig. B.1")):
        fig, ax = plt.subplots(len(kpis), 1, figsize=(7, 3.2 * len(kpis)), squeeze=False)
        for a, kpi in zip(ax[:, 0], kpis):
            for H_0, c in hooks:
                for model, ls in (("BM", "-"), ("AST", "--")):
                    _line(a, _sel(df, model=model, H_0=H_0), "H_over_b", kpi,
                          f"{model}, {H_0 / kN:g} kN", c, ls=ls)
            a.set_ylabel(LABELS[kpi])
            a.set_xlabel("H/b")
            a.grid(alpha=0.3)
        ax[0, 0].legend(fontsize=7)
        paths.append(_save(fig, out, stem, f"{title}, 80 rpm (BM solid, AST dashed)"))
    fig, ax = plt.subplots(2, 1, figsize=(7, 7))
    for H_0, c in hooks:
        for model, ls, m in (("BM", "-", "o"), ("AST", "--", "s")):
            d = _sel(df, model=model, H_0=H_0)
            _line(ax[0], d, "H_over_b", "efficiency", f"{model}, {H_0 / kN:g} kN", c, ls=ls)
            ok = d["valid"].to_numpy(bool)
            ax[1].scatter(_y(d, "S")[ok], _y(d, "E")[ok], marker=m, color=c,
                          label=f"{model}, {H_0 / kN:g} kN")
            ax[1].scatter(_y(d, "S")[~ok], _y(d, "E")[~ok], marker=m, facecolors="none",
                          edgecolors=c)
    ax[0].set_xlabel("H/b")
    ax[0].set_ylabel(LABELS["efficiency"])
    ax[1].set_xlabel(LABELS["S"])
    ax[1].set_ylabel(LABELS["E"])
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    paths.append(_save(fig, out, "fig4_13_efficiency_es", "Fig. 4.13: efficiency and E-S diagram"))
    return paths


def _by_rpm(df, kpi_fn, ylabel, out, stem, title, rock):
    fig, ax = plt.subplots(1, 3, figsize=(12, 3.4), sharey=True)
    for a, rpm in zip(ax, (30.0, 60.0, 120.0)):
        for model, c in (("BM", "tab:red"), ("AST", "tab:blue")):
            d = _sel(df, rock=rock, rpm=rpm, model=model).sort_values("H_0")
            y, ok = kpi_fn(d), d["valid"].to_numpy(bool)
            x = d["H_0"].to_numpy(float) / kN
            a.plot(x[ok], y[ok], "o", color=c, label=model)
            a.plot(x[~ok], y[~ok], "o", mfc="none", color=c, label=f"{model}: backward (invalid)")
            b = (d["bounce_steps"] > 0).to_numpy(bool)
            a.plot(x[b], y[b], "+", color="k", ms=9,
                   label=f"{model}: bit bounce (" + ", ".join(
                       f"{v:.0%}" for v in d["bounce_share"].to_numpy(float)[b]) + " of steps)"
                   if b.any() else None)
        a.set_title(f"{rpm:g} rpm", fontsize=9)
        a.set_xlabel("$H_0$ [kN]")
        a.grid(alpha=0.3)
    ax[0].set_ylabel(ylabel)
    ax[0].legend(fontsize=7)
    return _save(fig, out, stem, title)


def _with_gains(df, kpis, keys, ref=("model", "BM")):
    base = df[df[ref[0]] == ref[1]].set_index(keys)
    out = df.copy()
    for k in kpis:
        out[f"{k}_gain"] = [row[k] / base.loc[tuple(row[keys]), k] for _, row in df.iterrows()]
        out[f"{k}_gain_valid"] = [bool(row["valid"] and base.loc[tuple(row[keys]), "valid"])
                                  for _, row in df.iterrows()]
    return out


def _ch5_operating(df, out):
    paths = []
    hard, soft = 120 * MPa, 60 * MPa
    for kpi, stem in (("rop", "fig5_10a_rop"), ("efficiency", "fig5_10b_efficiency"),
                      ("contact_ratio", "fig5_12_contact_ratio")):
        paths.append(_by_rpm(df, lambda d, k=kpi: _y(d, k), LABELS[kpi], out, stem,
                             f"Fig. {stem[3:7].replace('_', '.')}: {kpi}, eps = sigma = 120 MPa",
                             hard))
    g = _with_gains(df, ("efficiency", "doc"), ["rock", "rpm", "H_0"])
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for a, kpi in zip(ax, ("efficiency", "doc")):
        for rpm, c in ((30.0, "tab:green"), (60.0, "tab:blue"), (120.0, "tab:purple")):
            d = _sel(g, rock=hard, rpm=rpm, model="AST").sort_values("H_0")
            ok = d[f"{kpi}_gain_valid"].to_numpy(bool)
            x, y = d["H_0"].to_numpy(float) / kN, d[f"{kpi}_gain"].to_numpy(float)
            a.plot(x, np.where(ok, y, np.nan), "o-", color=c, label=f"{rpm:g} rpm")
            a.plot(x[~ok], y[~ok], "o", mfc="none", color=c)
        a.axhline(1.0, color="k", lw=0.8)
        a.set_ylabel(f"{kpi} AST / BM")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    ax[1].set_xlabel("$H_0$ [kN]")
    paths.append(_save(fig, out, "fig5_11_gains", "Fig. 5.11: AST/BM gains, 120 MPa "
                                                  "(hollow: backward rotation in either run)"))
    for rock, stem in ((hard, "fig5_14a_toi_hard"), (soft, "fig5_14b_toi_soft")):
        paths.append(_by_rpm(df, lambda d: _y(d, "toi_ratio"), LABELS["toi_ratio"], out, stem,
                             f"Fig. 5.14: TOI amplitude-to-mean, eps = sigma = {rock / MPa:g} MPa",
                             rock))
    return paths


def optimal_designs(df: pd.DataFrame, valid_only: bool = True) -> pd.DataFrame:
    """Best efficiency per (L, rock) over the tuning grid, with its K_b and beta."""
    d = df[df["valid"]] if valid_only else df
    rows = []
    for (L, rock), grp in d.groupby(["L", "rock"]):
        best = grp.loc[grp["efficiency"].idxmax()]
        rows.append(dict(L=L, rock=rock, efficiency=best["efficiency"], K_b=best["bha.K_b"],
                         beta_deg=best["bha.beta_deg"], n_valid=int(grp["valid"].sum()),
                         n=len(grp)))
    return pd.DataFrame(rows)


def _ch5_tuning(df, out):
    fig, ax = plt.subplots(figsize=(6, 4.5))
    _surface(ax, _sel(df, L=1000.0, rock=60 * MPa), "bha.beta_deg", "bha.K_b", "efficiency",
             r"$\beta$ [deg]", r"$K_b$ [kN/m]", yscale=1e-3)
    paths = [_save(fig, out, "fig5_17_tuning_L1000_60MPa",
                   "Fig. 5.17: AST efficiency, L = 1000 m, 60 MPa (x: backward rotation)")]
    fig, ax = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    for valid_only, m, label in ((True, "o", "best valid run"), (False, "x", "best of all runs")):
        best = optimal_designs(df, valid_only)
        if best.empty:
            continue
        names = [f"{L:g} m\n{r / MPa:g} MPa" for L, r in zip(best["L"], best["rock"])]
        for a, col, scale in zip(ax, ("efficiency", "K_b", "beta_deg"), (1.0, 1e-3, 1.0)):
            a.plot(names, best[col].to_numpy(float) * scale, m, ms=7, label=label)
    for a, lab in zip(ax, (r"optimal $\eta$", r"$K_b^{opt}$ [kN/m]", r"$\beta^{opt}$ [deg]")):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    paths.append(_save(fig, out, "fig5_18_optimal_designs", "Fig. 5.18: optimal AST designs"))
    return paths


def _ch5_robustness(df, out):
    paths = []
    keys = ["rpm", "H_0", "L", "rock"]
    g = _with_gains(df, ("efficiency", "doc"), keys, ref=("tag.design", "BM"))
    cases = sorted({(L, r) for L, r in zip(df["L"], df["rock"])})
    names = [f"{L:g}/{r / MPa:g}" for L, r in cases]
    specs = (("5_19", 60.0, "efficiency_gain", "efficiency / BM"),
             ("5_20", 120.0, "efficiency_gain", "efficiency / BM"),
             ("5_21", 60.0, "doc_gain", "DOC / BM"), ("5_22", 120.0, "doc_gain", "DOC / BM"),
             ("5_23", 60.0, "contact_ratio", "contact-force ratio"),
             ("5_24", 120.0, "contact_ratio", "contact-force ratio"),
             ("5_25", 60.0, "toi_ratio", "TOI amplitude/mean"),
             ("5_26", 120.0, "toi_ratio", "TOI amplitude/mean"))
    for fig_no, rpm, col, ylabel in specs:
        designs = ("standard", "tuned") if col.endswith("gain") else ("BM", "standard", "tuned")
        fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
        for a, H_0 in zip(ax, (56.6 * kN, 16.9 * kN)):
            for design, c in zip(designs, ("tab:red", "tab:blue", "tab:green")[-len(designs):]):
                d = _sel(g, rpm=rpm, H_0=H_0, **{"tag.design": design})
                d = d.set_index(["L", "rock"]).loc[cases]
                y = d[col].to_numpy(float)
                ok = d[f"{col}_valid" if col.endswith("gain") else "valid"].to_numpy(bool)
                a.plot(names, np.where(ok, y, np.nan), "o", color=c, label=design)
                a.plot(np.array(names)[~ok], y[~ok], "o", mfc="none", color=c)
            a.set_title(f"H_0 = {H_0 / kN:g} kN, {rpm:g} rpm", fontsize=9)
            a.set_ylabel(ylabel)
            a.grid(alpha=0.3)
        ax[0].legend(fontsize=7)
        ax[1].set_xlabel("L [m] / eps = sigma [MPa]  (hollow: backward rotation)")
        paths.append(_save(fig, out, f"fig{fig_no}_{col}_{int(rpm)}rpm",
                           f"Fig. {fig_no.replace('_', '.')}: standard vs tuned AST"))
    return paths


RIG_KPIS = ("torsional_stick", "omega_b_peak", "t0_fluctuation", "rop", "efficiency")
RIG_LABELS = {"torsional_stick": "share of time stuck [-]",
              "omega_b_peak": r"max $\Omega_b/\Omega_0$ [-]",
              "t0_fluctuation": r"$T_0$ peak-to-peak/mean [-]"}


def _rig_control(df, out):
    """Rig speed control against the tool: each KPI per controller, BM and AST, in hard and
    soft rock, as the mean over the operating map of the valid runs (the share of valid
    runs in the legend)."""
    controllers = [c for c in ("prescribed", "stiff", "softtorque", "ztorque")
                   if c in set(df["topdrive"])]
    paths = []
    for rock, g in df.groupby("rock"):
        fig, ax = plt.subplots(1, len(RIG_KPIS), figsize=(3.2 * len(RIG_KPIS), 3.4))
        for a, kpi in zip(ax, RIG_KPIS):
            for model, c in (("BM", "tab:red"), ("AST", "tab:blue")):
                d = g[(g["model"] == model) & g["valid"]].groupby("topdrive")[kpi].mean()
                share = g[g["model"] == model]["valid"].mean()
                a.plot(controllers, d.reindex(controllers).to_numpy(float) * SCALE.get(kpi, 1.0),
                       "o-", color=c, label=f"{model} ({share:.0%} valid)")
            a.set_ylabel(RIG_LABELS.get(kpi, LABELS.get(kpi, kpi)), fontsize=8)
            a.tick_params(axis="x", labelsize=7, rotation=30)
            a.grid(alpha=0.3)
        ax[0].legend(fontsize=7)
        paths.append(_save(fig, out, f"rig_control_{int(rock / MPa)}MPa",
                           f"Rig control, eps = sigma = {rock / MPa:g} MPa: mean over H_0 x Omega_0"))
    return paths


DEVIATED_PANELS = (("rop", "ROP [mm/s]", 1e3), ("efficiency", r"efficiency $\eta$ [-]", 1.0),
                   ("t0_mean", r"mean $T_0$ [kN m]", 1e-3))


def _deviated_layered(df, out):
    """Per operating point (H_0, Omega_0): ROP, efficiency and mean surface torque in the
    soft and the hard beds (solid / dashed; drillcosim.analysis.layer_kpis) and the
    hook-load against the inclination, BM and AST (not valid: hollow)."""
    paths = []
    for (H_0, rpm), g in df.groupby(["H_0", "rpm"]):
        fig, ax = plt.subplots(1, len(DEVIATED_PANELS) + 1, figsize=(13, 3.4))
        for model, c in (("BM", "tab:red"), ("AST", "tab:blue")):
            d = g[g["model"] == model]
            for a, (kpi, label, scale) in zip(ax, DEVIATED_PANELS):
                for layer, ls in (("soft", "-"), ("hard", "--")):
                    _line(a, d, "inclination_deg", f"{kpi}_{layer}", f"{model}, {layer}", c,
                          ls=ls, yscale=scale)
                a.set_ylabel(label, fontsize=8)
            _line(ax[-1], d, "inclination_deg", "hook_load", model, c, yscale=1e-3)
        ax[-1].set_ylabel("hook-load [kN]", fontsize=8)
        for a in ax:
            a.set_xlabel("inclination at the bit [deg]", fontsize=8)
            a.grid(alpha=0.3)
        ax[0].legend(fontsize=6)
        paths.append(_save(fig, out, f"deviated_layered_{H_0 / kN:g}kN_{rpm:g}rpm",
                           f"Deviated well, interbedded rock: chapter-5 H_0 = {H_0 / kN:g} kN "
                           f"(bit weight W_g - H_0), {rpm:g} rpm; per layer type"))
    return paths


def _generic(df, spec, out):
    paths = []
    axes = list(spec.axes)
    if not axes:
        return paths
    x, others = axes[0], axes[1:]
    for kpi in spec.kpis:
        fig, ax = plt.subplots(figsize=(7, 4))
        groups = df.groupby(others) if others else [((), df)]
        for i, (vals, d) in enumerate(list(groups)[:12]):
            vals = vals if isinstance(vals, tuple) else (vals,)
            label = ", ".join(f"{k}={v}" for k, v in zip(others, vals)) or kpi
            _line(ax, d, x, kpi, label, f"C{i % 10}")
        ax.set_xlabel(x)
        ax.set_ylabel(LABELS.get(kpi, kpi))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
        paths.append(_save(fig, out, f"{spec.name}_{kpi}", f"{spec.name}: {kpi}"))
    return paths


PLOTTERS = {"ch2_operating": _ch2_operating, "ch2_tool_design": _ch2_tool_design,
            "ch4_layers": _ch4_layers, "ch5_operating": _ch5_operating,
            "ch5_tuning": _ch5_tuning, "ch5_robustness": _ch5_robustness,
            "rig_control": _rig_control, "rig_stick_slip": _rig_control,
            "deviated_layered": _deviated_layered}


def plot_store(store_path, out_dir=None) -> list[Path]:
    """Write the study's PNG figures into ``out_dir`` (default STORE/figures)."""
    store = Store(store_path)
    spec = store.spec()
    df = store.results(spec)
    out = Path(out_dir) if out_dir else store.path / "figures"
    out.mkdir(parents=True, exist_ok=True)
    if df.empty:
        return []
    df["valid"] = df["valid"].astype(bool)
    if "bounce_share" not in df:         # a store written before the share was stored
        df["bounce_share"] = np.nan
    plotter = PLOTTERS.get(spec.name)
    return _generic(df, spec, out) if plotter is None else plotter(df, out)
