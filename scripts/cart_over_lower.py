"""The benchmark's cart groups (slide grip, no vertical support), and its walk, for a delta run
over a lower policy other than the one it was trained with: does a candidate lower policy hold
the cart, or walk straighter, before a delta is trained over it? Validation seeds only (1001,
...), never the test seeds.

    python scripts/cart_over_lower.py delta=pretrained:delta lower=runs/lower/<run>/checkpoints/iter_006400.pt \
        [kinds=cart_push,cart_pull,walk] [seeds=1001-1010] [tier=full] [out=<file.json>]

``lower=`` left out runs the delta's own frozen lower policy (the benchmark's own chain). Each
seed draws the cart's mass and rolling resistance x U(0.9, 1.1), as in the benchmark; the cart
rows are the benchmark's: displacement at 10 s and the fall rate, mean and 95 % t-interval. The
walk (``kinds=walk``, default kinds are the cart's) runs the with-delta arm alone and gives the
benchmark's yaw drift, path speed, worst-hand oscillation and fall rate (the reductions need the
baseline arms, which do not depend on the candidate's delta: ``python -m locomanip.benchmark``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

KEYS = {"delta", "lower", "kinds", "seeds", "tier", "out"}


def seed_list(text: str) -> list[int]:
    if "-" in text:
        lo, hi = (int(x) for x in text.split("-"))
        seeds = list(range(lo, hi + 1))
    else:
        seeds = [int(x) for x in text.split(",")]
    if min(seeds) <= 1000:
        raise SystemExit(f"seeds={text}: validation seeds only (> 1000); the test seeds 1..N are the benchmark's")
    return seeds


def main(argv: list[str]) -> dict:
    args = dict(a.split("=", 1) for a in argv)
    if set(args) - KEYS or "delta" not in args:
        raise SystemExit(f"keys {sorted(args)}: delta= is required; allowed: {sorted(KEYS)}\n{__doc__}")
    kinds = args.get("kinds", "cart_push,cart_pull").split(",")
    bad = set(kinds) - {"cart_push", "cart_pull", "walk"}
    if bad:
        raise SystemExit(f"kinds={args['kinds']}: {sorted(bad)} unknown; allowed: cart_push, cart_pull, walk")
    seeds = seed_list(args.get("seeds", "1001-1010"))
    tier = yaml.safe_load((REPO / "conf/benchmark/measures.yaml").read_text())["tiers"][args.get("tier", "full")]

    from locomanip.benchmark.stats import summarise
    from locomanip.scenarios import make, training

    out = {"command": "python scripts/cart_over_lower.py " + " ".join(argv), "delta": args["delta"],
           "lower": args.get("lower"), "seeds": seeds, "kinds": {}}  # fmt: skip
    for kind in kinds:
        if kind == "walk":
            out["kinds"][kind] = _walk(args, seeds, tier, summarise, make, training)
            continue
        disp, fell = [], []
        for s in seeds:
            sc = make(kind, delta=args["delta"], lower=args.get("lower"), duration_s=tier["cart_s"], grip="slide", seed=s)
            r = training.run_delta_arm(sc, "with_delta", True)
            m = {**r, **sc.measures(r.pop("trace"))}
            disp.append(float(m["cart_displacement_10s_m"]))
            fell.append(float(m["fell"]))
            print(f"{kind} seed {s}: {disp[-1]:+.2f} m, fell {bool(fell[-1])}", flush=True)
        out["kinds"][kind] = {"displacement_10s_m": {**summarise(disp), "values": disp},
                              "fall_rate": {**summarise(fell), "values": fell}}  # fmt: skip
        d = out["kinds"][kind]["displacement_10s_m"]
        print(f"{kind}: {d['mean']:+.2f} [{d['ci95'][0]:+.2f}, {d['ci95'][1]:+.2f}] m, falls {int(sum(fell))} of {len(seeds)}")
    if "out" in args:
        Path(args["out"]).parent.mkdir(parents=True, exist_ok=True)
        Path(args["out"]).write_text(json.dumps(out, indent=1))
    return out


WALK_ROWS = ("yaw_drift_radps", "path_speed_mps", "hand_height_oscillation_worst_m", "fell")


def _walk(args: dict, seeds: list[int], tier: dict, summarise, make, training) -> dict:
    """The benchmark's walk (its ``walk_s``, Table III of the delta stage with its base pushes)
    at each seed, the with-delta arm only."""
    vals: dict[str, list[float]] = {k: [] for k in WALK_ROWS}
    for s in seeds:
        sc = make("walk", delta=args["delta"], lower=args.get("lower"), duration_s=tier["walk_s"], seed=s)
        r = training.run_delta_arm(sc, "with_delta", True)
        m = {**r, **sc.measures(r.pop("trace"))}
        for k in WALK_ROWS:
            vals[k].append(float(m[k]))
        print(f"walk seed {s}: yaw drift {vals['yaw_drift_radps'][-1]:.3f} rad/s, speed "
              f"{vals['path_speed_mps'][-1]:.3f} m/s, fell {bool(vals['fell'][-1])}", flush=True)  # fmt: skip
    rows = {k: {**summarise(v), "values": v} for k, v in vals.items()}
    d = rows["yaw_drift_radps"]
    print(f"walk: yaw drift {d['mean']:.3f} [{d['ci95'][0]:.3f}, {d['ci95'][1]:.3f}] rad/s, "
          f"falls {int(sum(vals['fell']))} of {len(seeds)}")  # fmt: skip
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
