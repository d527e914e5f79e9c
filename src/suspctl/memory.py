"""How much memory a piece of work may take, and refusing what cannot fit.

Work that cannot fit is refused before anything is allocated (issue 21).

The budget is :data:`BUDGET_FRACTION` of the memory available now (``MemAvailable``
of ``/proc/meminfo``, or a cgroup's limit when lower), or the environment variable
``SUSPCTL_MEMORY_LIMIT`` (bytes) when set.  Half, not all: an array is usually
followed by a copy (a concatenation, a reduction's temporaries), and other programs
run on the machine too.
"""

from __future__ import annotations

import os

from .errors import TooLargeError

__all__ = ["BUDGET_FRACTION", "available_bytes", "budget_bytes", "check_fits", "gib"]

#: Share of the available memory one request may take.
BUDGET_FRACTION = 0.5


def available_bytes() -> int:
    """Memory available to this process now [bytes] (``MemAvailable``, cgroup limit)."""
    avail = None
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    except OSError:
        pass
    if avail is None:
        try:
            avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            avail = 8 * 2 ** 30
    for path in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            with open(path, encoding="ascii") as fh:
                text = fh.read().strip()
            if text.isdigit():
                avail = min(avail, int(text))
        except OSError:
            pass
    return int(avail)


def budget_bytes() -> int:
    """Largest single request accepted [bytes] (see the module docstring)."""
    env = os.environ.get("SUSPCTL_MEMORY_LIMIT")
    if env:
        try:
            return int(float(env))
        except ValueError:
            raise TooLargeError(f"SUSPCTL_MEMORY_LIMIT = {env!r}: give a number of bytes "
                                "(e.g. 8e9)") from None
    return int(BUDGET_FRACTION * available_bytes())


def gib(nbytes: float) -> str:
    """``nbytes`` as text in GiB (or MiB below 1 GiB).

    Parameters
    ----------
    nbytes : float
        A size [bytes].
    """
    if nbytes >= 2 ** 30:
        return f"{nbytes / 2 ** 30:.3g} GiB"
    return f"{nbytes / 2 ** 20:.3g} MiB"


def check_fits(nbytes: float, what: str, way_out: str) -> None:
    """Refuse ``what`` (needing ``nbytes``) with :class:`TooLargeError` when it exceeds
    :func:`budget_bytes`.

    Parameters
    ----------
    nbytes : float
        Estimated memory of the work [bytes].
    what : str
        The work, for the message (``"simulate_batch of 20000 designs"``).
    way_out : str
        How to do it within memory (``reduce=``, ``outputs=``, chunking, Dask).
    """
    budget = budget_bytes()
    if nbytes > budget:
        raise TooLargeError(
            f"{what} needs about {gib(nbytes)} of memory, more than the {gib(budget)} allowed "
            f"({BUDGET_FRACTION:.0%} of the {gib(available_bytes())} available; "
            f"SUSPCTL_MEMORY_LIMIT overrides): refused before allocating. {way_out}")
