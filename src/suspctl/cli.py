"""The ``suspctl`` command.

``suspctl list``                 studies and presets
``suspctl modes PRESET [...]``   modal table of presets (``--all`` for every one)
``suspctl modes --car FILE``     modal table of a car in a TOML file (:mod:`suspctl.carfile`)
``suspctl report [STUDY ...]``   run design scripts and write the HTML reports
``suspctl show STUDY [...]``     print a report's paper-vs-ours table and specs
``suspctl robust STUDY --samples N [--scheduler ADDRESS|local] [--out DIR]``
                                 a robustness study with N samples, in-process or on Dask:
                                 a design script's ``export_designs(fast=False)`` hook
                                 (:mod:`suspctl.robustness.plan`), or its
                                 ``main(out_dir, fast, samples, executor)``
``suspctl export STUDY DESIGN --dt S [--delay N] --out DIR``
                                 a study's design sampled at dt as C source and an FMI 2.0
                                 FMU (the study's ``export_designs(fast)`` hook)

Unknown names exit with status 2 and a message listing the valid ones (no traceback);
so do a bad ``--out`` (a file, below a file, read-only: checked before any study runs),
a bad ``--scheduler`` address or ``--timeout`` (checked before anything is imported or
run), a study id that is not a plain folder name and a broken car file.  Text read from
files (car descriptions, study titles, ``results.json``) is printed without control
characters, so a file cannot drive the terminal.
"""

from __future__ import annotations

import argparse
import math
import re
import sys

from . import presets
from .errors import (
    CarFileError,
    InvalidAddressError,
    InvalidRangeError,
    InvalidStudyIdError,
    ReportWriteError,
    ResultsFileError,
    SchedulerUnreachableError,
    TooLargeError,
    UnknownNameError,
)

__all__ = ["main"]

# C0 and C1 control characters (ESC, BEL, CR, ...) and the Unicode bidirectional
# overrides: text from a file must not move the cursor, retitle the terminal or
# reorder what is shown.
_CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")


def _safe(text) -> str:
    """``text`` without control characters (tabs and newlines become spaces)."""
    return _CONTROL.sub("", str(text).replace("\t", " ").replace("\n", " "))


def _print(*parts, **kwargs) -> None:
    print(*(_safe(p) for p in parts), **kwargs)


def _cmd_list(args) -> int:
    from .studies import find_studies

    studies = find_studies(args.designs, missing_ok=True)
    print("studies:" if studies else "studies: (no designs/ folder found here)")
    for study in studies:
        _print(f"  {study.id:<12} {study.title}")
    print("presets:")
    for p in presets.all_presets():
        _print(f"  {p.name:<22} {p.description}")
    return 0


def _cmd_modes(args) -> int:
    cars = list(args.car or [])
    names = presets.names() if args.all or not (args.presets or cars) else args.presets
    # every name and file first: a wrong one answers before the analysis is imported
    loaded = [presets.load(name) for name in list(names) + cars]  # UnknownNameError / CarFileError
    from .analysis import modes

    for p in loaded:
        _print(f"{p.name}: {p.description}")
        _print(f"  source: {p.source}")
        print(modes(p.params).table())
        print()
    return 0


def _cmd_report(args) -> int:
    from .report.store import check_out_dir

    check_out_dir(args.out)  # before any study runs (a file, below a file, read-only)
    from .studies import find_studies, select_studies

    studies = select_studies(find_studies(args.designs), args.studies)
    import os

    from .report.runner import run_studies

    jobs = args.jobs if args.jobs is not None else (os.cpu_count() or 1)
    return run_studies(studies, out_dir=args.out, fast=args.fast, workers=jobs)


