"""``ManagerTask``: the one ``Task`` every stage is, assembled from its managers."""

from __future__ import annotations

import torch

from locomanip.envs.task import Task
from locomanip.managers.managers import (
    CommandManager,
    CurriculumManager,
    EventManager,
    ObservationManager,
    RewardManager,
    TerminationManager,
)


class ManagerTask(Task):
    """Hooks of ``G1Env`` delegated to the managers, in a fixed order:

    reset: events (randomisation, initial state), then commands (sampling), then curricula;
    pre-physics: events (pushes); post-physics: commands (resampling, error statistics).
    The order is the stream order of ``env.rng``: it fixes every random draw."""

    def __init__(self, *, name: str, variant: str, action_joints, action_scale, episode_length_s: float,
                 observations: ObservationManager, rewards: RewardManager,
                 terminations: TerminationManager | None = None, events: EventManager | None = None,
                 commands: CommandManager | None = None, curricula: CurriculumManager | None = None,
                 wrench_bodies: tuple[str, ...] = ()) -> None:  # fmt: skip
        super().__init__(tuple(action_joints), action_scale)
        self.name, self.variant, self.episode_length_s = name, variant, episode_length_s
        self.wrench_bodies = tuple(wrench_bodies)
        self.observation_manager = observations
        self.reward_manager = rewards
        self.termination_manager = terminations or TerminationManager()
        self.event_manager = events or EventManager()
        self.command_manager = commands or CommandManager()
        self.curriculum_manager = curricula or CurriculumManager()

    # shorthand used by terms: env.task.command("hand_goal")
    def command(self, name: str):
        return self.command_manager[name]

    def curriculum(self, name: str):
        return self.curriculum_manager[name]

    def bind(self, env) -> None:
        super().bind(env)
        self.default_pos = torch.as_tensor(env.info.default_joint_pos, dtype=torch.float32)
        for m in (self.event_manager, self.command_manager, self.curriculum_manager):
            m.bind(env)

    def observation_dims(self) -> dict[str, int]:
        return self.observation_manager.dims(self.env)

    def observations(self) -> dict[str, torch.Tensor]:
        return self.observation_manager.compute(self.env)

    def event(self, name: str):
        return self.event_manager[name]

    def reset_envs(self, env_ids: torch.Tensor) -> None:
        self.event_manager.reset(env_ids)
        self.command_manager.reset(env_ids)
        self.curriculum_manager.reset(env_ids)

    def pre_physics(self) -> None:
        self.event_manager.pre_physics()

    def post_physics(self) -> None:
        self.command_manager.post_physics()
        self.event_manager.post_physics()  # trackers (feet contacts) before rewards read them
        # terminations before rewards, so a termination penalty sees this step's result
        self._terminated = self.termination_manager.compute(self.env)

    def terminated(self) -> torch.Tensor:
        return self._terminated

    def compute_rewards(self):
        return self.reward_manager.compute(self.env)

    def on_iteration(self, iteration: int) -> None:
        self.curriculum_manager.on_iteration(iteration)

    def on_episodes_end(self, env_ids, episode_reward) -> None:
        self.curriculum_manager.on_episodes_end(env_ids, episode_reward)

    def sync(self, dist) -> None:
        for m in (self.event_manager, self.command_manager, self.curriculum_manager):
            m.sync(dist)

    def metrics(self) -> dict:
        return {**self.curriculum_manager.metrics(), **self.command_manager.metrics(),
                **self.event_manager.metrics(), **self.termination_manager.metrics()}  # fmt: skip

    def trace(self, env_id: int):
        scalars, points = super().trace(env_id) if not self.command_manager.terms else ({}, {})
        for m in (self.command_manager, self.event_manager, self.curriculum_manager):
            s, p = m.trace(env_id)
            scalars.update(s)
            points.update(p)
        return scalars, points

    def state_dict(self) -> dict:
        return {
            "events": self.event_manager.state_dict(),
            "commands": self.command_manager.state_dict(),
            "curricula": self.curriculum_manager.state_dict(),
            "rewards": self.reward_manager.state_dict(),
        }

    def load_state_dict(self, state: dict) -> None:
        self.event_manager.load_state_dict(state.get("events", {}))
        self.command_manager.load_state_dict(state.get("commands", {}))
        self.curriculum_manager.load_state_dict(state.get("curricula", {}))
        self.reward_manager.load_state_dict(state.get("rewards", {}))
