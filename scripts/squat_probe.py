"""Does a height-commanded lower policy follow h*? Pelvis height per pinned h* (docs/results.md).

    python scripts/squat_probe.py <lower run or checkpoint>

Eight envs on the nominal model, standing (v* = 0, f* = 0), h* pinned per env to 0.68 ... 0.80 m;
prints the pelvis height averaged over the last 3 of 6 s.
"""

from __future__ import annotations

import sys

import torch

from locomanip import scenario as sc
from locomanip.rl.policy import load_actor
from locomanip.transforms import POLICY_OBS_KEY

HEIGHTS_M = (0.68, 0.70, 0.72, 0.74, 0.76, 0.78, 0.80, 0.68)


def main(ref: str) -> list[float]:
    cfg, ckpt, make = sc._env(ref, [])
    cfg.env.num_envs = len(HEIGHTS_M)
    env = make(cfg, seed=0)
    base = env.base_env
    sc.stand_still(env)
    height = base.task.command("height")
    height.period_steps = 10**9
    pinned = torch.tensor(HEIGHTS_M)
    actor = load_actor(ckpt)
    td = env.reset()
    pelvis = []
    with torch.no_grad():
        for k in range(300):
            height.pin(pinned)  # after the reset's draw, and every step
            td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
            td = env.step(td)["next"]
            if k > 150:
                pelvis.append(base.state.root_pos_w[:, 2].clone())
    mean = torch.stack(pelvis).mean(0).tolist()
    for h_cmd, h in zip(HEIGHTS_M, mean, strict=True):
        print(f"h* {h_cmd:.2f} -> pelvis {h:.3f}")
    return mean


if __name__ == "__main__":
    main(sys.argv[1])
