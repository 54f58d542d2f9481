"""Bad input to any CLI prints one line (the traceback only with HYDRA_FULL_ERROR=1)."""

import os
import subprocess
import sys

import pytest
import torch


def _run(module, *args, cwd, full=False):
    env = dict(os.environ, WANDB_MODE="disabled")
    env.pop("HYDRA_FULL_ERROR", None)
    if full:
        env["HYDRA_FULL_ERROR"] = "1"
    return subprocess.run([sys.executable, "-m", module, *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)  # fmt: skip


@pytest.mark.parametrize(
    "module,args,expect",
    [
        ("locomanip.eval", ["stage=upper", "checkpoint=nowhere.pt"], "does not exist"),
        ("locomanip.eval", ["stage=upper", "checkpoint=garbage.pt"], "could not be read"),
        ("locomanip.train", ["stage=upper", "algo.nope=1"], "Key 'nope' not in 'PPOConfig'"),
        ("locomanip.train", ["stage=upper", "env.num_envs=0"], "env.num_envs=0: must be a finite number >= 1"),
        ("locomanip.ship", ["nowhere"], "does not exist"),
        # an observation the configuration does not produce: named before training, not in TorchRL's reset
        ("locomanip.train", ["stage=lower", "smoke=true", "stage.force.enabled=false"],
         "stage.policy_obs names 'force_command', which this configuration does not provide (force_command needs stage.force.enabled=true)"),
    ],
)
def test_bad_input_prints_one_line(tmp_path, module, args, expect):
    (tmp_path / "garbage.pt").write_bytes(b"not a checkpoint")
    out = _run(module, *args, cwd=tmp_path)
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert out.returncode == 2, out.stderr
    assert len(lines) == 1 and expect in lines[0] and lines[0].startswith(f"{module}: error: "), out.stderr


def test_full_error_keeps_the_traceback(tmp_path):
    out = _run("locomanip.eval", "stage=upper", "checkpoint=nowhere.pt", cwd=tmp_path, full=True)
    assert out.returncode != 0 and "Traceback" in out.stderr and "CheckpointError" in out.stderr


def test_device_errors_name_the_key_and_the_choices():
    from locomanip.sim.device import check_device

    with pytest.raises(ValueError, match=r"device='gpu'; allowed: cpu, cuda"):
        check_device("gpu", "mjbatch")
    with pytest.raises(ValueError, match=r"needs env.backend=warp"):
        check_device("cuda", "mjbatch")
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match=r"torch sees no CUDA device"):
            check_device("cuda", "warp")
    assert check_device("cpu", "warp").type == "cpu"


def test_unknown_backend_fails_at_compose_time():
    from locomanip.factory import compose, to_typed

    with pytest.raises(Exception, match=r"env.backend.*'physx'.*mjbatch.*warp"):
        to_typed(compose(["stage=upper", "env.backend=physx"]))
