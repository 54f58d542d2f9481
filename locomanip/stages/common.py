"""Helpers every stage builder uses: reward terms by name from ``stage.rewards``."""

from __future__ import annotations

from locomanip.managers import RewardManager, RewardTerm
from locomanip.mdp.rewards import REWARDS


def reward_manager(rewards_cfg, only_positive: bool = False) -> RewardManager:
    """``stage.rewards`` -> RewardManager; an unknown name fails naming the choices."""
    terms = {}
    for name, term in rewards_cfg.items():
        func = term.func or name
        if func not in REWARDS:
            raise ValueError(f"stage.rewards.{name}: no reward term {func!r}; allowed: {sorted(REWARDS)}")
        terms[name] = RewardTerm(REWARDS[func], float(term.weight), dict(term.params))
    return RewardManager(terms, only_positive=only_positive)
