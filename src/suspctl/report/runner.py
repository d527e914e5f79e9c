"""Running design scripts (the ``suspctl report`` command)."""

from __future__ import annotations

import importlib.util
import os
import sys
import time
import traceback
from pathlib import Path

from ..errors import ReportWriteError
from .document import write_index

__all__ = ["load_study", "run_studies", "longest_first"]

#: Environment variables by which a BLAS or OpenMP library loaded in a worker starts
#: on one thread.
_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def load_study(study):
    """Import a design script (a :class:`suspctl.studies.Study`) as a module.

    Parameters
    ----------
    study : suspctl.studies.Study
        The study; its ``path`` is the script and its ``id`` names the module.
    """
    spec = importlib.util.spec_from_file_location(f"suspctl_design_{study.id}", study.path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _run_one(study, out_dir: Path, fast: bool) -> tuple:
    """Run one study (in this process or a worker): ``(id, seconds, error or None)``."""
    from threadpoolctl import threadpool_limits

    t0 = time.perf_counter()
    try:
        # import first: numpy, scipy and the solvers each bring their own BLAS, and a
        # limit reaches only the libraries loaded when it is set
        module = load_study(study)
        with threadpool_limits(limits=1, user_api="blas"):
            module.main(out_dir, fast=fast)
    except ReportWriteError as err:  # a full disk, no permission: the cause, no traceback
        return study.id, time.perf_counter() - t0, str(err)
    except Exception:  # noqa: BLE001 -- keep going: one broken study must not hide the others
        return study.id, time.perf_counter() - t0, traceback.format_exc()
    return study.id, time.perf_counter() - t0, None


def _line(text: str) -> None:
    """One whole line to stderr in one write: lines of parallel workers never mix."""
    sys.stderr.write(text + "\n")
    sys.stderr.flush()


def _start_line(study) -> None:
    _line(f"  {study.id:<11} started")


def _run_in_worker(study, out_dir: Path, fast: bool) -> tuple:
    # a worker is a process of its own: a BLAS loaded later still (an import inside a
    # study's function) starts on one thread too
    for var in _THREAD_VARIABLES:
        os.environ[var] = "1"
    _start_line(study)
    return _run_one(study, out_dir, fast)


def longest_first(studies) -> list:
    """``studies`` in the order parallel workers should start them: the longest first
    (by their ``run_seconds`` hint; those without one after them, in the order given),
    so that a long study does not start last and run alone at the end.

    Parameters
    ----------
    studies : sequence of suspctl.studies.Study
        The studies to run.
    """
    studies = list(studies)
    return sorted(studies, key=lambda s: -(getattr(s, "run_seconds", None) or 0.0))


def run_studies(studies, out_dir: str | Path = "reports", fast: bool = False,
                workers: int = 1) -> int:
    """Run each study's ``main(out_dir, fast)`` with progress, then write the index.

    A study that fails is reported (with its traceback) and the others still run;
    the return value is the number of failures (the command's exit status).

    Parameters
    ----------
    studies : sequence of suspctl.studies.Study
        The studies to run, in order.
    out_dir : str or Path
        Folder of the reports (one sub-folder per study, plus ``index.html``).
    fast : bool
        Passed to each study's ``main``: coarser grids and fewer samples.
    workers : int
        Studies run at once, each in its own process (``1``: one after the other in
        this process), started longest first (:func:`longest_first`).  Every study is
        independent and seeded, and runs on one BLAS thread wherever it runs, so the
        reports do not depend on ``workers``.

    Notes
    -----
    BLAS runs on one thread while the studies run (:func:`threadpoolctl.threadpool_limits`,
    set after a study's imports: numpy, scipy and the solvers each load their own
    OpenBLAS, and one left at two threads per study made two parallel studies spin
    on each other, each nearly twice as slow):
    a short search (the fast mode's two-generation PD tuning) can end at another point
    when the summation order of a multi-threaded BLAS changes the last bits, so one
    thread makes the report the same on every machine and equal to what the tests
    (``OPENBLAS_NUM_THREADS=1``) record; on the small matrices of a car, threads only
    cost time.
    """
    out_dir = Path(out_dir)
    studies = list(studies)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers = {workers!r}: give a whole number of processes >= 1")
    workers = min(workers, max(1, len(studies)))
    failures = []
    start = time.perf_counter()

    def done(sid, seconds, error):
        if error is None:
            _line(f"  {sid:<11} {seconds:6.1f} s  -> {out_dir / sid / 'index.html'}")
            return
        failures.append(sid)
        print(f"\nstudy {sid} failed after {seconds:.1f} s:\n{error}", file=sys.stderr,
              flush=True)

    if workers == 1:
        for study in studies:
            _start_line(study)
            done(*_run_one(study, out_dir, fast))
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        # spawned workers: a clean interpreter each (no forked locks or threads)
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            jobs = [pool.submit(_run_in_worker, s, out_dir, fast)
                    for s in longest_first(studies)]
            for job in as_completed(jobs):
                done(*job.result())
    index = write_index(out_dir)
    print(f"{len(studies) - len(failures)} of {len(studies)} reports in "
          f"{time.perf_counter() - start:.1f} s; index: {index}")
    return len(failures)
