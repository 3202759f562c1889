"""Per-layer KPIs of a chapter-5 run through a layered formation (chapter 4, beyond the
thesis's chapter 5).

Which layer a sample belongs to.  Chapter 4 averages each indicator over the time
Delta t_k "needed for drilling through the k-th layer" (4.39-4.41), the time the bit's
lowest point U_b takes from the layer's top L_{k-1} to its bottom L_k (the layer index k*
of 4.8).  Here a sample belongs to the bed that holds the hole bottom, the deepest point
the bit has reached so far, B(t) = max_{s <= t} U_b(s): L_{k-1} <= B < L_k (layer 1 extends
upward, the last downward, as in drillcosim.fmus.bitrock.formation).  While the bit drills,
B = U_b and this is k* of (4.8); when the bit lifts off in bit bounce and its lowest point
rises back above L_{k-1}, the samples stay with bed k, which it is still drilling, so one
crossing makes one visit and the visit's time is the Delta t_k of (4.39).

The transition rule.  A bed counts only when its visit is complete: the hole bottom entered
it from above at or after t_start and left it below before the record ends (the bed the
run starts in and the one it ends in are left out, as in chapter 4's layer table).  Within
a complete visit no time is excluded after the boundary, for three reasons: (i) the
layered law (4.8-4.20) is continuous at the crossing (at Z_b = 0 in bed k the engaged
radius r_b is 0 and the law is bed k-1's, as just before), so there is no jump whose
transient a cut-off would remove; (ii) with beds as thin as the bit (H = b, the study's
formation) the bit is in transition (Z_b < b) during the whole of every bed, so a cut-off
of one transit b would leave nothing, and one of a blade period t_n = 2 pi / (n Omega_0)
would remove a few percent of each visit (2-8 % at 3-10 mm/s and 60 rpm) by a rule the
thesis does not have; (iii) whole visits keep
the identities of chapter 4: the mean ROP over a visit is H_k / Delta t_k, and the
time-weighted combination (4.39-4.40) of the per-layer means is the mean over the same
samples, so two layer types of equal thickness give the harmonic mean (4.42).  The sample
at which B first reaches L_{k-1} is the visit's first; a visit's time Delta t_k = t_{i1} -
t_{i0} is exact to one sample.

Indicators per layer: the chapter-5 KPIs of :func:`drillcosim.analysis.kpis.masked_kpis`
(ROP, depth of cut, efficiency 5.47, contact-force ratio 5.48, TOI ratio 5.49, MSE, mean
bit speed) over the layer's samples, plus the mean surface torque T_0 and the mean
hook-load.  Per rock type they are taken over the samples of all its complete beds
together (the time weights of 4.39).
"""
from __future__ import annotations

import numpy as np

from drillcosim.analysis.kpis import window
from drillcosim.analysis.operating_point import run_kpis_on
from drillcosim.cosim.records import RunResult
from drillcosim.fmus.bitrock.formation import Formation
from drillcosim.fmus.common.validation import ParameterError

LAYER_KPIS = ("rop", "doc", "efficiency", "contact_ratio", "toi_ratio", "mse", "omega_b",
              "t0_mean", "hook_load")
"""The indicators of each layer (module doc)."""
TYPE_NAMES = ("soft", "hard")
"""Names of the two rock types of an interbedded formation, in the order of
:func:`rock_types` (the softer first)."""


def hole_bottom_beds(U_b: np.ndarray, interfaces: np.ndarray) -> np.ndarray:
    """Bed index (1-based) of each sample: the bed holding the hole bottom max_{s<=t} U_b
    (module doc; layer 1 extends upward, the last bed downward)."""
    bottom = np.maximum.accumulate(np.asarray(U_b, dtype=float))
    K = interfaces.shape[0] - 1
    return np.clip(np.searchsorted(interfaces, bottom, side="right"), 1, K)


