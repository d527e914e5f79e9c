"""Uncertain cars: a validated parameter set plus ranges for named quantities.

An :class:`UncertainCar` is a nominal parameter set (any of :mod:`suspctl.params`)
together with

* :class:`Range` -- a continuous quantity between two bounds: a mass, inertia,
  stiffness or damping field of the parameter set (dotted paths such as
  ``"front.damping"``), or the vehicle ``"speed"`` [m/s].  Bounds are absolute (SI) or
  relative to the nominal value (``Range.tolerance("tyre_stiffness", 0.10)`` is ±10 %).
  The values are uniform between the bounds, or ``distribution="normal"``: a normal
  distribution centred between them with the bounds at ±2σ, truncated there.
  ``also=`` names further fields scaled by the same factor (e.g. the pitch inertia
  with the sprung mass at a constant radius of gyration, or both axles' dampers).
* :class:`Choice` -- a discrete quantity, e.g. the ISO 8608 ``"road_class"``.

Every bound is validated when the car is built: an unknown field, lower > upper, a
range that crosses zero or any bound that would make the field non-physical raise
:class:`~suspctl.errors.UnknownNameError` or :class:`~suspctl.errors.InvalidRangeError`
naming the field and the fix.

The rows of its box (every vertex, a full grid) are here (:func:`structured_rows`,
with the memory check every set of samples passes); its random and Latin-hypercube
samples are :mod:`suspctl.uncertain.sampling`'s.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidRangeError, UnknownNameError, unknown
from ..plants.batch import field_unit, field_value, replace_field
from ..roads import ISO8608_CLASSES

__all__ = ["Range", "Choice", "UncertainCar", "structured_rows", "sample_bytes"]

#: Quantities that are not fields of the parameter set.
SPECIAL = ("speed", "road_class")
_LINEAR_UNITS = {"kg", "kg·m²", "N/m", "N·s/m"}


@dataclass(frozen=True)
class Range:
    """A continuous uncertain quantity.

    Attributes
    ----------
    name : str
        A field of the parameter set (dotted path) or ``"speed"`` [m/s].
    low, high : float
        Bounds, in SI units -- or, with ``relative=True``, as fractions of the nominal
        value (``-0.1, 0.1`` is ±10 %).
    relative : bool
    distribution : {"uniform", "normal"}
        ``"normal"``: mean halfway, σ a quarter of the width, truncated at the bounds.
    also : tuple of str
        Other fields multiplied by the same factor ``value / nominal``.
    """

    name: str
    low: float
    high: float
    relative: bool = False
    distribution: str = "uniform"
    also: tuple = ()

    def __post_init__(self):
        for label in ("low", "high"):
            v = getattr(self, label)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                    or not math.isfinite(float(v)):
                raise InvalidRangeError(f"Range({self.name!r}).{label} = {v!r}: must be a "
                                        "finite number")
            object.__setattr__(self, label, float(v))
        if self.low > self.high:
            raise InvalidRangeError(
                f"Range({self.name!r}): lower bound {self.low:g} > upper bound {self.high:g}; "
                "swap them")
        if self.distribution not in ("uniform", "normal"):
            raise InvalidRangeError(f"Range({self.name!r}).distribution = "
                                    f"{self.distribution!r}: must be 'uniform' or 'normal'")
        if self.relative and self.low <= -1.0:
            raise InvalidRangeError(
                f"Range({self.name!r}): relative lower bound {self.low:+.0%} crosses zero "
                "(the value would be <= 0); use a fraction above -1")
        object.__setattr__(self, "also", tuple(self.also))

    @classmethod
    def tolerance(cls, name: str, fraction: float, **kwargs) -> Range:
        """``nominal · (1 ± fraction)``, e.g. ``Range.tolerance("damping", 0.15)``.

        Parameters
        ----------
        name : str
            The field path of the uncertain quantity (``"front.damping"``).
        fraction : float
            Relative half-width, >= 0 (0.15 for ±15 %).
        **kwargs
            Further :class:`Range` fields (``distribution``, ``also``, ...).

        Returns
        -------
        Range
        """
        if not (math.isfinite(fraction) and fraction >= 0):
            raise InvalidRangeError(f"tolerance of {name!r} = {fraction!r}: must be >= 0")
        return cls(name, -fraction, fraction, relative=True, **kwargs)


@dataclass(frozen=True)
class Choice:
    """A discrete uncertain quantity (equally likely values), e.g. the road class.

    Attributes
    ----------
    name : str
        The quantity: ``"road_class"`` (ISO 8608 classes ``"A"``-``"H"``) or a field
        path of the parameter set.
    values : tuple
        The possible values (in the field's unit for a field).
    """

    name: str
    values: tuple

    def __post_init__(self):
        object.__setattr__(self, "values", tuple(self.values))
        if not self.values:
            raise InvalidRangeError(f"Choice({self.name!r}) has no values")
        if self.name == "road_class":
            for v in self.values:
                if v not in ISO8608_CLASSES:
                    raise unknown("ISO 8608 road class", v, ISO8608_CLASSES)


@dataclass(frozen=True)
class _Dim:
    """A resolved dimension: absolute bounds and the nominal value."""

    name: str
    low: float
    high: float
    nominal: float
    distribution: str = "uniform"
    also: tuple = ()
    choices: tuple = ()

    @property
    def discrete(self) -> bool:
        return bool(self.choices)

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Values for unit-interval draws ``u`` (choices as indices)."""
        if self.discrete:
            return np.minimum(np.floor(u * len(self.choices)), len(self.choices) - 1)
        if self.low == self.high:
            return np.full_like(u, self.low)
        if self.distribution == "normal":
            from scipy.stats import truncnorm

            mid, sigma = 0.5 * (self.low + self.high), 0.25 * (self.high - self.low)
            return truncnorm.ppf(u, -2.0, 2.0, loc=mid, scale=sigma)
        return self.low + u * (self.high - self.low)


@dataclass(frozen=True)
class UncertainCar:
    """A nominal car and the ranges of its uncertain quantities.

    Parameters
    ----------
    params : parameter set
        The nominal car (validated, e.g. ``presets.get("study002").params``).
    uncertain : sequence of Range or Choice
        The uncertain quantities: parameter fields (by dotted path), ``"speed"`` and
        ``"road_class"``; each name at most once.
    speed : float
        Nominal vehicle speed [m/s] (used when ``"speed"`` is not uncertain).
    road_class : str
        Nominal ISO 8608 class (used when ``"road_class"`` is not uncertain).
    name : str
        How reports name the uncertain car.
    """


    params: object
    uncertain: tuple
    speed: float = 20.0
    road_class: str = "C"
    name: str = "uncertain car"
    dims: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not dataclasses.is_dataclass(self.params):
            raise TypeError(f"params must be a suspctl parameter set, got "
                            f"{type(self.params).__name__}")
        object.__setattr__(self, "uncertain", tuple(self.uncertain))
        if not (isinstance(self.speed, (int, float)) and math.isfinite(self.speed)
                and self.speed > 0):
            raise InvalidRangeError(f"UncertainCar.speed = {self.speed!r}: must be > 0 [m/s]")
        if self.road_class not in ISO8608_CLASSES:
            raise unknown("ISO 8608 road class", self.road_class, ISO8608_CLASSES)
        seen, dims = set(), []
        for q in self.uncertain:
            if not isinstance(q, (Range, Choice)):
                raise TypeError(f"uncertain quantities are Range or Choice, got {q!r}")
            if q.name in seen:
                raise InvalidRangeError(f"{q.name!r} is given twice; give each quantity once")
            seen.add(q.name)
            dims.append(self._resolve(q))
        object.__setattr__(self, "dims", tuple(dims))

    # -- validation -------------------------------------------------------------
    def _resolve(self, q) -> _Dim:
        if isinstance(q, Choice):
            if q.name != "road_class":
                raise UnknownNameError(f"discrete uncertain quantity {q.name!r}: only "
                                       "'road_class' is discrete; use Range for fields")
            return _Dim(q.name, 0.0, len(q.values) - 1.0, float(q.values.index(self.road_class))
                        if self.road_class in q.values else 0.0, choices=q.values)
        if q.name == "road_class":
            raise InvalidRangeError("road_class is discrete: use Choice('road_class', "
                                    "('B', 'C', 'D'))")
        nominal = self.speed if q.name == "speed" else self._field_nominal(q.name)
        if q.relative and nominal == 0 and q.high > q.low:
            raise InvalidRangeError(
                f"Range({q.name!r}): a relative range (Range.tolerance or relative=True) of a "
                f"field whose nominal value is 0 is empty ({q.low:+.0%}..{q.high:+.0%} of 0); "
                f"give absolute bounds, e.g. Range({q.name!r}, 0.0, 100.0)")
        low, high = ((nominal * (1 + q.low), nominal * (1 + q.high)) if q.relative
                     else (q.low, q.high))
        for f in q.also:
            self._field_nominal(f)
            if f == q.name or f in SPECIAL:
                raise InvalidRangeError(f"Range({q.name!r}).also = {q.also!r}: name other "
                                        "fields of the parameter set")
        if q.name == "speed":
            if low <= 0:
                raise InvalidRangeError(f"speed range [{low:g}, {high:g}] m/s reaches zero or "
                                        "below; the road model needs a forward speed > 0")
        else:
            self._check_value(q.name, low, q)
            self._check_value(q.name, high, q)
            if q.also and nominal == 0:
                raise InvalidRangeError(
                    f"{q.name!r}: its nominal value is 0, so the fields {list(q.also)} "
                    "cannot be scaled with it (also= scales by value/nominal); give them "
                    "their own Range")
            for f in q.also:
                fn = self._field_nominal(f)
                for v in (low, high):
                    self._check_value(f, fn * v / nominal, q)
        return _Dim(q.name, float(low), float(high), float(nominal), q.distribution, q.also)

    def _field_nominal(self, path: str) -> float:
        if path in SPECIAL:
            return self.speed
        unit = field_unit(self.params, path)  # raises UnknownNameError naming valid fields
        if unit not in _LINEAR_UNITS:
            raise InvalidRangeError(
                f"field {path!r} [{unit}] cannot be uncertain: only masses, inertias, "
                "stiffnesses and damping coefficients (which enter the model linearly) are "
                "supported")
        return field_value(self.params, path)

    def _check_value(self, path: str, value: float, q) -> None:
        if value < 0 or (value == 0 and field_unit(self.params, path) != "N·s/m"):
            raise InvalidRangeError(
                f"Range({q.name!r}) gives {path} = {value:g}, which crosses zero: a "
                f"{field_unit(self.params, path)} value must stay > 0; narrow the range")
        try:
            replace_field(self.params, path, float(value))
        except ValueError as err:
            raise InvalidRangeError(f"Range({q.name!r}) gives a non-physical {path}: {err}") \
                from None

    # -- properties ---------------------------------------------------------------
    @property
    def names(self) -> tuple:
        return tuple(d.name for d in self.dims)

    def nominal_row(self) -> np.ndarray:
        """The nominal car as one sample row."""
        return np.array([d.nominal for d in self.dims], dtype=float)

    def fields_of(self, values: np.ndarray) -> dict:
        """``{field path: values}`` of the parameter fields for sample rows ``values``
        (N, d), including the ``also`` fields; for :func:`suspctl.plants.plant_batch`.

        Parameters
        ----------
        values : array_like
            Sample rows (N, d), one column per quantity (:attr:`names`).
        """
        values = np.atleast_2d(values)
        out = {}
        for k, d in enumerate(self.dims):
            if d.name in SPECIAL:
                continue
            out[d.name] = values[:, k]
            for f in d.also:
                out[f] = self._field_nominal(f) * values[:, k] / d.nominal
        return out

    def speeds(self, values: np.ndarray) -> np.ndarray:
        """Vehicle speed [m/s] of each sample row.

        Parameters
        ----------
        values : array_like
            Sample rows (N, d), one column per quantity (:attr:`names`).
        """
        values = np.atleast_2d(values)
        if "speed" in self.names:
            return values[:, self.names.index("speed")].astype(float)
        return np.full(values.shape[0], float(self.speed))

    def road_classes(self, values: np.ndarray) -> list:
        """ISO 8608 class of each sample row.

        Parameters
        ----------
        values : array_like
            Sample rows (N, d), one column per quantity (:attr:`names`).
        """
        values = np.atleast_2d(values)
        if "road_class" in self.names:
            k = self.names.index("road_class")
            ch = self.dims[k].choices
            return [ch[int(i)] for i in values[:, k]]
        return [self.road_class] * values.shape[0]

    def params_at(self, row) -> object:
        """The parameter set of one sample row (validated).

        Parameters
        ----------
        row : array_like
            One sample row (d,).
        """
        p = self.params
        for f, v in self.fields_of(np.asarray(row, dtype=float)[None]).items():
            p = replace_field(p, f, float(v[0]))
        return p

    def vertex_params(self) -> list:
        """Parameter sets at every vertex of the box of the *plant* fields (speed and
        road class left out): the vertices of a polytope of plants for robust
        synthesis, e.g. ``[plant(p, road="velocity") for p in car.vertex_params()]``."""
        fields = [k for k, d in enumerate(self.dims) if d.name not in SPECIAL]
        rows = structured_rows(self, "vertices", 2)
        keep = np.unique(rows[:, fields], axis=0) if fields else np.zeros((1, 0))
        out = []
        for r in keep:
            row = self.nominal_row()
            row[fields] = r
            out.append(self.params_at(row))
        return out

    def describe(self, row) -> dict:
        """``{quantity: value}`` of one sample row (road class by name).

        Parameters
        ----------
        row : array_like
            One sample row (d,).
        """
        row = np.asarray(row, dtype=float)
        return {d.name: (d.choices[int(row[k])] if d.discrete else float(row[k]))
                for k, d in enumerate(self.dims)}


def structured_rows(car: UncertainCar, method: str, levels: int) -> np.ndarray:
    """Every sample row (n, d) of the ``"vertices"`` or ``"grid"`` design of ``car``:
    each continuous quantity at its two bounds (vertices) or ``levels`` evenly spaced
    values (grid), each choice by index, all combinations.

    Parameters
    ----------
    car : UncertainCar
        The uncertain quantities (the columns).
    method : {"vertices", "grid"}
        Corners of the box or a full grid.
    levels : int
        Values per continuous quantity on the grid (ignored by ``"vertices"``).
    """
    axes = _structured_axes(car, method, levels)
    count = math.prod(a.size for a in axes)
    _check_sample_memory(car, count, f"the {method} design")
    if not axes:
        return np.empty((1, 0))
    # the rows of itertools.product (the last quantity varies fastest), without tuples
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1).reshape(-1, len(car.dims))


def _structured_axes(car: UncertainCar, method: str, levels: int) -> list:
    axes = []
    for d in car.dims:
        if d.discrete:
            axes.append(np.arange(len(d.choices), dtype=float))
        elif method == "vertices":
            axes.append(np.array([d.low, d.high]) if d.high > d.low else np.array([d.low]))
        else:
            axes.append(np.linspace(d.low, d.high, levels))
    return axes


def sample_bytes(car: UncertainCar, n: int) -> int:
    """Memory of ``n`` samples of ``car`` [bytes]: the rows (n x d float64) twice (the
    chunks and their concatenation).

    Parameters
    ----------
    car : UncertainCar
        The uncertain car (d = its number of quantities).
    n : int
        Number of samples.
    """
    return 2 * 8 * int(n) * max(len(car.dims), 1)


def _check_sample_memory(car: UncertainCar, n: int, what: str) -> None:
    from ..memory import check_fits

    check_fits(sample_bytes(car, n), f"{what}: {n} samples of {len(car.dims)} quantities",
               "Draw fewer samples (Latin-hypercube samples cover the box with far fewer "
               "than a fine grid), fewer grid levels or quantities, or analyse the samples "
               "in chunks (sample_rows(car, n, start=, stop=)) on a Dask scheduler.")
