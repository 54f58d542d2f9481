"""Throughput benchmark: the TorchRL env against raw batched MuJoCo stepping, in one run.

    python -m locomanip.bench [out=bench.json] [stage=whole_body] [num_envs=64,256,1024]
                              [seconds=3] [threads=0] [env.backend=mjbatch|warp] [device=cpu|cuda]

For each num_envs, on the same model and thread count, it measures
(a) raw: ``decimation`` mj_step calls per env with constant controls (mjbatch, the ceiling);
(b) env: ``G1Env.step_and_maybe_reset`` with uniform random actions in [-1, 1], so actions,
    observations, rewards, terminations and partial resets are all included;
(c) raw moving: mjbatch with fresh random PD targets each call and no env, the physics cost
    of the env's motion without any env code;
and prints a table and writes JSON with ``raw_env_steps_per_s``, ``env_steps_per_s`` and
``ratio`` = env / raw per num_envs. An env step is one 50 Hz policy step of one env.

With ``env.backend=warp`` the raw baseline is mujoco-warp's own stepping of the same model
(``WarpSim.advance``: the ``decimation`` ``mjw.step`` calls, a CUDA graph on a GPU), and every
timing waits for the device to finish.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import sys
import time

import torch

from locomanip.factory import compose, make_env_from_config, to_typed
from locomanip.sim.mjbatch_sim import MjBatchSim

ROUNDS = 5
KEYS = ("out", "stage", "num_envs", "seconds", "threads", "backend", "device")


def _parse(argv: list[str]) -> dict[str, str]:
    out = {}
    for arg in argv:
        if "=" not in arg:
            raise SystemExit(f"bench: argument {arg!r} is not key=value; keys: {', '.join(KEYS)}")
        k, v = arg.split("=", 1)
        k = {"env.backend": "backend"}.get(k, k)
        if k not in KEYS:
            raise SystemExit(f"bench: unknown key {k!r}; allowed: {', '.join(KEYS)}")
        out[k] = v
    return out


_SYNC = [lambda: None]  # waits for the device (CUDA) before a clock is read


def _rate(fn, calls: int) -> float:
    _SYNC[0]()
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    _SYNC[0]()
    return calls / (time.perf_counter() - t0)


def _raw_sim(env, num_envs: int, threads: int):
    """A bare simulation of the env's model on the env's backend, and its raw step."""
    if env.backend == "warp":
        from locomanip.sim.warp_sim import WarpSim

        raw = WarpSim(env.model, num_envs, env.sim.decimation, str(env.sim.wp_device))
        return raw, raw.advance
    raw = MjBatchSim(env.model, num_envs, env.sim.decimation, threads)
    return raw, lambda: raw._batch.step(nstep=raw.decimation)


def bench_one(stage: str, num_envs: int, seconds: float, threads: int, backend: str = "mjbatch",
              device: str = "cpu") -> dict:
    cfg = to_typed(compose([f"stage={stage}", f"env.num_envs={num_envs}", f"env.num_threads={threads}",
                            f"env.backend={backend}", f"device={device}"]))  # fmt: skip
    env = make_env_from_config(cfg)
    if env.backend == "warp":
        _SYNC[0] = env.sim.synchronize
    # (a) raw stepping of the same model with the same threads and decimation
    raw, raw_step = _raw_sim(env, num_envs, threads)
    raw.field("ctrl")[:] = torch.as_tensor(env.info.default_joint_pos).to(raw.field("ctrl"))
    gen = torch.Generator(device=env.device).manual_seed(0)
    state = {"td": env.reset()}
    # time spent inside the physics call of the env, to split env cost into physics + overhead
    physics_s = [0.0]
    sim_step = env.sim.step

    def timed_sim_step():
        t0 = time.perf_counter()
        out = sim_step()
        physics_s[0] += time.perf_counter() - t0
        return out

    env.sim.step = timed_sim_step

    # (c) raw stepping with the env's kind of motion: fresh random PD targets every call.
    # Moving robots cost the constraint solver more iterations than standing ones, so this
    # separates physics workload from env overhead.
    raw_moving, moving_advance = _raw_sim(env, num_envs, threads)
    ctrl_moving = raw_moving.field("ctrl")
    default = torch.as_tensor(env.info.default_joint_pos).to(ctrl_moving)
    idx = env.action_ctrl_idx.to(ctrl_moving.device)

    def raw_moving_step():
        a = torch.rand(num_envs, env.num_actions, generator=gen, device=env.device) * 2 - 1
        ctrl_moving[:, idx] = (default[idx] + env.action_scale * a.to(ctrl_moving)).to(ctrl_moving)
        moving_advance()

    def env_step():
        td = state["td"]
        td["action"] = torch.rand(num_envs, env.num_actions, generator=gen, device=env.device) * 2 - 1
        _, state["td"] = env.step_and_maybe_reset(td)

    # calibrate a call count, then interleave the two measurements in rounds so that machine
    # load drifts hit both alike; report the median round of each
    for _ in range(3):
        raw_step(), env_step(), raw_moving_step()
    calls = max(3, int(seconds / ROUNDS * _rate(env_step, 3)))
    raw_rates, env_rates, moving_rates = [], [], []
    physics_s[0] = 0.0
    for _ in range(ROUNDS):
        raw_rates.append(_rate(raw_step, calls))
        env_rates.append(_rate(env_step, calls))
        moving_rates.append(_rate(raw_moving_step, calls))
    moving_sps = statistics.median(moving_rates) * num_envs
    env_total_s = sum(calls / r for r in env_rates)
    raw_sps = statistics.median(raw_rates) * num_envs
    env_sps = statistics.median(env_rates) * num_envs
    return {
        "num_envs": num_envs,
        "raw_env_steps_per_s": raw_sps,
        "env_steps_per_s": env_sps,
        "ratio": env_sps / raw_sps,
        "raw_moving_env_steps_per_s": moving_sps,
        "ratio_vs_moving": env_sps / moving_sps,
        "physics_steps_per_s": raw_sps * env.sim.decimation,
        # share of the env's wall time spent outside the physics call (Python, torch, resets)
        "env_overhead_fraction": 1.0 - physics_s[0] / env_total_s,
        "threads": env.sim.num_threads,
        "backend": env.backend,
        "device": str(env.device),
    }


def main(argv: list[str] | None = None) -> list[dict]:
    args = _parse(sys.argv[1:] if argv is None else argv)
    stage = args.get("stage", "whole_body")
    sizes = [int(x) for x in args.get("num_envs", "64,256,1024").split(",")]
    seconds = float(args.get("seconds", "3"))
    threads = int(args.get("threads", "0"))
    backend, device = args.get("backend", "mjbatch"), args.get("device", "cpu")
    from locomanip.sim.device import check_device

    dev = check_device(device, backend)  # a clear error before any work
    if dev.type != "cpu":
        torch.set_default_device(dev)
    rows = [bench_one(stage, n, seconds, threads, backend, device) for n in sizes]
    gpu = torch.cuda.get_device_name(dev) if dev.type == "cuda" else "none"
    print(f"stage={stage}  backend={backend}  device={device}  gpu={gpu}  "
          f"cpu={platform.processor() or platform.machine()}  cores={os.cpu_count()}")
    print(f"{'num_envs':>9} {'threads':>7} {'raw env-steps/s':>16} {'env env-steps/s':>16} {'ratio':>6} {'raw moving':>11} {'ratio mv':>8} {'overhead':>8}")
    for r in rows:
        print(
            f"{r['num_envs']:>9} {r['threads']:>7} {r['raw_env_steps_per_s']:>16,.0f} "
            f"{r['env_steps_per_s']:>16,.0f} {r['ratio']:>6.3f} "
            f"{r['raw_moving_env_steps_per_s']:>11,.0f} {r['ratio_vs_moving']:>8.3f} {r['env_overhead_fraction']:>8.1%}"
        )
    out = args.get("out")
    if out:
        meta = {"stage": stage, "cores": os.cpu_count(), "torch": torch.__version__, "machine": platform.machine(),
                "backend": backend, "device": device, "gpu": gpu}  # fmt: skip
        with open(out, "w") as f:
            json.dump({"meta": meta, "results": rows}, f, indent=2)
        print(f"wrote {out}")
    return rows


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.bench")
