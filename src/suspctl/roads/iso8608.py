"""ISO 8608 random road profiles (classes A-H) by harmonic superposition."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import unknown
from ..params import param_field
from .profile import Profile

__all__ = ["ISO8608", "ISO8608_CLASSES"]


#: ISO 8608 geometric-mean displacement PSD Gd(n0) at n0 = 0.1 cycles/m [m³].
ISO8608_CLASSES = {
    "A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6,
    "E": 4096e-6, "F": 16384e-6, "G": 65536e-6, "H": 262144e-6,
}


# (road, derivative, shape, positions' bytes) -> sums: the last few position sets (a road
# with the same parameters is the same road: equal profiles share their sums)
_SUMS: dict = {}


@dataclass(frozen=True)
class ISO8608(Profile):
    """ISO 8608 random road of class A-H, by harmonic superposition.

    ``h(x) = Σ_i sqrt(2 Gd(n_i) Δn) cos(2π n_i x + φ_i)`` with
    ``Gd(n) = Gd(n0) (n / n0)^-w``, n0 = 0.1 cycles/m, waviness ``w`` = 2, the class's
    geometric-mean Gd(n0) (:data:`ISO8608_CLASSES`), spatial frequencies n_i evenly
    spaced by Δn over [n_min, n_max] and phases φ_i uniform in [0, 2π) drawn from
    ``numpy.random.default_rng(seed)`` -- the same seed gives the same road.  The
    one-sided PSD of the profile is Gd(n) over the band; the profile repeats every
    1/Δn metres.

    Attributes
    ----------
    road_class : str
        "A" ... "H".
    seed : int
        Seed of the random phases (the same seed gives the same road).
    n_min, n_max : float
        Spatial frequency band [cycles/m] (default 0.011 - 2.83, the standard's band).
    dn : float
        Spacing of the harmonics [cycles/m] (default 0.002: repeats after 500 m).
    waviness : float
        Exponent w (2 in the standard).
    fade_in : float
        Length [m] over which the profile rises from 0 with a raised-cosine window
        (0: none).  The road is 0 before x = 0 when ``fade_in > 0``, so a simulation
        starting at rest sees no initial step.
    cut_on : float
        First-order cut-on spatial frequency n_c [cycles/m] (0: none, the standard's
        sharp band).  With ``cut_on > 0`` the PSD is ``Gd(n0) ((n² + n_c²) / n0²)^(-w/2)``:
        for w = 2 the closed-form road of :func:`suspctl.covariance.iso8608_rms` and
        :class:`suspctl.robustness.RoadFilter` (n_c = 0.011), finite below the band --
        set ``n_min`` below ``cut_on`` to generate that part too.
    """

    road_class: str
    seed: int = 0
    n_min: float = param_field("cycles/m", "positive", 0.011)
    n_max: float = param_field("cycles/m", "positive", 2.83)
    dn: float = param_field("cycles/m", "positive", 0.002)
    waviness: float = param_field("-", "positive", 2.0)
    fade_in: float = param_field("m", "nonnegative", 0.0)
    cut_on: float = param_field("cycles/m", "nonnegative", 0.0)
    _n: np.ndarray = field(init=False, repr=False, compare=False)
    _amp: np.ndarray = field(init=False, repr=False, compare=False)
    _phase: np.ndarray = field(init=False, repr=False, compare=False)
    domain = "space"

    def __post_init__(self):
        if self.road_class not in ISO8608_CLASSES:
            raise unknown("ISO 8608 road class", self.road_class, ISO8608_CLASSES)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise ValueError(f"ISO8608.seed = {self.seed!r}: must be an integer")
        super().__post_init__()
        n_min, n_max, dn = self.n_min, self.n_max, self.dn
        if n_max <= n_min:
            raise ValueError(f"ISO8608.n_max = {n_max}: must exceed n_min = {n_min}")
        n = np.arange(n_min + 0.5 * dn, n_max, dn)
        amp = np.sqrt(2.0 * self.psd(n) * dn)
        phase = np.random.default_rng(int(self.seed)).uniform(0.0, 2 * np.pi, n.size)
        object.__setattr__(self, "_n", n)
        object.__setattr__(self, "_amp", amp)
        object.__setattr__(self, "_phase", phase)

    @property
    def gd_n0(self) -> float:
        """Gd(n0) of the class [m³]."""
        return ISO8608_CLASSES[self.road_class]

    def psd(self, n) -> np.ndarray:
        """One-sided displacement PSD Gd(n) [m³] at spatial frequencies n [cycles/m].

        Parameters
        ----------
        n : array_like
            Spatial frequencies [cycles/m].
        """
        n = np.asarray(n, dtype=float)
        if self.cut_on > 0:
            return self.gd_n0 * ((n**2 + self.cut_on**2) / 0.1**2) ** (-0.5 * self.waviness)
        return self.gd_n0 * (n / 0.1) ** (-self.waviness)

    def _sum(self, s, derivative: bool):
        """Σ a_i cos(w_i s + φ_i) (or its derivative) at positions s [m].

        Evenly spaced positions (every simulation) use exact phasor blocks: the
        phasor of harmonic i at sample k0 + j is that at k0 times exp(j w_i j Δs), so a
        block of samples is one complex matrix-vector product instead of one cosine
        per sample and harmonic."""
        s = np.asarray(s, dtype=float)
        # every check of a study samples the same road at the same positions (a tuning,
        # the nonlinear car, the stress case): the sums are kept for the last few
        # position sets (the key is the positions' bytes: the same numbers, exactly)
        key = (self, derivative, s.shape, s.tobytes()) if s.size > 256 else None
        if key is not None and key in _SUMS:
            return _SUMS[key].copy()
        out = self._sum_of(s, derivative)
        if key is not None:
            if len(_SUMS) >= 16:
                _SUMS.pop(next(iter(_SUMS)))
            _SUMS[key] = out.copy()
        return out

    def _sum_of(self, s, derivative: bool):
        """:meth:`_sum` computed (not remembered)."""
        flat = s.reshape(-1)
        w = 2 * np.pi * self._n
        amp = self._amp * (w if derivative else 1.0)
        phase = self._phase + (np.pi / 2 if derivative else 0.0)  # -sin = cos(. + π/2)
        out = np.zeros(flat.size)
        if flat.size > 256:
            d = (flat[-1] - flat[0]) / (flat.size - 1)
            uniform = d != 0 and np.allclose(np.diff(flat), d, rtol=1e-9,
                                             atol=1e-12 * max(1.0, np.abs(flat).max()))
        else:
            uniform = False
        if uniform:
            B = 512
            steps = np.exp(1j * np.outer(np.arange(B) * d, w))  # (B, n_harmonics)
            for start in range(0, flat.size, B):
                n = min(B, flat.size - start)
                base = amp * np.exp(1j * (w * flat[start] + phase))
                out[start:start + n] = (steps[:n] @ base).real
        else:
            for start in range(0, flat.size, 2048):  # bounded memory: 2048 x harmonics
                chunk = flat[start:start + 2048, None]
                out[start:start + 2048] = (amp * np.cos(w * chunk + phase)).sum(axis=1)
        return out.reshape(s.shape)

    def _window(self, s):
        """Fade-in window w(x) and its derivative."""
        s = np.asarray(s, dtype=float)
        if self.fade_in <= 0:
            return np.ones(s.shape), np.zeros(s.shape)
        u = np.clip(s / self.fade_in, 0.0, 1.0)
        w = 0.5 - 0.5 * np.cos(np.pi * u)
        dw = np.where((s > 0) & (s < self.fade_in),
                      0.5 * np.pi / self.fade_in * np.sin(np.pi * u), 0.0)
        return w, dw

    def breaks(self, s0, s1):
        # the fade-in window's ends (its curvature jumps there)
        return self._pieces(s0, s1, [0.0, self.fade_in] if self.fade_in > 0 else [])

    def height(self, s):
        w, _ = self._window(s)
        return w * self._sum(s, derivative=False)

    def slope(self, s):
        w, dw = self._window(s)
        if self.fade_in <= 0:
            return self._sum(s, derivative=True)
        return w * self._sum(s, derivative=True) + dw * self._sum(s, derivative=False)
