"""Static tyre loads typed by hand from a car's parameters, for the tests' second
routes: not suspctl's element list, mechanics or GRAVITY.

A full car stands on four tyres (statically indeterminate): its loads are the
equilibrium of the rigid body on its corners, each a strut (wheel rate
``spring_stiffness * spring_motion_ratio**2`` [N/m]) over the wheel mass over the tyre
(``tyre_stiffness`` [N/m]), with the anti-roll bars (``bar / track**2`` [N/m] on the
difference of the two travels of an axle) and the seat and absorber on their springs.
One or two tyres (quarter and half cars) are determinate: the lever rule.
"""

import numpy as np

from suspctl.params import FullCar, HalfCarPitch, HalfCarRoll, QuarterCar

G = 9.81  # m/s², typed here: a different suspctl.params.GRAVITY would be caught
CORNERS = ("fl", "fr", "rl", "rr")


def full_car_tyre_loads(car) -> dict:
    """Equilibrium of a FullCar by hand: DOFs z, θ, φ, w_fl..w_rr, [seat], [absorber];
    a body point (x, y) sits at z - x θ + y φ (ISO 8855, pitch nose down)."""
    names = ["z", "pitch", "roll", *CORNERS]
    mounted = [(n, m) for n, m in (("seat", car.seat), ("absorber", car.absorber)) if m is not None]
    names += [n for n, _ in mounted]
    n = len(names)
    idx = {k: i for i, k in enumerate(names)}
    K = np.zeros((n, n))
    f = np.zeros(n)

    def body(x, y):
        v = np.zeros(n)
        v[idx["z"]], v[idx["pitch"]], v[idx["roll"]] = 1.0, -x, y
        return v

    def spring(k, d):
        K[:] += k * np.outer(d, d)

    travel = {}
    for c in CORNERS:
        corner = car.corners[c]
        wheel = np.zeros(n)
        wheel[idx[c]] = 1.0
        travel[c] = body(*car.corner_position(c)) - wheel
        spring(corner.spring_stiffness * corner.spring_motion_ratio ** 2, travel[c])
        spring(corner.tyre_stiffness, wheel)
        f[idx[c]] -= G * corner.unsprung_mass
    for axle, bar in (("f", car.front_anti_roll_bar), ("r", car.rear_anti_roll_bar)):
        track = car.corner_position(axle + "l")[1] - car.corner_position(axle + "r")[1]
        spring(bar / track ** 2, travel[axle + "l"] - travel[axle + "r"])
    f[idx["z"]] -= G * car.sprung_mass
    for name, m in mounted:
        own = np.zeros(n)
        own[idx[name]] = 1.0
        spring(m.stiffness, own - body(m.x, m.y))
        f[idx[name]] -= G * m.mass
    q = np.linalg.solve(K, f)
    return {c: -car.corners[c].tyre_stiffness * q[idx[c]] for c in CORNERS}


def tyre_loads_by_hand(car) -> dict:
    """Static tyre load of each corner [N] of any parameter set, by hand."""
    if isinstance(car, FullCar):
        return full_car_tyre_loads(car)
    if isinstance(car, QuarterCar):
        return {"": G * (car.sprung_mass + car.unsprung_mass)}
    if isinstance(car, HalfCarPitch):
        L = car.front_distance + car.rear_distance
        return {"front": G * (car.sprung_mass * car.rear_distance / L + car.front.unsprung_mass),
                "rear": G * (car.sprung_mass * car.front_distance / L + car.rear.unsprung_mass)}
    if isinstance(car, HalfCarRoll):  # body centred between the wheels
        return {s: G * (car.sprung_mass / 2 + c.unsprung_mass)
                for s, c in (("left", car.left), ("right", car.right))}
    raise TypeError(f"no hand statics for {type(car).__name__}")
