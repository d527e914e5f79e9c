"""The identity test: every study's fast-mode figures equal the committed ones.

A refactor must leave every figure where it was. A figure that changes on purpose is
re-recorded with ``tests/golden/update.py`` in the commit that changes it, which says why.
"""

import json
import math
import sys
from pathlib import Path

import pytest
from conftest import DESIGNS

from suspctl.studies import find_studies

sys.path.insert(0, str(Path(__file__).parent / "golden"))
from identity import figures_of

GOLDEN = json.loads((Path(__file__).parent / "golden" / "fast_figures.json").read_text())
RTOL = 1e-6  # solver and BLAS round-off; a real change moves figures far more


def _same(a, b) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        a, b = float(a), float(b)
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return a == b or abs(a - b) <= RTOL * max(abs(a), abs(b))
    return a == b


STUDIES = sorted(s.id for s in find_studies(DESIGNS))


def test_every_study_has_a_record():
    assert sorted(GOLDEN) == STUDIES, ("record the new study's figures with "
                                      "tests/golden/update.py (or drop a removed one)")


@pytest.mark.parametrize("study", STUDIES)
def test_fast_figures_are_unchanged(fast_reports, study):
    ours = figures_of(fast_reports / study / "results.json")
    recorded = GOLDEN.get(study)
    assert recorded is not None, f"study {study} has no record in tests/golden/fast_figures.json"
    assert sorted(ours) == sorted(recorded), (
        f"study {study}: figure ids changed: new {sorted(set(ours) - set(recorded))}, "
        f"gone {sorted(set(recorded) - set(ours))}")
    changed = {k: (recorded[k], ours[k]) for k in recorded
               if not all(_same(a, b) for a, b in zip(recorded[k], ours[k]))}
    assert not changed, f"study {study}: figures changed (recorded, now): {changed}"


def test_the_identity_check_sees_a_change():
    assert _same(1.0, 1.0 + 1e-9) and not _same(1.0, 1.0 + 1e-4)
    assert _same(float("nan"), float("nan")) and not _same(float("nan"), 1.0)
    assert not _same("a", "b") and _same(None, None)
