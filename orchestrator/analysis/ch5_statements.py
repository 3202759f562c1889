"""The checkable statements of chapter 5 (Secs. 5.4-5.6, Figs. 5.7-5.26), scored on study stores.

Each :class:`Statement` carries the thesis's words (a short quote), its figure, the
quantity, the comparison and a scorer.  A scorer takes :class:`Grids` (the results of the
three chapter-5 studies: ``operating`` = ch5_operating, ``tuning`` = ch5_tuning,
``robustness`` = ch5_robustness, or any store with the same axes) and returns a
:class:`Verdict`: ``holds``, ``fails`` or ``not measurable`` (with why), and the measured
numbers.  Each statement is scored on the grid the thesis states it for.

How the words are scored (fixed before any run was scored; the constants below):

- Only runs the store marks valid are used (drillcosim.cosim.records.run_validity: backward
  rotation is outside the cutting law's validity, Eq. 2.6; bit bounce is modelled and
  valid); every verdict names how many points were left out with steps in bounce, with
  steps turning backwards (both counted from the store's fields) and for other causes.
- "at every point" / "consistently" (:func:`every_point`): holds when every point of the
  statement's grid was measured and satisfies the comparison; fails as soon as one
  measured point violates it; otherwise not measurable.
- Trends ("ROP increases as H_0 falls") and "in general" (:func:`trend`, :func:`share`):
  holds when at least ``TREND_SHARE`` of the measured consecutive steps (resp. points) go
  the stated way, and at least ``MIN_COVERAGE`` of them were measured.
- "up to x" (:func:`up_to`): the largest value over the grid lies in
  [``UP_TO_BAND[0]`` x, ``UP_TO_BAND[1]`` x]; a measured maximum above the band fails
  whatever the coverage (missing points can only raise it); otherwise MIN_COVERAGE applies.
- "about x" (:func:`about`): within ``ABOUT_REL`` of x (relative).
- "slightly": the median relative change per grid step is at most ``SLIGHT``.
- "comparable": ratio within [1 / COMPARABLE, COMPARABLE]; "significantly larger":
  ratio at least ``SIGNIFICANT``; "near zero": below ``NEAR_ZERO``.
- Optimum location (:func:`optimum`): the argmax over the valid designs of a case, when at
  least MIN_COVERAGE of the case's designs are valid and the thesis's design is among them.

Figs. 5.10-5.12 name no rock: they are scored at 120 MPa (chosen: the nominal rock of
Sec. 5.4 and of Fig. 5.13; the only operating figure with 60 MPa, Fig. 5.14, says so).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd

kN, MPa = 1e3, 1e6

TREND_SHARE = 0.9
"""Chosen: the thesis's trends are read off dot plots; one step in ten against the trend
is the most a finite averaging window (13-16 limit cycles of 2.5-3 s in 40 s) can flip
where neighbouring grid values give nearly equal averages."""
MIN_COVERAGE = 0.75
"""Chosen: a maximum, trend or optimum read over fewer than three quarters of the
statement's points is not the thesis's figure any more."""
UP_TO_BAND = (2.0 / 3.0, 4.0 / 3.0)
"""Chosen: "up to x" is the largest value of a figure, rounded by the text; a maximum
within a third of x (below or above) reproduces the size of the effect, not its digits."""
ABOUT_REL = 0.2
"""Chosen: "about 25%" is a two-digit number read off Fig. 5.9; +-20% relative (20-30%)."""
SLIGHT = 0.10
"""Chosen: "slightly decreasing" (Sec. 5.4.1.3), set against an ROP that grows by tens of
percent per speed step: at most 10% relative change per step (median over the steps)."""
COMPARABLE = 1.5
"""Chosen: "comparable" peak-to-peak values are within a factor 1.5 of each other."""
SIGNIFICANT = 1.5
"""Chosen: "significantly larger" means by at least a factor 1.5 (the reading of
"comparable" above, turned round)."""
NEAR_ZERO = 0.01
"""Chosen: a "near-zero" loading ratio (5.49) is below 0.01, a fifth of the 0.05 the
thesis calls low for the AST (Sec. 5.5.2.2)."""
LOW_TOI = 0.05
"""Thesis, Sec. 5.5.2.2: the AST's loading ratios are "below 0.05"."""

NOMINAL = dict(H_0=56.6 * kN, rpm=60.0, rock=120 * MPa)   # Sec. 5.4 nominal point (L = 1000 m)
K_STD, K_TUNED, B_STD, B_TUNED = 1522.5 * kN, 1979.2 * kN, 45.0, 30.0   # Sec. 5.5

HOLDS, FAILS, NA = "holds", "fails", "not measurable"


@dataclass(frozen=True)
class Verdict:
    verdict: str          # HOLDS, FAILS or NA
    measured: str         # the numbers, in words
    values: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Statement:
    id: str
    figure: str
    quote: str            # the thesis's words (short)
    quantity: str
    comparison: str
    grid: str             # the study the statement is scored on
    score: Callable[["Grids"], Verdict]


