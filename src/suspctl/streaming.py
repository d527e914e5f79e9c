"""Per-design metrics of batch simulations, computed tile by tile in bounded memory.

``simulate_batch(plants, t, u, reduce=[Rms("heave_acc"), Peak("travel_fl"), ...])``
never holds the N x outputs x T response: :func:`suspctl.simulate_batch` produces the
outputs one (designs, outputs, samples) tile at a time and each metric here folds a
tile into a few numbers per design.  Each metric equals its counterpart applied to
the full response (tested to 1e-12):

=========================  ==================================================
``Rms(o, window)``         :func:`suspctl.analysis.metrics.rms` (trapezoidal)
``Peak(o, window)``        :func:`suspctl.analysis.metrics.peak` (max |y|, time)
``FirstPeak(o, thr)``      :func:`suspctl.analysis.metrics.first_peak`
``WeightedRms(o, kind)``   :func:`suspctl.analysis.comfort.weighted_rms` (ISO 2631)
``TyreLoadRatio(o, F0)``   peak of :func:`suspctl.analysis.metrics.tyre_load_ratio`
=========================  ==================================================

Results are arrays of shape (N,) by name (``rms_heave_acc``, ``peak_travel_fl``,
``peak_travel_fl_time`` ...), in the output's SI unit, times in s.
"""

from __future__ import annotations

import numpy as np

from .docstrings import fill_doc

# The sink that feeds the metrics and its result live beside the simulator (the
# simulator needs them, the metrics need the analyses): re-exported here.
from .sim.sinks import ReducedResponse, ReduceSink, _Metric

__all__ = [
    "FirstPeak",
    "Peak",
    "ReduceSink",
    "ReducedResponse",
    "Rms",
    "TyreLoadRatio",
    "WeightedRms",
]


def _window_range(t: np.ndarray, window) -> tuple[int, int]:
    """Sample range [k0, k1) of ``window = (t0, t1)`` [s], as analysis.metrics selects it."""
    if window is None:
        return 0, t.size
    t0, t1 = window
    t0 = t[0] if t0 is None else t0
    t1 = t[-1] if t1 is None else t1
    if t1 < t0:
        raise ValueError(f"window = {window!r}: end before start")
    idx = np.flatnonzero((t >= t0 - 1e-12) & (t <= t1 + 1e-12))
    if idx.size < 2:
        raise ValueError(f"window = {window!r} holds fewer than 2 samples of t "
                         f"[{t[0]:g}, {t[-1]:g}] s")
    return int(idx[0]), int(idx[-1]) + 1


class _Windowed(_Metric):
    """A metric of one output over ``window = (t0, t1)`` [s], samples ``[_k0, _k1)``;
    its result key defaults to ``<prefix>_<output>``."""

    _prefix = ""

    def __init__(self, output: str, window=None, name: str | None = None):
        super().__init__(output, name or f"{self._prefix}_{output}")
        self.window = window

    def _bind(self, N, t):
        super()._bind(N, t)
        self._k0, self._k1 = _window_range(t, self.window)


_WINDOWED_PARAMETERS = """
    Parameters
    ----------
    output : str
        Name of the plant output the metric reads.
    window : (float or None, float or None), optional
        Times ``(t0, t1)`` [s] the metric covers (None: the start or the end; default
        all of ``t``).
    name : str, optional
        Key of the result (default ``<prefix>_<output>``).
    """


def _windowed(prefix: str):
    """Decorator: the ``{windowed}`` Parameters of a windowed metric whose key starts
    with ``prefix``."""
    return fill_doc(windowed=_WINDOWED_PARAMETERS.replace("<prefix>", prefix))


@_windowed("rms")
class Rms(_Windowed):
    """Root mean square of an output over ``window = (t0, t1)`` [s] (default: all t),
    trapezoidal as :func:`suspctl.analysis.metrics.rms`.

    {windowed}
    """

    _prefix = "rms"

    def _bind(self, N, t):
        super()._bind(N, t)
        k0, k1 = self._k0, self._k1
        tw = t[k0:k1]
        d = np.diff(tw)
        w = np.zeros(t.size)
        w[k0:k1 - 1] += 0.5 * d
        w[k0 + 1:k1] += 0.5 * d
        self._w, self._span = w, tw[-1] - tw[0]
        self._acc = np.zeros(N)

    def _update(self, designs, s, e, y):
        w = self._w[s:e]
        if w.any():
            self._acc[designs] += (y * y) @ w

    def _result(self):
        return {self.name: np.sqrt(self._acc / self._span)}


