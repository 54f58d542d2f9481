"""metrics.jsonl: one JSON object per training iteration, appended and flushed each time."""

from __future__ import annotations

import json
import math
from pathlib import Path


class MetricsFile:
    def __init__(self, path: str | Path, *, truncate_after: int | None = None) -> None:
        """``truncate_after``: on resume, drop lines of iterations after the checkpoint's, so
        the file holds each iteration exactly once."""
        self.path = Path(path)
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
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]
