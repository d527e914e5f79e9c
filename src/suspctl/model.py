"""One car model: validated parameters together with the plant built from them.

Every design entry point takes a :class:`CarModel` (or, where no geometry is needed, a
bare plant), so the parameters and the plant a design sees cannot belong to two
different cars. Build one with :func:`car_model`::

    >>> from suspctl import presets
    >>> from suspctl.model import car_model
    >>> model = car_model(presets.get("study002").params)
    >>> model.plant.ninputs, model.corners
    (2, ('',))
    >>> heavier = model.replace(sprung_mass=300.0)   # a perturbed car, same signals
    >>> heavier.plant.output_labels == model.plant.output_labels
    True
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control

from .plants import SecondOrderModel, mechanics, plant, replace_field

__all__ = ["CarModel", "car_model", "as_plant", "require_model", "ROAD_FORMS"]

#: The plant's road input: ``road_<c>`` [m] or ``road_vel_<c>`` [m/s].
ROAD_FORMS = ("displacement", "velocity")


@dataclass(frozen=True)
class CarModel:
    """Validated car parameters and the named-signal plant built from them.

    Parameters
    ----------
    params : QuarterCar, HalfCarPitch, HalfCarRoll or FullCar
        The car (SI units, validated when it was made).
    road : {"displacement", "velocity"}
        The plant's road input: displacement ``road_<c>`` [m] or velocity
        ``road_vel_<c>`` [m/s].

    Attributes
    ----------
    plant : control.StateSpace
        :func:`suspctl.plants.plant` of ``params`` in the ``road`` form.
    """

    params: object
    road: str = "displacement"
    plant: control.StateSpace = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.road not in ROAD_FORMS:
            from .errors import unknown

            raise unknown("road input form", self.road, ROAD_FORMS)
        object.__setattr__(self, "plant", plant(self.params, road=self.road))

    @property
    def corners(self) -> tuple[str, ...]:
        """Corner suffixes of the car's signals (``("",)`` for the quarter car)."""
        return tuple(self.params.corners)

    def mechanics(self) -> SecondOrderModel:
        """The second-order form (M, C, K and output rows) behind :attr:`plant`.

        Returns
        -------
        SecondOrderModel
        """
        return mechanics(self.params)

    def replace(self, **fields) -> CarModel:
        """The same car with some parameters changed (dotted paths as ``a__b``).

        Parameters
        ----------
        **fields : float
            ``field=value`` in SI units; a nested field is written with a double
            underscore (``front__damping=1500.0`` for ``front.damping``).

        Returns
        -------
        CarModel
            A new model in the same road form; the signals are unchanged.
        """
        params = self.params
        for name, value in fields.items():
            params = replace_field(params, name.replace("__", "."), value)
        return CarModel(params, road=self.road)

    def with_road(self, road: str) -> CarModel:
        """The same car with another road input form.

        Parameters
        ----------
        road : {"displacement", "velocity"}
            The new road input form (``road_<c>`` [m] or ``road_vel_<c>`` [m/s]).

        Returns
        -------
        CarModel
        """
        return CarModel(self.params, road=road)


def car_model(params, road: str = "displacement") -> CarModel:
    """A :class:`CarModel` of ``params``; a :class:`CarModel` is returned as it is
    (or re-formed when ``road`` differs).

    Parameters
    ----------
    params : QuarterCar, HalfCarPitch, HalfCarRoll, FullCar or CarModel
        The car (SI units).
    road : {"displacement", "velocity"}
        The plant's road input: ``road_<c>`` [m] or ``road_vel_<c>`` [m/s].

    Returns
    -------
    CarModel
    """
    if isinstance(params, CarModel):
        return params if params.road == road else params.with_road(road)
    return CarModel(params, road=road)


def as_plant(model) -> control.StateSpace:
    """The plant of a :class:`CarModel`, or a :class:`control.StateSpace` as it is.

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car model, or a bare named-signal plant.

    Returns
    -------
    control.StateSpace

    Raises
    ------
    TypeError
        ``model`` is neither (for instance a bare parameter set: wrap it with
        :func:`car_model`).
    """
    if isinstance(model, CarModel):
        return model.plant
    if isinstance(model, control.StateSpace):
        return model
    raise TypeError(f"expected a CarModel or a control.StateSpace, got "
                    f"{type(model).__name__}; build one with suspctl.model.car_model(params)")


def require_model(model, who: str) -> CarModel:
    """``model`` itself when it is a :class:`CarModel`; a design that needs the car's
    geometry calls this on its first argument.

    Parameters
    ----------
    model : CarModel
        The car model (anything else raises the ``TypeError`` below).
    who : str
        The calling function's name, for the message.

    Returns
    -------
    CarModel

    Raises
    ------
    TypeError
        ``model`` is a bare parameter set or plant: the error names
        ``car_model(params)`` as the fix.
    """
    if isinstance(model, CarModel):
        return model
    what = ("a bare plant (it carries no geometry)" if isinstance(model, control.StateSpace)
            else f"a {type(model).__name__}")
    raise TypeError(f"{who} needs the car's geometry, so its first argument must be a "
                    f"suspctl.model.CarModel, not {what}; pass "
                    f"suspctl.model.car_model(params) (it builds the plant from the same "
                    f"parameters)")
