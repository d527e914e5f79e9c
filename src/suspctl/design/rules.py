"""Tuning rules: starting gains and weights derived from the car itself.

The comparison and robustness studies tune every controller family by the same
rules, each a function of the car model (:class:`suspctl.model.CarModel`, or a
parameter set, which is wrapped):

* :func:`modal_mass_stiffness` -- mass or inertia and stiffness of each body mode
  seen through the suspension (the rules below scale by them);
* :func:`skyhook_coefficients` -- ideal skyhook ``c = 2 ζ sqrt(k m_s / n)`` per
  corner, on the corner's share of the body;
* :func:`sas_gains` -- cascade SAS: an attitude spring (a fraction of each mode's
  stiffness) and a skyhook damper (ratio ζ) per body mode, extra ride damping
  (a fraction of each corner's damper);
* :func:`heave_pd` and :func:`pd_mode_gains` -- a heave PD tuned by study 004's
  minimum-RMS step rule, spread over the body modes by inertia / mass;
* :func:`bryson_weights` -- LQR output weights 1 / (allowed value)²: stroke,
  static tyre deflection, and a comfort weight on the body accelerations;
* :func:`peak_constraints` -- H-infinity energy-to-peak limits on travel, tyre
  deflection and force;
* :func:`absorber_reach` -- what a vibration absorber within GA bounds can do at
  most (its highest tuning frequency, its largest share of the roll inertia).

>>> from suspctl import presets
>>> from suspctl.model import car_model
>>> qc = car_model(presets.get("study002").params)
>>> round(float(skyhook_coefficients(qc)["force"]), 1)   # 2·0.7·sqrt(12394 N/m · 210 kg)
2258.6
>>> round(float(bryson_weights(qc, stroke=0.08)["travel"]), 1)     # 1 / 0.08²
156.2
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.modes import modes
from ..errors import unknown
from ..model import car_model
from ..plants import static_tyre_deflections as plant_static_tyre_deflections
from ..signals import road_inputs_of, signal_name
from .hinf.state_feedback import PeakConstraint
from .sas.cascade import SasGains
from .sas.idt import idt_for

__all__ = ["modal_mass_stiffness", "skyhook_coefficients", "sas_gains", "heave_pd",
           "pd_mode_gains", "static_tyre_deflections", "bryson_weights", "peak_constraints",
           "AbsorberReach", "absorber_reach", "BODY_ACCELERATIONS", "mean_passive_damping",
           "semi_active_damper_range", "groundhook_coefficient"]

#: Body-acceleration outputs a comfort weight acts on (those the plant has).
BODY_ACCELERATIONS = ("heave_acc", "pitch_acc", "roll_acc")


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: must be finite and > 0")
    return value


def modal_mass_stiffness(model) -> dict[str, tuple[float, float]]:
    """Mass (or inertia) and stiffness of each body mode seen through the suspension.

    For each body mode of the car's input-decoupling transformation that is a degree
    of freedom of its model (heave, pitch, roll; not the full car's warp, nor the
    roll-plane car's pitch about its pivot): the diagonal mass-matrix entry ``m`` and
    the stiffness ``m ω²`` that puts the mode's undamped natural frequency ``ω`` on
    that mass.

    Parameters
    ----------
    model : CarModel or parameter set
        The car (a parameter set is wrapped by :func:`suspctl.model.car_model`).

    Returns
    -------
    dict
        ``{mode: (mass, stiffness)}``: kg and N/m for heave, kg·m² and N·m/rad for
        pitch and roll.
    """
    model = car_model(model)
    mech = model.mechanics()
    analysis = modes(model.params)
    out = {}
    for mode in idt_for(model).modes:
        if mode not in mech.dofs:
            continue
        k = mech.dofs.index(mode)
        inertia = mech.mass[k, k]
        w = 2 * np.pi * analysis.find(mode, which="undamped").frequency_hz
        out[mode] = (inertia, inertia * w**2)
    return out


def skyhook_coefficients(model, zeta: float = 0.7) -> dict[str, float]:
    """Ideal skyhook coefficient per actuator: ``2 ζ sqrt(k m_s / n)``.

    Each corner's spring ``k`` carries ``1/n`` of the sprung mass ``m_s`` (``n``
    corners); the coefficient gives that mass on that spring the damping ratio
    ``zeta`` against the sky.

    Parameters
    ----------
    model : CarModel or parameter set
        The car.
    zeta : float
        Damping ratio [-], > 0.

    Returns
    -------
    dict
        ``{actuator: c_sky}`` [N·s/m], keyed ``force`` or ``force_<corner>`` as the
        plant's inputs (what :func:`suspctl.design.skyhook_design` takes).
    """
    _positive("zeta", zeta)
    params = car_model(model).params
    corners = params.corners
    share = params.sprung_mass / len(corners)
    return {signal_name("force", c): 2 * zeta * np.sqrt(corner.wheel_rate * share)
            for c, corner in corners.items()}


def sas_gains(model, zeta: float = 0.7, spring: float = 0.05, ride_damping: float = 0.2,
              scale: float = 1.0) -> SasGains:
    """Cascade SAS gains from the car: attitude spring and skyhook per body mode,
    extra ride damping per corner, all times ``scale``.

    Attitude loop, per body mode of :func:`modal_mass_stiffness` with mass ``m`` and
    stiffness ``k``: spring ``scale · spring · k`` and skyhook
    ``scale · 2 ζ sqrt(k m)``.  Ride loop, per corner: no spring, damper
    ``scale · ride_damping · c`` with ``c`` the corner's passive damper.

    Parameters
    ----------
    model : CarModel or parameter set
        The car.
    zeta : float
        Skyhook damping ratio of each body mode [-].
    spring : float
        Attitude spring as a fraction of the mode's stiffness [-].
    ride_damping : float
        Ride-loop damper as a fraction of the corner's passive damper [-].
    scale : float
        Common factor on every gain [-] (the one parameter a tuning varies).

    Returns
    -------
    SasGains
        For :func:`suspctl.design.sas_design` with variant ``"both"``.
    """
    for name, v in (("zeta", zeta), ("scale", scale)):
        _positive(name, v)
    for name, v in (("spring", spring), ("ride_damping", ride_damping)):
        if isinstance(v, bool) or not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{name} = {v!r}: must be a finite fraction >= 0")
    model = car_model(model)
    attitude = {mode: (scale * spring * k, scale * 2 * zeta * np.sqrt(k * inertia))
                for mode, (inertia, k) in modal_mass_stiffness(model).items()}
    ride = {c: (0.0, scale * ride_damping * corner.wheel_damping)
            for c, corner in model.params.corners.items()}
    return SasGains(attitude=attitude, ride=ride)


def heave_pd(model, *, step_height: float = 0.1, window=(0.0, 3.0),
             bounds=((1.0, 1e6), (1.0, 1e6)), maxiter: int = 40, popsize: int = 10,
             seed: int = 0):
    """A heave PD tuned by study 004's rule: minimum RMS heave after a road step.

    The PD measures body heave and commands a heave force, which the car's
    input-decoupling transformation spreads over its actuators; the step is under
    the plant's first road input (all of a quarter car's road, the front-left or
    front wheel of the others).

    Parameters
    ----------
    model : CarModel or parameter set
        The car (displacement-input plant: the PD measures absolute heave).
    step_height : float
        Height of the road step [m].
    window : tuple of float
        ``(start, end)`` of the RMS window [s].
    bounds : tuple of tuple
        Search ranges of Kp [N/m] and Kd [N·s/m].
    maxiter, popsize : int
        Differential-evolution generations and population factor.
    seed : int
        Same seed, same gains.

    Returns
    -------
    DesignResult
        From :func:`suspctl.design.tune_pd`; ``gains["kp"]``, ``gains["kd"]``;
        ``info["step_input"]`` names the road input stepped.
    """
    from .pid import tune_pd

    model = car_model(model)
    p = model.plant
    idt = idt_for(model)
    step_input = road_inputs_of(p.input_labels)[0]
    pd = tune_pd(p, measurement="heave", actuators=idt.actuators,
                 output_map=idt.T[:, idt.modes.index("heave")], response="heave",
                 step_input=step_input, step_height=step_height, window=window,
                 maxiter=maxiter, popsize=popsize, seed=seed, bounds=bounds)
    pd.info["step_input"] = step_input
    return pd


def pd_mode_gains(model, kp: float, kd: float, scale: float = 1.0) -> dict:
    """A heave PD spread over every body mode in proportion to its mass or inertia.

    Mode ``j`` with mass (inertia) ``m_j`` gets ``(scale · kp m_j / m_heave,
    scale · kd m_j / m_heave)``, so every mode sees the heave loop's natural
    frequency and damping ratio.

    Parameters
    ----------
    model : CarModel or parameter set
        The car; it must have a heave degree of freedom.
    kp : float
        Heave proportional gain [N/m].
    kd : float
        Heave derivative gain [N·s/m].
    scale : float
        Common factor on every gain [-].

    Returns
    -------
    dict
        ``{mode: (kp_j, kd_j)}`` [N/m, N·s/m for heave; N·m/rad, N·m·s/rad for
        pitch and roll], for :func:`suspctl.design.pd_cascade`.

    Raises
    ------
    ValueError
        ``kp``, ``kd`` or ``scale`` is not finite and positive.
    """
    for name, value in (("kp", kp), ("kd", kd), ("scale", scale)):
        _positive(name, value)
    modal = modal_mass_stiffness(model)
    if "heave" not in modal:
        raise unknown("body mode (heave PD)", "heave", modal)
    m_body = modal["heave"][0]
    return {mode: (scale * (kp * inertia / m_body), scale * (kd * inertia / m_body))
            for mode, (inertia, _) in modal.items()}


def static_tyre_deflections(model) -> dict[str, float]:
    """Static tyre deflection per corner [m]: static tyre load / tyre stiffness, the
    load being the car's own equilibrium under gravity
    (:func:`suspctl.plants.static_tyre_loads`; the lever rule only where the corners
    are alike).

    Parameters
    ----------
    model : CarModel or parameter set
        The car.

    Returns
    -------
    dict
        ``{corner: deflection}`` [m]; the dynamic tyre deflection at which the
        wheel leaves the road.
    """
    return plant_static_tyre_deflections(car_model(model).params)


def bryson_weights(model, stroke: float, comfort: float = 1.0) -> dict[str, float]:
    """LQR output weights by Bryson's rule, 1 / (largest allowed value)².

    Per corner: travel ``1/stroke²`` [1/m²] and tyre deflection ``1/(static tyre
    deflection)²`` [1/m²] (:func:`static_tyre_deflections`: the car's own static
    equilibrium); then ``comfort`` on every body acceleration the plant outputs.
    The control weight by the same rule is ``1/F_max²`` (``force_weight`` of
    :func:`suspctl.design.lqr_design`).

    Parameters
    ----------
    model : CarModel or parameter set
        The car (its plant says which accelerations exist).
    stroke : float
        Allowed suspension travel [m].
    comfort : float
        Weight on each body acceleration [1/(m/s²)², 1/(rad/s²)²].

    Returns
    -------
    dict
        ``{output: weight}``: travel and tyre deflection per corner, then the
        accelerations.
    """
    _positive("stroke", stroke)
    if isinstance(comfort, bool) or not (np.isfinite(comfort) and comfort >= 0):
        raise ValueError(f"comfort = {comfort!r}: must be finite and >= 0")
    model = car_model(model)
    weights = {}
    for c, defl in static_tyre_deflections(model).items():
        weights[signal_name("travel", c)] = 1 / stroke**2
        weights[signal_name("tyre_defl", c)] = 1 / defl**2
    weights.update({a: comfort for a in BODY_ACCELERATIONS if a in model.plant.output_labels})
    return weights


def peak_constraints(model, stroke: float, force: float, energy: float,
                     tyre: bool = True) -> list[PeakConstraint]:
    """H-infinity energy-to-peak limits: travel and tyre deflection per corner, force.

    Parameters
    ----------
    model : CarModel or parameter set
        The car.
    stroke : float
        Peak travel allowed at every corner [m].
    force : float
        Peak actuator force allowed [N].
    energy : float
        Road-velocity energy for which the limits hold [m²/s].
    tyre : bool
        Also limit each tyre deflection to its static deflection (the wheel stays on
        the road).

    Returns
    -------
    list of PeakConstraint
        Every travel, then every tyre deflection (if ``tyre``), then the force.
    """
    defl = static_tyre_deflections(model)
    cons = [PeakConstraint(signal_name("travel", c), stroke, energy) for c in defl]
    if tyre:
        cons += [PeakConstraint(signal_name("tyre_defl", c), d, energy) for c, d in defl.items()]
    cons.append(PeakConstraint("force", force, energy))
    return cons


@dataclass(frozen=True)
class AbsorberReach:
    """The most a vibration absorber within GA bounds can do on a car's roll.

    Attributes
    ----------
    mass_min, mass_max : float
        Bounds of the absorber mass [kg].
    stiffness_max : float
        Upper bound of the absorber stiffness [N/m].
    lever_arm : float
        Lateral distance of the absorber from the centre line, ``|y|`` [m].
    roll_inertia : float
        The body's roll inertia [kg·m²].
    """

    mass_min: float
    mass_max: float
    stiffness_max: float
    lever_arm: float
    roll_inertia: float

    @property
    def max_tuning_frequency_hz(self) -> float:
        """Highest tuning frequency ``sqrt(k_max / m_min) / 2π`` [Hz]."""
        return np.sqrt(self.stiffness_max / self.mass_min) / (2 * np.pi)

    @property
    def max_roll_inertia_ratio(self) -> float:
        """Largest share of the roll inertia, ``m_max y² / I_x`` [-]."""
        return self.mass_max * self.lever_arm**2 / self.roll_inertia


def absorber_reach(model, variables: dict) -> AbsorberReach:
    """What an absorber within the GA's bounds can reach on the car's roll.

    Parameters
    ----------
    model : CarModel or parameter set
        A car with an absorber (its lateral position ``y`` is kept by the GA) and a
        roll inertia.
    variables : dict
        The GA's ``{field path: (lower, upper)}``; must bound ``absorber.mass`` [kg]
        and ``absorber.stiffness`` [N/m].

    Returns
    -------
    AbsorberReach
    """
    params = car_model(model).params
    absorber = getattr(params, "absorber", None)
    if absorber is None:
        raise ValueError(f"{type(params).__name__} has no absorber: give the car the GA "
                         "tunes (e.g. preset 'study000_absorber')")
    for name in ("absorber.mass", "absorber.stiffness"):
        if name not in variables:
            raise unknown("GA variable (absorber bounds)", name, variables)
    m_lo, m_hi = variables["absorber.mass"]
    return AbsorberReach(mass_min=m_lo, mass_max=m_hi,
                         stiffness_max=variables["absorber.stiffness"][1],
                         lever_arm=abs(absorber.y), roll_inertia=params.roll_inertia)


def mean_passive_damping(model) -> float:
    """The car's passive strut damping, averaged over its corners.

    Parameters
    ----------
    model : CarModel or parameter set
        The car whose struts are averaged.

    Returns
    -------
    float
        Mean damping coefficient [N·s/m].
    """
    corners = car_model(model).params.corners
    return float(np.mean([c.wheel_damping for c in corners.values()]))


def semi_active_damper_range(model, low: float = 0.2, high: float = 3.0) -> tuple[float, float]:
    """Damping range of a semi-active damper replacing the passive one:
    ``(low, high) ×`` :func:`mean_passive_damping`.

    Parameters
    ----------
    model : CarModel or parameter set
        The car.
    low, high : float
        Fractions of the passive damping, ``0 < low < high`` [-] (defaults: a damper
        that reaches from a fifth to three times the passive one).

    Returns
    -------
    (float, float)
        ``(c_min, c_max)`` [N·s/m].
    """
    _positive("low", low)
    _positive("high", high)
    if not low < high:
        raise ValueError(f"low = {low!r} must be below high = {high!r}")
    c = mean_passive_damping(model)
    return low * c, high * c


def groundhook_coefficient(model, share: float = 0.5) -> float:
    """Groundhook coefficient as a share of the passive damping [N·s/m].

    Parameters
    ----------
    model : CarModel or parameter set
        The car.
    share : float
        Fraction of :func:`mean_passive_damping` [-], > 0.

    Returns
    -------
    float
    """
    return _positive("share", share) * mean_passive_damping(model)