@dataclass
class Grids:
    """The study results a scorer reads: one frame per grid (Store.results) and their series."""

    frames: dict
    series: dict = field(default_factory=dict)   # grid -> callable(key) -> DataFrame or None

    @classmethod
    def from_stores(cls, paths: dict) -> "Grids":
        """``paths``: grid name (operating, tuning, robustness) -> study store folder."""
        from drillcosim.studies.store import Store

        frames, series = {}, {}
        for name, path in paths.items():
            store = Store(path)
            df = store.results()
            if not df.empty:
                df["valid"] = df["valid"].astype(bool)
            frames[name], series[name] = df, store.series
        return cls(frames, series)

    def frame(self, name: str) -> pd.DataFrame | None:
        df = self.frames.get(name)
        return None if df is None or df.empty else df


def excluded(df: pd.DataFrame) -> dict:
    """Points left out: not valid with steps in bit bounce, with steps turning backwards
    (either may hold, both are counted; the store's bounce_steps and backward_steps), or
    for another cause (stopped, failed)."""
    bad = df[~df["valid"].astype(bool)]
    bounce = bad["bounce_steps"].fillna(0).to_numpy() > 0
    back = bad["backward_steps"].fillna(0).to_numpy() > 0
    return dict(bounce=int(bounce.sum()), backward=int(back.sum()),
                other=int((~bounce & ~back).sum()))


def _label(point) -> str:
    """A grid point (index value or tuple) as text, numbers with %g."""
    items = point if isinstance(point, tuple) else (point,)
    return "(" + ", ".join(f"{x:g}" if isinstance(x, (int, float)) else str(x) for x in items) + ")"


def _left_out(df) -> str:
    e = excluded(df)
    return f"left out: {e['bounce']} bounce, {e['backward']} backward, {e['other']} other"


def select(df: pd.DataFrame, **kw) -> pd.DataFrame:
    """Rows of ``df`` with the given column values (floats compared with isclose)."""
    m = np.ones(len(df), bool)
    for k, v in kw.items():
        col = df[k]
        m &= (np.isclose(col.astype(float), v) if isinstance(v, float)
              else (col == v).to_numpy())
    return df[m]


def paired(df: pd.DataFrame, keys: list, kpi: str, a: dict, b: dict) -> tuple[pd.Series, int]:
    """a / b of ``kpi`` at equal ``keys`` where both runs are valid; and the number of keys."""
    A, B = select(df, **a).set_index(keys), select(df, **b).set_index(keys)
    idx = A.index.union(B.index)
    both = (A["valid"].reindex(idx, fill_value=False)
            & B["valid"].reindex(idx, fill_value=False)).astype(bool)
    r = (A[kpi].reindex(idx) / B[kpi].reindex(idx))[both]
    return r.astype(float), len(idx)


def every_point(ok: pd.Series, n_total: int, text: str, df: pd.DataFrame) -> Verdict:
    """Holds when all n_total points were measured and each is True; fails on one False."""
    n_ok, n = int(ok.sum()), len(ok)
    where = ", ".join(_label(i) for i in ok.index[~ok.to_numpy(bool)][:4])
    measured = f"{text}; {n_ok}/{n} measured points satisfy it, {n}/{n_total} measured ({_left_out(df)})"
    if n < n_total and n_ok == n:
        return Verdict(NA, measured + ": not every point measured", dict(n=n, n_total=n_total))
    if n_ok < n:
        return Verdict(FAILS, measured + f"; fails at {where}", dict(n=n, n_total=n_total))
    return Verdict(HOLDS, measured, dict(n=n, n_total=n_total))


def share(ok: pd.Series, n_total: int, text: str, df: pd.DataFrame,
          need: float = TREND_SHARE) -> Verdict:
    """Holds when at least ``need`` of the measured points are True and MIN_COVERAGE measured."""
    n = len(ok)
    s = float(ok.mean()) if n else math.nan
    measured = f"{text}; {s:.0%} of {n} measured (of {n_total}; {_left_out(df)})"
    if n < MIN_COVERAGE * n_total:
        return Verdict(NA, measured + ": too few measured", dict(share=s, n=n))
    return Verdict(HOLDS if s >= need else FAILS, measured, dict(share=s, n=n))


def steps(df: pd.DataFrame, along: str, groups: list, kpi: str, descending: bool = False):
    """Relative changes of ``kpi`` between consecutive values of ``along`` (ascending, or
    descending), within each group, where both runs are valid; and the number of steps."""
    out, n_total = [], 0
    for _, g in df.groupby(groups):
        g = g.sort_values(along, ascending=not descending)
        v, ok = g[kpi].to_numpy(float), g["valid"].to_numpy(bool)
        n_total += len(g) - 1
        both = ok[1:] & ok[:-1]
        out.extend((v[1:] / v[:-1] - 1.0)[both])
    return pd.Series(out, dtype=float), n_total


def trend(df, along, groups, kpi, sign, text, descending=False) -> Verdict:
    """Share of consecutive steps along ``along`` in which ``kpi`` moves with ``sign``."""
    rel, n_total = steps(df, along, groups, kpi, descending)
    return share(pd.Series(np.sign(rel.to_numpy()) == sign), n_total, text, df)


