"""Cars as TOML files: reading and writing them, and the record a file holds.

Files are read by :func:`load_car` and :func:`load_preset` and written by
:func:`car_toml` and :func:`save_car`; the record a file holds is :class:`Preset`, a
named car with its provenance (:mod:`suspctl.presets` re-exports it and holds the seed
studies' cars).

A car file holds one top-level table named after the parameter class in snake case
-- ``[quarter_car]``, ``[half_car_pitch]``, ``[half_car_roll]`` or ``[full_car]`` --
whose keys are the dataclass fields (:mod:`suspctl.params`, SI units), with a
sub-table for every nested part (``[half_car_pitch.front]``, ``[full_car.fl]``,
``[full_car.seat]``, ``[full_car.absorber]``).  A full car may give a corner's
values per axle, as data sheets do: ``[full_car.front]`` and ``[full_car.rear]`` fill
both corners of their axle, a corner table (``[full_car.fl]``) overrides its axle's
keys, and an axle table may also hold the axle's ``track`` [m] and ``anti_roll_bar``
[N·m/rad] (the car's ``front_track``, ``front_anti_roll_bar``, ...)::

    # pickup.toml: a pickup truck's rear corner
    name = "pickup"                          # optional: defaults to the file name
    description = "Pickup truck, rear corner, laden"
    source = "manufacturer data sheet"       # optional
    assumptions = ["tyre damping neglected"] # optional, printed by reports

    [quarter_car]
    sprung_mass = 600.0        # kg
    unsprung_mass = 70.0       # kg
    spring_stiffness = 40e3    # N/m
    damping = 3e3              # N·s/m
    tyre_stiffness = 300e3     # N/m

A full car by axle::

    [full_car]
    sprung_mass = 2100.0
    # ... inertias and distances ...
    front_anti_roll_bar = 30e3   # N·m/rad (or anti_roll_bar in [full_car.front])

    [full_car.front]
    unsprung_mass = 55.0
    spring_stiffness = 60e3
    spring_motion_ratio = 0.7    # wheel rate = 60e3 * 0.7**2 N/m
    damping = 4e3
    tyre_stiffness = 260e3
    track = 1.62                 # m

    [full_car.rear]
    # ...

    [full_car.rl]
    unsprung_mass = 62.0         # overrides [full_car.rear] for this corner

The values are validated exactly like the dataclasses (the same rules: finite, > 0,
...); a file that does not parse, an unknown key, a missing key or a value of the
wrong type raises :class:`suspctl.errors.CarFileError` naming the file and the key
(``pickup.toml: [quarter_car] damping = "3e3": must be a number``).  Files are parsed
with :mod:`tomllib`, never evaluated.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .errors import CarFileError
from .params import Absorber, Corner, FullCar, HalfCarPitch, HalfCarRoll, QuarterCar, Seat

__all__ = ["CAR_TABLES", "Preset", "car_toml", "load_car", "load_preset", "save_car",
           "MAX_CAR_FILE_BYTES", "MAX_NESTING"]

#: Largest car file read [bytes]; a real one is a few kB.
MAX_CAR_FILE_BYTES = 1 * 2 ** 20
#: Deepest nesting of arrays/tables read (a car file needs 3).
MAX_NESTING = 32

#: Top-level table name -> parameter class.
CAR_TABLES = {
    "quarter_car": QuarterCar,
    "half_car_pitch": HalfCarPitch,
    "half_car_roll": HalfCarRoll,
    "full_car": FullCar,
}

#: Optional top-level keys describing the car (everything else must be the car table).
ABOUT_KEYS = {"name": str, "description": str, "source": str, "assumptions": list,
              "notes": list}

_PARTS = (Corner, Seat, Absorber)


def _part_class(cls, f: dataclasses.Field):
    """The nested parameter class of a field (Corner, Seat, Absorber) or None."""
    annotation = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", "")
    for part in _PARTS:
        if re.search(rf"\b{part.__name__}\b", str(annotation)):
            return part
    return None


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


#: Keys of an axle table (``[full_car.front]``) that are the full car's per-axle
#: fields rather than corner fields: key -> FullCar field pattern (``{axle}``).
AXLE_KEYS = {"track": "{axle}_track", "anti_roll_bar": "{axle}_anti_roll_bar"}


def _expand_axles(table: dict, where: str, file: str) -> dict:
    """The full-car table with its ``front``/``rear`` axle tables spread over the
    axle's two corners (a corner table's keys override its axle's) and the axle keys
    of :data:`AXLE_KEYS` moved to the car's fields (``front_track``, ...)."""
    table = dict(table)
    corner_keys = {f.name for f in dataclasses.fields(Corner)}
    for axle in ("front", "rear"):
        if axle not in table:
            continue
        values = table.pop(axle)
        if not isinstance(values, dict):
            raise CarFileError(f"{file}: [{where}.{axle}] must be a table of Corner fields "
                               f"or {', '.join(AXLE_KEYS)}, got {_toml_type(values)}")
        unknown = [k for k in values if k not in corner_keys and k not in AXLE_KEYS]
        if unknown:
            raise CarFileError(
                f"{file}: [{where}.{axle}] unknown key{'s' if len(unknown) > 1 else ''} "
                f"{', '.join(map(repr, unknown))}; an axle table takes the Corner fields "
                f"({', '.join(sorted(corner_keys))}) and {', '.join(AXLE_KEYS)}")
        for key, pattern in AXLE_KEYS.items():
            if key in values:
                target = pattern.format(axle=axle)
                if target in table:
                    raise CarFileError(
                        f"{file}: [{where}] {target} and [{where}.{axle}] {key} both given; "
                        "keep one")
                table[target] = values[key]
        shared = {k: v for k, v in values.items() if k in corner_keys}
        for corner in (axle[0] + "l", axle[0] + "r"):
            own = table.get(corner, {})
            if not isinstance(own, dict):
                continue  # _build names the wrong type
            table[corner] = {**shared, **own}
    return table


