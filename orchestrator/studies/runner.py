"""Running a study on Dask distributed: one task per run, results written as they finish.

:func:`execute` is the task: a pure function of its :class:`RunTask` (the runs draw no
random numbers; the initial perturbations are fixed by the solvers), returning the
store row and the kept time series.  :func:`run_study` submits the runs missing from
the store to a Dask cluster (a LocalCluster by default, or the scheduler at
``scheduler``) and writes each result as it arrives, so a study killed at any moment
restarts where it stopped; a task lost with its worker is recomputed by Dask, and one
that cannot be computed is counted as failed and left out of the store, so the next
start retries it.
"""
from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import math
import time

import numpy as np
import pandas as pd

from drillcosim.fmus.common.validation import ParameterError
from drillcosim.studies.spec import KPI_NAMES, KPI_OPTIONAL, RunTask, StudySpec
from drillcosim.studies.store import Store
from drillcosim.systems.rig import OUTPUTS as RIG_OUTPUTS

LUMPED_SERIES = ("t", "U_b", "V_b", "Omega_b", "W_c", "T_c", "W_f", "T_f", "d_n", "k", "T_L",
                 "W_L")
DISTRIBUTED_SERIES = ("bha.V_b", "bha.Omega_b", "bha.W_f", "bha.T_f", "bitrock.d",
                      "bitrock.W_c", "bitrock.T_c", "pipe.T_L", "pipe.W_L", "pipe.T_0")
TOPDRIVE_SERIES = RIG_OUTPUTS["topdrive"]
"""Kept besides DISTRIBUTED_SERIES in a run with a top drive: its speed Omega_0, motor
torque T_m and saturated flag."""


def _nan_kpis(family: str) -> dict:
    return {k: math.nan for k in KPI_NAMES[family] + KPI_OPTIONAL[family]}


def rig_loads(result, system, t_start: float) -> dict:
    """``t0_mean``: the mean surface torque T_0 over t >= t_start [N m]; ``hook_load``: the
    rig's hook-load H_0 [N] (prescribed: with a surveyed pipe the whole hook-load of the
    operating point, :func:`drillcosim.systems.chapter5.pipe_start`)."""
    from drillcosim.analysis.kpis import window
    from drillcosim.solvers.steady_state import steady_state
    from drillcosim.systems.chapter5 import pipe_start

    ss = steady_state(system.pipe, system.bha, system.bitrock, system.rig)
    T_0 = result.values["pipe.T_0"][window(result.time, t_start)]
    return dict(t0_mean=float(np.mean(T_0)), hook_load=pipe_start(system, ss)[0])


def _lumped_row(r) -> dict:
    """Status, message, validity (the solver's :func:`~drillcosim.cosim.records.run_validity`)
    and counters of a lumped run."""
    message = r.message if r.valid or not r.ok else f"{r.message}; {r.verdict}"
    return dict(status="ok" if r.ok else "stopped", message=message, valid=r.valid,
                bounce_steps=r.bounce_steps, backward_steps=r.backward_steps)


def _chapter2(task: RunTask):
    from drillcosim.solvers.lumped import simulate
    from drillcosim.analysis.lumped_kpis import cycle_kpis

    s = task.settings
    r = simulate(task.system, s["t_end"], dt=s["dt"])
    row = _lumped_row(r)
    kpis = _nan_kpis("chapter2")
    if r.ok:
        k = cycle_kpis(r, s["t_start"])
        kpis.update({name: float(getattr(k, name)) for name in kpis})
    return row, kpis, r.record, "t"


def _chapter4(task: RunTask):
    from drillcosim.solvers.lumped import nominal_state, simulate
    from drillcosim.analysis.lumped_kpis import interbedded_kpis

    s, system = task.settings, task.system
    V_0 = nominal_state(system).V_0
    r = simulate(system, s["t_end"], dt=s["dt"], U_b_start=-s["settle"] * V_0,
                 backward=s["backward"])
    row = _lumped_row(r)
    kpis = _nan_kpis("chapter4")
    try:
        k = interbedded_kpis(r)
    except ParameterError as err:        # fewer than two complete layer types
        row["message"] += f"; no layer KPIs: {err}"
        row["valid"] = False
        return row, kpis, r.record, "t"
    soft, hard = (0, 1) if k["types"][0][0] < k["types"][1][0] else (1, 0)
    kpis.update(rop=k["rop"], efficiency=k["eta"], n_layers=float(k["n_layers"]),
                rop_soft=k["per_type"]["rop"][soft], rop_hard=k["per_type"]["rop"][hard],
                efficiency_soft=k["per_type"]["eta"][soft],
                efficiency_hard=k["per_type"]["eta"][hard],
                **{name: k[name] for name in ("E", "S", "Tf_ratio", "P_f", "Wc_ratio", "Wf_ratio")})
    return row, kpis, r.record, "t"


def _topdrive(settings: dict) -> dict | None:
    """The TopDrive values of a run's ``topdrive`` setting: None for the prescribed speed."""
    controller = settings.get("topdrive", "prescribed")
    return None if controller == "prescribed" else {"controller": controller}


