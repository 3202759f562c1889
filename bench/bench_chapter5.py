"""Speed of the chapter-5 solvers, ratios from one run (the machine is shared and noisy).

Prints the simulated-time / wall-time ratio of
- the monolithic solver at L = 1000 m on the default grid (dt = 1 ms; goal >= 1500), and
  with a SoftTorque top drive in its loop (goal >= 1000),
- the co-simulation of the three FMUs by the project's master at macro step = PDE step
  (goal >= 30) and at 10 x the PDE step, and with a TopDrive in the loop (four FMUs)
  against the three FMUs in the same call (goal: >= 0.75 of their speed),
and the per-step cost split of the co-simulation: time inside doStep (kernels, adapters,
pythonfmu) against the FMI get/set calls and the master's own loop, per component for
the four and three FMUs.
Run: python3 bench/bench_chapter5.py   (about 30 s; FMUs are built into a temp folder)
     python3 bench/bench_chapter5.py --topdrive   the last block only
     python3 bench/bench_chapter5.py --against DIR   the monolithic solver and the
     co-simulation of three and four FMUs, BM and AST, against the source tree DIR,
     interleaved (bench/against.py)
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from drillcosim.cosim.build import build_all
from drillcosim.solvers.chapter5 import initial_model, simulate
from drillcosim.systems.chapter5 import system_description
from drillcosim.cosim.master import format_timing, simulate as cosimulate
from drillcosim.presets import chapter5
from drillcosim.cosim.system import parse_system


PAIRS = 5   # chosen: alternating 3- / 4-FMU runs per model (about 10 s on a quiet machine)


def monolithic_ratio(model: str, t_end: float = 100.0, topdrive=None) -> float:
    system = chapter5(model=model)
    simulate(initial_model(system, topdrive=topdrive), 0.01)   # compile / load the cache
    model_state = initial_model(system, topdrive=topdrive)
    t0 = time.perf_counter()
    simulate(model_state, t_end, 0.01)
    return t_end / (time.perf_counter() - t0)


def comparison_cases() -> dict:
    """As bench/against.py runs them: the monolithic solver at the nominal point, 60 s
    recorded every 10 ms, BM and AST; the co-simulation at macro step 1 ms, 5 s, of the
    three FMUs and with the stiff TopDrive (four FMUs), BM and AST, with the FMUs this
    tree builds (into a temporary folder, on the first call)."""
    def run(model):
        def go(warm_up: bool):
            system = chapter5(model=model)
            t_end = 0.01 if warm_up else 60.0
            state = initial_model(system)
            t0 = time.perf_counter()
            r = simulate(state, t_end, 0.01)
            return t_end, time.perf_counter() - t0, r.status
        return go

    folder = []   # the temporary folder of the FMUs, made on the first co-simulation

    def cosim(model, topdrive):
        def go(warm_up: bool):
            if not folder:
                folder.append(tempfile.TemporaryDirectory())
                build_all(Path(folder[0].name))
            t_end = 0.01 if warm_up else 5.0
            ratio, timing = cosim_ratio(Path(folder[0].name), model, 1e-3, t_end, topdrive)
            return t_end, timing["total"], "ok"
        return go
    cases = {f"chapter5 {model}": run(model) for model in ("BM", "AST")}
    for model in ("BM", "AST"):
        cases[f"cosim 3 FMUs {model}"] = cosim(model, None)
        cases[f"cosim 4 FMUs {model}"] = cosim(model, {})
    return cases


def cosim_ratio(fmu_dir: Path, model: str, macro: float, t_end: float, topdrive=None):
    data = system_description(chapter5(model=model), fmu_dir, t_end, macro_step=macro,
                              topdrive=topdrive)
    result = cosimulate(parse_system(data))
    assert result.ok, result.message
    return t_end / result.timing["total"], result.timing


def main() -> None:
    print("monolithic solver, L = 1000 m, dt = 1 ms (goal >= 1500):")
    for model in ("BM", "AST"):
        print(f"  {model}: simulated/wall = {monolithic_ratio(model):.0f}")
    print("monolithic solver with a SoftTorque top drive (goal >= 1000):")
    for model in ("BM", "AST"):
        ratio = monolithic_ratio(model, topdrive={"controller": "softtorque"})
        print(f"  {model}: simulated/wall = {ratio:.0f}")
    with tempfile.TemporaryDirectory() as tmp:
        fmus = Path(tmp)
        build_all(fmus)
        for macro, t_end, goal in ((1e-3, 5.0, " (goal >= 30)"), (1e-2, 20.0, "")):
            print(f"co-simulation, macro step {macro * 1e3:g} ms{goal}:")
            for model in ("BM", "AST"):
                ratio, timing = cosim_ratio(fmus, model, macro, t_end)
                print(f"  {model}: simulated/wall = {ratio:.1f}")
            steps = t_end / macro
            inside = sum(t["do_step"] for k, t in timing.items() if k != "total")
            fmi = sum(t["get"] + t["set"] for k, t in timing.items() if k != "total")
            loop = timing["total"] - inside - fmi
            print(f"  per macro step (AST): doStep {inside / steps * 1e6:.1f} us, FMI get/set "
                  f"{fmi / steps * 1e6:.1f} us, master loop {loop / steps * 1e6:.1f} us")
            print("  " + format_timing(timing).replace("\n", "\n  "))
        topdrive_block(fmus)


def per_step_costs(timing: dict, steps: int) -> str:
    """doStep / get / set of each component in microseconds per macro step."""
    return ", ".join(f"{name} {t['do_step'] / steps * 1e6:.1f} / {t['get'] / steps * 1e6:.1f}"
                     f" / {t['set'] / steps * 1e6:.1f}"
                     for name, t in timing.items() if name != "total")


def topdrive_block(fmus: Path, pairs: int = PAIRS, t_end: float = 5.0) -> None:
    """The four FMUs (stiff TopDrive ahead of the pipe) against the three, macro step 1 ms:
    ``pairs`` runs of each, alternating: the median of the pairs' speed ratios (the
    machine's drift falls on both alike) and the ratio of the fastest runs (the least
    disturbed on a shared machine), with the fastest runs' per-component costs."""
    print(f"co-simulation with a stiff TopDrive ahead of the pipe (four FMUs), macro step "
          f"1 ms, against the three FMUs in the same call, {pairs} alternating pairs "
          f"(goal >= 0.75):")
    steps = round(t_end / 1e-3)
    for model in ("BM", "AST"):
        runs = {3: [], 4: []}
        for _ in range(pairs):
            for n, topdrive in ((3, None), (4, {})):
                runs[n].append(cosim_ratio(fmus, model, 1e-3, t_end, topdrive=topdrive))
        ratios = [four / three for (four, _), (three, _) in zip(runs[4], runs[3])]
        best = {n: max(r for r, _ in runs[n]) for n in (3, 4)}
        print(f"  {model}: simulated/wall = {statistics.median(r for r, _ in runs[4]):.1f} "
              f"against {statistics.median(r for r, _ in runs[3]):.1f} (medians): ratio "
              f"{statistics.median(ratios):.2f} (median; pairs {min(ratios):.2f}-"
              f"{max(ratios):.2f}); fastest runs {best[4]:.1f} against {best[3]:.1f}: "
              f"ratio {best[4] / best[3]:.2f}")
        for n in (3, 4):   # the fastest run's split: the least disturbed by the machine
            _, timing = max(runs[n], key=lambda run: run[0])
            print(f"    {n} FMUs, us per macro step, doStep / get / set: "
                  f"{per_step_costs(timing, steps)}")

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    from against import add_options
    add_options(parser)
    parser.add_argument("--topdrive", action="store_true",
                        help="only the four FMUs against the three (the last block)")
    args = parser.parse_args()
    if args.topdrive:
        with tempfile.TemporaryDirectory() as tmp:
            build_all(Path(tmp))
            topdrive_block(Path(tmp))
    elif args.against:
        from against import compare
        compare(__file__, args.against, args.rounds)
    else:
        main()
