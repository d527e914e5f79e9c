"""Every figure a study publishes, and the second route that re-derives it.

``ROUTES`` is the table: each :class:`Route` names the figure ids it covers (shell
patterns on ``"<study>:<figure id>"``), says in one sentence how the figure is
obtained a second way, and recomputes it.  ``tests/test_figures_prove_themselves.py``
fails when a published id matches no route, and when a figure and its second route
disagree beyond the route's tolerance.

The second routes are deliberately *other code*: closed-form physics typed here,
``control.forced_response`` at a 10x finer step instead of suspctl's exact batched
simulation, road inputs built here from the profile instead of through
``roads.road_inputs``, eigenvalues from ``control.damp`` instead of suspctl's modal
naming, a longer run instead of the window the study used.  A route recomputes from
what the study published (its parameters and other figures), never from the number
it checks.

Figures that are not physical quantities (run times, counts) have a consistency
route (finite, positive, within what the set-up allows) and say so.
"""

from __future__ import annotations

import fnmatch
import functools
from collections.abc import Callable
from dataclasses import dataclass

import control
import implementation_checks as _impl
import numpy as np
from robust_routes import BUMP_YIELD_ATOL, YIELD_ATOL
from statics_by_hand import tyre_loads_by_hand

from suspctl import presets, roads
from suspctl.model import car_model
from suspctl.params import QuarterCar
from suspctl.plants import plant

__all__ = ["Route", "ROUTES", "KINDS", "route_for", "Context"]


#: What a route is.  ``"independent"``: other code recomputes the figure;
#: ``"consequence"``: the figure is an argument (a tuned gain, an optimiser's
#: parameter) and the route rebuilds what follows from it -- the study's other
#: published figures -- which must agree; ``"count"`` and ``"timing"``: no second route
#: is possible (a number of evaluations, a run time): the route checks consistency only;
#: ``"consistency"``: a second route is possible but not written yet, the route checks
#: consistency only.  Figures of the last three
#: kinds are never called verified (``tests/test_routes_can_fail.py`` lists them); every
#: other route must object to a corrupted figure.
KINDS = ("independent", "consequence", "count", "timing", "consistency")


@dataclass(frozen=True)
class Route:
    """How one family of figures is derived a second way.

    Attributes
    ----------
    patterns : tuple of str
        Shell patterns on ``"<study>:<id>"``.
    how : str
        The second route, in one sentence.
    recompute : callable
        ``recompute(ctx, figure) -> float``: the figure by the second route (an
        AssertionError is an objection).
    rtol, atol : float
        Agreement required: ``|ours - second| <= atol + rtol * |second|``.
    kind : str
        One of :data:`KINDS`.
    catch : float or None
        The relative corruption [-] the route is promised to catch, up and down (None:
        ``3 (rtol + atol / |value|)``, what its tolerance must catch); consequence routes
        state it, since what they catch depends on the sensitivity of the figures that
        follow.
    """

    patterns: tuple
    how: str
    recompute: Callable
    rtol: float = 1e-2
    atol: float = 0.0
    kind: str = "independent"
    catch: float | None = None

    def __post_init__(self):
        assert self.kind in KINDS, self.kind

    @property
    def verifies(self) -> bool:
        """True when the route is a second route (not a count's or a timing's check)."""
        return self.kind in ("independent", "consequence")

    def covers(self, key: str) -> bool:
        return any(fnmatch.fnmatchcase(key, p) for p in self.patterns)

    def agrees(self, ours, second) -> bool:
        """``ours`` within the route's tolerance of ``second`` (None only with None)."""
        if ours is None or second is None:
            return ours is None and second is None
        ours, second = float(ours), float(second)
        return abs(ours - second) <= self.atol + self.rtol * abs(second)


class Context:
    """What a route may read: the study's published figures (by id), its design
    module (for its stated set-up: speeds, bounds, durations) and a cache.

    The cache remembers which published figures each entry read (through
    :meth:`value`) and rebuilds an entry when one of them has changed, so a corrupted
    figure (``tests/test_routes_can_fail.py``) reaches every computation that uses it
    and the others are reused."""

    def __init__(self, study: str, results: dict, module, fast: bool):
        self.study = study
        self.results = results
        self.figures = {f["id"]: f for f in results["figures"]}
        self.module = module
        self.fast = fast
        self.cache: dict = {}
        self._reading: list = []

    def value(self, figure_id: str) -> float:
        v = self.figures[figure_id]["ours"]
        for reads in self._reading:
            reads[figure_id] = v
        return v

    def cached(self, key, build):
        for out, reads in self.cache.get(key, ()):  # a version built from today's figures
            if all(self.figures[i]["ours"] == v for i, v in reads.items()):
                for outer in self._reading:
                    outer.update(reads)
                return out
        self._reading.append({})
        try:
            out = build()
        finally:
            reads = self._reading.pop()
        self.cache.setdefault(key, []).append((out, reads))
        for outer in self._reading:
            outer.update(reads)
        return out

    def corrupted(self, figure: dict, value):
        """A context manager: ``figure`` published as ``value`` while inside."""
        import contextlib

        @contextlib.contextmanager
        def swap():
            fid = figure["id"]
            original = self.figures[fid]
            self.figures[fid] = {**original, "ours": value}
            try:
                yield self.figures[fid]
            finally:
                self.figures[fid] = original
        return swap()


#: corner suffixes of signal names (typed here, not taken from suspctl.signals)
CORNERS = {"fl", "fr", "rl", "rr", "front", "rear", "left", "right"}


# --------------------------------------------------------------------------- helpers
def forced(system: control.StateSpace, t: np.ndarray, inputs: dict) -> dict:
    """``control.forced_response`` of ``system`` with named inputs (others zero);
    returns ``{output name: samples}`` and the sample times under ``"t"``."""
    u = np.zeros((system.ninputs, t.size))
    for name, samples in inputs.items():
        u[system.input_labels.index(name)] = samples
    out = control.forced_response(system, T=t, U=u).outputs
    out = np.atleast_2d(out)
    assert "t" not in system.output_labels
    return {**dict(zip(system.output_labels, out)), "t": t}


def half_sine(height: float, length: float, speed: float, t: np.ndarray) -> np.ndarray:
    """A half-sine bump of ``height`` [m] over ``length`` [m] met at t = 0, typed here
    from its definition ``h sin(pi s / L)`` for ``0 <= s <= L``."""
    s = speed * t
    return np.where((s >= 0) & (s <= length), height * np.sin(np.pi * s / length), 0.0)


def rms_trapz(t, y, t0=None, t1=None) -> float:
    t0 = t[0] if t0 is None else t0
    t1 = t[-1] if t1 is None else t1
    m = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    return float(np.sqrt(np.trapezoid(y[m] ** 2, t[m]) / (t[m][-1] - t[m][0])))


def first_local_peak(y: np.ndarray, threshold: float = 0.01) -> float:
    """|y| at its first local maximum above ``threshold`` x max |y| (a peak that the
    response turns back from), written independently of suspctl.analysis."""
    a = np.abs(y)
    top = a.max()
    for k in range(1, a.size - 1):
        if a[k] >= threshold * top and a[k] >= a[k - 1] and a[k] > a[k + 1]:
            return float(a[k])
    return float(top)


def two_mass_undamped_hz(m1, m2, k1, k2) -> tuple[float, float]:
    """Undamped natural frequencies [Hz] of the quarter car by hand:
    ``m1 m2 w^4 - (k1 m2 + (k1 + k2) m1) w^2 + k1 k2 = 0``."""
    a, b, c = m1 * m2, -(k1 * m2 + (k1 + k2) * m1), k1 * k2
    w2 = np.sort(np.roots([a, b, c]).real)
    return tuple(float(np.sqrt(w) / (2 * np.pi)) for w in w2)


def quarter_car_matrices(q: QuarterCar) -> np.ndarray:
    """The quarter car's state matrix typed from Newton's law, states
    (z_body, z_wheel, v_body, v_wheel)."""
    m1, m2, k1, c1, k2 = (q.sprung_mass, q.unsprung_mass, q.spring_stiffness, q.damping,
                          q.tyre_stiffness)
    c2 = q.tyre_damping
    return np.array([[0, 0, 1, 0], [0, 0, 0, 1],
                     [-k1 / m1, k1 / m1, -c1 / m1, c1 / m1],
                     [k1 / m2, -(k1 + k2) / m2, c1 / m2, -(c1 + c2) / m2]])


def zeta_of_mode_near(A: np.ndarray, f_hz: float) -> float:
    """Damping ratio of the eigenvalue pair of ``A`` whose natural frequency is
    nearest ``f_hz``."""
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    wn = np.abs(lam)
    k = int(np.argmin(np.abs(wn - 2 * np.pi * f_hz)))
    return float(-lam[k].real / wn[k])


def typed_modal_model(car) -> tuple:
    """``(names, M, C, K)`` of a full car or a pitch-plane half car, typed here from
    its parameters (not from suspctl's plant): rigid body (heave, pitch, roll) on a
    spring and damper per corner, each wheel on its tyre (spring and damper to the
    ground), seat and absorber masses on a spring and damper to their body point.
    Sign conventions do not enter the natural frequencies."""
    full = hasattr(car, "roll_inertia")
    body = ["heave", "pitch"] + (["roll"] if full else [])
    if full:
        a, b = car.front_distance, car.rear_distance
        yl, yr = car.left_distance, car.right_distance
        corners = {"fl": (a, yl), "fr": (a, -yr), "rl": (-b, yl), "rr": (-b, -yr)}
    else:
        corners = {"front": (car.front_distance, 0.0), "rear": (-car.rear_distance, 0.0)}
    names = body + [f"wheel_{c}" for c in corners]
    masses = [car.sprung_mass, car.pitch_inertia] + ([car.roll_inertia] if full else [])
    masses += [getattr(car, c).unsprung_mass for c in corners]
    extra = [(n, getattr(car, n, None)) for n in ("seat", "absorber")]
    extra = [(n, e) for n, e in extra if e is not None]
    names += [n for n, _ in extra]
    masses += [e.mass for _, e in extra]
    n = len(names)
    M, C, K = np.diag(masses), np.zeros((n, n)), np.zeros((n, n))

    def point(x, y):
        u = np.zeros(n)
        u[0], u[1] = 1.0, x
        if full:
            u[2] = y
        return u

    def element(u, k, c):
        nonlocal K, C
        K += k * np.outer(u, u)
        C += c * np.outer(u, u)

    for i, (cn, (x, y)) in enumerate(corners.items()):
        corner = getattr(car, cn)
        w = np.zeros(n)
        w[len(body) + i] = 1.0
        element(point(x, y) - w, corner.spring_stiffness, corner.damping)
        element(w, corner.tyre_stiffness, corner.tyre_damping)
    for j, (_, e) in enumerate(extra):
        m = np.zeros(n)
        m[len(body) + len(corners) + j] = 1.0
        element(point(e.x, e.y) - m, e.stiffness, e.damping)
    return names, M, C, K


def natural_frequency_of(car, dof: str) -> float:
    """Natural frequency [Hz] of the mode in which ``dof`` holds the largest share of
    the kinetic energy (``m_i |v_i|^2``), of all modes: from the model typed in
    :func:`typed_modal_model` (eigenvalues of its first-order form, ``|lambda| / 2 pi``),
    never from the figure it checks."""
    names, M, C, K = typed_modal_model(car)
    n = len(names)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    lam, vecs = np.linalg.eig(A)
    k = names.index(dof)
    best, share_best = None, -1.0
    for j in np.flatnonzero(lam.imag > 0):
        e = np.diag(M) * np.abs(vecs[:n, j]) ** 2
        share = e[k] / e.sum()
        if share > share_best:
            best, share_best = j, share
    assert best is not None, f"no oscillating mode in {dof}"
    return float(abs(lam[best]) / (2 * np.pi))