def up_to(values: pd.Series, x: float, n_total: int, text: str, df: pd.DataFrame) -> Verdict:
    """The maximum of ``values`` lies in UP_TO_BAND times x (see the module doc)."""
    lo, hi = UP_TO_BAND[0] * x, UP_TO_BAND[1] * x
    n = len(values)
    if not n:
        return Verdict(NA, f"{text}: no point measured ({_left_out(df)})", {})
    m = float(values.max())
    at = _label(values.idxmax())
    measured = (f"{text}: max {m:.3g} at {at} (band {lo:.3g}-{hi:.3g}), {n}/{n_total} "
                f"measured ({_left_out(df)})")
    vals = dict(max=m, n=n, n_total=n_total)
    if m > hi:
        return Verdict(FAILS, measured, vals)
    if n < MIN_COVERAGE * n_total:
        return Verdict(NA, measured + ": too few measured", vals)
    return Verdict(HOLDS if m >= lo else FAILS, measured, vals)


def about(value: float, x: float, text: str) -> Verdict:
    if not np.isfinite(value):
        return Verdict(NA, f"{text}: not measured", {})
    ok = abs(value - x) <= ABOUT_REL * abs(x)
    return Verdict(HOLDS if ok else FAILS,
                   f"{text}: {value:.3g} (thesis about {x:g}, +-{ABOUT_REL:.0%})", dict(value=value))


def _missing(grid: str) -> Verdict:
    return Verdict(NA, f"no {grid} results", {})


# ---- the operating grid (Figs. 5.10-5.12, 5.14-5.16) -------------------------------------------

_OP_KEYS = ["H_0", "rpm"]


def _ast_vs_bm(kpi: str, want: Callable, rock: float, text: str, **where):
    def score(g: Grids) -> Verdict:
        df = g.frame("operating")
        if df is None:
            return _missing("operating")
        d = select(df, rock=rock, **where)
        r, n = paired(d, _OP_KEYS, kpi, dict(model="AST"), dict(model="BM"))
        text_r = f"{text}: AST/BM {r.min():.3g}-{r.max():.3g}" if len(r) else text
        return every_point(want(r), n, text_r, d)
    return score


def _gain_up_to(grid: str, kpi: str, x: float, a: dict, b: dict, keys: list, **where):
    def score(g: Grids) -> Verdict:
        df = g.frame(grid)
        if df is None:
            return _missing(grid)
        d = select(df, **where)
        r, n = paired(d, keys, kpi, a, b)
        return up_to(r - 1.0, x, n, f"{kpi} gain", d)
    return score


def _op_trend(kpi, along, sign, text, descending=False):
    def score(g: Grids) -> Verdict:
        df = g.frame("operating")
        if df is None:
            return _missing("operating")
        d = select(df, rock=120 * MPa)
        groups = ["model", "rpm" if along == "H_0" else "H_0"]
        return trend(d, along, groups, kpi, sign, text, descending)
    return score


def _eff_slightly_down(g: Grids) -> Verdict:
    df = g.frame("operating")
    if df is None:
        return _missing("operating")
    d = select(df, rock=120 * MPa)
    rel, n_total = steps(d, "rpm", ["model", "H_0"], "efficiency")
    v = share(pd.Series(rel.to_numpy() < 0.0), n_total, "efficiency falls as Omega_0 rises", d)
    if v.verdict != HOLDS:
        return v
    med = float(np.median(np.abs(rel)))
    ok = med <= SLIGHT
    return Verdict(HOLDS if ok else FAILS,
                   v.measured + f"; median |change| per step {med:.1%} (slightly: <= {SLIGHT:.0%})",
                   dict(v.values, median=med))


# ---- the nominal point's time series (Figs. 5.7-5.9, 5.13) -------------------------------------


def _nominal_series(g: Grids):
    """(BM, AST) series over the averaging window at the nominal point, or a Verdict why not."""
    df = g.frame("operating")
    if df is None:
        return _missing("operating")
    out = []
    for model in ("BM", "AST"):
        row = select(df, model=model, **NOMINAL)
        if len(row) != 1:
            return Verdict(NA, f"nominal point of {model} not in the grid", {})
        row = row.iloc[0]
        if not row["valid"]:
            return Verdict(NA, f"{model} run at the nominal point not valid ({_left_out(select(df, model=model, **NOMINAL))})", {})
        s = g.series["operating"](row["key"]) if "operating" in g.series else None
        if s is None or len(s) < 4:
            return Verdict(NA, f"no time series kept for {model} at the nominal point", {})
        t_start = json.loads(row["params"])["settings"]["t_start"]
        out.append(s[s["t"] >= t_start])
    return out


def _dominant_frequency(t: np.ndarray, x: np.ndarray) -> float:
    """Frequency [Hz] of the largest spectral peak of x - <x> (uniform samples)."""
    p = np.abs(np.fft.rfft(x - x.mean())) ** 2
    f = np.fft.rfftfreq(len(x), t[1] - t[0])
    return float(f[1:][np.argmax(p[1:])])


