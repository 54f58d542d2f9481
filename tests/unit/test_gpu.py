"""CUDA checks (marker ``gpu``; deselected by default, run by scripts/gpu_check.sh on a GPU):
the warp backend on a CUDA device, the env and trainer on ``device=cuda``."""

from __future__ import annotations

import math

import pytest
import torch

pytestmark = pytest.mark.gpu

cuda = pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")


@cuda
def test_warp_on_cuda_steps_like_mjbatch():
    pytest.importorskip("mujoco_warp")
    from locomanip.robot.model import build_model
    from locomanip.sim.mjbatch_sim import MjBatchSim
    from locomanip.sim.warp_sim import WarpSim

    model, _ = build_model("floating")
    a, b = MjBatchSim(model, 8, 4, 1), WarpSim(model, 8, 4, "cuda:0")
    assert b.field("qpos").is_cuda
    a.step()
    ctrl0 = a.field("ctrl").clone()
    errs = []
    for s in range(20):
        b.set_state(a.get_state())
        ctrl = ctrl0 + 0.05 * math.sin(s * 0.3)
        a.field("ctrl")[:] = ctrl
        b.field("ctrl")[:] = ctrl.to(b.field("ctrl"))
        a.step()
        b.step()  # from the second step on, a CUDA graph replay
        errs.append((a.field("qpos").float() - b.field("qpos").cpu()).abs().max().item())
    errs.sort()
    assert errs[len(errs) // 2] < 2e-5, errs


@cuda
def test_env_tensors_live_on_the_gpu():
    pytest.importorskip("mujoco_warp")
    from locomanip import make_env

    torch.set_default_device("cuda")
    try:
        env = make_env("lower", 64, env__backend="warp", device="cuda")
        td = env.rand_step(env.reset())
        assert td["next", "joint_pos_rel"].is_cuda
        assert env.device.type == "cuda"
    finally:
        torch.set_default_device("cpu")


@cuda
@pytest.mark.parametrize("stage", ["upper", "lower"])
def test_smoke_training_on_cuda_and_the_checkpoint_loads_on_cpu(tmp_path, stage):
    pytest.importorskip("mujoco_warp")
    from locomanip.factory import train
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.rl.policy import load_actor
    from tests.helpers import smoke_cfg

    cfg = smoke_cfg(tmp_path, "env.backend=warp", "device=cuda", stage=stage)
    try:
        run = train(cfg)
    finally:
        torch.set_default_device("cpu")
    ckpt = ckpt_io.load(str(run))
    assert ckpt["iteration"] == 2
    actor = load_actor(str(run))
    obs = torch.zeros(1, sum(actor.obs_dims))
    assert torch.isfinite(actor.net(obs)[0]).all()
