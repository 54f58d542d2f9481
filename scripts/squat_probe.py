"""Does a height-commanded lower policy follow h*? Pelvis height per pinned h* (docs/results.md).

    python scripts/squat_probe.py <lower run or checkpoint>

Eight envs on the nominal model at v* = 0 and f* = 0, h* pinned to 0.68 ... 0.80 m; prints the
pelvis height averaged over the last 3 of 6 s.
"""
import sys

import torch
import locomanip.scenario as sc
from locomanip.rl.policy import load_actor
from locomanip.transforms import POLICY_OBS_KEY
ref = sys.argv[1]
cfg, ckpt, make = sc._env(ref, [])
cfg.env.num_envs = 8
env = make(cfg, seed=0); base = env.base_env
base.task.command("velocity").fixed = (0.0, 0.0)
fc = next((t for t in env.transform.transforms if hasattr(t, "rule")), None)
if fc is not None: fc.rule.fixed = (0.0, 1.0)
hc = base.task.command("height")
actor = load_actor(ckpt)
td = env.reset()
hs = torch.tensor([0.68, 0.70, 0.72, 0.74, 0.76, 0.78, 0.80, 0.68])
hc.height_m[:] = hs
hc.period_steps = 10**9
acc = []
with torch.no_grad():
    for k in range(300):
        hc.height_m[:] = hs
        td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
        td = env.step(td)["next"]
        if k > 150: acc.append(base.state.root_pos_w[:, 2].clone())
h = torch.stack(acc).mean(0)
for a, b in zip(hs.tolist(), h.tolist()): print(f"h* {a:.2f} -> pelvis {b:.3f}")