def profile_inputs(system, profile, t, *, speed=None, wheelbase=None, right="same",
                   delay=None) -> dict:
    """Road displacement of every ``road_<c>`` input, typed here: the profile at the
    wheel's own distance (front at ``speed t``, rear ``wheelbase`` behind), left and
    right tracks apart."""
    space = profile.domain == "space"
    if delay is None:
        delay = 0.0 if wheelbase is None else wheelbase / speed
    out = {}
    for name in system.input_labels:
        if not (name == "road" or name.startswith("road_")) or name.startswith("road_vel"):
            continue
        corner = name[len("road_"):]
        tt = t - (delay if corner in ("rl", "rr", "rear") else 0.0)
        track = profile
        if corner in ("fr", "rr", "right"):
            track = profile if right == "same" else right
        if track is None:
            out[name] = np.zeros_like(t)
            continue
        out[name] = np.asarray(track.height(speed * tt if space else tt), dtype=float)
    return out


def _follows(ctx, fig, ids) -> None:
    """Each figure of ``ids`` recomputed by its own route (from the published figures,
    ``fig`` among them as published) agrees with its published value."""
    for fid in ids:
        route = route_for(ctx.study, fid)
        second = route.recompute(ctx, ctx.figures[fid])
        assert route.agrees(ctx.value(fid), second), \
            (f"{fid}: from {fig['id']} = {fig['ours']!r} its route gives {second!r}, "
             f"published {ctx.value(fid)!r}")


# --------------------------------------------------------------------------- study 002
def _s002_bump(ctx: Context, params: QuarterCar, factor: int = 10,
               duration: float = 20.0) -> dict:
    """Bump run of a quarter car at 1/``factor`` of the study's step, by
    forced_response, over 4x the study's 5 s window by default (for the settling
    route)."""
    mod = ctx.module
    dt = (5e-4 if ctx.fast else 1e-4) / factor
    t = np.arange(0.0, duration + dt / 2, dt)
    r = half_sine(mod.HEIGHT, 1.0, mod.SPEED, t)
    return forced(plant(params), t, {"road": r})


def _s002_case(ctx, name):
    return ctx.cached(("bump", name), lambda: _s002_bump(ctx, presets.get(name).params))


def _bump_value(metric: str):
    def f(ctx, fig):
        case = fig["id"].split(".")[0]
        name = {"bump": "study002", "case1": "study002_case1",
                "case3": "study002_case3"}[case]
        r = _s002_case(ctx, name)
        t = r["t"]
        five = t <= 5.0 + 1e-12
        acc = r["heave_acc"][five]
        if metric == "first_peak_heave_acc":
            return first_local_peak(acc)
        if metric == "peak_heave_acc":
            return float(np.abs(acc).max())
        if metric == "rms_heave_acc":
            return rms_trapz(t[five], acc, 0.0, 2.0)
        if metric == "rms_heave_acc_5s":
            return rms_trapz(t[five], acc)
        if metric == "peak_travel":
            return float(np.abs(r["travel"][five]).max())
        if metric == "peak_heave_vel":
            return float(r["heave_vel"][five].max())
        if metric == "peak_heave":
            return float(r["heave"][five].max())
        if metric == "peak_wheel_acc":
            return float(np.abs(r["wheel_acc"][five]).max())
        if metric == "peak_wheel":
            return float(r["wheel"][five].max())
        if metric == "settling_heave_acc_s":
            # over a 20 s run (4x the window): the last time |acc| > 0.01 m/s^2
            outside = np.flatnonzero(np.abs(r["heave_acc"]) > 0.01)
            assert outside[-1] < t.size - 1, "not settled even in 20 s"
            return float(t[outside[-1] + 1])
        raise KeyError(metric)
    return f


def _s002_modal(ctx, fig):
    q = presets.get("study002").params
    f_body, f_wheel = two_mass_undamped_hz(q.sprung_mass, q.unsprung_mass,
                                           q.spring_stiffness, q.tyre_stiffness)
    key = fig["id"]
    if key == "modal.f_body_hz":
        return f_body
    if key == "modal.f_wheel_hz":
        return f_wheel
    A = quarter_car_matrices(q)
    return zeta_of_mode_near(A, f_body if key == "modal.zeta_body" else f_wheel)


def _s002_knee_car(ctx) -> QuarterCar:
    """The published knee design rebuilt with the thesis' ties (m1 = 10 m2,
    k2 = 12 k1)."""
    base = presets.get("study002").params
    m2 = ctx.value("ga.knee.unsprung_mass")
    k1 = ctx.value("ga.knee.spring_stiffness")
    c1 = ctx.value("ga.knee.damping")
    return QuarterCar(sprung_mass=10 * m2, unsprung_mass=m2, spring_stiffness=k1,
                      damping=c1, tyre_stiffness=12 * k1,
                      tyre_damping=base.tyre_damping)


def _s002_knee(ctx, fig):
    r = ctx.cached("knee", lambda: _s002_bump(ctx, _s002_knee_car(ctx), factor=10,
                                              duration=2.0))
    t = r["t"]
    if fig["id"] == "ga.knee.rms_heave_acc":
        return rms_trapz(t, r["heave_acc"], 0.0, 2.0)
    # the code's reading: body minus road = travel + tyre deflection
    return rms_trapz(t, r["travel"] + r["tyre_defl"], 0.0, 2.0)


def _s002_knee_param(ctx, fig):
    """A knee parameter lies inside the GA's bounds (and is flagged if on one)."""
    field = fig["id"].rsplit(".", 1)[1]
    lo, hi = ctx.module.VARIABLES[field]
    v = fig["ours"]
    assert lo - 1e-9 * abs(lo) <= v <= hi + 1e-9 * abs(hi), (v, lo, hi)
    on_bound = min(abs(v - lo) / abs(lo), abs(v - hi) / abs(hi)) <= 0.01
    assert on_bound == bool(fig.get("flags")), \
        f"{fig['id']} = {v}: on a bound of {lo}..{hi} is {on_bound}, flags {fig.get('flags')}"
    _follows(ctx, fig, ("ga.knee.rms_heave_acc", "ga.knee.rh"))
    return v


def _s002_ga_evaluations(ctx, fig):
    pop, gens = (30, 12) if ctx.fast else (100, 100)
    assert pop <= fig["ours"] <= pop * (gens + 1), fig["ours"]
    return fig["ours"]


def _s002_front_size(ctx, fig):
    pop = 30 if ctx.fast else 100
    assert 1 <= fig["ours"] <= pop
    return fig["ours"]


def _wall_time(ctx, fig):
    assert np.isfinite(fig["ours"]) and fig["ours"] > 0
    return fig["ours"]


# --------------------------------------------------------------------------- study 001
def _modal_of(preset: str, dof: str | None = None):
    """Second route of ``modal.f_<dof>_hz`` of a preset's car: control.damp's natural
    frequency of the mode that kinetic energy puts in ``dof`` (from the id unless given)."""
    def recompute(ctx, fig):
        car = presets.get(preset).params
        name = dof or fig["id"].split(".")[1][2:-3]  # modal.f_<dof>_hz
        return natural_frequency_of(car, name)
    return recompute


def _s001_run(ctx, name):
    def build():
        mod = ctx.module
        duration = 6.0 if ctx.fast else 10.0
        t = np.arange(0.0, duration + 5e-5, 1e-4)  # 10x finer than the study's 1 ms
        p = plant(presets.get("study001").params)
        return forced(p, t, profile_inputs(p, mod.INPUTS[name], t, delay=0.0))
    return ctx.cached(("run", name), build)


def _s001_peak(ctx, fig):
    name, metric = fig["id"].split(".")
    r = _s001_run(ctx, name)
    signal = metric[len("peak_"):].replace("_deg", "")
    value = float(np.abs(r[signal]).max())
    return np.degrees(value) if metric.endswith("_deg") else value


# --------------------------------------------------------------------------- study 000
def _s000_absorber_param(ctx, fig):
    lo, hi = ctx.module.BOUNDS[fig["id"]]
    v = fig["ours"]
    assert lo * (1 - 1e-9) <= v <= hi * (1 + 1e-9), (v, lo, hi)
    on_bound = min(abs(v - lo) / lo, abs(v - hi) / hi) <= 0.01
    assert on_bound == bool(fig.get("flags")), \
        f"{fig['id']} = {v}: on a bound of {lo}..{hi} is {on_bound}, flags {fig.get('flags')}"
    _follows(ctx, fig, [i for i in ctx.figures
                        if i.startswith(("absorber.rms_", "absorber.peak_"))])
    return v


def _s000_run(ctx, which):
    """The 200 m run of the passive car or of the published GA absorber, by
    forced_response with road inputs built here (rear delayed by the wheelbase)."""
    def build():
        mod = ctx.module
        if which == "passive":
            car = presets.get("study000").params
        else:
            import dataclasses
            template = presets.get("study000_absorber").params
            ab = dataclasses.replace(template.absorber, mass=ctx.value("absorber.mass"),
                                     stiffness=ctx.value("absorber.stiffness"),
                                     damping=ctx.value("absorber.damping"))
            car = dataclasses.replace(template, absorber=ab)
        duration = mod.LENGTH / mod.SPEED
        t = np.arange(0.0, duration + 5e-4, 1e-3)
        left = roads.ISO8608(mod.ROAD_CLASS, seed=mod.SEED, fade_in=5.0)
        right = roads.ISO8608(mod.ROAD_CLASS, seed=mod.SEED + 1, fade_in=5.0)
        p = plant(car)
        return forced(p, t, profile_inputs(p, left, t, speed=mod.SPEED,
                                           wheelbase=car.wheelbase, right=right))
    return ctx.cached(("run", which), build)


def _s000_metric(ctx, fig):
    which, metric = fig["id"].split(".")
    r = _s000_run(ctx, which)
    if metric == "peak_roll_deg":
        return float(np.degrees(np.abs(r["roll"]).max()))
    kind, signal = metric.split("_", 1)
    if kind == "rms":
        return rms_trapz(r["t"], r[signal])
    return float(np.abs(r[signal]).max())


# --------------------------------------------------------------------------- study 003
def _s003_loop(ctx, name, test):
    from suspctl.design import GAINS_003, sas_design

    car = presets.get("study003").params
    p = plant(car)
    if name == "passive":
        return p
    return sas_design(car_model(car), GAINS_003[test][name[len("sas_"):]], name[len("sas_"):]).closed_loop


def _s003_run(ctx, name, test, duration=None, dt=1e-4):
    """forced_response of the loop on the test's road at 1/10 of the study's 1 ms,
    front and rear inputs typed here (the rear a wheelbase later)."""
    def build():
        car = presets.get("study003").params
        _, profile, kmh = ctx.module.TESTS[test]
        speed = kmh / 3.6
        t_end = duration or (6.0 if ctx.fast else 10.0)
        t = np.arange(0.0, t_end + dt / 2, dt)
        loop = _s003_loop(ctx, name, test)
        out = forced(loop, t, profile_inputs(loop, profile, t, speed=speed,
                                             wheelbase=car.wheelbase))
        out["t_on"] = (profile.steady_start + car.wheelbase / speed
                       if test.startswith("sine") else 0.0)
        out["amplitude"], out["period"] = getattr(profile, "amplitude_m", None), \
            getattr(profile, "period", None)
        return out
    return ctx.cached(("run", name, test, duration, dt), build)


def _first_max(y):
    for k in range(1, y.size - 1):
        if y[k] >= y[k - 1] and y[k] > y[k + 1]:
            return float(y[k])
    return float(y.max())


def _s003_figure(ctx, fig):
    name, test, metric = fig["id"].split(".")
    if metric.startswith("steady_"):
        # a 60 s run (the heave mode's envelope decays as e^(-zeta w t), zeta ~ 0.075):
        # the amplitude over the last two periods
        r = _s003_run(ctx, name, test, duration=60.0, dt=1e-3)
        signal = "heave_acc" if "acc" in metric else "heave"
        tail = r["t"] >= r["t"][-1] - 2 * r["period"]
        y = r[signal][tail]
        return float(0.5 * (y.max() - y.min()))
    r = _s003_run(ctx, name, test)
    on = r["t"] >= r["t_on"] - 1e-12
    if metric.endswith("heave_acc"):
        return first_local_peak(r["heave_acc"][on])
    return _first_max(r["heave"][on])


