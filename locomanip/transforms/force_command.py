"""The force command f* of the lower-body stage: sampling, observation, reaction wrench and
curriculum state, as one TorchRL transform. The lower stage supplies the rule."""

from __future__ import annotations

from typing import Protocol

import torch
from tensordict import TensorDictBase
from torchrl.data import Unbounded
from torchrl.envs import Transform

from locomanip.sim.device import generator


class ForceRule(Protocol):
    """What a stage decides about the force; ``ForceCommand`` owns the plumbing."""

    def sample(self, n: int, f_max: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
        """f* [n] in N for ``n`` envs starting a command cycle (``f_max`` [n])."""

    def wrench(self, tensordict: TensorDictBase, force: torch.Tensor) -> torch.Tensor:
        """The wrench [N, n_bodies, 6] (world frame) that the env applies, from the current
        observation and f* [N]."""

    def on_step(self, next_tensordict: TensorDictBase, command: ForceCommand) -> None:
        """Accumulate whatever the curriculum's conditions need over a cycle."""

    def on_cycle_end(self, env_ids: torch.Tensor, command: ForceCommand) -> torch.Tensor:
        """The new f_max [len(env_ids)] of envs whose cycle just ended."""


class ForceCommand(Transform):
    """Samples f* per env per command cycle of ``cycle_steps`` policy steps (and at reset),
    exposes it as the observation ``force_command`` [N, 1] (N), writes the rule's reaction
    wrench into the action tensordict as ``"wrench"`` (which ``G1Env`` applies to its
    ``wrench_bodies``), and keeps the curriculum state ``f_max`` [N] per env.

    Its state (f*, f_max, the cycle counters and its generator) lives in the transform's
    ``state_dict``, which the trainer checkpoints with the env. The ``"wrench"`` entry is
    removed from the action spec seen from outside: the learner never outputs it.
    """

    SCOPES = ("env", "global")
    SIGN_OBS = ("always", "with_force")

    def __init__(self, rule: ForceRule, num_envs: int, cycle_steps: int, f_max_init_n: float = 0.0,
                 seed: int = 0, obs_key: str = "force_command", scope: str = "env",
                 sign_obs: str = "always") -> None:  # fmt: skip
        super().__init__(in_keys=[], out_keys=[obs_key], in_keys_inv=[], out_keys_inv=[])
        if cycle_steps < 1:
            raise ValueError(f"force command cycle_steps={cycle_steps} must be >= 1")
        if scope not in self.SCOPES:
            raise ValueError(f"stage.force.scope={scope!r}; allowed: {list(self.SCOPES)}")
        if sign_obs not in self.SIGN_OBS:
            raise ValueError(f"stage.force.sign_obs={sign_obs!r}; allowed: {list(self.SIGN_OBS)}")
        # with_force: the observed sign is 0 while f* = 0 (no force, nothing to lean against);
        # the reaction's sign is the rule's either way
        self.sign_obs = sign_obs
        # env: f_max[i] moves on env i's cycles. global: every env holds the same f_max, and
        # the paper's update runs on it once per step in which any ended cycle meets C; C_force
        # (f* = f_max) then fails for the cycles sampled before the raise, so it climbs at most
        # delta f per cycle length and stalls where no cycle at f_max passes.
        self.scope = scope
        self.rule, self.cycle_steps, self.obs_key = rule, cycle_steps, obs_key
        self.f_max_init_n = float(f_max_init_n)
        self.register_buffer("force", torch.zeros(num_envs))
        self.register_buffer("f_max", torch.full((num_envs,), float(f_max_init_n)))
        self.register_buffer("cycle_step", torch.zeros(num_envs, dtype=torch.long))
        self.register_buffer("cycles_done", torch.zeros((), dtype=torch.long))
        self.gen = generator(seed)

    # --- the public face: what eval and the scenarios command ------------------------------
    def pin(self, force_n: float, sign: float = 1.0) -> None:
        """Every env's f* is ``force_n`` with push/pull ``sign`` from its next cycle (or reset)
        on, instead of the rule's draw."""
        self.rule.fixed = (float(force_n), float(sign))

    def hold(self, force_n: float, sign: float = 1.0) -> None:
        """``pin`` and set f* and the sign now, mid-cycle (a scenario's schedule)."""
        self.pin(force_n, sign)
        self.force[:] = force_n
        if hasattr(self.rule, "sign"):
            self.rule.sign[:] = sign

    # the generator is part of the state: a resumed run draws the same forces
    def get_extra_state(self):
        rule = self.rule.state_dict() if hasattr(self.rule, "state_dict") else {}
        return {"gen": self.gen.get_state(), "rule": rule}

    def set_extra_state(self, state) -> None:
        self.gen.set_state(state["gen"])
        if state.get("rule") and hasattr(self.rule, "load_state_dict"):
            self.rule.load_state_dict(state["rule"])
        # (called after the buffers are loaded) without the curriculum f_max is the config's
        # constant, not state: a curriculum run branched into ablation=no_curriculum samples
        # from U(0, 50 N) from its first step, not from its checkpoint's f_max
        if not getattr(self.rule, "curriculum", True):
            self.f_max.fill_(self.f_max_init_n)
        elif self.scope == "global":
            # a per-env checkpoint branched into the global scope starts from its weakest env
            self.f_max.fill_(float(self.f_max.min()))

    def _new_cycle(self, ids: torch.Tensor) -> None:
        if ids.numel():
            if hasattr(self.rule, "start_cycle"):  # e.g. the push/pull sign, the cycle's start pose
                self.rule.start_cycle(ids, self.gen)
            self.force[ids] = self.rule.sample(ids.numel(), self.f_max[ids], self.gen).to(self.force.dtype)
            self.cycle_step[ids] = 0

    # --- specs --------------------------------------------------------------------------
    def transform_observation_spec(self, observation_spec):
        observation_spec[self.obs_key] = Unbounded(shape=(*observation_spec.shape, 1), dtype=torch.float32)
        if hasattr(self.rule, "sign"):
            observation_spec["force_sign"] = Unbounded(shape=(*observation_spec.shape, 1), dtype=torch.float32)
        return observation_spec

    def transform_action_spec(self, action_spec):
        if "wrench" in action_spec.keys():
            action_spec = action_spec.clone()
            del action_spec["wrench"]
        return action_spec

    # --- data flow ----------------------------------------------------------------------
    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        next_tensordict.set(self.obs_key, self.force[:, None].clone())
        if hasattr(self.rule, "sign"):  # +1 push, -1 pull (a rule's extension of G^l)
            sign = self.rule.sign
            if self.sign_obs == "with_force":
                sign = torch.where(self.force > 0, sign, torch.zeros_like(sign))
            next_tensordict.set("force_sign", sign[:, None].clone())
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        mask = tensordict.get("_reset", None) if tensordict is not None else None
        ids = torch.arange(self.force.numel()) if mask is None else mask.reshape(-1).nonzero().flatten()
        self._new_cycle(ids)
        return self._call(tensordict_reset)

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        self.rule.on_step(next_tensordict, self)
        self.cycle_step += 1
        ended = (self.cycle_step >= self.cycle_steps).nonzero().flatten()
        if ended.numel():
            new = self.rule.on_cycle_end(ended, self).to(self.f_max.dtype)
            if self.scope == "global":
                self.f_max.fill_(float(new.max()))  # all envs share it: max = raised if any passed
            else:
                self.f_max[ended] = new
            self.cycles_done += ended.numel()
            self._new_cycle(ended)
        return self._call(next_tensordict)

    # False: f* stays an observation but no reaction is applied (the cart scenarios, where the
    # force on the robot comes from the cart through its hands)
    apply_wrench: bool = True

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        w = self.rule.wrench(tensordict, self.force).to(torch.float32)
        tensordict.set("wrench", w if self.apply_wrench else torch.zeros_like(w))
        return tensordict

    def sync(self, dist) -> None:
        """Data-parallel training: the global scope's one f_max is the largest over ranks (a
        raise on any rank raises it everywhere, as any env's passing cycle does on one)."""
        if dist.active and self.scope == "global":
            self.f_max.copy_(dist.all_reduce_max_(self.f_max.clone()))

    def checkpoint_info(self) -> dict[str, float]:
        """The header a checkpoint carries for this transform (its mean f_max)."""
        return {"curriculum_fmax_n": float(self.f_max.mean())}

    def metrics(self) -> dict[str, float]:
        extra = self.rule.metrics() if hasattr(self.rule, "metrics") else {}
        q = torch.quantile(self.f_max, torch.tensor([0.1, 0.5, 0.9]))
        return {**extra, "force/f_max_mean_n": float(self.f_max.mean()), "force/f_max_min_n": float(self.f_max.min()),
                "force/f_max_p10_n": float(q[0]), "force/f_max_p50_n": float(q[1]), "force/f_max_p90_n": float(q[2]),
                "force/share_at_cap": float((self.f_max >= getattr(self.rule, "cap_n", float("inf"))).float().mean()),
                "force/command_mean_n": float(self.force.mean()), "force/cycles_done": int(self.cycles_done)}  # fmt: skip


def find_force_command(env) -> ForceCommand | None:
    """The ``ForceCommand`` of a transformed env (None where the stage has no force command)."""
    return next((t for t in env.transform.transforms if isinstance(t, ForceCommand)), None)
