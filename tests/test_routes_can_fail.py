"""Every second route can fail: each published figure is corrupted and its route must
object.

For every figure of every fast-mode results.json (``tests/figure_checks.py`` names its
route), the figure is published wrong -- by the relative amount its route's tolerance
must catch, up and down; by an absolute shift when it is exactly 0; flipped when it is
a 0/1 flag; as a number when it is published missing (None) -- and the route is asked
again, inside a context whose other figures are unchanged.  The route objects when it
raises an AssertionError or when the corrupted value lies outside its tolerance of
what it recomputes.  A route that returns the published value, or that checks only
that a value lies within its bounds, cannot object and fails this test.

Figures that no second route can check (counts, run times: ``kind`` ``"count"`` or
``"timing"`` in the table) and those whose second route is not written yet (``kind``
``"consistency"``) are not corrupted and are listed as not verified.

The routes' computations are cached by the figures they read, so a corruption reruns
only what depends on the corrupted figure (the fast reports are made once per session,
``tests/conftest.py``).  ``python3 tests/test_routes_can_fail.py DIR`` prints the same
count for fast reports already written to DIR (``suspctl report --fast --out DIR``).
"""

from __future__ import annotations

import math

import pytest
from conftest import DESIGNS
from figure_checks import route_for

from suspctl.studies import find_studies

STUDIES = [s.id for s in find_studies(DESIGNS)]

#: the figures that are 0/1 flags (by the last part of their id)
FLAGS = ("on_bound", "within_limits", "linear_holds", "has_resonance")


def corruptions(route, fig) -> list:
    """The wrong values to publish for ``fig``: up and down by what the route must
    catch, a shift for an exact 0, a flip for a flag, a number for a None."""
    v = fig["ours"]
    if v is None:
        return [1.0, 0.0]
    v = float(v)
    if fig["id"].rsplit(".", 1)[-1] in FLAGS and v in (0.0, 1.0):
        return [1.0 - v]
    if v == 0.0:
        shift = 3.0 * route.atol if route.atol > 0 else 1e-6
        return [shift, -shift]
    delta = route.catch if route.catch is not None else \
        3.0 * (route.rtol + route.atol / abs(v))
    delta = max(delta, 1e-12)
    return [v * (1 + delta), v * (1 - delta)]


def objects(ctx, route, fig, wrong) -> bool:
    """True when ``route`` objects to ``fig`` published as ``wrong``."""
    with ctx.corrupted(fig, wrong) as bad:
        try:
            second = route.recompute(ctx, bad)
        except AssertionError:
            return True
        return not route.agrees(wrong, second)


def probe(ctx) -> dict:
    """Corrupt every figure of one study: ``{"corrupted": n figures, "corruptions": n,
    "silent": [(id, wrong value)], "not_verified": [(id, kind)], "catch": {id: rel}}``."""
    out = {"corrupted": 0, "corruptions": 0, "objected": 0, "silent": [],
           "not_verified": [], "catch": {}}
    for fig in ctx.results["figures"]:
        route = route_for(ctx.study, fig["id"])
        if route is None:
            continue
        if not route.verifies:
            out["not_verified"].append((fig["id"], route.kind))
            continue
        out["corrupted"] += 1
        for wrong in corruptions(route, fig):
            out["corruptions"] += 1
            if objects(ctx, route, fig, wrong):
                out["objected"] += 1
            else:
                out["silent"].append((fig["id"], wrong))
        v = fig["ours"]
        if v and fig["id"].rsplit(".", 1)[-1] not in FLAGS:
            out["catch"][fig["id"]] = abs(corruptions(route, fig)[0] / float(v) - 1)
    return out


def summary(study, r) -> str:
    loose = {k: c for k, c in r["catch"].items() if c > 0.05}
    kinds = {}
    for i, k in r["not_verified"]:
        kinds.setdefault(k, []).append(i)
    return (f"{study}: {r['corrupted']} figures corrupted ({r['corruptions']} corruptions), "
            f"{r['objected']} objected; not verified: "
            + "; ".join(f"{len(v)} {k} ({', '.join(v[:4])}{' ...' if len(v) > 4 else ''})"
                        for k, v in kinds.items())
            + f"; caught only beyond 5 %: {len(loose)}")


@pytest.mark.parametrize("study", STUDIES)
def test_every_route_objects_to_a_corrupted_figure(route_contexts, study):
    r = probe(route_contexts[study])
    print(summary(study, r))
    assert r["corrupted"] > 0
    assert not r["silent"], (f"{study}: routes that did not object to a corrupted figure: "
                             + ", ".join(f"{i} published as {w!r}" for i, w in r["silent"]))


def test_corruptions_are_what_the_tolerance_must_catch():
    """The probe itself: up and down, a shift for 0, a flip for a flag, a number for
    None."""
    from figure_checks import Route

    r = Route(("x:*",), "a route for the probe's own test", lambda ctx, f: 0.0,
              rtol=1e-2, atol=0.0)
    up, down = corruptions(r, {"id": "a.b", "ours": 2.0})
    assert math.isclose(up, 2.06) and math.isclose(down, 1.94)
    assert corruptions(r, {"id": "a.on_bound", "ours": 1.0}) == [0.0]
    assert corruptions(r, {"id": "a.b", "ours": 0.0}) == [1e-6, -1e-6]
    assert corruptions(r, {"id": "a.b", "ours": None}) == [1.0, 0.0]


if __name__ == "__main__":  # python3 tests/test_routes_can_fail.py DIR
    import json
    import sys
    from pathlib import Path

    from figure_checks import Context

    from suspctl.report.runner import load_study

    root = Path(sys.argv[1])
    only = sys.argv[2:] or STUDIES
    total = [0, 0, 0, 0]
    kinds_total = {}
    for s in find_studies(DESIGNS):
        if s.id not in only:
            continue
        ctx = Context(s.id, json.loads((root / s.id / "results.json").read_text()),
                      load_study(s), fast=True)
        from test_figures_prove_themselves import check_study

        for line in check_study(ctx):
            print("  DISAGREES", line)
        r = probe(ctx)
        print(summary(s.id, r))
        print("  caught only beyond 5 %:", {k: round(c, 3) for k, c in r["catch"].items()
                                              if c > 0.05})
        for i, w in r["silent"]:
            print(f"  SILENT {i} published as {w!r}")
        total = [a + b for a, b in zip(total, (r["corrupted"], r["corruptions"],
                                               r["objected"], len(r["not_verified"])))]
        for _, k in r["not_verified"]:
            kinds_total[k] = kinds_total.get(k, 0) + 1
    print(f"total: {total[0]} figures corrupted, {total[1]} corruptions, {total[2]} objected; "
          f"{total[3]} not verified {kinds_total}")
