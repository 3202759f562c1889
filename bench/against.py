"""Speed of this source tree against another one, measured back to back.

    python3 bench/bench_lumped.py --against DIR
    python3 bench/bench_chapter5.py --against DIR

DIR is another checkout (e.g. ``git worktree add --detach /tmp/old <commit>``).  Each tree
runs in its own worker process, its packages imported from its folders (so its own numba
cache), and a bench script's cases alternate between the two, one run at a time, for REPS
rounds with the order swapped each round, so that the machine's drift falls on both
alike.  Each case prints the median ratio of simulated to wall time of either tree and
the median of the per-round speed ratios (this tree / the other: above 1 this tree is
faster).  A bench script offers its cases as ``comparison_cases() -> {label: run}``,
``run(warm_up: bool) -> (simulated seconds, wall seconds, status)``; a script whose runs
return another amount and time names the rate in ``RATE_LABEL`` (default "simulated/wall").
"""
from __future__ import annotations

import importlib.util
import statistics
import subprocess
import sys
from pathlib import Path

REPS = 7          # chosen: rounds of the back-to-back comparison (median of 7)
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


def _serve(root: Path, script: Path) -> None:
    """Worker: the script's cases in tree ``root``, one label in, one timing out."""
    import_tree(root)
    table = _cases(script)
    for run in table.values():
        run(True)                           # compile / load the cache, warm up
    print("ready", flush=True)
    for line in sys.stdin:
        sim, wall, status = table[line.rstrip("\n")](False)
        print(f"{sim!r} {wall!r} {status}", flush=True)


def compare(script: str, other: Path) -> None:
    """The comparison of the module doc for the bench script ``script`` (its __file__)."""
    script, other = Path(script).resolve(), other.resolve()
    procs = {tree: subprocess.Popen([sys.executable, __file__, str(tree), str(script)],
                                    stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
             for tree in (HERE, other)}
    for tree, p in procs.items():
        assert p.stdout.readline().strip() == "ready", tree
    import_tree(HERE)
    module = _module(script)
    labels = list(module.comparison_cases())
    rate = getattr(module, "RATE_LABEL", "simulated/wall")
    ratios = {(tree, label): [] for tree in procs for label in labels}
    for rep in range(REPS):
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
    print(f"this tree {HERE} against {other}: {REPS} interleaved rounds")
    for label in labels:
        new, old = ratios[(HERE, label)], ratios[(other, label)]
        per_round = [n / o for n, o in zip(new, old)]
        print(f"{label}: {rate} this {statistics.median(new):7.0f}, other "
              f"{statistics.median(old):7.0f}; speed this/other median "
              f"{statistics.median(per_round):.3f} (range {min(per_round):.3f}-"
              f"{max(per_round):.3f})")


if __name__ == "__main__":      # worker: python3 bench/against.py TREE SCRIPT
    _serve(Path(sys.argv[1]), Path(sys.argv[2]))