def _series_statement(fn):
    def score(g: Grids) -> Verdict:
        s = _nominal_series(g)
        return s if isinstance(s, Verdict) else fn(*s)
    return score


def _peak_vb(bm, ast) -> Verdict:
    r = float(ast["bha.V_b"].max() / bm["bha.V_b"].max())
    lo, hi = UP_TO_BAND[0] * 3.0, UP_TO_BAND[1] * 3.0
    return Verdict(HOLDS if lo <= r <= hi else FAILS,
                   f"max V_b AST/BM = x{r:.2f} (band x{lo:.2f}-x{hi:.2f})", dict(value=r))


def _frequency(bm, ast) -> Verdict:
    f_bm = _dominant_frequency(bm["t"].to_numpy(), bm["bha.V_b"].to_numpy())
    f_ast = _dominant_frequency(ast["t"].to_numpy(), ast["bha.V_b"].to_numpy())
    df_res = 1.0 / (bm["t"].iloc[-1] - bm["t"].iloc[0])
    return Verdict(HOLDS if f_ast > f_bm + df_res else FAILS,
                   f"dominant frequency of V_b: AST {f_ast:.3g} Hz, BM {f_bm:.3g} Hz "
                   f"(resolution {df_res:.2g} Hz)", dict(f_bm=f_bm, f_ast=f_ast))


def _contact_25(bm, ast) -> Verdict:
    red = 1.0 - float(ast["bha.W_f"].mean() / bm["bha.W_f"].mean())
    return about(red, 0.25, "reduction of <W_f>, 1 - AST/BM")


def _toi_tob_pp(bm, ast) -> Verdict:
    pp = lambda s, c: float(np.ptp(s[c].to_numpy()))
    toi = pp(bm, "pipe.T_L") / pp(ast, "pipe.T_L")
    tob = [float(np.ptp((s["bitrock.T_c"] + s["bha.T_f"]).to_numpy())) for s in (bm, ast)]
    tob_r = tob[0] / tob[1]
    ok = toi >= SIGNIFICANT and 1.0 / COMPARABLE <= tob_r <= COMPARABLE
    return Verdict(HOLDS if ok else FAILS,
                   f"peak-to-peak BM/AST: TOI x{toi:.2f} (>= {SIGNIFICANT}), TOB x{tob_r:.2f} "
                   f"(within {1 / COMPARABLE:.2f}-{COMPARABLE})", dict(toi=toi, tob=tob_r))


def _limit_cycles(g: Grids) -> Verdict:
    df = g.frame("operating")
    if df is None:
        return _missing("operating")
    d = select(df, **NOMINAL)
    if len(d) != 2 or not d["valid"].all():
        return Verdict(NA, f"nominal BM and AST runs not both valid ({_left_out(d)})", {})
    stick, peak = d["stick_fraction"].to_numpy(float), d["omega_b_peak"].to_numpy(float)
    ok = bool((stick > 0).all() and (peak > 1.01).all())
    return Verdict(HOLDS if ok else FAILS,
                   "axial stick share " + ", ".join(f"{m} {s:.2f}" for m, s in zip(d.model, stick))
                   + "; max Omega_b/Omega_0 " + ", ".join(f"{m} {p:.2f}" for m, p in zip(d.model, peak)),
                   dict(stick=stick.tolist(), peak=peak.tolist()))


def _toi_soft_outer(g: Grids) -> Verdict:
    """Figs. 5.15-5.16 at H_0 = 16.9 kN, 60 MPa: AST above BM at 30 and 120 rpm."""
    df = g.frame("operating")
    if df is None:
        return _missing("operating")
    d = select(df, rock=60 * MPa, H_0=16.9 * kN)
    d = d[np.isin(d["rpm"].astype(float), (30.0, 120.0))]
    r, n = paired(d, _OP_KEYS, "toi_ratio", dict(model="AST"), dict(model="BM"))
    return every_point(r > 1.0, n, "TOI ratio AST/BM at 30 and 120 rpm", d)


def _bm_near_zero(g: Grids) -> Verdict:
    df = g.frame("operating")
    if df is None:
        return _missing("operating")
    d = select(df, rock=60 * MPa, H_0=16.9 * kN, rpm=120.0, model="BM")
    if len(d) != 1 or not d["valid"].iloc[0]:
        return Verdict(NA, f"BM run at 16.9 kN, 120 rpm, 60 MPa not valid ({_left_out(d)})", {})
    v = float(d["toi_ratio"].iloc[0])
    return Verdict(HOLDS if v < NEAR_ZERO else FAILS, f"BM TOI ratio {v:.3g} (< {NEAR_ZERO})",
                   dict(value=v))


# ---- the tuning grid (Figs. 5.17-5.18) ----------------------------------------------------------


