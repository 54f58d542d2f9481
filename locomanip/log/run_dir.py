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


CLAIM_FILE = ".claimed"  # in a training's run folder: which process took it (pid, host)
LOCK_FILE = ".lock"  # held (flock) while a training writes into its folder


def _claim(path: Path) -> bool:
    """Create ``path/.claimed`` exclusively; False when another run has it already."""
    import os
    import socket

    try:
        fd = os.open(path / CLAIM_FILE, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return False
    with os.fdopen(fd, "w") as f:
        f.write(f"pid {os.getpid()} host {socket.gethostname()}\n")
    return True


def claim_run_dir(path: str | Path) -> Path:
    """The training folder Hydra chose (``path``, created by Hydra in every process that chose
    it), or ``path_2``, ``path_3``, ... when another training claimed it first: two trainings
    with the same overrides started in the same second (or two multirun jobs of one override
    set) would otherwise interleave their metrics and overwrite each other's checkpoints. The
    claim is a file created with O_EXCL, and a new folder is made with ``mkdir`` without
    ``exist_ok``, so exactly one process wins each name. The loser's Hydra files are copied over."""
    import shutil

    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    if _claim(path):
        return path
    for k in range(2, 10_000):
        other = path.parent / f"{path.name}_{k}"
        try:
            other.mkdir()
        except FileExistsError:
            continue
        if not _claim(other):  # a folder made by hand between our mkdir and claim: keep looking
            continue
        if (path / ".hydra").is_dir():
            shutil.copytree(path / ".hydra", other / ".hydra")
        return other
    raise FileExistsError(f"no free run folder for {path.name!r} under {path.parent}")


class RunFolderLock:
    """``with RunFolderLock(run_dir):`` one training writes into a folder at a time (a resume
    beside the run it continues, or two runs given the same ``run_dir=``, is refused in one
    line). An flock: the kernel releases it when the process ends, ``kill -9`` included."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._fd = None

    def __enter__(self) -> "RunFolderLock":
        import fcntl
        import os

        self.path.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path / LOCK_FILE, os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "another process"
            os.close(fd)
            raise RuntimeError(f"run folder {str(self.path)!r} is in use by another training ({holder}); "
                               "wait for it, or give another run_dir=") from None  # fmt: skip
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()}".encode(), 0)
        self._fd = fd
        return self

    def __exit__(self, *exc) -> None:
        import os

        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor releases the lock
            self._fd = None


def portable(path: str | Path, base: str | Path | None = None) -> str:
    """``path`` relative to ``base`` (default: the working directory) when it lies inside it
    (how a committed run names itself and its parent, and the manifest its files, so the record
    stays true in any clone), else absolute."""
    p = Path(path).resolve()
    try:
        return str(p.relative_to(Path(base or Path.cwd()).resolve()))
    except ValueError:
        return str(p)


def checkpoint_run_folder(checkpoint: str | Path) -> Path | None:
    """The run folder a ``resume=`` argument names: the folder itself, or the folder a
    ``<run>/checkpoints/<file>`` lies in. None for anything else (an exported or archived
    ``.pt``, a ``pretrained:`` name, a path that does not exist): it belongs to no run, so a
    run continued from it needs a folder of its own (``run_dir=``)."""
    p = Path(checkpoint)
    if p.is_dir():
        return p
    if p.parent.name == "checkpoints" and (p.is_file() or p.suffix in (".pt", ".gz")):
        return p.parent.parent
    return None
