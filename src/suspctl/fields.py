"""Validated dataclass fields carrying their SI unit and rule as metadata.

Each field is checked against its rule and against the bounds of any machine.

All values are SI: masses in kg, inertias in kg·m², stiffnesses in N/m, damping
coefficients in N·s/m, lengths in m.  Every class validates itself on construction
(``__post_init__``): masses, inertias and stiffnesses must be finite and > 0, damping
coefficients finite and >= 0, lengths finite and > 0, positions finite.  A violation
raises :class:`ValueError` naming the field, the value and the rule, so a wrong number
never reaches a model.

Every field is also bounded to what any machine can be (:data:`MACHINE_BOUNDS`, an
error outside): a mass from 1 g to 1e8 kg (the heaviest land machines are about
1.4e7 kg), an inertia from 1e-6 to 1e10 kg·m², a stiffness from 1e-3 to 1e12 N/m, a
damping coefficient up to 1e10 N·s/m, a length from 0.1 mm to 1 km (a position within
±1 km).  These bounds keep every mode, gain and response a finite float64 (a 1e-300 kg
wheel gave a 4.8e305 Hz mode, a 5e-324 N/m spring NaN rows); they are not a road
vehicle's range -- a value far from a car's
(:data:`suspctl.vehicle_ranges.VEHICLE_RANGES`) is a warning,
a value outside these an error.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, field, fields
from numbers import Real

from .vehicle_ranges import warn_outside_vehicle_ranges

__all__ = ["param_field", "validate_fields", "check_number", "units", "MACHINE_BOUNDS"]

# rule name -> (predicate, human-readable rule)
_RULES = {
    "positive": (lambda v: math.isfinite(v) and v > 0, "must be finite and > 0"),
    "nonnegative": (lambda v: math.isfinite(v) and v >= 0, "must be finite and >= 0"),
    "finite": (math.isfinite, "must be finite"),
    "nonzero": (lambda v: math.isfinite(v) and v != 0, "must be finite and non-zero"),
}


#: Unit -> (lowest magnitude above 0, highest magnitude) of any machine's parameter;
#: a value outside is refused (see the module docstring).  A 0 where the rule allows
#: it (a damping, a position) is always accepted.
MACHINE_BOUNDS = {
    "kg": (1e-3, 1e8),
    "kg·m²": (1e-6, 1e10),
    "N/m": (1e-3, 1e12),
    "N·s/m": (1e-6, 1e10),
    "m": (1e-4, 1e3),
    "N·m/rad": (1e-3, 1e12),  # anti-roll bars (0 allowed: no bar)
    "-": (1e-6, 1e6),  # ratios and counts (motion ratios, a road's waviness or cycles)
}


def _check_bounds(owner: str, name: str, value: float, unit: str, rule: str) -> None:
    bounds = MACHINE_BOUNDS.get(unit)
    if bounds is None or (value == 0 and rule in ("nonnegative", "finite")):
        return
    lo, hi = bounds
    magnitude = abs(value)
    if rule in ("nonnegative", "finite") and magnitude < lo:
        return  # a tiny damping or offset is harmless: only its size above is bounded
    if not lo <= magnitude <= hi:
        raise ValueError(
            f"{owner}.{name} = {value!r} {unit}: outside what any machine can be "
            f"({'|value| ' if rule == 'finite' else ''}{lo:g} to {hi:g} {unit}; "
            "suspctl.params.MACHINE_BOUNDS) -- check the unit (SI) and the exponent")


def param_field(unit: str, rule: str, default=MISSING):
    """A dataclass field carrying its SI unit and validation rule as metadata.

    :func:`validate_fields` checks every such field; ``None`` passes when it is the
    field's default (an optional value).

    Parameters
    ----------
    unit : str
        SI unit of the field, e.g. ``"N/m"`` (``"m or s"`` for a road coordinate).
    rule : {"positive", "nonnegative", "finite", "nonzero"}
        What the value must satisfy (finite in every case).
    default : float or None, optional
        Default value; no default when omitted.

    Returns
    -------
    dataclasses.Field
    """
    if rule not in _RULES:
        raise ValueError(f"rule = {rule!r}: must be one of {', '.join(_RULES)}")
    metadata = {"unit": unit, "rule": rule}
    if default is MISSING:
        return field(metadata=metadata)
    return field(default=default, metadata=metadata)


def check_number(owner: str, name: str, value, rule: str) -> float:
    """``value`` as a float if it is a real number obeying ``rule``, else a
    ``ValueError`` naming ``owner.name``, the value and the rule.

    Parameters
    ----------
    owner : str
        Class name shown in the message.
    name : str
        Field name shown in the message.
    value : object
        The value to check.
    rule : {"positive", "nonnegative", "finite", "nonzero"}
        What the value must satisfy.

    Returns
    -------
    float
    """
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(
            f"{owner}.{name} = {value!r}: must be a real number ({_RULES[rule][1]})"
        )
    predicate, text = _RULES[rule]
    if not predicate(float(value)):
        raise ValueError(f"{owner}.{name} = {value!r}: {text}")
    return float(value)


def validate_fields(obj) -> None:
    """Validate (and coerce to float) every field of a frozen dataclass that carries a
    rule (:func:`param_field`); ``None`` passes where it is the field's default.

    Parameters
    ----------
    obj : dataclass instance
        Called from its ``__post_init__``.

    Raises
    ------
    ValueError
        Naming the class, the field, the value and the rule, or the
        :data:`MACHINE_BOUNDS` a value lies outside.
    """
    owner = type(obj).__name__
    for f in fields(obj):
        rule = f.metadata.get("rule")
        if rule is None:
            continue
        value = getattr(obj, f.name)
        if value is None and f.default is None:
            continue
        number = check_number(owner, f.name, value, rule)
        _check_bounds(owner, f.name, number, f.metadata.get("unit", ""), rule)
        object.__setattr__(obj, f.name, number)
    warn_outside_vehicle_ranges(obj)


def units(params) -> dict[str, str]:
    """SI unit of every numeric field of a parameter object, by field name.

    Parameters
    ----------
    params : dataclass instance
        A parameter set (or a road profile).

    Returns
    -------
    dict
        ``{field_name: unit}`` for the fields declared with :func:`param_field`.
    """
    return {f.name: f.metadata["unit"] for f in fields(params) if "unit" in f.metadata}
