"""``python -m locomanip.deploy sim2sim scenario=walk ...`` (see ``sim2sim.py``; ``transport=dds``
runs it over DDS), ``python -m locomanip.deploy robot ...`` (the controller on the G1's DDS
interface, ``robot/run.py``), ``python -m locomanip.deploy bridge ...`` (MuJoCo on the same
topics, ``robot/bridge.py``) and
``python -m locomanip.deploy bench [lower=<ref>] [upper=<ref>] [delta=<ref>] [ticks=2000]``: the
per-tick latency of the controller chain (observation building, the ONNX policies, with
``delta`` the goal composition F and the heading -> torso conversion, the targets), as p50 /
p99 in ms against the 20 ms budget of 50 Hz."""

from __future__ import annotations

import json
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from locomanip.config.domain import choice, num


@dataclass
class BenchArgs:
    lower: str = "pretrained:lower"
    upper: str = "pretrained:upper"
    delta: str | None = None
    ticks: int = num(2000, ge=1)
    out: str = "exported"


@dataclass
class Sim2simArgs:
    scenario: str = choice("walk", ("walk", "stand", "squat", "cart_push", "cart_pull"))
    lower: str | None = None  # default pretrained:lower (the delta's own with delta=, lower_squat for squat)
    upper: str | None = None  # default pretrained:upper
    delta: str | None = None
    duration_s: float = num(20.0, gt=0.0)
    out: str | None = None
    train_side: bool = True
    grip: str = choice("slide", ("slide", "weld"))  # the cart scenarios (robot/cart.py)
    seed: int = num(0, ge=0)  # > 0: the start and the pushes drawn from it (sim2sim.StartAndPushes)
    transport: str = choice("local", ("local", "dds"))  # dds: also over DDS, bridge + robot controller (run_dds)
    latency_ms: float | None = None  # transport=dds: the bridge delays every command this long
    drop: float | None = None  # transport=dds: the bridge loses this share of messages
    noise: bool | None = None  # transport=dds: encoder and IMU noise on the bridge
    torso: str = choice("estimate", ("estimate", "sim"))  # transport=dds: the torso pose the controller reads
    stale_periods: float | None = None  # transport=dds: the controller damps after this many periods without LowState (robot's default: 2)
    rerun3d: bool = True  # the robot in 3D in sim2sim.rrd (log/robot3d.py)


def bench(args: dict) -> dict:
    from locomanip.deploy.controller import Commands, Controller, RobotState
    from locomanip.export import as_onnx

    tmp = Path(args.get("out", "exported"))
    paths = {}
    for name in ("lower", "upper", "delta"):
        paths[name] = as_onnx(args.get(name, None if name == "delta" else f"pretrained:{name}"), tmp)
    c = Controller(lower=paths["lower"], upper=paths["upper"], delta=paths["delta"])
    rng = np.random.default_rng(0)
    n = len(c.joint_names)
    ticks = int(args.get("ticks", 2000))
    times, damped = [], 0
    for k in range(ticks + 100):
        # states near the default pose (the safety checks would damp a random pose beyond a joint's range)
        q = (c.default + rng.normal(0, 0.1, n)).clip(c.joint_range[:, 0], c.joint_range[:, 1]).astype(np.float32)
        state = RobotState(q, rng.normal(0, 0.5, n).astype(np.float32), np.array([1, 0, 0, 0], np.float32),
                           rng.normal(0, 0.2, 3).astype(np.float32), torso_pos_w=np.array([0, 0, 1.05], np.float32),
                           torso_quat_w=np.array([1, 0, 0, 0], np.float32),
                           hand_pos_torso=np.array([[0.3, 0.2, 0.1], [0.3, -0.2, 0.1]], np.float32),
                           hand_quat_torso=np.array([[1, 0, 0, 0]] * 2, np.float32))  # fmt: skip
        cmd = Commands(lin_vel_x=0.5, ang_vel_z=0.1, force_n=20.0)
        t0 = time.perf_counter()
        out = c.step(state, cmd)
        if k >= 100:  # warm-up ticks left out
            times.append((time.perf_counter() - t0) * 1e3)
            damped += not out.status.ok
    if damped:
        raise RuntimeError(f"deploy bench: {damped} of {ticks} ticks damped ({c.last_status}); the timing would "
                           "measure the damping command, not the chain")  # fmt: skip
    t = np.asarray(times)
    result = {"ticks": ticks, "p50_ms": float(np.percentile(t, 50)), "p99_ms": float(np.percentile(t, 99)),
              "max_ms": float(t.max()), "budget_ms": 1e3 / c.rate_hz, "cpu": platform.processor() or platform.machine(),
              "lower": paths["lower"], "upper": paths["upper"], "delta": paths["delta"]}  # fmt: skip
    chain = "delta + F + upper + lower" if paths["delta"] else "upper + lower"
    print(f"controller tick (obs + {chain} ONNX + targets) over {ticks} ticks: p50 {result['p50_ms']:.3f} ms, "
          f"p99 {result['p99_ms']:.3f} ms, max {result['max_ms']:.3f} ms (budget {result['budget_ms']:.0f} ms)")  # fmt: skip
    print(json.dumps(result))
    return result


def main(argv: list[str] | None = None):
    from locomanip import cli_args

    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in ("sim2sim", "bench", "bridge", "robot"):
        raise ValueError("deploy: usage: python -m locomanip.deploy sim2sim|bench|bridge|robot [key=value ...]")
    if argv[0] == "bridge":  # MuJoCo on the G1's DDS topics (deploy/robot/bridge.py)
        from locomanip.deploy.robot import bridge

        return bridge.run(cli_args.parse("deploy bridge", bridge.BridgeArgs, argv[1:]))
    if argv[0] == "robot":  # the controller on the G1's DDS interface (deploy/robot/run.py)
        from locomanip.deploy.robot import run as robot

        return robot.run(cli_args.parse("deploy robot", robot.RobotArgs, argv[1:]))
    schema = BenchArgs if argv[0] == "bench" else Sim2simArgs
    args = cli_args.given(cli_args.parse(f"deploy {argv[0]}", schema, argv[1:]))
    _check_stages(args)
    if argv[0] == "bench":
        return bench(args)
    from locomanip.deploy.sim2sim import main as sim2sim

    return sim2sim(args)


def _check_stages(args: dict) -> None:
    """lower=, upper=, delta= each a checkpoint of that stage (ONNX files: the controller checks)."""
    from locomanip.rl import checkpoint as ckpt_io

    for key in ("lower", "upper", "delta"):
        if args.get(key) and not str(args[key]).endswith(".onnx"):
            ckpt_io.require_stage(args[key], key, key)


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.deploy")
