"""Data-parallel training on 2 CPU ranks (gloo), launched as a user launches it: ``torchrun
--nproc_per_node=2 -m locomanip.train ...``. What a user relies on: one run folder written by
rank 0, the ranks' networks and normalisers bit-identical, a resume that continues exactly,
a checkpoint that moves between rank counts, and a dead rank that ends the job with a message."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from locomanip.log.metrics import read_metrics
from locomanip.rl import checkpoint as ckpt_io

pytestmark = pytest.mark.smoke
TIMING = {"env_steps_per_s", "collect_env_steps_per_s", "collect_s", "update_s", "sync_s", "comm_s"}
QUIET = ["smoke=true", "logger.progress=false", "logger.rerun.enabled=false", "logger.wandb.mode=disabled"]


def _env() -> dict:
    return dict(os.environ, WANDB_MODE="disabled", PYTHONUNBUFFERED="1", OMP_NUM_THREADS="1")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def torchrun(cwd: Path, ranks: int, *overrides: str) -> str:
    cmd = [sys.executable, "-m", "torch.distributed.run", f"--nproc_per_node={ranks}", "--master_addr=127.0.0.1",
           f"--master_port={_free_port()}", "-m", "locomanip.train", *QUIET, *overrides]  # fmt: skip
    p = subprocess.run(cmd, check=False, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return p.stdout


def single(cwd: Path, *overrides: str) -> str:
    cmd = [sys.executable, "-m", "locomanip.train", *QUIET, *overrides]
    p = subprocess.run(cmd, check=False, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return p.stdout


def _replica_digests(run: Path) -> tuple[list[str], list[str]]:
    line = [x for x in (run / "train.log").read_text().splitlines() if x.startswith("ranks: ")][-1]
    params, rest = line[len("ranks: parameters "):].split("; normalisers ")
    norms, schedule = rest.split("; plateau schedule ")
    return params.split(), norms.split(), schedule.split()


def _rows(run: Path) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMING} for r in read_metrics(run / "metrics.jsonl")]


@pytest.mark.parametrize("stage", ["upper", "lower"])
def test_two_ranks_leave_one_run_folder_and_identical_networks(tmp_path, stage):
    # upper: a plateau window of 3 episodes, so the phase schedule advances within the run
    phase = ["stage.curriculum.phase.window=3", "stage.curriculum.phase.threshold=1000"] if stage == "upper" else []
    out = torchrun(tmp_path, 2, f"stage={stage}", *phase)  # Hydra picks the folder, as for a user
    runs = [p for p in (tmp_path / "runs" / stage).iterdir()]
    assert len(runs) == 1 and out.count("run dir: ") == 1, (runs, out)  # rank 0 alone prints and writes
    run = runs[0]
    rows = read_metrics(run / "metrics.jsonl")
    assert [r["iteration"] for r in rows] == [0, 1, 2]
    # 16 envs over 2 ranks, 8 steps each per iteration, after the warm-start rollout
    assert [r["env_steps"] for r in rows] == [16 * 8 * k for k in (2, 3, 4)]
    assert "num_envs=16 over 2 ranks (8 envs" in (run / "train.log").read_text()
    for digests in _replica_digests(run):  # parameters, normalisers, the plateau schedule
        assert len(digests) == 2 and len(set(digests)) == 1, digests
    assert ckpt_io.load(str(run))["world_size"] == 2
    if stage == "upper":  # one phase on both ranks: a per-rank phase would average to a fraction
        assert all(isinstance(r["schedule_phase"], int) for r in rows) and rows[-1]["schedule_phase"] >= 1


def test_resume_two_plus_two_iterations_equals_four_on_two_ranks(tmp_path):
    torchrun(tmp_path, 2, "stage=lower", "iterations=4", f"run_dir={tmp_path / 'straight'}")
    torchrun(tmp_path, 2, "stage=lower", "iterations=2", f"run_dir={tmp_path / 'split'}")
    torchrun(tmp_path, 2, "stage=lower", "iterations=4", f"resume={tmp_path / 'split'}")
    assert _rows(tmp_path / "straight") == _rows(tmp_path / "split")
    assert _replica_digests(tmp_path / "straight") == _replica_digests(tmp_path / "split")


def test_a_checkpoint_moves_between_rank_counts(tmp_path):
    run = tmp_path / "run"
    torchrun(tmp_path, 2, "stage=lower", "iterations=2", f"run_dir={run}")
    single(tmp_path, "stage=lower", "iterations=3", f"resume={run}")  # 2 ranks -> 1
    ckpt = ckpt_io.load(str(run))
    assert ckpt["iteration"] == 2 and ckpt["env"]["sim_state"].shape[0] == 16 and ckpt.get("world_size", 1) == 1
    torchrun(tmp_path, 2, "stage=lower", "iterations=4", f"resume={run}")  # and 1 -> 2
    assert [r["iteration"] for r in read_metrics(run / "metrics.jsonl")] == [0, 1, 2, 3]
    assert ckpt_io.load(str(run))["env"]["sim_state"].shape[0] == 16


def test_a_killed_rank_ends_the_job_with_a_clear_error_and_the_checkpoint_intact(tmp_path):
    run, port = tmp_path / "run", _free_port()
    cmd = [sys.executable, "-m", "locomanip.train", "stage=upper", *QUIET, "iterations=100000", "dist.timeout_s=20",
           f"run_dir={run}"]  # fmt: skip
    procs = []
    for rank in (0, 1):
        env = dict(_env(), RANK=str(rank), LOCAL_RANK=str(rank), WORLD_SIZE="2", LOCAL_WORLD_SIZE="2",
                   MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))  # fmt: skip
        procs.append(subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                      text=True))  # fmt: skip
    try:
        deadline = time.monotonic() + 300
        while not (run / "metrics.jsonl").exists() or len(read_metrics(run / "metrics.jsonl")) < 3:
            assert time.monotonic() < deadline and procs[0].poll() is None, procs[0].stdout.read()
            time.sleep(0.5)
        procs[1].send_signal(signal.SIGKILL)
        t0 = time.monotonic()
        out = procs[0].communicate(timeout=60)[0]
        waited = time.monotonic() - t0
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
    assert procs[0].returncode != 0
    assert waited < 20 + 10, waited  # within the collective timeout (gloo sees the closed socket at once)
    assert "rank 0 of 2:" in out and "another rank died or stalled" in out, out[-2000:]
    assert "stopped: rank 0 of 2" in (run / "train.log").read_text()
    assert ckpt_io.load(str(run))["iteration"] >= 1  # the last checkpoint loads
