"""Soak bench: long drilling at the chapter-5 nominal point (AST), monolithic and co-simulated.

Each solver runs in its own process (so each peak RSS is its own) for ``--t-end`` seconds
of simulated time (default 10^4 s):

- monolithic: drillcosim.simulate_chapter5 recording every ``--dt-out`` (default 10 ms;
  its record is in memory, ``t_end / dt_out`` rows);
- co-simulation: the three FMUs by the master at macro step = PDE step, the record
  streamed to a temporary folder (every macro step) and read back row group by row group,
  every ``--stride``-th row kept (default 10, i.e. 10 ms like the monolithic record).

Prints, per solver, the KPIs (5.47-5.49, MSE) of the first half (from T_START = 40 s, after
the transient) and of the second half, their relative differences (goal: within 1%), the
run's status and verdict, wall time and peak RSS (goal: bounded, not growing with t_end;
for the co-simulation also at the end of the run, before the record is read back).
Run: python3 bench/soak.py [--t-end 10000] [--only monolithic|cosim]
(the co-simulation of 10^4 s takes about half an hour on a quiet machine).
"""
from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import drillcosim as dc
from drillcosim.analysis.operating_point import T_START

_KPI_INPUTS = ("bha.V_b", "bha.Omega_b", "bitrock.d", "bitrock.W_c", "bha.W_f", "bitrock.T_c",
               "bha.T_f", "pipe.T_L")


def _halves(time_: np.ndarray, values: dict, t_end: float, a: float) -> tuple:
    """KPIs over [T_START, t_end / 2) and [t_end / 2, t_end]."""
    mid = 0.5 * t_end
    out = []
    for keep in (time_ < mid, time_ >= mid):
        part = dc.RunResult(time_[keep], {k: v[keep] for k, v in values.items()})
        out.append(dc.run_kpis(part, a, T_START if keep[0] else mid))
    return tuple(out)


def _monolithic(t_end: float, dt_out: float) -> tuple:
    system = dc.chapter5(model="AST")
    run = dc.simulate_chapter5(system, t_end, dt_out)
    return run, _halves(run.time, run.values, t_end, system.bitrock.bit.a)


def _decimated(folder: Path, stride: int) -> tuple[np.ndarray, dict]:
    """Every ``stride``-th row of the KPI inputs, read one row group at a time."""
    import pyarrow.parquet as pq

    source = pq.ParquetFile(folder / "results.parquet")
    parts: dict[str, list] = {name: [] for name in ("time", *_KPI_INPUTS)}
    offset = 0
    for i in range(source.num_row_groups):
        group = source.read_row_group(i, columns=list(parts))
        pick = np.arange((-offset) % stride, group.num_rows, stride)
        for name in parts:
            parts[name].append(group.column(name).to_numpy()[pick])
        offset += group.num_rows
    columns = {name: np.concatenate(chunks) for name, chunks in parts.items()}
    return columns.pop("time"), columns


def _cosim(t_end: float, stride: int) -> tuple:
    system = dc.chapter5(model="AST")
    with tempfile.TemporaryDirectory(prefix="drillcosim_soak_") as tmp:
        tmp = Path(tmp)
        dc.build_fmus(tmp / "fmus")
        path = dc.write_system_file(dc.system_description(system, tmp / "fmus", t_end),
                                    tmp / "system.toml")
        run = dc.cosimulate(path, out_dir=tmp / "out")
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"cosim: peak RSS {peak:.0f} MB at the end of the run (before the analysis)")
        time_, values = _decimated(tmp / "out", stride)
    return run, _halves(time_, values, t_end, system.bitrock.bit.a)


def _report(name: str, run, halves, wall: float) -> None:
    first, second = (h.as_dict() for h in halves)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{name}: status {run.status}, {run.verdict}; {run.rows} rows, wall {wall:.0f} s, "
          f"peak RSS {peak:.0f} MB")
    worst = 0.0
    for key in first:
        rel = (second[key] - first[key]) / abs(first[key]) if first[key] else float("nan")
        worst = max(worst, abs(rel))
        print(f"  {key:<14} first half {first[key]:<12.6g} second half {second[key]:<12.6g} "
              f"difference {rel:+.3%}")
    print(f"  largest difference {worst:.3%} (goal: within 1%)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-end", type=float, default=1e4, help="simulated time [s]")
    parser.add_argument("--dt-out", type=float, default=0.01, help="monolithic record step [s]")
    parser.add_argument("--stride", type=int, default=10, help="co-simulation rows kept: every n-th")
    parser.add_argument("--only", choices=("monolithic", "cosim"), default=None)
    args = parser.parse_args()
    if args.only is None:
        for part in ("monolithic", "cosim"):
            subprocess.run([sys.executable, __file__, "--only", part, "--t-end", str(args.t_end),
                            "--dt-out", str(args.dt_out), "--stride", str(args.stride)], check=True)
        return
    t0 = time.perf_counter()
    if args.only == "monolithic":
        run, halves = _monolithic(args.t_end, args.dt_out)
    else:
        run, halves = _cosim(args.t_end, args.stride)
    _report(args.only, run, halves, time.perf_counter() - t0)


if __name__ == "__main__":
    main()
