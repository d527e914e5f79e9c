"""Where chunks of samples run: in-process, or on the workers of a Dask cluster.

Every analysis and sampling call takes ``executor=``:

* ``None`` -- in this process, one chunk after another;
* ``"local"`` -- a :class:`dask.distributed.LocalCluster` sized to the machine (one
  single-threaded worker process per core), started for the call and closed after it;
* a scheduler address (``"tcp://10.0.0.5:8786"``) -- connect, run, disconnect; an
  unreachable address raises :class:`~suspctl.errors.SchedulerUnreachableError`
  naming it after :data:`CONNECT_TIMEOUT` seconds;
* a :class:`dask.distributed.Client` -- use it as is (not closed).

A chunk is a pure function of its arguments (the seed of its samples travels with
it), and results are put back in chunk order, so the result is the same bits
whichever executor runs it.  A worker that dies mid-run loses its tasks; the
scheduler runs them again on another worker (``distributed.scheduler.allowed-failures``).
"""

from __future__ import annotations

import math
import os
import re
import socket
import time
from contextlib import contextmanager

from .errors import InvalidAddressError, MissingDependencyError, SchedulerUnreachableError

__all__ = ["run_chunks", "connect", "local_cluster", "check_address", "check_timeout", "CONNECT_TIMEOUT",
           "PROGRESS_MIN_CHUNKS", "SCHEMES", "quiet_shutdown", "probe", "SHUTDOWN_LOGGERS"]

#: Loggers silenced while a cluster shuts down: a worker or the scheduler closing its
#: end of a connection first logs ``CommClosedError: Stream is closed`` tracebacks
#: that say nothing about the (finished, correct) run.
SHUTDOWN_LOGGERS = ("distributed", "tornado.application", "asyncio")

#: Protocols of a scheduler address (``tcp`` when none is given).
SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")

_ADDRESS = re.compile(r"(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?"
                      r"(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>[0-9]{1,5})/?")

#: Seconds to wait for a scheduler to answer before giving up.
CONNECT_TIMEOUT = 10.0
#: Runs with at least this many chunks show a progress bar (``progress=None``).
PROGRESS_MIN_CHUNKS = 8


def _distributed():
    try:
        import distributed
    except ImportError as err:  # pragma: no cover - dask is a dependency
        raise MissingDependencyError(
            "dask.distributed is needed for executor='local' or a scheduler address: "
            "python3 -m pip install 'dask[distributed]'") from err
    return distributed


def check_address(address: str) -> tuple[str, str, int]:
    """The ``(scheme, host, port)`` of a scheduler address, checked before connecting.

    Parameters
    ----------
    address : str
        ``tcp://host:port`` (or ``host:port``, or another scheme of :data:`SCHEMES`).

    Returns
    -------
    tuple
        ``(scheme, host, port)``.

    Raises
    ------
    suspctl.errors.InvalidAddressError
        For anything else (``garbage``, ``tcp://``, ``http://host:9``, a port outside
        1-65535), saying what an address looks like.
    """
    how = ("give a Dask scheduler address such as tcp://10.0.0.5:8786 (schemes: "
           f"{', '.join(SCHEMES)}), or 'local' for a LocalCluster on this machine")
    match = _ADDRESS.fullmatch(address.strip()) if isinstance(address, str) else None
    if match is None:
        raise InvalidAddressError(f"scheduler address {address!r} is not host:port; {how}")
    scheme = (match["scheme"] or "tcp").lower()
    if scheme not in SCHEMES:
        raise InvalidAddressError(f"scheduler address {address!r}: {scheme}:// is not a Dask "
                                  f"protocol; {how}")
    port = int(match["port"])
    if not 1 <= port <= 65535:
        raise InvalidAddressError(f"scheduler address {address!r}: port {port} is outside "
                                  f"1-65535; {how}")
    return scheme, match["host"].strip("[]"), port


