"""Markdown table in the layout of the paper's Table IV from eval.json files.

    python scripts/upper_results_table.py docs/data/eval_optimal_sigma.json ...

Each file is the eval.json that `python -m locomanip.eval` wrote for one group's checkpoint.
"""

from __future__ import annotations

import json
import sys

PAPER = {  # Table IV: position error [m], orientation error [rad]
    "optimal_sigma": (0.03, 0.11),
    "poor_sigma": (0.17, 1.32),
    "wo_pose": (0.04, 0.21),
    "wo_joint": (0.05, 0.11),
}
SCHEDULE = {  # Table IV: alpha_joint; alpha_pose I/II/III; sigma I/II/III
    "optimal_sigma": "1; 0/-0.2/-2; 2/1/0.8",
    "poor_sigma": "1; 0/-0.2/-2; 2/0.5/-",
    "wo_pose": "1; 0/-/-; 2/1/0.8",
    "wo_joint": "0; -0.2/-2/0; -/-/-",
}


PHASE = ("I", "II", "III")


def main(paths: list[str]) -> None:
    print("| group | Table IV: alpha_joint; alpha_pose I/II/III; sigma I/II/III | env steps | phase reached | position error [m] ours | paper | orientation error [rad] ours | paper |")
    print("|---|---|---:|---|---:|---:|---:|---:|")
    for p in paths:
        r = json.loads(open(p).read())
        g = r["ablation"] if r["ablation"] != "none" else "optimal_sigma"  # the stage default
        pp, po = PAPER[g]
        phase = r.get("schedule_phase", r.get("schedule_stage_final"))
        reached = PHASE[phase] if phase is not None else "?"
        steps = r.get("trained_env_steps", r.get("env_steps"))
        print(
            f"| {g} | {SCHEDULE[g]} | {steps:,} | {reached} (of III) | {r['position_error_m']:.3f} | {pp:.2f} "
            f"| {r['orientation_error_rad']:.3f} | {po:.2f} |"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
