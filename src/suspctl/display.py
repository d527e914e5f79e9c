"""How suspctl's result objects show themselves in a console, Jupyter and pandas.

They show a short ``repr`` for the console and an HTML table (``_repr_html_``) for
Jupyter, plus ``to_dataframe`` for pandas.

The classes call these functions from one-line methods, so a notebook cell that
ends in ``modes(car)``, ``design``, ``response``, ``frequency_response(...)`` or
``evaluate_specs(...)`` shows a table of what matters (frequencies and damping,
gains and γ, signal ranges, peaks, pass/fail with units) instead of whole matrices.
Everything is escaped (:func:`html.escape`).
"""

from __future__ import annotations

import html
import math

import numpy as np

from .docstrings import fill_doc

__all__ = [
    "design_html",
    "design_repr",
    "format_rows",
    "frequency_html",
    "frequency_repr",
    "html_table",
    "modes_html",
    "modes_repr",
    "require_pandas",
    "response_html",
    "response_repr",
    "spec_rows_html",
    "spec_rows_repr",
]

_STYLE = ("border-collapse:collapse;font-size:12px;margin:4px 0",
          "border:1px solid #ccd;padding:2px 6px;text-align:left",
          "border:1px solid #ccd;padding:2px 6px;text-align:right;"
          "font-variant-numeric:tabular-nums")


# The repr and the HTML view of each result take the same argument: documented once.
def _one_argument(declaration: str, description: str) -> str:
    return (f"Parameters\n----------\n{declaration}\n    {description}\n\n"
            "Returns\n-------\nstr")


_documented = fill_doc(
    modal=_one_argument("an : ModalAnalysis", "The result of :func:`suspctl.analysis.modes`."),
    design=_one_argument("d : DesignResult", "A design result (``name``, ``gains``, "
                         "``sensors``, ``actuators``, ``timings``)."),
    response=_one_argument("res : Response", "A time response (:func:`suspctl.simulate`)."),
    frequency=_one_argument("fr : FrequencyResponse",
                            "One input-output channel's frequency response."),
    spec_rows=_one_argument("rows : sequence of SpecRow",
                            "Evaluated specs (``id``, ``description``, ``value``, "
                            "``relation``, ``limit``, ``unit``, ``passed``)."),
)


def _num(v, digits: int = 4) -> str:
    if v is None:
        return "—"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(x):
        return "—"
    if math.isinf(x):
        return "∞" if x > 0 else "-∞"
    if x == 0:
        return "0"
    if x.is_integer() and abs(x) < 1e9:
        return str(int(x))
    return f"{x:.{digits}g}"