def _chapter5_result(task: RunTask):
    s = task.settings
    topdrive = _topdrive(s)
    start = {"dV_b": s["dV_b"]} if "dV_b" in s else {}   # absent: the solvers' default
    if task.solver == "monolithic":
        from drillcosim.solvers.chapter5 import initial_model, simulate
        return simulate(initial_model(task.system, topdrive=topdrive, **start), s["t_end"],
                        s["dt_out"])
    from drillcosim.systems.chapter5 import OUTPUTS, system_description
    from drillcosim.cosim.master import simulate
    from drillcosim.cosim.system import parse_system

    if task.fmu_dir is None:
        raise ParameterError("solver = 'cosim' needs the FMU folder (run_study builds it)")
    desc = system_description(task.system, task.fmu_dir, s["t_end"],
                              outputs=OUTPUTS + ("bitrock.bounce_steps",), topdrive=topdrive,
                              bha=s.get("bha", "ast"), **start)
    r = simulate(parse_system(desc))
    # the counts the monolithic solver reports: steps in bit bounce (the bit-rock FMU's
    # counter, of its internal steps dt = the pipe's step) and steps ending with the bit
    # turning backwards (recorded every macro step)
    bounce = r.values.pop("bitrock.bounce_steps")
    r.metadata.update(bounce_steps=int(bounce[-1]) if bounce.size else 0,
                      backward_steps=int(np.sum(r.values["bha.Omega_b"][1:] < 0.0)),
                      steps=round((r.time[-1] - r.time[0]) / task.system.pipe.dt))
    return r


def _chapter5(task: RunTask):
    from drillcosim.analysis.layer_kpis import TYPE_NAMES, rock_types, type_kpis
    from drillcosim.analysis.operating_point import run_kpis, stick_fraction
    from drillcosim.analysis.torsional import torsional_kpis

    r = _chapter5_result(task)
    bounce = int(r.metadata.get("bounce_steps", 0))
    backward = int(r.metadata.get("backward_steps", 0))
    row = dict(status=r.status, message=r.message, valid=r.valid, bounce_steps=bounce,
               backward_steps=backward, bounce_share=r.bounce_share)
    kpis = _nan_kpis("chapter5")
    if r.ok:
        k = run_kpis(r, task.system.bitrock.bit.a, task.settings["t_start"])
        t_start = task.settings["t_start"]
        loads = rig_loads(r, task.system, t_start)
        kpis.update(k.as_dict(), stick_fraction=stick_fraction(r, t_start),
                    **torsional_kpis(r, task.system.rig.Omega_0, t_start), **loads)
        if len(rock_types(task.system.bitrock)) == len(TYPE_NAMES):
            kpis.update(type_kpis(r, task.system.bitrock, t_start, loads["hook_load"]))
    if (bounce or backward) and r.ok:
        row["message"] = r.verdict
    record = {"t": r.time, **{name: r.values[name] for name in DISTRIBUTED_SERIES
                              + TOPDRIVE_SERIES if name in r.values}}
    return row, kpis, record, "t"


_FAMILY = {"chapter2": _chapter2, "chapter4": _chapter4, "chapter5": _chapter5}


def execute(task: RunTask) -> tuple[dict, pd.DataFrame | None]:
    """Run one task: (store row, kept time series or None).

    The row holds the key, the grid point, the full parameter set (JSON), status,
    message, ``valid`` (:func:`drillcosim.cosim.records.run_validity`: completed with no
    step turning backwards; bit bounce is modelled and counted in ``bounce_steps``,
    ``bounce_share``, and backward rotation in ``backward_steps``; a run that raised
    has status "error" and the exception as message), the selected
    KPIs (NaN when the run did not give them) and the wall time.
    """
    t0 = time.perf_counter()
    try:
        row, kpis, record, t_name = _FAMILY[task.family](task)
    except Exception as err:       # a run that raises is stored as such, not retried
        row, kpis, record, t_name = (dict(status="error", message=f"{type(err).__name__}: {err}",
                                          valid=False), _nan_kpis(task.family), None, "t")
    out = dict(key=task.key, index=task.index, family=task.family, solver=task.solver,
               point=json.dumps(task.point, sort_keys=True),
               params=json.dumps(dict(system=dataclasses.asdict(task.system),
                                      settings=task.settings), sort_keys=True, default=repr),
               bounce_steps=row.pop("bounce_steps", 0),
               backward_steps=row.pop("backward_steps", 0),
               bounce_share=row.pop("bounce_share", 0.0), **row,
               **{k: float(kpis[k]) for k in task.kpis})
    out["wall_s"] = time.perf_counter() - t0
    series = None
    if task.series_every is not None and record is not None:
        names = (LUMPED_SERIES if task.family != "chapter5"
                 else ("t",) + DISTRIBUTED_SERIES + TOPDRIVE_SERIES)
        t = np.asarray(record[t_name])
        step = max(1, round(task.series_every / (t[1] - t[0]))) if t.size > 1 else 1
        series = pd.DataFrame({n: np.asarray(record[n])[::step] for n in names if n in record})
    return out, series