def _cmd_show(args) -> int:
    from pathlib import Path

    from .report.store import check_study_id, read_results

    out = Path(args.out)
    available = sorted(p.parent.name for p in out.glob("*/results.json"))
    status = 0
    for study in args.studies:
        check_study_id(study)
        if not (out / study / "results.json").exists():
            raise UnknownNameError(
                f"no report {study!r} in {str(out)!r} (run suspctl report {study}); "
                f"available: {', '.join(map(_safe, available)) or 'none'}")
    from .report import fmt, is_tyre_load_ratio, lifts_off, relative_difference

    for study in args.studies:
        path = out / study / "results.json"
        try:
            data = read_results(path)
        except ResultsFileError as err:
            _print(f"suspctl: {err}; skipped", file=sys.stderr)
            status = 1
            continue
        _print(f"{data['study']}: {data['title']}")
        print(f"  {'id':<40}{'ours':>12}{'paper':>12}{'rel. diff':>11}  units")
        for f in data["figures"]:
            ours, paper = _number(f.get("ours")), _number(f.get("paper"))
            rel = relative_difference(ours, paper)
            rel = "" if rel is None else f"{100 * rel:+.1f} %"
            fid = _safe(f.get("id", "?"))
            lift = ("  <- wheel lifts off: linear figures outside the model's validity"
                    if is_tyre_load_ratio(fid) and lifts_off(ours) else "")
            _print(f"  {fid:<40}{fmt(ours):>12}{fmt(paper):>12}{rel:>11}  "
                   f"{f.get('units', '')}{lift}")
        if data["specs"]:
            print("  specs:")
            for sp in data["specs"]:
                unit = _safe(sp.get("unit", ""))
                unit = "" if unit in ("", "-") else f" {unit}"
                sid, value = _safe(sp.get("id", "?")), _number(sp.get("value"))
                lift = ("  <- wheel lifts off: linear figures outside the model's validity"
                        if is_tyre_load_ratio(sid) and lifts_off(value) else "")
                _print(f"    {'pass' if sp.get('passed') else 'FAIL'}  {sid:<36}"
                       f"{fmt(value):>12}{unit} (required {sp.get('relation', '<=')} "
                       f"{fmt(_number(sp.get('limit')))}{unit}){lift}")
        print()
    return status


