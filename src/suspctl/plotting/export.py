"""Figures to report formats: SVG (deterministic ids) and PNG, as text.

Moved verbatim from the former ``plotting.py`` (issue 25); :mod:`suspctl.plotting`
re-exports the public names.
"""

from __future__ import annotations

import base64
import io

from matplotlib.figure import Figure

__all__ = ["figure_png", "figure_svg"]


def figure_svg(fig: Figure, salt: str = "suspctl") -> str:
    """The figure as an inline SVG string: no metadata (no date: the same figure gives
    the same text) and clip-path ids salted by ``salt``, which must differ between
    figures inlined in one page.

    Parameters
    ----------
    fig : Figure
        The figure.
    salt : str
        Salt of the SVG element ids (``svg.hashsalt``); unique per figure in one page.
    """
    import matplotlib

    buf = io.StringIO()
    with matplotlib.rc_context({"svg.hashsalt": salt}):
        fig.savefig(buf, format="svg",
                    metadata={"Date": None, "Creator": None, "Format": None, "Type": None})
    text = buf.getvalue()
    start = text.find("<svg")
    return text[start:] if start >= 0 else text


def figure_png(fig: Figure, dpi: int = 110) -> str:
    """The figure as a base64 PNG data URI.

    Parameters
    ----------
    fig : Figure
        The figure.
    dpi : int
        Resolution [dots per inch].
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")