def _s003_closest_reading(ctx, fig):
    """The study's scan of literal readings of the sine test done again here: the six
    road shapes, Hz or rad/s, rear delayed / in phase / flat, first peak or maximum,
    each run by forced_response at 0.5 ms (the study: its own simulator at 1 ms), the
    worst relative error over the four passive numbers of its closest reading [%]."""
    def build():
        paper = ctx.module.PAPER
        car = presets.get("study003").params
        p = plant(car)
        dt = 5e-4
        t = np.arange(0.0, (6.0 if ctx.fast else 10.0) + dt / 2, dt)
        a = 0.05
        shapes = [lambda s, w: a * np.sin(w * s), lambda s, w: a * np.cos(w * s),
                  lambda s, w: a * (1 - np.cos(w * s)),
                  lambda s, w: 0.5 * a * (1 - np.cos(w * s)),
                  lambda s, w: a + a * np.sin(w * s),
                  lambda s, w: a * np.sin(w * s) * np.where(s < 2 * np.pi / w,
                                                            0.5 * (1 - np.cos(w * s / 2)), 1.0)]
        target = [*paper["sine40"]["passive"], *paper["sine100"]["passive"]]
        best = np.inf
        for w in (2 * np.pi, 1.0):
            for shape in shapes:
                def road(s, shape=shape, w=w):
                    return np.where(s >= 0, shape(np.maximum(s, 0.0), w), 0.0)
                for rear in ("delayed", "in phase", "flat"):
                    runs = []
                    for kmh in (40.0, 100.0):
                        d = car.wheelbase / (kmh / 3.6)
                        rr = {"delayed": road(t - d), "in phase": road(t), "flat": 0 * t}[rear]
                        runs.append(forced(p, t, {"road_front": road(t), "road_rear": rr}))
                    for acc_first in (True, False):
                        for disp_first in (True, False):
                            vals = []
                            for r in runs:
                                acc = (first_local_peak(r["heave_acc"]) if acc_first
                                       else float(np.abs(r["heave_acc"]).max()))
                                disp = _first_max(r["heave"]) if disp_first \
                                    else float(r["heave"].max())
                                vals += [acc, disp]
                            best = min(best, max(abs(v - q) / q for v, q in zip(vals, target)))
        return 100.0 * best
    return ctx.cached("readings", build)


def _s003_readings(ctx, fig):
    """The number of readings scanned: a count (6 shapes x 2 units x 3 rear inputs x
    2 x 2 peak rules), no second route."""
    assert fig["ours"] == 6 * 2 * 3 * 2 * 2, fig["ours"]
    return fig["ours"]


# --------------------------------------------------------------------------- comparison
_FAMILY = {"passive": "passive", "skyhook": "skyhook", "pd": "PD", "sas": "SAS",
           "lqr": "LQR", "hinf": "H∞"}
_CARS = {"quarter": "study002", "full": "study000"}
#: the comparison's sampled rows (suspctl.report.preview_rows): preview LQR and MPC
_SAMPLED = ("preview", "mpc")
#: the H-infinity performance channel of each car in designs/comparison.py (stated
#: there; typed again here on purpose so that a change of it is noticed): from the road
#: velocity under each wheel to [sqrt(rho) body accelerations; travel / stroke; tyre
#: deflection / static deflection; force / F_max], rho the tuned scale
_HINF_DISTURBANCES = {"quarter": ["road_vel"], "full": ["road_fl", "road_fr", "road_rl",
                                                        "road_rr"]}


def _hinf_channel(ctx, car, scale, loads):
    mod = ctx.module
    params = presets.get(_CARS[car]).params
    corners = {"": params} if car == "quarter" else params.corners
    w = {}
    for c, corner in corners.items():
        tail = f"_{c}" if c else ""
        w[f"travel{tail}"] = 1.0 / mod.STROKE
        w[f"tyre_defl{tail}"] = corner.tyre_stiffness / loads[c]
    for acc in ("heave_acc", "pitch_acc", "roll_acc"):
        w[acc] = float(np.sqrt(scale))
    w["force"] = 1.0 / mod.FORCE
    return _HINF_DISTURBANCES[car], w


def _cmp_design(ctx, fid, car):
    """The family's design rebuilt at its published tuned scale (1 where none)."""
    def build():
        params = presets.get(_CARS[car]).params
        fams, loads = ctx.cached(("families", car),
                                 lambda: ctx.module.families_for(params, car, ctx.fast))
        make = fams[_FAMILY[fid]][0]
        scale_id = f"{fid}.{car}.limit_scale"
        scale = ctx.value(scale_id) if scale_id in ctx.figures else 1.0
        return make(scale), loads
    return ctx.cached(("design", fid, car), build)


def _cmp_run(ctx, fid, car, stress=False):
    """forced_response of the rebuilt loop on the comparison road (``stress``: the
    full car's harsh road), the four tracks (full car: left/right independent, rear
    delayed) built here."""
    def build():
        mod = ctx.module
        design, loads = _cmp_design(ctx, fid, car)
        loop = getattr(design, "closed_loop", design)
        params = presets.get(_CARS[car]).params
        duration = 8.0 if ctx.fast else 20.0
        t = np.arange(0.0, duration + 5e-4, 1e-3)
        cls = (mod.STRESS_CLASS if stress else mod.ROAD_CLASS)[car]
        left = roads.ISO8608(cls, seed=mod.SEED, fade_in=5.0)
        right = roads.ISO8608(cls, seed=mod.SEED + 1, fade_in=5.0)
        kw = dict(speed=mod.SPEED)
        if car == "full":
            kw.update(wheelbase=params.wheelbase, right=right)
        inputs = profile_inputs(loop, left, t, **kw)
        for name in loop.input_labels:  # velocity-form loops: the road's velocity
            if name.startswith("road_vel"):
                corner = name[len("road_vel"):].lstrip("_")
                track = left if corner in ("", "fl", "rl", "front", "rear", "left") else right
                tt = t - (params.wheelbase / mod.SPEED if corner in ("rl", "rr") else 0.0)
                inputs[name] = mod.SPEED * np.asarray(track.slope(mod.SPEED * tt))
        out = forced(loop, t, inputs)
        out["loads"] = loads
        return out
    return ctx.cached(("run", fid, car, stress), build)


def _cmp_sampled_design(ctx, fid, car):
    """A sampled family's member rebuilt at its published comfort scale."""
    from suspctl.report.preview_rows import preview_families

    scale = ctx.value(f"{fid}.{car}.limit_scale")
    params = presets.get(_CARS[car]).params
    return ctx.cached(("sampled_design", fid, car, scale),
                      lambda: preview_families(params, car, ctx.module.LIMITS)[fid](scale))


def _cmp_sampled_run(ctx, fid, car):
    """The comparison road typed here at 1 ms (tracks, rear delay); the preview LQR by
    hand (augmented-state feedback on a plant discretised here), the MPC on the
    nonlinear car's matrices with every limit off."""
    from suspctl.nonlinear import Limits

    def build():
        mod = ctx.module
        d = _cmp_sampled_design(ctx, fid, car)
        params = presets.get(_CARS[car]).params
        duration = 8.0 if ctx.fast else 20.0
        dt = d.dt
        sub = round(dt / 1e-3)
        T = round(duration / dt) + 1
        nf = (T - 1) * sub + 1
        cls = mod.ROAD_CLASS[car]
        left = roads.ISO8608(cls, seed=mod.SEED, fade_in=5.0)
        right = roads.ISO8608(cls, seed=mod.SEED + 1, fade_in=5.0)
        kw = dict(speed=mod.SPEED)
        if car == "full":
            kw.update(wheelbase=params.wheelbase, right=right)
        p = car_model(params).plant
        names = [n for n in p.input_labels if n.startswith("road")]
        extra = round(0.3 / dt) + 2  # the look-ahead typed here: 0.3 s
        te = 1e-3 * np.arange((T + extra) * sub)
        ins = profile_inputs(p, left, te, **kw)
        Rf = np.array([ins[n] for n in names])
        if fid == "preview":
            out = _preview_by_hand(p, d, names, Rf, sub, T)
        else:
            res = d.simulate_nonlinear(params, left, dt * np.arange(T), Limits(), substeps=sub,
                                       fine=True, **kw)
            out = {n: res[n] for n in res.output_names}
        out = {k: np.asarray(v)[:nf] for k, v in out.items()}
        out["t"] = 1e-3 * np.arange(nf)
        out["loads"] = tyre_loads_by_hand(params)  # the equilibrium, typed in the tests
        return out
    return ctx.cached(("sampled_run", fid, car), build)


def _cmp_figure(ctx, fig):
    fid, car, metric = fig["id"].split(".")
    stress = metric.startswith("stress_")
    metric = metric[len("stress_"):] if stress else metric
    r = _cmp_sampled_run(ctx, fid, car) if fid in _SAMPLED else _cmp_run(ctx, fid, car, stress)
    t, loads = r["t"], r["loads"]

    def signals(base):
        return {k: v for k, v in r.items()
                if k == base or (k.startswith(base + "_") and k[len(base) + 1:] in CORNERS)}

    travel, tyre, force = signals("travel"), signals("tyre_force"), signals("force")
    ratio = {k: v / loads[k[len("tyre_force"):].lstrip("_")] for k, v in tyre.items()}
    peak_travel = max(np.abs(v).max() for v in travel.values())
    peak_ratio = max(np.abs(v).max() for v in ratio.values())
    peak_force = max((np.abs(v).max() for v in force.values()), default=0.0)
    if metric == "rms_heave_acc":
        return rms_trapz(t, r["heave_acc"])
    if metric == "rms_travel":
        return max(rms_trapz(t, v) for v in travel.values())
    if metric == "rms_tyre_load_ratio":
        return max(rms_trapz(t, v) for v in ratio.values())
    if metric == "peak_force":
        return float(peak_force)
    if metric == "peak_tyre_load_ratio":
        return float(peak_ratio)
    if metric == "peak_travel":
        return float(peak_travel)
    if metric == "within_limits":
        mod = ctx.module
        return float(peak_travel <= mod.STROKE and peak_ratio < 1.0
                     and peak_force <= mod.FORCE * (1 + 1e-9))
    raise KeyError(metric)


def _cmp_scale(ctx, fig):
    fid, car, _ = fig["id"].split(".")
    params = presets.get(_CARS[car]).params
    if fid in _SAMPLED:
        from suspctl.report.preview_rows import BOUNDS

        lo, hi = BOUNDS
    else:
        fams, _ = ctx.cached(("families", car),
                             lambda: ctx.module.families_for(params, car, ctx.fast))
        lo, hi = fams[_FAMILY[fid]][1]
    v = fig["ours"]
    assert lo * (1 - 1e-9) <= v <= hi * (1 + 1e-9), (v, lo, hi)
    on_bound = min(abs(v - lo) / lo, abs(v - hi) / hi) <= 0.01
    assert on_bound == ("bound" in fig["note"]), \
        f"{fig['id']} = {v} in {lo}..{hi}: on a bound is {on_bound}, note {fig['note']!r}"
    _follows(ctx, fig, [i for i in ctx.figures if i.startswith(f"{fid}.{car}.")
                        and i.split(".")[-1].startswith(("rms_", "peak_"))])
    return v


