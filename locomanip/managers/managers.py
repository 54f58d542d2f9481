"""The six term managers. Class terms (events, commands, curricula) share one small
protocol: ``bind(env)``, ``reset(env_ids)``, ``pre_physics()``, ``post_physics()``,
``on_iteration(it)``, ``on_episodes_end(env_ids, returns)``, ``sync(dist)``, ``metrics()``,
``trace(env_id)``, ``state_dict()`` / ``load_state_dict()``; each implements what it needs
(``TermBase``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import torch


class TermBase:
    """No-op hooks of a class term; subclasses override what they use."""

    def bind(self, env) -> None:
        self.env = env

    def reset(self, env_ids: torch.Tensor) -> None: ...

    def pre_physics(self) -> None: ...

    def post_physics(self) -> None: ...

    def on_iteration(self, iteration: int) -> None: ...

    def on_episodes_end(self, env_ids: torch.Tensor, returns: torch.Tensor) -> None: ...

    def sync(self, dist) -> None:
        """Data-parallel training only: once before the first rollout and after every update,
        make what a decision reads the same on every rank (``rl/distributed.py``'s ``dist``).
        Per-env state stays with its rank; a term that decides for all envs reduces here."""

    def metrics(self) -> dict:
        return {}

    def trace(self, env_id: int) -> tuple[dict[str, float], dict]:
        return {}, {}

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None: ...


class _ClassTermManager:
    """Ordered named class terms; hooks run in order (the order fixes the RNG stream)."""

    kind = "term"

    def __init__(self, terms: dict[str, TermBase] | None = None) -> None:
        self.terms: dict[str, TermBase] = dict(terms or {})

    def __getitem__(self, name: str) -> TermBase:
        try:
            return self.terms[name]
        except KeyError:
            raise KeyError(f"no {self.kind} named {name!r}; this stage has {sorted(self.terms)}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.terms

    def bind(self, env) -> None:
        for t in self.terms.values():
            t.bind(env)

    def reset(self, env_ids):
        for t in self.terms.values():
            t.reset(env_ids)

    def pre_physics(self):
        for t in self.terms.values():
            t.pre_physics()

    def post_physics(self):
        for t in self.terms.values():
            t.post_physics()

    def on_iteration(self, iteration):
        for t in self.terms.values():
            t.on_iteration(iteration)

    def on_episodes_end(self, env_ids, returns):
        for t in self.terms.values():
            t.on_episodes_end(env_ids, returns)

    def sync(self, dist):
        for t in self.terms.values():
            t.sync(dist)

    def metrics(self) -> dict:
        out: dict = {}
        for t in self.terms.values():
            out.update(t.metrics())
        return out

    def trace(self, env_id: int) -> tuple[dict, dict]:
        scalars, points = {}, {}
        for t in self.terms.values():
            s, p = t.trace(env_id)
            scalars.update(s)
            points.update(p)
        return scalars, points

    def state_dict(self) -> dict:
        return {name: t.state_dict() for name, t in self.terms.items()}

    def load_state_dict(self, state: dict) -> None:
        for name, t in self.terms.items():
            if name in state:
                t.load_state_dict(state[name])


class EventManager(_ClassTermManager):
    kind = "event"


class CommandManager(_ClassTermManager):
    kind = "command"


class CurriculumManager(_ClassTermManager):
    kind = "curriculum"


# --- function terms -----------------------------------------------------------------------
@dataclass
class RewardTerm:
    """``fn(env, **params) -> Tensor[N]`` times ``weight``; weight 0 is never computed.
    Curricula change ``weight`` and ``params`` in place."""

    fn: Callable[..., torch.Tensor]
    weight: float
    params: dict = field(default_factory=dict)


class RewardManager:
    """Sum of weight x term x dt: weights are in IsaacLab's convention (the paper's
    simulator), where a term's contribution per second does not depend on the step rate.

    ``only_positive``: legged_gym's ``only_positive_rewards``: the step's total is clipped at
    0 from below, and the terms named in ``after_clip`` (the termination penalty) are added
    after the clip, so a falling policy is still punished for the fall but not for every
    penalised step before it (dying early then pays less than living badly only through the
    termination term). Per-term logs stay unclipped."""

    def __init__(self, terms: dict[str, RewardTerm], only_positive: bool = False,
                 after_clip: tuple[str, ...] = ("termination",)) -> None:
        self.terms = dict(terms)
        self.only_positive = bool(only_positive)
        self.after_clip = tuple(after_clip)

    def __getitem__(self, name: str) -> RewardTerm:
        try:
            return self.terms[name]
        except KeyError:
            raise KeyError(f"no reward term {name!r}; this stage has {sorted(self.terms)}") from None

    def compute(self, env) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        total = torch.zeros(env.num_envs)
        late = torch.zeros(env.num_envs)
        dt = env.step_dt_s
        values: dict[str, torch.Tensor] = {}
        for name, term in self.terms.items():
            if term.weight == 0.0:
                continue
            value = (term.weight * dt) * term.fn(env, **term.params)
            values[name] = value
            if self.only_positive and name in self.after_clip:
                late += value
            else:
                total += value
        if self.only_positive:
            total = total.clamp_min(0.0) + late
        return total, values

    def weights(self) -> dict[str, float]:
        return {k: t.weight for k, t in self.terms.items()}

    def state_dict(self) -> dict:
        return {k: {"weight": t.weight, "params": dict(t.params)} for k, t in self.terms.items()}

    def load_state_dict(self, state: dict) -> None:
        for k, v in state.items():
            if k in self.terms:
                if isinstance(v, dict):
                    self.terms[k].weight = v["weight"]
                    self.terms[k].params.update(v["params"])
                else:  # a bare weight (the pre-manager layout)
                    self.terms[k].weight = v


class TerminationManager:
    """Named ``fn(env, **params) -> bool Tensor[N]``; an env terminates if any is true. The
    time-out is the env's (``truncated``), not a term."""

    def __init__(self, terms: dict[str, tuple[Callable[..., torch.Tensor], dict]] | None = None) -> None:
        self.terms = dict(terms or {})
        self.counts = {k: 0 for k in self.terms}
        self.last: torch.Tensor | None = None  # this step's result, for the termination penalty

    def compute(self, env) -> torch.Tensor:
        out = torch.zeros(env.num_envs, dtype=torch.bool)
        for name, (fn, params) in self.terms.items():
            hit = fn(env, **params)
            self.counts[name] += int(hit.sum())
            out |= hit
        self.last = out
        return out

    def metrics(self) -> dict:
        out = {f"termination/{k}": v for k, v in self.counts.items()}
        self.counts = {k: 0 for k in self.terms}
        return out


class ObservationManager:
    """Named ``fn(env, **params) -> Tensor[N, d]``. Dimensions are derived by evaluating each
    term once on the bound env, never restated."""

    def __init__(self, terms: dict[str, tuple[Callable[..., torch.Tensor], dict]]) -> None:
        self.terms = dict(terms)
        self._dims: dict[str, int] | None = None

    def compute(self, env) -> dict[str, torch.Tensor]:
        return {name: fn(env, **params) for name, (fn, params) in self.terms.items()}

    def dims(self, env) -> dict[str, int]:
        if self._dims is None:
            self._dims = {k: int(v.shape[-1]) for k, v in self.compute(env).items()}
        return self._dims
