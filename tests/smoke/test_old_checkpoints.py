"""A run started before the checkpoint and term-manager changes resumes exactly.

``tests/data/upper_format1_iter2.pt`` is iteration 2 of ``stage=upper smoke=true`` written by
commit c794bf3 (format 1: pickled numpy arrays and TensorDicts; the hand-wired UpperTask's
state layout and config keys); ``upper_format1_full_metrics.jsonl`` is that commit's
uninterrupted 4-iteration run of the same config."""

import json
import shutil
from pathlib import Path

import pytest

from locomanip.factory import train
from locomanip.rl import checkpoint as ckpt_io
from tests.helpers import TIMING_KEYS, metrics_without_timing, smoke_cfg

pytestmark = pytest.mark.smoke  # trains tiny policies

DATA = Path(__file__).resolve().parents[1] / "data"


def test_format1_upper_checkpoint_upgrades_and_resumes_identically(tmp_path):
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    last = run / "checkpoints" / "last.pt"
    shutil.copy(DATA / "upper_format1_iter2.pt", last)
    with pytest.raises(ckpt_io.CheckpointError, match="upgrade"):
        ckpt_io.load(str(run))
    ckpt_io.upgrade(last)  # our own file: trusted
    resumed = train(smoke_cfg(run, "iterations=4", f"resume={run}", stage="upper"))
    old = [json.loads(line) for line in (DATA / "upper_format1_full_metrics.jsonl").read_text().splitlines()]
    old = [{k: v for k, v in r.items() if k not in TIMING_KEYS} for r in old]
    new = metrics_without_timing(resumed)
    # the resumed run writes iterations 2 and 3, equal to the old code's in every value
    assert [r["iteration"] for r in new] == [2, 3]
    # equal to float32 precision: the recorded file came from another machine, and torch's CPU
    # kernels round differently across instruction sets (on a 2-core AVX2 EPYC the values differ
    # from the recording by up to ~6e-6 relative, 2e-8 absolute in approx_kl). Bitwise equality
    # on one machine is test_resume_after_2_equals_4_uninterrupted's.
    for o, n in zip(old[2:], new):
        assert n.keys() == o.keys()
        for k, v in o.items():
            assert n[k] == (pytest.approx(v, rel=1e-5, abs=1e-7) if isinstance(v, float) else v), k
