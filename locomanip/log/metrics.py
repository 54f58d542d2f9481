"""metrics.jsonl: one JSON object per training iteration, appended and flushed each time.

A committed run keeps its log compressed as ``metrics.jsonl.gz``; a resume of such a run
restores ``metrics.jsonl`` from it first, and ``read_metrics`` reads either.
"""

from __future__ import annotations

import gzip
import json
import math
import shutil
from pathlib import Path


def gz_path(path: str | Path) -> Path:
    return Path(str(path) + ".gz")


class MetricsFile:
    def __init__(self, path: str | Path, *, truncate_after: int | None = None) -> None:
        """``truncate_after``: on resume, drop lines of iterations after the checkpoint's, so
        the file holds each iteration exactly once."""
        self.path = Path(path)
        if not self.path.exists() and gz_path(self.path).exists():  # a committed run's compressed log
            with gzip.open(gz_path(self.path), "rb") as src, open(self.path, "wb") as dst:
                shutil.copyfileobj(src, dst)
        if truncate_after is not None and self.path.exists():
            keep = [r for r in read_metrics(self.path) if r["iteration"] <= truncate_after]
            with open(self.path, "w") as f:
                f.writelines(json.dumps(r) + "\n" for r in keep)
        self._f = open(self.path, "a")

    def write(self, row: dict) -> None:
        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}
        self._f.write(json.dumps(clean) + "\n")
        self._f.flush()

    def close(self) -> None:
        self._f.close()


def read_metrics(path: str | Path) -> list[dict]:
    """The rows of ``path``, or of ``path.gz`` where only the compressed log is there."""
    path = Path(path)
    opener = (lambda: open(path)) if path.exists() or not gz_path(path).exists() else (lambda: gzip.open(gz_path(path), "rt"))
    with opener() as f:
        return [json.loads(line) for line in f if line.strip()]


def compress(path: str | Path) -> Path:
    """Replace ``path`` (a run's ``metrics.jsonl``, or its ``checkpoints/last.pt``) by
    ``path.gz``: written to a temporary file, synced, then renamed over, so a kill leaves the old
    file whole; where both are there (a committed run that was resumed) the plain file is the
    newer one."""
    import os

    path = Path(path)
    out = gz_path(path)
    tmp = out.with_name(out.name + ".tmp")
    try:
        # mtime 0: the same bytes give the same file, so recompressing an unchanged one is no change
        with open(path, "rb") as src, open(tmp, "wb") as raw:
            with gzip.GzipFile(fileobj=raw, mode="wb", mtime=0) as dst:
                shutil.copyfileobj(src, dst)
            raw.flush()
            os.fsync(raw.fileno())
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    path.unlink()
    return out


def read_lineage(run_dir: str | Path) -> list[dict]:
    """Every iteration of a run's history: its parent's rows up to the iteration it branched
    at (``parent: <run>@<iteration>`` in config.yaml, followed up the chain), then its own.
    A parent folder that is gone (removed side branches live in git history) ends the chain
    with a clear error rather than a silently short curve."""
    from omegaconf import OmegaConf

    run_dir = Path(run_dir)
    rows = read_metrics(run_dir / "metrics.jsonl")
    config = run_dir / "config.yaml"
    parent = OmegaConf.load(config).get("parent") if config.is_file() else None
    if not parent:
        return rows
    folder, _, at = str(parent).rpartition("@")
    if Path(folder).is_file():
        raise FileNotFoundError(
            f"{run_dir}: parent {parent} is a checkpoint file, not a run folder; the history before "
            f"iteration {at} is not recorded here"
        )
    if not Path(folder).is_dir():
        raise FileNotFoundError(f"{run_dir}: parent run {folder!r} (parent: {parent}) is not there")
    first = rows[0]["iteration"] if rows else int(at) + 1
    return [r for r in read_lineage(folder) if r["iteration"] <= min(int(at), first - 1)] + rows