def html_table(columns, rows, caption: str | None = None) -> str:
    """An escaped HTML table; numbers right-aligned.

    Parameters
    ----------
    columns : sequence of str
        Column headings.
    rows : iterable of sequence
        One sequence of cells per row (numbers are formatted to 4 significant digits,
        None and NaN as a dash).
    caption : str, optional
        Table caption.

    Returns
    -------
    str
    """
    table, th, td_num = _STYLE
    out = [f'<table style="{table}">']
    if caption:
        out.append(f'<caption style="text-align:left;font-weight:600">{html.escape(caption)}'
                   "</caption>")
    out.append("<tr>" + "".join(f'<th style="{th}">{html.escape(str(c))}</th>'
                                for c in columns) + "</tr>")
    for row in rows:
        cells = []
        for c in row:
            numeric = isinstance(c, (int, float, np.integer, np.floating)) and not isinstance(
                c, (bool, np.bool_))
            text = _num(c) if numeric or c is None else str(c)
            cells.append(f'<td style="{td_num if numeric else th}">{html.escape(text)}</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "".join(out)


def require_pandas():
    """``pandas``, or an ImportError saying how to install it."""
    try:
        import pandas
    except ImportError:
        from .errors import MissingDependencyError

        raise MissingDependencyError(
            "to_dataframe() needs pandas, an optional extra: python3 -m pip install pandas "
            "(or pip install 'suspctl[notebook]')") from None
    return pandas


# ----------------------------------------------------------------- modes
def _mode_rows(an):
    return [(r["mode"], r["motion"], r["f_n_hz"], r["zeta"], r["f_d_hz"],
             r["f_undamped_hz"] if an.undamped else None) for r in an.rows()]


@_documented
def modes_repr(an) -> str:
    """One-line summary of a modal analysis (each damped mode's frequency and ζ).

    {modal}
    """
    inner = ", ".join(f"{m.name} {m.frequency_hz:.3g} Hz ζ={m.damping_ratio:.3g}"
                      for m in an.damped)
    return f"<ModalAnalysis {len(an.damped)} modes: {inner}>"


@_documented
def modes_html(an) -> str:
    """HTML table of a modal analysis: per mode f_n [Hz], ζ, f_d [Hz], undamped f [Hz].

    {modal}
    """
    return html_table(["mode", "motion", "f_n [Hz]", "ζ [-]", "f_d [Hz]",
                       "undamped f [Hz]"], _mode_rows(an),
                      caption=f"ModalAnalysis: {len(an.damped)} modes")


# ---------------------------------------------------------------- designs
def _gain_text(value) -> str:
    arr = np.asarray(value) if not isinstance(value, (str, dict)) else None
    if arr is None or arr.dtype == object:
        return str(value)
    if arr.ndim == 0:
        return _num(arr)
    if arr.size <= 6:
        return "[" + ", ".join(_num(v) for v in arr.ravel()) + "]"
    return f"{arr.shape[0]}×{arr.shape[1] if arr.ndim > 1 else 1} matrix, " \
           f"max |entry| {_num(np.max(np.abs(arr)))}"


def _design_facts(d) -> list[tuple[str, str]]:
    from .plants.silent import silent_modes

    silent = silent_modes(d.closed_loop)
    poles = silent.eigenvalues(d.closed_loop.A)  # the road-warp integrator by structure
    worst = float(poles.real.max()) if poles.size else -math.inf
    warp = f", and {silent.count} structural road-warp integrator" if silent else ""

    from .signals import measurability

    blind = [s for s in d.sensors if measurability(s)[0] == "not measurable"]
    facts = [("family", d.name), ("sensors", ", ".join(d.sensors)),
             ("not measurable on a car", ", ".join(blind) if blind else "none"),
             ("actuators", ", ".join(d.actuators)),
             ("closed loop", f"{d.closed_loop.nstates} states, "
                             f"{'stable' if worst < 0 else 'UNSTABLE'} "
                             f"(max Re(pole) {_num(worst)} 1/s{warp})")]
    info = d.info if isinstance(d.info, dict) else {}
    for key in ("weights", "performance", "constraints"):
        if info.get(key):
            facts.append((key, str(info[key])))
    for attr, label in (("gamma_lmi", "γ (LMI bound)"), ("gamma_achieved", "γ achieved")):
        v = getattr(d, attr, None)
        if v is not None and np.isfinite(v):
            facts.append((label, _num(v)))
    timings = dict(getattr(d, "timings", {}) or {})
    for k, v in timings.items():
        if isinstance(v, (int, float)):
            facts.append((f"time: {k}", f"{_num(v, 3)} s"))
    specs = d.info.get("specs") if isinstance(d.info, dict) else None
    if specs:
        passed = sum(bool(getattr(r, "passed", False)) for r in specs)
        facts.append(("specs", f"{passed} / {len(specs)} passed"))
    return facts


def _sensor_matrix(d, value):
    """A gain matrix laid out as actuators x sensors, or None."""
    arr = np.asarray(value) if not isinstance(value, (str, dict)) else None
    if arr is None or arr.dtype == object or arr.ndim != 2:
        return None
    if arr.shape == (len(d.actuators), len(d.sensors)):
        return arr
    return None


@_documented
def design_repr(d) -> str:
    """One-line summary of a design: name, γ if any, sensors -> actuators, the first gains.

    {design}
    """
    def text(k, v):
        m = _sensor_matrix(d, v)
        if m is not None and m.shape[0] == 1 and m.shape[1] <= 8:
            return f"{k}[{d.actuators[0]}]=(" + ", ".join(
                f"{s} {_num(g)}" for s, g in zip(d.sensors, m[0])) + ")"
        return f"{k}={_gain_text(v)}"

    gains = ", ".join(text(k, v) for k, v in list(d.gains.items())[:6])
    more = "" if len(d.gains) <= 6 else f", … ({len(d.gains)} gains)"
    gamma = getattr(d, "gamma_achieved", None)
    g = f" γ={gamma:.4g}" if gamma is not None and np.isfinite(gamma) else ""
    return (f"<{type(d).__name__} {d.name!r}{g}: {len(d.sensors)} sensors -> "
            f"{', '.join(d.actuators)}; gains {gains}{more}>")


@_documented
def design_html(d) -> str:
    """HTML tables of a design: facts (family, signals, stability, γ, timings, specs) and gains.

    {design}
    """
    facts = html_table(["", ""], _design_facts(d), caption=f"{type(d).__name__} {d.name}")
    plain = [(k, _gain_text(v)) for k, v in d.gains.items() if _sensor_matrix(d, v) is None]
    out = facts
    if plain:
        out += html_table(["gain", "value"], plain, caption="gains (SI)")
    for k, v in d.gains.items():
        m = _sensor_matrix(d, v)
        if m is not None and m.shape[1] <= 24:
            out += html_table([f"{k}: actuator \\ sensor", *d.sensors],
                              [(a, *row) for a, row in zip(d.actuators, m)],
                              caption=f"{k} (actuators × sensors, SI)")
        elif m is not None:
            out += html_table(["gain", "value"], [(k, _gain_text(v))], caption="gains (SI)")
    return out


# -------------------------------------------------------------- responses
def _signal_rows(res):
    from .signals import unit

    rows = []
    for name in res.output_names:
        y = res[name]
        rows.append((name, unit(name), float(np.min(y)), float(np.max(y)),
                     float(np.sqrt(np.mean(np.square(y))))))
    return rows


@_documented
def response_repr(res) -> str:
    """One-line summary of a time response: samples, time span [s], outputs.

    {response}
    """
    t = res.t
    span = f"{t[0]:.4g}-{t[-1]:.4g} s" if t.size else "empty"
    names = list(res.output_names)
    shown = ", ".join(names[:6]) + (f", … ({len(names)} outputs)" if len(names) > 6 else "")
    return f"<Response {res.name!r}: {t.size} samples {span}; {shown}>"


@_documented
def response_html(res) -> str:
    """HTML table of a time response: per output its unit, min, max and RMS.

    {response}
    """
    t = res.t
    cap = (f"Response {res.name}: {t.size} samples, {t[0]:.4g}-{t[-1]:.4g} s"
           if t.size else f"Response {res.name}: empty")
    return html_table(["output", "unit", "min", "max", "RMS (whole run)"], _signal_rows(res),
                      caption=cap)


@_documented
def frequency_repr(fr) -> str:
    """One-line summary of a frequency response: channel, grid [Hz], peak |G|.

    {frequency}
    """
    g, f = fr.peak()
    return (f"<FrequencyResponse {fr.input} -> {fr.output}: {fr.f.size} points "
            f"{fr.f[0]:.3g}-{fr.f[-1]:.3g} Hz; peak |G| {g:.4g} at {f:.3g} Hz>")


@_documented
def frequency_html(fr) -> str:
    """HTML table of a frequency response: channel, grid [Hz], peak |G| (and dB), |G| at the first frequency.

    {frequency}
    """
    from .signals import unit

    g, f = fr.peak()
    u = f"{unit(fr.output)} per {unit(fr.input)}"
    k0 = 0
    rows = [("channel", f"{fr.input} → {fr.output}"),
            ("frequencies", f"{fr.f.size} points, {_num(fr.f[0], 3)}-{_num(fr.f[-1], 3)} Hz"),
            ("peak |G| on the grid", f"{_num(g)} {u} ({_num(20 * np.log10(g), 4)} dB) "
                                     f"at {_num(f, 4)} Hz"),
            (f"|G| at {_num(fr.f[k0], 3)} Hz", f"{_num(abs(fr.response[k0]))} {u}")]
    return html_table(["", ""], rows, caption="FrequencyResponse")


# ------------------------------------------------------------------ specs
def format_rows(rows) -> str:
    """Plain-text table of spec rows.

    Parameters
    ----------
    rows : list of SpecRow
        The rows to print.

    Returns
    -------
    str
    """
    lines = [f"{'spec':<28}{'value':>14}  {'required':<18}{'unit':<7} result  description"]
    for r in rows:
        lines.append(f"{r.id:<28}{r.value:>14.5g}  {r.relation + ' ' + format(r.limit, '.5g'):<18}"
                     f"{r.unit:<7} {'pass' if r.passed else 'FAIL':<6}  {r.description}")
    return "\n".join(lines)


@_documented
def spec_rows_repr(rows) -> str:
    """Text table of evaluated specs, headed by how many passed.

    {spec_rows}
    """
    passed = sum(bool(r.passed) for r in rows)
    return f"{passed} of {len(rows)} specs passed\n" + format_rows(list(rows))


@_documented
def spec_rows_html(rows) -> str:
    """HTML table of evaluated specs with pass/FAIL per row.

    {spec_rows}
    """
    passed = sum(bool(r.passed) for r in rows)
    body = [(r.id, r.description, r.value, f"{r.relation} {_num(r.limit)}", r.unit,
             "pass" if r.passed else "FAIL") for r in rows]
    return html_table(["id", "description", "value", "requirement", "unit", "result"], body,
                      caption=f"{passed} of {len(rows)} specs passed")
