"""The reliability probes of docs/reliability.md, run as a user and an adversarial file would:
each prints ok or FAIL with what happened; the last line counts them.

    python scripts/reliability_probes.py [fast=true]   # fast: skip the two-trainings probe (~40 s)
"""

from __future__ import annotations

import dataclasses
import errno
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import torch

from locomanip.factory import compose, to_typed
from locomanip.rl import checkpoint as ckpt_io

RESULTS: list[tuple[str, bool, str]] = []


def probe(name):
    def wrap(fn):
        try:
            ok, what = fn()
        except Exception as exc:  # a probe that crashes is a probe handled badly
            ok, what = False, f"{type(exc).__name__}: {exc}"
        RESULTS.append((name, bool(ok), " ".join(str(what).split())[:160]))
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {RESULTS[-1][2]}")
        return fn

    return wrap


def refused(fn, *match) -> tuple[bool, str]:
    try:
        fn()
    except (Exception, SystemExit) as exc:  # noqa: BLE001 (a refusal may be a SystemExit)
        msg = " ".join(str(exc).split())
        return all(m in msg for m in match) and "\n" not in str(exc).strip(), msg
    return False, "accepted"


def main(fast: bool) -> int:
    tmp = Path(tempfile.mkdtemp(prefix="probes_"))
    from locomanip.deploy import Commands, Controller, RobotState
    from locomanip.export import export

    for ref in ("pretrained:upper", "pretrained:lower", "pretrained:delta"):
        export(ref, tmp / "exp")
    chain = Controller(lower=tmp / "exp" / "lower.onnx", upper=tmp / "exp" / "upper.onnx", delta=tmp / "exp" / "delta.onnx")

    def state(**kw):
        base = dict(joint_pos=chain.default.astype(np.float32), joint_vel=np.zeros(29, np.float32),
                    imu_quat_wxyz=np.array([1.0, 0, 0, 0]), imu_gyro=np.zeros(3), torso_pos_w=np.array([0, 0, 1.05]),
                    torso_quat_w=np.array([1.0, 0, 0, 0]), hand_pos_torso=np.array([[0.3, 0.2, 0.1], [0.3, -0.2, 0.1]]),
                    hand_quat_torso=np.array([[1.0, 0, 0, 0]] * 2))  # fmt: skip
        base.update(kw)
        return RobotState(**base)

    def tick(s, c=None):
        chain.reset()
        out = chain.step(s, c or Commands(lin_vel_x=0.5))
        clean = chain.step(state(), Commands(lin_vel_x=0.5))
        finite = all(np.isfinite(a).all() for a in (out.q_des, out.kp, out.kd, clean.q_des))
        return finite and clean.status.ok, str(out.status)

    q = chain.default.copy()
    q[3] = np.nan
    probe("controller: NaN joint position")(lambda: tick(state(joint_pos=q)))
    probe("controller: NaN IMU quaternion")(lambda: tick(state(imu_quat_wxyz=np.array([np.nan, 0, 0, 1.0]))))
    probe("controller: NaN gyro")(lambda: tick(state(imu_gyro=np.array([0, np.nan, 0]))))
    probe("controller: NaN velocity command")(lambda: tick(state(), Commands(lin_vel_x=float("nan"))))
    probe("controller: zero quaternion (dead IMU)")(lambda: (lambda r: (r[0] and "imu_quat" in r[1], r[1]))(
        tick(state(imu_quat_wxyz=np.zeros(4)))))
    probe("controller: infinite joint velocity")(lambda: tick(state(joint_vel=np.full(29, np.inf))))
    probe("controller: huge joint velocity")(lambda: (lambda r: (r[0] and "damp" in r[1], r[1]))(
        tick(state(joint_vel=np.full(29, 1e4)))))
    probe("controller: huge command is clamped")(lambda: (lambda r: (r[0] and "clamped" in r[1], r[1]))(
        tick(state(), Commands(lin_vel_x=1e6))))

    def training_dirs():
        folder = tmp / "runs" / "same"
        cmd = [sys.executable, "-m", "locomanip.train", "stage=upper", "smoke=true", "logger.progress=false",
               "logger.rerun.enabled=false", f"hydra.run.dir={folder}"]  # fmt: skip
        env = dict(os.environ, WANDB_MODE="disabled")
        ps = [subprocess.Popen(cmd, cwd=tmp, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
              for _ in range(2)]  # fmt: skip
        outs = [p.communicate()[0] for p in ps]
        dirs = sorted(ln.split("run dir: ")[1] for o in outs for ln in o.splitlines() if "run dir: " in ln)
        return dirs == [str(folder), f"{folder}_2"], dirs

    if not fast:
        probe("train: two runs in the same second")(training_dirs)

    def secret():
        os.environ["PROBE_SECRET"] = "hunter2"
        ckpt_io.save_atomic({"format": 2, "stage": "upper", "config_yaml": "x: ${oc.env:PROBE_SECRET}\n"}, tmp / "s.pt")
        ok, msg = refused(lambda: ckpt_io.load(str(tmp / "s.pt")), "interpolation")
        return ok and "hunter2" not in msg, msg

    probe("checkpoint: ${oc.env:SECRET} in its config")(secret)
    bad = [("env.action_clip=-1",), ("algo.clip_eps=-1",), ("algo.gamma=1.5",), ("algo.lam=-0.5",),
           ("stage=lower", "stage.force.cap_n=-1"), ("stage=lower", "stage.force.step_n=-2"),
           ("stage=lower", "stage.velocity.rest_prob=1.5"), ("stage=lower", "stage.velocity.lin_vel_x=[1,-1]"),
           ("iterations=-1",), ("env.decimation=100000",), ("algo.epochs=0",), ("algo.minibatches=0",),
           ("algo.steps_per_env=0",), ("algo.minibatches=1000000",)]  # fmt: skip
    for args in bad:
        key = args[-1].split("=")[0]
        probe(f"config: {' '.join(args)}")(lambda a=args, k=key: refused(lambda: to_typed(compose(list(a))), k, "must be"))
    from locomanip import scenario
    from locomanip.deploy.__main__ import main as deploy
    from locomanip.export import main as export_main

    probe("scenario: negative duration")(lambda: refused(lambda: scenario.main(["walk", "duration_s=-5"]), "duration_s"))
    probe("scenario: unknown key (a typo)")(lambda: refused(lambda: scenario.main(["walk", "duraton_s=5"]), "unknown keys"))
    probe("export: pretrained:upper without '='")(lambda: refused(lambda: export_main(["pretrained:upper"]), "did you mean"))
    probe("scenario: wrong-stage delta=")(lambda: refused(lambda: scenario.main(["walk", "delta=pretrained:upper"]), "takes a delta"))
    probe("sim2sim: wrong-stage lower=")(lambda: refused(lambda: deploy(["sim2sim", "lower=pretrained:delta"]), "takes a lower"))

    def disk_full():
        real = torch.save

        def full(obj, f):
            raise OSError(errno.ENOSPC, "No space left on device")

        ckpt_io.save_atomic({"format": 2}, tmp / "d" / "last.pt")
        torch.save = full
        try:
            return refused(lambda: ckpt_io.save_atomic({"format": 2}, tmp / "d" / "last.pt"), "no space left", "last good")
        finally:
            torch.save = real

    probe("checkpoint: disk full during a save")(disk_full)
    ck = ckpt_io.load("pretrained:upper")
    ck.pop("path")
    w = next(k for k in ck["ppo"]["actor"] if k.endswith("weight"))
    ck["ppo"]["actor"][w][:] = float("nan")
    ckpt_io.save_atomic(ck, tmp / "nan.pt")
    probe("eval/export: all-NaN actor (export)")(lambda: refused(lambda: export(str(tmp / "nan.pt"), tmp / "x"), "not finite"))
    probe("eval/export: all-NaN actor (eval)")(lambda: refused(
        lambda: __import__("locomanip.eval", fromlist=["main"]).main(
            ["stage=upper", f"checkpoint={tmp / 'nan.pt'}", "eval.num_goals=2", f"run_dir={tmp / 'ev'}"]), "not finite"))

    def flipped():
        raw = torch.load(ckpt_io.resolve("pretrained:upper"), weights_only=True)
        t = raw["ppo"]["actor"][w]
        t.view(torch.int32)[0, 0] ^= 1
        torch.save(raw, tmp / "flip.pt")
        return refused(lambda: ckpt_io.load(str(tmp / "flip.pt")), "damaged")

    probe("checkpoint: one flipped bit")(flipped)
    probe("pretrained: ../ path")(lambda: refused(lambda: ckpt_io.load("pretrained:../pretrained/upper"), "plain name"))
    probe("upgrade: without --trust")(lambda: refused(lambda: ckpt_io.main(["upgrade", str(tmp / "s.pt")]), "--trust"))
    good = sum(ok for _, ok, _ in RESULTS)
    print(f"{good} of {len(RESULTS)} probes handled well")
    return 0 if good == len(RESULTS) else 1


if __name__ == "__main__":
    args = dict(a.split("=", 1) for a in sys.argv[1:])
    sys.exit(main(args.get("fast", "false") == "true"))
