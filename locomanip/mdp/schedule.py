"""The plateau-driven (alpha_pose, sigma) schedule of the upper-body heuristic reward
(Sec. IV-A): stages advance when a 100-episode reward window stops moving."""

from __future__ import annotations

from collections import deque

from locomanip.config.schema import ScheduleStage


class PlateauSchedule:
    """Advance to the next (alpha_joint, alpha_pose, sigma) stage on a reward plateau.

    Definition of "varies" (the paper: "if the reward values within the window vary by less
    than 1.5"): the window holds the returns of the last ``window`` finished episodes, each
    the sum over the episode of reward x dt (IsaacLab's reward scale, the paper's simulator).
    The rewards vary by ``max(window) - min(window)``. The schedule advances exactly when the
    window is full and that spread is < ``threshold``; the window is then emptied, and only
    episodes that started in the new stage enter it (an episode that straddles a change
    mixes two reward functions). The last stage never advances.
    """

    def __init__(self, stages: list[ScheduleStage], window: int = 100, threshold: float = 1.5):
        if not stages:
            raise ValueError("stage.schedule is empty; give at least one {alpha_joint, alpha_pose, sigma}")
        if window < 1:
            raise ValueError(f"stage.plateau_window={window} must be >= 1")
        self.stages = list(stages)
        self.threshold = threshold
        self.index = 0
        self.window: deque[float] = deque(maxlen=window)
        self.advanced_at: list[int] = []  # episodes seen when each advance happened
        self.episodes_seen = 0

    @property
    def current(self) -> ScheduleStage:
        return self.stages[self.index]

    def spread(self) -> float:
        return max(self.window) - min(self.window) if self.window else float("inf")

    def add(self, returns, started_in_stage) -> bool:
        """Feed finished episodes (returns and the stage index each started in); True if the
        schedule advanced."""
        advanced = False
        for ret, stage in zip(returns, started_in_stage):
            self.episodes_seen += 1
            if int(stage) != self.index:
                continue
            self.window.append(float(ret))
            if (
                self.index < len(self.stages) - 1
                and len(self.window) == self.window.maxlen
                and self.spread() < self.threshold
            ):
                self.index += 1
                self.window.clear()
                self.advanced_at.append(self.episodes_seen)
                advanced = True
        return advanced

    def state_dict(self) -> dict:
        return {"index": self.index, "window": list(self.window), "advanced_at": list(self.advanced_at),
                "episodes_seen": self.episodes_seen}  # fmt: skip

    def load_state_dict(self, state: dict) -> None:
        self.index = state["index"]
        self.window = deque(state["window"], maxlen=self.window.maxlen)
        self.advanced_at = list(state["advanced_at"])
        self.episodes_seen = state["episodes_seen"]