def _cmp_gamma(ctx, fig):
    _, car, which = fig["id"].split(".")
    design, loads = _cmp_design(ctx, "hinf", car)
    disturbances, weights = _hinf_channel(ctx, car, ctx.value(f"hinf.{car}.limit_scale"),
                                          loads)
    loop = design.closed_loop
    rows = []
    for name, w in weights.items():
        names = [o for o in loop.output_labels
                 if o == name or (o.startswith(name + "_") and o[len(name) + 1:] in CORNERS)]
        rows += [(o, w) for o in names]
    sub = loop[[loop.output_labels.index(o) for o, _ in rows],
               [loop.input_labels.index(d) for d in disturbances]]
    W = np.diag([w for _, w in rows])
    weighted = control.ss(sub.A, sub.B, W @ sub.C, W @ sub.D)
    if not disturbances[0].startswith("road_vel"):
        # displacement-input car designed on deflection coordinates: its gamma is the norm
        # from the road *velocity* to the outputs measured from their static value on the
        # road, (G(s) - G(0))/s = C (sI - A)^-1 A^-1 B (a one-wheel step warps the car, so
        # travel and tyre deflection keep a static part; accelerations and forces do not:
        # no static force)
        A, B, C, D = (np.asarray(x, dtype=float) for x in (weighted.A, weighted.B,
                                                             weighted.C, weighted.D))
        AiB = np.linalg.solve(A, B)
        dyn = [k for k, (o, _) in enumerate(rows) if not o.startswith(("travel", "tyre_defl"))]
        static = (D - C @ AiB)[dyn]
        assert np.abs(static).max() < 1e-9 * max(1.0, np.abs(D).max()), \
            "the loop holds a static force or acceleration after a road step"
        weighted = control.ss(A, AiB, C, np.zeros_like(D))  # = (G(s) - G(0)) / s
    achieved = float(control.norm(weighted, p="inf"))  # SLICOT ab13dd, not suspctl's
    if which == "gamma_achieved":
        return achieved
    # the certificate, (1 + margin) x the optimum: never below what is achieved, and at
    # most the margin above it (the optimum is not above the achieved norm)
    assert fig["ours"] >= achieved * (1 - 1e-6), (fig["ours"], achieved)
    return achieved


def _cmp_gamma_floor(ctx, fig):
    """The invariant point by hand: at w_t = sqrt(kt/mu) the wheel's inertia cancels
    its tyre spring, so heave_acc/road_vel = kt/(ms w_t) = sqrt(kt mu)/ms, times the
    channel's weight sqrt(rho) on the acceleration."""
    car = presets.get(_CARS["quarter"]).params
    rho = ctx.value("hinf.quarter.limit_scale")
    return float(np.sqrt(rho) * np.sqrt(car.tyre_stiffness * car.unsprung_mass)
                 / car.sprung_mass)


# --------------------------------------------------------------------------- study 004
def _pd_roll_loop(kp, kd, tau):
    """004's roll PD closed by hand: torque = -(kp + kd s/(tau s + 1)) roll, the forces
    the IDT's roll column times the torque; returns (A, B_road_left, {output: C row},
    {force: C row}) of the closed loop (plant D from forces to roll is zero)."""
    from suspctl.design import idt_for

    car = presets.get("study004").params
    p = plant(car)
    idt = idt_for(car_model(car))
    m = idt.T[:, idt.modes.index("roll")]
    A, B, C, D = (np.asarray(x) for x in (p.A, p.B, p.C, p.D))
    iu = [p.input_labels.index(a) for a in idt.actuators]
    iw = p.input_labels.index("road_left")
    r = p.output_labels.index("roll")
    assert np.allclose(D[r, iu], 0.0)
    Bu = B[:, iu] @ m[:, None]                      # torque -> states
    c, dw = C[r], D[r, iw]
    # filter state xf' = (roll - xf)/tau ; derivative estimate (roll - xf)/tau
    n = A.shape[0]
    k_roll = -(kp + kd / tau)                        # torque per unit roll
    k_f = kd / tau                                   # torque per unit filter state
    Acl = np.zeros((n + 1, n + 1))
    Acl[:n, :n] = A + Bu @ (k_roll * c)[None, :]
    Acl[:n, n] = Bu[:, 0] * k_f
    Acl[n, :n] = c / tau
    Acl[n, n] = -1.0 / tau
    Bcl = np.concatenate([B[:, iw] + Bu[:, 0] * k_roll * dw, [dw / tau]])
    Ccl = {name: np.concatenate([C[j] + D[j, iu] @ m * k_roll * c, [D[j, iu] @ m * k_f]])
           for j, name in enumerate(p.output_labels)}
    torque = np.concatenate([k_roll * c, [k_f]])
    forces = {a: mi * torque for a, mi in zip(idt.actuators, m)}
    return Acl, Bcl, Ccl, forces, dw * k_roll


def _s004_step(ctx, kp, kd, duration=12.0, dt=1e-4):
    """0.1 m step under the left wheel of the PD loop: exact zero-order-hold
    discretisation of the hand-built loop (a step is constant after t = 0)."""
    import scipy.linalg

    def build():
        tau = ctx.module.TAU
        A, B, Cs, F, dforce = _pd_roll_loop(kp, kd, tau)
        n = A.shape[0]
        M = scipy.linalg.expm(np.block([[A, B[:, None]], [np.zeros((1, n + 1))]]) * dt)
        Ad, Bd = M[:n, :n], M[:n, n]
        t = np.arange(0.0, duration + dt / 2, dt)
        x = np.zeros((t.size, n))
        for k in range(1, t.size):
            x[k] = Ad @ x[k - 1] + Bd * 0.1
        roll = x @ Cs["roll"] + 0.0
        force = max(np.abs(x @ f + dforce * 0.1).max() for f in F.values())
        final = float(-Cs["roll"] @ np.linalg.solve(A, B) * 0.1)
        return {"t": t, "roll": roll, "final": final, "peak_force": float(force),
                "x": x, "F": F, "dforce": dforce}
    return ctx.cached(("step", kp, kd, duration, dt), build)


def _settling_by_hand(t, y, final, band=0.02):
    outside = np.flatnonzero(np.abs(y - final) > band * abs(final))
    assert outside.size and outside[-1] < t.size - 1, "not settled in the run"
    k = outside[-1]
    # crossing into the band between samples k and k+1, linearly
    e0, e1 = abs(y[k] - final) - band * abs(final), abs(y[k + 1] - final) - band * abs(final)
    return float(t[k] + (t[k + 1] - t[k]) * e0 / (e0 - e1))


def _s004_step_metrics(ctx, kp, kd) -> dict:
    """Settling, overshoot and peak force of the hand-built PD loop's 0.1 m step."""
    r = _s004_step(ctx, kp, kd)
    w = r["t"] <= ctx.module.WINDOW[1] + 1e-12
    return {"pd.settling_s": _settling_by_hand(r["t"], r["roll"], r["final"]),
            "pd.overshoot_pct": float(max(0.0, 100 * (np.max(r["roll"] / r["final"]) - 1))),
            "pd.peak_force_n": max(float(np.abs(r["x"][w] @ f + r["dforce"] * 0.1).max())
                                   for f in r["F"].values())}


def _s004_gain(ctx, fig):
    """A published gain is an argument: the settling, overshoot and peak force its
    loop gives (built by hand from pd.kp and pd.kd) must be the published ones."""
    kp, kd = ctx.value("pd.kp"), ctx.value("pd.kd")
    assert fig["ours"] == (kp if fig["id"] == "pd.kp" else kd)
    got = _s004_step_metrics(ctx, kp, kd)
    for fid, v in got.items():
        route = route_for("004", fid)
        assert route.agrees(ctx.value(fid), v), \
            f"{fid}: the loop of Kp = {kp:.6g}, Kd = {kd:.6g} gives {v:.6g}, published " \
            f"{ctx.value(fid):.6g}"
    return fig["ours"]


def _s004_ideal_kp(ctx):
    """Minimum-RMS Kp with an ideal actuator, found here: the RMS of the roll step
    response over the window, each Kp at its own best Kd (bounded scalar search on
    log Kd), under the overshoot and settling limits; the minimiser over a log grid of
    Kp refined by a bounded scalar search."""
    from scipy.optimize import minimize_scalar

    def build():
        mod = ctx.module
        lo, hi = mod.GAIN_BOUNDS
        t_end = mod.WINDOW[1]

        def cost(kp, kd):
            r = _s004_step(ctx, kp, kd, duration=12.0, dt=1e-3)
            w = r["t"] <= t_end + 1e-12
            y = r["roll"][w]
            over = 100 * (np.max(y / r["final"]) - 1)
            try:
                settle = _settling_by_hand(r["t"], r["roll"], r["final"])
            except AssertionError:
                return np.inf
            if over > 5.0 or settle >= 2.0:
                return np.inf
            return rms_trapz(r["t"][w], y)

        def best_kd(kp):
            res = minimize_scalar(lambda q: cost(kp, 10.0 ** q),
                                  bounds=(np.log10(lo), np.log10(hi)), method="bounded",
                                  options={"xatol": 1e-3})
            return res.fun

        grid = np.geomspace(lo, hi, 13)[-4:]  # 1e4.5 ... 1e6: the RMS falls with Kp
        costs = [best_kd(k) for k in grid]
        return float(grid[int(np.argmin(costs))]), costs
    return ctx.cached("ideal_kp", build)


def _s004_pd(ctx, fig):
    key = fig["id"]
    lo, hi = ctx.module.GAIN_BOUNDS

    def on_bound(v):
        return min(abs(v - lo) / lo, abs(v - hi) / hi) <= 0.01
    if key == "pd.ideal.kp":
        return _s004_ideal_kp(ctx)[0]
    if key == "pd.on_bound":
        return float(any(on_bound(ctx.value(k)) for k in ("pd.kp", "pd.kd")))
    if key == "pd.ideal.on_bound":
        # Kd of the ideal tuning is not published: the flag is decided by Kp when the
        # route's own ideal Kp is on a bound
        kp = _s004_ideal_kp(ctx)[0]
        assert on_bound(kp), "the ideal tuning is interior: its flag needs Kd, not published"
        return 1.0
    if key == "pd.seed_settling_s":
        r = _s004_step(ctx, *ctx.module.SEED_GAINS)
        return _settling_by_hand(r["t"], r["roll"], r["final"])
    return _s004_step_metrics(ctx, ctx.value("pd.kp"), ctx.value("pd.kd"))[key]


def _s004_bump(ctx, key):
    def build():
        from suspctl.design import pd_cascade

        mod = ctx.module
        car = presets.get("study004").params
        p = plant(car)
        if key == "passive":
            loop = p
        else:
            g = (ctx.value("pd.kp"), ctx.value("pd.kd"))
            loop = pd_cascade(car_model(car), {"roll": g, "pitch": g}, tau=mod.TAU).closed_loop
        t = np.arange(0.0, mod.WINDOW[1] + 5e-5, 1e-4)
        bump = roads.CubicStepBump(0.05, 0.25, domain="time")
        return forced(loop, t, {"road_left": np.asarray(bump.height(t), dtype=float)})
    return ctx.cached(("bump", key), build)


def _s004_rms(ctx, fig):
    key, metric = fig["id"].split(".")
    r = _s004_bump(ctx, key)
    signal = {"rms_roll_deg": "roll", "rms_pitch_deg": "pitch",
              "rms_roll_rate_degs": "roll_rate"}[metric]
    return float(np.degrees(rms_trapz(r["t"], r[signal], *ctx.module.WINDOW)))


def _s004_bode(ctx, fig):
    """|G(j 2 pi f)| of the active loop's left road -> roll on a dense log grid typed
    here (C (jw - A)^-1 B + D), its interior maxima, and the DC gain -C A^-1 B + D."""
    def build():
        from suspctl.design import pd_cascade

        mod = ctx.module
        car = presets.get("study004").params
        g = (ctx.value("pd.kp"), ctx.value("pd.kd"))
        loop = pd_cascade(car_model(car), {"roll": g, "pitch": g}, tau=mod.TAU).closed_loop
        A = np.asarray(loop.A)
        b = np.asarray(loop.B)[:, loop.input_labels.index("road_left")]
        c = np.asarray(loop.C)[loop.output_labels.index("roll")]
        d = float(np.asarray(loop.D)[loop.output_labels.index("roll"),
                                     loop.input_labels.index("road_left")])
        f = np.geomspace(1e-3, 1e3, 60001)
        eye = np.eye(A.shape[0])
        mag = np.array([abs(c @ np.linalg.solve(2j * np.pi * fk * eye - A, b) + d) for fk in f])
        inner = np.flatnonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] > mag[2:])) + 1
        dc = abs(float(-c @ np.linalg.solve(A, b) + d))
        return {"f": f, "mag": mag, "peaks": inner, "dc": dc}
    b = ctx.cached("bode", build)
    key = fig["id"]
    if key == "bode.has_resonance":
        # a resonance stands 3 dB (half power) above the higher of its two cols: the
        # lowest point on each side before the curve rises above the peak (or ends)
        db = 20 * np.log10(b["mag"])

        def col(k, step):
            j, low = k, db[k]
            while 0 <= j + step < db.size and db[j + step] <= db[k]:
                j += step
                low = min(low, db[j])
            return low
        return float(any(db[k] - max(col(k, -1), col(k, 1)) >= 3.0 for k in b["peaks"]))
    if key == "bode.dc_gain_db":
        return 20 * np.log10(b["dc"])
    if key == "bode.max_db":
        return float(20 * np.log10(b["mag"].max()))
    k = b["peaks"][np.argmax(b["mag"][b["peaks"]])]
    if key == "bode.peak_db":
        return 20 * np.log10(b["mag"][k])
    return float(b["f"][k])


