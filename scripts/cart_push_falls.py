"""Why a cart push seed falls: the base pushes it meets, the robot-cart gap, the hands' height.

    python scripts/cart_push_falls.py <delta ref> seeds=1001,1002 [pushes=on|off] [scenario=cart_push]

Runs the benchmark's cart scenario (full tier: 20 s, the slide grip, the seed's Table III draw
with the base's pushes and the cart's mass and resistance, as ``benchmark/groups.py::_cart``)
once per seed and prints one JSON line per seed:
- ``pushes``: each Table III base push that landed before the end or the fall, its time, the
  root's xy velocity before it and the one it set, and ``gap_change_m``: how much further the cart
  is from the base (cart x minus base x) 2-3 s after the push than in the second before it;
- ``fell_at_s``, the drive's start and end, the cart's drawn mass;
- over the drive up to the fall: the lower of the two hands at its lowest (``hand_z_min_m``;
  the bar is at 0.9 m), the grip's largest torque (``grip_torque_max_nm``) and the torso's
  largest |yaw| (``yaw_abs_max_rad``).

``pushes=off`` runs the same seeds without the base pushes (the rest of the draw as it was; the
push event's own random draws are skipped, which the reset's draws come before). The push event
keeps no log of its own, so this script wraps its ``pre_physics`` to see each push.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import torch

from locomanip.benchmark.run import load_spec
from locomanip.mdp import events as ev
from locomanip.scenarios import make, training
from locomanip.scenarios.cart import DRIVE_S


def watch_pushes(enabled: bool):
    """Wrap ``PushRobot.pre_physics``: returns (log, calls, restore). ``log`` gets (call index,
    root xy velocity before, after) for each push of env 0; ``calls`` counts the calls;
    ``enabled=False`` runs the push clock without setting any velocity. ``restore()`` puts the
    event's own method back."""
    log, calls = [], [0]
    original = ev.PushRobot.pre_physics

    def pre_physics(self):
        calls[0] += 1
        if not enabled:
            self.next_s -= self.env.step_dt_s  # the clock runs on, nothing is set
            return
        due = (self.next_s - self.env.step_dt_s <= 0).nonzero().flatten()
        before = self.env.sim.field("qvel")[0, 0:2].clone()
        original(self)
        if due.numel():
            log.append((calls[0], before.tolist(), self.env.sim.field("qvel")[0, 0:2].tolist()))

    def restore() -> None:
        ev.PushRobot.pre_physics = original

    ev.PushRobot.pre_physics = pre_physics
    return log, calls, restore


def run(delta: str, seed: int, scenario: str, duration_s: float, log: list, calls: list) -> dict:
    log.clear()
    calls[0] = 0
    sc = make(scenario, delta=delta, duration_s=duration_s, grip="slide", seed=seed)
    r = training.run_delta_arm(sc, "with_delta", True)
    tr = r.pop("trace")
    t = np.asarray(tr["t"])
    gap = np.asarray(tr["cart_x"]) - np.asarray(tr["base_xy"])[:, 0]
    first = calls[0] - len(t)  # push-event calls before the trace's first step

    def mean_gap(t0: float, t1: float) -> float:
        m = (t >= t0) & (t < t1)
        return float(gap[m].mean()) if m.any() else float("nan")

    pushes = []
    for call, v_before, v_set in log:
        k = call - first - 1
        if 0 <= k < len(t):
            pushes.append({"t_s": round(float(t[k]), 2), "v_before_mps": [round(x, 2) for x in v_before],
                           "v_set_mps": [round(x, 2) for x in v_set],
                           "gap_change_m": round(mean_gap(t[k] + 2.0, t[k] + 3.0) - mean_gap(t[k] - 1.0, t[k]), 3)})  # fmt: skip
    start = sc.moving_since if sc.moving_since is not None else float("inf")
    drive = t >= start
    out = {"seed": seed, "fell": bool(r["fell"]),
           "fell_at_s": round(float(r["duration_s"]), 2) if r["fell"] else None,
           "drive_s": None if sc.moving_since is None else [round(start, 2), round(start + DRIVE_S, 2)],
           "cart_mass_kg": round(float(sc.mass_kg), 1), "pushes": pushes}  # fmt: skip
    if drive.any():
        hz = np.asarray(tr["hand_z"])[drive].min(axis=1)
        tau = np.linalg.norm(np.asarray(tr["grip_torque"])[drive], axis=-1)
        out.update({"hand_z_min_m": round(float(hz.min()), 3), "grip_torque_max_nm": round(float(tau.max()), 1),
                    "yaw_abs_max_rad": round(float(np.abs(np.asarray(tr["base_yaw"])[drive]).max()), 3)})  # fmt: skip
    return out


def main(argv: list[str]) -> None:
    if not argv or "=" in argv[0]:
        raise SystemExit("usage: python scripts/cart_push_falls.py <delta ref> seeds=1001,1002 [pushes=on|off] "
                         "[scenario=cart_push|cart_pull]")  # fmt: skip
    delta, opts = argv[0], dict(a.split("=", 1) for a in argv[1:])
    unknown = set(opts) - {"seeds", "pushes", "scenario"}
    if unknown:
        raise SystemExit(
            f"cart_push_falls: unknown keys {sorted(unknown)}; allowed: ['pushes', 'scenario', 'seeds']"
        )
    if opts.get("pushes", "on") not in ("on", "off"):
        raise SystemExit(f"cart_push_falls: pushes={opts['pushes']!r}; allowed: on, off")
    scenario = opts.get("scenario", "cart_push")
    if scenario not in ("cart_push", "cart_pull"):
        raise SystemExit(f"cart_push_falls: scenario={scenario!r}; allowed: cart_push, cart_pull")
    seeds = [int(s) for s in opts.get("seeds", "1001").split(",")]
    if any(s <= 0 for s in seeds):
        raise SystemExit(
            f"cart_push_falls: seeds={opts['seeds']!r}; each must be > 0 (seed 0 is the nominal model)"
        )
    torch.set_num_threads(1)
    duration_s = load_spec()["tiers"]["full"]["cart_s"]  # the benchmark's full tier
    log, calls, restore = watch_pushes(opts.get("pushes", "on") == "on")
    try:
        for s in seeds:
            result = run(delta, s, scenario, duration_s, log, calls)
            result["pushes_enabled"] = opts.get("pushes", "on") == "on"
            print(json.dumps(result), flush=True)
    finally:
        restore()


if __name__ == "__main__":
    main(sys.argv[1:])
