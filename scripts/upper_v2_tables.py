"""Markdown tables of docs/results.md's upper-body section from the eval.json files in
docs/data/upper_v2/ (each written by `python -m locomanip.eval stage=upper checkpoint=<ref>
run_dir=docs/data/upper_v2/<name>`).

    python scripts/upper_v2_tables.py
"""

from __future__ import annotations

import json
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "upper_v2"

SAMPLE_EFFICIENCY = [  # (eval folder, what differs from the recipe at this budget)
    ("recipe_300", "recipe (fixed lr 1e-3, init std 1.0, entropy 0.005, symmetric critic, start weights)"),
    ("priv_300", "+ privileged critic (`goal_joint_error`, `hand_pose_error`)"),
    ("std_300", "init std 0.5 and entropy 0.001"),
    ("kl_300", "adaptive-KL learning rate (`algo.lr_schedule=adaptive`)"),
    ("ramp_step_300", "Table II's end weights from iteration 0 (`stage.curriculum.*.mode=step`, iterations 0)"),
]
TABLE_IV = [("recipe_800", "optimal_sigma"), ("table4_poor_sigma", "poor_sigma"), ("table4_wo_pose", "wo_pose"),
            ("table4_wo_joint", "wo_joint")]  # fmt: skip
PAPER = {"optimal_sigma": (0.03, 0.11), "poor_sigma": (0.17, 1.32), "wo_pose": (0.04, 0.21), "wo_joint": (0.05, 0.11)}


def load(name: str) -> dict | None:
    p = DATA / name / "eval.json"
    return json.loads(p.read_text()) if p.is_file() else None


def main() -> None:
    print("| run | env steps | position error [m] | orientation error [rad] |")
    print("|---|---:|---:|---:|")
    for name, what in SAMPLE_EFFICIENCY:
        r = load(name)
        if r:
            print(f"| {what} | {r['trained_env_steps']:,} | {r['position_error_m']:.4f} | {r['orientation_error_rad']:.4f} |")
    print()
    print("| recipe checkpoint | env steps | position error [m] | orientation error [rad] | oracle floor [m / rad] |")
    print("|---|---:|---:|---:|---:|")
    runs = sorted((p.name for p in DATA.glob("recipe_*") if p.name.split("_")[1].isdigit()),
                  key=lambda n: int(n.split("_")[1])) + ["recipe_final"]  # fmt: skip
    for name in runs:
        r = load(name)
        if r is None:
            continue
        print(f"| iteration {r['iteration'] + 1} | {r['trained_env_steps']:,} | {r['position_error_m']:.4f} | "
              f"{r['orientation_error_rad']:.4f} | {r['oracle_position_error_m']:.4f} / {r['oracle_orientation_error_rad']:.4f} |")
    print()
    print("| group | env steps | phase reached | position error [m] ours / paper | orientation error [rad] ours / paper |")
    print("|---|---:|---|---:|---:|")
    for name, group in TABLE_IV:
        r = load(name)
        if r:
            pp, po = PAPER[group]
            print(f"| {group} | {r['trained_env_steps']:,} | {('I', 'II', 'III')[r['schedule_phase']]} | "
                  f"{r['position_error_m']:.4f} / {pp} | {r['orientation_error_rad']:.4f} / {po} |")


if __name__ == "__main__":
    main()
