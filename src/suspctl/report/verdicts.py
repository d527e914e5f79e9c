"""Spec rows by design, beside the passive car's value, and one verdict per design.

Each row shows the passive car's value of the same spec beside it, and each design gets
one verdict.

Moved verbatim from ``report/document.py`` (issue 25), which re-exports
the public names.
"""

from __future__ import annotations

from .numbers import fmt

__all__ = []


#: Design label of the passive car: its spec rows are every spec table's baseline.
PASSIVE = "passive"


def _baseline_values(specs: list[dict]) -> dict:
    """Spec id -> the passive car's value of the same spec (text), for rows of a
    design ``P`` whose twin row exists under ``P`` with one dot-separated part
    replaced by ``passive`` (``skyhook.full.peak.travel`` -> ``passive.full.peak.travel``)."""
    by_id = {s["id"]: s for s in specs}
    out = {}
    for s in specs:
        design = s.get("design") or ""
        if not design or not s["id"].startswith(design + "."):
            continue
        suffix = s["id"][len(design) + 1:]
        parts = design.split(".")
        for k in range(len(parts)):
            twin = ".".join(parts[:k] + [PASSIVE] + parts[k + 1:]) + "." + suffix
            if twin == s["id"]:
                out[s["id"]] = "(this is the baseline)"
                break
            if twin in by_id:
                b = by_id[twin]
                out[s["id"]] = f"{fmt(b['value'])} {'pass' if b['passed'] else 'FAIL'}"
                break
    return out


def _verdicts(specs: list[dict]) -> list[dict]:
    """One verdict per design (rows grouped by their ``design``), passive first."""
    groups: dict = {}
    for s in specs:
        groups.setdefault(s.get("design") or "", []).append(s)
    order = sorted(groups, key=lambda d: (PASSIVE not in d.split("."), d == ""))
    out = []
    for design in order:
        rows = groups[design]
        failing = [s["id"] for s in rows if not s["passed"]]
        text = (f"meets all {len(rows)} specs" if not failing else
                f"fails {len(failing)} of {len(rows)}: {', '.join(failing)}")
        out.append({"design": design or "(no design prefix)", "passed": not failing,
                    "text": text, "baseline": PASSIVE in design.split(".")})
    return out
