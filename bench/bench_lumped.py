"""Simulated/wall time ratio of the lumped monolithic solvers at their default step.

    python3 bench/bench_lumped.py                  this tree: one line per case
    python3 bench/bench_lumped.py --against DIR    this tree against the source tree DIR
                                                   (e.g. a git worktree of another commit)

Cases: 100 s of drilling (chapter 2, 192 kN, 80 rpm; chapter 4, H = b), recorded every
step and every 10 ms, after a warm-up run that compiles the kernels; in this tree also
chapter 2 BM with a SoftTorque top drive in the loop.  Target: ratio >= 2000.  Without
--against each case prints the fastest of RUNS runs (chosen: the first run of a case
that records every step can take ten times as long, while this machine backs the
record's fresh memory).

With --against the cases run interleaved with DIR's (bench/against.py).
"""
import argparse
import time

T_SIM = 100.0
RUNS = 3


def cases(topdrive: bool):
    """{label: (system, simulate keywords)}; the top-drive case only if ``topdrive``."""
    from drillcosim.presets import chapter2, chapter4
    from drillcosim.solvers.lumped import DT, nominal_state
    out = {}
    for name, system, kw in (
            ("chapter2 BM", chapter2("BM"), {}), ("chapter2 AST", chapter2("AST"), {}),
            ("chapter2 AST 90deg", chapter2("AST", Theta_deg=90.0, Delta=1.0), {}),
            ("chapter4 BM H=b", chapter4("BM"),
             {"U_b_start": -30 * nominal_state(chapter4("BM")).V_0})):
        for stride, label in ((1, "every step"), (int(0.01 / DT), "every 10 ms")):
            out[f"{name:<20} record {label:<12}"] = (system, {**kw, "record_every": stride})
    if topdrive:
        out[f"{'chapter2 BM softtorque':<20} record {'every step':<12}"] = (
            chapter2("BM"), {"topdrive": {"controller": "softtorque"}})
    return out


def timed(system, kw) -> tuple[float, str]:
    from drillcosim.solvers.lumped import simulate
    t0 = time.perf_counter()
    r = simulate(system, T_SIM, **kw)
    return time.perf_counter() - t0, ("ok" if r.ok else r.message)


def comparison_cases() -> dict:
    """The cases without the top drive, as bench/against.py runs them."""
    def run(system, kw):
        def go(warm_up: bool):
            from drillcosim.solvers.lumped import simulate
            if warm_up:
                simulate(system, 1.0, **kw)
                return 0.0, 0.0, "ok"
            wall, status = timed(system, kw)
            return T_SIM, wall, status
        return go
    return {label: run(system, kw) for label, (system, kw) in cases(topdrive=False).items()}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    from against import add_options
    add_options(parser)
    args = parser.parse_args()
    if args.against:
        from against import compare
        return compare(__file__, args.against, args.rounds)
    from drillcosim.solvers.lumped import DT, simulate
    for label, (system, kw) in cases(topdrive=True).items():
        simulate(system, 1.0, **kw)          # compile / warm up
        wall, status = min(timed(system, kw) for _ in range(RUNS))
        print(f"{label}: dt={DT:g} s, {T_SIM:g} s in {wall * 1e3:6.1f} ms -> ratio "
              f"{T_SIM / wall:7.0f} ({status})")


if __name__ == "__main__":
    main()
