"""Output folders for eval, scenario and sim2sim runs: the user's, or a fresh timestamped one."""

from __future__ import annotations

import time
from pathlib import Path


def fresh_run_dir(parent: str | Path, pattern: str) -> Path:
    """``parent/<pattern>`` with ``{stamp}`` as YYYY-mm-dd_HH-MM-SS, created here and owned by
    this process.
    Two commands started in the same second (two evals side by side) get ``..._2``, ``..._3``
    rather than one folder whose ``eval.json`` the later writer overwrites; ``mkdir`` without
    ``exist_ok`` is what makes the claim atomic."""
    parent = Path(parent)
    parent.mkdir(parents=True, exist_ok=True)
    stem = pattern.format(stamp=time.strftime("%Y-%m-%d_%H-%M-%S"))
    for k in range(1, 10_000):
        path = parent / (stem if k == 1 else f"{stem}_{k}")
        try:
            path.mkdir()
            return path
        except FileExistsError:
            continue
    raise FileExistsError(f"no free run folder for {stem!r} under {parent}")


def output_dir(given: str | Path | None, parent: str | Path, pattern: str) -> Path:
    """The folder a command writes into: ``given`` (the user's ``out=`` / ``run_dir=``, created
    if missing, reused if there) or else ``fresh_run_dir(parent, pattern)``."""
    if given:
        path = Path(given)
        path.mkdir(parents=True, exist_ok=True)
        return path
    return fresh_run_dir(parent, pattern)
