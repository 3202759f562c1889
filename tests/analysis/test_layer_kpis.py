"""Per-layer KPIs (drillcosim.analysis.layer_kpis): on a synthetic record whose every signal
is constant within each rock type the answer is known exactly, and on a monolithic run
through the interbedded formation each bed's ROP times its time is the bed's thickness."""
import math

import numpy as np
import pytest

from drillcosim.analysis.layer_kpis import (LAYER_KPIS, TYPE_NAMES, layer_table, rock_types,
                                            type_kpis)
from drillcosim.cosim.records import RunResult
from drillcosim.fmus.common.validation import ParameterError
from drillcosim.presets import chapter5
from drillcosim.solvers.chapter5 import initial_model, simulate

STEP = 1e-3
# per rock type (soft, hard): the constant value of each signal of the synthetic record
SPEED = (8e-3, 3e-3)                 # V_b [m/s]
SIGNALS = {"bitrock.T_c": (3000.0, 2000.0), "bha.T_f": (1000.0, 2500.0),
           "bitrock.W_c": (40e3, 20e3), "bha.W_f": (110e3, 140e3), "bitrock.d": (8e-4, 3e-4),
           "bha.Omega_b": (6.0, 6.5), "pipe.T_L": (4000.0, 4500.0), "pipe.T_0": (9e3, 11e3)}
HOOK = (300e3, 310e3)                # a drawworks-like hook-load series [N]