def complete_visits(t: np.ndarray, U_b: np.ndarray, interfaces: np.ndarray,
                    t_start: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(k, i0, i1): the beds k the hole bottom entered at or after t_start and left before
    the record's end, each visit the samples i0 <= i < i1 (module doc)."""
    beds = hole_bottom_beds(U_b, interfaces)
    first = np.flatnonzero(np.diff(beds)) + 1      # first sample in each newly entered bed
    i0, i1 = first[:-1], first[1:]
    keep = window(t, t_start)[i0]
    return beds[i0[keep]], i0[keep], i1[keep]


def _visits(result: RunResult, bitrock, t_start: float):
    """(formation, k, i0, i1) of the run's complete visits (:func:`complete_visits`)."""
    formation = Formation.from_params(bitrock)
    return (formation, *complete_visits(result.time, result.values["bha.U_b"],
                                        formation.interfaces, t_start))


def _indicators(result: RunResult, spans, a: float, hook_load) -> dict:
    """LAYER_KPIS over the samples of the index spans [(i0, i1), ...]; ``hook_load`` is a
    constant or a series on the record's grid."""
    mask = np.zeros(result.time.shape, bool)
    for i0, i1 in spans:
        mask[i0:i1] = True
    H = np.broadcast_to(np.asarray(hook_load, dtype=float), mask.shape)
    k = run_kpis_on(result, mask, a).as_dict()
    k.update(t0_mean=float(np.mean(result.values["pipe.T_0"][mask])),
             hook_load=float(np.mean(H[mask])))
    return k


def layer_table(result: RunResult, bitrock, t_start: float, hook_load) -> dict:
    """Per complete bed visit (module doc): k, t_in, dt [s], the bed's (epsilon, sigma, mu)
    and each of LAYER_KPIS, as arrays over the visits in the order drilled.

    ``bitrock``: the run's BitRockParams; ``hook_load``: the rig's hook-load [N], a constant
    (prescribed H_0) or a series on the record's time grid (a drawworks' H_0).
    """
    formation, ks, i0, i1 = _visits(result, bitrock, t_start)
    t = result.time
    rows = [_indicators(result, [(a0, a1)], bitrock.bit.a, hook_load) for a0, a1 in zip(i0, i1)]
    return {"k": ks, "t_in": t[i0], "dt": t[i1] - t[i0],
            "rock": [_rock(formation.layers[k - 1]) for k in ks],
            **{name: np.array([r[name] for r in rows]) for name in LAYER_KPIS}}


def _rock(layer) -> tuple:
    return (layer.epsilon, layer.sigma, layer.mu)


def rock_types(bitrock) -> list[tuple]:
    """The formation's distinct rocks (epsilon, sigma, mu), the softest first."""
    return sorted({_rock(x) for x in bitrock.layers})


def type_kpis(result: RunResult, bitrock, t_start: float, hook_load) -> dict:
    """LAYER_KPIS per rock type of an interbedded formation (two rocks), over the samples of
    all complete beds of that rock (module doc), as ``{f"{kpi}_{type}": value}`` with type in
    TYPE_NAMES, plus ``beds_<type>``, the number of complete beds; arguments as
    :func:`layer_table`.  A type without a complete bed gets NaN.  ParameterError if the
    formation has not exactly two rocks."""
    types = rock_types(bitrock)
    if len(types) != len(TYPE_NAMES):
        raise ParameterError(f"bitrock.layers holds {len(types)} distinct rocks; the layer "
                             f"KPIs by type need an interbedded formation of exactly "
                             f"{len(TYPE_NAMES)}")
    formation, ks, i0, i1 = _visits(result, bitrock, t_start)
    out = {}
    for name, rock in zip(TYPE_NAMES, types):
        spans = [(a0, a1) for k, a0, a1 in zip(ks, i0, i1) if _rock(formation.layers[k - 1]) == rock]
        k = (_indicators(result, spans, bitrock.bit.a, hook_load) if spans
             else dict.fromkeys(LAYER_KPIS, np.nan))
        out.update({f"{kpi}_{name}": float(k[kpi]) for kpi in LAYER_KPIS})
        out[f"beds_{name}"] = float(len(spans))
    return out


TYPE_KPI_NAMES = tuple(f"{kpi}_{name}" for name in TYPE_NAMES for kpi in LAYER_KPIS) + tuple(
    f"beds_{name}" for name in TYPE_NAMES)
"""The columns of :func:`type_kpis` (a chapter-5 study's optional KPIs)."""
