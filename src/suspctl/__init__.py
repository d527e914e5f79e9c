"""suspctl: a control-design workbench for vehicle suspensions.

Data flows one way: `errors`/`signals`/`docstrings`/`memory`/`_kernels`/`executor`
-> `fields`/`vehicle_ranges`/`params`/`carfile`/`presets` -> `plants` -> `display`/`plotting`
-> `model`/`roads`/`sim`/`covariance`/`scenario`/`closedloop`/`uncertain` -> `nonlinear`
-> `analysis`/`streaming` -> `design` -> `implement` -> `specs`/`robustness`/`robust` -> `report`
-> `studies`/`cli`.
Shared helpers come first; parameters build plants; results show themselves (tables,
plots) from what they are handed; roads, simulation, covariances and closed loops use
plants; designs use the analyses; implement takes designs to the car (sensors,
sampling, export); specs and the robustness studies measure designs; reports draw
them. The README says the same, and tests/test_packaging.py checks both against every
import (none forms a loop).
"""

import importlib

__version__ = "0.1.0"

# Loaded on first use (PEP 562), so ``import suspctl`` and the ``suspctl`` command start
# without importing python-control, SciPy and matplotlib (``suspctl --help`` < 1 s).
_LAZY = {"params": ("params", None), "plants": ("plants", None), "presets": ("presets", None),
         "roads": ("roads", None), "signals": ("signals", None),
         "simulate": ("sim", "simulate"), "simulate_batch": ("sim", "simulate_batch")}

__all__ = ["params", "plants", "presets", "roads", "signals", "simulate", "simulate_batch",
           "__version__"]


def __getattr__(name: str):
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'suspctl' has no attribute {name!r}") from None
    value = importlib.import_module(f".{module}", __name__)
    if attr is not None:
        value = getattr(value, attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