def _synthetic(bitrock, t_end=45.0, bounce_bed=4):
    """A record drilling at SPEED per rock type, the other signals constant per type, and a
    bit bounce just after the hole bottom enters bed ``bounce_bed``: the bit's lowest point
    rises 2 mm, back above the bed's top, for 50 samples while it keeps drilling that bed.

    Returns (result, hook-load series, expected type index per sample (0 soft, 1 hard; the
    bed from the hole bottom by floor division, written apart from the module's search),
    bed index per sample)."""
    H = bitrock.layers[0].thickness
    # bed 1 is soft, bed 2 hard, ... (presets.interbedded_layers); types sorted softest first
    assert rock_types(bitrock) == [(150e6, 150e6, 0.75), (200e6, 200e6, 1.0)]
    n = round(t_end / STEP) + 1
    bottom, bed = np.empty(n), np.empty(n, int)
    x = 0.0
    for i in range(n):
        bottom[i], bed[i] = x, int(x // H) + 1
        x += STEP * SPEED[1 - bed[i] % 2]
    kind = 1 - bed % 2
    U_b = bottom.copy()
    entry = int(np.flatnonzero(bed == bounce_bed)[0])
    U_b[entry + 1:entry + 51] -= 2e-3
    values = {"bha.U_b": U_b, "bha.V_b": np.take(SPEED, kind)}
    values.update({name: np.take(v, kind) for name, v in SIGNALS.items()})
    t = np.arange(n) * STEP
    return RunResult(time=t, values=values), np.take(HOOK, kind), kind, bed


def _expected(kind, a):
    """The KPIs of the constant signals of one rock type (chapter-5 definitions)."""
    v = {name: vals[kind] for name, vals in SIGNALS.items()}
    Tc, Tf, Wc, Wf = v["bitrock.T_c"], v["bha.T_f"], v["bitrock.W_c"], v["bha.W_f"]
    return dict(rop=SPEED[kind], doc=v["bitrock.d"], efficiency=Tc / (Tc + Tf),
                contact_ratio=Wf / (Wc + Wf), toi_ratio=0.0,
                mse=(Tc + Tf) * v["bha.Omega_b"] / (math.pi * a * a * SPEED[kind]),
                omega_b=v["bha.Omega_b"], t0_mean=v["pipe.T_0"], hook_load=HOOK[kind])


def test_synthetic_two_layer_record():
    bitrock = chapter5(interbedded=True).bitrock
    a, H = bitrock.bit.a, bitrock.layers[0].thickness
    t_start = 5.0
    result, hook, kind, bed = _synthetic(bitrock)
    got = type_kpis(result, bitrock, t_start, hook)
    # complete beds, counted apart: entered at or after t_start, left before the end
    entered = {int(b): result.time[np.argmax(bed == b)] for b in np.unique(bed)}
    complete = [b for b, t_in in entered.items() if t_in >= t_start and b < bed[-1]]
    assert len(complete) >= 4
    for j, name in enumerate(TYPE_NAMES):
        want = _expected(j, a)
        for kpi in LAYER_KPIS:
            # the signals are constant per type: any sample given to the wrong bed (the
            # bounce, the crossing sample) moves the mean by a share of the other type's
            # value, far above this round-off bound of a mean over ~10^4 samples
            assert got[f"{kpi}_{name}"] == pytest.approx(want[kpi], rel=1e-12, abs=1e-12), kpi
        assert got[f"beds_{name}"] == sum(1 - b % 2 == j for b in complete)
    table = layer_table(result, bitrock, t_start, hook)
    assert list(table["k"]) == complete
    # each bed's time is its thickness over its speed, to one sample (module doc)
    speed = np.array([SPEED[kind[np.argmax(bed == b)]] for b in complete])
    assert np.all(np.abs(table["dt"] - H / speed) <= STEP * (1 + 1e-9))
    # two types of equal thickness: the ROP over a soft and a hard bed together is the
    # harmonic mean (4.42) of the two, to the one-sample accuracy of each bed's time
    pair = 2 * H / np.sum(table["dt"][:2])
    assert pair == pytest.approx(2 * SPEED[0] * SPEED[1] / (SPEED[0] + SPEED[1]),
                                 rel=2 * STEP / table["dt"][:2].min())


def test_bounce_samples_stay_with_the_bed_being_drilled():
    """Taking the bed from U_b itself, the bounce's 50 samples would fall back into the soft
    bed above: the soft type's mean ROP would move off SPEED[0]."""
    bitrock = chapter5(interbedded=True).bitrock
    result, hook, kind, bed = _synthetic(bitrock, bounce_bed=4)
    soft = type_kpis(result, bitrock, 0.0, hook)["rop_soft"]
    assert soft == pytest.approx(SPEED[0], rel=1e-12)


def test_monolithic_run_bed_rop_times_time_is_thickness():
    """BM at 39.6 kN, 120 rpm through Table 4.1 beds of H = b (valid, no bounce: checked).
    Over a visit the samples' sum of V_b dt differs from the drilled thickness H only by the
    crossing samples: |rop_k dt_k - H| <= 2 dt max V_b (bound written before the run)."""
    s = chapter5(model="BM", H_0=39.6e3, rpm=120.0, interbedded=True)
    r = simulate(initial_model(s), 30.0)
    assert r.ok and r.valid and r.metadata["bounce_steps"] == 0
    H = s.bitrock.layers[0].thickness
    table = layer_table(r, s.bitrock, 0.0, s.rig.H_0)
    assert len(table["k"]) >= 2
    bound = 2 * s.pipe.dt * r.values["bha.V_b"].max()
    assert np.all(np.abs(table["rop"] * table["dt"] - H) <= bound)
    kinds = type_kpis(r, s.bitrock, 0.0, s.rig.H_0)
    # the harder rock drills slower at the same weight (3.26)
    assert kinds["rop_hard"] < kinds["rop_soft"]
    assert kinds["hook_load_soft"] == kinds["hook_load_hard"] == s.rig.H_0


def test_homogeneous_rock_is_refused():
    with pytest.raises(ParameterError, match="bitrock.layers holds 1 distinct rocks"):
        type_kpis(None, chapter5().bitrock, 0.0, 0.0)


def test_study_row_holds_the_layer_kpis():
    """A chapter-5 study run through the interbedded formation stores type_kpis' values
    (the runner's path), the same numbers as computed from the solver's record directly."""
    from drillcosim.analysis.layer_kpis import TYPE_KPI_NAMES
    from drillcosim.studies.runner import execute
    from drillcosim.studies.spec import parse_spec

    spec = parse_spec(dict(name="layers", family="chapter5", kpis=["rop", *TYPE_KPI_NAMES],
                           fixed={"interbedded": True, "model": "BM", "H_0": 39.6e3,
                                  "rpm": 120.0},
                           run={"t_end": 30.0, "t_start": 10.0}))
    row = execute(spec.tasks()[0])[0]
    s = spec.tasks()[0].system
    want = type_kpis(simulate(initial_model(s), 30.0), s.bitrock, 10.0, s.rig.H_0)
    assert row["beds_soft"] >= 1 and row["beds_hard"] >= 1
    for name in TYPE_KPI_NAMES:
        assert row[name] == want[name], name