# ------------------------------------------------------------- beyond the linear model
def _nl_cases(ctx) -> dict:
    """``{D: (car, design entry, road, t, road keywords, headline)}`` of the study's
    "Beyond the linear model" section, rebuilt from presets and published figures."""
    import dataclasses

    from suspctl.design import GAINS_003, pd_cascade, sas_design

    mod, study = ctx.module, ctx.study
    if study == "000":
        car = presets.get("study000").params
        template = presets.get("study000_absorber").params
        ab = dataclasses.replace(template.absorber, mass=ctx.value("absorber.mass"),
                                 stiffness=ctx.value("absorber.stiffness"),
                                 damping=ctx.value("absorber.damping"))
        left = roads.ISO8608(mod.ROAD_CLASS, seed=mod.SEED, fade_in=5.0)
        right = roads.ISO8608(mod.ROAD_CLASS, seed=mod.SEED + 1, fade_in=5.0)
        t = np.arange(0.0, mod.LENGTH / mod.SPEED + 5e-4, 1e-3)
        kw = dict(speed=mod.SPEED, wheelbase=car.wheelbase, right=right)
        designs = {"passive": car, "ga_absorber": dataclasses.replace(template, absorber=ab),
                   "paper_absorber": template}
        return {d: (car, e, left, t, kw, "roll") for d, e in designs.items()}
    if study == "001":
        car = presets.get("study001").params
        t = np.arange(0.0, (6.0 if ctx.fast else 10.0) + 5e-4, 1e-3)
        return {"passive": (car, None, mod.INPUTS["step"], t, dict(delay=0.0), "seat_acc")}
    if study == "002":
        car = presets.get("study002").params
        t = np.arange(0.0, 5.0 + 1e-5, 5e-4 if ctx.fast else 1e-4)
        road = roads.HalfSineBump(mod.HEIGHT, 1.0)
        kw = dict(speed=mod.SPEED)
        return {"passive": (car, car, road, t, kw, "heave_acc"),
                "ga_knee": (car, _s002_knee_car(ctx), road, t, kw, "heave_acc")}
    if study == "003":
        car = presets.get("study003").params
        _, profile, kmh = mod.TESTS["step40"]
        t = np.arange(0.0, (6.0 if ctx.fast else 10.0) + 5e-4, 1e-3)
        kw = dict(speed=kmh / 3.6, wheelbase=car.wheelbase)
        out = {"passive": (car, None, profile, t, kw, "heave_acc")}
        for v in ("ride", "attitude", "both"):
            out[f"sas_{v}"] = (car, sas_design(car_model(car), GAINS_003["step40"][v], v), profile, t,
                               kw, "heave_acc")
        return out
    if study == "004":
        car = presets.get("study004").params
        g = (ctx.value("pd.kp"), ctx.value("pd.kd"))
        active = pd_cascade(car_model(car), {"roll": g, "pitch": g}, tau=mod.TAU)
        t = np.arange(0.0, mod.WINDOW[1] + 5e-4, 1e-3)
        road = roads.CubicStepBump(0.05, 0.25, domain="time")
        return {d: (car, e, road, t, dict(right=None), "roll")
                for d, e in (("passive", None), ("pd_cascade", active))}
    if study == "comparison":
        out = {}
        duration = 8.0 if ctx.fast else 20.0
        t = np.arange(0.0, duration + 1e-4, 2e-3 if ctx.fast else 1e-3)
        for car_label, preset in _CARS.items():
            # each car on its own ranking road (the full car's is class B)
            road_class = mod.ROAD_CLASS[car_label]
            left = roads.ISO8608(road_class, seed=mod.SEED, fade_in=5.0)
            right = roads.ISO8608(road_class, seed=mod.SEED + 1, fade_in=5.0)
            params = presets.get(preset).params
            found = {_FAMILY[f]: _cmp_design(ctx, f, car_label)[0]
                     for f in ("skyhook", "pd", "sas", "lqr", "hinf")}
            kw = dict(speed=mod.SPEED)
            if car_label == "full":
                kw.update(wheelbase=params.wheelbase, right=right)
            for d, e in mod.nonlinear_designs(params, found).items():
                out[d] = (params, e, left, t, kw, "heave_acc")
        return out
    if study == "robustness":
        from suspctl.robustness import Analysis

        out = {}
        t = np.arange(0.0, 4.0 + 1e-4, 2e-3 if ctx.fast else 1e-3)
        for car_label in _ROB_CARS:
            designs, _, _, params = _rob_designs(ctx, car_label)
            kw = dict(speed=mod.SPEED, wheelbase=getattr(params, "wheelbase", None))
            import dataclasses

            pv = plant(params, road="velocity")
            for fam, design in designs.items():
                if fam == "hinf_robust":  # made on the vertices: closed on the nominal car
                    design = dataclasses.replace(design, plant=pv, closed_loop=design.close(pv))
                elif fam == "hinf_scheduled":
                    design = design.close_at(pv, 1 / params.sprung_mass)
                out[f"{fam}.{car_label}"] = (params, None if fam == "passive" else design,
                                             Analysis().bump, t, kw, "heave_acc")
        return out
    raise KeyError(study)


def _nl_run(ctx, d, factor):
    """The nonlinear run of design ``d`` at 1/``factor`` of its time step (the road
    keeps its samples' definition: profiles are evaluated on the finer grid)."""
    from suspctl.nonlinear import Limits, simulate
    from suspctl.report.nonlinear_section import typical_limits

    def build():
        car, entry, road, t, kw, headline = ctx.cached("nl_cases", lambda: _nl_cases(ctx))[d]
        design, lim = entry if isinstance(entry, tuple) else (entry, typical_limits(car))
        own = car
        if design is not None and not hasattr(design, "controller"):
            own, design = design, None
        dt = (t[1] - t[0]) / factor
        tf = np.arange(0.0, t[-1] + dt / 2, dt)
        lin = simulate(own, road, tf, limits=Limits(), design=design, **kw)
        res = simulate(own, road, tf, limits=lim, design=design, **kw)
        return {"lin": lin, "res": res, "t": tf, "headline": headline, "lim": lim}
    return ctx.cached(("nl", d, factor), build)


def _nl_figure(ctx, fig):
    d, metric = fig["id"].rsplit(".nonlinear.", 1)
    factor = 2 if ctx.study in ("000", "comparison", "robustness") else 5
    r = _nl_run(ctx, d, factor)
    res, lin, t = r["res"], r["lin"], r["t"]
    dt = t[1] - t[0]
    names = list(res.output_names)
    totals = {k: res[k] for k in names if k.startswith("tyre_force_total")}
    airborne = max((float(np.sum(v <= 0.0) * dt) if r["lim"].lift_off else 0.0
                    for v in totals.values()), default=0.0)
    stops = {k: res[k] for k in names if k.startswith("stop_force")}
    contacts = sum(int(np.count_nonzero((v[1:] != 0) & (v[:-1] == 0)) + (v[0] != 0))
                   for v in stops.values())
    saturated = res.saturated_fraction()
    if metric == "airborne_s":
        return airborne
    if metric == "stop_contacts":
        return float(contacts)
    if metric == "saturated_fraction":
        return saturated
    if metric == "peak_heave_acc":
        return float(np.abs(res["heave_acc"]).max())
    if metric == "linear_holds":
        h = r["headline"]
        p_lin, p_nl = float(np.abs(lin[h]).max()), float(np.abs(res[h]).max())
        change = (p_nl - p_lin) / p_lin if p_lin > 0 else 0.0
        from suspctl.report.nonlinear_section import HOLD_TOLERANCE
        return float(airborne == 0 and contacts == 0 and saturated == 0
                     and abs(change) < HOLD_TOLERANCE)
    raise KeyError(metric)


# --------------------------------------------------------------------------- robustness
_ROB_CARS = {"quarter": "study002", "half": "study003"}


def _rob_designs(ctx, car_label):
    """The study's designs on the nominal car, its uncertain car and samples."""
    def build():
        mod = ctx.module
        params = presets.get(_ROB_CARS[car_label]).params
        designs, _ = mod.designs_for(params, car_label, ctx.fast)
        car = mod.uncertain_car(car_label, params)
        extra, scheduled, _ = mod.robust_hinf_designs(params, car)
        designs.update(extra)
        designs["hinf_scheduled"] = scheduled["scheduled"]
        return designs, scheduled["scheduled"], car, params
    return ctx.cached(("rob", car_label), build)


def _slicot_norm(design, plant_v) -> float:
    """SLICOT's H-infinity norm (control.norm) of the design's controller closed on
    ``plant_v`` (by its own close()), on the design's recorded channel."""
    loop = design.close(plant_v)
    dist = list(design.info["disturbances"])
    perf = dict(design.info["performance"])
    rows = []
    for name, w in perf.items():
        rows += [(o, w) for o in loop.output_labels
                 if o == name or (o.startswith(name + "_") and o[len(name) + 1:] in CORNERS)]
    sub = loop[[loop.output_labels.index(o) for o, _ in rows],
               [loop.input_labels.index(d) for d in dist]]
    if np.linalg.eigvals(np.asarray(sub.A)).real.max() >= 0:
        return float("inf")
    W = np.diag([w for _, w in rows])
    return float(control.norm(control.ss(sub.A, sub.B, W @ sub.C, W @ sub.D), p="inf"))


def _rob_search(ctx, key, norm_at, car) -> float:
    """The worst of ``norm_at(row)`` over the uncertain car's plant box, found here: a
    3-level grid of every plant dimension (its vertices among them), then a bounded
    L-BFGS-B ascent from the two worst grid points (speed does not enter a norm)."""
    import itertools

    from scipy.optimize import minimize

    def build():
        dims = [k for k, d in enumerate(car.dims) if d.name not in ("speed", "road_class")]
        lo = np.array([car.dims[k].low for k in dims])
        hi = np.array([car.dims[k].high for k in dims])

        def at(u):
            row = car.nominal_row()
            row[dims] = lo + np.clip(u, 0.0, 1.0) * (hi - lo)
            return norm_at(row)

        grid = [np.array(u) for u in itertools.product((0.0, 0.5, 1.0), repeat=len(dims))]
        values = [at(u) for u in grid]
        best = max(values)
        for i in np.argsort(values)[-2:]:
            res = minimize(lambda u: -at(u), grid[i], method="L-BFGS-B",
                           bounds=[(0.0, 1.0)] * len(dims), options={"eps": 1e-6})
            best = max(best, -float(res.fun))
        return best
    return ctx.cached(key, build)


