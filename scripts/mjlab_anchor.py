"""mjlab's G1 flat velocity env on the same GPU and env count, as an anchor for
`locomanip.bench env.backend=warp device=cuda` (run by scripts/gpu_check.sh where mjlab is
installed). mjlab's API moves between versions, so the env config is looked up from its gym
registry entry; the JSON records the version and the settings that differ from ours.

    python scripts/mjlab_anchor.py <num_envs> <out.json>
"""

from __future__ import annotations

import json
import sys
import time

import torch


def main(num_envs: int, out: str) -> None:
    import gymnasium as gym
    import mjlab
    import mjlab.tasks

    task = next(t for t in ("Mjlab-Velocity-Flat-Unitree-G1", "Velocity-Flat-Unitree-G1-v0") if t in gym.registry)
    entry = gym.registry[task].kwargs["env_cfg_entry_point"]
    if isinstance(entry, str):
        mod, _, name = entry.partition(":")
        entry = getattr(__import__(mod, fromlist=[name]), name)
    cfg = entry() if callable(entry) else entry
    cfg.scene.num_envs = num_envs
    env = gym.make(task, cfg=cfg, device="cuda:0")
    base = env.unwrapped
    act_dim = base.action_manager.total_action_dim
    base.reset()
    for _ in range(10):
        base.step(torch.rand(num_envs, act_dim, device="cuda:0") * 2 - 1)
    torch.cuda.synchronize()
    steps = 100
    t0 = time.perf_counter()
    for _ in range(steps):
        base.step(torch.rand(num_envs, act_dim, device="cuda:0") * 2 - 1)
    torch.cuda.synchronize()
    sps = steps * num_envs / (time.perf_counter() - t0)
    result = {
        "mjlab_version": getattr(mjlab, "__version__", "?"), "task": task, "num_envs": num_envs,
        "env_steps_per_s": sps, "gpu": torch.cuda.get_device_name(0),
        "decimation": getattr(cfg, "decimation", None), "physics_dt_s": getattr(cfg.sim.mujoco, "timestep", None)
        if hasattr(getattr(cfg, "sim", None), "mujoco") else None,
        "note": "mjlab: its own G1 model, rewards and terrain; ours: decimation 4 x 5 ms, lower stage with "
                "a frozen upper policy and a force command",
    }  # fmt: skip
    with open(out, "w") as f:
        json.dump(result, f, indent=2)
    print(json.dumps(result))


if __name__ == "__main__":
    main(int(sys.argv[1]), sys.argv[2])
