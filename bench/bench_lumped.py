"""Simulated/wall time ratio of the lumped monolithic solvers at their default step.

Prints one line per model: 100 s of drilling (chapter 2, 192 kN, 80 rpm; chapter 4, H = b)
after a warm-up run that compiles the kernels.  Target: ratio >= 2000.
"""
import time

from drillcosim.solvers.lumped import DT, nominal_state, simulate
from drillcosim.presets import chapter2, chapter4

T_SIM = 100.0


def main():
    for name, system, kw in (
            ("chapter2 BM", chapter2("BM"), {}), ("chapter2 AST", chapter2("AST"), {}),
            ("chapter2 AST 90deg", chapter2("AST", Theta_deg=90.0, Delta=1.0), {}),
            ("chapter4 BM H=b", chapter4("BM"), {"U_b_start": -30 * nominal_state(chapter4("BM")).V_0})):
        for stride, label in ((1, "every step"), (int(0.01 / DT), "every 10 ms")):
            simulate(system, 1.0, record_every=stride, **kw)          # compile / warm up
            t0 = time.perf_counter()
            r = simulate(system, T_SIM, record_every=stride, **kw)
            wall = time.perf_counter() - t0
            print(f"{name:<20} dt={DT:g} s, record {label:<12}: {T_SIM:g} s in {wall * 1e3:6.1f} ms "
                  f"-> ratio {T_SIM / wall:7.0f} ({'ok' if r.ok else r.message})")


if __name__ == "__main__":
    main()
