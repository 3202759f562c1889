"""The ``drillcosim`` command line."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _cmd_es_diagram(args) -> int:
    from drillcosim.analysis.es_diagram import write_chapter3_figures
    paths = write_chapter3_figures(Path(args.out))
    for p in paths:
        print(p)
    return 0


def _cmd_demo(args) -> int:
    from drillcosim.app.demo import run_demo
    run_demo(Path(args.out), progress=not args.quiet)
    return 0


def _cmd_fmus_build(args) -> int:
    from drillcosim.cosim.build import build_all
    for p in build_all(Path(args.out)):
        print(p)
    return 0


def _cmd_run(args) -> int:
    from drillcosim.cosim.master import simulate
    from drillcosim.analysis.plots import plot_runs
    from drillcosim.cosim.records import write_results
    result = simulate(args.system, progress=not args.quiet)
    out = Path(args.out) if args.out else Path("results") / Path(args.system).stem
    paths = write_results(result, out)
    print(f"{result.status}: {len(result.time)} rows -> {paths['parquet'].parent}")
    if not result.ok:
        print(result.message)
        return 1
    if args.plots and {"bha.V_b", "bha.Omega_b", "bha.W_f", "bitrock.T_c", "bha.T_f",
                       "pipe.T_L"} <= set(result.values):
        t_start = args.t_start if args.t_start is not None else 0.5 * result.time[-1]
        for p in plot_runs({Path(args.system).stem: result}, out / "plots", t_start):
            print(p)
    return 0


def _cmd_study(args) -> int:
    from drillcosim.studies.builtin import resolve_spec
    from drillcosim.studies.runner import run_study
    spec = resolve_spec(args.study, solver=args.solver)
    store = Path(args.store) if args.store else Path("results") / "studies" / spec.name
    counts = run_study(spec, store, scheduler=args.scheduler, n_workers=args.workers,
                       progress=not args.quiet)
    print(f"{spec.name}: {counts['total']} runs ({counts['done_before']} stored before, "
          f"{counts['ran']} run now, {counts['failed']} failed, {counts['invalid']} not valid) "
          f"in {counts['wall_s']:.1f} s -> {store}")
    return 1 if counts["failed"] else 0


def _cmd_plot(args) -> int:
    from drillcosim.studies.plots import plot_store
    for p in plot_store(args.store, args.out):
        print(p)
    return 0


def _cmd_report(args) -> int:
    from drillcosim.studies.report import write_report
    print(write_report([Path(s) for s in args.stores], Path(args.out)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="drillcosim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("demo", help="the main job on embedded defaults: BM and AST at the "
                       "chapter-5 nominal point from the FMUs, KPI table and plots")
    p.add_argument("--out", default="results/demo", help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser("fmus", help="FMU tools")
    fsub = p.add_subparsers(dest="fmus_command", required=True)
    b = fsub.add_parser("build", help="build the three component FMUs (validated)")
    b.add_argument("--out", default="build/fmus", help="output folder")
    b.set_defaults(func=_cmd_fmus_build)

    p = sub.add_parser("run", help="run a system description file with the master")
    p.add_argument("system", help="system TOML file")
    p.add_argument("--out", default=None, help="output folder (default results/<system>)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", dest="plots", action="store_false",
                   help="skip the Figs. 5.7-5.9 / 5.13 plots")
    p.add_argument("--t-start", type=float, default=None,
                   help="start of the plotted window [s] (default: half the run)")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("es-diagram", help="chapter-3 E-S diagrams and efficiency (Table 3.1)")
    p.add_argument("--out", default="results/es_diagram", help="output folder")
    p.set_defaults(func=_cmd_es_diagram)

    p = sub.add_parser("study", help="run a parameter study (built-in name or TOML spec) "
                       "on Dask; resumes from its store",
                       description="Run the study's runs missing from its store on Dask. "
                       "Exit status 1 if any run of the study failed (raised, stopped before "
                       "t_end, or could not be computed; those not stored are retried on the "
                       "next start), else 0. Runs that complete but leave the laws' validity "
                       "(bit bounce, backward rotation) are reported as not valid and do not "
                       "change the exit status.")
    p.add_argument("study", help="built-in study name or TOML spec file")
    p.add_argument("--store", default=None, help="results store (default results/studies/<name>)")
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler "
                   "(default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=None, help="LocalCluster workers")
    p.add_argument("--solver", choices=("monolithic", "cosim"), default=None,
                   help="override the spec's solver")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_study)

    p = sub.add_parser("plot", help="PNG figures of a study store, in the thesis's layout")
    p.add_argument("store", help="results store of a study")
    p.add_argument("--out", default=None, help="output folder (default STORE/figures)")
    p.set_defaults(func=_cmd_plot)

    p = sub.add_parser("report", help="Markdown report: study outcomes beside the thesis's")
    p.add_argument("stores", nargs="+", help="results stores of studies")
    p.add_argument("--out", default="results/studies/report.md", help="report file")
    p.set_defaults(func=_cmd_report)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
