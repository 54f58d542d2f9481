"""Train a stage: ``python -m locomanip.train stage=upper ablation=poor_sigma seed=1``.

A thin Hydra wrapper around ``locomanip.rl.trainer.train``; every run writes into its own
folder under ``runs/<stage>/`` and the last printed line is ``run dir: <path>``.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from locomanip.config import CONF_DIR
from locomanip.factory import ensure_registered, to_typed, train
from locomanip.log.run_dir import checkpoint_run_folder

ensure_registered()  # @hydra.main composes from the ConfigStore


def _unset(v) -> bool:
    return v in (None, "", "None", "null")


def _run_dir_for(resume, run_dir, default: str) -> str:
    """A resumed run continues in its own folder, ``run_dir=`` is used as given, anything
    else gets Hydra's new one (so Hydra writes no stray folder of its own)."""
    if _unset(resume):
        return default if _unset(run_dir) else str(run_dir)
    p = Path(str(resume))  # a folder, or runs/<stage>/<run>/checkpoints/last.pt
    return str(checkpoint_run_folder(p.resolve()) if p.is_file() else p)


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

        typed = to_typed(cfg)
        if typed.run_dir is None:
            # Hydra's folder for a fresh run (or a multirun job): claimed, or the next free
            # name if another training took it in the same second; resume= and run_dir= are
            # the user's folders, used as given
            out = HydraConfig.get().runtime.output_dir
            typed.run_dir = str(out if typed.resume else claim_run_dir(out))
        with RunFolderLock(typed.run_dir):
            train(typed)

    # errors inside the job are reported here too: Hydra would print its own banner first
    run_cli(job, "locomanip.train")


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.train")
