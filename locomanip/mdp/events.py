"""Event terms (Table III's randomisation): class terms with reset / pre-physics hooks."""

from __future__ import annotations

import torch

from locomanip.config.schema import RandomizationConfig
from locomanip.managers.managers import TermBase
from locomanip.mdp.randomization import HandPushes, ModelRandomizer, uniform


def _gain(gain) -> float:
    """The current value of an optional curriculum gain (an object with ``.value``)."""
    return 1.0 if gain is None else float(gain.value)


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

    def __init__(self, cfg: RandomizationConfig, gain=None) -> None:
        self.cfg = cfg
        self.gain = gain

    def bind(self, env) -> None:
        super().bind(env)
        self.pushes = HandPushes(self.cfg, env.sim, env.info.hand_bodies, env.step_dt_s)

    def reset(self, env_ids):
        self.pushes.reset(env_ids, self.env.rng)

    def pre_physics(self):
        self.pushes.step(self.env.rng, _gain(self.gain))

    def trace(self, env_id):
        p = self.pushes
        return {f"force/{side}_hand_n": float(p.force[env_id, h].norm() * (p.push_left_s[env_id, h] > 0))
                for h, side in enumerate(("left", "right"))}, {}  # fmt: skip

    def state_dict(self) -> dict:
        p = self.pushes
        out = {"next_push_s": p.next_push_s.clone(), "push_left_s": p.push_left_s.clone(), "force": p.force.clone()}
        if p.load_prob > 0.0:
            out.update(load_kg=p.load_kg.clone(), load_wait_s=p.load_wait_s.clone())
        return out

    def load_state_dict(self, state: dict) -> None:
        for k in ("next_push_s", "push_left_s", "force"):
            getattr(self.pushes, k).copy_(state[k])
        for k in ("load_kg", "load_wait_s"):  # absent from a run without payloads: none until the next reset
            if k in state:
                getattr(self.pushes, k).copy_(state[k])


class InitialJointScale(TermBase):
    """Initial joint positions x U(lo, hi) of the default pose, per joint (Table III).
    ``gain`` (optional, e.g. a ``LinearGain`` curriculum) shrinks the deviation from 1."""

    def __init__(self, scale: tuple[float, float], gain=None) -> None:
        self.scale = scale
        self.gain = gain

    def bind(self, env) -> None:
        super().bind(env)
        self.adr = torch.as_tensor(env.info.qpos_adr)
        # the float32 default widened (as before the managers): keeps runs bit-identical
        self.default = torch.as_tensor(env.info.default_joint_pos, dtype=torch.float32).double()

    def reset(self, env_ids):
        scale = uniform(self.scale, (env_ids.numel(), self.adr.numel()), self.env.rng)
        g = _gain(self.gain)
        if g != 1.0:  # (1 + (u - 1)) is not always u in floating point: keep gain-1 runs exact
            scale = 1.0 + (scale - 1.0) * g
        self.env.sim.field("qpos")[env_ids[:, None], self.adr] = (self.default * scale).to(self.env.sim.field("qpos"))


class ActionDelay(TermBase):
    """Ours (``stage.randomization.action_delay_ms``): the actuation latency. Each episode
    draws k physics substeps, uniform over the integers from round(lo / dt) to round(hi / dt)
    (dt the physics timestep); for the first k substeps of every policy step the step before's
    PD targets stay in force (``G1Env`` reads ``Task.action_delay_substeps``). Added only where
    hi > 0, so the paper's configuration draws nothing more from ``env.rng``."""

    def __init__(self, delay_ms: tuple[float, float]) -> None:
        self.delay_ms = tuple(delay_ms)

    def bind(self, env) -> None:
        super().bind(env)
        self.dt_ms = env.model.opt.timestep * 1e3
        self.lo, self.hi = (round(v / self.dt_ms) for v in self.delay_ms)
        if self.hi > env.sim.decimation:
            raise ValueError(f"stage.randomization.action_delay_ms={list(self.delay_ms)}: must be at most one "
                             f"policy step ({env.step_dt_s * 1e3:g} ms)")  # fmt: skip
        self.substeps = torch.zeros(env.num_envs, dtype=torch.long)
        env.task.action_delay_substeps = self.substeps

    def reset(self, env_ids):
        self.substeps[env_ids] = torch.randint(self.lo, self.hi + 1, (env_ids.numel(),), generator=self.env.rng)

    def metrics(self) -> dict:  # the mean drawn latency over the envs, ms
        return {"randomization/action_delay_ms": float(self.substeps.double().mean()) * self.dt_ms}

    def state_dict(self) -> dict:
        return {"substeps": self.substeps.clone()}

    def load_state_dict(self, state: dict) -> None:
        self.substeps.copy_(state["substeps"])


def with_action_delay(cfg: RandomizationConfig, events: dict[str, TermBase]) -> dict[str, TermBase]:
    """``events`` plus the actuation latency, last (its draws follow Table III's), where the
    config asks for one."""
    if cfg.action_delay_ms[1] > 0:
        events = {**events, "action_delay": ActionDelay(cfg.action_delay_ms)}
    return events


def randomization_events(cfg: RandomizationConfig) -> dict[str, TermBase]:
    """Table III's upper-body column as events, in the order they draw from ``env.rng``."""
    if not cfg.enabled:
        return {}
    return start_only(cfg, with_action_delay(cfg, {
        "model": ModelRandomization(cfg), "hand_pushes": HandPushEvent(cfg),
        "initial_joints": InitialJointScale(cfg.joint_pos_scale)}))  # fmt: skip