def _build(cls, table: dict, where: str, file: str):
    """A ``cls`` instance from a TOML table, every problem named by file and key."""
    if not isinstance(table, dict):
        raise CarFileError(f"{file}: [{where}] must be a table of {cls.__name__} fields, "
                           f"got {type(table).__name__} {table!r}")
    if cls is FullCar:
        table = _expand_axles(table, where, file)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = [k for k in table if k not in fields]
    if unknown:
        raise CarFileError(
            f"{file}: [{where}] unknown key{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(map(repr, unknown))}; {cls.__name__} fields: {', '.join(fields)}")
    kwargs = {}
    for name, f in fields.items():
        part = _part_class(cls, f)
        if name not in table:
            if part is not None and f.default is None and "None" in str(f.type):
                continue  # optional part (seat, absorber)
            if f.default is dataclasses.MISSING or (part is not None):
                what = f"a [{where}.{name}] table" if part is not None else f"key {name!r}"
                if cls is FullCar and part is Corner:
                    axle = "front" if name[0] == "f" else "rear"
                    what += f" (or a [{where}.{axle}] table for both {axle} corners)"
                unit = f.metadata.get("unit")
                raise CarFileError(f"{file}: [{where}] is missing {what}"
                                   + (f" [{unit}]" if unit else ""))
            continue
        value = table[name]
        if part is not None:
            kwargs[name] = _build(part, value, f"{where}.{name}", file)
            continue
        rule = f.metadata.get("rule")
        expects_number = rule is not None or "float" in str(f.type)
        if expects_number and not _is_number(value):
            unit = f.metadata.get("unit", "")
            raise CarFileError(
                f"{file}: [{where}] {name} = {value!r}: must be a number"
                + (f" [{unit}]" if unit else "") + f", got {_toml_type(value)}")
        if not expects_number and not isinstance(value, str):
            raise CarFileError(f"{file}: [{where}] {name} = {value!r}: must be a string, "
                               f"got {_toml_type(value)}")
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except ValueError as err:  # the dataclass's own rule, re-said with the file
        raise CarFileError(f"{file}: [{where}] {err}") from None