def check_timeout(timeout) -> float:
    """``timeout`` as a float if it is a finite number of seconds above 0.

    Parameters
    ----------
    timeout : float or str
        Seconds to wait for a scheduler.

    Raises
    ------
    suspctl.errors.InvalidAddressError
        For a negative, zero, infinite or NaN value, or a non-number.
    """
    try:
        value = float(timeout)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise InvalidAddressError(f"timeout {timeout!r}: give a finite number of seconds "
                                  "above 0 (e.g. 10)")
    return value


def probe(address: str, timeout: float = CONNECT_TIMEOUT) -> None:
    """Check that something listens at a ``tcp``/``tls`` scheduler address (a plain TCP
    connection, no Client), so a closed port or a silent host is named before any work.

    Parameters
    ----------
    address : str
        The scheduler's address (:func:`check_address`).
    timeout : float
        How long to wait [s].

    Raises
    ------
    suspctl.errors.SchedulerUnreachableError
        Nothing answers there within ``timeout``.
    suspctl.errors.InvalidAddressError
        The address or timeout is not one.
    """
    scheme, host, port = check_address(address)
    timeout = check_timeout(timeout)
    if scheme in ("tcp", "tls"):
        _probe(host, port, timeout, address)


def _probe(host: str, port: int, timeout: float, address: str) -> None:
    """Fail fast when nothing listens at ``host:port`` (no Client is made)."""
    start = time.monotonic()
    try:
        with socket.create_connection((host, port), timeout=timeout):
            pass
    except OSError as err:
        waited = time.monotonic() - start
        raise SchedulerUnreachableError(
            f"no Dask scheduler answered at {address!r} (after {waited:.1f} s of at most "
            f"{timeout:g} s: {err}); check the address and port (e.g. tcp://host:8786) and "
            "that `dask scheduler` is running there, or use --scheduler local") from None


def connect(address: str, timeout: float = CONNECT_TIMEOUT):
    """A :class:`dask.distributed.Client` connected to ``address``.

    Parameters
    ----------
    address : str
        The scheduler's address, e.g. ``"tcp://10.0.0.5:8786"``.
    timeout : float
        How long to wait for the scheduler [s].


    Raises
    ------
    SchedulerUnreachableError
        If no scheduler answers at ``address`` within ``timeout`` seconds.
    suspctl.errors.InvalidAddressError
        For an address or timeout that is not one (:func:`check_address`,
        :func:`check_timeout`), before anything is tried.

    Notes
    -----
    A plain TCP connection is tried first (``tcp``/``tls``), so a closed port fails at
    once and a silent host after ``timeout``; a Client that fails to start is closed
    at once rather than by its finaliser (which waited 20 s more).
    """
    scheme, host, port = check_address(address)
    timeout = check_timeout(timeout)
    if scheme in ("tcp", "tls"):
        _probe(host, port, timeout, address)
    distributed = _distributed()
    client = distributed.Client.__new__(distributed.Client)
    try:
        client.__init__(address, timeout=timeout, set_as_default=False)
        return client
    except Exception as err:  # noqa: BLE001 -- whatever answered there, it is no scheduler
        _close_now(client)
        what = ("" if isinstance(err, (OSError, TimeoutError)) else
                "something answered there but it is not a Dask scheduler: ")
        raise SchedulerUnreachableError(
            f"no Dask scheduler answered at {address!r} within {timeout:g} s ({what}"
            f"{type(err).__name__}: {err}); check the address and port (e.g. tcp://host:8786) "
            "and that `dask scheduler` is running there, or use --scheduler local") from None


def _close_now(client) -> None:
    """Close a half-started Client at once (its finaliser would wait 2 x timeout)."""
    try:
        client.close(timeout=0.5)
    except Exception:  # noqa: BLE001 -- nothing to keep from a client that never started
        pass
    try:
        client.status = "closed"  # so that __del__ has nothing left to wait for
    except Exception:  # noqa: BLE001
        pass


