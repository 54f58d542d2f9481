"""What the repository keeps of its runs (docs/runs.md): the kept runs named in .gitignore, each
as config.yaml, metrics.jsonl.gz and one checkpoint; nothing else tracked under runs/; a new
run's output ignored."""

import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

SHIPPED = ("runs/upper/lr3e5_5959", "runs/upper/precise4859", "runs/lower/fine2x6279", "runs/lower/squat_posture",
           "runs/delta/perarm1880")  # fmt: skip
MILESTONES = {"runs/upper/recipe/checkpoints/iter_000800.pt"}  # Table IV's optimal sigma, seed 0

pytestmark = pytest.mark.skipif(not (REPO / ".git").exists(), reason="needs the git checkout")


def _git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, check=True).stdout


def kept_runs() -> list[str]:
    """The run folders .gitignore re-includes (``!runs/<stage>/<run>/``)."""
    text = (REPO / ".gitignore").read_text()
    return sorted(m.group(1) for m in re.finditer(r"^!(runs/[a-z]+/[A-Za-z0-9_]+)/$", text, re.M))


def tracked() -> list[str]:
    return _git("ls-files", "runs").split()


def test_every_tracked_run_file_is_a_kept_runs_config_log_or_checkpoint():
    kept = set(kept_runs())
    assert set(SHIPPED) <= kept
    for path in tracked():
        run = "/".join(path.split("/")[:3])
        assert run in kept, f"{path}: not in a run .gitignore keeps"
        rest = path[len(run) + 1:]
        assert rest in ("config.yaml", "metrics.jsonl.gz", "policy.pt", "checkpoints/last.pt.gz") or path in MILESTONES, path


def test_each_kept_run_has_its_config_its_compressed_log_and_one_checkpoint():
    files = set(tracked())
    for run in kept_runs():
        assert f"{run}/config.yaml" in files and f"{run}/metrics.jsonl.gz" in files, run
        checkpoints = {f"{run}/checkpoints/last.pt.gz", f"{run}/policy.pt"} | MILESTONES
        assert len(files & {c for c in checkpoints if c.startswith(run + "/")}) == 1, run


def test_a_new_runs_output_is_ignored_and_a_kept_runs_files_are_not():
    probes = ["runs/upper/2026-01-01_00-00-00_seed-1/config.yaml", "runs/upper/smooth_mild/train.log",
              "runs/upper/smooth_mild/checkpoints/iter_000100.pt", "runs/upper/smooth_mild/metrics.jsonl",
              "runs/upper/smooth_mild/checkpoints/last.pt",
              "runs/upper/smooth_mild/wandb/run.wandb"]  # fmt: skip
    out = subprocess.run(["git", "check-ignore", *probes], cwd=REPO, capture_output=True, text=True).stdout.split()
    assert out == probes
    keep = ["runs/upper/smooth_mild/config.yaml", "runs/upper/smooth_mild/checkpoints/last.pt.gz",
            "runs/upper/table4_wo_pose/metrics.jsonl.gz"]  # fmt: skip
    assert subprocess.run(["git", "check-ignore", *keep], cwd=REPO, capture_output=True).returncode == 1  # none ignored


def test_shipped_lineages_resume_and_the_shipped_files_are_stripped():
    """A shipped policy's source run keeps what resumes it (optimiser and env state); the
    policy in the package keeps only what inference and a frozen stage need."""
    import torch

    from locomanip.rl import checkpoint as ckpt_io

    for run in SHIPPED:
        ckpt = ckpt_io.load(str(REPO / run))
        assert ckpt["path"].endswith("checkpoints/last.pt.gz"), run
        assert "optimizer" in ckpt["ppo"] and "env" in ckpt and "rng" in ckpt, run
    for path in sorted((REPO / "locomanip" / "pretrained").glob("*.pt")):
        ckpt = torch.load(path, map_location="cpu", weights_only=False)
        assert set(ckpt["ppo"]) == {"actor", "critic"} and "env" not in ckpt, path.name


def test_the_lower_policies_run_beside_the_upper_policy_they_were_benchmarked_with():
    """pretrained:lower and lower_squat were shipped before runs pinned their frozen policies;
    their unpinned ``pretrained:upper`` resolves to the upper they were trained beside
    (``LEGACY_FROZEN_PINS``), not to a newer shipped upper file."""
    from locomanip.rl import checkpoint as ckpt_io

    assert not ckpt_io.policy_sha256(ckpt_io.PRETRAINED_DIR / "upper.pt").startswith("aa1cbfa1")  # a newer upper ships
    for name in ("lower", "lower_squat"):
        ref = ckpt_io.frozen_refs(ckpt_io.load(f"pretrained:{name}"))["upper_policy"]
        assert ckpt_io.policy_sha256(ckpt_io.resolve(ref)).startswith("aa1cbfa1"), (name, ref)
