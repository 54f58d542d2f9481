"""Curriculum terms: what changes over training. Each changes reward weights and params in
place, and keeps its state for checkpoints."""

from __future__ import annotations

import torch

from locomanip.config.schema import PhaseCurriculumConfig, RampCurriculumConfig
from locomanip.managers.managers import TermBase
from locomanip.mdp.schedule import PlateauSchedule


class PhaseCurriculum(TermBase):
    """The (alpha_joint, alpha_pose, sigma) phases of the heuristic reward (Table IV),
    advanced on reward plateaus (``PlateauSchedule``). On every advance it sets the weights of
    ``joint_term`` and ``pose_term`` and the ``sigma`` param of ``joint_term``. Only episodes
    that started in the current phase count towards its plateau."""

    def __init__(self, cfg: PhaseCurriculumConfig, joint_term: str = "heuristic_joint",
                 pose_term: str = "heuristic_pose") -> None:  # fmt: skip
        self.schedule = PlateauSchedule(cfg.schedule, cfg.window, cfg.threshold)
        self.joint_term, self.pose_term = joint_term, pose_term
        # data-parallel: this rank's ended episodes since the last sync (None: one process,
        # where each episode counts the moment it ends)
        self._pending: list | None = None

    def bind(self, env) -> None:
        super().bind(env)
        self.episode_phase = torch.zeros(env.num_envs, dtype=torch.long)
        self.apply()

    @property
    def index(self) -> int:
        return self.schedule.index

    def apply(self) -> None:
        s, rewards = self.schedule.current, self.env.task.reward_manager
        rewards[self.joint_term].weight = s.alpha_joint
        rewards[self.joint_term].params["sigma"] = s.sigma
        rewards[self.pose_term].weight = s.alpha_pose

    def reset(self, env_ids):
        self.episode_phase[env_ids] = self.schedule.index

    def on_episodes_end(self, env_ids, returns):
        if self._pending is not None:
            self._pending.append((returns.tolist(), self.episode_phase[env_ids].tolist()))
        elif self.schedule.add(returns.tolist(), self.episode_phase[env_ids].tolist()):
            self.apply()

    def sync(self, dist):
        """Over ranks, the plateau is decided on rank 0 from every rank's episodes (added in
        rank order once per iteration) and its schedule broadcast, so all ranks are in one
        phase. A phase then changes at an iteration's end, not mid-rollout."""
        if not dist.active:
            return
        mine, self._pending = self._pending or [], []
        gathered = dist.all_gather_objects(mine)
        if dist.is_main:
            for items in gathered:
                for returns, phases in items:
                    self.schedule.add(returns, phases)
        state = dist.broadcast_object(self.schedule.state_dict() if dist.is_main else None)
        self.schedule.load_state_dict(state)
        self.apply()

    def metrics(self) -> dict:
        s = self.schedule
        mean_new, mean_old = s.means()
        return {
            "schedule_phase": s.index, "sigma": s.current.sigma,
            "alpha_pose": s.current.alpha_pose, "alpha_joint": s.current.alpha_joint,
            # the plateau rule's inputs: mean return of the newest W episodes of this phase,
            # of the W before, and |difference| (advance when < threshold)
            "plateau_mean_new": mean_new, "plateau_mean_old": mean_old, "plateau_criterion": s.criterion(),
        }  # fmt: skip

    def trace(self, env_id):
        return {"schedule/sigma": self.schedule.current.sigma}, {}

    def state_dict(self) -> dict:
        return {"schedule": self.schedule.state_dict(), "episode_phase": self.episode_phase.clone()}

    def load_state_dict(self, state: dict) -> None:
        self.schedule.load_state_dict(state["schedule"])
        self.episode_phase.copy_(state["episode_phase"])
        self.apply()


class RewardWeightRamp(TermBase):
    """One reward weight on a ramp (Table II's arrows) from its configured weight to ``end``:
    linear, a step, or off (``RampCurriculumConfig``)."""

    def __init__(self, cfg: RampCurriculumConfig) -> None:
        self.cfg = cfg

    def bind(self, env) -> None:
        super().bind(env)
        self.start = env.task.reward_manager[self.cfg.term].weight

    def on_iteration(self, iteration):
        self.env.task.reward_manager[self.cfg.term].weight = self.cfg.at(iteration, self.start)

    def metrics(self) -> dict:
        return {f"weight/{self.cfg.term}": self.env.task.reward_manager[self.cfg.term].weight}


class LinearGain(TermBase):
    """A gain that grows linearly from 0 to 1 over ``iterations`` PPO iterations (1 from the
    start when ``iterations`` is 0). It is a function of the iteration alone, so a resumed run
    has the gain a fresh run would have; ``name`` labels its metric."""

    def __init__(self, iterations: int, name: str) -> None:
        if iterations < 0:
            raise ValueError(f"{name}: iterations must be >= 0, got {iterations}")
        self.iterations, self.name = int(iterations), name
        self.value = 1.0 if iterations == 0 else 0.0

    def on_iteration(self, iteration):
        self.value = 1.0 if self.iterations == 0 else min(1.0, iteration / self.iterations)

    def metrics(self) -> dict:
        return {f"curriculum/{self.name}": self.value}
