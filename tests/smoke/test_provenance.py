"""Frozen policies are pinned by their sha256: a run records the content hash of each frozen
policy it names (``stage.frozen_sha256``), and a resume or eval that finds a different file
under the same name refuses it in one line, or resolves to the archived version it was trained
with. Before, ``stage.upper_policy: pretrained:upper`` was a mutable alias: runs trained
against an older upper policy silently resolved to the new one."""

from __future__ import annotations

import hashlib
import json
import shutil

import pytest

from locomanip.factory import train
from locomanip.rl import checkpoint as ckpt_io
from tests.helpers import smoke_cfg

pytestmark = pytest.mark.smoke  # trains tiny policies

SHIPPED = ckpt_io.PRETRAINED_DIR


@pytest.fixture
def pretrained(tmp_path, monkeypatch):
    """A copy of the shipped folder that the test may swap files in."""
    d = tmp_path / "pretrained"
    d.mkdir()
    for p in SHIPPED.glob("*.pt"):
        shutil.copy(p, d / p.name)
    monkeypatch.setattr(ckpt_io, "PRETRAINED_DIR", d)
    monkeypatch.setattr(ckpt_io, "ARCHIVE_DIR", d / "archive")
    return d


def test_a_run_records_the_hash_of_its_frozen_policy(tmp_path, pretrained):
    run = train(smoke_cfg(tmp_path / "lo", "iterations=1", stage="lower"))
    saved = ckpt_io.load(str(run))
    from omegaconf import OmegaConf

    pins = OmegaConf.create(saved["config_yaml"]).stage.frozen_sha256
    assert dict(pins) == {"pretrained:upper": ckpt_io.policy_sha256(pretrained / "upper.pt")}
    assert "frozen stage.upper_policy=pretrained:upper" in (run / "train.log").read_text()


def test_a_swapped_pretrained_file_is_refused_on_resume_and_the_archived_one_is_used(tmp_path, pretrained):
    run = train(smoke_cfg(tmp_path / "lo", "iterations=1", stage="lower"))
    old = ckpt_io.policy_sha256(pretrained / "upper.pt")
    shutil.copy(pretrained / "upper.pt", tmp_path / "old_upper.pt")
    shutil.copy(pretrained / "upper_precise.pt", pretrained / "upper.pt")  # a new pretrained:upper ships
    with pytest.raises(ckpt_io.CheckpointError, match=f"now holds the policy with sha256 .* not {old[:12]}") as e:
        train(smoke_cfg(tmp_path / "lo", "iterations=2", f"resume={run}", stage="lower"))
    assert "\n" not in str(e.value)
    # the old version kept in the archive: the run resumes on the policy it was trained with
    (pretrained / "archive").mkdir()
    shutil.copy(tmp_path / "old_upper.pt", pretrained / "archive" / f"upper@{old[:8]}.pt")
    resumed = train(smoke_cfg(tmp_path / "lo", "iterations=2", f"resume={run}", stage="lower"))
    assert ckpt_io.load(str(resumed))["iteration"] == 1


def test_a_pinned_reference_resolves_only_to_that_policy(pretrained):
    sha = ckpt_io.policy_sha256(pretrained / "upper.pt")
    assert ckpt_io.resolve(f"pretrained:upper@{sha[:8]}") == pretrained / "upper.pt"
    assert ckpt_io.resolve(f"pretrained:upper@{sha}") == pretrained / "upper.pt"
    with pytest.raises(ckpt_io.CheckpointError, match="not 00000000;"):
        ckpt_io.resolve("pretrained:upper@00000000")
    assert ckpt_io.load(f"pretrained:upper@{sha[:8]}")["stage"] == "upper"


def test_the_manifest_pins_every_shipped_policy():
    manifest = json.loads((SHIPPED / "manifest.json").read_text())
    files = sorted(p.stem for p in SHIPPED.glob("*.pt"))
    assert sorted(manifest["policies"]) == files
    for name, entry in manifest["policies"].items():
        path = SHIPPED / f"{name}.pt"
        assert entry["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
        assert entry["content_sha256"] == ckpt_io.policy_sha256(path)
        ckpt = ckpt_io.load(f"pretrained:{name}")
        assert (entry["stage"], entry["iteration"], entry["env_steps"]) == (ckpt["stage"], ckpt["iteration"], ckpt["env_steps"])
        assert (SHIPPED.parents[1] / entry["experiment"]).is_file()  # the resolved config that made it