def _rob_gamma(ctx, fig):
    fam, car_label, which = fig["id"].split(".")
    designs, sched, car, _params = _rob_designs(ctx, car_label)
    k = car.names.index("sprung_mass")
    if fam == "hinf_scheduled":
        def norm_at(row):
            q_params = car.params_at(row)
            q = plant(q_params, road="velocity")
            return _slicot_norm(sched.close_at(q, 1 / q_params.sprung_mass), q)
        if which == "worst_gamma":  # over the mass x tyre x damper box
            return _rob_search(ctx, ("rob_worst", fam, car_label), norm_at, car)
        # the certificate spans the mass range at the nominal tyre and damper: never
        # below the frozen loops' worst there (found here on a grid and a bounded ascent)
        masses = np.linspace(car.dims[k].low, car.dims[k].high, 9)
        worst = 0.0
        for m in masses:
            row = car.nominal_row()
            row[k] = m
            worst = max(worst, norm_at(row))
        assert fig["ours"] >= worst * (1 - 1e-6), (fig["ours"], worst)
        return _rob_certificate(ctx, fig, worst)
    design = designs[fam]

    def norm_at(row):
        return _slicot_norm(design, plant(car.params_at(row), road="velocity"))
    worst = _rob_search(ctx, ("rob_worst", fam, car_label), norm_at, car)
    if which == "worst_gamma":
        return worst
    # a certificate over the polytope: never below the worst achieved norm in it
    assert fig["ours"] >= worst * (1 - 1e-6), \
        f"{fig['id']} = {fig['ours']} below SLICOT's worst norm over the box ({worst})"
    return _rob_certificate(ctx, fig, worst)


#: How far above the worst achieved norm a certificate (one Lyapunov matrix for the
#: whole set, a sufficient condition) may lie [-]: measured 3.4 % (quarter car) and
#: 7.5 % (pitch-plane half car) for the robust design; a certificate looser than this
#: says little about the design and is an error.  The certificate's route is the worst
#: achieved norm with this tolerance, one-sided (never below it).
CERTIFICATE_SLACK = 0.10


def _rob_certificate(ctx, fig, worst) -> float:
    """The worst achieved norm, which a certified bound must lie on or above (within
    ``CERTIFICATE_SLACK``: the route's tolerance)."""
    return worst


def _rob_metrics(ctx, fam, car_label, which):
    """Every yield metric of design ``fam`` by the routes of ``robust_routes`` at the
    study's Latin-hypercube rows, at independent uniform rows or at the box vertices."""
    import robust_routes as rr

    from suspctl.uncertain import sample_rows

    def build():
        designs, _, car, _ = _rob_designs(ctx, car_label)
        n = 64 if ctx.fast else 20_000
        rows = {"study": lambda: sample_rows(car, n, method="lhs", seed=ctx.module.SEED),
                "independent": lambda: rr.independent_rows(car, _ROB_INDEPENDENT,
                                                           ctx.module.SEED + 1009),
                "vertices": lambda: rr.vertex_rows(car)}[which]()
        return rows, [rr.metrics_at(designs[fam], car, r) for r in rows]
    return ctx.cached(("rob_metrics", fam, car_label, which), build)


#: Samples of the independent Monte Carlo that checks each yield as an estimate.
_ROB_INDEPENDENT = 64


def _rob_yield(ctx, fig):
    """The yield recounted on the study's rows by the routes typed in
    ``tests/robust_routes.py``; the published yield must also lie within the binomial
    tolerance of an independent Monte Carlo (other sampler, other seed)."""
    import robust_routes as rr

    fam, car_label, key = fig["id"].split(".")
    reqs = ctx.module.requirements()
    n = 64 if ctx.fast else 20_000
    _, indep = _rob_metrics(ctx, fam, car_label, "independent")
    p_ind = rr.yield_of(indep, reqs, key)
    v = fig["ours"]
    assert v is not None and 0.0 <= v <= 100.0, v
    tol = 100 * rr.binomial_tolerance(v / 100, n, p_ind / 100, len(indep))
    assert abs(v - p_ind) <= tol, (f"{fig['id']} = {v} %, an independent Monte Carlo of "
                                   f"{len(indep)} samples gives {p_ind} % (binomial "
                                   f"tolerance {tol:.3g} %)")
    _, study = _rob_metrics(ctx, fam, car_label, "study")
    return rr.yield_of(study, reqs, key)


def _rob_worst(ctx, fig):
    """The worst value by the routes of ``tests/robust_routes.py``: at the worst
    parameters the study's search reports (its table's "at" column), at every vertex of
    the box and at every study sample; None where one of those loops is unstable."""
    import robust_routes as rr

    from suspctl.robustness import Analysis, worst_case

    fam, car_label, which = fig["id"].split(".")
    metric = which.removeprefix("worst_")
    designs, _, car, _ = _rob_designs(ctx, car_label)
    found = []
    for kind in ("study", "vertices"):
        found += [m[metric] for m in _rob_metrics(ctx, fam, car_label, kind)[1]]

    def located():
        wc = worst_case(designs[fam], car, metric,
                        analysis=Analysis(dt=0.005 if ctx.fast else 0.002),
                        maxfev=8 if ctx.fast else 120)
        row = np.array([wc.params[nm] for nm in car.names], float)
        return rr.metrics_at(designs[fam], car, row)[metric]
    found.append(ctx.cached(("rob_located", fam, car_label, metric), located))
    worst = max(found)
    return None if not np.isfinite(worst) else float(worst)


_NAMED_DOF_MODE = ("|lambda|/2pi of the mode the named DOF dominates by kinetic energy, from "
                   "the car's mass, damping and stiffness matrices typed in the tests")

# Study 002's half-sine bump figures, each recomputed by _bump_value from one
# forced_response at a 10x finer step: (metric, more patterns, the route, tolerance).
_FINER = "forced_response at a 10x finer step"
_BUMP_ROUTES = (
    ("first_peak_heave_acc", ("002:case?.first_peak_heave_acc",),
     f"first local maximum of |body acc| from {_FINER}", {"rtol": 5e-3}),
    ("peak_heave_acc", (), f"max |body acc| from {_FINER}", {"rtol": 5e-3}),
    ("rms_heave_acc", ("002:case?.rms_heave_acc",),
     f"trapezoidal RMS over 0-2 s of {_FINER}", {"rtol": 2e-3}),
    ("rms_heave_acc_5s", (), f"trapezoidal RMS over 0-5 s of {_FINER}", {"rtol": 2e-3}),
    ("peak_travel", ("002:case?.peak_travel",), f"max |travel| from {_FINER}", {"rtol": 2e-3}),
    ("peak_heave_vel", (), "max body velocity, forced_response, 10x finer step", {"rtol": 2e-3}),
    ("peak_heave", (), "max body displacement, forced_response, 10x finer step",
     {"rtol": 2e-3}),
    ("peak_wheel_acc", (), "max |wheel acc|, forced_response, 10x finer step", {"rtol": 5e-3}),
    ("peak_wheel", (), "max wheel displacement, forced_response, 10x finer step",
     {"rtol": 2e-3}),
    ("settling_heave_acc_s", (),
     "last exit from |acc| <= 0.01 m/s^2 over a 20 s run (4x the window), finer step",
     {"atol": 2e-3}),
)

# --------------------------------------------------------------------------- preview
def _pv_roads(ctx, label, road_name, t, s):
    """Wheel heights typed here (profile at each wheel's distance) at the car's
    integration steps (``substeps`` per sample), N samples beyond."""
    mod = ctx.module
    model = s["model"]
    sub = s["substeps"]
    extra = round(mod.PREVIEW / s["dt"]) + 2
    te = t[0] + (s["dt"] / sub) * np.arange((t.size + extra) * sub)
    kw = s["road_kw"]
    ins = profile_inputs(model.plant, mod.ROADS[road_name], te, speed=kw["speed"],
                         delay=kw.get("delay", 0.0))
    names = [n for n in model.plant.input_labels if n.startswith("road")]
    return np.array([ins[n] for n in names]), names


def _pv_metrics(ctx, params, out: dict, R, dt) -> dict:
    """The study's metrics, computed here from named samples."""
    corners = list(params.corners)
    loads = tyre_loads_by_hand(params)  # the equilibrium, typed in the tests
    trav, ratio, force = [], [], []
    for j, c in enumerate(corners):
        sfx = f"_{c}" if c else ""
        cp = params.corners[c]
        rdot = np.gradient(R[j], dt)
        f_t = -(cp.tyre_stiffness * out[f"tyre_defl{sfx}"]
                + cp.tyre_damping * (out[f"wheel_vel{sfx}"] - rdot))
        trav.append(np.abs(out[f"travel{sfx}"]).max())
        ratio.append(np.abs(f_t).max() / loads[c])
        force.append(np.abs(out.get(f"force{sfx}", np.zeros(1))).max())
    acc = np.asarray(out["heave_acc"])
    before = np.abs(out.get("heave_acc_before", np.zeros(1)))  # left limits at the updates
    return {"rms_heave_acc": float(np.sqrt(np.mean(acc**2))),
            "peak_heave_acc": float(max(np.abs(acc).max(), before.max())),
            "peak_travel": float(max(trav)), "peak_force": float(max(force)),
            "peak_tyre_load_ratio": float(max(ratio))}


def _pv_case(ctx, fid):
    label, road_name, design = fid.split(".")[:3]
    return label, road_name, design


def _pv_setup(ctx, label):
    return ctx.cached(("pv_setup", label), lambda: (ctx.module.setup(label, ctx.fast),))[0]


def _pv_design(ctx, label, design):
    """The family's member rebuilt at its published tuned comfort scale."""
    s = _pv_setup(ctx, label)
    scale = ctx.value(f"{label}.{design}.limit_scale")
    return ctx.cached(("pv_design", label, design, scale),
                      lambda: ctx.module.build(label, s, design, scale))


def _pv_run(ctx, label, road_name, design, delay: int = 0, sensors=None, dt=None):
    """Second routes per design, at the car's integration steps: passive by
    control.forced_response; the discrete LQR and preview LQR as full augmented-state
    feedback at the samples on a plant discretised here at the finer step (scipy expm);
    the MPC on the nonlinear car's matrices with every limit off."""
    from suspctl.nonlinear import Limits

    def build():
        s = _pv_setup(ctx, label)
        if dt is not None:  # the design redesigned at another rate (same weights)
            s = ctx.module.at_rate(s, dt)
        dt_, sub = s["dt"], s["substeps"]
        h = dt_ / sub
        t = np.arange(round(s["duration"][road_name] / dt_) + 1) * dt_
        Rf, names = _pv_roads(ctx, label, road_name, t, s)
        T = t.size
        nf = (T - 1) * sub + 1
        tf = np.arange(nf) * h
        p = s["model"].plant
        if design == "passive":
            out = forced(p, tf, {n: Rf[j, :nf] for j, n in enumerate(names)})
        elif design == "mpc":
            mpc = _pv_design(ctx, label, "mpc")
            res = mpc.simulate_nonlinear(s["params"], ctx.module.ROADS[road_name], t, Limits(),
                                         substeps=sub, fine=True, **s["road_kw"])
            assert res.t.size == nf, (res.t.size, nf)
            out = {n: res[n] for n in res.output_names}
            out["heave_acc_before"] = res.before_update[
                res.output_names.index("heave_acc"), 1:]
        else:
            d = _pv_design(ctx, label, design)
            if dt is not None:
                d = ctx.module.build(label, s, design,
                                     ctx.value(f"{label}.{design}.limit_scale"))
            pm = d.model
            if pm.mode == "wheelbase":  # the rear roads: the front ones D samples later
                D = d.info["delay_samples"] * sub
                for j, nm in enumerate(names):
                    if pm.source[nm] != nm:
                        f = names.index(pm.source[nm])
                        Rf[j] = np.concatenate([np.full(D, Rf[f, 0]), Rf[f, :-D]])
            names_s = None
            if sensors is not None:  # the study's sensor set, named here
                names_s = [f"{kind}{'_' + c if c else ''}" for c in s["params"].corners
                           for kind in sensors]
            out = _preview_by_hand(p, d, names, Rf, sub, T, delay, names_s)
        return _pv_metrics(ctx, s["params"], out, Rf[:, :nf], h)

    return ctx.cached(("pv_run", label, road_name, design, delay, sensors, dt), build)