@_windowed("peak")
class Peak(_Windowed):
    """``max |y|`` over ``window`` and its time (the first such sample), as
    :func:`suspctl.analysis.metrics.peak`: ``peak_<output>``, ``peak_<output>_time``.

    {windowed}
    """

    _prefix = "peak"

    def _bind(self, N, t):
        super()._bind(N, t)
        self._best = np.full(N, -np.inf)
        self._at = np.zeros(N, dtype=np.int64)

    def _update(self, designs, s, e, y):
        lo, hi = max(s, self._k0), min(e, self._k1)
        if hi <= lo:
            return
        a = np.abs(y[:, lo - s:hi - s])
        k = np.argmax(a, axis=1)
        v = a[np.arange(a.shape[0]), k]
        better = v > self._best[designs]  # strict: the first occurrence wins, as argmax
        if isinstance(designs, slice):
            designs = np.arange(designs.start, designs.stop)
        self._best[designs[better]] = v[better]
        self._at[designs[better]] = lo + k[better]

    def _result(self):
        return {self.name: self._best.copy(), f"{self.name}_time": self.t[self._at]}


class TyreLoadRatio(Peak):
    """Peak dynamic tyre-load ratio ``max |F_dyn| / F_static`` [-] of a tyre-force
    output over ``window`` (>= 1 means the wheel leaves the road), and its time.

    Parameters
    ----------
    output : str
        Name of a dynamic tyre-force output [N] (or a tyre deflection [m], with
        ``static_load`` then the static deflection).
    static_load : float or array_like, shape (N,)
        Static wheel load [N] (the same unit as the output), one value or one per design.
    window : (float or None, float or None), optional
        Times ``(t0, t1)`` [s] the metric covers (None: the start or the end; default
        all of ``t``).
    name : str, optional
        Key of the result (default ``tyre_load_ratio_<output>``).
    """

    def __init__(self, output: str, static_load, window=None, name: str | None = None):
        super().__init__(output, window, name or f"tyre_load_ratio_{output}")
        load = np.asarray(static_load, dtype=float)
        if np.any(~np.isfinite(load)) or np.any(load <= 0):
            raise ValueError(f"static_load = {static_load!r}: must be finite and > 0 [N]")
        self.static_load = load

    def _bind(self, N, t):
        if self.static_load.ndim and self.static_load.shape != (N,):
            raise ValueError(f"static_load has shape {self.static_load.shape}; give one "
                             f"value or one per design ({N},)")
        super()._bind(N, t)

    def _result(self):
        r = super()._result()
        r[self.name] = r[self.name] / self.static_load
        return r


class FirstPeak(_Metric):
    """First local maximum of ``|y|`` above ``threshold`` times the overall peak, as
    :func:`suspctl.analysis.metrics.first_peak`: ``first_peak_<output>`` (signed
    value) and ``first_peak_<output>_time``.

    The overall peak is known only at the end, so the metric keeps every local
    maximum that beats all earlier ones (the first qualifying one must) and drops
    those below ``threshold`` times the running peak: few per design in practice.

    Parameters
    ----------
    output : str
        Name of the plant output the metric reads.
    threshold : float
        Fraction [-] of the overall peak a local maximum must reach (0 to 1).
    name : str, optional
        Key of the result (default ``first_peak_<output>``).
    """

    def __init__(self, output: str, threshold: float = 0.01, name: str | None = None):
        super().__init__(output, name or f"first_peak_{output}")
        if not (np.isfinite(threshold) and 0 <= threshold <= 1):
            raise ValueError(f"threshold = {threshold!r}: must be in [0, 1]")
        self.threshold = float(threshold)

    def _bind(self, N, t):
        super()._bind(N, t)
        self._top = np.zeros(N)
        self._top_at = np.zeros(N, dtype=np.int64)
        self._top_val = np.zeros(N)
        self._record = np.full(N, -np.inf)  # largest local maximum so far
        self._tail = np.zeros((N, 2))  # |y| and y of the last sample seen
        self._tail_y = np.zeros(N)
        self._rec = [np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(0)]

    def _update(self, designs, s, e, y):
        idx = np.arange(designs.start, designs.stop) if isinstance(designs, slice) else designs
        a = np.abs(y)
        # overall peak (first occurrence), as argmax
        k = np.argmax(a, axis=1)
        v = a[np.arange(a.shape[0]), k]
        better = v > self._top[idx] if s else np.ones(idx.size, bool)
        self._top[idx[better]] = v[better]
        self._top_at[idx[better]] = s + k[better]
        self._top_val[idx[better]] = y[better, k[better]]
        # candidates k in [s-1, e-2] need |y| at k-1, k, k+1
        if s:
            ext = np.concatenate([self._tail[idx], a], axis=1)  # samples s-2 .. e-1
            ext_y = np.concatenate([self._tail_y[idx, None], y], axis=1)  # s-1 .. e-1
            first = s - 1
            mid, left, right, sig = ext[:, 1:-1], ext[:, :-2], ext[:, 2:], ext_y[:, :-1]
        else:
            first = 1
            mid, left, right, sig = a[:, 1:-1], a[:, :-2], a[:, 2:], y[:, 1:-1]
        if mid.shape[1]:
            cand = (mid >= left) & (mid > right)
            vals = np.where(cand, mid, -np.inf)
            run = np.maximum.accumulate(vals, axis=1)
            before = np.concatenate([self._record[idx, None], run[:, :-1]], axis=1)
            before = np.maximum(before, self._record[idx, None])
            rec = cand & (vals > before)
            rows, cols = np.nonzero(rec)
            if rows.size:
                self._append(idx[rows], first + cols, sig[rows, cols], mid[rows, cols])
            self._record[idx] = np.maximum(self._record[idx], run[:, -1])
        self._tail[idx, 0] = a[:, -2] if a.shape[1] > 1 else self._tail[idx, 1]
        self._tail[idx, 1] = a[:, -1]
        self._tail_y[idx] = y[:, -1]

    def _append(self, d, k, val, mag):
        parts = [np.concatenate([old, new]) for old, new in zip(self._rec, (d, k, val, mag))]
        keep = parts[3] >= self.threshold * self._top[parts[0]]
        self._rec = [p[keep] for p in parts]

    def _result(self):
        value = self._top_val.copy()
        at = self._top_at.copy()
        d, k, val, mag = self._rec
        T = self.t.size
        ok = (mag >= self.threshold * self._top[d]) & (k <= T - 2)
        d, k, val = d[ok], k[ok], val[ok]
        order = np.lexsort((k, d))
        d, k, val = d[order], k[order], val[order]
        first = np.unique(d, return_index=True)[1]
        value[d[first]] = val[first]
        at[d[first]] = k[first]
        zero = self._top == 0
        value[zero], at[zero] = 0.0, 0
        return {self.name: value, f"{self.name}_time": self.t[at]}


