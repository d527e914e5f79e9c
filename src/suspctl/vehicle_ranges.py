"""Ranges of road vehicles, and a warning for a value outside them.

The warning is for a field or a natural frequency outside them, and names the unit the
value was probably written in.

Two ranges guard every field.  The rules and machine bounds of :mod:`suspctl.fields`
refuse a value no machine can have, with :class:`ValueError`.  The wider net of
:data:`VEHICLE_RANGES` warns (:class:`suspctl.errors.VehicleRangeWarning`) on a value valid for a machine but outside the range of road vehicles, from a small car
to a heavy truck, naming the field, the range and the unit the value was probably
written in (``spring_stiffness = 42`` is 42 N/m: "42e3 if it was in kN/m"); and
:data:`MODE_RANGES_HZ` does the same for the natural frequencies
(:func:`warn_outside_vehicle_modes`, called by :func:`suspctl.analysis.modes` on a
parameter set).  Ranges of road vehicles (warning only; a 0 damping, tyre damping or
anti-roll bar is exempt):

=====================================  ================  ===========
field                                  range             unit
=====================================  ================  ===========
sprung_mass (QuarterCar: one corner)   50 - 1e4          kg
sprung_mass (half car)                 100 - 2e4         kg
sprung_mass (FullCar)                  200 - 4e4         kg
unsprung_mass                          5 - 1000          kg
spring_stiffness                       5e3 - 1e6         N/m
damping                                100 - 1e5         N·s/m
tyre_stiffness                         5e4 - 5e6         N/m
tyre_damping                           0 - 1e4           N·s/m
spring/damper_motion_ratio             0.2 - 1.5         -
pitch_inertia                          50 - 5e5          kg·m²
roll_inertia                           20 - 2e5          kg·m²
axle_roll_inertia                      1 - 5000          kg·m²
front/rear_distance, pitch_arm         0.2 - 10          m
left/right_distance                    0.2 - 1.5         m
track_width, front/rear_track,         0.5 - 3           m
spring_track
front/rear_anti_roll_bar               100 - 1e6         N·m/rad
seat mass / stiffness / damping        10 - 300 / 500 - 5e5 / 10 - 2e4  kg, N/m, N·s/m
absorber mass / stiffness / damping    0.1 - 1000 / 1 - 1e7 / 0 - 1e5   kg, N/m, N·s/m
body modes (heave, pitch, roll)        0.3 - 5           Hz
seat mode                              0.3 - 10          Hz
wheel hop                              3 - 30            Hz
=====================================  ================  ===========
"""

from __future__ import annotations

import math
from dataclasses import fields

__all__ = ["VEHICLE_RANGES", "MODE_RANGES_HZ", "warn_outside_vehicle_ranges",
           "warn_outside_vehicle_modes"]

#: Range of road vehicles of each field, ``{(class name or "*", field): (low, high)}``
#: in the field's SI unit (the table in the module docstring); outside it
#: :func:`warn_outside_vehicle_ranges` warns.  A class-specific key wins over ``"*"``.
VEHICLE_RANGES = {
    ("QuarterCar", "sprung_mass"): (50.0, 1e4),
    ("HalfCarPitch", "sprung_mass"): (100.0, 2e4),
    ("HalfCarRoll", "sprung_mass"): (100.0, 2e4),
    ("FullCar", "sprung_mass"): (200.0, 4e4),
    ("*", "unsprung_mass"): (5.0, 1000.0),
    ("*", "spring_stiffness"): (5e3, 1e6),
    ("*", "damping"): (100.0, 1e5),
    ("*", "tyre_stiffness"): (5e4, 5e6),
    ("*", "tyre_damping"): (0.0, 1e4),
    ("*", "spring_motion_ratio"): (0.2, 1.5),
    ("*", "damper_motion_ratio"): (0.2, 1.5),
    ("*", "pitch_inertia"): (50.0, 5e5),
    ("*", "roll_inertia"): (20.0, 2e5),
    ("*", "axle_roll_inertia"): (1.0, 5000.0),
    ("*", "front_distance"): (0.2, 10.0),
    ("*", "rear_distance"): (0.2, 10.0),
    ("*", "pitch_arm"): (0.2, 10.0),
    ("*", "left_distance"): (0.2, 1.5),
    ("*", "right_distance"): (0.2, 1.5),
    ("*", "track_width"): (0.5, 3.0),
    ("*", "front_track"): (0.5, 3.0),
    ("*", "rear_track"): (0.5, 3.0),
    ("*", "spring_track"): (0.5, 3.0),
    ("*", "front_anti_roll_bar"): (100.0, 1e6),
    ("*", "rear_anti_roll_bar"): (100.0, 1e6),
    ("Seat", "mass"): (10.0, 300.0),
    ("Seat", "stiffness"): (500.0, 5e5),
    ("Seat", "damping"): (10.0, 2e4),
    ("Absorber", "mass"): (0.1, 1000.0),
    ("Absorber", "stiffness"): (1.0, 1e7),
    ("Absorber", "damping"): (0.0, 1e5),
}

