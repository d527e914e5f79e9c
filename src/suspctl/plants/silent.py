"""Structural integrators of velocity-form cars: the full car's road-warp mode, exactly.

In the velocity-input form (``road="velocity"``) the states are the element
deflections ``e = D q - E r`` (travel, tyre deflection, seat ...) and the DOF
velocities ``q'``.  A car with more elements than degrees of freedom has
``k = n_elements - n_dofs`` combinations ``ℓ`` of deflections with ``ℓᵀ D = 0``: the
full car has one (four corners, three body DOFs: the *warp*), so

    ℓᵀ e' = -ℓᵀ E r'      (no state, no force enters)

is a pure integrator of the road's warp velocity, whose value is the road's warp
height.  It is uncontrollable (a force between body and wheel moves no ``ℓᵀ e``),
it is at s = 0 exactly, and it is marginal, not unstable: bounded for every bounded
road.  Numerically its eigenvalue lands at ±1e-15, and every verdict that asks
``Re λ < 0`` of it flips with the round-off.

This module finds those directions from the *structure* -- the state names of the
velocity form and the deflection rows of ``A``, which are the car's geometry ``[0 D]``
-- never from an eigenvalue tolerance, and gives every path one way to treat them:

* :func:`silent_modes` of any system whose states include a velocity-form car (a
  plant, a closed loop built by name, a plant with Padé delays or road filters
  upstream) returns the left vectors ``L`` (``L A = 0`` exactly by structure), the
  right vectors ``V`` (``A V = 0``, ``L V = I``) and an orthonormal basis ``P`` of
  ``ker L``;
* :meth:`SilentModes.eigenvalues` gives the eigenvalues of the rest of the system
  (``A`` restricted to its invariant subspace ``ker L``), which every stability
  verdict uses;
* :meth:`SilentModes.reduce` gives the system on ``z = P Π x`` (Π the projector onto
  ``ker L`` along ``V``), whose dynamics do not depend on the warp at all
  (``z' = P A Pᵀ z + P Π B u``), for designs (LQR) and covariances.

Anti-roll bars (``front_arb_defl``, ``rear_arb_defl``) are elements too: each adds a
combination (bar minus left plus right travel) that is constant by structure and that
no input reaches; the same mechanism counts and removes it.  A system with no such
group (quarter and half cars, displacement forms) has ``k = 0`` and every path is
unchanged.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..signals import CORNER_SETS

__all__ = ["SilentModes", "silent_modes", "structural_eigenvalues", "minimal_without_warp"]

# Element (deflection) states and DOF-velocity states of the velocity-form plants.
_ELEMENT_BASES = ("travel", "tyre_defl", "seat_defl", "absorber_defl", "arb_defl")
_VELOCITY_BASES = ("heave_vel", "pitch_rate", "roll_rate", "wheel_vel", "axle_heave_vel",
                   "axle_roll_rate", "seat_vel", "absorber_vel")
_CORNERS = sorted({c for cs in CORNER_SETS.values() for c in cs if c})


def _names(bases):
    out = set(bases)
    for b in bases:
        out.update(f"{b}_{c}" for c in _CORNERS)
    return out


# anti-roll bars: one element per axle, deflection left minus right travel
_ELEMENTS = _names(_ELEMENT_BASES) | {"front_arb_defl", "rear_arb_defl"}
_VELOCITIES = _names(_VELOCITY_BASES)
_KNOWN = sorted(_ELEMENTS | _VELOCITIES, key=len, reverse=True)


@functools.lru_cache(maxsize=4096)  # a pure function of a label, asked for every state
def _split(label: str):                # of every system whose norm is taken
    """(prefix, name) for a state of a velocity-form car, else None."""
    for name in _KNOWN:
        if label == name:
            return "", name
        if label.endswith("_" + name):
            return label[: -len(name)], name
    return None


@dataclass(frozen=True)
class SilentModes:
    """The structural integrators of a system (see the module docstring).

    Attributes
    ----------
    left : ndarray, shape (k, n)
        ``L``: ``L A = 0`` and ``L B_force = 0`` by structure; ``L x`` is the road's
        warp height (per group), which only the road's warp velocity moves.
    right : ndarray, shape (n, k)
        ``V``: ``A V = 0``, ``L V = I`` (the static state on a unit warp).
    basis : ndarray, shape (n - k, n)
        ``P``: orthonormal rows spanning ``ker L`` (``P = I`` when ``k = 0``).
    states : tuple of str
        For each mode, the state-name prefix of the car it belongs to (``""`` for a
        bare plant, ``"full_car_"`` inside a closed loop).
    """

    left: np.ndarray
    right: np.ndarray
    basis: np.ndarray
    states: tuple = ()

    @property
    def count(self) -> int:
        """Number of structural integrators ``k``."""
        return int(self.left.shape[-2])

    def __bool__(self) -> bool:
        return self.count > 0

    @property
    def note(self) -> str:
        """One sentence on what is done with the modes (empty when there are none)."""
        if not self:
            return ""
        return (f"{self.count} structural integrator(s) at s = 0 (the road-warp mode of the "
                "velocity-form full car: the deflections' warp combination integrates the "
                "road's warp velocity, which no suspension force moves) are marginal by "
                "structure and kept out of stability verdicts, designs and covariances; they "
                "follow the road's warp height exactly")

    def eigenvalues(self, A) -> np.ndarray:
        """Eigenvalues of ``A`` on its invariant subspace ``ker L`` (all but the k
        structural zeros).

        Parameters
        ----------
        A : array_like, shape (n, n)
            The system matrix the modes were found for (or one with the same
            structure, e.g. the same plant under another feedback).
        """
        A = np.asarray(A, dtype=float)
        if not self:
            return np.linalg.eigvals(A) if A.size else np.zeros(A.shape[:-1], dtype=complex)
        P = self.basis
        return np.linalg.eigvals(P @ A @ np.swapaxes(P, -1, -2))

    def projector(self) -> np.ndarray:
        """``T = P Π`` (shape (n - k, n)): the coordinates ``z = T x`` that the warp does
        not move, with ``x = Pᵀ z + V (L x)``."""
        n = self.basis.shape[-1]
        if not self:
            return self.basis.copy()
        Pi = np.eye(n) - self.right @ self.left
        return self.basis @ Pi

    def reduce(self, A, B, C=None):
        """The system on ``z = P Π x``: ``(P A Pᵀ, P Π B, C Pᵀ)``.

        Exact: ``z' = P A Pᵀ z + P Π B u`` for every input, and ``y = C Pᵀ z + C V (L
        x) + D u``, the last term being the outputs' static response to the road's warp
        height.  For inputs that do not move the warp (forces; a road with no warp),
        ``P Π B = P B``.

        Parameters
        ----------
        A : array_like, shape (n, n)
        B : array_like, shape (n, m)
        C : array_like, shape (p, n), optional

        Returns
        -------
        tuple
            ``(A_r, B_r)`` or ``(A_r, B_r, C_r)``.
        """
        A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
        P = self.basis
        Pt = np.swapaxes(P, -1, -2)
        out = (P @ A @ Pt, self.projector() @ B)
        if C is not None:
            out = out + (np.asarray(C, dtype=float) @ Pt,)
        return out


def minimal_without_warp(system):
    """``system`` without its structural integrators, where the transfer allows.

    When no input drives the warp (``L B = 0``: forces, identical tracks) the state
    stays in ``ker L`` and ``(P A Pᵀ, P B, C Pᵀ, D)`` has the same transfer function;
    when no output sees it (``C V = 0``: accelerations, velocities) the decoupled
    coordinates ``z = P Π x`` give ``(P A Pᵀ, P Π B, C Pᵀ, D)``.  Either way the
    result has the system's transfer function exactly and no pole at s = 0 from the
    warp.

    Parameters
    ----------
    system : control.StateSpace
        A named system (plant, closed loop or a subsystem of one).

    Returns
    -------
    control.StateSpace or None
        ``system`` itself when it has no structural integrator; ``None`` when an input
        drives the warp and an output sees it (a true pole at s = 0 of the transfer:
        e.g. from one wheel's road velocity to a corner's travel).
    """
    import control

    sm = silent_modes(system)
    if not sm:
        return system
    A, B, C, D = (np.asarray(x, dtype=float) for x in (system.A, system.B, system.C, system.D))
    P = sm.basis
    size_b = max(1.0, float(np.abs(B).max())) if B.size else 1.0
    size_c = max(1.0, float(np.abs(C).max())) if C.size else 1.0
    size_v = max(1.0, float(np.abs(sm.right).max()))
    if not B.size or np.abs(sm.left @ B).max() <= 1e-9 * size_b:
        Br = P @ B
    elif not C.size or np.abs(C @ sm.right).max() <= 1e-9 * size_c * size_v:
        Br = sm.projector() @ B
    else:
        return None
    return control.ss(P @ A @ P.T, Br, C @ P.T, D, inputs=list(system.input_labels),
                      outputs=list(system.output_labels), name=system.name)


def _none(lead: tuple, n: int) -> SilentModes:
    eye = np.broadcast_to(np.eye(n), lead + (n, n)).copy()
    return SilentModes(np.zeros(lead + (0, n)), np.zeros(lead + (n, 0)), eye, ())


def silent_modes(system, states=None) -> SilentModes:
    """The structural integrators of ``system`` (road-warp modes of velocity-form cars).

    Parameters
    ----------
    system : control.StateSpace, PlantBatch or array_like
        A system with named states (``state_labels`` or ``states``), or its ``A``
        matrix (shape (n, n), or (N, n, n) for a batch of identical structure) when
        ``states`` is given.  Its states may include, besides one or more velocity-form
        cars (recognised by their state names, with any prefix such as ``full_car_``
        inside a closed loop), controller, estimator, delay or road-filter states.
    states : sequence of str, optional
        State names, when ``system`` is a bare matrix.

    Returns
    -------
    SilentModes
        With ``count == 0`` when the system has none; batched arrays for a batch.

    Notes
    -----
    For each group of car states (one name prefix) with ``n_e`` deflection states and
    ``n_v`` velocity states, ``k = n_e - n_v`` (the count is structural).  ``ℓ`` spans
    the left null space of the deflection rows' velocity block (the geometry ``D``); a
    group whose deflection rows depend on deflections is not a velocity-form car and
    is skipped.  Where states outside the car (a road filter, a Padé delay upstream)
    feed it, ``ℓ`` is completed on them so that ``L A = 0`` for the whole system; a
    completion that does not exist means the group's redundancy is not a mode of this
    system, and it is skipped.
    """
    if states is None:
        labels = getattr(system, "state_labels", None)
        if labels is None:
            labels = getattr(system, "states", None)
        A = np.asarray(system.A, dtype=float)
    else:
        labels, A = states, np.asarray(system, dtype=float)
    lead, n = A.shape[:-2], (A.shape[-1] if A.ndim >= 2 else 0)
    if labels is None or n == 0:
        return _none(lead, n)
    labels = list(labels)
    groups: dict[str, dict[str, list[int]]] = {}
    for k, s in enumerate(labels):
        hit = _split(s)
        if hit is None:
            continue
        prefix, name = hit
        kind = "e" if name in _ELEMENTS else "v"
        groups.setdefault(prefix, {"e": [], "v": []})[kind].append(k)
    scale = max(1.0, float(np.abs(A).max()))
    rows, prefixes = [], []
    for prefix, g in groups.items():
        ie, iv = g["e"], g["v"]
        k = len(ie) - len(iv)
        if k <= 0 or not iv:
            continue
        if np.abs(A[..., ie, :][..., ie]).max(initial=0.0) > 0.0:
            continue  # deflections driven by deflections: not a velocity-form car
        U = np.linalg.svd(A[..., ie, :][..., iv], full_matrices=True)[0]
        L = np.zeros(lead + (k, n))
        L[..., ie] = np.swapaxes(U[..., :, len(iv):], -1, -2)  # left null space of D
        resid = L @ A
        size = np.abs(resid).max(initial=0.0)
        if size > 1e-12 * scale:
            # complete on states outside the car (upstream road filters / delays)
            group = set(ie) | set(iv)
            S = [j for j in range(n) if j not in group]
            if not S:
                continue
            L[..., S] = -resid @ np.linalg.pinv(A[..., S, :])
            if np.abs(L @ A).max() > 1e-9 * scale * max(1.0, float(np.abs(L).max())):
                continue
        rows.append(L)
        prefixes += [prefix] * k
    if not rows:
        return _none(lead, n)
    L = np.concatenate(rows, axis=-2)
    m = L.shape[-2]
    # V: A V = 0 with L V = I (the stacked system has full column rank)
    stacked = np.concatenate([A, L], axis=-2)
    rhs = np.concatenate([np.zeros((n, m)), np.eye(m)], axis=-2)
    V = np.linalg.pinv(stacked) @ rhs
    P = np.linalg.svd(L, full_matrices=True)[2][..., m:, :]  # orthonormal rows of ker L
    return SilentModes(L, V, P, tuple(prefixes))


def structural_eigenvalues(system) -> np.ndarray:
    """Eigenvalues of ``system.A`` without its structural integrators.

    Parameters
    ----------
    system : control.StateSpace or object with ``A`` (and state names)
        The system.

    Returns
    -------
    ndarray
        All eigenvalues when the system has no structural integrator; otherwise those
        of ``A`` on ``ker L`` (see :func:`silent_modes`).
    """
    return silent_modes(system).eigenvalues(system.A)
