"""wandb mirror of metrics.jsonl (offline by default; the only module importing wandb)."""

from __future__ import annotations

import os
from pathlib import Path

MODES = ("offline", "online", "disabled")


class WandbLogger:
    def __init__(self, mode: str, project: str, entity: str | None, run_dir: Path, config: dict,
                 name: str, resume_id: str | None = None) -> None:
        if mode not in MODES:
            raise ValueError(f"logger.wandb.mode={mode!r}; allowed: {list(MODES)}")
        self.run = None
        self.id = resume_id
        if mode == "disabled":
            return
        import wandb

        os.environ.setdefault("WANDB_SILENT", "true")
        self.run = wandb.init(
            mode=mode, project=project, entity=entity, dir=str(run_dir), config=config,
            name=name, id=resume_id, resume="allow" if resume_id else None,
        )  # fmt: skip
        self.id = self.run.id

    def log(self, row: dict, step: int) -> None:
        if self.run is not None:
            self.run.log({k: v for k, v in row.items() if isinstance(v, (int, float))}, step=step)

    def finish(self) -> None:
        if self.run is not None:
            self.run.finish()
