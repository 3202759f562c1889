"""Chapter-3 figures: 3-D E-S diagram, its projections and the drilling efficiency (Sec. 3.5).

Soft-to-hard transition with the bit and layers of Table 3.1 (soft/hard eps 100/200 MPa,
sigma 100/200 MPa, mu 0.5/1.0, a = 10.8 cm, b = 22.2 cm, so u runs over [0, b/a = 2.056]).
Chapter 3 prints neither n, zeta nor the wear-flat length: they are Table B.2's
(n = 6, zeta = 0.625, l_n = 1.2 mm, combined length l = n l_n = 7.2 mm), see
:func:`drillcosim.presets.chapter3_layers`.

Weights: the text gives no values.  Quasi-stationary drilling needs W above the wear-flat
force a l sigma, largest in the hard layer: a l sigma_hard = 155.5 kN (77.8 kN in the soft
one), so W runs over [170, 500] kN (d > 0 everywhere; d from 2 to 121 mm/rev).

:func:`chapter3_data` returns the data (one DataFrame per figure);
:func:`write_chapter3_figures` writes each as PNG and CSV.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter  # noqa: E402

from drillcosim.analysis.quasistatic import Transition  # noqa: E402
from drillcosim.presets import chapter3_layers  # noqa: E402

# chosen: above a l sigma_hard = 155.5 kN (d > 0), up to where eta approaches 1 in soft rock
W_RANGE = (170e3, 500e3)
W_LEVELS = (170e3, 200e3, 250e3, 300e3, 400e3, 500e3)  # chosen: constant-W curves, Figs 3.11-3.13
U_FRACTIONS = (0.0, 0.1, 0.25, 0.5, 0.75, 1.0)         # chosen: u / (b/a) of the friction lines
N_U = 81   # chosen: engagement grid u = (b/a) s^2, s uniform: dense where q = sqrt(u/a_z) is steep
N_W = 34   # chosen: weight grid of the surface (10 kN steps)
_MPA = 1e-6


def soft_to_hard(profile: str = "parabolic") -> Transition:
    """The Table 3.1 soft-to-hard transition with a parabolic or linear bit (Sec. 3.5)."""
    bit, soft, hard = chapter3_layers()
    return Transition(replace(bit, profile=profile), soft, hard)


def _state_frame(tr: Transition, W, u) -> pd.DataFrame:
    s = tr.state(W, u)
    return pd.DataFrame({k: np.ravel(v) for k, v in s._asdict().items()})


def chapter3_data() -> dict[str, pd.DataFrame]:
    """Data of Figs. 3.9-3.13, keyed by file stem.

    Columns: u, q, W [N], d [m/rev], S, E, E_cp, S_cp [Pa], eta; plus ``profile`` (Fig. 3.13)
    and, for the friction lines (Fig. 3.10), points from the cutting point up to the
    largest S of the surface.
    """
    tr = soft_to_hard("parabolic")
    u_max = tr.profile.u_max
    u = u_max * np.linspace(0.0, 1.0, N_U) ** 2
    W = np.linspace(*W_RANGE, N_W)
    surface = _state_frame(tr, W[:, None], u[None, :])

    S_top = surface["S"].max()
    rows = []
    for frac in U_FRACTIONS:
        u_k = frac * u_max
        E_cp, S_cp = tr.cutting_point(u_k)
        S = np.linspace(float(S_cp), S_top, N_W)
        rows.append(pd.DataFrame({"u": u_k, "S": S, "E": tr.mse(S, u_k),
                                  "E_cp": float(E_cp), "S_cp": float(S_cp)}))
    friction_lines = pd.concat(rows, ignore_index=True)

    levels = np.asarray(W_LEVELS)
    constant_W = _state_frame(tr, levels[:, None], u[None, :])
    efficiency = constant_W[["W", "u", "q", "eta"]]
    profiles = pd.concat([_state_frame(soft_to_hard(p), levels[:, None], u[None, :])
                          .assign(profile=p) for p in ("parabolic", "linear")],
                         ignore_index=True)[["profile", "W", "u", "q", "eta"]]
    return {"fig3_9_es_surface": surface, "fig3_10_friction_lines": friction_lines,
            "fig3_11_constant_weight": constant_W, "fig3_12_efficiency": efficiency,
            "fig3_13_profiles": profiles}


def _plot_surface(df: pd.DataFrame, lines: pd.DataFrame, ax) -> None:
    piv = {c: df.pivot(index="W", columns="u", values=c) for c in ("S", "E")}
    u = piv["S"].columns.to_numpy()
    uu = np.broadcast_to(u, piv["S"].shape)
    ax.plot_surface(piv["S"].to_numpy() * _MPA, uu, piv["E"].to_numpy() * _MPA,
                    cmap="viridis", alpha=0.45, linewidth=0)
    for W_k in df["W"].unique()[::6]:
        g = df[df["W"] == W_k]
        ax.plot(g["S"] * _MPA, g["u"], g["E"] * _MPA, color="k", lw=1)
    for u_k, g in lines.groupby("u"):
        ax.plot(g["S"] * _MPA, g["u"], g["E"] * _MPA, color="gray", ls="--", lw=0.8)
    cut = df[df["W"] == df["W"].iloc[0]]
    ax.plot(cut["S_cp"] * _MPA, cut["u"], cut["E_cp"] * _MPA, color="red", lw=2,
            label="cutting line")
    for u_k, colour in ((u[0], "green"), (u[-1], "blue")):
        g = lines[np.isclose(lines["u"], u_k)]
        ax.plot(g["S"] * _MPA, g["u"], g["E"] * _MPA, color=colour, lw=2, marker="s",
                markevery=[0], label=f"u = {u_k:.3g} (homogeneous)")
    ax.set_xlabel("S [MPa]")
    ax.set_ylabel("u [-]")
    ax.set_zlabel("E [MPa]")
    ax.view_init(elev=25, azim=-125)
    ax.legend(fontsize=7, loc="upper left")


def _plot_friction_lines(lines: pd.DataFrame, ax) -> None:
    for u_k, g in lines.groupby("u"):
        ax.plot(g["S"] * _MPA, g["E"] * _MPA, ls="--", label=f"u = {u_k:.3g}")
        ax.plot(g["S_cp"].iloc[0] * _MPA, g["E_cp"].iloc[0] * _MPA, "rs", ms=4)
    ax.set_xlabel("S [MPa]")
    ax.set_ylabel("E [MPa]")
    ax.legend(fontsize=7)


def _plot_constant_weight(df: pd.DataFrame, ax) -> None:
    for W_k, g in df.groupby("W"):
        ax.plot(g["S"] * _MPA, g["E"] * _MPA, color="gray")
        ax.annotate(f" {W_k / 1e3:.0f} kN", (g["S"].iloc[-1] * _MPA, g["E"].iloc[-1] * _MPA),
                    fontsize=7, va="top")
    g = df[df["W"] == df["W"].iloc[0]]
    ax.plot(g["S_cp"] * _MPA, g["E_cp"] * _MPA, color="red", lw=2, label="cutting line")
    for sel, colour, name in ((g["u"] == g["u"].min(), "green", "soft (u = 0)"),
                              (g["u"] == g["u"].max(), "blue", "hard (u = b/a)")):
        pts = df[df["u"] == g["u"][sel].iloc[0]]
        ax.plot(pts["S"] * _MPA, pts["E"] * _MPA, "s", color=colour, label=name)
    # S and E span a decade and more between 500 kN in soft and 170 kN in hard rock
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis, ticks in ((ax.xaxis, (30, 50, 100, 200, 500)), (ax.yaxis, (100, 200, 500, 1000, 2000))):
        axis.set_major_locator(FixedLocator(ticks))
        axis.set_major_formatter(ScalarFormatter())
        axis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("S [MPa]")
    ax.set_ylabel("E [MPa]")
    ax.legend(fontsize=7)


def _plot_efficiency(df: pd.DataFrame, ax) -> None:
    for W_k, g in df.groupby("W"):
        ax.plot(g["u"], g["eta"], label=f"W = {W_k / 1e3:.0f} kN")
    ax.axhline(1.0, color="red", lw=2, label="cutting line")
    ax.set_xlabel("u [-]")
    ax.set_ylabel(r"$\eta$ [-]")
    ax.set_ylim(0.0, 1.05)
    ax.legend(fontsize=7)


def _plot_profiles(df: pd.DataFrame, ax) -> None:
    for k, (W_k, g) in enumerate(df[df["W"].isin(W_LEVELS[1::2])].groupby("W")):
        colour = f"C{k}"
        for p, ls in (("parabolic", "-"), ("linear", "--")):
            h = g[g["profile"] == p]
            ax.plot(h["u"], h["eta"], ls=ls, color=colour, label=f"{p}, W = {W_k / 1e3:.0f} kN")
    ax.set_xlabel("u [-]")
    ax.set_ylabel(r"$\eta$ [-]")
    ax.set_ylim(0.0, 1.05)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    inset = ax.inset_axes([0.06, 0.06, 0.3, 0.3])
    r = np.linspace(0.0, 1.0, 50)
    for p, ls in (("parabolic", "-"), ("linear", "--")):
        prof = soft_to_hard(p).profile
        inset.plot(r, prof.f(r), ls=ls, color="k")
        inset.plot(-r, prof.f(r), ls=ls, color="k")
    inset.set_xlabel("r", fontsize=7)
    inset.set_ylabel("z = f(r)", fontsize=7)
    inset.tick_params(labelsize=6)


_TITLES = {
    "fig3_9_es_surface": "3-D E-S diagram, soft to hard (Fig. 3.9)",
    "fig3_10_friction_lines": "Friction lines at fixed u (Fig. 3.10)",
    "fig3_11_constant_weight": "E-S paths at constant W (Fig. 3.11)",
    "fig3_12_efficiency": "Drilling efficiency, parabolic bit (Fig. 3.12)",
    "fig3_13_profiles": "Efficiency: parabolic (solid) vs linear (dashed) bit (Fig. 3.13)",
}


def write_chapter3_figures(out: Path) -> list[Path]:
    """Write Figs. 3.9-3.13 as PNG and their data as CSV into ``out``; return the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = chapter3_data()
    paths = []
    for stem, df in data.items():
        if stem == "fig3_9_es_surface":
            fig = plt.figure(figsize=(7, 5.5))
            _plot_surface(df, data["fig3_10_friction_lines"], fig.add_subplot(projection="3d"))
        else:
            fig, ax = plt.subplots(figsize=(8.5 if stem == "fig3_13_profiles" else 6.5, 4.5),
                                   layout="constrained")
            {"fig3_10_friction_lines": _plot_friction_lines,
             "fig3_11_constant_weight": _plot_constant_weight,
             "fig3_12_efficiency": _plot_efficiency,
             "fig3_13_profiles": _plot_profiles}[stem](df, ax)
            ax.grid(alpha=0.3)
        fig.suptitle(_TITLES[stem], fontsize=10)
        png, csv = out / f"{stem}.png", out / f"{stem}.csv"
        fig.savefig(png, dpi=120)
        plt.close(fig)
        df.to_csv(csv, index=False)
        paths += [png, csv]
    return paths
