"""The chapter-5 calibration driver on reduced grids: it runs every candidate's three studies
on Dask, keeps them in stores and ranks a deliberately bad candidate below the chosen one."""
import pandas as pd
import pytest
from dask.distributed import Client, LocalCluster

from drillcosim.fmus.common.validation import ParameterError
from drillcosim.presets import chapter5
from drillcosim.studies import calibration as cal
from drillcosim.studies.store import Store


def test_reduced_calibration_ranks_the_bad_candidate_last(tmp_path):
    """Bad: damping k_a = k_t = 0.05 1/s and mu = 0.3, where the nominal BM already bounces
    (bench/calibrate_chapter5.py): no statement can hold there."""
    chosen, bad = cal.candidate(), cal.candidate(k_a=0.05, k_t=0.05, mu=0.3)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        rank = cal.run_calibration(tmp_path, [bad, chosen], client=client, refine_best=False,
                                   reduced=True, log=lambda _: None)
    order = list(rank["candidate"])
    assert order.index(cal.name(chosen)) < order.index(cal.name(bad))
    assert rank.set_index("candidate").loc[cal.name(chosen), "holds"] > \
        rank.set_index("candidate").loc[cal.name(bad), "holds"]
    # every run kept: 16 + 4 + 6 reduced runs per candidate
    for c in (chosen, bad):
        n = sum(len(Store(tmp_path / cal.name(c) / g).keys()) for g in cal.GRIDS)
        assert n == 26
    scores = pd.read_csv(tmp_path / "scores.csv", index_col=0)
    assert scores.shape[1] == 2 and (tmp_path / "calibration.md").exists()


def test_courant_keyword():
    """courant scales the cut-surface cells (Courant number ~ courant at every speed)."""
    for rpm in (30.0, 60.0, 120.0):
        n_1 = chapter5(rpm=rpm).bitrock.n_theta
        assert chapter5(rpm=rpm, courant=1.0).bitrock.n_theta == n_1
        assert chapter5(rpm=rpm, courant=0.12).bitrock.n_theta == max(2, round(0.12 * n_1))
    with pytest.raises(ParameterError, match="courant"):
        chapter5(courant=1.5)


def test_candidate_names_the_dimension():
    with pytest.raises(ParameterError, match="calibration dimension"):
        cal.candidate(k_b=1.0)
    assert cal.name(cal.candidate()) == "defaults"
    assert cal.name(cal.candidate(courant=0.12, mu=0.6)) == "C0.12_mu0.6"


def test_initial_perturbation_reaches_the_model():
    """dV_b, fixed in a calibration spec, reaches the monolithic start (initial_model): two
    runs differing only in dV_b differ at t = 0 in V_b by the difference.  Bound (set before
    running): V_b(0) = V_0 + dV_b, one rounding of numbers below 0.02 m/s each, so 1e-15 m/s
    is ~100 ulp of margin."""
    from drillcosim.studies.runner import _chapter5_result

    v0 = {}
    for d in (1e-4, 1e-2, -1e-3):
        spec = cal.specs(cal.candidate(dV_b=d, t_end=0.01, t_start=0.0), reduced=True)["robustness"]
        task = spec.tasks()[0]
        assert task.settings["dV_b"] == d
        r = _chapter5_result(task)
        assert r.time[0] == 0.0
        v0[d] = r.values["bha.V_b"][0]
    assert abs((v0[1e-2] - v0[1e-4]) - (1e-2 - 1e-4)) < 1e-15
    assert abs((v0[-1e-3] - v0[1e-4]) - (-1e-3 - 1e-4)) < 1e-15
    with pytest.raises(ParameterError, match="run.dV_b"):
        cal.specs(cal.candidate(dV_b=2.0), reduced=True)


def test_calibration_keyword_of_the_preset():
    """chapter5(calibration="statements") sets k_a, k_t and the uniform rock's mu and
    nothing else; the interbedded formation keeps Table 4.1's mu; a bad name is refused."""
    import dataclasses

    from drillcosim.presets import CALIBRATIONS

    c, base = CALIBRATIONS["statements"], chapter5()
    s = chapter5(calibration="statements")
    assert (s.pipe.k_a, s.pipe.k_t, s.bitrock.layers[0].mu) == (c["k_a"], c["k_t"], c["mu"])
    assert dataclasses.replace(s.pipe, k_a=base.pipe.k_a, k_t=base.pipe.k_t) == base.pipe
    assert dataclasses.replace(s.bitrock.layers[0], mu=base.bitrock.layers[0].mu) == \
        base.bitrock.layers[0]
    assert chapter5(interbedded=True, calibration="statements").bitrock.layers == \
        chapter5(interbedded=True).bitrock.layers
    with pytest.raises(ParameterError, match="calibration"):
        chapter5(calibration="best")
