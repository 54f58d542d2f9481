"""The interface between ``G1Env`` and a stage: observations, rewards, resets, terminations.
Every stage is a ``managers.ManagerTask``; this base class only fixes the hooks the env calls.

The env owns the simulator, the action -> PD target map, episode bookkeeping and the TorchRL
contract; a ``Task`` owns everything stage-specific. Tasks read simulator data through
``RobotState`` (named torch views) and draw randomness only from ``env.rng``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

if TYPE_CHECKING:
    from locomanip.envs.g1_env import G1Env


class Task:
    """Base class; subclasses set the class attributes and override the hooks they need."""

    name: str = "base"
    variant: str = "floating"  # model variant, see locomanip.robot.model.VARIANTS
    episode_length_s: float = 20.0
    # bodies that take an external wrench from the action tensordict's "wrench" entry
    wrench_bodies: tuple[str, ...] = ()
    # Per-env offsets [N, nu] rad from the default pose (actuator order), or None: the pose the
    # actions are residuals around and joint_pos_rel is measured from moves with them (the
    # squat's posture prior, ``mdp.commands.HeightCommand``, writes it; None costs nothing).
    pose_offset: torch.Tensor | None = None
    # Per-env actuation latency [N] in physics substeps, or None: for that many substeps of a
    # policy step the step before's PD targets stay in force (``mdp.events.ActionDelay`` writes
    # it; None costs nothing and steps the substeps in one call).
    action_delay_substeps: torch.Tensor | None = None

    def __init__(self, action_joints: tuple[str, ...], action_scale) -> None:
        """``action_scale``: one float, or one per action joint."""
        self.action_joints = action_joints
        self.action_scale = action_scale
        self.env: G1Env | None = None

    # --- wiring -------------------------------------------------------------------------
    def bind(self, env: G1Env) -> None:
        """Called once by the env after the simulator exists; allocate buffers here."""
        self.env = env

    # --- hooks --------------------------------------------------------------------------
    def observation_dims(self) -> dict[str, int]:
        raise NotImplementedError

    def observations(self) -> dict[str, torch.Tensor]:
        raise NotImplementedError

    def reset_envs(self, env_ids: torch.Tensor) -> None:
        """Write initial qpos/qvel of ``env_ids`` (already at the model default) and sample
        their commands. The env runs forward kinematics afterwards."""

    def pre_physics(self) -> None:
        """Before the physics substeps of a policy step: external wrenches, perturbations."""

    def post_physics(self) -> None:
        """After the substeps, before observations and rewards: timers, goal resampling."""

    def terminated(self) -> torch.Tensor:
        return torch.zeros(self.env.num_envs, dtype=torch.bool)

    def on_iteration(self, iteration: int) -> None:
        """Called by the trainer once per PPO iteration (weight ramps and the like)."""

    def on_episodes_end(self, env_ids: torch.Tensor, episode_reward: torch.Tensor) -> None:
        """Called with the undiscounted returns of episodes that just ended (schedules)."""

    def sync(self, dist) -> None:
        """Data-parallel training: make state that decides for all envs equal across ranks
        (called before the first rollout and after every update; ``TermBase.sync``)."""

    def trace(self, env_id: int) -> tuple[dict[str, float], dict]:
        """Named scalars (and 3D points) of one env for the Rerun trace of an eval rollout."""
        env = self.env
        scalars = {
            "torso/height_m": float(env.state.torso_pos_w[env_id, 2]),
            "action/l2": float(env.action[env_id].norm()),
        }
        return scalars, {}

    def metrics(self) -> dict[str, float]:
        """Stage-specific scalars for metrics.jsonl (schedule stage, tracking errors, ...)."""
        return {}

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass

    # --- rewards ------------------------------------------------------------------------
    def compute_rewards(self) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """(total reward [N], per-term contributions); ``ManagerTask`` sums its reward terms."""
        raise NotImplementedError
