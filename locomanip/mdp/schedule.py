"""The plateau-driven (alpha_pose, sigma) schedule of the upper-body heuristic reward
(Sec. IV-A): phases advance when the mean episode return stops moving."""

from __future__ import annotations

from collections import deque

from locomanip.config.schema import ScheduleStage


class PlateauSchedule:
    """Advance to the next (alpha_joint, alpha_pose, sigma) phase on a reward plateau.

    The paper: "if the reward values within the window vary by less than 1.5"; its source
    comment (after the Table IV discussion) says the *average* reward within the window
    changes by less than 1.5. Our exact reading, with ``W = window`` (100):

    - an episode return is the sum over the episode of reward x dt (IsaacLab's scale, the
      paper's simulator), and only episodes that *started* in the current phase count (an
      episode that straddles a change mixes two reward functions);
    - ``mean_new`` is the mean return of the newest W such episodes (what rsl_rl logs as the
      mean reward), ``mean_old`` the mean of the W episodes before them;
    - the criterion is ``|mean_new - mean_old|``; the schedule advances exactly when 2W
      episodes of the current phase have ended and the criterion is < ``threshold``. It is
      checked after every episode, so it fires at the first episode where it holds.

    On an advance the history is emptied. The last phase never advances.

    Why not the max - min of the window (our first reading): that measures how different the
    random goals and pushes are, not whether learning has converged; a perfect constant
    policy has a spread of ~1.9 from the pushes alone, so the rule could never fire.
    """

    def __init__(self, stages: list[ScheduleStage], window: int = 100, threshold: float = 1.5):
        if not stages:
            raise ValueError("stage.schedule is empty; give at least one {alpha_joint, alpha_pose, sigma}")
        if window < 1:
            raise ValueError(f"stage.plateau_window={window} must be >= 1")
        self.stages = list(stages)
        self.window_size = window
        self.threshold = threshold
        self.index = 0
        self.history: deque[float] = deque(maxlen=2 * window)
        self.advanced_at: list[int] = []  # episodes seen when each advance happened
        self.episodes_seen = 0

    @property
    def current(self) -> ScheduleStage:
        return self.stages[self.index]

    @property
    def is_final(self) -> bool:
        return self.index == len(self.stages) - 1

    def means(self) -> tuple[float | None, float | None]:
        """(mean of the newest W returns, mean of the W before them); None while too few."""
        h, w = list(self.history), self.window_size
        new = sum(h[-w:]) / w if len(h) >= w else None
        old = sum(h[-2 * w : -w]) / w if len(h) >= 2 * w else None
        return new, old

    def criterion(self) -> float | None:
        """|mean_new - mean_old|, or None until 2W episodes of this phase have ended."""
        new, old = self.means()
        return None if new is None or old is None else abs(new - old)

    def add(self, returns, started_in_stage) -> bool:
        """Feed finished episodes (returns and the phase index each started in); True if the
        schedule advanced."""
        advanced = False
        w = self.window_size
        for ret, stage in zip(returns, started_in_stage):
            self.episodes_seen += 1
            if int(stage) != self.index:
                continue
            self.history.append(float(ret))
            if self.is_final or len(self.history) < 2 * w:
                continue
            if self.criterion() < self.threshold:
                self.index += 1
                self.history.clear()
                self.advanced_at.append(self.episodes_seen)
                advanced = True
        return advanced

    def state_dict(self) -> dict:
        return {"index": self.index, "history": list(self.history), "advanced_at": list(self.advanced_at),
                "episodes_seen": self.episodes_seen}  # fmt: skip

    def load_state_dict(self, state: dict) -> None:
        self.index = state["index"]
        self.history = deque(state.get("history", []), maxlen=2 * self.window_size)
        self.advanced_at = list(state["advanced_at"])
        self.episodes_seen = state["episodes_seen"]