def _number(value):
    """A results.json number, or None for anything else (a hand-edited file)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value)


def _cmd_robust(args) -> int:
    from contextlib import ExitStack

    from .report.store import check_out_dir
    from .studies import ROBUST_HOOK, find_studies, robust_entry, select_studies

    check_out_dir(args.out)  # before anything is imported or run
    if args.scheduler not in (None, "local"):
        from .executor import probe

        probe(args.scheduler, timeout=args.timeout)  # a closed port: named before any work
    found = find_studies(args.designs)
    (study,) = select_studies(found, [args.study])
    entry = robust_entry(study)  # read from the source: no import before the answer
    if entry is None:
        ok = [s.id for s in found if robust_entry(s)]
        raise UnknownNameError(
            f"study {args.study!r} has no robustness analysis: define "
            f"{ROBUST_HOOK}(fast=False) returning suspctl.robustness.DesignSet(s) in "
            f"{study.path.name} (see the README, 'Robustness of your own study'); "
            f"robustness studies in {args.designs}: {', '.join(ok) or 'none'}")
    from .executor import connect, local_cluster, quiet_shutdown
    from .report import write_index
    from .report.runner import load_study

    module = load_study(study)
    with ExitStack() as stack:
        silence = stack.enter_context(quiet_shutdown())
        client = None
        if args.scheduler == "local":
            client = stack.enter_context(local_cluster())
        elif args.scheduler:
            client = stack.enter_context(connect(args.scheduler, timeout=args.timeout))
        where = ("in-process" if client is None else
                 f"on {len(client.scheduler_info()['workers'])} Dask workers ({args.scheduler})")
        print(f"robustness study {study.id}: {args.samples} samples per design, {where}",
              file=sys.stderr)
        from threadpoolctl import threadpool_limits

        # BLAS on one thread, as `suspctl report` runs (the chunks pin it on every worker
        # too): the same command gives the same bytes whatever the machine's threads
        with threadpool_limits(limits=1, user_api="blas"):
            if entry == ROBUST_HOOK:
                from .report.robust_section import robust_report
                from .robustness import design_sets

                path = robust_report(study.id, study.title,
                                     design_sets(module, fast=args.fast), args.out,
                                     args.samples, executor=client, fast=args.fast)
            else:
                path = module.main(args.out, fast=args.fast, samples=args.samples,
                                   executor=client)
        stack.callback(silence)  # runs first on unwinding: before the client closes
    write_index(args.out)
    print(f"report: {path}")
    return 0


def _cmd_export(args) -> int:
    from .report.store import check_out_dir
    from .studies import find_studies, select_studies

    check_out_dir(args.out)  # before anything heavy is imported or built (minutes)
    (study,) = select_studies(find_studies(args.designs), [args.study])
    from .errors import CompilerNotFoundError, ExportError, SampleTimeError
    from .implement.export import c_identifier, delayed_discrete_design, export_design
    from .implement.sampled import sampled_design
    from .report.runner import load_study

    module = load_study(study)
    if getattr(module, "export_designs", None) is None:
        raise UnknownNameError(
            f"study {args.study!r} hands no designs over: it has no module-level "
            "export_designs(fast) returning DesignSet(s) or {name: design} (see the README, "
            "'Robustness of your own study')")
    from .robustness.plan import exported_designs

    designs = exported_designs(module, fast=args.fast, names=[args.design])
    if args.design not in designs:
        raise UnknownNameError(f"study {args.study!r} has no design {args.design!r}; its "
                               f"designs: {', '.join(designs)}")
    design = designs[args.design]
    ctrl = getattr(design, "controller", None)
    try:
        if getattr(ctrl, "isdtime", lambda strict: False)(strict=True):
            # made in discrete time: exported at its own rate, not resampled
            if abs(args.dt - float(ctrl.dt)) > 1e-9 * float(ctrl.dt):
                raise SampleTimeError(
                    f"{args.design} is made in discrete time at dt = {float(ctrl.dt):g} s; "
                    f"give --dt {float(ctrl.dt):g} (at another rate it is another design)")
            sampled = delayed_discrete_design(design, args.delay)
        else:
            sampled = sampled_design(design, args.dt, args.delay)
        out = export_design(sampled, args.out, name=c_identifier(args.design))
    except (SampleTimeError, ExportError, CompilerNotFoundError, TypeError) as err:
        print(f"suspctl: {err}", file=sys.stderr)
        return 2
    print(f"{args.study} {args.design}: dt = {sampled.dt:g} s ({1 / sampled.dt:g} Hz), "
          f"{sampled.delay} sample(s) of delay, {sampled.controller.nstates} states")
    print("inputs (sensors, then any road channels):")
    for name, u in out["inputs"]:
        print(f"  {name:<24} [{u}]")
    print("outputs (forces):")
    for name, u in out["outputs"]:
        print(f"  {name:<24} [{u}]")
    for key in ("h", "c", "fmu"):
        print(f"wrote {out[key]}")
    return 0


def _scheduler(text: str) -> str:
    """argparse type of --scheduler: 'local' or a checked address (exit 2 otherwise)."""
    if text == "local":
        return text
    from .executor import check_address

    try:
        check_address(text)
    except InvalidAddressError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return text


def _positive_seconds(text: str, hint: str) -> float:
    """``text`` as a finite number of seconds above 0, else argparse's error with ``hint``."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r}: {hint}")
    return value


def _timeout(text: str) -> float:
    """argparse type of --timeout: a finite number of seconds above 0."""
    return _positive_seconds(text, "give a finite number of seconds above 0 (e.g. 10)")


def _sample_time(text: str) -> float:
    """argparse type of --dt: a finite sample time above 0 [s]."""
    return _positive_seconds(text, "give the controller's sample time in seconds, finite "
                                   "and above 0 (e.g. 1e-3 for 1 kHz)")


def _delay(text: str) -> int:
    """argparse type of --delay: a whole number of samples >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give a whole number of samples >= 0") \
            from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: a computation delay is >= 0 samples")
    return value


def _samples(text: str) -> int:
    """argparse type of --samples: a whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give a whole number >= 1") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: need at least one sample")
    return value


def _add_designs_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--designs", default="designs",
                   help="folder of design scripts (default: ./designs)")


def _add_out_option(p: argparse.ArgumentParser, what: str = "output folder") -> None:
    p.add_argument("--out", default="reports", help=f"{what} (default: reports)")


