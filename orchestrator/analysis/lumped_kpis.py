"""Performance indicators of the lumped models: chapter 2 (2.57, Sec. 2.3.1) and chapter 4
(4.39-4.46, B.40), and the first harmonic of the axial bit velocity (Sec. 4.3.2.1).

Chapter 2 averages over whole torsional limit cycles.  The wear-flat torque T_f = -lambda_t
and the stabilizer torque are separate multipliers of the solver (drillcosim.fmus.bha_ast.spatial),
so <T_f> is the wear-flat torque alone (while both stick, their split is the solver's,
not unique).  The thesis estimated <T_f> from the axial reaction of the bit's contacts,
<T_f> ~ (a mu xi / 2) <W_f + lambda_Tba> (Sec. 2.3.1, law 2.12 in slip, lambda_Tba the
axial stabilizer force on the bit, negligible there); that estimate, whose sum is
unique, is reported too (``efficiency_wf``).

Chapter 4 averages over the steps the bit's lowest point spends in each layer (the solver's
per-layer sums), then over the two layer types with the time weights of (4.39)-(4.41): the
ROP is the harmonic mean (4.42) and every other indicator f the weighted mean
f = f_u <V>/(2 <V_u>) + f_l <V>/(2 <V_l>).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from drillcosim.fmus.bitrock.laws import bit_constants
from drillcosim.fmus.common.validation import ParameterError
from drillcosim.solvers.lumped import LAYER_SUMS, LumpedResult

_J = {name: j for j, name in enumerate(LAYER_SUMS)}


def torsional_cycle_times(t: np.ndarray, T_L: np.ndarray) -> np.ndarray:
    """Start times of the torsional cycles: upward crossings of the mean pipe torque.

    A crossing counts only after T_L went below mean - std/2 (hysteresis, so that the
    faster axial oscillation riding on the torsional cycle is not counted).
    """
    x = T_L - T_L.mean()
    band = 0.5 * x.std()
    times = []
    armed = False
    for i in range(1, x.size):
        if x[i] < -band:
            armed = True
        elif armed and x[i - 1] < 0.0 <= x[i]:
            w = -x[i - 1] / (x[i] - x[i - 1])
            times.append(t[i - 1] + w * (t[i] - t[i - 1]))
            armed = False
    return np.array(times)


@dataclass(frozen=True)
class CycleKPIs:
    """Chapter-2 indicators averaged over whole torsional cycles in [t_0, t_1]."""

    rop: float             # <V_b> [m/s]
    efficiency: float      # <T_c> / (<T_c> + <T_f>), eq. (2.57), T_f = wear-flat torque
    efficiency_wf: float   # the same with <T_f> ~ f_ratio <W_f + lambda_Tba> (Sec. 2.3.1)
    T_c: float             # <T_c> [N m]
    T_f: float             # <T_f> [N m]
    T_T: float             # <stabilizer torque> [N m]
    n_cycles: int
    t_0: float
    t_1: float

    def as_dict(self) -> dict:
        return asdict(self)


def _mean(r: dict, name: str, i0: int, i1: int) -> float:
    """Average over recorded samples i0..i1 from the running integral int_<name>."""
    return (r[name][i1] - r[name][i0]) / (r["t"][i1] - r["t"][i0])


def cycle_kpis(res: LumpedResult, t_start: float) -> CycleKPIs:
    """ROP and efficiency (2.57) over the whole torsional cycles after t_start.

    Without at least two cycle starts (no torsional limit cycle: the response is steady or
    not periodic) the whole window [t_start, t_end] is used and n_cycles = 0.
    """
    r = res.record
    t = r["t"]
    i = int(np.searchsorted(t, t_start))
    if t.size - i < 3:
        raise ParameterError(f"t_start = {t_start!r} s leaves fewer than 3 samples "
                             f"(the run ends at t = {t[-1]!r} s)")
    starts = torsional_cycle_times(t[i:], r["T_L"][i:])
    if starts.size >= 2:
        i0 = int(np.searchsorted(t, starts[0]))
        i1 = int(np.searchsorted(t, starts[-1]))
        n_cycles = starts.size - 1
    else:
        i0, i1, n_cycles = i, t.size - 1, 0
    T_c, T_f = _mean(r, "int_T_c", i0, i1), _mean(r, "int_T_f", i0, i1)
    W_fT = _mean(r, "int_W_fT", i0, i1)
    rock, bit = res.system.bitrock.layers[0], res.system.bitrock.bit
    f_ratio = 0.5 * rock.mu * bit.a * bit_constants(bit).xi
    return CycleKPIs(rop=_mean(r, "int_V_b", i0, i1), efficiency=T_c / (T_c + T_f),
                     efficiency_wf=T_c / (T_c + f_ratio * W_fT), T_c=T_c, T_f=T_f,
                     T_T=_mean(r, "int_T_T", i0, i1), n_cycles=n_cycles,
                     t_0=float(t[i0]), t_1=float(t[i1]))


def layer_table(res: LumpedResult) -> dict:
    """Per-layer averages over the complete layers, eqs. (4.42)-(4.46), (B.40).

    Complete: entered after t = 0 from above and left below (the first layer, where the
    run settles, and the layer the bit is in at the end are left out).  Returns arrays
    over those layers: k (1-based), dt, rop, eta (4.43), E, S (4.44), Tf_ratio (4.45),
    P_f (4.46), Wc_ratio, Wf_ratio (B.40), and the layer's (eps, sigma, mu).
    """
    acc = res.layer_sums
    visited = np.flatnonzero(acc[:, _J["time"]] > 0.0)
    ks = visited[1:-1] if visited.size > 2 else visited[:0]
    a = res.system.bitrock.bit.a
    s = {name: acc[ks, j] for name, j in _J.items()}
    T = s["time"]
    Tc, Tf, Wc, Wf, d = s["T_c"], s["T_f"], s["W_c"], s["W_f"], s["d"]
    layers = res.system.bitrock.layers
    return {
        "k": ks + 1, "dt": T, "rop": s["V_b"] / T,
        "eta": Tc / (Tc + Tf),
        "E": 2.0 * (Tc + Tf) / (a ** 2 * d),
        "S": (Wc + Wf) / (a * d),
        "Tf_ratio": Tf / (Tc + Tf),
        "P_f": s["P_f"] / T,
        "Wc_ratio": Wc / (Wc + Wf),
        "Wf_ratio": Wf / (Wc + Wf),
        "rock": [(layers[k].epsilon, layers[k].sigma, layers[k].mu) for k in ks],
    }


def two_layer_mean(f_u: float, f_l: float, rop_u: float, rop_l: float) -> tuple[float, float]:
    """(<V_b>, <f>) over two layers of equal thickness, eqs. (4.39)-(4.42).

    <V_b> = 2 V_u V_l / (V_u + V_l) (4.42); <f> = f_u <V_b>/(2 V_u) + f_l <V_b>/(2 V_l) (4.39-4.40).
    """
    rop = 2.0 * rop_u * rop_l / (rop_u + rop_l)
    return rop, f_u * rop / (2.0 * rop_u) + f_l * rop / (2.0 * rop_l)


INDICATORS = ("eta", "E", "S", "Tf_ratio", "P_f", "Wc_ratio", "Wf_ratio")


def interbedded_kpis(res: LumpedResult) -> dict:
    """Chapter-4 indicators: per layer type (time-weighted over its complete layers) and the
    two-layer means (4.39)-(4.42) of ROP, eta, E, S, Tf_ratio, P_f, Wc_ratio, Wf_ratio.

    Returns {"types": [rock tuples], "per_type": {name: [value per type]}, name: mean, ...}.
    """
    tab = layer_table(res)
    types = sorted(set(tab["rock"]))
    if len(types) != 2:
        raise ParameterError(f"interbedded_kpis needs complete layers of exactly two rock types, "
                             f"got {len(types)} ({len(tab['k'])} complete layers)")
    per_type = {name: [] for name in ("rop",) + INDICATORS}
    for rock in types:
        sel = np.array([x == rock for x in tab["rock"]])
        w = tab["dt"][sel]
        per_type["rop"].append(float(np.sum(tab["rop"][sel] * w) / np.sum(w)))
        for name in INDICATORS:
            per_type[name].append(float(np.sum(tab[name][sel] * w) / np.sum(w)))
    out = {"types": types, "per_type": per_type, "n_layers": int(len(tab["k"]))}
    r_u, r_l = per_type["rop"]
    for name in INDICATORS:
        out["rop"], out[name] = two_layer_mean(*per_type[name], r_u, r_l)
    return out


def first_harmonic(t: np.ndarray, V_b: np.ndarray, t_start: float, f_min: float = 1.0) -> float:
    """Frequency [Hz] of the largest spectral peak of V_b above f_min on t >= t_start.

    f_min = 1 Hz (chosen) excludes the torsional cycle (~0.3 Hz) and the layer passing
    frequency (~0.1 Hz), leaving the axial vibration of Sec. 4.3.2.1.  Uniform samples.
    """
    sel = t >= t_start
    v = V_b[sel] - V_b[sel].mean()
    dt = (t[sel][-1] - t[sel][0]) / (v.size - 1)
    f = np.fft.rfftfreq(v.size, dt)
    A = np.abs(np.fft.rfft(v * np.hanning(v.size)))
    m = f > f_min
    return float(f[m][np.argmax(A[m])])


def thesis_comparison(rows: list[tuple[str, float, float]]) -> str:
    """A printable table of (quantity, ours, thesis) with the relative difference."""
    lines = [f"{'quantity':<28}{'ours':>12}{'thesis':>12}{'diff':>9}"]
    for name, ours, theirs in rows:
        rel = (ours - theirs) / theirs if theirs else math.nan
        lines.append(f"{name:<28}{ours:>12.4g}{theirs:>12.4g}{rel:>+9.1%}")
    return "\n".join(lines)
