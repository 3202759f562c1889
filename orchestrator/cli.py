"""The ``drillcosim`` command line."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _cmd_es_diagram(args) -> int:
    from orchestrator.es_diagram import write_chapter3_figures
    paths = write_chapter3_figures(Path(args.out))
    for p in paths:
        print(p)
    return 0


def _cmd_demo(args) -> int:
    from orchestrator.demo import run_demo
    run_demo(Path(args.out), progress=not args.quiet)
    return 0


def _cmd_fmus_build(args) -> int:
    from orchestrator.build import build_all
    for p in build_all(Path(args.out)):
        print(p)
    return 0


def _cmd_run(args) -> int:
    from orchestrator.master import simulate
    from orchestrator.plots import plot_runs
    from orchestrator.results import write_results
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
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
