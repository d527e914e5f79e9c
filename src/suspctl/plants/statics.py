"""Static tyre loads: the car at rest under gravity, from its own stiffness.

The one definition every tyre-load figure uses (tyre-load ratios, the nonlinear car's
lift-off, Bryson weights, the tyre-deflection limits of the H∞ and MPC designs).  For
a model ``M q'' + C q' + K q = ...`` of DOFs ``q`` [m, rad] the rest position ``q_s``
[m, rad] solves

    K q_s = -g M v,

with ``g`` = :data:`suspctl.params.GRAVITY` [m/s²] and ``v`` the indicator of the
vertical (translational, unit ``"m"``) DOFs, so that ``-g M v`` [N] is the weight on
each mass (the body at its centre of gravity, each wheel, a seat or an absorber; no
weight on a rotation).  ``K`` [N/m, N·m/rad] holds every spring with its motion ratio
(``spring_stiffness * spring_motion_ratio**2`` at the wheel), the tyres and the
anti-roll bars.  The static load of the tyre of corner ``c`` is then

    W_c = -k_t,c · e_c(q_s)   [N],

``e_c = D_c q_s`` the tyre element's deflection (tension positive) and ``k_t,c`` its
stiffness [N/m].  The loads sum to the car's weight and their moments about the
centre of gravity balance the weight of whatever is mounted off it.

A quarter car and both half cars stand on one or two tyres, a statically determinate
support: the loads are those of the lever rule (the parameter sets'
``static_wheel_loads()``) whatever the stiffnesses.  A full car stands on four: the
support is statically indeterminate, and how the weight splits between diagonally
opposite corners depends on the corners' stiffnesses (springs in series with tyres,
anti-roll bars).  The lever rule is the equilibrium where the corners are alike
left and right (mirror-symmetric corners, the centre of gravity and the mounted
masses on the centre line), whatever the front and rear; then the body sits level in
roll and the bars do no work.  Elsewhere it is an approximation: its body loads
``F_c`` over the corners' series compliances must put the four body corners on one
plane, ``(d_fl - d_fr) / t_f = (d_rl - d_rr) / t_r`` [rad], which a product-of-levers
split meets only by chance (study001's rear springs of unequal rate put 4.6 % too
much on its rear-right tyre).  These loads are the car's own.

A corner whose load is not positive would be off the ground at rest: a linear model
of that car is not the car, and every function here raises
:class:`suspctl.errors.LiftOffAtRestError` naming the corner.
"""

from __future__ import annotations

import numpy as np

from ..errors import LiftOffAtRestError
from ..params import GRAVITY
from ..signals import signal_name
from ._assembly import SecondOrderModel
from .models import mechanics

__all__ = ["static_tyre_loads", "static_tyre_load_array", "static_tyre_deflections"]


def _rest(model: SecondOrderModel) -> np.ndarray:
    """Rest position ``q_s`` [m, rad], shape batch + (n,)."""
    vertical = np.array([u == "m" for u in model.dof_units], dtype=float)
    weight = -GRAVITY * (model.mass @ vertical)
    return np.linalg.solve(model.stiffness, weight[..., None])[..., 0]


def _tyre_elements(model: SecondOrderModel) -> list[int]:
    return [model.elements.index(signal_name("tyre_defl", c)) for c in model.corners]


def _check_positive(model: SecondOrderModel, loads: np.ndarray) -> None:
    bad = ~(loads > 0)
    if bad.any():
        where = np.argwhere(bad)[0]
        corner = model.corners[int(where[-1])]
        value = float(loads[tuple(where)])
        member = f" (member {tuple(int(i) for i in where[:-1])} of the batch)" \
            if loads.ndim > 1 else ""
        raise LiftOffAtRestError(
            f"{model.name}{member}: the static tyre load of corner {corner or 'the wheel'!r} "
            f"is {value:.6g} N, so that wheel would be off the ground at rest: the weight "
            "is carried by the other tyres (the centre of gravity or a mounted mass "
            "outside their support, or corner stiffnesses so unequal that the "
            "statically indeterminate car rests on three). Move the mass inside the "
            "wheelbase and track, or make the corners' springs and anti-roll bars "
            "less unequal.")


def static_tyre_load_array(model: SecondOrderModel) -> np.ndarray:
    """Static tyre load of every corner [N] from the model's equilibrium under
    gravity (module docstring), for a single or batched model.

    Parameters
    ----------
    model : SecondOrderModel
        The car's second-order form (any leading batch shape).

    Returns
    -------
    numpy.ndarray
        Shape batch + (n_corners,), in ``model.corners`` order [N].

    Raises
    ------
    LiftOffAtRestError
        A corner's load is not positive (that wheel would be off the ground at rest).
    """
    q_s = _rest(model)
    loads = []
    for e in _tyre_elements(model):
        defl = q_s @ model.deflection_map[e]
        loads.append(-model.element_stiffness[..., e] * defl)
    out = np.stack(loads, axis=-1)
    _check_positive(model, out)
    return out


def _model_of(car) -> SecondOrderModel:
    model = car if isinstance(car, SecondOrderModel) else mechanics(car)
    if model.batch_shape:
        raise ValueError(f"car is a batch of shape {model.batch_shape}; use "
                         "static_tyre_load_array for batches")
    return model


def static_tyre_loads(car) -> dict[str, float]:
    """Static tyre load of each corner [N]: the car's equilibrium under gravity with its
    own springs (motion ratios included), anti-roll bars and tyres (module docstring).

    Parameters
    ----------
    car : QuarterCar, HalfCarPitch, HalfCarRoll, FullCar or SecondOrderModel
        The car (a parameter set, or one unbatched model).

    Returns
    -------
    dict
        ``{corner: load}`` [N] (corner ``""`` for the quarter car); the loads sum to
        the car's weight ``g · total mass``.

    Raises
    ------
    LiftOffAtRestError
        A corner's load is not positive (that wheel would be off the ground at rest).
    """
    model = _model_of(car)
    loads = static_tyre_load_array(model)
    return {c: float(v) for c, v in zip(model.corners, loads)}


def static_tyre_deflections(car) -> dict[str, float]:
    """Static tyre compression of each corner [m]: :func:`static_tyre_loads` over the
    tyre stiffness -- the dynamic tyre deflection at which the wheel leaves the road.

    Parameters
    ----------
    car : QuarterCar, HalfCarPitch, HalfCarRoll, FullCar or SecondOrderModel
        The car (a parameter set, or one unbatched model).

    Returns
    -------
    dict
        ``{corner: deflection}`` [m].
    """
    model = _model_of(car)
    loads = static_tyre_load_array(model)
    out = {}
    for c, e, w in zip(model.corners, _tyre_elements(model), loads):
        out[c] = float(w / model.element_stiffness[e])
    return out
