"""Training throughput: whole PPO iterations against env-only stepping, in one run.

    python -m locomanip.bench_train [stage=upper] [iterations=5] [out=train_bench.json] [hydra overrides...]
    python -m locomanip.bench_train stage=upper env.backend=warp device=cuda env.num_envs=4096

Measures, on the stage's default config (Table I network, 24 steps x num_envs per iteration):
- env only: ``G1Env.step_and_maybe_reset`` with random actions (as ``locomanip.bench``);
- PPO collection with the lean loop of ``locomanip.rl.ppo`` (policy + critic inference);
- PPO collection with TorchRL's ``Collector`` (single process) over the same env and policy;
- the PPO update (GAE, epochs x mini-batches of ClipPPOLoss, Adam);
and reports env-steps/s of each and of whole iterations (collection + update).
"""

from __future__ import annotations

import json
import sys
import time

import torch

from locomanip.factory import compose, make_training_env, to_typed
from locomanip.rl.ppo import PPO
from locomanip.transforms import CRITIC_OBS_KEY, POLICY_OBS_KEY


def main(argv: list[str] | None = None) -> dict:
    args = sys.argv[1:] if argv is None else argv
    opts = {"stage": "upper", "iterations": "5", "out": None}
    overrides = []
    for a in args:
        k, _, v = a.partition("=")
        if k in ("iterations", "out"):
            opts[k] = v
        else:
            if k == "stage":
                opts["stage"] = v
            overrides.append(a)
    if not any(o.startswith("stage=") for o in overrides):
        overrides.append(f"stage={opts['stage']}")
    cfg = to_typed(compose(overrides))
    if cfg.algo.torch_threads > 0:
        torch.set_num_threads(cfg.algo.torch_threads)
    from locomanip.sim.device import check_device

    dev = check_device(cfg.device, cfg.env.backend)
    if dev.type != "cpu":
        torch.set_default_device(dev)  # as the trainer does

    def sync():  # CUDA work is asynchronous: wait for it before reading a clock
        if dev.type == "cuda":
            torch.cuda.synchronize(dev)

    iters = int(opts["iterations"])
    env = make_training_env(cfg)
    n, T = env.num_envs, cfg.algo.steps_per_env
    ppo = PPO(env, cfg.algo, cfg.seed, cfg.stage.obs_std_floor)
    ppo.td = env.reset()
    ppo.warm_start_normalizers(ppo.td)

    # env only
    gen = torch.Generator(device=dev).manual_seed(0)
    td = env.reset()
    sync()
    t0 = time.perf_counter()
    for _ in range(T * iters):
        td["action"] = torch.rand(n, ppo.num_actions, generator=gen, device=dev) * 2 - 1
        _, td = env.step_and_maybe_reset(td)
    sync()
    env_sps = T * iters * n / (time.perf_counter() - t0)

    # PPO iterations with the lean loop
    ppo.collect(), ppo.update(ppo.collect()[0])  # warm-up
    col_s = upd_s = 0.0
    for _ in range(iters):
        rollout, c = ppo.collect()
        u = ppo.update(rollout)
        col_s += c["collect_s"]
        upd_s += u["update_s"]
    steps = T * iters * n

    # the same collection through TorchRL's single-process Collector
    from tensordict.nn import TensorDictModule
    from torchrl.collectors import Collector

    class _Policy(torch.nn.Module):
        def forward(self, obs):
            loc, scale = ppo.actor_net(obs)
            return loc + scale * torch.randn(loc.shape, generator=gen, device=loc.device)

    policy = TensorDictModule(_Policy(), in_keys=[POLICY_OBS_KEY], out_keys=["action"])
    collector = Collector(env, policy, frames_per_batch=n * T, total_frames=n * T * (iters + 1))
    it = iter(collector)
    next(it)  # warm-up
    sync()
    t0 = time.perf_counter()
    for _ in range(iters):
        batch = next(it)
        # the lean loop also evaluates the critic; here that is one batched pass afterwards
        with torch.no_grad():
            ppo.critic_net(batch.get(CRITIC_OBS_KEY))
            ppo.critic_net(batch.get(("next", CRITIC_OBS_KEY)))
    sync()
    sync_s = time.perf_counter() - t0
    collector.shutdown()

    result = {
        "stage": cfg.stage.name, "backend": cfg.env.backend, "device": str(dev),
        "gpu": torch.cuda.get_device_name(dev) if dev.type == "cuda" else None, "num_envs": n, "steps_per_env": T, "iterations": iters,
        "actor_hidden": cfg.algo.actor_hidden, "torch_threads": torch.get_num_threads(),
        "env_only_env_steps_per_s": env_sps,
        "collect_env_steps_per_s": steps / col_s,
        "torchrl_collector_env_steps_per_s": steps / sync_s,
        "update_env_steps_per_s": steps / upd_s,
        "train_env_steps_per_s": steps / (col_s + upd_s),
        "collect_fraction": col_s / (col_s + upd_s),
        "seconds_per_iteration": (col_s + upd_s) / iters,
    }  # fmt: skip
    print(f"stage={result['stage']} num_envs={n} steps/iter={n * T} actor={result['actor_hidden']}")
    for k in ("env_only_env_steps_per_s", "collect_env_steps_per_s", "torchrl_collector_env_steps_per_s",
              "update_env_steps_per_s", "train_env_steps_per_s"):  # fmt: skip
        print(f"  {k:<34} {result[k]:>10,.0f}")
    print(f"  collect share of an iteration      {result['collect_fraction']:>10.1%}")
    print(f"  seconds per iteration              {result['seconds_per_iteration']:>10.2f}")
    if opts["out"]:
        with open(opts["out"], "w") as f:
            json.dump(result, f, indent=2)
        print(f"wrote {opts['out']}")
    return result


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.bench_train")
