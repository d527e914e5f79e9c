"""The seed studies' cars as named parameter presets, with sources and assumptions.

>>> from suspctl import presets
>>> presets.names()[:2]
['study000', 'study000_absorber']
>>> car = presets.get("study003").params

Each :class:`Preset` records the document its numbers come from (by title), how its
table was read (``notes``: mislabelled columns, duplicates) and, as explicit
``assumptions``, every value the document does not give.  Reports print both lists.
"""

from __future__ import annotations

from types import MappingProxyType

from .carfile import Preset
from .errors import unknown
from .params import Absorber, Corner, FullCar, HalfCarPitch, HalfCarRoll, QuarterCar, Seat

__all__ = ["Preset", "names", "get", "load", "all_presets", "SOURCES",
           "ga_space", "THESIS_BUMP_002"]

#: Source documents of the seed studies, by study id.
SOURCES = {
    "000": "Roll vibration control for a Full vehicle Model Using Vibration Absorber",
    "001": "Mathematical Modelling and Simulation of Full Car Suspension System "
    "(R. Rajale, K. K. Jagtap, M. P. Nagarkar; IJIERT, ICITDCEME'15)",
    "002": "Dynamic Modelling of a Quarter Car Passive Suspension System and "
    "Optimization through Genetic Algorithm (Komal; M.Tech. thesis, Delhi "
    "Technological University)",
    "003": "Active Suspension System using Stability Augmentation System for "
    "Passenger Vehicle (B.Eng. report, Universiti Teknikal Malaysia Melaka, 2017)",
    "004": "A comparative analysis between the vehicles' passive and active "
    "suspensions (2011)",
}


#: The passive parameters each seed study's GA varies, ``{field path: (lower, upper)}``
#: in SI units: study 000's absorber bounds are the paper's; study 002's thesis gives
#: none (its cases I-III sit at m2 ≈ 35 kg, suggesting that upper bound).
_GA_VARIABLES = {
    "000": {"absorber.mass": (1.0, 10.0), "absorber.stiffness": (5.0, 100.0),
            "absorber.damping": (2.0, 80.0)},
    "002": {"unsprung_mass": (15.0, 35.0), "spring_stiffness": (8000.0, 20000.0),
            "damping": (500.0, 2500.0)},
}
#: Fields tied to a GA variable, ``{field: (variable, factor)}``: the thesis' m1 = 10 m2
#: and k2 = 12 k1.
_GA_TIES = {
    "000": {},
    "002": {"sprung_mass": ("unsprung_mass", 10.0), "tyre_stiffness": ("spring_stiffness", 12.0)},
}
#: Study 002's test bump, from the thesis' appendix code: (height [m], length [m],
#: speed [m/s]) -- 0.1 m high, 1 m long, at 10 km/h.
THESIS_BUMP_002 = MappingProxyType({"height": 0.1, "length": 1.0, "speed": 50 / 18})


def _seed(study: str, name: str, car, description: str, assumptions=(), notes=()) -> Preset:
    """A seed study's preset: its source document by study id."""
    return Preset(name=name, study=study, source=SOURCES[study], description=description,
                  params=car, assumptions=tuple(assumptions), notes=tuple(notes))