def _toml_type(value) -> str:
    return {bool: "a boolean", str: "a string", list: "an array", dict: "a table"}.get(
        type(value), type(value).__name__)


def _nesting(text: str) -> int:
    """Deepest bracket nesting of a TOML text outside strings and comments (an upper
    bound on what tomllib would recurse into)."""
    depth = deepest = 0
    quote = None
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if quote:
            if c == "\\" and quote == '"':
                i += 2
                continue
            if c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        elif c in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in "]}":
            depth = max(depth - 1, 0)
        i += 1
    return deepest


def _parse(path: Path) -> dict:
    try:
        if path.is_dir():
            raise CarFileError(f"{path}: is a folder, not a TOML car file")
        with open(path, "rb") as fh:  # bounded: /dev/zero or a huge file is refused
            raw = fh.read(MAX_CAR_FILE_BYTES + 1)
    except FileNotFoundError:
        raise FileNotFoundError(f"car file {str(path)!r} does not exist") from None
    except OSError as err:
        raise CarFileError(f"{path}: cannot be read ({type(err).__name__}: {err})") from None
    if len(raw) > MAX_CAR_FILE_BYTES:
        raise CarFileError(f"{path}: larger than {MAX_CAR_FILE_BYTES} bytes; a car file is a "
                           "few kB of TOML (is this the right file?)")
    if b"\x00" in raw:
        raise CarFileError(f"{path}: a binary file (or UTF-16), not a UTF-8 TOML car file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise CarFileError(f"{path}: not UTF-8 text (byte {err.start}: {err.reason}); save "
                           "the car file as UTF-8") from None
    if text.count("[") + text.count("{") > MAX_NESTING and _nesting(text) > MAX_NESTING:
        raise CarFileError(f"{path}: arrays or tables nested deeper than {MAX_NESTING} "
                           "levels; a car file needs 3")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise CarFileError(f"{path}: not valid TOML ({err})") from None
    except RecursionError:
        raise CarFileError(f"{path}: nested too deeply to parse") from None


def _car_and_about(path: Path):
    data = _parse(path)
    file = str(path)
    tables = [k for k in data if k in CAR_TABLES]
    others = [k for k in data if k not in CAR_TABLES and k not in ABOUT_KEYS]
    if others:
        raise CarFileError(
            f"{file}: unknown top-level key{'s' if len(others) > 1 else ''} "
            f"{', '.join(map(repr, others))}; a car file has one of the tables "
            f"{', '.join(f'[{t}]' for t in CAR_TABLES)} and optionally "
            f"{', '.join(ABOUT_KEYS)}")
    if len(tables) != 1:
        raise CarFileError(
            f"{file}: needs exactly one car table, one of "
            f"{', '.join(f'[{t}]' for t in CAR_TABLES)}; found "
            f"{', '.join(f'[{t}]' for t in tables) or 'none'}")
    about = {}
    for key, kind in ABOUT_KEYS.items():
        if key not in data:
            continue
        value = data[key]
        if not isinstance(value, kind) or (kind is list and not all(
                isinstance(v, str) for v in value)):
            want = "a string" if kind is str else "an array of strings"
            raise CarFileError(f"{file}: {key} = {value!r}: must be {want}")
        about[key] = tuple(value) if kind is list else value
    table = tables[0]
    return _build(CAR_TABLES[table], data[table], table, file), about


def load_car(path: str | Path):
    """The parameter set (``QuarterCar`` ... ``FullCar``) in a TOML car file.

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Raises
    ------
    suspctl.errors.CarFileError
        (a ``ValueError``) naming the file and the key: a folder, a binary, UTF-16 or
        non-UTF-8 file, one larger than :data:`MAX_CAR_FILE_BYTES` (at most that much
        is read) or nested deeper than :data:`MAX_NESTING`, invalid TOML, no or several
        car tables, an unknown or missing key, a value of the wrong type, or a value
        that breaks the dataclass's rule.
    FileNotFoundError
        If the file does not exist.
    """
    return _car_and_about(Path(path))[0]


