"""Domain randomisation (Table III) on per-env model parameters, applied at reset."""

from __future__ import annotations

import torch

from locomanip.config.schema import RandomizationConfig


def uniform(lo_hi: tuple[float, float], shape, gen: torch.Generator) -> torch.Tensor:
    lo, hi = lo_hi
    return lo + (hi - lo) * torch.rand(shape, generator=gen, dtype=torch.float64)


class ModelRandomizer:
    """Friction and hand-link mass per env.

    MuJoCo's contact model has a single Coulomb coefficient per geom (it bounds the friction
    force both while sticking and while sliding), so Table III's static (U(0.6, 1.0)) and
    dynamic (U(0.4, 0.8)) friction cannot both be represented. We sample both as the paper
    does and write the static one, the limit that decides whether a contact slips, into
    ``geom_friction[:, 0]``; the dynamic draw is kept for logging only.

    Hand mass is scaled x U(1.0, 1.5) together with its inertia (a denser hand of the same
    shape); ``set_const`` then recomputes the derived constants of those envs.
    """

    def __init__(self, cfg: RandomizationConfig, sim, hand_bodies: tuple[int, ...]) -> None:
        self.cfg, self.sim = cfg, sim
        self.hand_bodies = list(hand_bodies)
        self.mass = sim.model_field("body_mass")
        self.inertia = sim.model_field("body_inertia")
        self.friction = sim.model_field("geom_friction")
        self.mass0 = self.mass[0, self.hand_bodies].clone()
        self.inertia0 = self.inertia[0, self.hand_bodies].clone()
        self.dynamic_friction = torch.zeros(sim.num_envs, dtype=torch.float64)

    def apply(self, env_ids: torch.Tensor, gen: torch.Generator) -> None:
        n = env_ids.numel()
        mu_s = uniform(self.cfg.static_friction, (n, 1), gen)
        self.dynamic_friction[env_ids] = uniform(self.cfg.dynamic_friction, (n,), gen)
        # .to(): the model fields are float64 on mjbatch and float32 on warp
        self.friction[env_ids, :, 0] = mu_s.to(self.friction)
        scale = uniform(self.cfg.hand_mass_scale, (n, len(self.hand_bodies)), gen)
        hands = torch.tensor(self.hand_bodies)
        self.mass[env_ids[:, None], hands] = (self.mass0 * scale).to(self.mass)
        self.inertia[env_ids[:, None], hands] = (self.inertia0 * scale[..., None]).to(self.inertia)
        self.sim.set_const(env_ids)


class HandPushes:
    """A force on each hand every U(2, 5) s, of magnitude U(0, 35) N in a uniformly random
    direction, held for ``hand_force_duration_s`` (Table III's "add force on hand").

    With ``hand_load_prob`` > 0 (ours), also a held payload: per episode and hand, with that
    probability, m ~ U(hand_load_kg) from U(hand_load_onset_s) s on, the force (0, 0, -m g)
    added to the pushes'. Nothing more is drawn from the generator at 0 (the paper's runs
    stay bit-identical)."""

    GRAVITY_MPS2 = 9.81

    def __init__(self, cfg: RandomizationConfig, sim, hand_bodies: tuple[int, ...], step_dt_s: float):
        self.cfg, self.sim, self.dt = cfg, sim, step_dt_s
        self.hand_bodies = list(hand_bodies)
        n = sim.num_envs
        self.next_push_s = torch.zeros(n, len(hand_bodies), dtype=torch.float64)
        self.push_left_s = torch.zeros(n, len(hand_bodies), dtype=torch.float64)
        self.force = torch.zeros(n, len(hand_bodies), 3, dtype=torch.float64)
        self.load_prob = float(getattr(cfg, "hand_load_prob", 0.0))
        self.load_kg = torch.zeros(n, len(hand_bodies), dtype=torch.float64)  # 0: no payload
        self.load_wait_s = torch.zeros(n, len(hand_bodies), dtype=torch.float64)  # until it is put on

    def reset(self, env_ids: torch.Tensor, gen: torch.Generator) -> None:
        n = env_ids.numel()
        self.next_push_s[env_ids] = uniform(self.cfg.hand_force_interval_s, (n, len(self.hand_bodies)), gen)
        self.push_left_s[env_ids] = 0.0
        self.force[env_ids] = 0.0
        if self.load_prob > 0.0:
            shape = (n, len(self.hand_bodies))
            on = torch.rand(shape, generator=gen, dtype=torch.float64) < self.load_prob
            self.load_kg[env_ids] = uniform(self.cfg.hand_load_kg, shape, gen) * on
            self.load_wait_s[env_ids] = uniform(self.cfg.hand_load_onset_s, shape, gen)

    def load_force_n(self) -> torch.Tensor:
        """[N, H, 3] the payloads' force on the hands now, N."""
        out = torch.zeros_like(self.force)
        out[..., 2] = -self.GRAVITY_MPS2 * self.load_kg * (self.load_wait_s <= 0.0)
        return out

    def step(self, gen: torch.Generator, gain: float = 1.0) -> None:
        self.next_push_s -= self.dt
        self.push_left_s -= self.dt
        start = self.next_push_s <= 0.0  # [N, H]
        k = int(start.sum())
        if k:
            direction = torch.randn(k, 3, generator=gen, dtype=torch.float64)
            direction /= direction.norm(dim=-1, keepdim=True).clamp_min(1e-9)
            magnitude = uniform(self.cfg.hand_force_n, (k, 1), gen)
            if gain != 1.0:  # a curriculum's share of the full disturbance
                magnitude = magnitude * gain
            self.force[start] = direction * magnitude
            self.push_left_s[start] = self.cfg.hand_force_duration_s
            self.next_push_s[start] = uniform(self.cfg.hand_force_interval_s, (k,), gen)
        active = (self.push_left_s > 0.0)[..., None]
        xfrc = self.sim.field("xfrc_applied")
        f = torch.where(active, self.force, torch.zeros_like(self.force))
        if self.load_prob > 0.0:
            self.load_wait_s -= self.dt
            f = f + self.load_force_n()
        xfrc[:, self.hand_bodies, 0:3] = f.to(xfrc)
