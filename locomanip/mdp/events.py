"""Event terms (Table III's randomisation): class terms with reset / pre-physics hooks."""

from __future__ import annotations

import torch

from locomanip.config.schema import RandomizationConfig
from locomanip.managers.managers import TermBase
from locomanip.mdp.randomization import HandPushes, ModelRandomizer, uniform


class ModelRandomization(TermBase):
    """Friction and hand mass per env, at every reset (see ``ModelRandomizer``)."""

    def __init__(self, cfg: RandomizationConfig) -> None:
        self.cfg = cfg

    def bind(self, env) -> None:
        super().bind(env)
        self.randomizer = ModelRandomizer(self.cfg, env.sim, env.info.hand_bodies)

    def reset(self, env_ids):
        self.randomizer.apply(env_ids, self.env.rng)


class HandPushEvent(TermBase):
    """A force on each hand every U(2, 5) s (Table III's "add force on hand")."""

    def __init__(self, cfg: RandomizationConfig) -> None:
        self.cfg = cfg

    def bind(self, env) -> None:
        super().bind(env)
        self.pushes = HandPushes(self.cfg, env.sim, env.info.hand_bodies, env.step_dt_s)

    def reset(self, env_ids):
        self.pushes.reset(env_ids, self.env.rng)

    def pre_physics(self):
        self.pushes.step(self.env.rng)

    def trace(self, env_id):
        p = self.pushes
        return {f"force/{side}_hand_n": float(p.force[env_id, h].norm() * (p.push_left_s[env_id, h] > 0))
                for h, side in enumerate(("left", "right"))}, {}  # fmt: skip

    def state_dict(self) -> dict:
        p = self.pushes
        return {"next_push_s": p.next_push_s.clone(), "push_left_s": p.push_left_s.clone(), "force": p.force.clone()}

    def load_state_dict(self, state: dict) -> None:
        for k in ("next_push_s", "push_left_s", "force"):
            getattr(self.pushes, k).copy_(state[k])


class InitialJointScale(TermBase):
    """Initial joint positions x U(lo, hi) of the default pose, per joint (Table III)."""

    def __init__(self, scale: tuple[float, float]) -> None:
        self.scale = scale

    def bind(self, env) -> None:
        super().bind(env)
        self.adr = torch.as_tensor(env.info.qpos_adr)
        # the float32 default widened (as before the managers): keeps runs bit-identical
        self.default = torch.as_tensor(env.info.default_joint_pos, dtype=torch.float32).double()

    def reset(self, env_ids):
        scale = uniform(self.scale, (env_ids.numel(), self.adr.numel()), self.env.rng)
        self.env.sim.field("qpos")[env_ids[:, None], self.adr] = self.default * scale


def randomization_events(cfg: RandomizationConfig) -> dict[str, TermBase]:
    """Table III's upper-body column as events, in the order they draw from ``env.rng``."""
    if not cfg.enabled:
        return {}
    return {"model": ModelRandomization(cfg), "hand_pushes": HandPushEvent(cfg),
            "initial_joints": InitialJointScale(cfg.joint_pos_scale)}  # fmt: skip


class FeetContactTracker(TermBase):
    """Per-foot contact state for the feet rewards: ``contact`` (vertical contact force above
    ``threshold_n``), ``air_time_s`` (time since lift-off), ``first_contact`` (touched down this
    step) and ``last_air_time_s`` (the air time that touchdown ended). Updated after physics."""

    def __init__(self, threshold_n: float = 1.0) -> None:
        self.threshold_n = threshold_n

    def bind(self, env) -> None:
        super().bind(env)
        n = env.num_envs
        self.contact = torch.ones(n, 2)
        self.air_time_s = torch.zeros(n, 2)
        self.last_air_time_s = torch.zeros(n, 2)
        self.first_contact = torch.zeros(n, 2)

    def reset(self, env_ids):
        self.contact[env_ids] = 1.0
        self.air_time_s[env_ids] = 0.0
        self.last_air_time_s[env_ids] = 0.0
        self.first_contact[env_ids] = 0.0

    def update(self, contact: torch.Tensor, dt: float) -> None:
        """One step with the new contact state [N, 2] (bool)."""
        contact = contact.float()
        self.first_contact = (contact > 0) & (self.contact == 0)
        self.air_time_s = torch.where(contact > 0, self.air_time_s, self.air_time_s + dt)
        self.last_air_time_s = torch.where(self.first_contact, self.air_time_s, self.last_air_time_s)
        self.first_contact = self.first_contact.float()
        self.air_time_s = torch.where(contact > 0, torch.zeros_like(self.air_time_s), self.air_time_s)
        self.contact = contact

    def post_physics(self):
        self.update(self.env.state.foot_force_w()[..., 2] > self.threshold_n, self.env.step_dt_s)

    def state_dict(self) -> dict:
        return {k: getattr(self, k).clone() for k in ("contact", "air_time_s", "last_air_time_s", "first_contact")}

    def load_state_dict(self, state: dict) -> None:
        for k, v in state.items():
            setattr(self, k, v.clone())
