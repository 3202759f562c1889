"""The ``drillcosim`` command line.

Exit codes: 0 success; 1 a run that failed, stopped or is not valid; 2 a user error (bad
file, parameter, argument or output folder), reported as one line ``error: ...``.  No
traceback unless ``--debug``.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


_PLOTTED = {"bha.V_b", "bha.Omega_b", "bha.W_f", "bitrock.T_c", "bha.T_f", "pipe.T_L"}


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
    out = Path(args.out)
    for p in build_all(out):
        print(p)
    if args.drillstring is not None:
        from drillcosim.cosim.container import build_drillstring, write_default_system
        print(build_drillstring(args.drillstring or write_default_system(out), out))
    return 0


def _cmd_ssp_export(args) -> int:
    from drillcosim.cosim.ssp import export_ssp, open_system
    with open_system(args.system) as system:
        print(export_ssp(system, Path(args.out)))
    return 0


def _cmd_run(args) -> int:
    from drillcosim.cosim.master import simulate
    from drillcosim.cosim.ssp import open_system

    out = Path(args.out) if args.out else Path("results") / Path(args.system).stem
    with open_system(args.system) as system:   # an SSP package's FMUs live for the run
        result = simulate(system, progress=not args.quiet, out_dir=out)
    print(f"{result.status}: {result.rows} rows -> {out}")
    print(f"verdict: {result.verdict}")
    if not result.ok:
        print(result.message)
        return 1
    if not result.valid and not args.accept_invalid:
        print("the run is not valid (use --accept-invalid to accept it)")
        return 1
    if args.plots:
        for p in _plots(system, out, args.t_start):
            print(p)
    return 0


def _plots(system, out: Path, t_start: float | None) -> list[Path]:
    """The Figs. 5.7-5.9 / 5.13 plots of a chapter-5 run, from the window t >= t_start
    (default: the second half) read back from its record."""
    from drillcosim.analysis.plots import plot_runs
    from drillcosim.cosim.records import read_results

    if not _PLOTTED <= {".".join(o) for o in system.outputs}:
        return []
    t_start = 0.5 * (system.start_time + system.stop_time) if t_start is None else t_start
    result = read_results(out, columns=sorted(_PLOTTED), t_min=t_start)
    return plot_runs({Path(system.source).stem: result}, out / "plots", t_start)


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


def _cmd_calibrate(args) -> int:
    from drillcosim.studies.calibration import coarse_candidates, run_calibration
    rank = run_calibration(Path(args.out), coarse_candidates(), n_workers=args.workers,
                           refine_best=not args.no_refine)
    print(rank[["candidate", "stage", "holds", "fails", "not_measurable"]].head(10).to_string())
    print(f"-> {Path(args.out) / 'calibration.md'}")
    return 0


def _cmd_plot(args) -> int:
    from drillcosim.studies.plots import plot_store
    for p in plot_store(args.store, args.out):
        print(p)
    return 0


def _cmd_report(args) -> int:
    from drillcosim.studies.report import write_report
    print(write_report([Path(s) for s in args.stores], Path(args.out)))
    return 0


class _UsageError(Exception):
    """A command line the parser refuses."""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors raised (one line, exit 2 in :func:`main`), not printed."""

    def error(self, message):
        raise _UsageError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show the traceback of an error")
    parser = _Parser(prog="drillcosim", description=__doc__, parents=[common],
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _add_commands(sub, common)
    return parser


def _add_commands(sub, common) -> None:
    """The sub-commands and their options (each with ``--debug``, the ``common`` parent):
    those that build or run one system, then those of the studies."""
    def add(group, name, text):
        return group.add_parser(name, help=text, parents=[common])

    _add_system_commands(sub, add)
    _add_study_commands(sub, add, common)


def _add_system_commands(sub, add) -> None:
    """demo, fmus build, ssp export, run, es-diagram; ``add(group, name, help)`` makes a
    sub-parser."""
    p = add(sub, "demo", "the main job on embedded defaults: BM and AST at the "
                       "chapter-5 nominal point from the FMUs, KPI table and plots")
    p.add_argument("--out", default="results/demo", help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_demo)

    fsub = add(sub, "fmus", "FMU tools").add_subparsers(dest="fmus_command", required=True,
                                                       parser_class=_Parser)
    b = add(fsub, "build", "build the component FMUs (validated)")
    b.add_argument("--out", default="build/fmus", help="output folder")
    b.add_argument("--drillstring", nargs="?", const="", default=None, metavar="SYSTEM.toml",
                   help="also pack DrillString.fmu: the chapter-5 drill string of a system "
                   "file (algorithm = \"jacobi\") as one FMU; without SYSTEM.toml the AST "
                   "model at the nominal point, written to OUT/DrillString.toml")
    b.set_defaults(func=_cmd_fmus_build)

    ssub = add(sub, "ssp", "SSP 1.0 packages").add_subparsers(dest="ssp_command", required=True,
                                                             parser_class=_Parser)
    e = add(ssub, "export", "write a system file as an SSP package (its FMUs, structure, "
                          "parameter values and run settings)")
    e.add_argument("system", help="system TOML file (or SSP package)")
    e.add_argument("out", help="the SSP package to write (.ssp)")
    e.set_defaults(func=_cmd_ssp_export)

    p = add(sub, "run", "run a system description file or SSP package with the master")
    p.add_argument("system", help="system TOML file or SSP package (.ssp)")
    p.add_argument("--out", default=None, help="output folder (default results/<system>)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", dest="plots", action="store_false",
                   help="skip the Figs. 5.7-5.9 / 5.13 plots")
    p.add_argument("--t-start", type=float, default=None,
                   help="start of the plotted window [s] (default: half the run)")
    p.add_argument("--accept-invalid", action="store_true",
                   help="exit 0 for a completed run outside the laws' validity (backward "
                   "rotation; bit bounce is modelled and valid)")
    p.set_defaults(func=_cmd_run)

    p = add(sub, "es-diagram", "chapter-3 E-S diagrams and efficiency (Table 3.1)")
    p.add_argument("--out", default="results/es_diagram", help="output folder")
    p.set_defaults(func=_cmd_es_diagram)


def _add_study_commands(sub, add, common) -> None:
    """study, calibrate, plot, report (``add`` as in :func:`_add_system_commands`)."""
    p = sub.add_parser("study", parents=[common],
                       help="run a parameter study (built-in name or TOML spec) on Dask; "
                       "resumes from its store",
                       description="Run the study's runs missing from its store on Dask. "
                       "Exit status 1 if any run of the study failed (raised, stopped before "
                       "t_end, or could not be computed; those not stored are retried on the "
                       "next start), 2 for a user error, else 0. Runs that complete but leave "
                       "the laws' validity (backward rotation) are reported as not valid and do "
                       "not change the exit status; bit bounce is modelled, counted and valid.")
    p.add_argument("study", help="built-in study name or TOML spec file")
    p.add_argument("--store", default=None, help="results store (default results/studies/<name>)")
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler "
                   "(default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=None, help="LocalCluster workers")
    p.add_argument("--solver", choices=("monolithic", "cosim"), default=None,
                   help="override the spec's solver")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_study)

    p = add(sub, "calibrate", "chapter-5 calibration of the unprinted values, scored against "
            "the chapter's statements (drillcosim.studies.calibration)")
    p.add_argument("--out", default="results/calibration", help="output folder (the stores)")
    p.add_argument("--workers", type=int, default=None, help="LocalCluster workers")
    p.add_argument("--no-refine", action="store_true", help="the coarse stage only")
    p.set_defaults(func=_cmd_calibrate)

    p = add(sub, "plot", "PNG figures of a study store, in the thesis's layout")
    p.add_argument("store", help="results store of a study")
    p.add_argument("--out", default=None, help="output folder (default STORE/figures)")
    p.set_defaults(func=_cmd_plot)

    p = add(sub, "report", "Markdown report: study outcomes beside the thesis's")
    p.add_argument("stores", nargs="+", help="results stores of studies")
    p.add_argument("--out", default="results/studies/report.md", help="report file")
    p.set_defaults(func=_cmd_report)


def main(argv=None) -> int:
    """Run the command line (exit codes: module doc)."""
    from drillcosim.cosim.master import CosimError
    from drillcosim.cosim.records import RecordError
    from drillcosim.fmus.common.validation import ParameterError

    try:
        args = build_parser().parse_args(argv)
    except _UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        return args.func(args)
    except (ParameterError, RecordError, OSError) as exc:
        if getattr(args, "debug", False):
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:
        if getattr(args, "debug", False):
            raise
        kind = "" if isinstance(exc, CosimError) else f"{type(exc).__name__}: "
        print(f"error: {kind}{exc}".replace("\n", " | "), file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
