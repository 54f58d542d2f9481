"""Per seed, a cart measure against the cart the seed draws (``robot/cart.py: draw``): its mass
and rolling resistance, and the correlation of each with the measure.

    python scripts/cart_vs_draw.py <selection.json | benchmark.json> [measure=cart_pull_displacement_10s_m]

Reads a ``scripts/select_on_validation.py`` table (every candidate) or a benchmark's JSON.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from locomanip.robot.cart import draw


def rows(data: dict) -> dict[str, tuple[list[int], dict]]:
    """name -> (seeds, measures) of each candidate (a selection) or of the one benchmark."""
    if "candidates" in data:
        return {name: (c["seeds"], c["measures"]) for name, c in data["candidates"].items()}
    return {"benchmark": (data["seeds"], data["measures"])}


def main(argv: list[str]) -> None:
    if not argv:
        raise SystemExit(__doc__)
    args = dict(a.split("=", 1) for a in argv[1:])
    measure = args.get("measure", "cart_pull_displacement_10s_m")
    for name, (seeds, measures) in rows(json.loads(Path(argv[0]).read_text())).items():
        if measure not in measures:
            raise SystemExit(f"measure={measure!r}: not in {argv[0]}; it has {sorted(measures)}")
        values = np.asarray(measures[measure]["values"], dtype=float)
        mass, resistance = np.asarray([draw(s) for s in seeds]).T
        print(f"{name}: {measure}")
        for s, v, m, r in zip(seeds, values, mass, resistance, strict=True):
            print(f"  seed {s}: {v:+.2f}  mass {m:.1f} kg  resistance {r:.1f} N")
        print(f"  correlation with mass {np.corrcoef(values, mass)[0, 1]:+.2f}, "
              f"with resistance {np.corrcoef(values, resistance)[0, 1]:+.2f} ({len(seeds)} seeds)")


if __name__ == "__main__":
    main(sys.argv[1:])
