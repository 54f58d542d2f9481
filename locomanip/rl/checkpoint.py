"""Atomic checkpoints and the checks that a checkpoint fits the run that loads it."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import torch

PRETRAINED_DIR = Path(__file__).resolve().parents[1] / "pretrained"


class CheckpointError(ValueError):
    pass


def save_atomic(obj: dict, path: str | Path) -> None:
    """Write to a temporary file in the same folder, fsync, then rename over ``path``: a run
    killed mid-save leaves the previous checkpoint intact."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(obj, f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; checkpoints are shared like any output
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def resolve(ref: str) -> Path:
    """A run folder (its checkpoints/last.pt), a .pt file, or ``pretrained:<stage>``."""
    if ref.startswith("pretrained:"):
        name = ref.split(":", 1)[1]
        path = PRETRAINED_DIR / f"{name}.pt"
        if not path.is_file():
            shipped = sorted(p.stem for p in PRETRAINED_DIR.glob("*.pt"))
            raise CheckpointError(f"checkpoint={ref!r}: no shipped policy {name!r}; shipped: {shipped}")
        return path
    p = Path(ref)
    if p.is_dir():
        p = p / "checkpoints" / "last.pt"
    if not p.is_file():
        raise CheckpointError(f"checkpoint {str(p)!r} does not exist (from {ref!r})")
    return p


def load(ref: str) -> dict:
    path = resolve(ref)
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:
        raise CheckpointError(f"checkpoint {str(path)!r} could not be read: {exc}") from exc
    if not isinstance(ckpt, dict) or "format" not in ckpt:
        raise CheckpointError(f"{str(path)!r} is not a locomanip checkpoint")
    ckpt["path"] = str(path)
    return ckpt


def schedule_phase(ckpt: dict) -> int | None:
    """The 0-based plateau-schedule phase a checkpoint reached (None for stages without a
    schedule); read from the env state, or the older ``schedule_stage`` name, for checkpoints
    written before the top-level field existed."""
    phase = ckpt.get("schedule_phase", ckpt.get("schedule_stage"))
    if phase is None and "env" in ckpt:
        phase = ckpt["env"]["task"].get("schedule", {}).get("index")
    return phase


def check_compatible(ckpt: dict, *, stage: str, obs_dims: dict[str, int], act_dim: int) -> None:
    """Raise naming every difference between the checkpoint and the run that loads it."""
    problems = []
    if ckpt["stage"] != stage:
        problems.append(f"stage: checkpoint {ckpt['stage']!r}, run {stage!r}")
    for group, dims in obs_dims.items():
        theirs = ckpt["obs_dims"].get(group)
        if theirs != dims:
            problems.append(f"{group} observation sizes: checkpoint {theirs}, run {dims}")
    if ckpt["act_dim"] != act_dim:
        problems.append(f"action size: checkpoint {ckpt['act_dim']}, run {act_dim}")
    if problems:
        raise CheckpointError(f"checkpoint {ckpt.get('path')!r} does not fit this run: " + "; ".join(problems))
