"""Configuration: typed schemas plus helpers to compose ``conf/`` without the CLI."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from locomanip.config.schema import Config, check_config, register_configs, stage_schemas

CONF_DIR = Path(__file__).resolve().parents[2] / "conf"
_registered = False


def ensure_registered() -> None:
    """Store the typed schemas in Hydra's ConfigStore, once, before the first composition. Not
    at import: registering imports every stage module, and the stage modules import this
    package's schema, so a stage module imported first met itself half-initialised."""
    global _registered
    if not _registered:
        register_configs()
        _registered = True


def compose(overrides: list[str] | tuple[str, ...] = ()) -> DictConfig:
    """Compose ``conf/config.yaml`` with Hydra overrides, e.g. ``["stage=upper", "seed=1"]``."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    ensure_registered()

    if not CONF_DIR.is_dir():
        raise FileNotFoundError(
            f"config folder {CONF_DIR} not found; install locomanip from a clone with "
            "`pip install -e .` so that conf/ sits beside the package"
        )
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return hydra_compose(config_name="config", overrides=list(overrides))


def to_typed(cfg: DictConfig) -> Config:
    """Turn a composed DictConfig into the typed ``Config`` (stage as its own dataclass)."""
    cfg = OmegaConf.masked_copy(cfg, [k for k in cfg.keys() if k != "hydra"]) if "hydra" in cfg else cfg
    obj = OmegaConf.to_object(cfg)
    assert isinstance(obj, Config)
    name = obj.stage.name if not isinstance(obj.stage, dict) else obj.stage["name"]
    if name not in stage_schemas():
        raise ValueError(f"stage={name!r} unknown; allowed: {sorted(stage_schemas())}")
    check_config(obj)
    return obj


__all__ = ["CONF_DIR", "Config", "compose", "ensure_registered", "to_typed"]
