"""Self-contained HTML study reports and their machine-readable ``results.json``.

A :class:`Report` collects sections (text, lists, tables, figures), the seed's
published figures next to ours (:meth:`Report.compare`) and closed-loop spec rows;
:meth:`Report.write` renders ``<out>/<study>/index.html`` (Jinja2, autoescaped; inline
CSS and inline SVG, nothing fetched from the network) and ``results.json``.  Files
are written to a temporary file in the same folder and renamed, so an interrupted run
leaves the previous report intact.

``results.json`` is a contract read by other tools::

    {"study", "title", "source",
     "figures": [{"id", "label", "units", "ours", "paper", "note", "flags"}],
     "specs": [{"id", "description", "value", "limit", "passed", "unit", "relation"}],
     "assumptions": [...], "versions": {...}, "seed"}

``paper`` is null where the source printed nothing (:meth:`Report.record` records a
figure that has no published value); ``flags`` lists the sentences (also appended to
``note``) of a figure found on a search bound or at the edge of its grid or window
(:func:`edge_flags`), empty otherwise.  A spec's ``relation`` is how ``value`` must
compare with ``limit`` (``"<="``, ``"<"``, ``">="``) and ``unit`` the unit of both.  Every figure differing from the
paper by more than 5 % must carry a note saying why (:meth:`Report.compare` refuses
it otherwise).  The only run-dependent values are wall times (ids ending in
``wall_s``); everything else is identical for the same seed.

This module holds the :class:`Report` builder; what it uses has a module of its own
(moved verbatim in issue 25, re-exported here): :mod:`.numbers` (formatting, relative
differences, edge flags), :mod:`.atomic` (atomic writes), :mod:`.provenance`
(versions, the calling script), :mod:`.rendering` (Jinja2 and the stylesheet),
:mod:`.verdicts` (spec baselines and verdicts), :mod:`.parameters` (parameter rows)
and :mod:`.index_page` (the folder's index page).
"""

from __future__ import annotations

import datetime
import json
import re
import shlex
import sys
from pathlib import Path

import numpy as np

from .atomic import FILE_MODE, atomic_write
from .index_page import write_index
from .numbers import (
    BOUND_RTOL,
    DB_TOL_NOTE,
    REL_TOL_NOTE,
    _jsonable,
    edge_flags,
    fmt,
    relative_difference,
)
from .parameters import parameters_rows
from .provenance import _calling_script, versions
from .rendering import _css, _environment
from .store import check_study_id, write_study
from .validity import LIFT_OFF, is_tyre_load_ratio, lift_off_note, lifts_off
from .verdicts import _baseline_values, _verdicts

__all__ = ["Report", "atomic_write", "versions", "fmt", "edge_flags", "REL_TOL_NOTE",
           "BOUND_RTOL", "FILE_MODE", "COLLAPSE_ROWS", "relative_difference",
           "parameters_rows", "write_index"]

#: Tables with more rows than this are folded (``<details>``) unless told otherwise.
COLLAPSE_ROWS = 12

# anchors of the sections every report ends with (table of contents)
_FIXED_ANCHORS = {"published-figures": "Published figures next to ours",
                  "our-figures": "Our figures", "specs": "Closed-loop specifications",
                  "assumptions": "Assumptions", "provenance": "Provenance"}


