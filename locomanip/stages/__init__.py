"""Stage registry: each stage turns its typed config into a ``Task`` for the G1 env."""

from __future__ import annotations

from collections.abc import Callable

from locomanip.config.schema import StageConfig
from locomanip.envs.task import Task


def _whole_body(cfg) -> Task:
    from locomanip.stages.whole_body import WholeBodyTask

    return WholeBodyTask(action_scale=cfg.action_scale, episode_length_s=cfg.episode_length_s)


def _upper(cfg) -> Task:
    from locomanip.stages.upper import UpperTask

    return UpperTask(cfg)


STAGES: dict[str, Callable[[StageConfig], Task]] = {
    "whole_body": _whole_body,
    "upper": _upper,
}


def stage_transforms(cfg, base_env) -> list:
    """The TorchRL transforms a stage puts between its learner and ``G1Env`` (frozen
    policies, commands), innermost first; none for the stages registered so far."""
    return []


def make_task(stage_cfg: StageConfig) -> Task:
    try:
        builder = STAGES[stage_cfg.name]
    except KeyError:
        raise ValueError(f"stage={stage_cfg.name!r} unknown; allowed: {sorted(STAGES)}") from None
    return builder(stage_cfg)
