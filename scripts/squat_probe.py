"""Does a lower policy follow h*? Pelvis height per pinned h* (docs/results.md).

    python scripts/squat_probe.py <lower run or checkpoint> [vx=0] [posture=true stance=0,0.33,-0.155]

Eight envs on the nominal model, v* = ``vx``, f* = 0; h* ramps from 0.78 m to its value per env
(0.68 ... 0.80 m) over 1-3 s and stays; prints the pelvis height averaged over the last 3 of
6 s, and whether an env fell. ``posture=true`` runs a policy trained without the height command
(``pretrained:lower``) with the squat's posture prior imposed from ``stance`` (the zero-shot
check of ``stage.height.posture``); a height-commanded policy runs as it was trained.
"""

from __future__ import annotations

import sys

import torch

from locomanip.scenarios import training as sc
from locomanip.transforms import POLICY_OBS_KEY

HEIGHTS_M = (0.68, 0.70, 0.72, 0.74, 0.76, 0.78, 0.80, 0.68)


def main(ref: str, vx: float = 0.0, posture: bool = False, stance: tuple[float, ...] | None = None) -> list[float]:
    cfg, ckpt, make = sc.stage_env(ref, [])
    cfg.env.num_envs = len(HEIGHTS_M)
    if posture:
        sc.impose_posture(cfg, stance or cfg.stage.height.stance_rad)
    if not cfg.stage.height.enabled:
        raise ValueError(f"{ref}: no height command; give posture=true to impose the posture prior")
    env, base, height, actor = sc.standing_env(cfg, ckpt, make, "height")
    base.task.command("velocity").fixed = (vx, 0.0)
    pinned = torch.tensor(HEIGHTS_M)
    td = env.reset()
    pelvis, fell = [], torch.zeros(len(HEIGHTS_M), dtype=torch.bool)
    with torch.no_grad():
        for k in range(300):
            frac = min(1.0, max(0.0, (k * base.step_dt_s - 1.0) / 2.0))
            height.pin(0.78 + (pinned - 0.78) * frac)  # after the reset's draw, and every step
            td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
            td = env.step(td)["next"]
            fell |= td["terminated"].reshape(-1)
            if k > 150:
                pelvis.append(base.state.root_pos_w[:, 2].clone())
    mean = torch.stack(pelvis).mean(0).tolist()
    for h_cmd, h, f in zip(HEIGHTS_M, mean, fell.tolist(), strict=True):
        print(f"h* {h_cmd:.2f} -> pelvis {h:.3f}{'  FELL' if f else ''}")
    return mean


if __name__ == "__main__":
    kv = dict(a.split("=", 1) for a in sys.argv[2:])
    main(sys.argv[1], vx=float(kv.get("vx", 0.0)), posture=kv.get("posture", "false").lower() == "true",
         stance=tuple(float(x) for x in kv["stance"].split(",")) if "stance" in kv else None)  # fmt: skip
