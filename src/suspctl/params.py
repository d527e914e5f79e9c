"""Validated, frozen parameter sets for every suspension model.

All values are SI: masses in kg, inertias in kg·m², stiffnesses in N/m, damping
coefficients in N·s/m, lengths in m.  Every class validates itself on construction
(``__post_init__``): masses, inertias and stiffnesses must be finite and > 0, damping
coefficients finite and >= 0, lengths finite and > 0, positions finite.  A violation
raises :class:`ValueError` naming the field, the value and the rule, so a wrong number
never reaches a model.

The fields and their validation are :mod:`suspctl.fields`' (machine bounds:
:data:`MACHINE_BOUNDS`); the ranges of road vehicles a value is warned outside
are :mod:`suspctl.vehicle_ranges`' (:data:`VEHICLE_RANGES`,
:data:`MODE_RANGES_HZ`).  Both are re-exported here.

Use :func:`dataclasses.replace` to derive a variant, e.g.
``replace(car, damping=2000.0)``; the variant is validated again.

Geometry convention (ISO 8855, used by every model): x forward, y to the left, z up.
Pitch is positive nose down and roll is positive right side down, so a body point at
(x, y) moves vertically by ``heave - x * pitch + y * roll``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Literal

from .fields import MACHINE_BOUNDS, check_number, param_field, units, validate_fields
from .signals import CORNER_SETS
from .vehicle_ranges import (
    MODE_RANGES_HZ,
    VEHICLE_RANGES,
    warn_outside_vehicle_modes,
    warn_outside_vehicle_ranges,
)

__all__ = [
    "param_field",
    "validate_fields",
    "check_number",
    "units",
    "GRAVITY",
    "Corner",
    "QuarterCar",
    "HalfCarPitch",
    "HalfCarRoll",
    "MountedMass",
    "Seat",
    "Absorber",
    "FullCar",
    "CORNERS_FULL",
    "MACHINE_BOUNDS",
    "VEHICLE_RANGES",
    "MODE_RANGES_HZ",
    "warn_outside_vehicle_ranges",
    "warn_outside_vehicle_modes",
]

#: Corner suffixes of the full car, in input/output order.
CORNERS_FULL = CORNER_SETS["full"]

@dataclass(frozen=True)
class _Body:
    """The sprung-mass field every car starts with (kept apart so that, in
    :class:`QuarterCar`, the strut fields of :class:`_Strut` follow it)."""

    sprung_mass: float = param_field("kg", "positive")


@dataclass(frozen=True)
class _Strut:
    """The wheel, strut and tyre fields that :class:`Corner` and :class:`QuarterCar`
    share (documented on :class:`Corner`), validated from their metadata."""

    unsprung_mass: float = param_field("kg", "positive")
    spring_stiffness: float = param_field("N/m", "positive")
    damping: float = param_field("N·s/m", "nonnegative")
    tyre_stiffness: float = param_field("N/m", "positive")
    tyre_damping: float = param_field("N·s/m", "nonnegative", default=0.0)
    spring_motion_ratio: float = param_field("-", "positive", default=1.0)
    damper_motion_ratio: float = param_field("-", "positive", default=1.0)

    def __post_init__(self):
        validate_fields(self)

    @property
    def wheel_rate(self) -> float:
        """Spring stiffness seen at the wheel, ``spring_stiffness * spring_motion_ratio**2``
        [N/m] (the rate every model uses)."""
        return self.spring_stiffness * self.spring_motion_ratio ** 2

    @property
    def wheel_damping(self) -> float:
        """Damper coefficient seen at the wheel, ``damping * damper_motion_ratio**2``
        [N·s/m] (the coefficient every model uses)."""
        return self.damping * self.damper_motion_ratio ** 2


@dataclass(frozen=True)
class Corner(_Strut):
    """One suspension corner: unsprung mass, suspension strut and tyre.

    The actuator of an active suspension acts in parallel with this strut.

    Attributes
    ----------
    unsprung_mass : float
        Unsprung mass of the corner (wheel, hub, brake, part of the links) [kg].
    spring_stiffness : float
        Suspension spring stiffness [N/m]: at the wheel when ``spring_motion_ratio``
        is 1 (the default), else the spring's own rate.
    damping : float
        Suspension damper coefficient [N·s/m]: at the wheel when
        ``damper_motion_ratio`` is 1 (the default), else the damper's own coefficient.
    tyre_stiffness : float
        Vertical tyre stiffness [N/m].
    tyre_damping : float
        Vertical tyre damping [N·s/m]; 0 for the usual undamped-tyre model.
    spring_motion_ratio : float
        Spring travel per unit wheel travel [-] (default 1); the wheel rate is
        ``spring_stiffness * spring_motion_ratio**2`` (:attr:`wheel_rate`).
    damper_motion_ratio : float
        Damper travel per unit wheel travel [-] (default 1); the wheel damping is
        ``damping * damper_motion_ratio**2`` (:attr:`wheel_damping`).

    Notes
    -----
    ``travel_<c>`` and the actuator force ``force_<c>`` are always at the wheel.
    """


def _check_corner(owner: str, name: str, value) -> None:
    if not isinstance(value, Corner):
        raise ValueError(
            f"{owner}.{name} = {value!r}: must be a suspctl.params.Corner"
        )


@dataclass(frozen=True)
class QuarterCar(_Strut, _Body):
    """Two-mass quarter car: sprung (body) mass on a spring-damper strut, unsprung
    (wheel) mass on a tyre spring (and optional tyre damper).

    The field names are a contract relied on by other code.

    Attributes
    ----------
    sprung_mass : float
        Body mass carried by this corner [kg].
    unsprung_mass, spring_stiffness, damping, tyre_stiffness, tyre_damping : float
        The wheel, strut and tyre, as in :class:`Corner`: wheel (unsprung) mass [kg],
        spring stiffness [N/m], damper coefficient [N·s/m], vertical tyre stiffness
        [N/m] and tyre damping [N·s/m] (default 0).
    spring_motion_ratio, damper_motion_ratio : float
        Spring and damper travel per unit wheel travel [-] (default 1), as in
        :class:`Corner`.
    """

    @property
    def corners(self) -> dict[str, Corner]:
        """The strut and tyre as the car's one corner, suffix ``""`` (as the half and
        full cars give theirs)."""
        import warnings

        from .errors import VehicleRangeWarning

        with warnings.catch_warnings():  # this car already warned about its own fields
            warnings.simplefilter("ignore", VehicleRangeWarning)
            return {"": Corner(**{f.name: getattr(self, f.name) for f in fields(Corner)})}

    def static_wheel_loads(self) -> dict[str, float]:
        """Static tyre load of the one corner [N]: sprung plus unsprung weight, with
        g = 9.81 m/s² (one tyre: the equilibrium
        :func:`suspctl.plants.static_tyre_loads`, which every figure uses, is this)."""
        return {"": GRAVITY * (self.sprung_mass + self.unsprung_mass)}


#: Standard gravity used for static loads [m/s²].
GRAVITY = 9.81


@dataclass(frozen=True)
class HalfCarPitch(_Body):
    """Four-DOF pitch-plane half car: body heave and pitch, front and rear wheel hop.

    ``front`` and ``rear`` are the corners of one side of the car (a "bicycle" model):
    give the per-wheel values of one side with half the body mass and half the pitch
    inertia, or the axle totals with the whole body -- the model is the same.

    Attributes
    ----------
    sprung_mass : float
        Body (sprung) mass [kg].
    pitch_inertia : float
        Body pitch moment of inertia about its centre of gravity [kg·m²].
    front_distance : float
        Distance from the centre of gravity forward to the front axle [m].
    rear_distance : float
        Distance from the centre of gravity back to the rear axle [m].
    front : Corner
        Front corner (unsprung mass, strut, tyre).
    rear : Corner
        Rear corner (unsprung mass, strut, tyre).
    """

    pitch_inertia: float = param_field("kg·m²", "positive")
    front_distance: float = param_field("m", "positive")
    rear_distance: float = param_field("m", "positive")
    front: Corner = field(default=None)
    rear: Corner = field(default=None)

    def __post_init__(self):
        validate_fields(self)
        _check_corner("HalfCarPitch", "front", self.front)
        _check_corner("HalfCarPitch", "rear", self.rear)

    @property
    def wheelbase(self) -> float:
        """Front-to-rear axle distance [m]."""
        return self.front_distance + self.rear_distance

    @property
    def corners(self) -> dict[str, Corner]:
        return {"front": self.front, "rear": self.rear}

    def static_wheel_loads(self) -> dict[str, float]:
        """Static tyre load of each corner [N] (body weight split by lever rule).

        Two tyres are a statically determinate support, so this is the car's
        equilibrium :func:`suspctl.plants.static_tyre_loads` (which every figure uses)
        whatever the stiffnesses."""
        L = self.wheelbase
        w = GRAVITY * self.sprung_mass
        return {
            "front": w * self.rear_distance / L + GRAVITY * self.front.unsprung_mass,
            "rear": w * self.front_distance / L + GRAVITY * self.rear.unsprung_mass,
        }


@dataclass(frozen=True)
class HalfCarRoll(_Body):
    """Four-DOF roll-plane half car: body heave and roll, and either two independent
    wheels or one rigid (beam) axle with heave and roll.

    For a beam axle the axle mass is ``2 * corner.unsprung_mass`` (each corner carries
    half the axle) and ``axle_roll_inertia`` its roll inertia about its centre.
    ``pitch_arm`` optionally turns the body's heave at the axle into a pitch angle about
    a pivot that far ahead of the axle (the spherical-joint half car of study 004):
    the dynamics are unchanged, the model only gains ``pitch*`` outputs.

    Attributes
    ----------
    sprung_mass : float
        Body (sprung) mass carried by this axle [kg].
    roll_inertia : float
        Body roll moment of inertia about its centre of gravity [kg·m²].
    track_width : float
        Lateral distance between the left and right tyre contact points [m].
    left : Corner
        Left corner (unsprung mass per side, strut, tyre).
    right : Corner
        Right corner (unsprung mass per side, strut, tyre).
    axle : {"independent", "beam"}
        ``"independent"`` wheels, or a rigid ``"beam"`` axle.
    axle_roll_inertia : float, optional
        Roll inertia of a beam axle about its centre [kg·m²]; required for ``"beam"``.
    spring_track : float, optional
        Lateral distance between the left and right struts [m]; default: the track.
    pitch_arm : float, optional
        Distance from a body pitch pivot forward of the axle to the axle [m], or None.
    """

    roll_inertia: float = param_field("kg·m²", "positive")
    track_width: float = param_field("m", "positive")
    left: Corner = field(default=None)
    right: Corner = field(default=None)
    axle: Literal["independent", "beam"] = "independent"
    axle_roll_inertia: float | None = param_field("kg·m²", "positive", None)
    spring_track: float | None = param_field("m", "positive", None)
    pitch_arm: float | None = param_field("m", "positive", None)

    def __post_init__(self):
        validate_fields(self)
        _check_corner("HalfCarRoll", "left", self.left)
        _check_corner("HalfCarRoll", "right", self.right)
        if self.axle not in ("independent", "beam"):
            raise ValueError(
                f"HalfCarRoll.axle = {self.axle!r}: must be 'independent' or 'beam'"
            )
        for name, rule in (
            ("axle_roll_inertia", "positive"),
            ("spring_track", "positive"),
            ("pitch_arm", "positive"),
        ):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(
                    self, name, check_number("HalfCarRoll", name, value, rule)
                )
        if self.axle == "beam" and self.axle_roll_inertia is None:
            raise ValueError(
                "HalfCarRoll.axle_roll_inertia = None: a beam axle needs its roll "
                "inertia (finite and > 0) [kg·m²]"
            )

    @property
    def strut_track(self) -> float:
        """Lateral distance between the struts [m] (``spring_track`` or the track)."""
        return self.track_width if self.spring_track is None else self.spring_track

    @property
    def corners(self) -> dict[str, Corner]:
        return {"left": self.left, "right": self.right}

    def static_wheel_loads(self) -> dict[str, float]:
        """Static tyre load of each side [N] (body centred between the wheels).

        Two tyres are a statically determinate support, so this is the car's
        equilibrium :func:`suspctl.plants.static_tyre_loads` (which every figure uses)
        whatever the stiffnesses."""
        return {
            side: GRAVITY * (0.5 * self.sprung_mass + c.unsprung_mass)
            for side, c in self.corners.items()
        }


@dataclass(frozen=True)
class MountedMass:
    """A vertical mass on a spring-damper mounted at a body point (the shape of
    :class:`Seat` and :class:`Absorber`).

    Attributes
    ----------
    mass : float
        The mass [kg].
    stiffness : float
        Spring stiffness between the mass and the body [N/m].
    damping : float
        Damping coefficient between the mass and the body [N·s/m].
    x : float
        Longitudinal position of the mount relative to the body CG, forward + [m].
    y : float
        Lateral position of the mount relative to the body CG, left + [m].
    """

    mass: float = param_field("kg", "positive")
    stiffness: float = param_field("N/m", "positive")
    damping: float = param_field("N·s/m", "nonnegative")
    x: float = param_field("m", "finite")
    y: float = param_field("m", "finite")

    def __post_init__(self):
        validate_fields(self)


@dataclass(frozen=True)
class Seat(MountedMass):
    """Driver/passenger seat: a mass on a spring-damper, mounted on the body floor.

    Attributes
    ----------
    mass, stiffness, damping, x, y : float
        Seat plus occupant mass [kg], cushion/suspension stiffness [N/m] and damping
        [N·s/m], mount position forward and left of the body CG [m].
    """


@dataclass(frozen=True)
class Absorber(MountedMass):
    """Tuned vibration absorber: a vertical mass on a spring-damper fixed to the body.

    Its tuning frequency is ``sqrt(stiffness / mass)``.  A vertical absorber acts on
    roll only through its lever arm ``y`` and on pitch only through ``x``.

    Attributes
    ----------
    mass, stiffness, damping, x, y : float
        Absorber mass [kg], spring stiffness [N/m] and damping [N·s/m], attachment
        position forward and left of the body CG [m].
    """

    @property
    def tuning_frequency_hz(self) -> float:
        """Natural frequency of the absorber on a fixed base, sqrt(k/m)/(2π) [Hz]."""
        return math.sqrt(self.stiffness / self.mass) / (2 * math.pi)


@dataclass(frozen=True)
class FullCar(_Body):
    """Seven-DOF full car (heave, pitch, roll, four wheels), optionally with a seat
    (8 DOF) and a tuned vibration absorber (one more DOF).

    Corners: ``fl`` front left, ``fr`` front right, ``rl`` rear left, ``rr`` rear right.

    Attributes
    ----------
    sprung_mass : float
        Body (sprung) mass [kg].
    pitch_inertia : float
        Body pitch moment of inertia about its CG [kg·m²].
    roll_inertia : float
        Body roll moment of inertia about its CG [kg·m²].
    front_distance : float
        CG to front axle [m].
    rear_distance : float
        CG to rear axle [m].
    left_distance : float
        CG to the left wheels' contact line [m].
    right_distance : float
        CG to the right wheels' contact line [m].
    fl : Corner
        Front-left corner.
    fr : Corner
        Front-right corner.
    rl : Corner
        Rear-left corner.
    rr : Corner
        Rear-right corner.
    seat : Seat, optional
        Optional seat (adds the ``seat`` DOF).
    absorber : Absorber, optional
        Optional tuned vibration absorber (adds the ``absorber`` DOF).
    front_track, rear_track : float, optional
        Left-to-right contact point distance of the front / rear axle [m]; default
        (None) ``left_distance + right_distance``.  Each axle is centred on the same
        centre line, ``(left_distance - right_distance) / 2`` left of the CG.
    front_anti_roll_bar, rear_anti_roll_bar : float
        Roll stiffness of the front / rear anti-roll bar at the wheels [N·m/rad]:
        the moment per radian of axle roll relative to the body,
        ``(travel_left - travel_right) / track``.  0 (the default) for no bar.  In the
        model a bar is an element ``front_arb_defl`` / ``rear_arb_defl`` whose deflection is
        ``travel_left - travel_right`` [m] and whose stiffness is
        ``anti_roll_bar / track**2`` [N/m] (no road term, no damping).

    Notes
    -----
    The strut of each corner sits at its tyre contact point (spring and damper rates
    at the wheel follow the corner's motion ratios, :attr:`Corner.wheel_rate`).
    """

    pitch_inertia: float = param_field("kg·m²", "positive")
    roll_inertia: float = param_field("kg·m²", "positive")
    front_distance: float = param_field("m", "positive")
    rear_distance: float = param_field("m", "positive")
    left_distance: float = param_field("m", "positive")
    right_distance: float = param_field("m", "positive")
    fl: Corner = field(default=None)
    fr: Corner = field(default=None)
    rl: Corner = field(default=None)
    rr: Corner = field(default=None)
    seat: Seat | None = None
    absorber: Absorber | None = None
    front_track: float | None = param_field("m", "positive", default=None)
    rear_track: float | None = param_field("m", "positive", default=None)
    front_anti_roll_bar: float = param_field("N·m/rad", "nonnegative", default=0.0)
    rear_anti_roll_bar: float = param_field("N·m/rad", "nonnegative", default=0.0)

    def __post_init__(self):
        validate_fields(self)
        for name in CORNERS_FULL:
            _check_corner("FullCar", name, getattr(self, name))
        if self.seat is not None and not isinstance(self.seat, Seat):
            raise ValueError(f"FullCar.seat = {self.seat!r}: must be a Seat or None")
        if self.absorber is not None and not isinstance(self.absorber, Absorber):
            raise ValueError(
                f"FullCar.absorber = {self.absorber!r}: must be an Absorber or None"
            )

    @property
    def wheelbase(self) -> float:
        """Front-to-rear axle distance [m]."""
        return self.front_distance + self.rear_distance

    @property
    def track_width(self) -> float:
        """Left-to-right contact line distance [m]."""
        return self.left_distance + self.right_distance

    @property
    def corners(self) -> dict[str, Corner]:
        return {name: getattr(self, name) for name in CORNERS_FULL}

    def axle_track(self, axle: str) -> float:
        """Track of the ``"front"`` or ``"rear"`` axle [m] (``front_track`` /
        ``rear_track``, or :attr:`track_width` when not given).

        Parameters
        ----------
        axle : {"front", "rear"}
            The axle.

        Returns
        -------
        float
        """
        if axle not in ("front", "rear"):
            raise ValueError(f"axle = {axle!r}: must be 'front' or 'rear'")
        track = self.front_track if axle == "front" else self.rear_track
        return self.track_width if track is None else track

    def anti_roll_bar(self, axle: str) -> float:
        """Anti-roll bar roll stiffness of the ``"front"`` or ``"rear"`` axle [N·m/rad].

        Parameters
        ----------
        axle : {"front", "rear"}
            The axle.

        Returns
        -------
        float
        """
        if axle not in ("front", "rear"):
            raise ValueError(f"axle = {axle!r}: must be 'front' or 'rear'")
        return self.front_anti_roll_bar if axle == "front" else self.rear_anti_roll_bar

    def corner_position(self, corner: str) -> tuple[float, float]:
        """(x, y) of a corner relative to the CG [m] (x forward, y left).

        Parameters
        ----------
        corner : {"fl", "fr", "rl", "rr"}
            Corner suffix.

        Returns
        -------
        tuple of float
        """
        x = self.front_distance if corner[0] == "f" else -self.rear_distance
        track = self.front_track if corner[0] == "f" else self.rear_track
        if track is None:  # today's geometry, exactly (no re-centring round-off)
            y = self.left_distance if corner[1] == "l" else -self.right_distance
        else:
            centre = 0.5 * (self.left_distance - self.right_distance)
            y = centre + 0.5 * track if corner[1] == "l" else centre - 0.5 * track
        return x, y

    def static_wheel_loads(self) -> dict[str, float]:
        """Static tyre loads [N] by the lever rule -- an approximation; the car's
        static tyre loads are :func:`suspctl.plants.static_tyre_loads`.

        Body weight split by the lever rule in both directions, plus seat/absorber
        weight carried the same way, plus the unsprung weight.  Four tyres are a
        statically indeterminate support: the true split depends on the corners'
        stiffnesses (springs in series with tyres, anti-roll bars), and this rule is
        it only where the car is alike left and right (mirror-symmetric corners,
        the centre of gravity and the seat/absorber on the centre line).  With study001's unequal rear springs it overloads
        the softer rear-right tyre by a few per cent; every tyre-load figure (ratios,
        lift-off, Bryson weights) uses the equilibrium."""
        L = self.wheelbase
        loads = {}
        carried = [(self.sprung_mass, 0.0, 0.0)]
        for extra in (self.seat, self.absorber):
            if extra is not None:
                carried.append((extra.mass, extra.x, extra.y))
        for name in CORNERS_FULL:
            total = 0.0
            y_left = self.corner_position(name[0] + "l")[1]
            y_right = self.corner_position(name[0] + "r")[1]
            T = y_left - y_right
            for m, x, y in carried:
                fx = (self.rear_distance + x) / L if name[0] == "f" else (self.front_distance - x) / L
                fy = (y - y_right) / T if name[1] == "l" else (y_left - y) / T
                total += m * fx * fy
            loads[name] = GRAVITY * (total + self.corners[name].unsprung_mass)
        return loads
