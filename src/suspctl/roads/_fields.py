"""Field helpers every deterministic road profile shares.

They give validated heights and coordinates, former keyword names, and the coordinate's
units per second."""

from __future__ import annotations

import functools
import warnings

from ..params import param_field
from .speed import vehicle_speed

_S = "m or s"  # unit of a profile coordinate (space or time domain)


def _old_names(renamed: dict):
    """Accept a profile's former keyword names (``start=``, ``amplitude=``) with a
    DeprecationWarning, and keep them readable as properties: every profile now
    names its size ``height_m`` / ``amplitude_m`` [m] and its start ``at``."""
    def decorate(cls):
        init = cls.__init__

        @functools.wraps(init)
        def __init__(self, *args, **kwargs):
            for old, new in renamed.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{cls.__name__}: give {new}= only ({old}= is its "
                                        "former name)")
                    warnings.warn(f"{cls.__name__}({old}=...) is now {cls.__name__}({new}=...)",
                                  DeprecationWarning, stacklevel=2)
                    kwargs[new] = kwargs.pop(old)
            init(self, *args, **kwargs)

        cls.__init__ = __init__
        for old, new in renamed.items():
            setattr(cls, old, property(lambda self, _n=new: getattr(self, _n),
                                       doc=f"Former name of ``{new}``."))
        return cls

    return decorate


def _height():
    """A road height field [m]: finite, non-zero (negative: a pothole, a step down)."""
    return param_field("m", "nonzero")


def _coordinate(rule: str = "finite", default=0.0):
    """A field in the unit of the profile coordinate (m in space, s in time)."""
    return param_field(_S, rule, default)


def _time_scale(profile, speed) -> float:
    """Units of the profile's coordinate per second: the speed for space profiles."""
    if profile.domain == "time":
        return 1.0
    if speed is None:
        raise ValueError(f"{type(profile).__name__} is defined in space: give the speed [m/s]")
    return vehicle_speed(speed)