def _study000(absorber: bool) -> Preset:
    front = Corner(unsprung_mass=53.0, spring_stiffness=10_000.0, damping=2_000.0,
                   tyre_stiffness=200_000.0)
    rear = Corner(unsprung_mass=76.0, spring_stiffness=10_000.0, damping=2_000.0,
                  tyre_stiffness=200_000.0)
    seat = Seat(mass=80.0, stiffness=1_200.0, damping=400.0, x=0.234, y=0.375)
    absorber_part = (
        Absorber(mass=8.0, stiffness=30.0, damping=10.0, x=0.0, y=-0.1) if absorber else None
    )
    car = FullCar(
        sprung_mass=840.0, pitch_inertia=1_100.0, roll_inertia=820.0,
        front_distance=1.4, rear_distance=1.47, left_distance=0.75, right_distance=0.7,
        fl=front, fr=front, rl=rear, rr=rear, seat=seat, absorber=absorber_part,
    )
    assumptions = [
        "Seat position: table 1 gives none and eqs. (2)-(4) attach the seat at the "
        "rear-left wheel (+a2·theta - b2·phi terms), where no driver sits; we mount it "
        "at x = +0.234 m, y = +0.375 m (study 001's seat position).",
        "Tyre damping 0 (section 2: tyres are 'simple linear springs without dampers').",
    ]
    notes = [
        "Table 1 lists b1 = 0.7 m as the right-side and b2 = 0.75 m as the left-side "
        "distance; the front/rear tracks are taken equal.",
        "Table 1 names Ix = 820 kg·m² the roll and Iy = 1100 kg·m² the pitch inertia.",
    ]
    if absorber:
        assumptions += [
            "Absorber: the GA column of table 2 (m = 8 kg, k = 30 N/m, c = 10 N·s/m).",
            "Absorber attachment: Fig. 2 puts it at the body's centre of mass, where a "
            "vertical absorber cannot act on roll at all; eq. (10)'s lever arms give "
            "2·b3 - 2·b4 = -0.1 m (roll) and 2·a3 - 2·a4 = 0 (pitch), so we attach it "
            "0.1 m right of the CG on the centre line (x = 0).",
            "Absorber as one vertical DOF: eqs. (11)-(12) give it roll and pitch "
            "inertias of 100 and 150 kg·m², impossible for an 8 kg mass (radius of "
            "gyration > 3.5 m), so its rotations are not modelled.  Eq. (10)'s factor "
            "4 on k_h and c_h is read as four parallel elements already summed in the "
            "table value.",
        ]
    return _seed(
        "000", "study000_absorber" if absorber else "study000", car,
        "8-DOF full car with seat" + (" and GA-tuned vibration absorber" if absorber
                                      else ", passive"),
        assumptions=assumptions,
        notes=notes,
    )


def _study001() -> Preset:
    kt, ct = 150_000.0, 2_000.0
    car = FullCar(
        sprung_mass=1_000.0,
        pitch_inertia=1_000.0 * 1.07 * 1.32,
        roll_inertia=1_000.0 * 0.55**2,
        front_distance=1.07, rear_distance=1.32, left_distance=0.75, right_distance=0.75,
        fl=Corner(unsprung_mass=85.0, spring_stiffness=18_760.0, damping=900.0,
                  tyre_stiffness=kt, tyre_damping=ct),
        fr=Corner(unsprung_mass=85.0, spring_stiffness=18_760.0, damping=900.0,
                  tyre_stiffness=kt, tyre_damping=ct),
        rl=Corner(unsprung_mass=60.0, spring_stiffness=37_520.0, damping=936.0,
                  tyre_stiffness=kt, tyre_damping=ct),
        rr=Corner(unsprung_mass=60.0, spring_stiffness=32_000.0, damping=936.0,
                  tyre_stiffness=kt, tyre_damping=ct),
        seat=Seat(mass=100.0, stiffness=40_000.0, damping=1_000.0, x=0.234, y=0.375),
    )
    return _seed(
        "001", "study001", car, "8-DOF full car with passenger seat",
        assumptions=(
            "Pitch inertia Iy = m·a·b = 1412.4 kg·m² (dynamic index 1, typical of "
            "passenger cars); the paper gives no inertias.",
            "Roll inertia Ix = m·(0.55 m)² = 302.5 kg·m² (roll radius of gyration "
            "0.55 m, typical of passenger cars).",
            "Seat stiffness kp = 40 kN/m and damping cp = 1000 N·s/m (a 3.2 Hz, "
            "zeta = 0.25 seat cushion with the 100 kg occupied seat); not given.",
            "Track width 1.5 m (W = 0.75 m): the table's w = 3 cannot be the track of a "
            "1000 kg car (the symbol list defines 2W as the track, which would make it "
            "6 m), so it is read as a typo.",
        ),
        notes=(
            "Table 1 pairs K1/K3 (front left/right), K2/K4 (rear left/right), "
            "M1/M3 front and M2/M4 rear, as the symbol list defines them; the rear "
            "springs differ (37520 vs 32000 N/m), so the car is not symmetric.",
            "Table 1 lists C3 = 900 twice; the duplicate is ignored.",
            "'Ct 2000' is read as the tyre damping, as labelled (all four tyres).",
            "The symbol list calls Iy the roll inertia; it is the pitch inertia.",
        ),
    )


