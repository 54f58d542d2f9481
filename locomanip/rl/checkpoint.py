"""Atomic checkpoints and the checks that a checkpoint fits the run that loads it.

A checkpoint holds tensors and plain containers only (dict, list, tuple, str, numbers, None)
and is opened with ``torch.load(..., weights_only=True)``, which refuses to unpickle any
object: a shared or downloaded checkpoint cannot run code. A file written before that rule
(format 1) is refused with the command that upgrades it once the user trusts it:
``python -m locomanip.rl.checkpoint upgrade <file>``.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
import torch

PRETRAINED_DIR = Path(__file__).resolve().parents[1] / "pretrained"


class CheckpointError(ValueError):
    pass


def save_atomic(obj: dict, path: str | Path) -> None:
    """Write to a temporary file in the same folder, fsync, then rename over ``path``: a run
    killed mid-save leaves the previous checkpoint intact. ``obj`` is written as plain
    containers (``to_plain``)."""
    obj = to_plain(obj)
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


def _read(path: Path) -> dict:
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        text = str(exc)
        first = text.split("WeightsUnpickler error:")[-1].strip().splitlines()[0] if text.strip() else type(exc).__name__
        if re.search(r"unsupported global", str(exc), re.IGNORECASE):  # an object, not a damaged file
            raise CheckpointError(
                f"checkpoint {str(path)!r} holds pickled objects and is refused (weights_only=True); "
                f"if you trust it, upgrade it with: python -m locomanip.rl.checkpoint upgrade {path}"
            ) from exc
        raise CheckpointError(f"checkpoint {str(path)!r} could not be read: {first}") from exc
    if not isinstance(ckpt, dict) or "format" not in ckpt:
        raise CheckpointError(f"{str(path)!r} is not a locomanip checkpoint")
    ckpt = from_plain(ckpt)
    ckpt["path"] = str(path)
    return ckpt


def _milestones(ckpt_dir: Path) -> list[Path]:
    """iter_NNNNNN.pt files of a run, newest first."""
    found = [p for p in ckpt_dir.glob("iter_*.pt") if re.fullmatch(r"iter_\d+\.pt", p.name)]
    return sorted(found, key=lambda p: int(p.stem.split("_")[1]), reverse=True)


def load(ref: str) -> dict:
    """Open a checkpoint. A run's ``last.pt`` that cannot be read (a disk filled mid-copy, a
    truncated download) falls back to the newest readable milestone, with a warning that
    names both files."""
    path = resolve(ref)
    try:
        return _read(path)
    except CheckpointError as exc:
        if path.name != "last.pt" or "refused" in str(exc):
            raise
        for milestone in _milestones(path.parent):
            try:
                ckpt = _read(milestone)
            except CheckpointError:
                continue
            warnings.warn(f"checkpoint {str(path)!r} is unreadable ({exc}); using {str(milestone)!r} instead",
                          stacklevel=2)  # fmt: skip
            return ckpt
        raise


# --- plain containers ---------------------------------------------------------------------
def to_plain(obj):
    """Tensors and plain containers only: numpy arrays become tensors, TensorDicts dicts
    tagged with their batch size (``from_plain`` restores both)."""
    from tensordict import TensorDictBase

    if isinstance(obj, TensorDictBase):
        return {"__tensordict__": {k: to_plain(v) for k, v in obj.items()}, "batch_size": list(obj.batch_size)}
    if isinstance(obj, np.ndarray):
        return {"__ndarray__": torch.from_numpy(np.ascontiguousarray(obj))}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {k: to_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(to_plain(v) for v in obj)
    return obj


def from_plain(obj):
    from tensordict import TensorDict

    if isinstance(obj, dict):
        if "__tensordict__" in obj:
            return TensorDict({k: from_plain(v) for k, v in obj["__tensordict__"].items()},
                              batch_size=obj["batch_size"])  # fmt: skip
        if set(obj) == {"__ndarray__"}:
            return obj["__ndarray__"].numpy()
        return {k: from_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(from_plain(v) for v in obj)
    return obj


def upgrade(src: str | Path, dst: str | Path | None = None) -> Path:
    """Rewrite a format-1 checkpoint (pickled numpy arrays and TensorDicts) as plain tensors.
    Unpickles ``src`` with weights_only=False: run it only on files you trust."""
    src = Path(src)
    ckpt = torch.load(src, map_location="cpu", weights_only=False)
    ckpt.pop("path", None)
    ckpt["format"] = max(int(ckpt.get("format", 1)), 2)
    out = Path(dst) if dst else src
    save_atomic(to_plain(ckpt), out)
    return out


def schedule_phase(ckpt: dict) -> int | None:
    """The 0-based plateau-schedule phase a checkpoint reached (None for stages without a
    schedule); read from the env state, or the older ``schedule_stage`` name, for checkpoints
    written before the top-level field existed."""
    phase = ckpt.get("schedule_phase", ckpt.get("schedule_stage"))
    if phase is None and "env" in ckpt:
        task = ckpt["env"]["task"]
        sched = task.get("schedule") or task.get("curricula", {}).get("phase", {}).get("schedule", {})
        phase = sched.get("index")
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


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    if len(args) not in (2, 3) or args[0] != "upgrade":
        raise SystemExit("usage: python -m locomanip.rl.checkpoint upgrade <old.pt> [new.pt]")
    out = upgrade(args[1], args[2] if len(args) == 3 else None)
    print(f"upgraded {args[1]} -> {out} (opens with weights_only=True)")


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.rl.checkpoint")
