"""Which part of Table III costs the lower policy its tracking: the benchmark's ``lower_dr``
protocol (the command grid v*_x in {0, 0.5, 1.0} x w*_z in {0, +1, -1}, ``eval.episodes_per_cell``
episodes of 20 s, deterministic policy) at f* = 0, with one part of the randomisation on at a
time and the others at their nominal value:

    python scripts/lower_dr_parts.py <checkpoint> [seeds=1001,1002] [episodes=8] [out=<file.json>]

Rows: ``nominal`` (only the start is drawn: the benchmark's nominal rows), ``friction`` (the
ground's Coulomb coefficient U(0.6, 1.0); the model's own is 1.0), ``masses`` (hand links x
U(1.0, 1.5), torso +U(-5, 5) kg), ``hand_pushes`` (the hands' U(0, 35) N pushes every U(2, 5) s),
``base_pushes`` (every U(10, 15) s the base's xy velocity is *set* to U(-1, 1) m/s per axis) and ``all`` (Table
III, the benchmark's ``lower_dr``). Each row: lin and ang error and falls, the mean over seeds,
and the per-cell lin / ang errors of the ``all`` and ``nominal`` rows. Use validation seeds:
this is a diagnostic, not a gate row.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

NEUTRAL = {  # the nominal value of each part: a point range, or no event
    "friction": {"static_friction": (1.0, 1.0), "dynamic_friction": (0.8, 0.8)},
    "masses": {"hand_mass_scale": (1.0, 1.0), "torso_mass_offset_kg": (0.0, 0.0)},
    "hand_pushes": {"hand_force_n": (0.0, 0.0)},
    "base_pushes": {"push_interval_s": (1e9, 1e9)},  # the push *sets* the xy velocity: none at all
}
ROWS = ("nominal", *NEUTRAL, "all")


def configure(cfg, row: str) -> None:
    """Leave ``row``'s part of ``cfg.stage.randomization`` as drawn and every other part nominal."""
    r = cfg.stage.randomization
    r.start_only = row == "nominal"
    if row in ("nominal", "all"):
        return
    for part, fields in NEUTRAL.items():
        if part != row:
            for name, value in fields.items():
                setattr(r, name, value)


def run(checkpoint: str, seeds: list[int], episodes: int) -> dict:
    from locomanip import factory
    from locomanip.benchmark.groups import lower_eval_config
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.stages.lower import evaluate

    ckpt = ckpt_io.load(checkpoint)
    out = {"checkpoint": checkpoint, "sha256_content": ckpt_io.policy_sha256(ckpt_io.resolve(checkpoint)),
           "seeds": seeds, "episodes_per_cell": episodes, "rows": {}}  # fmt: skip
    scratch = Path("runs/eval/lower_dr_parts")
    scratch.mkdir(parents=True, exist_ok=True)
    for row in ROWS:
        per_seed = []
        for seed in seeds:
            cfg = lower_eval_config(ckpt, episodes, 20.0, seed, randomized=True, overrides=("env.num_threads=1",))
            configure(cfg, row)  # sets start_only itself for the nominal row
            r = evaluate(cfg, ckpt, scratch, factory, forces=(0.0,))
            per_seed.append({"seed": seed, **r["by_force_n"]["0"],
                             "cells": [{k: c[k] for k in ("vx", "wz", "lin_vel_error_mps", "ang_vel_error_radps", "fall_rate")}
                                       for c in r["cells"]]})  # fmt: skip
            print(f"{row} seed {seed}: lin {per_seed[-1]['lin_vel_error_mps']:.3f} ang "
                  f"{per_seed[-1]['ang_vel_error_radps']:.3f} falls {per_seed[-1]['fall_rate']:.1%}", flush=True)
        mean = {k: sum(s[k] for s in per_seed) / len(per_seed) for k in ("lin_vel_error_mps", "ang_vel_error_radps", "fall_rate")}
        out["rows"][row] = {"mean": mean, "per_seed": per_seed}
    return out


def table(result: dict) -> str:
    nominal = result["rows"]["nominal"]["mean"]
    lines = ["| Table III part on | lin [m/s] | ang [rad/s] | falls | lin − nominal | ang − nominal |",
             "|---|---:|---:|---:|---:|---:|"]
    for row, r in result["rows"].items():
        m = r["mean"]
        lines.append(f"| {row} | {m['lin_vel_error_mps']:.3f} | {m['ang_vel_error_radps']:.3f} | {m['fall_rate']:.1%} | "
                     f"{m['lin_vel_error_mps'] - nominal['lin_vel_error_mps']:+.3f} | "
                     f"{m['ang_vel_error_radps'] - nominal['ang_vel_error_radps']:+.3f} |")  # fmt: skip
    lines += ["", "| v*_x, w*_z | lin nominal | lin all | ang nominal | ang all |", "|---|---:|---:|---:|---:|"]
    cells = {}
    for row in ("nominal", "all"):
        for s in result["rows"][row]["per_seed"]:
            for c in s["cells"]:
                cells.setdefault((c["vx"], c["wz"]), {}).setdefault(row, []).append(c)
    def avg(by, row, key):
        return sum(c[key] for c in by[row]) / len(by[row])

    for (vx, wz), by in cells.items():
        lines.append(f"| {vx:g}, {wz:+g} | {avg(by, 'nominal', 'lin_vel_error_mps'):.3f} | {avg(by, 'all', 'lin_vel_error_mps'):.3f} | "
                     f"{avg(by, 'nominal', 'ang_vel_error_radps'):.3f} | {avg(by, 'all', 'ang_vel_error_radps'):.3f} |")  # fmt: skip
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) < 2 or "=" in sys.argv[1]:
        raise SystemExit(__doc__)
    opts = dict(a.split("=", 1) for a in sys.argv[2:])
    unknown = set(opts) - {"seeds", "episodes", "out"}
    if unknown:
        raise SystemExit(f"unknown option(s) {sorted(unknown)}; allowed: seeds=, episodes=, out=")
    res = run(sys.argv[1], [int(s) for s in opts.get("seeds", "1001,1002").split(",")], int(opts.get("episodes", 8)))
    text = table(res)
    print(text)
    if "out" in opts:
        Path(opts["out"]).parent.mkdir(parents=True, exist_ok=True)
        Path(opts["out"]).write_text(json.dumps(res, indent=1) + "\n")
        Path(opts["out"]).with_suffix(".md").write_text(text + "\n")
