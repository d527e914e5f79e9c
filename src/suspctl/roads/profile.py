"""The road-profile base class and the validation every profile shares."""

from __future__ import annotations

import numpy as np

from ..params import validate_fields

__all__ = ["Profile"]

#: A profile's coordinate: distance along the road [m] or time [s].
DOMAINS = ("space", "time")


class Profile:
    """Base class: ``height(s)`` [m] and ``slope(s)`` [m per unit of s] at positions
    (``domain="space"``, s in m) or times (``domain="time"``, s in s).

    Subclasses are frozen dataclasses whose numeric fields are declared with
    :func:`suspctl.params.param_field` (unit and rule); construction validates them
    (a bad value raises ``ValueError`` naming the class, the field and the rule) and
    the domain.

    Attributes
    ----------
    domain : {"space", "time"}
        What ``s`` is: distance [m] (driven at a vehicle speed) or time [s].
    smooth : bool
        False when the slope has Dirac jumps (no velocity form).
    """

    domain: str = "space"
    smooth: bool = True

    def __post_init__(self):
        validate_fields(self)
        if self.domain not in DOMAINS:
            raise ValueError(f"{type(self).__name__}.domain = {self.domain!r}: must be "
                             "'space' or 'time'")

    def height(self, s) -> np.ndarray:  # pragma: no cover - abstract
        """Road height [m] at ``s``.

        Parameters
        ----------
        s : array_like
            Positions [m] (space profiles) or times [s] (time profiles).

        Returns
        -------
        ndarray
            Same shape as ``s``.
        """
        raise NotImplementedError

    def slope(self, s) -> np.ndarray:  # pragma: no cover - abstract
        """Derivative of the height with respect to ``s`` [m/m or m/s], same shape
        as ``s``; raises ``ValueError`` for profiles with jumps (``smooth`` False).

        Parameters
        ----------
        s : array_like
            Where, as for :meth:`height`.
        """
        raise NotImplementedError

    def breaks(self, s0: float, s1: float) -> np.ndarray:
        """Where the profile is not smooth in ``[s0, s1]``: every position [m or s] at
        which the height, its slope or its curvature jumps (the ends of a bump, the
        edges of a step or a pulse, the corners of a triangle), sorted.  A simulation
        that steps exactly to these points meets the road as it is, not a sampled
        ramp across its corners.  Smooth profiles have none.

        Parameters
        ----------
        s0, s1 : float
            The span searched [m or s], ``s0 <= s1``.

        Returns
        -------
        ndarray
            The positions, sorted, each once.
        """
        return np.zeros(0)

    def _pieces(self, s0: float, s1: float, points) -> np.ndarray:
        """``points`` (array_like) inside ``[s0, s1]``, sorted, each once."""
        p = np.unique(np.asarray(points, dtype=float).ravel())
        return p[(p >= s0) & (p <= s1)]

    def _periodic(self, s0: float, s1: float, start: float, period: float,
                  offsets) -> np.ndarray:
        """``start + k period + offset`` for whole k >= 0, inside ``[s0, s1]``."""
        lo = max(0, int(np.floor((s0 - start) / period)) - 1)
        hi = int(np.ceil((s1 - start) / period)) + 1
        if hi < lo:
            return np.zeros(0)
        k = np.arange(lo, hi + 1)[:, None]
        pts = start + k * period + np.asarray(offsets, dtype=float)[None, :]
        return self._pieces(s0, s1, pts[pts >= start])

    @property
    def unit_of_s(self) -> str:
        """Unit of the coordinate s: ``"m"`` (space) or ``"s"`` (time)."""
        return "m" if self.domain == "space" else "s"

    def _between(self, s, start: float, length: float):
        """``s`` as an array and the mask ``start <= s <= start + length``."""
        s = np.asarray(s, dtype=float)
        return s, (s >= start) & (s <= start + length)

    def _on_support(self, s, start: float, length: float, shape):
        """``shape(u)`` of ``u = s - start`` where ``start <= s <= start + length``, 0
        elsewhere: evaluated on the support only (a bump under a long run is mostly
        flat road)."""
        s, inside = self._between(s, start, length)
        out = np.zeros(s.shape)
        out[inside] = shape(s[inside] - start)
        return out