class WeightedRms(Rms):
    """ISO 2631-1 frequency-weighted RMS acceleration a_w [m/s²] of an acceleration
    output over ``window``, as :func:`suspctl.analysis.comfort.weighted_rms`: the
    weighting filter runs tile by tile on the sampled output (first-order hold, state
    carried between tiles), then the RMS.

    Parameters
    ----------
    output : str
        Name of an acceleration output [m/s²].
    kind : str
        ISO 2631-1 weighting (:func:`suspctl.analysis.comfort.weighting`), e.g.
        ``"Wk"`` (vertical, seated) or ``"Wd"`` (horizontal).
    window : (float or None, float or None), optional
        Times ``(t0, t1)`` [s] the metric covers (None: the start or the end; default
        all of ``t``).
    name : str, optional
        Key of the result (default ``weighted_rms_<output>``).
    """

    def __init__(self, output: str, kind: str = "Wk", window=None, name: str | None = None):
        super().__init__(output, window, name or f"weighted_rms_{output}")
        self.kind = kind

    def _bind(self, N, t):
        import control

        from .analysis.comfort import weighting
        from .sim import discretise, recursion_groups

        super()._bind(N, t)
        H = control.ss(weighting(self.kind))
        dt = (t[-1] - t[0]) / (t.size - 1)
        Ad, Bd0, Bd1 = discretise(np.asarray(H.A)[None], np.asarray(H.B)[None], dt)
        (_, self._filter), = recursion_groups(np.asarray(H.A)[None], dt, Ad, Bd0, Bd1,
                                     np.asarray(H.C)[None], np.asarray(H.D)[None],
                                     np.zeros((1, H.nstates)))
        self._state = np.zeros((N,) + self._filter.state.shape[1:], self._filter.state.dtype)
        self._u_prev = np.zeros((N, 1))

    def _update(self, designs, s, e, y):
        from . import _kernels

        f = self._filter
        Ng, nb = y.shape

        def rep(x):
            return np.ascontiguousarray(np.broadcast_to(x, (Ng,) + x.shape[1:]))

        state = np.ascontiguousarray(self._state[designs])
        u = np.ascontiguousarray(y[:, None, :])
        K = f.W.shape[2]
        Z = np.empty((nb, Ng, K))
        if f.dense:
            _kernels.dense_numpy(rep(f.Ad), rep(f.Bd0), rep(f.Bd1), u, self._u_prev[designs],
                                 s > 0, state, Z, nb)
        else:
            _kernels.modal_numpy(rep(f.lam), rep(f.G0), rep(f.G1), None, u,
                                 self._u_prev[designs], s > 0, state, Z, nb)
        aw = np.matmul(rep(f.W), Z.transpose(1, 2, 0))[:, 0]
        self._state[designs] = state
        self._u_prev[designs] = y[:, -1:]
        super()._update(designs, s, e, aw)
