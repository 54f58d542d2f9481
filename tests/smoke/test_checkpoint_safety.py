"""Checkpoints are safe to open (weights_only) and a corrupt last.pt is not fatal."""

import os
import warnings

import numpy as np
import pytest
import torch

from locomanip.factory import train
from locomanip.rl import checkpoint as ckpt_io
from tests.helpers import metrics_without_timing, smoke_cfg

pytestmark = pytest.mark.smoke  # trains tiny policies


class Payload:
    """Stands for whatever a malicious pickle would run on load."""

    def __reduce__(self):
        return (os.system, ("echo pwned > /dev/null",))


def test_a_checkpoint_carrying_a_pickled_object_is_refused(tmp_path):
    torch.save({"format": 2, "stage": "upper", "evil": Payload()}, tmp_path / "evil.pt")
    with pytest.raises(ckpt_io.CheckpointError, match=r"refused \(weights_only=True\).*upgrade"):
        ckpt_io.load(str(tmp_path / "evil.pt"))


def test_training_checkpoints_open_with_weights_only(tmp_path):
    run = train(smoke_cfg(tmp_path, "iterations=2", stage="upper"))
    raw = torch.load(run / "checkpoints" / "last.pt", weights_only=True)  # raises on any object
    assert raw["format"] == 2
    ckpt = ckpt_io.load(str(run))
    assert isinstance(ckpt["env"]["sim_state"], np.ndarray)  # restored for the env
    assert ckpt["ppo"]["td"].batch_size == torch.Size([16])


def test_format_1_checkpoint_upgrades_and_resumes_identically(tmp_path):
    full = train(smoke_cfg(tmp_path / "full", "iterations=3"))
    part = train(smoke_cfg(tmp_path / "part", "iterations=2"))
    last = part / "checkpoints" / "last.pt"
    old = ckpt_io.from_plain(torch.load(last, weights_only=True))  # numpy arrays, TensorDict
    old["format"] = 1
    torch.save(old, last)  # what format 1 wrote: pickled objects
    with pytest.raises(ckpt_io.CheckpointError, match="upgrade"):
        ckpt_io.load(str(part))
    ckpt_io.main(["upgrade", "--trust", str(last)])
    resumed = train(smoke_cfg(tmp_path / "part", "iterations=3", f"resume={part}"))
    assert metrics_without_timing(resumed) == metrics_without_timing(full)


def test_a_corrupt_last_checkpoint_falls_back_to_the_newest_milestone(tmp_path):
    run = train(smoke_cfg(tmp_path, "iterations=4", "milestone_every=2"))
    ckpt_dir = run / "checkpoints"
    assert {p.name for p in ckpt_dir.glob("iter_*.pt")} == {"iter_000002.pt", "iter_000004.pt"}
    (ckpt_dir / "iter_000004.pt").write_bytes(b"truncated")
    (ckpt_dir / "last.pt").write_bytes(b"truncated")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ckpt = ckpt_io.load(str(run))
    assert ckpt["iteration"] == 1 and ckpt["path"].endswith("iter_000002.pt")
    msg = str(caught[-1].message)
    assert "last.pt" in msg and "iter_000002.pt" in msg


def test_milestones_are_written_when_milestone_every_is_not_a_multiple_of_save_every(tmp_path, monkeypatch):
    """save_every=4, milestone_every=3 over 6 iterations: iter_000003 and iter_000006 (a milestone
    used to be written only on an iteration that also saved last.pt, so iter_000003 was lost)."""
    from locomanip.rl import trainer

    smoke = trainer.apply_smoke

    def smoke_saving_every_4(cfg):
        cfg = smoke(cfg)
        cfg.save_every = 4  # apply_smoke saves every iteration; a training saves less often
        return cfg

    monkeypatch.setattr(trainer, "apply_smoke", smoke_saving_every_4)
    run = train(smoke_cfg(tmp_path, "iterations=6", "milestone_every=3"))
    assert {p.name for p in (run / "checkpoints").glob("iter_*.pt")} == {"iter_000003.pt", "iter_000006.pt"}
    assert ckpt_io.load(str(run / "checkpoints" / "iter_000003.pt"))["iteration"] == 2
    assert trainer.checkpoints_due(3, 4, 3) == (True, False)  # iteration 4 of 6: last.pt only
