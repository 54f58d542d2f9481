"""What the goal-offset channel can do for the 4 kg payload (and the squat), with privileged
information: a PI law on each hand's true world height writes a^h_z in place of the delta
policy, inside the scenario's own loop and measure (``scenarios/training.run_delta_arm``). The
payload: standing, 4 kg on the left palm at 4 s, each hand's drop from the 1.5 s before the
load to the last 1.5 s. ``scenario=squat``: the squat's 10 cm pelvis drop with its default
lower policy (``default_squat_lower``), the worse hand's mean |z - 0.9 m| from 1 s after h* stops.

    python scripts/delta_payload_oracle.py <delta ref> kp=0.5 ki=5 seeds=1001-1010 [upper_query=per_arm] [duration_s=12]
    python scripts/delta_payload_oracle.py <delta ref> scenario=squat kp=0.5 ki=5 seeds=1001-1010
    python scripts/delta_payload_oracle.py <delta ref> probe=true seeds=0,1001 [upper_query=per_arm]

``probe=true`` measures the channel itself, open loop and without a payload: each hand's height
change (mean of the last 0.5 s of 3.9 s standing) under a constant +10 cm a^h_z on the left hand,
on the right hand, and -10 cm on the left, against a^h = 0.

Per hand, e = 0.9 m - hand height; a^h_z = kp e + integral(ki e dt), the integral clamped to
+-i_max_m (0.4 m) and a^h_z to +-out_max_m (0.5 m); a^h's roll and pitch stay 0. The walk
oracle's +-15 / +-30 cm clamps bind here: the unloaded right hand rises as the torso leans
towards the load, and its goal must go down by more than 15 cm. An integrator removes a steady error, so what is left is what the
upper policy and the arm cannot follow: the bound of this channel, not of a policy. Prints each
seed's worst-hand drop with the oracle, with the delta and at a^h = 0, and the means with 95 %
intervals (``locomanip.benchmark.stats``) over the seeds that did not fall (falls are counted). ``upper_query`` (``stage.upper_query``, the delta's own
by default) sets how the frozen upper policy is asked, for the oracle arm only.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import torch

from locomanip.scenarios import base as S
from locomanip.scenarios import make
from locomanip.scenarios.training import run_delta_arm

# a^h's layout (transforms/delta_goal.py EDITED): left z, roll, pitch, right z, roll, pitch
Z_LEFT, Z_RIGHT = 0, 3


class HeightPI:
    """The PI law on both hands' world heights; one instance per episode."""

    def __init__(self, kp: float, ki: float, i_max_m: float = 0.4, out_max_m: float = 0.5) -> None:
        self.kp, self.ki, self.integral = kp, ki, np.zeros(2)
        self.i_max_m, self.out_max_m = i_max_m, out_max_m

    def __call__(self, ep, t_s: float) -> torch.Tensor:
        e = S.HAND_HEIGHT_M - ep.base.state.hand_pos_w()[0, :, 2].numpy()
        self.integral = np.clip(self.integral + self.ki * e * ep.base.step_dt_s, -self.i_max_m, self.i_max_m)
        off = np.clip(self.kp * e + self.integral, -self.out_max_m, self.out_max_m)
        a = torch.zeros(1, 6)
        a[0, Z_LEFT], a[0, Z_RIGHT] = off[0] / ep.action_scale, off[1] / ep.action_scale
        return a


# each scenario's worse-hand measure and default duration [s]
MEASURE = {"payload": ("hand_height_drop_worst_m", 12.0), "squat": ("hand_height_error_worst_m", 10.0)}


def seed_list(spec: str) -> list[int]:
    if "-" in spec:
        lo, hi = (int(x) for x in spec.split("-"))
        return list(range(lo, hi + 1))
    return [int(x) for x in spec.split(",")]


def probe(ref: str, seeds: list[int], upper_query: str | None, out: str | None) -> None:
    """The open-loop response of both hands to a one-hand goal offset (``probe=true``)."""
    cases = {"left +10 cm": (1.0, 0.0), "right +10 cm": (0.0, 1.0), "left -10 cm": (-1.0, 0.0)}
    rows = []
    for seed in seeds:
        sc = make("payload", delta=ref, duration_s=3.9, seed=seed)  # the load comes at 4 s: none here

        def heights(left: float, right: float) -> np.ndarray:
            def constant(ep, t_s):
                a = torch.zeros(1, 6)
                a[0, Z_LEFT], a[0, Z_RIGHT] = left, right
                return a

            sc.start()
            z = run_delta_arm(sc, "probe", True, controller=constant, upper_query=upper_query)["trace"]["hand_z"]
            return z[-25:].mean(0)

        base = heights(0.0, 0.0)
        row = {"seed": seed, "a_h_zero_m": base.tolist()}
        for name, (lft, rgt) in cases.items():
            row[name] = (heights(lft, rgt) - base).tolist()
            print(f"seed {seed} {upper_query or 'trained'} query, {name}: left {row[name][0] * 100:+.2f} cm, "
                  f"right {row[name][1] * 100:+.2f} cm", flush=True)  # fmt: skip
        rows.append(row)
    if out:
        with open(out, "w") as f:
            json.dump({"command": " ".join(sys.argv), "delta": ref, "upper_query": upper_query, "rows": rows}, f, indent=1)


