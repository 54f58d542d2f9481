"""The TorchRL environment and its public factory."""

from __future__ import annotations

from locomanip.envs.g1_env import G1Env, NonFiniteActionError


def make_env_from_config(cfg, *, seed: int | None = None) -> G1Env:
    """Build the env of a composed, typed ``Config``."""
    from locomanip.stages import make_task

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

    from locomanip.stages import stage_transforms
    from locomanip.transforms import observation_groups

    base = make_env_from_config(cfg, seed=seed) if base is None else base
    env = TransformedEnv(base, Compose(*stage_transforms(cfg, base)))
    _check_obs_keys(cfg.stage, set(env.observation_spec.keys()))
    env.append_transform(observation_groups(cfg.stage.policy_obs, cfg.stage.critic_obs))
    return env


# what an observation key needs when the stage does not provide it
_OBS_NEEDS = {"gait_phase": "stage.gait.enabled=true", "height_command": "stage.height.enabled=true",
              "force_command": "stage.force.enabled=true", "force_sign": "stage.force.enabled=true"}  # fmt: skip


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
    from locomanip.config import compose, to_typed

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


__all__ = ["G1Env", "NonFiniteActionError", "make_env", "make_env_from_config", "make_training_env"]