def _preview_by_hand(p, d, names, Rf, sub, T, delay: int = 0, sensors=None) -> dict:
    """A preview LQR as full augmented-state feedback at its samples on the plant ``p``
    discretised here (scipy expm) at ``dt / sub``, on the heights ``Rf`` at those steps,
    each force acting ``delay`` samples after it is computed (zero before):
    ``{output or force: samples}`` at the ``(T - 1) sub + 1`` steps.  With ``sensors``
    the state fed back is the estimate of the Kalman filter written in the tests
    (:func:`implementation_checks.preview_filter_by_hand`) on those sensors, read at
    each sample from the car's state with the force held until then."""
    from scipy.linalg import expm

    pm = d.model
    dt = pm.dt
    h = dt / sub
    nf = (T - 1) * sub + 1
    A, B = np.asarray(p.A), np.asarray(p.B)
    ri = [p.input_labels.index(n) for n in names]
    fi = [p.input_labels.index(f) for f in pm.forces]
    n, m, nr = A.shape[0], len(fi), len(ri)
    M = np.zeros((n + m + 2 * nr, n + m + 2 * nr))  # [x, F, r, Δr/h]: F held, r linear
    M[:n, :n], M[:n, n:n + m], M[:n, n + m:n + m + nr] = A * h, B[:, fi] * h, B[:, ri] * h
    M[n + m:n + m + nr, n + m + nr:] = np.eye(nr) * h
    E = expm(M)
    Ad, Bf = E[:n, :n], E[:n, n:n + m]
    Br0, Br1 = E[:n, n + m:n + m + nr], E[:n, n + m + nr:]
    G = np.linalg.solve(A, B[:, ri])
    R = Rf[:, ::sub]  # what the controller samples
    x = -G @ Rf[:, 0]
    C, Dm = np.asarray(p.C), np.asarray(p.D)
    Y = np.zeros((C.shape[0], nf))
    F = np.zeros((m, nf))
    before = np.zeros((C.shape[0], T))  # each sample's outputs with the force held till then
    K = d.gains["K"]
    f_k = np.zeros(m)
    computed = [np.zeros(m)] * delay
    if sensors is not None:
        assert delay == 0, "the estimated designs run without delay"
        filt = _impl.preview_filter_by_hand(d, sensors)
        zp = np.zeros(filt["Ad"].shape[0])
    for k in range(T):
        before[:, k] = C @ x + Dm[:, ri] @ Rf[:, k * sub] + Dm[:, fi] @ f_k
        slots = [(R[c, k + i + 1] - R[c, k + i]) / dt for c, i in pm.slots]
        state = x + G @ Rf[:, k * sub]
        if sensors is not None:
            y = filt["Cm"] @ x + filt["Dr"] @ Rf[:, k * sub] + filt["Du"] @ f_k
            zf, predict = _impl.preview_estimate_step(filt, zp, y, R[:, k], f_k,
                                                      (R[:, k + 1] - R[:, k]) / dt)
            state = zf[:n]
        computed = [*computed, -K @ np.concatenate([state, slots])]
        if sensors is not None:
            zp = predict(computed[-1])
        f_k = computed[-1 - delay]
        for j in range(k * sub, min((k + 1) * sub, nf)):
            F[:, j] = f_k
            Y[:, j] = C @ x + Dm[:, ri] @ Rf[:, j] + Dm[:, fi] @ f_k
            x = Ad @ x + Bf @ f_k + Br0 @ Rf[:, j] + Br1 @ ((Rf[:, j + 1] - Rf[:, j]) / h)
    out = dict(zip(p.output_labels, Y))
    out.update(dict(zip(pm.forces, F)))
    out["heave_acc_before"] = before[list(p.output_labels).index("heave_acc"), 1:]
    return out


def _pv_delayed(ctx, fig):
    """The rough road's RMS body acceleration with the study's computation delay: the
    augmented-state feedback by hand, each force acting DELAY samples late."""
    label, design = fig["id"].split(".")[:2]
    return _pv_run(ctx, label, "rough", design, ctx.module.DELAY)["rms_heave_acc"]


#: the redesign walk the study states: dt = 0.16 s / D for whole D from the study's rate
#: down to D = 2; no figure of these more than 5 % above the study's design (typed here)
_PV_RATE_BASE, _PV_RATE_TOL = 0.16, 0.05
_PV_RATE_FIGURES = ("rms_heave_acc", "peak_travel", "peak_force", "peak_tyre_load_ratio")


def _pv_slowest(ctx, fig):
    """The slowest rate of the walk, done here: the design rebuilt at each rate (same
    weights), its figures by the augmented-state feedback by hand on the plant
    discretised here and the roads typed here, against the study's design's; with the
    delay, its loop's poles (the state feedback sampled here, a shift register for the
    delay) must be inside the unit circle."""
    from suspctl.errors import SampleTimeError

    label, design, key = fig["id"].split(".")
    delay = ctx.module.DELAY if key.startswith("delayed") else 0
    s = _pv_setup(ctx, label)
    ref = _pv_run(ctx, label, "rough", design)
    slowest = None
    for D in range(round(_PV_RATE_BASE / s["dt"]), 1, -1):
        dt = _PV_RATE_BASE / D
        try:
            d = ctx.module.build(label, ctx.module.at_rate(s, dt), design,
                                 ctx.value(f"{label}.{design}.limit_scale"))
        except SampleTimeError:  # the design refuses the rate
            break
        if delay:
            L = _impl.state_feedback_loop(d, delay)
            cl = control.feedback(L, np.eye(L.ninputs))
            if np.abs(np.linalg.eigvals(np.asarray(cl.A))).max() >= 1:
                break
        f = _pv_run(ctx, label, "rough", design, delay, dt=dt)
        if any(f[k] > (1 + _PV_RATE_TOL) * ref[k] for k in _PV_RATE_FIGURES if ref[k] > 0):
            break
        slowest = 1 / dt
    assert slowest is not None, "not within even at the study's rate"
    return slowest


#: the sensor kinds of the study's sensor set at every corner, typed here
_PV_SENSOR_KINDS = {"body_acc+travel": ("body_acc", "travel")}


def _pv_estimated(ctx, fig):
    """The rough road's RMS body acceleration of a design fed by the Kalman filter
    written in the tests on the study's sensor set, on the car and roads typed here."""
    label, design = fig["id"].split(".")[:2]
    kinds = _PV_SENSOR_KINDS[ctx.module.ESTIMATED_SET]
    return _pv_run(ctx, label, "rough", design, 0, kinds)["rms_heave_acc"]


def _pv_disk_margin(ctx, fig):
    """control.disk_margins (slycot's μ) of ``K_x (zI - A_d)⁻¹ B_d z^-d`` built here: the
    car's state matrices sampled with the force held (scipy expm), the design's state
    gain at its published comfort scale, the delay a shift register, on a dense grid
    from 0 to the Nyquist frequency; the loop must be stable."""
    label, design, key = fig["id"].split(".")
    delay = ctx.module.DELAY if key.startswith("delayed") else 0

    def build():
        d = _pv_design(ctx, label, design)
        dt = d.dt
        L = _impl.state_feedback_loop(d, delay)
        cl = control.feedback(L, np.eye(L.ninputs))
        assert np.abs(np.linalg.eigvals(np.asarray(cl.A))).max() < 1, "unstable loop"
        omega = np.union1d(np.linspace(0.0, np.pi / dt, 6001), np.geomspace(1e-3, 10.0, 300))
        return float(control.disk_margins(L, omega, skew=0.0)[1])
    return ctx.cached(("pv-disk", label, design, delay), build)


def _pv_figure(ctx, fig):
    label, road_name, design = _pv_case(ctx, fig["id"])
    return _pv_run(ctx, label, road_name, design)[fig["id"].split(".", 3)[3]]


def _pv_within(ctx, fig):
    base = fig["id"].rsplit(".", 1)[0]
    mod = ctx.module
    return float(ctx.value(f"{base}.peak_travel") <= mod.TRAVEL
                 and ctx.value(f"{base}.peak_force") <= mod.FORCE * (1 + 1e-9)
                 and ctx.value(f"{base}.peak_tyre_load_ratio") < 1.0)


def _pv_scale(ctx, fig):
    """A tuned comfort scale: inside the study's range, said to be on a bound exactly
    when within 1 %, and the member rebuilt at it gives the published figures on every
    road."""
    label, design, _ = fig["id"].split(".")
    lo, hi = ctx.module.BOUNDS
    v = fig["ours"]
    assert lo * (1 - 1e-9) <= v <= hi * (1 + 1e-9), (v, lo, hi)
    on_bound = min(abs(v - lo) / lo, abs(v - hi) / hi) <= 0.01
    assert on_bound == ("bound" in fig["note"]), (fig["id"], v, fig["note"])
    _follows(ctx, fig, [i for i in ctx.figures if i.startswith(f"{label}.")
                        and i.split(".")[2:3] == [design]
                        and i.split(".")[-1].startswith(("rms_", "peak_"))])
    return v


def _pv_holds(ctx, fig):
    assert fig["ours"] in (0.0, 1.0), fig["ours"]
    return fig["ours"]


