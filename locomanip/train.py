"""Train a stage: ``python -m locomanip.train stage=upper ablation=poor_sigma seed=1``.

A thin Hydra wrapper around ``locomanip.rl.trainer.train``; every run writes into its own
folder under ``runs/<stage>/`` and the last printed line is ``run dir: <path>``.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from locomanip.config import CONF_DIR, to_typed
from locomanip.rl.trainer import train


def _run_dir_for(resume, default: str) -> str:
    """A resumed run continues in its own folder; anything else gets Hydra's new one."""
    if resume in (None, "", "None", "null"):
        return default
    p = Path(str(resume))
    if p.is_file():  # runs/<stage>/<run>/checkpoints/last.pt
        return str(p.resolve().parent.parent)
    return str(p)


OmegaConf.register_new_resolver("run_dir_for", _run_dir_for, replace=True)


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    typed = to_typed(cfg)
    if typed.run_dir is None:
        typed.run_dir = HydraConfig.get().runtime.output_dir
    train(typed)


if __name__ == "__main__":
    main()
