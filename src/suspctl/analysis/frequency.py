"""Frequency responses by signal name, transmissibilities, named pole maps, margins.

Frequencies are in Hz at the interface (``f``) and rad/s inside python-control.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..errors import unknown
from .modes import ModalAnalysis, modes

__all__ = [
    "FrequencyResponse",
    "frequency_response",
    "transmissibility",
    "peak_gain",
    "named_poles",
    "loop_margins",
    "subsystem",
]


def subsystem(system: control.StateSpace, input: str, output: str) -> control.StateSpace:
    """The SISO channel ``input -> output`` of a named system."""
    if input not in system.input_labels:
        raise unknown("input", input, system.input_labels)
    if output not in system.output_labels:
        raise unknown("output", output, system.output_labels)
    i = system.input_labels.index(input)
    o = system.output_labels.index(output)
    return control.ss(system.A, np.asarray(system.B)[:, [i]], np.asarray(system.C)[[o], :],
                      np.asarray(system.D)[[o]][:, [i]], inputs=[input], outputs=[output],
                      states=list(system.state_labels), name=f"{system.name}:{input}->{output}")


@dataclass(frozen=True)
class FrequencyResponse:
    """Frequency response of one channel.

    Attributes
    ----------
    f : ndarray
        Frequencies [Hz].
    response : ndarray (complex)
        G(j 2π f) in output unit per input unit.
    input, output : str
    """

    f: np.ndarray
    response: np.ndarray
    input: str
    output: str

    @property
    def magnitude(self) -> np.ndarray:
        return np.abs(self.response)

    @property
    def magnitude_db(self) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return 20 * np.log10(np.abs(self.response))

    @property
    def phase_deg(self) -> np.ndarray:
        return np.degrees(np.unwrap(np.angle(self.response)))

    def __repr__(self) -> str:
        from ..display import frequency_repr

        return frequency_repr(self)

    def _repr_html_(self) -> str:
        from ..display import frequency_html

        return frequency_html(self)

    def plot(self, ax=None, **kwargs):
        """Bode plot (:func:`suspctl.plotting.plot_frequency_responses`); returns the
        Figure."""
        from ..plotting import plot_frequency_responses

        return plot_frequency_responses({f"{self.input} → {self.output}": self}, ax=ax,
                                        **kwargs)

    def to_dataframe(self):
        """Columns ``f_hz``, ``magnitude``, ``magnitude_db``, ``phase_deg`` (pandas)."""
        from ..display import require_pandas

        return require_pandas().DataFrame({"f_hz": self.f, "magnitude": self.magnitude,
                                           "magnitude_db": self.magnitude_db,
                                           "phase_deg": self.phase_deg})

    def peak(self) -> tuple[float, float]:
        """(max |G|, frequency [Hz]) on the grid."""
        k = int(np.argmax(self.magnitude))
        return float(self.magnitude[k]), float(self.f[k])


def frequency_response(system: control.StateSpace, input: str, output: str,
                       f=None) -> FrequencyResponse:
    """Frequency response of ``input -> output`` (via ``control.frequency_response``).

    Parameters
    ----------
    f : array_like, optional
        Frequencies [Hz] (default: 400 log-spaced points, 0.1-100 Hz).
    """
    f = np.logspace(-1, 2, 400) if f is None else np.asarray(f, dtype=float)
    if np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise ValueError("f must hold finite frequencies > 0 [Hz]")
    sub = subsystem(system, input, output)
    data = control.frequency_response(sub, 2 * np.pi * f)
    return FrequencyResponse(f, np.asarray(data.complex).reshape(-1), input, output)


def transmissibility(system: control.StateSpace, input: str | None = None,
                     output: str = "heave_acc", f=None) -> FrequencyResponse:
    """Road-to-``output`` frequency response, arguments in the order of
    :func:`frequency_response`: ``(system, input, output)``.

    ``input`` defaults to the first road input.  The former order ``(plant, output,
    input)`` is still understood when it is unambiguous (the names say which is the
    output), with a DeprecationWarning.
    """
    import warnings

    outs, ins = system.output_labels, system.input_labels
    if input is not None and input in outs and input not in ins:
        if output in ins or output == "heave_acc":
            old_output, old_input = input, (output if output in ins else None)
            warnings.warn("transmissibility(system, output, input) is now "
                          "transmissibility(system, input, output), as frequency_response",
                          DeprecationWarning, stacklevel=2)
            input, output = old_input, old_output
    if input is None:
        roads = [n for n in ins if n.startswith("road")]
        if not roads:
            raise ValueError(f"no road inputs in {ins}")
        input = roads[0]
    return frequency_response(system, input, output, f)


def peak_gain(system: control.StateSpace, input: str, output: str, f=None,
              refine: bool = True) -> tuple[float, float]:
    """Peak |G| and its frequency [Hz], refined by a bounded search around the grid
    maximum (so a sharp resonance between grid points is not missed)."""
    from scipy.optimize import minimize_scalar

    fr = frequency_response(system, input, output, f)
    g, fk = fr.peak()
    if not refine:
        return g, fk
    k = int(np.argmax(fr.magnitude))
    lo = fr.f[max(k - 1, 0)]
    hi = fr.f[min(k + 1, fr.f.size - 1)]
    if hi <= lo:
        return g, fk
    sub = subsystem(system, input, output)
    res = minimize_scalar(lambda lf: -abs(control.evalfr(sub, 2j * np.pi * 10**lf)),
                          bounds=(np.log10(lo), np.log10(hi)), method="bounded",
                          options={"xatol": 1e-10})
    if -res.fun > g:
        return float(-res.fun), float(10**res.x)
    return g, fk


def named_poles(system, mechanics_model=None) -> ModalAnalysis:
    """Poles of a plant or closed loop as named modes (see :func:`.modes`)."""
    return modes(system, mechanics_model)


def loop_margins(loop: control.StateSpace | control.TransferFunction) -> dict:
    """Gain margin [-, and dB], phase margin [deg] and crossover frequencies [Hz] of a
    SISO loop transfer ``L(s)`` (negative feedback), via ``control.stability_margins``."""
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(loop)
    return {
        "gain_margin": float(gm),
        "gain_margin_db": float(20 * np.log10(gm)) if np.isfinite(gm) and gm > 0 else float("inf"),
        "phase_margin_deg": float(pm),
        "stability_margin": float(sm),
        "phase_crossover_hz": float(wpc) / (2 * np.pi),
        "gain_crossover_hz": float(wgc) / (2 * np.pi),
    }