def optimum(d: pd.DataFrame):
    """(K_b, beta_deg) of the best efficiency over the valid designs of one case, or None
    when fewer than MIN_COVERAGE of the designs are valid."""
    ok = d[d["valid"]]
    if len(ok) < MIN_COVERAGE * len(d) or not len(ok):
        return None
    best = ok.loc[ok["efficiency"].idxmax()]
    return float(best["bha.K_b"]), float(best["bha.beta_deg"])


def _fig517(g: Grids) -> Verdict:
    df = g.frame("tuning")
    if df is None:
        return _missing("tuning")
    d = select(df, L=1000.0, rock=60 * MPa)
    cell = select(d, **{"bha.K_b": K_TUNED, "bha.beta_deg": B_TUNED})
    opt = optimum(d)
    if opt is None or len(cell) != 1 or not cell["valid"].iloc[0]:
        return Verdict(NA, f"{int(d['valid'].sum())}/{len(d)} designs valid, the thesis's "
                       f"optimum {'valid' if len(cell) and cell['valid'].iloc[0] else 'not valid'} "
                       f"({_left_out(d)})", {})
    ok = math.isclose(opt[0], K_TUNED) and math.isclose(opt[1], B_TUNED)
    return Verdict(HOLDS if ok else FAILS,
                   f"optimum {opt[0] / kN:g} kN/m, {opt[1]:g} deg ({int(d['valid'].sum())}/{len(d)} "
                   f"designs valid)", dict(K_b=opt[0], beta=opt[1]))


def _optima(df: pd.DataFrame) -> dict:
    return {case: optimum(d) for case, d in df.groupby(["L", "rock"])}


def _fig518(what: str):
    def score(g: Grids) -> Verdict:
        df = g.frame("tuning")
        if df is None:
            return _missing("tuning")
        opts = _optima(df)
        got = {c: o for c, o in opts.items() if o is not None}
        text = "; ".join(f"{c[0]:g} m/{c[1] / MPa:g} MPa: {o[0] / kN:g} kN/m {o[1]:g} deg"
                         for c, o in got.items())
        if len(got) < MIN_COVERAGE * len(opts):
            return Verdict(NA, f"{len(got)}/{len(opts)} cases with enough valid designs "
                           f"({_left_out(df)}); {text}", {})
        if what == "K_b":
            ks = pd.Series([o[0] for o in got.values()])
            mode = ks.value_counts()
            ok = math.isclose(mode.index[0], K_TUNED) and (len(mode) == 1 or mode.iloc[0] > mode.iloc[1])
        else:
            bs = pd.Series([o[1] for o in got.values()])
            mode = bs.value_counts()
            ok = (math.isclose(mode.index[0], B_TUNED) and (len(mode) == 1 or mode.iloc[0] > mode.iloc[1])
                  and bool(np.isin(bs, (15.0, 30.0)).all()))
        return Verdict(HOLDS if ok else FAILS, f"{len(got)}/{len(opts)} cases: {text}",
                       dict(optima={f"{c[0]:g}/{c[1] / MPa:g}": o for c, o in got.items()}))
    return score


# ---- the robustness grid (Figs. 5.19-5.26) ------------------------------------------------------

_R_KEYS = ["rpm", "H_0", "L", "rock"]
_TUNED, _STD, _BM = ({"tag.design": n} for n in ("tuned", "standard", "BM"))


def _design_cmp(kpi: str, a: dict, b: dict, want: Callable, text: str, rule=every_point, **where):
    def score(g: Grids) -> Verdict:
        df = g.frame("robustness")
        if df is None:
            return _missing("robustness")
        d = select(df, **where)
        r, n = paired(d, _R_KEYS, kpi, a, b)
        return rule(want(r), n, text + (f": ratio {r.min():.3g}-{r.max():.3g}" if len(r) else ""), d)
    return score


def _lowest(kpi: str, low: str, text: str, rule=every_point, rocks=None, **where):
    """``low`` design has the lowest ``kpi`` of the three designs at each case."""
    def score(g: Grids) -> Verdict:
        df = g.frame("robustness")
        if df is None:
            return _missing("robustness")
        d = select(df, **where)
        if rocks is not None:
            d = d[rocks(d["rock"].astype(float).to_numpy())]
        if set(d["tag.design"]) != {"tuned", "standard", "BM"}:
            return Verdict(NA, f"{text}: the three designs are not in the grid here", {})
        piv = d.pivot_table(index=_R_KEYS, columns="tag.design", values=kpi, aggfunc="first")
        val = d.pivot_table(index=_R_KEYS, columns="tag.design", values="valid", aggfunc="first")
        all_valid = val.fillna(False).astype(bool).all(axis=1)
        p = piv[all_valid]
        ok = p[low] < p.drop(columns=[low]).min(axis=1)
        return rule(ok, len(piv), text, d)
    return score


def _ast_low_toi(g: Grids) -> Verdict:
    df = g.frame("robustness")
    if df is None:
        return _missing("robustness")
    d = df[df["tag.design"] != "BM"]
    v = d[d["valid"]]
    return every_point(pd.Series((v["toi_ratio"] < LOW_TOI).to_numpy(),
                                 index=list(zip(v["tag.design"], v["rpm"], v["H_0"] / kN, v["L"], v["rock"] / MPa)),
                                 dtype=bool),
                       len(d), f"AST loading ratios {v['toi_ratio'].min():.3g}-{v['toi_ratio'].max():.3g}"
                       if len(v) else "AST loading ratios", d)


