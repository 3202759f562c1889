"""drillcosim: rotary drilling dynamics with a downhole passive regulator (AST), as FMI
co-simulation of a drill pipe, a BHA and a bit-rock interface.

The public API (every name is imported on first use, so ``import drillcosim`` is cheap)::

    import drillcosim as dc

    system = dc.chapter5(model="AST")                  # presets: chapter2, chapter4, chapter5
    mono = dc.simulate_chapter5(system, t_end=10.0)    # monolithic distributed model (chapter 5)
    lumped = dc.simulate_lumped(dc.chapter2(), 20.0)   # lumped models (chapters 2 and 4)
    fmus = dc.build_fmus("build/fmus")                 # the FMUs, validated
    path = dc.write_system_file(dc.system_description(system, "build/fmus", 10.0), "ast.toml")
    run = dc.cosimulate(path, out_dir="results/ast")   # the master; streams the record to disk
    jacobi = dc.system_description(system, "build/fmus", 10.0, algorithm="jacobi")
    one = dc.build_drillstring(dc.write_system_file(jacobi, "j.toml"), "build")  # one FMU
    print(run.status, run.verdict)
    record = dc.read_results("results/ast")
    kpis = dc.run_kpis(record, system.bitrock.bit.a, t_start=5.0)
    layered = dc.chapter5(interbedded=True, H_0=39.6e3, rpm=120.0)   # Table 4.1 beds
    per_layer = dc.type_kpis(dc.simulate_chapter5(layered, 30.0), layered.bitrock, 10.0,
                             hook_load=layered.rig.H_0)               # KPIs per rock type
    dc.run_study(dc.resolve_spec("ch5_operating"), "results/studies/ch5_operating")

Results are :class:`RunResult` (time, values by "component.variable", status, verdict,
metadata) for the chapter-5 solver and the master, and the lumped solver's
``LumpedResult`` (``cycle_kpis`` gives its KPIs).
"""
from __future__ import annotations

import importlib

_LAZY = {
    "SystemParams": "drillcosim.presets", "chapter2": "drillcosim.presets",
    "chapter4": "drillcosim.presets", "chapter5": "drillcosim.presets",
    "RunResult": "drillcosim.cosim.records", "read_results": "drillcosim.cosim.records",
    "write_results": "drillcosim.cosim.records",
    "load_system": "drillcosim.cosim.system", "parse_system": "drillcosim.cosim.system",
    "system_description": "drillcosim.systems.chapter5",
    "write_system_file": "drillcosim.systems.chapter5",
    "run_kpis": "drillcosim.analysis.operating_point",
    "cycle_kpis": "drillcosim.analysis.lumped_kpis",
    "type_kpis": "drillcosim.analysis.layer_kpis", "layer_table": "drillcosim.analysis.layer_kpis",
    "run_study": "drillcosim.studies.runner", "resolve_spec": "drillcosim.studies.builtin",
    "build_drillstring": "drillcosim.cosim.container",
}
_RENAMED = {"cosimulate": ("drillcosim.cosim.master", "simulate"),
            "build_fmus": ("drillcosim.cosim.build", "build_all")}

__all__ = sorted([*_LAZY, *_RENAMED, "simulate_chapter5", "simulate_lumped"])


def simulate_chapter5(system, t_end: float, dt_out: float | None = None, dV_b: float = 1e-4):
    """The monolithic chapter-5 solver from the steady state of Appendix C.1 plus the BHA
    velocity perturbation ``dV_b`` (m/s), to ``t_end``, recording every ``dt_out``
    (default: every PDE step); returns a :class:`RunResult`."""
    from drillcosim.solvers.chapter5 import initial_model, simulate

    return simulate(initial_model(system, dV_b=dV_b), t_end, dt_out)


def simulate_lumped(system, t_end: float, **options):
    """The lumped solver of chapters 2 and 4 (a chapter2 / chapter4 preset) from its
    nominal state to ``t_end``; ``options`` are those of
    :func:`drillcosim.solvers.lumped.simulate` (dt, record_every, perturbation, ...)."""
    from drillcosim.solvers.lumped import simulate

    return simulate(system, t_end, **options)


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    if name in _RENAMED:
        module, attr = _RENAMED[name]
        return getattr(importlib.import_module(module), attr)
    raise AttributeError(f"module 'drillcosim' has no attribute {name!r}")


def __dir__():
    return __all__