START_EVENTS = ("initial_joints", "root_velocity")  # what ``start_only`` keeps


def start_only(cfg: RandomizationConfig, events: dict[str, TermBase]) -> dict[str, TermBase]:
    """``events`` less everything but the start's draws where ``cfg.start_only`` is set."""
    return {k: v for k, v in events.items() if k in START_EVENTS} if cfg.start_only else events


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


class BodyMassOffset(TermBase):
    """Adds U(lo, hi) kg to one body's mass at every reset (Table III: torso mass +-5 kg),
    inertia scaled with it."""

    def __init__(self, body: str, offset_kg: tuple[float, float]) -> None:
        self.body, self.offset_kg = body, offset_kg

    def bind(self, env) -> None:
        super().bind(env)
        self.bid = env.model.body(self.body).id
        self.mass = env.sim.model_field("body_mass")
        self.inertia = env.sim.model_field("body_inertia")
        self.mass0 = float(self.mass[0, self.bid])
        self.inertia0 = self.inertia[0, self.bid].clone()

    def reset(self, env_ids):
        m = self.mass0 + uniform(self.offset_kg, (env_ids.numel(),), self.env.rng)
        self.mass[env_ids, self.bid] = m.to(self.mass)
        self.inertia[env_ids, self.bid] = (self.inertia0 * (m / self.mass0)[:, None]).to(self.inertia)
        self.env.sim.set_const(env_ids)


class RootVelocityReset(TermBase):
    """Root linear xy velocity and yaw rate ~ U(lo, hi) at reset (Table III: U(-0.5, 0.5) m/s)."""

    def __init__(self, velocity: tuple[float, float], gain=None) -> None:
        self.velocity = velocity
        self.gain = gain

    def reset(self, env_ids):
        qvel = self.env.sim.field("qvel")
        v = uniform(self.velocity, (env_ids.numel(), 3), self.env.rng)
        g = _gain(self.gain)
        if g != 1.0:
            v = v * g
        v = v.to(qvel)
        qvel[env_ids, 0] = v[:, 0]
        qvel[env_ids, 1] = v[:, 1]
        qvel[env_ids, 5] = v[:, 2]


class PushRobot(TermBase):
    """Every U(10, 15) s, set the root's xy velocity to U(-1, 1) m/s (Table III's push; the
    IsaacLab push_by_setting_velocity event)."""

    def __init__(self, interval_s: tuple[float, float], velocity: tuple[float, float], gain=None) -> None:
        self.interval_s, self.velocity = interval_s, velocity
        self.gain = gain

    def bind(self, env) -> None:
        super().bind(env)
        self.next_s = torch.zeros(env.num_envs, dtype=torch.float64)

    def reset(self, env_ids):
        self.next_s[env_ids] = uniform(self.interval_s, (env_ids.numel(),), self.env.rng)

    def pre_physics(self):
        self.next_s -= self.env.step_dt_s
        due = (self.next_s <= 0).nonzero().flatten()
        if due.numel():
            qvel = self.env.sim.field("qvel")
            v = uniform(self.velocity, (due.numel(), 2), self.env.rng)
            g = _gain(self.gain)
            qvel[due, 0:2] = (v * g if g != 1.0 else v).to(qvel)
            self.next_s[due] = uniform(self.interval_s, (due.numel(),), self.env.rng)

    def state_dict(self) -> dict:
        return {"next_s": self.next_s.clone()}

    def load_state_dict(self, state: dict) -> None:
        self.next_s.copy_(state["next_s"])


class GaitClock(TermBase):
    """A gait phase per env (ours, after unitree_rl_gym's G1 recipe; off in the paper's
    configuration): phi in [0, 1) advances by dt / ``period_s`` every step from 0 at reset; the
    right leg runs ``offset`` behind the left; a leg is in stance while its phase is below
    ``stance``. The policy observes it (``gait_phase``) and ``gait_contact`` rewards feet
    whose contact matches it, which gives a walking gait a reward before it tracks anything."""

    def __init__(self, period_s: float = 0.8, offset: float = 0.5, stance: float = 0.55) -> None:
        self.period_s, self.offset, self.stance = period_s, offset, stance

    def bind(self, env) -> None:
        super().bind(env)
        self.phase = torch.zeros(env.num_envs)

    def reset(self, env_ids):
        self.phase[env_ids] = 0.0

    def post_physics(self):
        self.phase = (self.phase + self.env.step_dt_s / self.period_s) % 1.0

    def leg_phase(self) -> torch.Tensor:  # [N, 2] left, right
        return torch.stack((self.phase, (self.phase + self.offset) % 1.0), -1)

    def stance_legs(self) -> torch.Tensor:  # [N, 2] bool
        return self.leg_phase() < self.stance

    def swing_progress(self) -> torch.Tensor:  # [N, 2] in [0, 1): 0 in stance, then along the swing
        return ((self.leg_phase() - self.stance) / (1.0 - self.stance)).clamp(min=0.0)

    def state_dict(self) -> dict:
        return {"phase": self.phase.clone()}

    def load_state_dict(self, state: dict) -> None:
        self.phase.copy_(state["phase"])
