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
