"""What the delta's height-error integral input reads through a scenario: per seed, each hand's
integral [m s] and height error [m] at given times, inside the scenario's own loop
(``scenarios/training.run_delta_arm``, the benchmark's arm with the delta), with the
scenario's measures.

    python scripts/delta_integral_trace.py <delta ref> scenario=squat seeds=1001-1010 \
        [times=0.5,1,2,4,6,7,8,10] [out=docs/data/delta/<dir>/integral_trace_squat.json]

The value read at time t is the one the policy observes on the step it acts at t (the
integral after that step's error was added). ``scenario`` is squat or payload (their defaults:
the squat on its default lower policy, the payload's 4 kg on the left palm at 4 s).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import torch

from locomanip.mdp.delta import delta_height_error
from locomanip.scenarios import make, training
from locomanip.scenarios.squat import default_squat_lower


def parse_seeds(text: str) -> list[int]:
    if "-" in text:
        lo, hi = (int(x) for x in text.split("-"))
        return list(range(lo, hi + 1))
    return [int(x) for x in text.split(",")]


def trace(delta: str, scenario: str, seed: int, times: list[float]) -> dict:
    """One episode; the integral and the error at ``times`` (both hands, left first)."""
    episodes = []
    init = training.DeltaEpisode.__init__

    def keep(self, *a, **k):  # the episode the arm builds, to read its command term each step
        init(self, *a, **k)
        episodes.append(self)

    rows = []
    extra = {"lower": default_squat_lower(delta)} if scenario == "squat" else {}
    sc = make(scenario, delta=delta, seed=seed, **extra)
    commands = sc.commands

    def read(t_s):
        if episodes:
            c = episodes[-1].base.task.command("delta")
            rows.append((t_s, c.height_error_int[0].tolist(), delta_height_error(episodes[-1].base)[0].tolist()))
        return commands(t_s)

    sc.commands = read
    training.DeltaEpisode.__init__ = keep
    try:
        r = training.run_delta_arm(sc, "with_delta", True)
    finally:
        training.DeltaEpisode.__init__ = init
    t = np.array([row[0] for row in rows])
    at = {}
    for ts in times:
        i = int(np.argmin(np.abs(t - ts)))
        at[f"{ts:g}"] = {
            "t_s": float(t[i]),
            "integral_ms": rows[i][1],
            "height_error_m": rows[i][2],
        }
    clip = episodes[-1].base.task.command("delta").integral_clip_ms
    at_clip = float(np.mean([max(abs(v) for v in row[1]) >= 0.999 * clip for row in rows]))
    return {"seed": seed, "fell": bool(r["fell"]), "measures": sc.measures(r["trace"]), "at": at,
            "share_of_steps_at_clip": at_clip}  # fmt: skip


def main(argv: list[str]) -> dict:
    if not argv or "=" in argv[0]:
        raise SystemExit(__doc__)
    delta, args = argv[0], dict(a.split("=", 1) for a in argv[1:])
    unknown = set(args) - {"scenario", "seeds", "times", "out"}
    if unknown:
        raise SystemExit(f"unknown keys {sorted(unknown)}; allowed: scenario, seeds, times, out")
    scenario = args.get("scenario", "squat")
    if scenario not in ("squat", "payload"):
        raise SystemExit(f"scenario={scenario}; allowed: squat, payload")
    times = [float(x) for x in args.get("times", "0.5,1,2,4,6,7,8,10").split(",")]
    torch.set_num_threads(1)
    out = {"delta": delta, "scenario": scenario, "command": "python scripts/delta_integral_trace.py " + " ".join(argv),
           "seeds": [trace(delta, scenario, s, times) for s in parse_seeds(args.get("seeds", "1001-1010"))]}  # fmt: skip
    for s in out["seeds"]:
        cells = "  ".join(
            f"{k}s {v['integral_ms'][0]:+.3f}/{v['integral_ms'][1]:+.3f}"
            for k, v in s["at"].items()
        )
        print(
            f"seed {s['seed']}: at clip {100 * s['share_of_steps_at_clip']:.0f} % of steps; integral L/R [m s] {cells}"
        )
    if "out" in args:
        Path(args["out"]).parent.mkdir(parents=True, exist_ok=True)
        Path(args["out"]).write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
