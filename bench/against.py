"""Speed of this source tree against another one, measured back to back.

    python3 bench/bench_lumped.py --against DIR [--rounds N]
    python3 bench/bench_chapter5.py --against DIR [--rounds N]

DIR is another checkout (e.g. ``git worktree add --detach /tmp/old <commit>``).  Each tree
runs in its own worker process, its packages imported from its folders (so its own numba
cache).  Once warm, both workers are pinned to the same core, and a bench script's cases
alternate between them, one run at a time, for ``--rounds`` rounds (default REPS) with
the order swapped each round, so that the machine's drift falls on both alike.  Each case
prints the median ratio of simulated to wall time of either tree, the median of the
per-round speed ratios (this tree / the other: above 1 this tree is faster) and the ratio
of either tree's fastest run.

Why the pinning and the two estimators.  On this shared 2-core machine one core can be
slower than the other for minutes: two unpinned workers, which the scheduler tends to
keep each on its core, gave per-round medians of 0.71-0.73 between two trees whose
fastest runs were within 6% of each other, and the same trees pinned to one core
1.04-1.06.  Within a core the speed still switches between modes over fractions of a
second, so single rounds scatter; the median of the rounds and the ratio of the fastest
runs (those in the undisturbed mode, which both trees reach given enough rounds) should
then agree, and a difference between them says the comparison needs more rounds.

A bench script offers its cases as ``comparison_cases() -> {label: run}``,
``run(warm_up: bool) -> (simulated seconds, wall seconds, status)``; a script whose runs
return another amount and time names the rate in ``RATE_LABEL`` (default
"simulated/wall").
"""
from __future__ import annotations

import importlib.util
import os
import statistics
import subprocess
import sys
from pathlib import Path

REPS = 7          # chosen: default rounds of the back-to-back comparison (median of 7)
HERE = Path(__file__).resolve().parents[1]


def import_tree(root: Path) -> None:
    """Import drillcosim and drillcosim.fmus from the source tree ``root`` (the layout of
    pyproject.toml's package-dir), ahead of any installed copy."""
    modules = {}
    for name, folder in (("drillcosim", "orchestrator"), ("drillcosim.fmus", "fmus")):
        spec = importlib.util.spec_from_file_location(
            name, root / folder / "__init__.py", submodule_search_locations=[str(root / folder)])
        modules[name] = sys.modules[name] = importlib.util.module_from_spec(spec)
    for module in modules.values():
        module.__spec__.loader.exec_module(module)
    modules["drillcosim"].fmus = modules["drillcosim.fmus"]


def _module(script: Path):
    spec = importlib.util.spec_from_file_location(script.stem, script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _cases(script: Path) -> dict:
    return _module(script).comparison_cases()


def _serve(root: Path, script: Path, cpu: int) -> None:
    """Worker: the script's cases in tree ``root``, one label in, one timing out, on the
    core ``cpu`` once warm."""
    import_tree(root)
    table = _cases(script)
    for run in table.values():
        run(True)                           # compile / load the cache, warm up
    os.sched_setaffinity(0, {cpu})
    print("ready", flush=True)
    for line in sys.stdin:
        sim, wall, status = table[line.rstrip("\n")](False)
        print(f"{sim!r} {wall!r} {status}", flush=True)


def add_options(parser, required: bool = False) -> None:
    """The options of a bench script's comparison: --against DIR, --rounds N."""
    parser.add_argument("--against", type=Path, required=required,
                        help="source tree to compare with")
    parser.add_argument("--rounds", type=int, default=REPS,
                        help=f"interleaved rounds of the comparison (default {REPS})")


def compare(script: str, other: Path, rounds: int = REPS) -> None:
    """The comparison of the module doc for the bench script ``script`` (its __file__)."""
    script, other = Path(script).resolve(), other.resolve()
    cpu = str(max(os.sched_getaffinity(0)))
    procs = {tree: subprocess.Popen([sys.executable, __file__, str(tree), str(script), cpu],
                                    stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
             for tree in (HERE, other)}
    for tree, p in procs.items():
        assert p.stdout.readline().strip() == "ready", tree
    import_tree(HERE)
    module = _module(script)
    labels = list(module.comparison_cases())
    rate = getattr(module, "RATE_LABEL", "simulated/wall")
    ratios = {(tree, label): [] for tree in procs for label in labels}
    for rep in range(rounds):
        order = (HERE, other) if rep % 2 == 0 else (other, HERE)
        for label in labels:
            for tree in order:
                procs[tree].stdin.write(label + "\n")
                procs[tree].stdin.flush()
                sim, wall, status = procs[tree].stdout.readline().split(" ", 2)
                assert status.strip() == "ok", (tree, label, status)
                ratios[(tree, label)].append(float(sim) / float(wall))
    for p in procs.values():
        p.stdin.close()
        p.wait()
    print(f"this tree {HERE} against {other}: {rounds} interleaved rounds")
    for label in labels:
        new, old = ratios[(HERE, label)], ratios[(other, label)]
        per_round = [n / o for n, o in zip(new, old)]
        print(f"{label}: {rate} this {statistics.median(new):7.0f}, other "
              f"{statistics.median(old):7.0f}; speed this/other median "
              f"{statistics.median(per_round):.3f} (range {min(per_round):.3f}-"
              f"{max(per_round):.3f}); fastest runs {max(new) / max(old):.3f}")


if __name__ == "__main__":      # worker: python3 bench/against.py TREE SCRIPT CPU
    _serve(Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3]))
