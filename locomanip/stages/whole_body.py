"""A generic floating-base G1 task: all 29 joints, stand upright. The foundation env that
benchmarks and tests use before (and beside) the paper's stages."""

from __future__ import annotations

import sys
from dataclasses import dataclass

from locomanip.config.domain import num
from locomanip.config.registry import register
from locomanip.config.schema import StageConfig
from locomanip.robot import g1 as _g1


@dataclass
class Config(StageConfig):
    """``stage=whole_body``: the defaults here; conf/stage/whole_body.yaml sets what differs."""

    name: str = "whole_body"
    action_scale: float = num(0.1, gt=0.0)


WholeBodyStageConfig = Config

OBSERVATION_TERMS = ("joint_pos_rel", "joint_vel", "base_ang_vel_b", "projected_gravity_b", "last_action")


def build(cfg: Config):
    from locomanip.managers import ManagerTask, ObservationManager, TerminationManager
    from locomanip.mdp.observations import OBSERVATIONS
    from locomanip.mdp.terminations import fell
    from locomanip.robot import g1
    from locomanip.stages.common import reward_manager

    return ManagerTask(
        name="whole_body", variant="floating", action_joints=g1.JOINT_NAMES, action_scale=cfg.action_scale,
        episode_length_s=cfg.episode_length_s,
        observations=ObservationManager({k: (OBSERVATIONS[k], {}) for k in OBSERVATION_TERMS}),
        rewards=reward_manager(cfg.rewards),
        terminations=TerminationManager({"fell": (fell, {"min_pelvis_height_m": 0.4, "max_tilt_cos": 0.5})}),
    )  # fmt: skip


# the joints this stage's policy drives: all 29. export writes them into the metadata
# (joint_names), which the controller reads
ACTION_JOINTS: tuple[str, ...] = tuple(_g1.JOINT_NAMES)

register("whole_body", sys.modules[__name__])
