"""A frozen actor that drives some of the env's joints while the learner drives the rest."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded
from torchrl.envs import Transform


class FrozenPolicyAction(Transform):
    """Runs a frozen actor on its own observation keys and writes its action into its joints'
    slots of the env's action; the learner's action fills the other slots, in order.

    ``actor``: obs [N, d] -> (loc, scale), e.g. ``rl.policy.load_actor(...).net``; its mean is
    used (no exploration noise). ``obs_keys``: the env keys it reads, concatenated in order
    (rename a checkpoint's own keys with ``load_actor``'s ``obs_keys``). ``action_ids``: the
    positions in the env's action [N, A] that its outputs fill. The action spec seen from
    outside shrinks from A to A - len(action_ids). The actor's parameters are frozen and it runs
    under ``torch.no_grad``: no gradient ever reaches it. ``gain``: an optional callable
    returning a factor on the frozen action (a curriculum's ramp; the action is an offset from
    the default pose, so gain 0 holds those joints at the default pose).

    ``ema`` in (0, 1] with ``prev_key``: an exponential low-pass on the frozen action,
    ``a = ema * a_policy + (1 - ema) * a_prev``, where ``a_prev`` is the env observation
    ``prev_key`` holding the action these joints were given last step (e.g. ``last_action`` of
    their slice). The filter's state is that observation, so it resets with the env (to the
    default pose) and a checkpoint of the env resumes it exactly. ``ema=1`` is no filter.

    ``query``: an optional module that asks ``actor`` in its own way (``rl.per_arm.PerArmQuery``,
    which holds ``actor`` as its ``net``); it is run in place of ``actor``. It is held outside
    the module tree, so the env's state_dict has the same ``actor.*`` keys whatever the query.
    A checkpoint keeps none of them (``transform_state``): the weights come from the pinned file,
    so a run resumes with another query or another frozen policy.
    """

    def __init__(self, actor: torch.nn.Module, obs_keys: list[str], action_ids: list[int], gain=None,
                 ema: float = 1.0, prev_key: str | None = None, query: torch.nn.Module | None = None) -> None:  # fmt: skip
        super().__init__(in_keys=[], out_keys=[], in_keys_inv=["action"], out_keys_inv=["action"])
        if not 0.0 < ema <= 1.0:
            raise ValueError(f"FrozenPolicyAction ema={ema!r}: must be in (0, 1] (1 = no filter)")
        if ema < 1.0 and prev_key is None:
            raise ValueError("FrozenPolicyAction: ema < 1 needs prev_key, the observation of the last action")
        self.actor = actor.eval().requires_grad_(False)
        self.obs_keys = list(obs_keys)
        self.register_buffer("action_ids", torch.as_tensor(action_ids, dtype=torch.long))
        self._learner_ids: torch.Tensor | None = None
        self.gain = gain
        self.ema, self.prev_key = float(ema), prev_key
        if query is not None and getattr(query, "net", None) is not actor:
            raise ValueError("FrozenPolicyAction query: must wrap this actor (query.net is actor)")
        self._query = (query.eval().requires_grad_(False),) if query is not None else ()

    def _ids(self, total: int) -> torch.Tensor:
        if self._learner_ids is None or self._learner_ids.numel() + self.action_ids.numel() != total:
            mask = torch.ones(total, dtype=torch.bool)
            mask[self.action_ids] = False
            self._learner_ids = mask.nonzero().flatten()
        return self._learner_ids

    def transform_action_spec(self, action_spec):
        spec = action_spec["action"] if "action" in action_spec.keys() else action_spec  # noqa: SIM118
        total = spec.shape[-1]
        if self.action_ids.numel() and (self.action_ids.max() >= total or self.action_ids.min() < 0):
            raise ValueError(f"FrozenPolicyAction: action_ids {self.action_ids.tolist()} outside the env's {total} actions")
        keep = self._ids(total)
        low, high = spec.space.low[..., keep], spec.space.high[..., keep]
        new = Bounded(low=low, high=high, shape=(*spec.shape[:-1], keep.numel()), dtype=spec.dtype)
        if "action" in action_spec.keys():  # noqa: SIM118 (a TensorSpec, not a dict)
            action_spec = action_spec.clone()
            action_spec["action"] = new
            return action_spec
        return new

    @torch.no_grad()
    def frozen_action(self, tensordict: TensorDictBase) -> torch.Tensor:
        obs = torch.cat([tensordict.get(k) for k in self.obs_keys], dim=-1)
        if self._query:
            query = self._query[0]
            if next(query.buffers()).device != obs.device:  # follows this transform to the env's device
                query.to(obs.device)
            loc, _ = query(obs)
        else:
            loc, _ = self.actor(obs)
        if self.gain is not None:
            g = float(self.gain())
            if g != 1.0:
                loc = loc * g
        if self.ema < 1.0:
            loc = self.ema * loc + (1.0 - self.ema) * tensordict.get(self.prev_key).to(loc.dtype)
        return loc

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        learner = tensordict.get("action")
        total = learner.shape[-1] + self.action_ids.numel()
        full = learner.new_zeros(*learner.shape[:-1], total)
        full[..., self._ids(total)] = learner
        full[..., self.action_ids] = self.frozen_action(tensordict).to(full.dtype)
        tensordict.set("action", full)
        return tensordict


class FrozenPolicySplit(FrozenPolicyAction):
    """Two frozen actors on the same joints, split by env: the first ``first_envs`` envs take
    ``other``'s action, the rest ``base``'s (the delta stage's ``squat_share``: the squat policy
    on some envs, the walking policy on the others). Both run on every env, so each keeps
    reading its own keys; only the rows written differ."""

    def __init__(self, base: FrozenPolicyAction, other: FrozenPolicyAction, first_envs: int) -> None:
        if not torch.equal(base.action_ids, other.action_ids):
            raise ValueError(f"FrozenPolicySplit: the two actors fill different joints ({base.action_ids.tolist()} "
                             f"and {other.action_ids.tolist()})")  # fmt: skip
        if first_envs < 0:
            raise ValueError(f"FrozenPolicySplit first_envs={first_envs!r}: must be >= 0")
        super().__init__(base.actor, base.obs_keys, base.action_ids.tolist(), gain=base.gain, ema=base.ema,
                         prev_key=base.prev_key, query=base._query[0] if base._query else None)  # fmt: skip
        # held outside the module tree: its weights stay out of the env's state_dict, so a run
        # that adds the split resumes from a checkpoint without it (they come from its pinned file)
        self._other = (other,)
        self.first_envs = int(first_envs)

    @property
    def other(self) -> FrozenPolicyAction:
        return self._other[0]

    @torch.no_grad()
    def frozen_action(self, tensordict: TensorDictBase) -> torch.Tensor:
        out = super().frozen_action(tensordict)
        k = self.first_envs
        if k:
            if self.other.action_ids.device != out.device:  # follows this transform to the env's device
                self.other.to(out.device)
            out = out.clone()
            out[..., :k, :] = self.other.frozen_action(tensordict)[..., :k, :].to(out.dtype)
        return out


def frozen_weight_keys(transform) -> set[str]:
    """The ``state_dict`` keys of the frozen actors' weights inside ``transform`` (a ``Compose``
    or a single transform): what the env was built with from the pinned policy files, which a
    checkpoint of the env must neither keep nor restore (``transform_state``)."""
    keys: set[str] = set()
    for name, module in transform.named_modules():
        if isinstance(module, FrozenPolicyAction):
            prefix = f"{name}.actor." if name else "actor."
            keys |= {prefix + k for k in module.actor.state_dict()}
    return keys


def transform_state(transform) -> dict:
    """The transforms' state a checkpoint keeps: every buffer (the force curriculum, its
    generator) except the frozen actors' weights. Those come from the files the run's config
    names and pins, so a branch that names another frozen policy runs that one."""
    frozen = frozen_weight_keys(transform)
    return {k: v for k, v in transform.state_dict().items() if k not in frozen}


def load_transform_state(transform, saved: dict) -> None:
    """Restore ``transform_state``'s output; the frozen weights a checkpoint from before it
    carries are ignored (the env's own, from the pinned files, stay)."""
    frozen = frozen_weight_keys(transform)
    state = transform.state_dict()
    state.update({k: v for k, v in saved.items() if k not in frozen})
    transform.load_state_dict(state)
