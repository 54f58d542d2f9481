"""The lower stage's early side-by-side (docs/results.md): each run's training metrics at
common env-step budgets, read from its metrics.jsonl.

    python scripts/lower_ab_table.py runs/lower/cpu_ref runs/lower/ramp runs/lower/ramp_std03 runs/lower/ramp_dist
    python scripts/lower_ab_table.py runs/lower/gait_smooth_arms runs/lower/gait_nocurr at=6.0,7.0 window=10

``at=`` (M env steps) replaces the default budgets: each run's first row at or after it;
``window=N`` averages the N rows from there (training metrics are noisy row to row);
``extra=reward/feet_phase,reward/gait_contact`` adds columns (weighted per-second values).
"""

import json
import sys
from pathlib import Path

BUDGETS = (1_277_952, 2_015_232, 3_121_152)  # env steps at iterations 50, 80, 125 (1024 x 24)
KEYS = (("episode_length_mean", "episode length [steps]", 0), ("reward/track_lin_vel_xy", "lin track [1/s]", 3),
        ("reward/track_ang_vel_z", "ang track [1/s]", 3), ("termination/fell", "falls / iteration", 0))


def row_at(rows, steps, window=1, keys=KEYS):
    """The mean of the ``window`` rows from the first at or after ``steps`` (None past the end)."""
    i = next((j for j, r in enumerate(rows) if r["env_steps"] >= steps), None)
    if i is None or i + window > len(rows):
        return None
    sel = rows[i : i + window]
    return {k: sum(r.get(k, float("nan")) for r in sel) / window for k, *_ in keys} | {"env_steps": sel[0]["env_steps"]}


def main(runs):
    budgets, window, keys = BUDGETS, 1, KEYS
    for a in [a for a in runs if "=" in a]:
        k, v = a.split("=", 1)
        if k == "at":
            budgets = tuple(int(float(x) * 1e6) for x in v.split(","))
        elif k == "window":
            window = int(v)
        elif k == "extra":
            keys = KEYS + tuple((x, x.removeprefix("reward/"), 3) for x in v.split(","))
        else:
            raise SystemExit(f"lower_ab_table: unknown option {k!r}; allowed: at, window, extra")
        runs.remove(a)
    print("| run | env steps | " + " | ".join(k[1] for k in keys) + " |")
    print("|---|---:|" + "---:|" * len(keys))
    for run in runs:
        rows = [json.loads(x) for x in Path(run, "metrics.jsonl").read_text().splitlines() if x.strip()]
        for b in budgets:
            r = row_at(rows, b, window, keys)
            if r is None:
                continue
            vals = " | ".join(f"{r.get(k, float('nan')):.{d}f}" for k, _, d in keys)
            print(f"| {Path(run).name} | {r['env_steps'] / 1e6:.2f} M | {vals} |")


if __name__ == "__main__":
    main(sys.argv[1:])