@dataclass(frozen=True)
class Preset:
    """A named parameter set with its provenance.

    Attributes
    ----------
    name : str
        The preset's name (what :func:`get` takes).
    study : str or None
        Seed study id ("000" ... "004"), or None for a literature car.
    source : str
        Title of the document the values come from.
    description : str
        One line saying what the car is.
    params : QuarterCar | HalfCarPitch | HalfCarRoll | FullCar
        The validated parameters (SI units).
    assumptions : tuple of str
        Every value the document omits, with the value chosen and why.
    notes : tuple of str
        How the document's table was read (mislabels, duplicates, derived values).
    """

    name: str
    study: str | None
    source: str
    description: str
    params: object
    assumptions: tuple = field(default=())
    notes: tuple = field(default=())


def load_preset(path: str | Path):
    """A car file as a :class:`suspctl.presets.Preset` (name, description, source,
    assumptions and notes from the optional top-level keys).

    Parameters
    ----------
    path : str or Path
        The TOML file; its stem is the name when the file gives none.

    Raises
    ------
    suspctl.errors.CarFileError
        As :func:`load_car`.
    """
    path = Path(path)
    car, about = _car_and_about(path)
    return Preset(name=about.get("name", path.stem), study=None,
                  source=about.get("source", f"car file {path.name}"),
                  description=about.get("description", f"{type(car).__name__} from {path.name}"),
                  params=car, assumptions=about.get("assumptions", ()),
                  notes=about.get("notes", ()))


def _toml_value(value) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{value!r} cannot be written to a car file")
        return repr(value)
    return str(value)


def car_toml(car, name: str | None = None, description: str | None = None) -> str:
    """The TOML text of a parameter set (read back by :func:`load_car`), each value
    commented with its unit.

    Parameters
    ----------
    car : parameter set
        A ``QuarterCar``, ``HalfCar``, ... (one of the car tables).
    name : str, optional
        Top-level ``name`` key.
    description : str, optional
        Top-level ``description`` key.
    """
    table = {cls: key for key, cls in CAR_TABLES.items()}.get(type(car))
    if table is None:
        raise TypeError(f"car must be one of {', '.join(c.__name__ for c in CAR_TABLES.values())}, "
                        f"got {type(car).__name__}")
    head = []
    if name is not None:
        head.append(f"name = {_toml_value(name)}")
    if description is not None:
        head.append(f"description = {_toml_value(description)}")
    blocks = []

    def emit(obj, where):
        lines, parts = [f"[{where}]"], []
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if value is None:
                continue
            if dataclasses.is_dataclass(value):
                parts.append((value, f"{where}.{f.name}"))
                continue
            unit = f.metadata.get("unit")
            lines.append(f"{f.name} = {_toml_value(value)}" + (f"  # {unit}" if unit else ""))
        blocks.append("\n".join(lines))
        for part, sub in parts:
            emit(part, sub)

    emit(car, table)
    return "\n".join(head + ([""] if head else []) + ["\n\n".join(blocks)]) + "\n"


def save_car(car, path: str | Path, name: str | None = None,
             description: str | None = None) -> Path:
    """Write a parameter set as a TOML car file (atomically); returns the path.

    Parameters
    ----------
    car : parameter set
        A ``QuarterCar``, ``HalfCar``, ... (see :func:`car_toml`).
    path : str or Path
        The file to write (its folder must exist).
    name : str, optional
        Top-level ``name`` key.
    description : str, optional
        Top-level ``description`` key.
    """
    import os
    import tempfile

    path = Path(path)
    text = car_toml(car, name=name, description=description)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except FileNotFoundError:
        raise FileNotFoundError(f"cannot write car file {str(path)!r}: its folder "
                                f"{str(path.parent)!r} does not exist (create it first)") from None
    except OSError as err:
        raise OSError(err.errno, f"cannot write car file {str(path)!r}: {err.strerror}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            os.fchmod(fh.fileno(), 0o644)  # mkstemp's file is private to its owner
        os.replace(tmp, path)
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise OSError(err.errno, f"cannot write car file {str(path)!r}: "
                                     f"{err.strerror or err}") from None
        raise
    return path