@contextmanager
def quiet_shutdown():
    """Yield a function that silences :data:`SHUTDOWN_LOGGERS`; restore them on exit.

    Call the function once the run's results are in, just before the client and
    cluster close (``ExitStack.callback``), so errors during the run still show.
    """
    import logging

    loggers = [logging.getLogger(name) for name in SHUTDOWN_LOGGERS]
    levels = [lg.level for lg in loggers]

    def silence():
        for lg in loggers:
            lg.setLevel(logging.CRITICAL + 1)

    try:
        yield silence
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


@contextmanager
def local_cluster(n_workers: int | None = None):
    """A :class:`dask.distributed.LocalCluster` on the loopback interface for many calls.

    One single-threaded worker process per core (or ``n_workers``), no dashboard;
    started once, so every ``executor=`` call inside the ``with`` block shares it, and
    closed (quietly: see :func:`quiet_shutdown`) on leaving it.

    Parameters
    ----------
    n_workers : int, optional
        Worker processes (default :func:`os.cpu_count`).

    Yields
    ------
    dask.distributed.Client

    Raises
    ------
    ValueError
        ``n_workers`` that is no whole number >= 1.
    """
    if n_workers is not None and (isinstance(n_workers, bool) or
                                  not isinstance(n_workers, int) or n_workers < 1):
        raise ValueError(f"n_workers = {n_workers!r}: give a whole number of workers >= 1 "
                         "(or None: one per core)")
    distributed = _distributed()
    n = n_workers or os.cpu_count() or 1
    with quiet_shutdown() as silence, \
            distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                     dashboard_address=None, host="127.0.0.1") as cluster, \
            distributed.Client(cluster, set_as_default=False) as client:
        try:
            yield client
        finally:
            silence()


@contextmanager
def _client(executor):
    """Yield a Client (or None for in-process) and close what was opened here."""
    if executor is None:
        yield None
        return
    if isinstance(executor, str):
        if executor == "local":
            with local_cluster() as client:
                yield client
            return
        client = connect(executor)
        with quiet_shutdown() as silence:
            try:
                yield client
            finally:
                silence()
                client.close()
        return
    if hasattr(executor, "submit") and hasattr(executor, "gather"):
        yield executor
        return
    raise TypeError(f"executor = {executor!r}: give None, 'local', a scheduler address or a "
                    "dask.distributed.Client")


def _one_blas_thread(fn, *args):
    """``fn(*args)`` with BLAS on one thread, wherever it runs (this process or a
    worker): a multi-threaded BLAS sums in another order and moves the last bits of
    a figure, so the same command gives the same bytes whatever the threads."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return fn(*args)


def run_chunks(fn, tasks, executor=None, progress: bool | None = None, label: str = "chunks"):
    """``[fn(*args) for args in tasks]``, in order, on the chosen executor, each task
    with BLAS on one thread (the same figures whatever the machine's threads).

    Parameters
    ----------
    fn : callable
        A module-level function (picklable); pure in its arguments.
    tasks : list of tuple
    executor : None, "local", str or dask.distributed.Client
    progress : bool, optional
        Show a tqdm bar; default: when there are at least :data:`PROGRESS_MIN_CHUNKS`
        chunks (tqdm hides itself when stderr is not a terminal).
    label : str

    Returns
    -------
    list
        One result per task, in task order.
    """
    from tqdm.auto import tqdm

    tasks = list(tasks)
    show = (len(tasks) >= PROGRESS_MIN_CHUNKS) if progress is None else bool(progress)
    bar = tqdm(total=len(tasks), desc=label, unit="chunk", disable=not show or None,
               leave=False)
    try:
        with _client(executor) as client:
            if client is None:
                out = []
                for args in tasks:
                    out.append(_one_blas_thread(fn, *args))
                    bar.update(1)
                return out
            distributed = _distributed()
            futures = [client.submit(_one_blas_thread, fn, *args, pure=False)
                       for args in tasks]
            index = {f.key: k for k, f in enumerate(futures)}
            out = [None] * len(tasks)
            for fut in distributed.as_completed(futures, loop=client.loop):
                out[index[fut.key]] = fut.result()
                bar.update(1)
            return out
    finally:
        bar.close()
