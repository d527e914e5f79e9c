"""The figures of a results.json that must not change under a refactor."""

import json
from pathlib import Path

#: Figures that vary from run to run by nature (wall-clock time).
VARIABLE = ("wall_s",)


def figures_of(results: Path) -> dict:
    """``{id: [ours, paper]}`` of one results.json, wall-clock figures left out."""
    data = json.loads(Path(results).read_text())
    return {f["id"]: [f["ours"], f["paper"]] for f in data["figures"]
            if not f["id"].endswith(VARIABLE)}