def _study002(case: str) -> Preset:
    # (sprung m1, unsprung m2, spring k1, tyre k2, damper c1), thesis sections 5.3-5.4
    cases = {
        "initial": (210.0, 21.0, 12_394.0, 148_728.0, 1_395.0),
        "case1": (349.9, 34.9, 14_727.2, 176_726.4, 1_762.51),
        "case2": (349.8, 34.9, 13_366.17, 160_394.1, 1_762.56),
        "case3": (349.85, 34.9, 12_354.91, 148_258.9, 1_762.51),
    }
    m1, m2, k1, k2, c1 = cases[case]
    car = QuarterCar(sprung_mass=m1, unsprung_mass=m2, spring_stiffness=k1, damping=c1,
                     tyre_stiffness=k2)
    label = "initial design (section 5.3)" if case == "initial" else f"optimised {case} (5.4)"
    return _seed(
        "002", "study002" if case == "initial" else f"study002_{case}", car,
        f"2-DOF quarter car, {label}",
        assumptions=("Tyre damping 0 (thesis assumption 4: neglected).",),
        notes=(
            "The thesis calls the sprung mass m1 and the unsprung mass m2, the spring k1 "
            "and the tyre k2; its ties are m1 = 10·m2 and k2 = 12·k1.",
            "The optimised cases print m2 = 34.9 kg, m1/10 = 34.99 kg truncated; the "
            "printed values are kept.",
        ),
    )


def _study003() -> Preset:
    car = HalfCarPitch(
        sprung_mass=1_500.0, pitch_inertia=2_160.0, front_distance=1.4, rear_distance=1.7,
        front=Corner(unsprung_mass=59.0, spring_stiffness=35_000.0, damping=1_000.0,
                     tyre_stiffness=190_000.0),
        rear=Corner(unsprung_mass=59.0, spring_stiffness=38_000.0, damping=1_100.0,
                    tyre_stiffness=190_000.0),
    )
    return _seed(
        "003", "study003", car,
        "4-DOF pitch-plane half car (D-class sedan, Campos et al. 1999)",
        assumptions=(
            "Front distance l_f = 1.4 m: table 3.1 gives only l_r = 1.7 m; appendix B's "
            "3.1 m wheelbase gives l_f = 3.1 - 1.7 m.",
            "Tyre damping 0 (assumption vi: tyres are springs without damping).",
        ),
        notes=(
            "Table 3.1's OCR noise ('MALAYS/4 35000N/m', '34/MD 1000N/ms-1', "
            "'2160kg.m² - 9-9-9') is read as Ksf = 35000 N/m, Csf = 1000 N·s/m and "
            "I_theta = 2160 kg·m².",
        ),
    )


def _study004() -> Preset:
    track = 1.45
    corner = Corner(unsprung_mass=60.0, spring_stiffness=45_000.0, damping=3_500.0,
                    tyre_stiffness=255_000.0, tyre_damping=2_500.0)
    car = HalfCarRoll(
        sprung_mass=940.0,
        roll_inertia=940.0 * 0.55**2,
        track_width=track,
        left=corner,
        right=corner,
        axle="beam",
        axle_roll_inertia=120.0 * (track / 2) ** 2,
        pitch_arm=2.6,
    )
    return _seed(
        "004", "study004", car,
        "Roll-plane half car of a rear beam axle (body pivoting about a front spherical joint)",
        assumptions=(
            "Track width 1.45 m (typical rear track of a compact car); not given.",
            "Body roll inertia = m2·(0.55 m)² = 284.4 kg·m² (radius of gyration "
            "0.55 m); not given.",
            "Beam axle of mass m1 = 120 kg (60 kg per side) concentrated at the wheels: "
            "axle roll inertia 120·(track/2)² = 63.1 kg·m²; springs and dampers above "
            "the wheels, as in Fig. 5.",
            "Pitch arm 2.6 m: the body pitches about the front spherical joint of "
            "Fig. 3; we put the joint 2.6 m (a typical wheelbase) ahead of the rear axle.",
            "The whole body mass m2 = 940 kg rests on the rear axle, as the paper says "
            "its half-car 'takes into consideration the entire mass of the car body'.",
            "k = 255000 N/m and c = 2500 N·s/m are per tyre; k2, c2 per strut.",
        ),
        notes=(
            "The bump STEP(time,0,0,0.25,50)+STEP(time,0.25,0,0.5,-50) is in ADAMS "
            "model units, read as mm: a 50 mm up-and-down bump under the left wheel.",
        ),
    )