def _add_run_options(p: argparse.ArgumentParser, fast_help: str) -> None:
    """--out, --designs and --fast of the commands that run design scripts."""
    _add_out_option(p)
    _add_designs_option(p)
    p.add_argument("--fast", action="store_true", help=fast_help)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="suspctl",
        description="Control-design workbench for vehicle suspensions.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p_list = sub.add_parser("list", help="list studies and parameter presets")
    _add_designs_option(p_list)
    p_list.set_defaults(func=_cmd_list)

    p_modes = sub.add_parser("modes", help="modal table (frequencies, damping) of presets")
    p_modes.add_argument("presets", nargs="*", metavar="PRESET")
    p_modes.add_argument("--all", action="store_true", help="every preset")
    p_modes.add_argument("--car", action="append", metavar="FILE",
                         help="a car as a TOML file (repeatable); see suspctl.carfile")
    p_modes.set_defaults(func=_cmd_modes)

    p_report = sub.add_parser("report", help="run design scripts and write HTML reports")
    p_report.add_argument("studies", nargs="*", metavar="STUDY",
                          help="study ids (default: all)")
    _add_run_options(p_report, "short runs (fewer GA generations) for a quick check")
    p_report.add_argument("--jobs", type=_samples, default=None, metavar="N",
                          help="studies run at once, one process each (default: the "
                               "number of cores; the reports do not depend on it)")
    p_report.set_defaults(func=_cmd_report)

    p_show = sub.add_parser("show", help="print a report's paper-vs-ours table and specs")
    p_show.add_argument("studies", nargs="+", metavar="STUDY")
    _add_out_option(p_show, "report folder")
    p_show.set_defaults(func=_cmd_show)

    p_rob = sub.add_parser("robust", help="robustness study: Monte Carlo and worst case, "
                                          "in-process or on a Dask cluster")
    p_rob.add_argument("study", metavar="STUDY", help="a robustness study id (robustness)")
    p_rob.add_argument("--samples", type=_samples, required=True, metavar="N",
                       help="Monte Carlo samples per design and car")
    p_rob.add_argument("--scheduler", default=None, type=_scheduler, metavar="ADDRESS|local",
                       help="Dask scheduler address (tcp://host:8786), or 'local' for a "
                            "LocalCluster on this machine (default: in-process)")
    p_rob.add_argument("--timeout", type=_timeout, default=10.0, metavar="SECONDS",
                       help="how long to wait for the scheduler to answer (default 10 s)")
    _add_run_options(p_rob, "short design tuning and worst-case searches (quick check)")
    p_rob.set_defaults(func=_cmd_robust)

    p_exp = sub.add_parser("export", help="a study's design, sampled, as C source and an "
                                          "FMI 2.0 co-simulation FMU")
    p_exp.add_argument("study", metavar="STUDY", help="a study id (e.g. comparison)")
    p_exp.add_argument("design", metavar="DESIGN",
                       help="the design as the study's results name it (e.g. lqr.quarter)")
    p_exp.add_argument("--dt", type=_sample_time, required=True, metavar="SECONDS",
                       help="sample time of the controller [s]")
    p_exp.add_argument("--delay", type=_delay, default=0, metavar="SAMPLES",
                       help="computation delay in samples (default 0)")
    p_exp.add_argument("--out", required=True, metavar="DIR",
                       help="folder for DIR/<name>.h, DIR/<name>.c and DIR/<name>.fmu")
    _add_designs_option(p_exp)
    p_exp.add_argument("--fast", action="store_true", help="the study's short tuning")
    p_exp.set_defaults(func=_cmd_export)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``suspctl`` command; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments without the program name (default: ``sys.argv[1:]``).
    """
    args = _parser().parse_args(argv)
    try:
        return args.func(args)
    except BrokenPipeError:  # e.g. piped into head
        return 0
    except UnknownNameError as err:
        print(f"suspctl: {err}", file=sys.stderr)
        return 2
    except (FileNotFoundError, CarFileError) as err:
        print(f"suspctl: {err}", file=sys.stderr)
        return 2
    except (SchedulerUnreachableError, InvalidRangeError, InvalidAddressError,
            InvalidStudyIdError, ReportWriteError, ResultsFileError, TooLargeError) as err:
        _print(f"suspctl: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
