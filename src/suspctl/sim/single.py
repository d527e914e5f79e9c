"""The single-system simulator: one plant or closed loop on a road or given inputs.

:func:`simulate` runs it on a road profile or on given inputs; :func:`input_array`
builds the input array.

Moved verbatim from the former ``sim.py`` (issue 25); :mod:`suspctl.sim` re-exports
the public names.
"""

from __future__ import annotations

import control
import numpy as np

from ..errors import unknown
from ..roads import Profile, road_inputs
from ..signals import is_velocity_road
from .batch import simulate_batch
from .discrete import _check_time
from .response import Response

__all__ = ["MIN_FEATURE_SAMPLES", "input_array", "simulate"]


def _input_array(system, road_or_inputs, t, road_kwargs) -> np.ndarray:
    names = list(system.input_labels)
    u = np.zeros((len(names), t.size))
    if isinstance(road_or_inputs, Profile):
        road_or_inputs = road_inputs(system, t, road_or_inputs, **road_kwargs)
    elif road_kwargs:
        raise TypeError(f"road options {sorted(road_kwargs)} need a road Profile")
    if isinstance(road_or_inputs, dict):
        from ..errors import InvalidArgumentError

        for k, v in road_or_inputs.items():
            if k not in names:
                raise unknown("input", k, names)
            try:
                arr = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                raise InvalidArgumentError(f"inputs[{k!r}] = {v!r}: give a number or {t.size} "
                                           "samples (one per time) in SI units") from None
            if arr.shape not in ((), (1,), t.shape):
                raise InvalidArgumentError(
                    f"inputs[{k!r}] has shape {arr.shape}: give a number or {t.size} samples "
                    f"(one per time of t, shape {t.shape})")
            u[names.index(k)] = np.broadcast_to(arr, t.shape)
        return u
    arr = np.asarray(road_or_inputs, dtype=float)
    if arr.ndim == 1 and len(names) == 1:
        arr = arr[None]
    if arr.shape != u.shape:
        raise ValueError(f"inputs must have shape {u.shape} for {names}, got {arr.shape}")
    return arr


#: Fewest time samples a finite road feature (a bump) should span.  Measured on the
#: study002 quarter car, a 50 mm x 0.2 m cosine bump at 30 m/s: 10 samples per bump
#: give the peak travel within 0.02 % of 0.1 ms sampling, 3.3 samples 1 %, under one
#: sample anything from -100 % (the bump falls between samples) to +27 %.
MIN_FEATURE_SAMPLES = 10


def _warn_coarse(profile, dt: float, road_kwargs: dict) -> None:
    """:class:`CoarseSamplingWarning` when a bump spans fewer than
    :data:`MIN_FEATURE_SAMPLES` time samples."""
    import warnings

    from ..errors import CoarseSamplingWarning
    from ..roads.deterministic import FiniteBump

    if not isinstance(profile, FiniteBump):
        return
    speed = road_kwargs.get("speed")
    if profile.domain == "space":
        if not (isinstance(speed, (int, float, np.number)) and speed > 0):
            return  # road_inputs names a missing or bad speed
        seconds = profile.length / float(speed)
    else:
        seconds = profile.length
    samples = seconds / dt
    if samples < MIN_FEATURE_SAMPLES:
        warnings.warn(
            f"{type(profile).__name__} of length {profile.length:g} "
            f"{'m' if profile.domain == 'space' else 's'} lasts {seconds * 1e3:.3g} ms = "
            f"{samples:.2g} time samples at dt = {dt * 1e3:g} ms: too few for its peaks "
            f"(under one sample a peak can be missed or overstated); use dt <= "
            f"{seconds / MIN_FEATURE_SAMPLES:.2g} s for {MIN_FEATURE_SAMPLES} samples",
            CoarseSamplingWarning, stacklevel=3)


def _has_jumps(profile: Profile, road_kwargs: dict) -> bool:
    right = road_kwargs.get("right", "same")
    return not profile.smooth or (isinstance(right, Profile) and not right.smooth)


def simulate(plant, road_or_inputs, t, *, x0=None, method: str = "foh",
             **road_kwargs) -> Response:
    """Simulate one system on a road profile or on given inputs.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous-time, with named inputs (a plant or a closed loop).
    road_or_inputs : Profile, dict or array_like
        A road :class:`~suspctl.roads.Profile` (mapped onto every road input by
        :func:`suspctl.roads.road_inputs` with ``road_kwargs``: ``speed``,
        ``wheelbase``, ``right``, ``delay``), a dict ``{input_name: samples}``
        (missing inputs are zero), or an array of shape (m, T).  A road with jumps
        (a :class:`~suspctl.roads.Step`, pulses, a square wave) on a velocity-form
        system (``road_vel`` inputs) is simulated on its exact displacement form
        (:func:`suspctl.closedloop.displacement_form`).
    t : array_like
        Evenly spaced times [s].
    x0 : array_like, optional
        Initial state (default zero: static equilibrium).
    method : {"foh", "zoh"}
        Input interpolation between samples (``"foh"`` as ``forced_response``).
    **road_kwargs
        Options of :func:`suspctl.roads.road_inputs` when ``road_or_inputs`` is a
        Profile: ``speed`` [m/s], ``wheelbase`` [m], ``right``, ``delay`` [s].

    Returns
    -------
    Response

    Raises
    ------
    suspctl.errors.SimulationDivergedError
        When an output or the state is not finite (an unstable system, extreme
        parameters): never a response holding inf or NaN.

    Warns
    -----
    suspctl.errors.CoarseSamplingWarning
        When a bump spans fewer than :data:`MIN_FEATURE_SAMPLES` time samples (the
        message says how many and the ``dt`` that would do).
    """
    if not isinstance(plant, control.StateSpace):
        raise TypeError(f"plant must be a control.StateSpace, got {type(plant).__name__}")
    t, dt = _check_time(t)
    if isinstance(road_or_inputs, Profile):
        _warn_coarse(road_or_inputs, dt, road_kwargs)
    if isinstance(road_or_inputs, Profile) and _has_jumps(road_or_inputs, road_kwargs) and any(
            is_velocity_road(n) for n in plant.input_labels):
        from ..closedloop import displacement_form

        plant = displacement_form(plant)  # exact: a step needs no velocity impulse
    u = _input_array(plant, road_or_inputs, t, road_kwargs)
    res = simulate_batch([plant], t, u, x0=None if x0 is None else np.asarray(x0)[None],
                         method=method)
    return Response(t, res.outputs[0], res.output_names, u, tuple(plant.input_labels),
                    plant.name, res.final_state[0])


def input_array(system, road_or_inputs, t, **road_kwargs) -> np.ndarray:
    """Every input of ``system`` sampled at ``t``, in the system's input order.

    Parameters
    ----------
    system : control.StateSpace
        Named-signal system.
    road_or_inputs : Profile, dict or ndarray
        A road profile (its ``road_<c>`` / ``road_vel_<c>`` inputs are synthesised),
        ``{input name: samples}`` (missing inputs are zero) or the whole array.
    t : ndarray
        Evenly spaced times [s].
    **road_kwargs
        Options of :func:`suspctl.roads.road_inputs` (``speed`` [m/s], ...); only
        with a profile.

    Returns
    -------
    ndarray, shape (n_inputs, len(t))
    """
    return _input_array(system, road_or_inputs, np.asarray(t, dtype=float), road_kwargs)
