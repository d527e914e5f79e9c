"""The ``suspctl`` command.

``suspctl list``                 studies and presets
``suspctl modes PRESET [...]``   modal table of presets (``--all`` for every one)
``suspctl report [STUDY ...]``   run design scripts and write the HTML reports

Unknown names exit with status 2 and a message listing the valid ones (no traceback).
"""

from __future__ import annotations

import argparse
import sys

from . import presets
from .errors import UnknownNameError

__all__ = ["main"]


def _cmd_list(args) -> int:
    from .studies import find_studies

    studies = find_studies(args.designs, missing_ok=True)
    print("studies:" if studies else "studies: (no designs/ folder found here)")
    for study in studies:
        print(f"  {study.id:<12} {study.title}")
    print("presets:")
    for p in presets.all_presets():
        print(f"  {p.name:<22} {p.description}")
    return 0


def _cmd_modes(args) -> int:
    from .analysis import modes

    names = presets.names() if args.all or not args.presets else args.presets
    for name in names:
        p = presets.get(name)  # raises UnknownNameError listing valid names
        print(f"{p.name}: {p.description}")
        print(f"  source: {p.source}")
        print(modes(p.params).table())
        print()
    return 0


def _cmd_report(args) -> int:
    from .report.runner import run_studies
    from .studies import find_studies, select_studies

    studies = select_studies(find_studies(args.designs), args.studies)
    return run_studies(studies, out_dir=args.out, fast=args.fast)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="suspctl",
        description="Control-design workbench for vehicle suspensions.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p_list = sub.add_parser("list", help="list studies and parameter presets")
    p_list.add_argument("--designs", default="designs",
                        help="folder of design scripts (default: ./designs)")
    p_list.set_defaults(func=_cmd_list)

    p_modes = sub.add_parser("modes", help="modal table (frequencies, damping) of presets")
    p_modes.add_argument("presets", nargs="*", metavar="PRESET")
    p_modes.add_argument("--all", action="store_true", help="every preset")
    p_modes.set_defaults(func=_cmd_modes)

    p_report = sub.add_parser("report", help="run design scripts and write HTML reports")
    p_report.add_argument("studies", nargs="*", metavar="STUDY",
                          help="study ids (default: all)")
    p_report.add_argument("--out", default="reports", help="output folder (default: reports)")
    p_report.add_argument("--designs", default="designs",
                          help="folder of design scripts (default: ./designs)")
    p_report.add_argument("--fast", action="store_true",
                          help="short runs (fewer GA generations) for a quick check")
    p_report.set_defaults(func=_cmd_report)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``suspctl`` command; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        return args.func(args)
    except UnknownNameError as err:
        print(f"suspctl: {err}", file=sys.stderr)
        return 2
    except FileNotFoundError as err:
        print(f"suspctl: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