def main(argv: list[str]) -> None:
    if not argv or "=" in argv[0]:
        raise SystemExit(__doc__)
    ref = argv[0]
    kw = dict(a.split("=", 1) for a in argv[1:])
    allowed = {"probe", "upper_query", "kp", "ki", "i_max_m", "out_max_m", "seeds", "duration_s", "out", "scenario"}
    if set(kw) - allowed:
        raise SystemExit(f"unknown keys {sorted(set(kw) - allowed)}; allowed: {sorted(allowed)}")
    name = kw.get("scenario", "payload")
    if name not in MEASURE:
        raise SystemExit(f"scenario={name!r}; allowed: {sorted(MEASURE)}")
    if name != "payload" and kw.get("probe", "false").lower() == "true":
        raise SystemExit(f"probe=true measures the payload's channel; scenario={name!r} is not allowed with it")
    key, default_s = MEASURE[name]
    extra = {}
    if name == "squat":
        from locomanip.scenarios.squat import default_squat_lower

        extra["lower"] = default_squat_lower(ref)
    kp, ki = float(kw.get("kp", 0.5)), float(kw.get("ki", 5.0))
    i_max, out_max = float(kw.get("i_max_m", 0.4)), float(kw.get("out_max_m", 0.5))
    seeds, duration_s = seed_list(kw.get("seeds", "1001-1010")), float(kw.get("duration_s", default_s))
    from locomanip.benchmark.stats import t_interval

    torch.set_num_threads(1)
    if kw.get("probe", "false").lower() == "true":
        return probe(ref, seeds, kw.get("upper_query"), kw.get("out"))
    rows = []
    for seed in seeds:
        sc = make(name, delta=ref, duration_s=duration_s, seed=seed, **extra)
        row = {"seed": seed}
        for arm, use, ctrl in (("oracle", True, HeightPI(kp, ki, i_max, out_max)), ("with_delta", True, None), ("without_delta", False, None)):
            sc.start()
            r = run_delta_arm(sc, arm, use, controller=ctrl, upper_query=kw.get("upper_query") if ctrl else None)
            row[arm] = {"fell": r["fell"], **sc.measures(r["trace"])}
        rows.append(row)
        print(f"seed {seed}: {key} oracle {row['oracle'][key] * 100:.2f} cm, delta {row['with_delta'][key] * 100:.2f}, "
              f"a^h = 0 {row['without_delta'][key] * 100:.2f}", flush=True)  # fmt: skip
    summary = {}
    for arm in ("oracle", "with_delta", "without_delta"):
        v = np.array([r[arm][key] for r in rows])
        v = v[np.isfinite(v)]  # a fall leaves no end window: counted in falls, not in the mean
        lo, hi = t_interval(v) if len(v) > 1 else (float("nan"), float("nan"))
        summary[arm] = {"mean_m": float(v.mean()) if len(v) else float("nan"), "ci95_m": [float(lo), float(hi)],
                        "seeds_measured": int(len(v)), "falls": int(sum(r[arm]["fell"] for r in rows))}  # fmt: skip
        print(f"{arm}: {summary[arm]['mean_m'] * 100:.2f} cm [{lo * 100:.2f}, {hi * 100:.2f}] over {len(v)} seeds, "
              f"falls {summary[arm]['falls']}")  # fmt: skip
    if "out" in kw:
        with open(kw["out"], "w") as f:
            json.dump({"command": " ".join(["python scripts/delta_payload_oracle.py", *argv]), "delta": ref, "scenario": name,
                       "measure": key,
                       "upper_query": kw.get("upper_query"), "kp": kp, "ki": ki, "i_max_m": i_max, "out_max_m": out_max, "seeds": seeds, "duration_s": duration_s, "rows": rows, "summary": summary},
                      f, indent=1)  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:])
