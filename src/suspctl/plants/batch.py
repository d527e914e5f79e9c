"""Batches of plants of identical structure, as stacked state-space arrays.

Optimisers evaluate whole populations of designs at once.  A :class:`PlantBatch`
holds ``A (N, n, n)``, ``B (N, n, m)``, ``C (N, p, n)``, ``D (N, p, m)`` and the signal
names shared by all members; :func:`suspctl.simulate_batch` and the closed-form RMS
functions take it directly.

Build one from

* a list of ``control.StateSpace`` systems with the same signal names
  (:meth:`PlantBatch.from_systems`),
* a list of parameter sets (:func:`plant_batch`), or
* a template parameter set and arrays of values for some of its mass, stiffness and
  damping fields (:func:`plant_batch` with ``fields=``).  These enter M, K and C
  linearly, so the batch is assembled as ``template + Σ Δθ · ∂(M, K, C)/∂θ`` in a few
  vectorised operations -- exact, and without building N models in Python.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import control
import numpy as np

from ..errors import unknown
from ._assembly import SecondOrderModel, StateMatrices
from .models import mechanics

__all__ = ["PlantBatch", "plant_batch", "mechanics_batch", "replace_field", "as_batch",
           "field_unit", "field_value"]

_LINEAR_UNITS = {"kg", "kg·m²", "N/m", "N·s/m"}


@dataclass(frozen=True)
class PlantBatch(StateMatrices):
    """N linear systems of identical structure: :class:`StateMatrices` with one
    leading batch axis, validated, and a name.

    Attributes
    ----------
    A, B, C, D : ndarray
        Shapes (N, n, n), (N, n, m), (N, p, n), (N, p, m).
    states : tuple of str
        State names (n).
    inputs : tuple of str
        Input names (m).
    outputs : tuple of str
        Output names (p).
    name : str
        Name of the batch (members are ``name[i]``).
    """

    name: str = "batch"

    def __post_init__(self):
        A, B, C, D = (np.asarray(x, dtype=float) for x in (self.A, self.B, self.C, self.D))
        if A.ndim != 3 or A.shape[1] != A.shape[2]:
            raise ValueError(f"PlantBatch.A must have shape (N, n, n), got {A.shape}")
        N, n = A.shape[:2]
        for label, X, shape in (("B", B, (N, n, len(self.inputs))),
                                ("C", C, (N, len(self.outputs), n)),
                                ("D", D, (N, len(self.outputs), len(self.inputs)))):
            if X.shape != shape:
                raise ValueError(f"PlantBatch.{label} must have shape {shape}, got {X.shape}")
        if len(self.states) != n:
            raise ValueError(f"PlantBatch has {n} states but {len(self.states)} state names")
        for label, X in (("A", A), ("B", B), ("C", C), ("D", D)):
            if not np.all(np.isfinite(X)):
                raise ValueError(f"PlantBatch.{label} contains NaN or infinite entries")
            object.__setattr__(self, label, X)

    def __len__(self) -> int:
        return self.A.shape[0]

    @property
    def nstates(self) -> int:
        """Number of states n."""
        return self.A.shape[1]

    @classmethod
    def from_systems(cls, systems) -> PlantBatch:
        """Stack ``control.StateSpace`` systems with identical signal names.

        Parameters
        ----------
        systems : iterable of control.StateSpace
            Continuous-time systems with the same inputs, outputs and state count.
        """
        systems = list(systems)
        if not systems:
            raise ValueError("a PlantBatch needs at least one system")
        first = systems[0]
        for k, s in enumerate(systems):
            if not isinstance(s, control.StateSpace):
                raise TypeError(f"systems[{k}] is {type(s).__name__}, not a control.StateSpace")
            if not s.isctime():
                raise ValueError(f"systems[{k}] is discrete-time; suspctl simulates "
                                 "continuous-time plants")
            if (s.input_labels != first.input_labels or s.output_labels != first.output_labels
                    or s.nstates != first.nstates):
                raise ValueError(
                    f"systems[{k}] ({s.name}) differs in structure from systems[0] "
                    f"({first.name}): same inputs, outputs and state count are required"
                )
        return cls(
            A=np.stack([np.asarray(s.A) for s in systems]),
            B=np.stack([np.asarray(s.B) for s in systems]),
            C=np.stack([np.asarray(s.C) for s in systems]),
            D=np.stack([np.asarray(s.D) for s in systems]),
            states=tuple(first.state_labels),
            inputs=tuple(first.input_labels),
            outputs=tuple(first.output_labels),
            name=first.name,
        )

    @classmethod
    def from_model(cls, model: SecondOrderModel, road: str = "displacement") -> PlantBatch:
        """A batched :class:`SecondOrderModel` (or a single one, as a batch of 1).

        Parameters
        ----------
        model : SecondOrderModel
            Batched (one leading axis) or single.
        road : {"displacement", "velocity"}
            Road-input form (see :meth:`SecondOrderModel.state_space`).
        """
        if not model.batch_shape:
            model = SecondOrderModel.stack([model])
        m = model.matrices(road)
        return cls(**{f.name: getattr(m, f.name) for f in dataclasses.fields(m)}, name=model.name)

    def system(self, index: int) -> control.StateSpace:
        """Member ``index`` as a ``control.StateSpace``.

        Parameters
        ----------
        index : int
            Position in the batch.
        """
        return control.ss(self.A[index], self.B[index], self.C[index], self.D[index],
                          states=list(self.states), inputs=list(self.inputs),
                          outputs=list(self.outputs), name=f"{self.name}[{index}]")

    def with_combinations(self, combos: dict) -> PlantBatch:
        """A batch with extra outputs that are linear combinations of existing ones,
        ``{new_name: {output: coefficient, ...}}`` (e.g. body minus road =
        ``{"travel": 1, "tyre_defl": 1}``).

        Parameters
        ----------
        combos : dict
            ``{new_output: {existing_output: coefficient}}``; names already present
            are kept as they are.
        """
        C, D, names = [self.C], [self.D], list(self.outputs)
        for new, weights in combos.items():
            if new in names:
                continue
            c = np.zeros_like(self.C[:, :1, :])
            d = np.zeros_like(self.D[:, :1, :])
            for out, w in weights.items():
                k = self.output_index(out)
                c = c + w * self.C[:, k:k + 1, :]
                d = d + w * self.D[:, k:k + 1, :]
            C.append(c)
            D.append(d)
            names.append(new)
        return dataclasses.replace(self, C=np.concatenate(C, axis=1), D=np.concatenate(D, axis=1),
                                   outputs=tuple(names))

    def output_index(self, name: str) -> int:
        """Position of output ``name`` (``UnknownNameError`` listing the outputs).

        Parameters
        ----------
        name : str
            Output name.
        """
        return _index("output", self.outputs, name)

    def input_index(self, name: str) -> int:
        """Position of input ``name`` (``UnknownNameError`` listing the inputs); see
        :meth:`output_index`.

        Parameters
        ----------
        name : str
            Input name, one of ``inputs``.
        """
        return _index("input", self.inputs, name)


def _index(kind: str, names: tuple, name: str) -> int:
    try:
        return names.index(name)
    except ValueError:
        raise unknown(kind, name, names) from None


def as_batch(plants) -> PlantBatch:
    """A PlantBatch from a PlantBatch, one StateSpace or a list of them.

    Parameters
    ----------
    plants : PlantBatch, control.StateSpace or list of control.StateSpace
        Returned as it is if already a batch.
    """
    if isinstance(plants, PlantBatch):
        return plants
    if isinstance(plants, control.StateSpace):
        return PlantBatch.from_systems([plants])
    return PlantBatch.from_systems(list(plants))


def replace_field(params, path: str, value):
    """``dataclasses.replace`` along a dotted path (``"front.damping"``), validated.

    Parameters
    ----------
    params : dataclass instance
        A parameter set.
    path : str
        Field name, dotted for nested parts (``"absorber.mass"``).
    value : object
        The new value (validated by the parameter class).

    Returns
    -------
    dataclass instance
        A new parameter set.
    """
    head, _, rest = path.partition(".")
    if not dataclasses.is_dataclass(params) or head not in {f.name for f in dataclasses.fields(params)}:
        valid = [f.name for f in dataclasses.fields(params)] if dataclasses.is_dataclass(params) else []
        raise unknown(f"field of {type(params).__name__}", path, valid)
    if rest:
        inner = getattr(params, head)
        if inner is None:
            raise ValueError(f"{type(params).__name__}.{head} is None; cannot set {path!r}")
        value = replace_field(inner, rest, value)
    return dataclasses.replace(params, **{head: value})


def field_unit(params, path: str) -> str:
    """SI unit of the field at a dotted path (``UnknownNameError`` naming the valid
    fields or parts).

    Parameters
    ----------
    params : dataclass instance
        A parameter set.
    path : str
        Field name, dotted for nested parts.

    Returns
    -------
    str
        ``""`` for a field without a unit.
    """
    obj = params
    parts = path.split(".")
    for part in parts[:-1]:
        names = [f.name for f in dataclasses.fields(obj)]
        sub = getattr(obj, part, None) if part in names else None
        if sub is None or not dataclasses.is_dataclass(sub):
            nested = [n for n in names if dataclasses.is_dataclass(getattr(obj, n))]
            if not nested:
                raise unknown(f"field of {type(obj).__name__} (it has no nested parts, so "
                              f"{path!r} cannot be a dotted path)", part, names)
            raise unknown(f"part of {type(obj).__name__} (in field path {path!r})", part,
                          nested)
        obj = sub
    for f in dataclasses.fields(obj):
        if f.name == parts[-1]:
            return f.metadata.get("unit", "")
    raise unknown(f"field of {type(obj).__name__}", parts[-1], [f.name for f in dataclasses.fields(obj)])


def plant_batch(params, road: str = "displacement", fields: dict | None = None) -> PlantBatch:
    """Batch of plants from parameter sets.

    Parameters
    ----------
    params : parameter set or list of parameter sets
        A list builds one member per set (any fields may differ, not the structure).
        A single set is the template for ``fields``.
    road : {"displacement", "velocity"}
    fields : dict, optional
        ``{field_path: values}`` with 1-D arrays of equal length N, e.g.
        ``{"unsprung_mass": m2, "spring_stiffness": k1}``; paths may be dotted
        (``"front.damping"``, ``"absorber.mass"``).  Only mass, inertia, stiffness and
        damping fields (which enter the model linearly) are allowed; every value is
        validated like the parameter field itself.

    Returns
    -------
    PlantBatch
    """
    return PlantBatch.from_model(mechanics_batch(params, fields), road)


def mechanics_batch(params, fields: dict | None = None) -> SecondOrderModel:
    """The batched :class:`SecondOrderModel` behind :func:`plant_batch` (same
    arguments, without ``road``): what the nonlinear car is built from.

    Parameters
    ----------
    params : parameter set or list of parameter sets
        As for :func:`plant_batch`.
    fields : dict, optional
        As for :func:`plant_batch`.

    Returns
    -------
    SecondOrderModel
        With one leading batch axis.
    """
    if fields is None:
        return SecondOrderModel.stack([mechanics(p) for p in params])
    template = params
    base = mechanics(template)
    values = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in fields.items()}
    sizes = {len(v) for v in values.values()}
    if len(sizes) != 1:
        raise ValueError(f"fields must all have the same length, got {sorted(sizes)}")
    N = sizes.pop()
    arrays = {name: np.broadcast_to(getattr(base, name), (N,) + getattr(base, name).shape).copy()
              for name in ("mass", "damping", "stiffness", "road_stiffness", "road_damping",
                           "element_stiffness", "element_damping")}
    for path, v in values.items():
        unit = field_unit(template, path)
        if unit not in _LINEAR_UNITS:
            raise ValueError(
                f"field {path!r} [{unit}] does not enter the model linearly; build the "
                "batch from a list of parameter sets instead"
            )
        # validate every value through the parameter class (rule and message)
        bad = ~np.isfinite(v)
        if bad.any():
            replace_field(template, path, float(v[bad][0]))  # raises, naming the field
        replace_field(template, path, float(v.min()))  # the rules are monotonic bounds
        replace_field(template, path, float(v.max()))
        current = field_value(template, path)
        bumped = mechanics(replace_field(template, path, current + 1.0))
        delta = v - current
        for name, arr in arrays.items():
            d = getattr(bumped, name) - getattr(base, name)
            arr += delta.reshape((N,) + (1,) * d.ndim) * d
    return dataclasses.replace(base, **arrays)


def field_value(params, path: str) -> float:
    """Value of the field at a dotted path, as a float.

    Parameters
    ----------
    params : dataclass instance
        A parameter set.
    path : str
        Field name, dotted for nested parts (as for :func:`field_unit`).

    Returns
    -------
    float
    """
    obj = params
    for part in path.split("."):
        obj = getattr(obj, part)
    return float(obj)

