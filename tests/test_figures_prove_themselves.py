"""Every figure in every results.json is re-derived by a second route (see
``figure_checks.py``): an id without one fails, and so does a disagreement."""

import json

import pytest
from conftest import DESIGNS
from figure_checks import ROUTES, Context, route_for

from suspctl.report.runner import load_study
from suspctl.studies import find_studies

STUDIES = [s.id for s in find_studies(DESIGNS)]


def _results(fast_reports, study):
    return json.loads((fast_reports / study / "results.json").read_text())


@pytest.mark.parametrize("study", STUDIES)
def test_every_published_figure_has_a_second_route(fast_reports, study):
    ids = [f["id"] for f in _results(fast_reports, study)["figures"]]
    missing = [i for i in ids if route_for(study, i) is None]
    assert not missing, (f"study {study}: figures without a cross-check in "
                         f"tests/figure_checks.py: {missing}")


@pytest.mark.parametrize("study", STUDIES)
def test_every_figure_agrees_with_its_second_route(fast_reports, study):
    results = _results(fast_reports, study)
    module = load_study(next(s for s in find_studies(DESIGNS) if s.id == study))
    ctx = Context(study, results, module, fast=True)
    failures = []
    for fig in results["figures"]:
        route = route_for(study, fig["id"])
        if route is None or fig["ours"] is None:
            continue
        try:
            second = float(route.recompute(ctx, fig))
        except AssertionError as exc:
            failures.append(f"{fig['id']}: {route.how}: {exc}")
            continue
        ours = float(fig["ours"])
        if abs(ours - second) > route.atol + route.rtol * abs(second):
            failures.append(f"{fig['id']} = {ours:.6g}, second route ({route.how}) gives "
                            f"{second:.6g}")
    assert not failures, "\n".join(failures)


def test_every_route_is_used_or_documented():
    """No dead rows: each route's patterns are well formed and it says how."""
    for r in ROUTES:
        assert r.patterns and all(":" in p for p in r.patterns), r
        assert len(r.how) > 20, r
