"""The main job: BM and AST at the chapter-5 nominal point, co-simulated from the FMUs.

``drillcosim demo`` (embedded defaults, no input files):

1. the chapter-3 figures (E-S diagrams and efficiency, Table 3.1) -> ``chapter3/``;
2. the three FMUs built -> ``fmus/``;
3. BM and AST at H_0 = 56.6 kN, 60 rpm, eps = sigma = 120 MPa, L = 1000 m: a system file
   each (``BM/system.toml``, ``AST/system.toml``) run by the project's master with macro
   step = PDE step; records -> ``BM/``, ``AST/`` (Parquet, CSV, JSON);
4. the monolithic solver on the same systems, as a cross-check (largest deviation printed);
5. the KPI table (5.47-5.49, MSE) beside the thesis's statements -> ``kpis.csv``,
   ``kpis.md``; plots in the layout of Figs. 5.7-5.9 and 5.13 -> ``plots/``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from drillcosim.cosim.build import build_all
from drillcosim.solvers.chapter5 import initial_model, simulate as simulate_monolithic
from drillcosim.systems.chapter5 import system_description, write_system_file
from drillcosim.analysis.es_diagram import write_chapter3_figures
from drillcosim.cosim.master import simulate as cosimulate
from drillcosim.analysis.operating_point import T_END, T_START, run_kpis, stick_fraction
from drillcosim.analysis.plots import plot_runs
from drillcosim.presets import chapter5
from drillcosim.cosim.records import write_results

# What the thesis says at / around the nominal point (Sec. 5.4.1), beside each KPI.
THESIS = {
    "rop": "AST raises the averaged ROP (Fig. 5.10)",
    "doc": "AST depth-of-cut gain up to 20% over the operating grid (Fig. 5.11)",
    "efficiency": "AST efficiency gain up to 18% over the operating grid (Fig. 5.11)",
    "contact_ratio": "AST contact force about 25% lower (Fig. 5.9)",
    "toi_ratio": "AST mitigates the torque-on-interface loading (Figs. 5.13-5.14)",
    "mse": "",
    "omega_b": "",
}


def run_demo(out: Path, t_end: float = T_END, t_start: float = T_START,
             progress: bool = True) -> dict:
    """Run the demo into ``out`` (module doc); KPIs over [t_start, t_end]."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    print("chapter 3: E-S diagrams ...")
    write_chapter3_figures(out / "chapter3")
    print("building FMUs ...")
    fmu_dir = out / "fmus"
    build_all(fmu_dir)
    runs, kpis, rows = {}, {}, []
    for model in ("BM", "AST"):
        system = chapter5(model=model)
        (out / model).mkdir(parents=True, exist_ok=True)
        path = write_system_file(system_description(system, fmu_dir.resolve(), t_end),
                                 out / model / "system.toml")
        print(f"{model}: co-simulation of {t_end:g} s from {path} ...")
        result = cosimulate(path, progress=progress)
        write_results(result, out / model)
        if not result.ok:
            raise SystemExit(f"{model}: {result.message} (record kept in {out / model})")
        mono = simulate_monolithic(initial_model(system), t_end)
        dev = max(float(np.max(np.abs(result.values[k] - mono.values[k]))) for k in result.values)
        print(f"{model}: largest deviation co-simulation vs monolithic: {dev:g}")
        runs[model] = result
        kpis[model] = run_kpis(result, system.bitrock.bit.a, t_start)
        print(f"{model}: axial stick fraction {stick_fraction(result, t_start):.2f}, bit-bounce steps "
              f"{int(mono.metadata['bounce_steps'])}")
    for name, note in THESIS.items():
        b, a = getattr(kpis["BM"], name), getattr(kpis["AST"], name)
        rows.append((name, b, a, a / b if b else float("nan"), note))
    _write_table(rows, out, t_start, t_end)
    plot_runs({f"{m} model": r for m, r in runs.items()}, out / "plots", t_start, t_span=10.0)
    print((out / "kpis.md").read_text())
    return dict(runs=runs, kpis=kpis)


def _write_table(rows, out: Path, t_start: float, t_end: float) -> None:
    with open(out / "kpis.csv", "w") as f:
        f.write("kpi,BM,AST,AST/BM,thesis\n")
        for name, b, a, r, note in rows:
            f.write(f'{name},{b!r},{a!r},{r!r},"{note}"\n')
    lines = ["| KPI | BM | AST | AST/BM | thesis |", "|---|---|---|---|---|"]
    lines += [f"| {name} | {b:.4g} | {a:.4g} | {r:.3f} | {note} |" for name, b, a, r, note in rows]
    (out / "kpis.md").write_text(
        f"KPIs over t in [{t_start:g}, {t_end:g}] s at the nominal point (SI units; rop in m/s, "
        f"doc in m, mse in Pa)\n\n" + "\n".join(lines) + "\n")