#: Fields for which 0 is a meaningful choice, not a slip (no damper, no bar).
_ZERO_OK = {"damping", "tyre_damping", "front_anti_roll_bar", "rear_anti_roll_bar"}

#: Range of road vehicles of the undamped natural frequencies by mode name [Hz].
MODE_RANGES_HZ = {"heave": (0.3, 5.0), "pitch": (0.3, 5.0), "roll": (0.3, 5.0),
                  "seat": (0.3, 10.0), "wheel hop": (3.0, 30.0)}

#: Unit slips to suggest per SI unit: (factor the value was probably short by, the
#: unit it was probably written in).
_SLIPS = {
    "kg": ((1e3, "t"), (1e-3, "g")),
    "N/m": ((1e3, "kN/m or N/mm"), (1e-3, "N/km?")),
    "N·s/m": ((1e3, "kN·s/m or N·s/mm"),),
    "kg·m²": ((1e3, "t·m²"), (1e-6, "kg·mm²")),
    "m": ((1e-3, "mm"), (1e-2, "cm"), (1e3, "km")),
    "N·m/rad": ((180 / math.pi, "N·m/deg"), (1e3, "kN·m/rad")),
    "-": ((1e-2, "%"),),
}


def _range_of(owner: str, name: str):
    return VEHICLE_RANGES.get((owner, name), VEHICLE_RANGES.get(("*", name)))


def warn_outside_vehicle_ranges(obj) -> list[str]:
    """Warn (:class:`suspctl.errors.VehicleRangeWarning`) for every field of ``obj``
    outside :data:`VEHICLE_RANGES`, naming the field, the range and the likely unit.

    Parameters
    ----------
    obj : dataclass instance
        A parameter set (its own fields; nested parts check themselves).

    Returns
    -------
    list of str
        The warning messages (empty when every field is in range).
    """
    import warnings

    from .errors import VehicleRangeWarning

    owner = type(obj).__name__
    messages = []
    for f in fields(obj):
        bounds = _range_of(owner, f.name) if "rule" in f.metadata else None
        value = getattr(obj, f.name, None) if bounds is not None else None
        if bounds is None or not isinstance(value, float):
            continue
        if value == 0.0 and f.name in _ZERO_OK:
            continue
        lo, hi = bounds
        if lo <= value <= hi:
            continue
        unit = f.metadata.get("unit", "")
        hint = ""
        for factor, written in _SLIPS.get(unit, ()):
            if lo <= value * factor <= hi:
                hint = (f"; {value * factor:g} {unit} if it was written in {written} "
                        "(give SI units)")
                break
        messages.append(f"{owner}.{f.name} = {value:g} {unit}: outside the range of road "
                        f"vehicles ({lo:g} - {hi:g} {unit}){hint}")
    for m in messages:
        warnings.warn(m, VehicleRangeWarning, stacklevel=4)
    return messages


def warn_outside_vehicle_modes(analysis, owner: str = "car") -> list[str]:
    """Warn (:class:`suspctl.errors.VehicleRangeWarning`) for every undamped mode of
    a passive car outside :data:`MODE_RANGES_HZ` (a mode at 0.002 Hz is a spring
    given in kN/m, not a car).

    Parameters
    ----------
    analysis : ModalAnalysis
        :func:`suspctl.analysis.modes` of a parameter set (its ``undamped`` modes).
    owner : str
        How the message names the car.

    Returns
    -------
    list of str
        The warning messages.
    """
    import warnings

    from .errors import VehicleRangeWarning

    messages = []
    for m in getattr(analysis, "undamped", ()):
        bounds = MODE_RANGES_HZ.get(m.name)
        if bounds is None:
            continue
        lo, hi = bounds
        if not lo <= m.frequency_hz <= hi:
            messages.append(
                f"{owner}: {m.name} mode at {m.frequency_hz:.3g} Hz is outside the range of "
                f"road vehicles ({lo:g} - {hi:g} Hz); check the units of the stiffnesses "
                "(N/m) and masses (kg) -- the parameters' own warnings name the field")
    for msg in messages:
        warnings.warn(msg, VehicleRangeWarning, stacklevel=3)
    return messages
