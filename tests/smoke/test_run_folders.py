"""Two trainings that Hydra gives the same folder (the same overrides in the same second, or
two multirun jobs of one override set) each get a folder of their own. Before the claim, both
exited 0 with their metrics interleaved in one ``metrics.jsonl`` (iterations [0, 0, 1, 1, 2, 2])
and one ``last.pt`` overwriting the other."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from locomanip.log.metrics import read_metrics
from locomanip.rl import checkpoint as ckpt_io

pytestmark = pytest.mark.smoke
REPO = Path(__file__).resolve().parents[2]


def test_two_trainings_started_together_get_two_folders(tmp_path):
    env = dict(os.environ, WANDB_MODE="disabled", PYTHONUNBUFFERED="1")
    # the folder Hydra would compute for both: fixed here, so the collision is certain
    folder = tmp_path / "runs" / "upper" / "same_second"
    cmd = [sys.executable, "-m", "locomanip.train", "stage=upper", "smoke=true", "iterations=3",
           "logger.progress=false", "logger.rerun.enabled=false", f"hydra.run.dir={folder}"]  # fmt: skip
    procs = [subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for _ in range(2)]  # fmt: skip
    outs = [p.communicate(timeout=600)[0] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    dirs = sorted(line.split("run dir: ", 1)[1].strip() for o in outs for line in o.splitlines() if "run dir: " in line)
    assert dirs == sorted([str(folder), str(folder) + "_2"]), outs
    for d in map(Path, dirs):
        assert [r["iteration"] for r in read_metrics(d / "metrics.jsonl")] == [0, 1, 2]
        assert ckpt_io.load(str(d))["iteration"] == 2
        assert (d / ".hydra" / "overrides.yaml").is_file()