def _both(g: Grids, kpi: str, want: Callable, text: str) -> Verdict:
    """The every-point rule over both AST designs against BM (each case counts twice)."""
    df = g.frame("robustness")
    if df is None:
        return _missing("robustness")
    parts = [paired(df, _R_KEYS, kpi, a, _BM) for a in (_STD, _TUNED)]
    r = pd.concat([p[0] for p in parts], keys=["standard", "tuned"])
    return every_point(want(r), sum(p[1] for p in parts),
                       text + (f" {r.min():.3g}-{r.max():.3g}" if len(r) else ""), df)


_HARD = dict(rock=120 * MPa)
_gt1 = lambda r: r > 1.0
_lt1 = lambda r: r < 1.0

STATEMENTS = (
    Statement("op_rop_ast_above_bm", "Fig. 5.10 (top)",
              "the average ROP in the AST model consistently outperforms the ROP in the BM model",
              "<V_b>", "AST/BM > 1 at each of the 15 points", "operating",
              _ast_vs_bm("rop", _gt1, 120 * MPa, "ROP")),
    Statement("op_eff_ast_above_bm", "Fig. 5.10 (bottom)",
              "the rock cutting process in the AST model is more energy-efficient",
              "eta (5.47)", "AST/BM > 1 at each of the 15 points", "operating",
              _ast_vs_bm("efficiency", _gt1, 120 * MPa, "efficiency")),
    Statement("op_rop_up_as_H0_falls", "Fig. 5.10", "the average ROP increases ... with decreasing hookload",
              "<V_b>", "rises along H_0 96.2 -> 16.9 kN (each model, rpm)", "operating",
              _op_trend("rop", "H_0", 1, "ROP rises as H_0 falls", descending=True)),
    Statement("op_rop_up_with_omega", "Fig. 5.10", "... and increasing top angular velocity",
              "<V_b>", "rises along Omega_0 30 -> 120 rpm (each model, H_0)", "operating",
              _op_trend("rop", "rpm", 1, "ROP rises with Omega_0")),
    Statement("op_eff_up_as_H0_falls", "Fig. 5.10", "A decrease in hookload ... results in increasing drilling efficiencies",
              "eta", "rises along H_0 96.2 -> 16.9 kN", "operating",
              _op_trend("efficiency", "H_0", 1, "efficiency rises as H_0 falls", descending=True)),
    Statement("op_eff_slightly_down_with_omega", "Fig. 5.10",
              "increasing top angular velocity leads to slightly decreasing drilling efficiencies",
              "eta", "falls along Omega_0, by at most SLIGHT per step", "operating", _eff_slightly_down),
    Statement("op_eff_gain_up_to_18", "Fig. 5.11 (top)", "positive gain in drilling efficiency with the AST up to 18%",
              "eta_ast/eta_bm - 1", "max over the 15 points ~ 0.18 (UP_TO_BAND)", "operating",
              _gain_up_to("operating", "efficiency", 0.18, dict(model="AST"), dict(model="BM"), _OP_KEYS, **_HARD)),
    Statement("op_doc_gain_up_to_20", "Fig. 5.11 (bottom)", "positive gain in depth-of-cut with the AST up to 20%",
              "d_ast/d_bm - 1", "max over the 15 points ~ 0.20 (UP_TO_BAND)", "operating",
              _gain_up_to("operating", "doc", 0.20, dict(model="AST"), dict(model="BM"), _OP_KEYS, **_HARD)),
    Statement("op_contact_ratio_lower", "Fig. 5.12", "the consistency over the varied drilling operational region of the reduction of the contact force",
              "contact ratio (5.48)", "AST/BM < 1 at each of the 15 points", "operating",
              _ast_vs_bm("contact_ratio", _lt1, 120 * MPa, "contact ratio")),
    Statement("nom_contact_reduction_25", "Fig. 5.9", "the averaged magnitude of the contact force for the AST model shows about 25% reduction",
              "1 - <W_f>_AST/<W_f>_BM at the nominal point", "about 0.25 (ABOUT_REL)", "operating",
              _series_statement(_contact_25)),
    Statement("nom_peak_vb_x3", "Fig. 5.7", "The peak values of the axial bit velocity response in the AST model are up to three times",
              "max V_b AST / max V_b BM at the nominal point", "~ 3 (UP_TO_BAND)", "operating",
              _series_statement(_peak_vb)),
    Statement("nom_higher_frequency", "Figs. 5.7-5.8", "the limit-cycles in the AST model show higher frequency contents",
              "dominant frequency of V_b at the nominal point", "AST > BM by more than the resolution", "operating",
              _series_statement(_frequency)),
    Statement("nom_limit_cycles", "Figs. 5.7-5.8", "both BM and AST ... exhibit axial and torsional limit-cycles, with a stick-slip phenomenon in the axial dynamics",
              "axial stick share, max Omega_b/Omega_0 at the nominal point", "stick > 0 and peak > 1.01 for both", "operating",
              _limit_cycles),
    Statement("nom_toi_pp", "Fig. 5.13", "the peak-to-peak value [of TOI] in the BM model is significantly larger ... while ... the TOB is comparable",
              "ptp T_L, ptp T_b, BM/AST at the nominal point", "TOI >= SIGNIFICANT, TOB within COMPARABLE", "operating",
              _series_statement(_toi_tob_pp)),
    Statement("op_toi_lower_hard", "Fig. 5.14 (top)", "a positive effect of AST in reducing the amplitude-to-mean loading ratio ... over the given parametric space",
              "TOI ratio (5.49), 120 MPa", "AST/BM < 1 at each of the 15 points", "operating",
              _ast_vs_bm("toi_ratio", _lt1, 120 * MPa, "TOI ratio")),
    Statement("op_toi_lower_soft_60rpm", "Fig. 5.14 (bottom)", "the same positive effect ... for a nominal top angular velocity 60 rpm (in the entire range of hookloads)",
              "TOI ratio, 60 MPa, 60 rpm", "AST/BM < 1 at each of the 5 H_0", "operating",
              _ast_vs_bm("toi_ratio", _lt1, 60 * MPa, "TOI ratio", rpm=60.0)),
    Statement("op_toi_higher_soft_30_120", "Figs. 5.14-5.16", "for ... lower and higher top angular velocities ... the ratios ... in the AST model are higher",
              "TOI ratio, 60 MPa, H_0 = 16.9 kN, 30 and 120 rpm", "AST/BM > 1 at both", "operating", _toi_soft_outer),
    Statement("op_bm_toi_near_zero_soft_120", "Fig. 5.16", "the BM model exhibits a stabilizing effect ... a near-zero amplitude-to-mean loading ratio",
              "BM TOI ratio, 60 MPa, 16.9 kN, 120 rpm", "< NEAR_ZERO", "operating", _bm_near_zero),
    Statement("tun_optimum_fig517", "Fig. 5.17", "the optimal drilling efficiency ... is achieved with ... K_b = 1979.2 kN/m and beta = 30 deg",
              "argmax eta over K_b x beta, L = 1000 m, 60 MPa", "at (1979.2 kN/m, 30 deg)", "tuning", _fig517),
    Statement("tun_optimum_Kb_fig518", "Fig. 5.18", "in overall ... the optimal drilling efficiencies are achieved with the higher stiffness K_b = 1979.2 kN/m",
              "K_b of the optimum in each L x rock case", "1979.2 kN/m the most frequent", "tuning", _fig518("K_b")),
    Statement("tun_optimum_beta_fig518", "Fig. 5.18", "lower lead angle beta = 30 deg ... although for some specific parameter settings, 15 deg seems optimal",
              "beta of the optimum in each L x rock case", "30 deg the most frequent, all in {15, 30}", "tuning", _fig518("beta")),
    Statement("rob_tuned_eff_above_standard", "Figs. 5.19-5.20", "the tuned AST model consistently gives higher drilling efficiency ... than the standard AST model",
              "eta tuned / standard", "> 1 at each of the 48 cases", "robustness",
              _design_cmp("efficiency", _TUNED, _STD, _gt1, "efficiency tuned/standard")),
    Statement("rob_tuned_doc_above_standard", "Figs. 5.21-5.22", "and a superior cutting process (reflected in the depth-of-cut)",
              "DOC tuned / standard", "> 1 at each of the 48 cases", "robustness",
              _design_cmp("doc", _TUNED, _STD, _gt1, "DOC tuned/standard")),
    Statement("rob_tuned_eff_up_to_18", "Figs. 5.19-5.20", "the tuned AST model can gain its average efficiency and DOC up to 18% and 20%",
              "eta tuned/BM - 1", "max ~ 0.18", "robustness",
              _gain_up_to("robustness", "efficiency", 0.18, _TUNED, _BM, _R_KEYS)),
    Statement("rob_tuned_doc_up_to_20", "Figs. 5.21-5.22", "(tuned) ... DOC up to ... 20%",
              "DOC tuned/BM - 1", "max ~ 0.20", "robustness",
              _gain_up_to("robustness", "doc", 0.20, _TUNED, _BM, _R_KEYS)),
    Statement("rob_standard_eff_up_to_12", "Figs. 5.19-5.20", "The standard AST model gains up to 12% for the average efficiency",
              "eta standard/BM - 1", "max ~ 0.12", "robustness",
              _gain_up_to("robustness", "efficiency", 0.12, _STD, _BM, _R_KEYS)),
    Statement("rob_standard_doc_up_to_15", "Figs. 5.21-5.22", "... and 15% for the average DOC",
              "DOC standard/BM - 1", "max ~ 0.15", "robustness",
              _gain_up_to("robustness", "doc", 0.15, _STD, _BM, _R_KEYS)),
    Statement("rob_ast_eff_above_bm", "Sec. 5.6", "both the standard AST and optimally tuned AST design can robustly 1) improve drilling efficiency",
              "eta standard/BM and tuned/BM", "> 1 at each of the 48 cases, both designs", "robustness",
              lambda g: _both(g, "efficiency", _gt1, "efficiency AST/BM")),
    Statement("rob_tuned_contact_lowest", "Figs. 5.23-5.24", "the tuned AST model gives a lower contact force than the standard AST and BM models",
              "contact ratio of the three designs", "tuned lowest at each case", "robustness",
              _lowest("contact_ratio", "tuned", "tuned has the lowest contact ratio")),
    Statement("rob_ast_contact_below_bm", "Figs. 5.23-5.24", "this reduction of the contact force magnitudes in both tuned and standard AST models is robust",
              "contact ratio standard/BM and tuned/BM", "< 1 at each case, both designs", "robustness",
              lambda g: _both(g, "contact_ratio", _lt1, "contact ratio AST/BM")),
    Statement("rob_tuned_toi_lowest_60rpm", "Fig. 5.25", "the loading ratio of the tuned AST model gives the lowest value among the three models within ... 60 rpm",
              "TOI ratio of the three designs, 60 rpm", "tuned lowest at each case", "robustness",
              _lowest("toi_ratio", "tuned", "tuned has the lowest TOI ratio at 60 rpm", rpm=60.0)),
    Statement("rob_tuned_toi_lowest_120rpm", "Fig. 5.26", "For ... 120 rpm, in general the same tendency ... except for ... 60 MPa",
              "TOI ratio, 120 rpm, rock > 60 MPa", "tuned lowest at TREND_SHARE of the cases", "robustness",
              _lowest("toi_ratio", "tuned", "tuned lowest TOI ratio at 120 rpm, rock > 60 MPa", rule=share,
                      rocks=lambda r: r > 61 * MPa, rpm=120.0)),
    Statement("rob_bm_toi_lowest_soft_120rpm", "Fig. 5.26", "the BM model has the lowest 'amplitude'-to-mean loading ratio ... (a high top angular velocity within a soft formation)",
              "TOI ratio, 120 rpm, 60 MPa", "BM lowest at each case", "robustness",
              _lowest("toi_ratio", "BM", "BM lowest TOI ratio at 120 rpm, 60 MPa", rpm=120.0, rock=60 * MPa)),
    Statement("rob_ast_toi_below_005", "Figs. 5.25-5.26", "the tuned and standard AST models give low loading ratios at the interface, i.e., the ratios below 0.05",
              "TOI ratio of both AST designs", "< 0.05 at each case", "robustness", _ast_low_toi),
)


