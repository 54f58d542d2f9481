"""Term managers: each owns one kind of term of a stage (observations, rewards,
terminations, events, commands, curricula): building them from config, computing them,
resetting them, their state for checkpoints and their metrics. ``ManagerTask`` composes them
into the ``Task`` that ``G1Env`` runs, so neither the env nor the trainer knows which stage
it runs. Terms themselves live in ``locomanip/mdp/``: plain ``(env, **params)`` functions,
or small classes with the same hooks as their manager, picked by name."""

from locomanip.managers.managers import (
    CommandManager,
    CurriculumManager,
    EventManager,
    ObservationManager,
    RewardManager,
    RewardTerm,
    TerminationManager,
)
from locomanip.managers.task import ManagerTask

__all__ = [
    "CommandManager", "CurriculumManager", "EventManager", "ManagerTask", "ObservationManager",
    "RewardManager", "RewardTerm", "TerminationManager",
]  # fmt: skip