ROUTES: list[Route] = [
    # ------------------------------------------------------------------ preview
    Route(("preview:*.limit_scale",),
          "an argument: inside the study's comfort range, said to be on a bound exactly "
          "when within 1 %, and the member rebuilt at it gives the published RMS and peaks "
          "on every road", _pv_scale, rtol=0.0, kind="consequence", catch=0.05),
    Route(("preview:*.within_limits",),
          "consistency: recomputed from the same case's published peak travel, force and "
          "tyre-load ratio against the study's limit set", _pv_within, rtol=0.0),
    Route(("preview:*.nonlinear.linear_holds",),
          "consistency only: a verdict, 0 or 1 (the nonlinear co-simulation's agreement "
          "with the linear car is tested in tests/test_mpc.py)", _pv_holds, rtol=0.0,
          kind="consistency"),
    Route(("preview:*.*.passive.*", "preview:*.*.lqr.*", "preview:*.*.preview.*",
           "preview:*.*.wheelbase_preview.*", "preview:*.*.mpc.*"),
          "at the car's integration steps: passive by control.forced_response on roads "
          "typed here; LQR and preview LQR (rebuilt at the published comfort scale): "
          "augmented-state feedback at the samples on a plant discretised here by scipy "
          "expm; MPC: run on the nonlinear car's matrices with every limit off", _pv_figure, rtol=1e-4,
          atol=1e-9),
    Route(("preview:*.delayed_rms_heave_acc",),
          "the rough road's RMS at the car's integration steps with the forces one sample "
          "late: augmented-state feedback at the samples, by hand, on a plant discretised "
          "here by scipy expm and on roads typed here", _pv_delayed, rtol=1e-4, atol=1e-9),
    Route(("preview:*.estimated_rms_heave_acc",),
          "the rough road's RMS at the car's integration steps with the state fed back "
          "estimated by a Kalman filter written here (its model typed: ISO 8608 class C "
          "at 20 m/s, expm, scipy's DARE) on the study's sensor set, the sensors read "
          "from the car's state, on a plant discretised here and roads typed here",
          _pv_estimated, rtol=1e-6, atol=1e-9),
    Route(("preview:*.slowest_rate_hz", "preview:*.delayed_slowest_rate_hz"),
          "the redesign walk done here: each rate's design (same weights) run by "
          "augmented-state feedback by hand on a plant discretised here (scipy expm) and "
          "roads typed here, no figure 5 % above the study's design's; with the delay, "
          "the sampled loop's poles inside the unit circle", _pv_slowest, rtol=1e-12),
    Route(("preview:*.disk_margin_db", "preview:*.delayed_disk_margin_db"),
          "control.disk_margins (slycot's mu bound, ab13md) of K_x (zI - A_d)^-1 B_d z^-d "
          "built here from the design's state gain and the car sampled by scipy expm, on a "
          "dense grid from 0 to Nyquist", _pv_disk_margin, rtol=2e-3),
    # ----------------------------------------------------------- robustness
    Route(("robustness:hinf_*.worst_gamma",),
          "the worst SLICOT norm (control.norm) of the design closed by its own close() "
          "over the mass x tyre x damper box, searched here: a 3-level grid and a bounded "
          "L-BFGS-B ascent from its two worst points (the scheduled design at each "
          "sample's mass)", _rob_gamma, rtol=1e-3),
    Route(("robustness:hinf_*.gamma_lmi",),
          "the worst achieved norm as above (the scheduled design's at the nominal tyre and "
          "damper over its mass range): the certificate never below it and at most "
          "CERTIFICATE_SLACK above", _rob_gamma, rtol=CERTIFICATE_SLACK),
    Route(("robustness:*.yield", "robustness:*.yield_tyre_bump", "robustness:*.yield_force"),
          "as the RMS yields below, the bump specs' samples recounted from forced_response "
          "at 1 ms on the continuous bump; fast mode simulates the bump at 5 ms, which moves "
          "the half car's H-infinity peaks by up to 7 % and so up to 4 of 64 samples across "
          "a limit (measured): the tolerance is BUMP_YIELD_ATOL", _rob_yield, rtol=0.0,
          atol=BUMP_YIELD_ATOL + 1e-9),
    Route(("robustness:*.yield", "robustness:*.yield_*"),
          "each study sample closed one by one by design.close() and every metric "
          "recomputed in tests/robust_routes.py (numpy poles, the spectrum integrated with "
          "the exact rear delay, the bump by forced_response at 1 ms), the samples "
          "meeting each spec recounted; and within a binomial tolerance of an independent "
          "Monte Carlo (numpy uniform samples, another seed)", _rob_yield, rtol=0.0,
          atol=YIELD_ATOL + 1e-9),
    Route(("robustness:*.worst_rms_heave_acc",),
          "the largest RMS by the spectrum integral of tests/robust_routes.py at the "
          "search's reported worst parameters, every vertex and every study sample (null "
          "where one of those loops is unstable)", _rob_worst, rtol=1e-3),
    Route(("robustness:*.worst_peak_tyre_load_ratio",),
          "the largest bump peak by forced_response at 1 ms (tests/robust_routes.py) at "
          "the search's reported worst parameters, every vertex and every study sample "
          "(null where one of those loops is unstable); fast mode's 5 ms bump step puts "
          "the half car's H-infinity peak 6.4 % below it (measured)", _rob_worst, rtol=8e-2),
    # ------------------------------------------------------ beyond the linear model
    Route(("*:*.nonlinear.peak_heave_acc",),
          "the nonlinear car at a 5x finer step (2x for the long random-road runs)",
          _nl_figure, rtol=2e-2),
    Route(("*:*.nonlinear.airborne_s",),
          "time with zero total tyre force in the finer run", _nl_figure, atol=5e-3,
          rtol=2e-2),
    Route(("*:*.nonlinear.stop_contacts",),
          "closings of a stop (its force becoming non-zero) in the finer run", _nl_figure,
          atol=0.0, rtol=0.0),
    Route(("*:*.nonlinear.saturated_fraction",),
          "fraction of the finer run's samples with an actuator limit active", _nl_figure,
          atol=1e-2),
    Route(("*:*.nonlinear.linear_holds",),
          "no limit reached in the finer run and its headline peak within 2 % of the "
          "linear one", _nl_figure, rtol=0.0),
    # ----------------------------------------------------------------- 004
    Route(("004:pd.kp", "004:pd.kd"),
          "an argument: the settling, overshoot and peak force of the loop built by hand "
          "from the published gains must be the published ones", _s004_gain, rtol=0.0,
          kind="consequence", catch=0.02),
    Route(("004:pd.ideal.kp", "004:pd.ideal.on_bound"),
          "the ideal-actuator tuning redone here: minimum RMS of the roll step response over "
          "the window, each Kp at its best Kd under the overshoot and settling limits, on a "
          "log grid of Kp (the RMS falls with Kp: the minimiser is the bound)", _s004_pd,
          rtol=1e-9),
    Route(("004:pd.on_bound",),
          "recomputed from the published Kp and Kd: within 1 % of a search bound", _s004_pd,
          rtol=0.0),
    Route(("004:pd.settling_s", "004:pd.seed_settling_s", "004:pd.overshoot_pct",
           "004:pd.peak_force_n"),
          "the PD loop closed by hand from the published gains, a 12 s run at 0.1 ms (4x "
          "the window, 10x finer), final value from -C A^-1 B, settling and overshoot by "
          "hand", _s004_pd, rtol=2e-3, atol=1e-4),
    Route(("004:passive.rms_*", "004:active.rms_*"),
          "forced_response at a 10x finer step of the passive car and of the cascade "
          "rebuilt from the published gains; RMS over the 0-3 s window by trapezoid",
          _s004_rms, rtol=2e-3),
    Route(("004:bode.*",),
          "|C (jw - A)^-1 B + D| on a 60 001-point log grid 1e-3...1e3 Hz: its interior "
          "maxima, and the DC gain -C A^-1 B + D", _s004_bode, rtol=2e-3, atol=0.01),
    # ----------------------------------------------------------- comparison
    Route(tuple(f"comparison:{f}.{c}.{m}" for f in _SAMPLED for c in _CARS
                for m in ("rms_*", "peak_*", "within_limits")),
          "the sampled design rebuilt at its published comfort scale on the road typed here "
          "at 1 ms (tracks, rear delay): the preview LQR as augmented-state feedback at its "
          "samples on a plant discretised here (scipy expm), the MPC on the nonlinear car's "
          "matrices with every limit off; metrics and limits recomputed", _cmp_figure,
          rtol=1e-4, atol=1e-9),
    Route(("comparison:*.estimated.rms_heave_acc",),
          "the Kalman gain solved by scipy's CARE from the filter's stated model (and "
          "checked against the design's), the observer-based controller assembled here, "
          "closed on the car by control.interconnect, forced_response on the road typed "
          "here", _impl.estimated_rms, rtol=1e-4),
    Route(("comparison:*.sampled.rms_heave_acc",),
          "the sampled loop simulated here: the car stepped by a block matrix exponential "
          "(force held, road linear), the controller by scipy cont2discrete, the delay a "
          "queue, on the road typed here", _impl.sampled_rms, rtol=1e-4),
    Route(("comparison:*.slowest_rate_hz",),
          "a rate of the grid 10^(j/n) Hz (n = 3 fast, 12 full; 10 kHz to 1 Hz) at which the "
          "loop simulated here has no figure more than 5 % above forced_response's ideal "
          "(larger is worse), the next slower rate of the grid beyond or unstable (eigenvalues of the loop's "
          "period map built here)", _impl.slowest_rate, rtol=1e-3),
    Route(("comparison:*.disk_margin_db",),
          "control.disk_margins (slycot's mu bound, ab13md) of -K P built here, on a "
          "4000-point frequency grid (suspctl zooms on its peak; a 4000-point grid is "
          "within 2e-3 of a 20000-point one on a lightly damped full-car LQR)",
          _impl.disk_margin, rtol=5e-3),
    Route(("comparison:*.quarter.rms_*", "comparison:*.full.rms_*",
           "comparison:*.quarter.peak_*", "comparison:*.full.peak_*",
           "comparison:*.quarter.within_limits", "comparison:*.full.within_limits",
           "comparison:*.full.stress_*"),
          "the design rebuilt at its published tuned scale, forced_response on the road "
          "typed here (tracks, rear delay, road velocity), metrics and limits recomputed",
          _cmp_figure, rtol=1e-6, atol=1e-12),
    Route(("comparison:*.limit_scale",),
          "an argument: inside the family's range, said to be on a bound exactly when "
          "within 1 %, and the design rebuilt at it gives the published RMS and peaks",
          _cmp_scale, rtol=0.0, kind="consequence", catch=0.01),
    Route(("comparison:hinf.*.gamma_achieved",),
          "SLICOT's H-infinity norm (control.norm, ab13dd) of the rebuilt closed loop's "
          "weighted performance channel", _cmp_gamma, rtol=1e-4),
    Route(("comparison:hinf.*.gamma_lmi",),
          "not below SLICOT's achieved norm, and at most the design's 5 % margin above it",
          _cmp_gamma, rtol=5e-2),
    Route(("comparison:hinf.quarter.gamma_floor",),
          "the invariant point by hand, sqrt(rho) sqrt(kt mu)/ms from the preset's fields",
          _cmp_gamma_floor, rtol=1e-9),
    # ----------------------------------------------------------------- 003
    Route(("003:modal.f_*_hz",), _NAMED_DOF_MODE, _modal_of("study003"), rtol=1e-9),
    Route(("003:*.step*.*", "003:*.sine*.*peak*"),
          "first peak / first maximum after both axles are on the road profile, from "
          "forced_response at a 10x finer step, the loop rebuilt from GAINS_003 and the "
          "delayed rear input typed here", _s003_figure, rtol=5e-3),
    Route(("003:*.sine*.steady_*",),
          "half the peak-to-peak of a 60 s run's last two periods (transients decayed), "
          "against the frequency-response amplitude", _s003_figure, rtol=5e-3),
    Route(("003:sine.closest_reading_worst_error_pct",),
          "the scan of the 144 literal readings redone here by forced_response at half the "
          "step, its closest reading's worst error", _s003_closest_reading, rtol=2e-3),
    Route(("003:sine.literal_readings",),
          "a count: the readings scanned (6 shapes x 2 units x 3 rear inputs x 2 x 2 rules)",
          _s003_readings, rtol=0.0, kind="count"),
    # ----------------------------------------------------------------- 000
    Route(("000:modal.f_roll_hz",),
          _NAMED_DOF_MODE,
          _modal_of("study000", "roll"), rtol=1e-9),
    Route(("000:absorber.mass", "000:absorber.stiffness", "000:absorber.damping"),
          "an argument: inside the GA's bounds, flagged exactly when within 1 % of one, and "
          "the car rebuilt with it gives the published RMS and peaks", _s000_absorber_param,
          rtol=0.0, kind="consequence", catch=0.01),
    Route(("000:passive.*", "000:absorber.rms_*", "000:absorber.peak_*"),
          "forced_response of the car (the GA absorber rebuilt from its published m, k, c) "
          "with the four road inputs and the wheelbase delay built here", _s000_metric,
          rtol=1e-6),
    # ----------------------------------------------------------------- 001
    Route(("001:modal.f_*_hz",), _NAMED_DOF_MODE, _modal_of("study001"), rtol=1e-9),
    Route(("001:*.peak_*",),
          "max |signal| from forced_response at a 10x finer step, the road typed here",
          _s001_peak, rtol=1e-2),
    # ----------------------------------------------------------------- 002
    Route(("002:modal.f_body_hz", "002:modal.f_wheel_hz"),
          "closed-form undamped two-mass frequencies from the preset's m1, m2, k1, k2",
          _s002_modal, rtol=1e-9),
    Route(("002:modal.zeta_*",),
          "eigenvalues of the quarter-car state matrix typed from Newton's law",
          _s002_modal, rtol=1e-6),
    *[Route((f"002:bump.{metric}", *also), how, _bump_value(metric), **tolerance)
      for metric, also, how, tolerance in _BUMP_ROUTES],
    Route(("002:ga.knee.rms_heave_acc", "002:ga.knee.rh"),
          "the published knee (m2, k1, c1 with the ties) re-simulated by forced_response at a "
          "finer step; RMS over 0-2 s", _s002_knee, rtol=1e-2),
    Route(("002:ga.knee.unsprung_mass", "002:ga.knee.spring_stiffness", "002:ga.knee.damping"),
          "an argument: inside the GA's bounds, flagged exactly when within 1 % of one, and "
          "the knee car rebuilt with it gives the published RMS figures", _s002_knee_param,
          rtol=0.0, kind="consequence", catch=0.05),
    Route(("002:ga.evaluations",), "count: between one population and pop x (generations + 1)",
          _s002_ga_evaluations, rtol=0.0, kind="count"),
    Route(("002:ga.front_size",), "count: between 1 and the population size",
          _s002_front_size, rtol=0.0, kind="count"),
    Route(("*:*wall_s",), "a run time, not a physical figure: finite and positive",
          _wall_time, rtol=0.0, kind="timing"),
]


@functools.cache
def _index() -> tuple:
    return tuple(ROUTES)


def route_for(study: str, figure_id: str) -> Route | None:
    """The first route covering ``figure_id`` of ``study`` (None: no second route)."""
    key = f"{study}:{figure_id}"
    for r in _index():
        if r.covers(key):
            return r
    return None