NOMINAL_IDS = ("nom_contact_reduction_25", "nom_peak_vb_x3", "nom_higher_frequency",
               "nom_limit_cycles", "nom_toi_pp")
"""The statements one BM and one AST run at the nominal point can score (Figs. 5.7-5.9, 5.13)."""


def nominal_grids(runs: dict, t_start: float) -> Grids:
    """Grids of two chapter-5 runs at the nominal point, ``runs`` = {"BM": RunResult,
    "AST": RunResult} (monolithic or co-simulation records), for the NOMINAL_IDS."""
    from drillcosim.analysis.operating_point import stick_fraction
    from drillcosim.analysis.torsional import torsional_kpis
    from drillcosim.presets import RPM

    rows, series = [], {}
    for model, r in runs.items():
        rows.append(dict(key=model, model=model, **NOMINAL, valid=bool(r.valid),
                         bounce_steps=int(r.metadata.get("bounce_steps", 0)),
                         backward_steps=int(r.metadata.get("backward_steps", 0)),
                         message=r.verdict, params=json.dumps({"settings": {"t_start": t_start}}),
                         stick_fraction=stick_fraction(r, t_start),
                         omega_b_peak=torsional_kpis(r, NOMINAL["rpm"] * RPM, t_start)["omega_b_peak"]))
        series[model] = pd.DataFrame({"t": r.time, **{c: r.values[c] for c in
                                      ("bha.V_b", "bha.W_f", "pipe.T_L", "bitrock.T_c", "bha.T_f")}})
    return Grids({"operating": pd.DataFrame(rows)}, {"operating": series.get})


def score_all(grids: Grids, statements=STATEMENTS) -> pd.DataFrame:
    """One row per statement: id, figure, quote, grid, verdict, measured."""
    rows = []
    for s in statements:
        v = s.score(grids)
        rows.append(dict(id=s.id, figure=s.figure, quote=s.quote, grid=s.grid,
                         comparison=s.comparison, verdict=v.verdict, measured=v.measured))
    return pd.DataFrame(rows)


def markdown_table(scored: pd.DataFrame) -> str:
    lines = ["| statement | figure | thesis | verdict | ours |", "|---|---|---|---|---|"]
    for r in scored.itertuples():
        lines.append(f"| {r.id} | {r.figure} | \"{r.quote}\" ({r.comparison}) | **{r.verdict}** | {r.measured} |")
    return "\n".join(lines)
