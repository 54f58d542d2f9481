"""Smoke tier: every stage trains for a few iterations and leaves a usable run folder."""

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from locomanip.factory import train
from locomanip.log.metrics import read_metrics
from locomanip.rl import checkpoint as ckpt_io
from locomanip.stages import STAGES
from tests.helpers import smoke_cfg

pytestmark = pytest.mark.smoke
REPO = Path(__file__).resolve().parents[2]


def _check_run_folder(run: Path, iterations: int) -> None:
    ckpt = ckpt_io.load(str(run))
    assert ckpt["iteration"] == iterations - 1
    rows = read_metrics(run / "metrics.jsonl")
    assert [r["iteration"] for r in rows] == list(range(iterations))
    for r in rows:
        assert all(math.isfinite(v) for v in r.values() if isinstance(v, (int, float)))
    rrd = list(run.rglob("*.rrd"))
    assert rrd and all(f.stat().st_size > 0 for f in rrd)
    assert (run / "config.yaml").is_file() and (run / "train.log").is_file()


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_every_stage_trains_in_smoke_mode(tmp_path, stage):
    run = train(smoke_cfg(tmp_path, stage=stage))
    _check_run_folder(run, 3)


def _cli(*args, cwd):
    env = dict(os.environ, WANDB_MODE="disabled", PYTHONUNBUFFERED="1")
    out = subprocess.run(
        [sys.executable, "-m", "locomanip.train", *args], cwd=cwd, env=env,
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout.strip().splitlines()


def test_cli_run_resume_and_multirun(tmp_path):
    lines = _cli("stage=whole_body", "smoke=true", "iterations=2", cwd=tmp_path)
    assert lines[-1].startswith("run dir: ")
    run = Path(lines[-1].removeprefix("run dir: "))
    assert run.parent == tmp_path / "runs" / "whole_body"
    assert "stage-whole_body" in run.name and "iterations-2" in run.name
    _check_run_folder(run, 2)

    lines = _cli("stage=whole_body", "smoke=true", "iterations=3", f"resume={run}", cwd=tmp_path)
    assert Path(lines[-1].removeprefix("run dir: ")) == run
    _check_run_folder(run, 3)

    lines = _cli("-m", "stage=whole_body", "smoke=true", "iterations=1", "seed=0,1", cwd=tmp_path)
    runs = [Path(line.removeprefix("run dir: ")) for line in lines if line.startswith("run dir: ")]
    assert [r.name.split("+")[1] for r in runs] == ["seed-0", "seed-1"]
    assert runs[0].parent == runs[1].parent and runs[0].parent.name.startswith("multirun_")
    for r in runs:
        _check_run_folder(r, 1)


@pytest.mark.parametrize("launcher", ["local_parallel", "slurm", "slurm_ddp"])
def test_sweep_launcher_configs_compose(tmp_path, launcher):
    lines = _cli(f"hydra/launcher={launcher}", "stage=whole_body", "--cfg", "hydra", cwd=tmp_path)
    text = "\n".join(lines)
    assert ("JoblibLauncher" if launcher == "local_parallel" else "SlurmLauncher") in text


def test_upper_resume_equals_uninterrupted(tmp_path):
    """The upper stage carries randomised model parameters, pushes and a schedule: all must
    survive a resume bit for bit."""
    from tests.helpers import metrics_without_timing

    full = train(smoke_cfg(tmp_path / "full", "iterations=4", stage="upper"))
    part = train(smoke_cfg(tmp_path / "part", "iterations=2", stage="upper"))
    resumed = train(smoke_cfg(tmp_path / "part", "iterations=4", f"resume={part}", stage="upper"))
    assert metrics_without_timing(resumed) == metrics_without_timing(full)


def test_a_committed_run_with_a_compressed_log_resumes(tmp_path):
    """A run kept as the repository keeps it (config, ``metrics.jsonl.gz``, one checkpoint)
    resumes, and its log reads on as if it had never been compressed."""
    import gzip
    import shutil

    from tests.helpers import metrics_without_timing

    full = train(smoke_cfg(tmp_path / "full", "iterations=4", stage="upper"))
    part = train(smoke_cfg(tmp_path / "part", "iterations=2", stage="upper"))
    log = Path(part) / "metrics.jsonl"
    with open(log, "rb") as src, gzip.open(str(log) + ".gz", "wb") as dst:
        shutil.copyfileobj(src, dst)
    log.unlink()
    from locomanip.log.metrics import read_metrics

    assert [r["iteration"] for r in read_metrics(log)] == [0, 1]  # read from the .gz
    resumed = train(smoke_cfg(tmp_path / "part", "iterations=4", f"resume={part}", stage="upper"))
    assert metrics_without_timing(resumed) == metrics_without_timing(full)


def test_a_branch_records_its_parent_and_holds_only_its_own_iterations(tmp_path):
    """``resume=<run> run_dir=<new>`` branches: the new folder records ``parent: <run>@<it>``
    and logs only its own iterations (no copy of the parent's log), the lineage reads on as
    one uninterrupted run, and continuing the branch keeps its parent."""
    from omegaconf import OmegaConf

    from locomanip.log.metrics import read_lineage
    from tests.helpers import TIMING_KEYS, metrics_without_timing

    full = train(smoke_cfg(tmp_path / "full", "iterations=4", stage="upper"))
    part = train(smoke_cfg(tmp_path / "part", "iterations=2", stage="upper"))
    branch = train(smoke_cfg(tmp_path / "branch", "iterations=3", f"resume={part}", stage="upper"))
    assert OmegaConf.load(branch / "config.yaml").parent == f"{part}@1"
    assert [r["iteration"] for r in read_metrics(branch / "metrics.jsonl")] == [2]
    assert [r["iteration"] for r in read_metrics(part / "metrics.jsonl")] == [0, 1]  # the parent is untouched

    branch = train(smoke_cfg(tmp_path / "branch", "iterations=4", f"resume={branch}", stage="upper"))
    assert OmegaConf.load(branch / "config.yaml").parent == f"{part}@1"  # continued, not re-parented
    lineage = [{k: v for k, v in r.items() if k not in TIMING_KEYS} for r in read_lineage(branch)]
    assert lineage == metrics_without_timing(full)


def test_finish_leaves_the_committed_shape_and_it_still_evaluates_and_resumes(tmp_path):
    """``python -m locomanip.ship finish`` keeps config, compressed log and one checkpoint:
    stripped (loadable, no optimiser) or, with --resumable, the whole last.pt that resumes."""
    from locomanip import ship
    from tests.helpers import metrics_without_timing

    done = train(smoke_cfg(tmp_path / "done", "iterations=2", stage="upper"))
    ship.main(["finish", str(done)])
    assert sorted(p.name for p in done.iterdir()) == ["config.yaml", "metrics.jsonl.gz", "policy.pt"]
    ckpt = ckpt_io.load(str(done))
    assert ckpt["path"].endswith("policy.pt") and "optimizer" not in str(ckpt["ppo"].keys()) and "env" not in ckpt
    assert [r["iteration"] for r in read_metrics(done / "metrics.jsonl")] == [0, 1]
    with pytest.raises(SystemExit, match="no checkpoints/last.pt to keep"):  # a stripped run cannot be made resumable
        ship.main(["finish", str(done), "--resumable"])
    assert (done / "policy.pt").is_file()

    full = train(smoke_cfg(tmp_path / "full", "iterations=3", stage="upper"))
    part = train(smoke_cfg(tmp_path / "part", "iterations=2", stage="upper"))
    whole = ckpt_io.load(str(part / "checkpoints" / "last.pt"))
    ship.main(["finish", str(part), "--resumable"])
    assert sorted(p.relative_to(part).as_posix() for p in part.rglob("*")) == [
        "checkpoints", "checkpoints/last.pt.gz", "config.yaml", "metrics.jsonl.gz"]
    packed = ckpt_io.load(str(part))  # the folder resolves to the compressed checkpoint, whole
    assert packed["path"].endswith("last.pt.gz") and packed[ckpt_io.HASH_KEY] == whole[ckpt_io.HASH_KEY]
    resumed = train(smoke_cfg(tmp_path / "part", "iterations=3", f"resume={part}", stage="upper"))
    assert metrics_without_timing(resumed) == metrics_without_timing(full)
    assert ckpt_io.load(str(part))["path"].endswith("checkpoints/last.pt")  # the resume's own checkpoint wins
    ship.main(["finish", str(part), "--resumable"])  # and becomes the committed one
    assert ckpt_io.load(str(part))["iteration"] == 2 and not (part / "checkpoints" / "last.pt").exists()


def test_finish_refuses_a_folder_a_training_holds(tmp_path):
    from locomanip import ship
    from locomanip.log.run_dir import RunFolderLock

    run = train(smoke_cfg(tmp_path / "run", "iterations=1", stage="upper"))
    with RunFolderLock(run), pytest.raises(RuntimeError, match="in use by another training"):
        ship.finish(str(run))
    assert (run / "metrics.jsonl").is_file() and (run / "checkpoints" / "last.pt").is_file()


def test_long_override_lists_get_short_unique_folder_names(tmp_path):
    """A long override list used to raise OSError: File name too long (255 bytes)."""
    many = [f"algo.gamma=0.99{'0' * 40}{i}" for i in range(1)] + [
        "algo.lam=0.950000000000000000000000000000000000000000000",
        "algo.clip_eps=0.2000000000000000000000000000000000000000000000",
        "algo.value_coef=1.00000000000000000000000000000000000000000000000",
        "algo.max_grad_norm=1.00000000000000000000000000000000000000000000000",
        "algo.entropy_coef=0.00500000000000000000000000000000000000000000000",
    ]
    assert len("+".join(many)) > 255
    lines = _cli("stage=whole_body", "smoke=true", "iterations=1", *many, cwd=tmp_path)
    run = Path(lines[-1].removeprefix("run dir: "))
    assert run.is_dir() and len(run.name) <= 100 and "~" in run.name
    _check_run_folder(run, 1)
    # run_dir= is used as given, and Hydra leaves no folder of its own beside it
    lines = _cli("stage=whole_body", "smoke=true", "iterations=1", "run_dir=mine", *many, cwd=tmp_path)
    assert lines[-1] == "run dir: mine"
    assert sorted(p.name for p in (tmp_path / "runs" / "whole_body").iterdir()) == [run.name]


def test_short_name_is_stable_and_distinguishes_lists():
    from locomanip.train import MAX_NAME_CHARS, short_name

    assert short_name("seed-1+stage-upper") == "seed-1+stage-upper"
    a, b = short_name("x" * 300 + "a"), short_name("x" * 300 + "b")
    assert len(a) == MAX_NAME_CHARS and a != b and a == short_name("x" * 300 + "a")


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_every_stage_trains_on_the_warp_backend(tmp_path, stage):
    """The same stages, transforms and trainer on mujoco-warp (Warp's CPU device here)."""
    pytest.importorskip("mujoco_warp")
    cfg = smoke_cfg(tmp_path, stage=stage)
    cfg.env.backend = "warp"
    cfg.env.num_envs = 4
    run = train(cfg)
    _check_run_folder(run, 3)
    assert ckpt_io.load(str(run))["config_yaml"].count("backend: warp") == 1


def test_decay_starting_after_the_run_equals_the_fixed_rate(tmp_path):
    """So a fixed-rate run resumed with lr_schedule=decay lr_decay_start=<its iteration> is the
    same run as a fresh one with that setting."""
    from locomanip.factory import train
    from tests.helpers import metrics_without_timing, smoke_cfg

    fixed = train(smoke_cfg(tmp_path / "f", "iterations=3", "algo.lr_schedule=fixed"))
    decay = train(smoke_cfg(tmp_path / "d", "iterations=3", "algo.lr_schedule=decay", "algo.lr_decay_start=3"))
    assert metrics_without_timing(fixed) == metrics_without_timing(decay)
    early = train(smoke_cfg(tmp_path / "e", "iterations=3", "algo.lr_schedule=decay", "algo.lr_decay_start=1",
                            "algo.lr_decay_iterations=1", "algo.lr_final=1e-5", "algo.entropy_final=0.0"))  # fmt: skip
    rows = metrics_without_timing(early)
    assert [r["learning_rate"] for r in rows] == [1e-3, 1e-3, 1e-5]  # starts at iteration 1, ends one later
    assert [r["entropy_coef"] for r in rows] == [0.005, 0.005, 0.0]
