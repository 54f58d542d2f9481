"""Train a stage: ``python -m locomanip.train stage=upper ablation=poor_sigma seed=1``; on N
processes, one learner: ``torchrun --nproc_per_node=N -m locomanip.train ...`` (docs/sweeps.md).

A thin Hydra wrapper around ``locomanip.rl.trainer.train``; every run writes into its own
folder under ``runs/<stage>/`` and the last printed line is ``run dir: <path>``.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import tempfile
from contextlib import nullcontext

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from locomanip.config import CONF_DIR
from locomanip.factory import ensure_registered, to_typed, train
from locomanip.log.run_dir import checkpoint_run_folder
from locomanip.rl.distributed import launched_by_torchrun

ensure_registered()  # @hydra.main composes from the ConfigStore


def _unset(v) -> bool:
    return v in (None, "", "None", "null")


def _run_dir_for(resume, run_dir, default: str) -> str:
    """``run_dir=`` is used as given (a branch, ``resume=<parent> run_dir=<new>``, keeps Hydra's
    files out of its parent's folder), a resumed run continues in its own folder, anything else
    gets Hydra's new one (so Hydra writes no stray folder of its own). A checkpoint that
    belongs to no run folder cannot be continued in place: that asks for ``run_dir=``. Under
    torchrun, ranks other than 0 give Hydra a temporary folder: rank 0 names the run's."""
    if _rank() > 0:
        return _rank_scratch()
    if not _unset(run_dir):
        return str(run_dir)
    if _unset(resume):
        return default
    folder = checkpoint_run_folder(str(resume))
    if folder is None and not str(resume).startswith("pretrained:") and not os.path.exists(str(resume)):
        raise ValueError(f"resume={resume!r} does not exist; give a run folder (runs/<stage>/<name>), a checkpoint "
                         "file, or pretrained:<name> with run_dir=runs/<stage>/<name>")  # fmt: skip
    if folder is None:
        raise ValueError(f"resume={resume!r} is not a run folder or a file in a run's checkpoints/ folder, so there "
                         "is no run to continue in place; to start a new run from it give its folder too: "
                         "run_dir=runs/<stage>/<name>")  # fmt: skip
    return str(folder)


def _rank() -> int:
    return int(os.environ["RANK"]) if launched_by_torchrun() else 0


_scratch: list[str] = []


def _rank_scratch() -> str:
    if not _scratch:
        _scratch.append(tempfile.mkdtemp(prefix=f"locomanip-rank{_rank()}-"))
        atexit.register(shutil.rmtree, _scratch[0], True)
    return _scratch[0]


MAX_NAME_CHARS = 80  # of the override part of a run folder's name (filesystems allow 255)


def short_name(overrides: str) -> str:
    """The override list as a folder name, cut to MAX_NAME_CHARS with an 8-hex digest of the
    whole list appended, so two long sweeps never share a folder; the full list is in
    config.yaml and .hydra/overrides.yaml."""
    overrides = str(overrides).replace("/", "_")
    if len(overrides) <= MAX_NAME_CHARS:
        return overrides
    digest = hashlib.sha1(overrides.encode()).hexdigest()[:8]
    return f"{overrides[: MAX_NAME_CHARS - 9]}~{digest}"


OmegaConf.register_new_resolver("run_dir_for", _run_dir_for, replace=True)
OmegaConf.register_new_resolver("short_name", short_name, replace=True)


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from locomanip.cli import run_cli

    def job() -> None:
        from locomanip.log.run_dir import RunFolderLock, claim_run_dir
        from locomanip.rl import distributed

        typed = to_typed(cfg)  # bad input fails here, on every rank, before any group forms
        dist = distributed.init(typed.dist.backend, typed.dist.timeout_s, typed.device)
        try:
            if typed.run_dir is None and dist.is_main:
                # Hydra's folder for a fresh run (or a multirun job): claimed, or the next free
                # name if another training took it in the same second; resume= and run_dir= are
                # the user's folders, used as given
                out = HydraConfig.get().runtime.output_dir
                typed.run_dir = str(out if typed.resume else claim_run_dir(out))
            typed.run_dir = dist.broadcast_object(typed.run_dir)  # one run folder for all ranks
            with RunFolderLock(typed.run_dir) if dist.is_main else nullcontext():
                train(typed, dist)
        finally:
            dist.close()

    # errors inside the job are reported here too: Hydra would print its own banner first
    run_cli(job, "locomanip.train")


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.train")
