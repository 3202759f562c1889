"""Convergence of the chapter-5 KPIs against the co-simulation macro step.

The drill string co-simulated from the FMUs (Gauss-Seidel pipe -> bit-rock -> BHA; each
component sub-steps with its PDE step dt = 1 ms, inputs held over the macro step) at the
nominal point, for macro steps h = 1, 0.8, 1.6, 2, 2.5, 5, 10, 20 ms.  h = dt is the
monolithic solver to round-off; the table shows how far other macro steps move the KPIs
(5.47-5.49): whole multiples of dt hold the inputs longer, the others (0.8, 1.6, 2.5 ms:
m = ceil(h / dt) sub-steps of h / m, at smaller Courant numbers) add the upwind schemes'
numerical diffusion.  (The run of 80 s must be a whole number of macro steps, hence
0.8 and 1.6 rather than 0.7 and 1.5 ms.)
Run: python3 bench/macro_step_study.py   (about two minutes)
"""
from __future__ import annotations

import tempfile
from pathlib import Path

from drillcosim.cosim.build import build_all
from drillcosim.systems.chapter5 import system_description
from drillcosim.cosim.master import simulate as cosimulate
from drillcosim.analysis.operating_point import T_END, T_START, run_kpis
from drillcosim.presets import chapter5
from drillcosim.cosim.system import parse_system

MACRO_STEPS = (1e-3, 0.8e-3, 1.6e-3, 2e-3, 2.5e-3, 5e-3, 10e-3, 20e-3)
KPIS = ("rop", "efficiency", "contact_ratio", "toi_ratio")


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        fmus = Path(tmp)
        build_all(fmus)
        for model in ("BM", "AST"):
            system = chapter5(model=model)
            print(f"{model}: KPIs over [{T_START:g}, {T_END:g}] s; relative change vs h = 1 ms")
            print(f"  {'h [ms]':>7} " + " ".join(f"{k:>22}" for k in KPIS) + "   status")
            ref = None
            for h in MACRO_STEPS:
                data = system_description(system, fmus, T_END, macro_step=h)
                r = cosimulate(parse_system(data))
                if not r.ok:
                    print(f"  {h * 1e3:7g}  {r.message[:100]}")
                    continue
                k = run_kpis(r, system.bitrock.bit.a)
                ref = ref or k
                cells = [f"{getattr(k, n):11.4g} ({getattr(k, n) / getattr(ref, n) - 1:+7.2%})"
                         for n in KPIS]
                print(f"  {h * 1e3:7g} " + " ".join(f"{c:>22}" for c in cells) + f"   {r.status}")


if __name__ == "__main__":
    main()