def _sun2011() -> Preset:
    car = QuarterCar(sprung_mass=320.0, unsprung_mass=40.0, spring_stiffness=18_000.0,
                     damping=1_000.0, tyre_stiffness=200_000.0, tyre_damping=10.0)
    return Preset(
        name="sun2011_quarter_car",
        study=None,
        source="W. Sun, H. Gao, O. Kaynak, 'Finite frequency H-infinity control for "
        "vehicle active suspension systems', IEEE Trans. Control Systems Technology "
        "19(2), 2011 (also used by H. Gao, J. Lam, C. Wang, J. Sound Vib. 290, 2006)",
        description="Quarter car widely used as an LMI active-suspension benchmark",
        params=car,
        assumptions=(
            "Values as commonly quoted for this benchmark (ms = 320 kg, mu = 40 kg, "
            "ks = 18 kN/m, cs = 1 kN·s/m, kt = 200 kN/m, ct = 10 N·s/m; stroke limit "
            "0.08 m, actuator limit 2500 N in those papers).",
        ),
    )


def _build() -> dict[str, Preset]:
    items = [
        _study000(False), _study000(True), _study001(),
        _study002("initial"), _study002("case1"), _study002("case2"), _study002("case3"),
        _study003(), _study004(), _sun2011(),
    ]
    return {p.name: p for p in items}


_PRESETS = _build()


def names() -> list[str]:
    """Names of all presets, sorted.

    Returns
    -------
    list of str
    """
    return sorted(_PRESETS)


def get(name: str) -> Preset:
    """The preset called ``name``.

    Parameters
    ----------
    name : str
        A preset name (see :func:`names`).

    Returns
    -------
    Preset
        The stored preset (frozen: shared by every caller).

    Raises
    ------
    suspctl.errors.UnknownNameError
        (a ``KeyError``) if there is no such preset; the message lists the valid names.
    """
    try:
        return _PRESETS[name]
    except (KeyError, TypeError):
        raise unknown("preset", name, names()) from None


def load(name_or_path) -> Preset:
    """A preset by name, or a car from a TOML file (see :mod:`suspctl.carfile`).

    A string ending in ``.toml`` or naming an existing file (or any
    :class:`os.PathLike`) is read as a car file; anything else must be a preset name.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A preset name, or the path of a TOML car file.

    Returns
    -------
    Preset

    Raises
    ------
    suspctl.errors.UnknownNameError
        For a name that is neither a preset nor a file; lists the valid names.
    suspctl.errors.CarFileError
        For a car file that is not valid (names the file and the key).
    """
    import os
    from pathlib import Path

    from .carfile import load_preset

    if isinstance(name_or_path, os.PathLike) or (
            isinstance(name_or_path, str) and (name_or_path.endswith(".toml")
                                               or Path(name_or_path).is_file())):
        return load_preset(name_or_path)
    if isinstance(name_or_path, str) and name_or_path not in _PRESETS:
        from .errors import UnknownNameError

        raise UnknownNameError(f"unknown preset {name_or_path!r}; valid: {', '.join(names())}; "
                               "or a TOML car file (path ending in .toml)")
    return get(name_or_path)


def all_presets() -> list[Preset]:
    """Every preset, sorted by name."""
    return [_PRESETS[n] for n in names()]


def ga_space(study: str) -> tuple[dict, dict]:
    """What a seed study's GA varies, within which bounds, and what it ties to it.

    Parameters
    ----------
    study : str
        Seed study id with a GA (``"000"``, ``"002"``).

    Returns
    -------
    tuple of dict
        ``(variables, ties)`` (fresh copies): ``{field path: (lower, upper)}`` in the
        field's SI unit, and ``{field: (variable, factor)}`` (the field is ``factor``
        times the variable).
    """
    if study not in _GA_VARIABLES:
        raise unknown("study with a GA", study, _GA_VARIABLES)
    return dict(_GA_VARIABLES[study]), dict(_GA_TIES[study])
