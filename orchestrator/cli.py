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
    return _cmd_es_diagram(args)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="drillcosim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("demo", help="the main job on embedded defaults: results and plots")
    p.add_argument("--out", default="results/demo", help="output folder")
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser("es-diagram", help="chapter-3 E-S diagrams and efficiency (Table 3.1)")
    p.add_argument("--out", default="results/es_diagram", help="output folder")
    p.set_defaults(func=_cmd_es_diagram)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
