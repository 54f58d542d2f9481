"""Putting a stage together: compose ``conf/`` into a typed ``Config``, and build the env a
stage trains and is evaluated on. This layer sits above the stages (it imports them, and they
register themselves) and below the commands (train, eval, scenario, benchmark, deploy's
sim2sim), so nothing under the stages needs to import upward (docs/architecture.md).
"""

from __future__ import annotations

from omegaconf import DictConfig, OmegaConf

import locomanip.stages  # noqa: F401  (every stage registers itself)
from locomanip.config import CONF_DIR, Config
from locomanip.config.registry import make_task, stage_names, stage_transforms
from locomanip.config.schema import check_config, register_configs
from locomanip.envs import G1Env

_registered = False


def ensure_registered() -> None:
    """Store the typed schemas in Hydra's ConfigStore, once, before the first composition."""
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
    if name not in stage_names():
        raise ValueError(f"stage={name!r} unknown; allowed: {stage_names()}")
    check_config(obj)
    return obj


def make_env_from_config(cfg, *, seed: int | None = None) -> G1Env:
    """Build the env of a composed, typed ``Config``."""
    task = make_task(cfg.stage)
    e = cfg.env
    return G1Env(
        task, e.num_envs, seed=cfg.seed if seed is None else seed, num_threads=e.num_threads,
        decimation=e.decimation, action_clip=e.action_clip, nan_actions=e.nan_actions,
        backend=e.backend, device=getattr(cfg, "device", "cpu"), nconmax=e.nconmax, njmax=e.njmax,
    )  # fmt: skip


def make_training_env(cfg, *, seed: int | None = None, base: G1Env | None = None):
    """The env a learner trains on: ``TransformedEnv(G1Env, Compose(stage transforms...,
    observation_groups))``. The stage's own transforms (a frozen policy, a force command)
    come from its registry entry; the observation groups are last, so they can concatenate
    what the others add."""
    from torchrl.envs import Compose, TransformedEnv

    from locomanip.transforms import observation_groups

    base = make_env_from_config(cfg, seed=seed) if base is None else base
    env = TransformedEnv(base, Compose(*stage_transforms(cfg, base)))
    history = _stage_history(cfg.stage)
    if history is not None:  # after the stage's transforms: it may keep a history of their keys
        env.append_transform(history)
    _check_obs_keys(cfg.stage, set(env.observation_spec.keys()))
    env.append_transform(observation_groups(cfg.stage.policy_obs, cfg.stage.critic_obs))
    return env


# what an observation key needs when the stage does not provide it
_OBS_NEEDS = {"gait_phase": "stage.gait.enabled=true", "height_command": "stage.height.enabled=true",
              "force_command": "stage.force.enabled=true", "force_sign": "stage.force.enabled=true"}  # fmt: skip


def _stage_history(stage):
    """The ``ObservationHistory`` of the stage's own ``<key>_history`` inputs, or None; a
    history input without ``stage.obs_history_frames`` >= 2 fails here, naming both."""
    from locomanip.transforms.history import history_keys, history_transform

    keys = [*stage.policy_obs, *stage.critic_obs]
    frames = int(getattr(stage, "obs_history_frames", 0) or 0)
    if history_keys(keys) and frames < 2:
        raise ValueError(f"stage.obs_history_frames={frames}: the inputs {history_keys(keys)} are histories, "
                         "which need stage.obs_history_frames >= 2 (the steps each spans)")  # fmt: skip
    return history_transform(frames, keys)


def _check_obs_keys(stage, available: set) -> None:
    """A named observation this configuration does not produce fails here, with the key and what
    provides it, instead of deep inside TorchRL's first reset."""
    for group in ("policy_obs", "critic_obs"):
        for key in getattr(stage, group):
            if key not in available:
                hint = f" ({key} needs {_OBS_NEEDS[key]})" if key in _OBS_NEEDS else ""
                raise ValueError(f"stage.{group} names {key!r}, which this configuration does not provide{hint}; "
                                 f"available: {sorted(k for k in available if isinstance(k, str))}")


def make_env(stage: str, num_envs: int = 64, **overrides) -> G1Env:
    """The ready environment of a stage.

    ``overrides`` are config keys in dotted form relative to the root, written with ``__``
    for dots, or passed as a dict: ``make_env("upper", 256, seed=3, env__nan_actions="raise",
    stage__goal_period_s=3.0)``. Unknown stages, keys or wrongly typed values raise before
    any simulator is built.
    """
    items = [f"stage={stage}", f"env.num_envs={num_envs}"]
    for key, value in overrides.items():
        items.append(f"{key.replace('__', '.')}={_hydra_value(value)}")
    try:
        cfg = compose(items)
    except Exception as exc:  # Hydra's messages name the key and the allowed values
        raise ValueError(f"make_env({stage!r}, ...): {exc}") from exc
    return make_env_from_config(to_typed(cfg))


def _hydra_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(_hydra_value(x) for x in v) + "]"
    return str(v)


def train(cfg: Config, dist=None):
    """Train ``cfg`` (a typed ``Config`` with ``run_dir`` set) on this layer's env factory;
    ``dist``: this process's rank under torchrun (``rl.distributed.init``), None for one."""
    from locomanip.rl.trainer import train as _train

    return _train(cfg, make_training_env, dist)


__all__ = ["compose", "ensure_registered", "make_env", "make_env_from_config", "make_training_env", "to_typed", "train"]