def _client(scheduler: str | None, n_workers: int | None, processes: bool):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=processes,
                           dashboard_address=":0")
    return Client(cluster), cluster


def _closed_comm(record: logging.LogRecord) -> bool:
    """Whether a log record reports a connection closed under it (Dask's CommClosedError,
    tornado's StreamClosedError, anywhere in the exception chain or in the message)."""
    names = ("CommClosedError", "StreamClosedError")
    err = record.exc_info[1] if record.exc_info else None
    while err is not None:
        if type(err).__name__ in names:
            return True
        err = err.__cause__ or err.__context__
    text = record.getMessage()
    return any(n in text for n in names) or "Stream is closed" in text


_NOISY = ("distributed", "tornado", "asyncio")


@contextlib.contextmanager
def _quiet_closed_comms():
    """Drop the closed-connection records of an orderly shutdown, and only those.

    Closing the client and the cluster races with the connections they are closing
    (heartbeats, the scheduler's report stream); Dask then logs CommClosedError
    tracebacks although every result is stored.  Other records pass unchanged.
    """
    keep = logging.Filter()
    keep.filter = lambda record: not _closed_comm(record)
    # Dask configures handlers on several of its loggers (distributed.client has its own)
    handlers = set(logging.root.handlers) | ({logging.lastResort} - {None})
    for name, logger in logging.root.manager.loggerDict.items():
        if isinstance(logger, logging.Logger) and name.split(".")[0] in _NOISY:
            handlers.update(logger.handlers)
    for h in handlers:
        h.addFilter(keep)
    try:
        yield
    finally:
        for h in handlers:
            h.removeFilter(keep)


def _shutdown(client, cluster) -> None:
    """Close the client, then the LocalCluster it was started with (if any), silently."""
    with _quiet_closed_comms():
        client.close()
        if cluster is not None:
            cluster.close()


def _build_fmus(store: Store) -> str:
    from drillcosim.cosim.build import build_all

    fmu_dir = store.path / "fmus"
    if not all((fmu_dir / f).exists() for f in ("DrillPipe.fmu", "BitRock.fmu", "BhaAst.fmu")):
        build_all(fmu_dir)
    return str(fmu_dir)


def _failed(row: dict) -> bool:
    """A run that did not complete: it raised (status "error") or stopped early."""
    return row.get("status") != "ok"


def run_study(spec: StudySpec, store_path, scheduler: str | None = None,
              n_workers: int | None = None, client=None, processes: bool = True,
              progress: bool = True) -> dict:
    """Run the grid points of ``spec`` missing from the store at ``store_path``.

    The cluster: ``client`` if given, else the scheduler at ``scheduler``, else a new
    LocalCluster of ``n_workers`` single-threaded workers (processes unless
    ``processes=False``).  Every run's row (and series) is written atomically as soon as
    it returns.  Returns counts over the study's runs: "total", "done_before", "ran" (now),
    "failed" (runs that raised or stopped early, stored before or now, plus runs whose
    task could not be computed, e.g. its workers kept dying: those are not stored and
    are retried on the next start), "invalid" (stored runs not valid: failed, stopped,
    backward rotation) and "wall_s".
    """
    store = Store(store_path)
    store.write_spec(spec)
    fmu_dir = _build_fmus(store) if spec.solver == "cosim" else None
    tasks = spec.tasks(fmu_dir)
    keys = {t.key for t in tasks}
    done = store.keys() & keys
    pending, seen = [], set(done)
    for t in tasks:
        if t.key not in seen:
            seen.add(t.key)
            pending.append(t)
    before = store.read_runs()
    if not before.empty:
        before = before[before["key"].isin(done)]
    counts = dict(total=len(keys), done_before=len(done), ran=0,
                  failed=int((before["status"] != "ok").sum()) if len(before) else 0,
                  invalid=int((~before["valid"].astype(bool)).sum()) if len(before) else 0,
                  wall_s=0.0)
    if not pending:
        return counts
    from dask.distributed import as_completed
    from tqdm import tqdm

    created = client is None
    if created:
        client, cluster = _client(scheduler, n_workers, processes)
    t0 = time.perf_counter()
    try:
        futures = [client.submit(execute, t, key=f"run-{t.key}", pure=True) for t in pending]
        bar = tqdm(total=counts["total"], initial=counts["done_before"], unit="run",
                   desc=spec.name, disable=not progress)
        for fut in as_completed(futures):
            try:
                row, series = fut.result()
            except Exception as err:      # not computed (e.g. KilledWorker): retried next start
                counts["failed"] += 1
                bar.write(f"{spec.name}: run {fut.key} not computed: {type(err).__name__}: {err}")
            else:
                store.write_run(row, series)
                counts["ran"] += 1
                counts["failed"] += _failed(row)
                counts["invalid"] += not row["valid"]
            bar.update(1)
            fut.release()
        bar.close()
    finally:
        if created:
            _shutdown(client, cluster)
    counts["wall_s"] = time.perf_counter() - t0
    return counts
