"""Rewrite ``fast_figures.json`` from a folder of fast-mode reports.

Run only when a figure changes on purpose, and say in the commit which and why::

    suspctl report --fast --out /tmp/fast && python3 tests/golden/update.py /tmp/fast
"""

import json
import sys
from pathlib import Path

from identity import figures_of


def main(reports: Path) -> None:
    golden = {p.parent.name: figures_of(p) for p in sorted(reports.glob("*/results.json"))}
    out = Path(__file__).with_name("fast_figures.json")
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
    tmp.replace(out)
    print(f"{sum(map(len, golden.values()))} figures of {len(golden)} studies -> {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
