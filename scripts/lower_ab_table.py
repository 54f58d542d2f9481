"""The lower stage's early side-by-side (docs/results.md): each run's training metrics at
common env-step budgets, read from its metrics.jsonl.

    python scripts/lower_ab_table.py runs/lower/cpu_ref runs/lower/ramp runs/lower/ramp_std03 runs/lower/ramp_dist
"""

import json
import sys
from pathlib import Path

BUDGETS = (1_277_952, 2_015_232, 3_121_152)  # env steps at iterations 50, 80, 125 (1024 x 24)
KEYS = (("episode_length_mean", "episode length [steps]", 0), ("reward/track_lin_vel_xy", "lin track [1/s]", 3),
        ("reward/track_ang_vel_z", "ang track [1/s]", 3), ("termination/fell", "falls / iteration", 0))


def row_at(rows, steps):
    hits = [r for r in rows if r["env_steps"] == steps]
    return hits[0] if hits else None


def main(runs):
    print("| run | env steps | " + " | ".join(k[1] for k in KEYS) + " |")
    print("|---|---:|" + "---:|" * len(KEYS))
    for run in runs:
        rows = [json.loads(x) for x in Path(run, "metrics.jsonl").read_text().splitlines() if x.strip()]
        for b in BUDGETS:
            r = row_at(rows, b)
            if r is None:
                continue
            vals = " | ".join(f"{r.get(k, float('nan')):.{d}f}" for k, _, d in KEYS)
            print(f"| {Path(run).name} | {b / 1e6:.2f} M | {vals} |")


if __name__ == "__main__":
    main(sys.argv[1:])