class Report:
    """Builder of one study report (see module docstring).

    Parameters
    ----------
    study : str
        Study id: the report's folder name and ``results.json``'s ``"study"``; a plain
        name (:data:`suspctl.report.store.STUDY_ID_PATTERN`: letters, digits, ``_``,
        ``.``, ``-``, no ``..``), else :class:`suspctl.errors.InvalidStudyIdError`.
    title : str
        Heading of the report.
    source : str
        The publication the study reproduces (citation text).
    summary : list of str, optional
        Paragraphs shown under the title.
    seed : int, optional
        Random seed of the run, recorded in ``results.json``.
    command : str, optional
        The command that made the report (default: this process's ``sys.argv``).

    Attributes
    ----------
    inputs : list of str
        Absolute paths of the files the report was made from (the script that built
        it, car files, ...), shown in the HTML provenance only: ``results.json`` stays
        byte-identical across machines.  :meth:`add_input` adds one.
    seeds : list of (int, str)
        Every seed the run used and what for (``seed`` first, as "run seed"), shown
        in the HTML provenance; :meth:`add_seed` adds one.
    parameter_sets : list of (str, dict)
        The car parameter tables already listed in this report, in order: the car's
        name and ``{field: value text}`` (filled by
        :func:`suspctl.report.add_parameters`, which lists a later car that mostly
        repeats one of them by its differing fields only).
    """

    def __init__(self, study: str, title: str, source: str, summary: list[str] | None = None,
                 seed: int | None = None, command: str | None = None):
        self.study = check_study_id(study)
        self.title = title
        self.source = source
        self.summary = list(summary or [])
        self.seed = seed
        self.command = command or " ".join(shlex.quote(a) for a in sys.argv) or "python"
        self.sections: list[dict] = []
        self.figures: list[dict] = []
        self.specs: list[dict] = []
        self.assumptions: list[str] = []
        self.parameter_sets: list[tuple[str, dict]] = []
        self._ids: set[str] = set()
        self.inputs: list[str] = []
        self.seeds: list[tuple[int, str]] = []
        script = _calling_script()
        if script is not None:
            self.add_input(script)
        if seed is not None:
            self.add_seed(seed, "run seed (results.json 'seed')")

    # ---------------------------------------------------------- provenance
    def add_input(self, path) -> Report:
        """Record an input file by its absolute path (HTML provenance only).

        Parameters
        ----------
        path : str or os.PathLike
            The file (a car file, a data file, the design script).
        """
        text = str(Path(path).expanduser().resolve())
        if text not in self.inputs:
            self.inputs.append(text)
        return self

    def add_seed(self, seed: int, what: str) -> Report:
        """Record a seed the run used and what it seeded (HTML provenance only).

        Parameters
        ----------
        seed : int
            The seed.
        what : str
            What it seeded (e.g. ``"right-track ISO 8608 road"``).
        """
        entry = (int(seed), str(what))
        if entry not in self.seeds:
            self.seeds.append(entry)
        return self

    # ------------------------------------------------------------ sections
    def _anchor(self, heading: str) -> str:
        base = re.sub(r"[^a-z0-9]+", "-", heading.lower()).strip("-") or "section"
        taken = {s["anchor"] for s in self.sections} | set(_FIXED_ANCHORS)
        anchor, k = base, 2
        while anchor in taken:
            anchor, k = f"{base}-{k}", k + 1
        return anchor

    def section(self, heading: str) -> Report:
        """Start a new section (listed in the table of contents); following blocks
        are added to it.

        Parameters
        ----------
        heading : str
            Section title (its anchor is derived from it, made unique).
        """
        self.sections.append({"heading": heading, "anchor": self._anchor(heading),
                              "blocks": []})
        return self

    def _current(self) -> list:
        if not self.sections:
            self.section("Results")
        return self.sections[-1]["blocks"]

    def text(self, *paragraphs: str) -> Report:
        """Paragraphs of text in the current section.

        Parameters
        ----------
        *paragraphs : str
            One string per paragraph (escaped, not HTML).
        """
        self._current().append({"kind": "text", "paragraphs": [str(p) for p in paragraphs]})
        return self

    def bullets(self, items) -> Report:
        """A bulleted list in the current section.

        Parameters
        ----------
        items : iterable
            The entries (each converted with ``str``).
        """
        self._current().append({"kind": "list", "entries": [str(i) for i in items]})
        return self

    def table(self, columns, rows, title: str | None = None, caption: str | None = None,
              digits: int = 4, collapsed: bool | None = None) -> Report:
        """A table; numeric cells are formatted to ``digits`` significant figures.

        Parameters
        ----------
        columns : sequence of str
            Column headings.
        rows : iterable of sequences
            Cells row by row; numbers are formatted with :func:`fmt`, None shows "—".
        title : str, optional
            Heading above the table.
        caption : str, optional
            Text below the table.
        digits : int
            Significant figures of numeric cells.
        collapsed : bool, optional
            Fold the table into a ``<details>`` element the reader opens (default:
            tables longer than :data:`COLLAPSE_ROWS` rows).
        """
        cells = []
        for row in rows:
            cells.append([
                {"text": fmt(c, digits), "num": True}
                if isinstance(c, (int, float, np.integer, np.floating)) and not isinstance(c, bool)
                else {"text": "—" if c is None else str(c), "num": False}
                for c in row
            ])
        if collapsed is None:
            collapsed = len(cells) > COLLAPSE_ROWS
        self._current().append({"kind": "table", "columns": [str(c) for c in columns],
                                "rows": cells, "title": title, "caption": caption,
                                "collapsed": bool(collapsed)})
        return self

    def figure(self, fig, caption: str) -> Report:
        """A matplotlib Figure, embedded as inline SVG (the figure is closed).

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The figure to embed.
        caption : str
            Text below the figure.
        """
        from ..plotting import figure_svg

        n_fig = sum(b["kind"] == "figure" for sec in self.sections for b in sec["blocks"])
        svg = figure_svg(fig, salt=f"{self.study}-{n_fig}")
        self._current().append({"kind": "figure", "svg": svg, "caption": caption})
        return self

    def add_assumptions(self, items) -> Report:
        """Assumptions listed at the end of the report and in ``results.json``
        (duplicates dropped).

        Parameters
        ----------
        items : iterable of str
            One sentence per assumption.
        """
        for a in items:
            if a not in self.assumptions:
                self.assumptions.append(str(a))
        return self

    # --------------------------------------------------------- comparisons
    def record(self, id: str, label: str, units: str, value, note: str = "", *,
               bounds=None, at=None, over=None) -> None:
        """Record one figure of ours that has no published value (``paper`` null in
        ``results.json``); listed under "Our figures" in the HTML.

        Parameters
        ----------
        id : str
            Figure id, unique in the report (the ``results.json`` contract).
        label : str
            What the figure is.
        units : str
            Its unit.
        value : float or None
            Our value.
        note : str
            Remark shown beside it.
        bounds, at, over
            Flag a value on a search bound or at a grid edge, as in :meth:`compare`.
        """
        self.compare(id, label, units, value, None, note, bounds=bounds, at=at, over=over)

    def compare(self, id: str, label: str, units: str, ours, paper=None, note: str = "", *,
                bounds=None, at=None, over=None) -> float | None:
        """Record one figure of ours next to the paper's (``paper=None``: not printed).

        Returns the relative difference (or None).  A relative difference above 5 %
        without a note is refused: every large difference must be explained.  A figure
        in dB (``units="dB"``) is a level: it is compared as an absolute difference in
        dB (``{pct}`` reads e.g. ``+6.05 dB``; a note is required beyond 1 dB) and has
        no relative difference.  The
        note may use ``{pct}`` (signed relative difference), ``{rel}``, ``{ours}`` and
        ``{paper}``, filled in from the computed values.

        A value that lies on a search bound, or was found at the edge of the grid or
        window it was searched over, is a symptom rather than a result: give
        ``bounds`` and/or ``at``/``over`` and such a figure is flagged automatically
        (a sentence appended to its note, and listed in ``flags``; see
        :func:`edge_flags`).

        Parameters
        ----------
        id, label, units : str
            Figure id (unique in the report), description and unit.
        ours, paper : float or None
            Our value and the source's (None where it printed nothing).
        note : str
            Why the two differ (required above 5 %).
        bounds : (float, float), optional
            Search range of ``ours`` when it is the result of an optimisation or a
            tuning (``ours`` within 1 % of either end is flagged).
        at : float, optional
            Where the value was found -- the time of a peak [s], the frequency of a
            resonance [Hz] -- on the grid or window ``over``.
        over : array_like or (float, float), optional
            The samples (or the ``(start, end)``) that ``at`` was searched over; ``at``
            on the first or last sample is flagged.
        """
        if id in self._ids:
            raise ValueError(f"figure id {id!r} recorded twice")
        ours_v = None if ours is None else float(ours)
        paper_v = None if paper is None else float(paper)
        if units == "dB":
            # a level: its difference is in dB (a percentage of a logarithm means nothing)
            rel = None
            diff = None if ours_v is None or paper_v is None else ours_v - paper_v
            if diff is not None and "{" in note:
                note = note.format(rel=diff, pct=f"{diff:+.2f} dB", ours=ours_v, paper=paper_v)
            if diff is not None and abs(diff) > DB_TOL_NOTE and not note.strip():
                raise ValueError(f"figure {id!r} differs from the paper by {diff:+.2f} dB; "
                                 "give a note saying why")
        else:
            rel = relative_difference(ours_v, paper_v)
        if rel is not None and "{" in note:
            note = note.format(rel=rel, pct=f"{100 * rel:+.1f} %", ours=ours_v, paper=paper_v)
        if rel is not None and abs(rel) > REL_TOL_NOTE and not note.strip():
            raise ValueError(f"figure {id!r} differs from the paper by {100 * rel:+.1f} %; "
                             "give a note saying why")
        if is_tyre_load_ratio(id) and lifts_off(ours_v) and LIFT_OFF not in note:
            note = "; ".join(n for n in (note.strip(), lift_off_note(ours_v)) if n)
        flags = edge_flags(ours_v, bounds=bounds, at=at, over=over)
        if flags:
            note = " ".join([note.strip(), *flags]).strip()
        self._ids.add(id)
        self.figures.append({"id": id, "label": label, "units": units, "ours": ours_v,
                             "paper": paper_v, "note": note, "rel": rel, "flags": flags})
        return rel

    def add_specs(self, rows) -> Report:
        """Closed-loop spec rows (:class:`suspctl.specs.SpecRow`).

        Parameters
        ----------
        rows : iterable of SpecRow or dict
            Rows with ``id``, ``description``, ``value``, ``limit``, ``passed``,
            ``unit``, ``relation``; an id may appear once.
        """
        for r in rows:
            d = r.as_dict() if hasattr(r, "as_dict") else dict(r)
            if is_tyre_load_ratio(d["id"]) and lifts_off(d.get("value")) \
                    and LIFT_OFF not in d["description"]:
                d["description"] = f"{d['description']} -- {lift_off_note(d['value'])}"
            if d["id"] in {s["id"] for s in self.specs}:
                raise ValueError(
                    f"spec id {d['id']!r} recorded twice: give one of the two specs its "
                    f"own id (e.g. ForceLimit(..., id='peak.force.rough')), or evaluate "
                    "both in one evaluate_specs call, which appends each scenario's name "
                    "to a repeated default id")
            self.specs.append(d)
        return self

    # ---------------------------------------------------------------- output
    def results(self) -> dict:
        """The ``results.json`` content (contract; see module docstring)."""
        return _jsonable({
            "study": self.study,
            "title": self.title,
            "source": self.source,
            "figures": [{k: f[k] for k in ("id", "label", "units", "ours", "paper", "note",
                                           "flags")}
                        for f in self.figures],
            "specs": [{k: s.get(k, "") for k in ("id", "description", "value", "limit",
                                                  "passed", "unit", "relation")}
                      for s in self.specs],
            "assumptions": self.assumptions,
            "versions": versions(),
            "seed": self.seed,
        })

    def html(self) -> str:
        """The report as one self-contained HTML page (inline CSS and SVG)."""
        figures = []
        for f in self.figures:
            absd = None if f["ours"] is None or f["paper"] is None else f["ours"] - f["paper"]
            db = f["units"] == "dB" and absd is not None
            figures.append({**f, "ours_text": fmt(f["ours"]), "paper_text": fmt(f["paper"]),
                            "abs_text": f"{absd:+.2f} dB" if db else fmt(absd),
                            "rel_text": "— (a level: see the dB difference)" if db else
                            "—" if f["rel"] is None else f"{100 * f['rel']:+.1f} %",
                            "far": (f["rel"] is not None and abs(f["rel"]) > REL_TOL_NOTE)
                            or (db and abs(absd) > DB_TOL_NOTE) or bool(f["flags"])})
        published = [f for f in figures if f["paper"] is not None]
        ours_only = [f for f in figures if f["paper"] is None]
        baseline = _baseline_values(self.specs)
        specs = [{**s, "value_text": fmt(s["value"]), "limit_text": fmt(s["limit"]),
                  "relation": s.get("relation", ""), "unit": s.get("unit", ""),
                  "baseline_text": baseline.get(s["id"], "—")}
                 for s in self.specs]
        verdicts = _verdicts(self.specs)
        sections = list(self.sections)
        if self.assumptions:
            sections.append({"heading": "Assumptions", "anchor": "assumptions", "blocks": [
                {"kind": "list", "entries": self.assumptions}]})
        toc = [(s["anchor"], s["heading"]) for s in self.sections]
        if published:
            toc.append(("published-figures", _FIXED_ANCHORS["published-figures"]))
        if ours_only:
            toc.append(("our-figures", _FIXED_ANCHORS["our-figures"]))
        toc.append(("specs", _FIXED_ANCHORS["specs"]))
        if self.assumptions:
            toc.append(("assumptions", "Assumptions"))
        toc.append(("provenance", "Provenance"))
        compared = [f for f in self.figures if f["rel"] is not None]
        return _environment().get_template("study.html").render(
            study=self.study, title=self.title, source=self.source, summary=self.summary,
            sections=sections, published=published, ours_only=ours_only, specs=specs,
            toc=toc, n_compared=len(compared),
            n_close=sum(abs(f["rel"]) <= REL_TOL_NOTE for f in compared),
            n_passed=sum(bool(s["passed"]) for s in self.specs), verdicts=verdicts,
            command=self.command, date=datetime.date.today().isoformat(),
            seed="—" if self.seed is None else self.seed, seeds=self.seeds,
            inputs=self.inputs, versions=versions(), css=_css())

    def write(self, out_dir: str | Path) -> Path:
        """Write ``<out_dir>/<study>/index.html`` and ``results.json``; returns the
        folder.

        Both files are written into a fresh hidden folder inside ``out_dir`` and
        swapped in whole (:func:`suspctl.report.store.write_study`): they appear
        together or not at all, and a failure leaves the previous report.

        Parameters
        ----------
        out_dir : str or Path
            Folder holding one sub-folder per study.

        Raises
        ------
        suspctl.errors.ReportWriteError
            If the files cannot be written (a full disk, no permission); names the
            folder, and the previous report is left as it was.
        """
        files = {"results.json": json.dumps(self.results(), indent=2) + "\n",
                 "index.html": self.html()}
        return write_study(out_dir, self.study, files)
