"""``squat``: the hands hold 0.9 m while the pelvis command h* (the lower stage's squat extension
with its posture prior, ``experiment=lower_squat``; the paper's G^l has no height) lowers
by 10 cm over 2 s from 4 s; G^u_ref's x, y and yaw held as in ``walk``. Beside the three arms,
each part's share of the torso drop without the delta: the posture prior alone on the walking
policy (zero-shot), and the squat-trained lower policy alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from locomanip.scenarios.base import HAND_HEIGHT_M, TORSO_FRAME, TRANSIENT_S, WITH, ZERO, Commands, Scenario

SQUAT_FROM_M, SQUAT_BY_M, SQUAT_AT_S, SQUAT_OVER_S = 0.78, 0.10, 4.0, 2.0
SQUAT_LOWER = "pretrained:lower_squat"  # the squat's default lower policy (experiment=lower_squat)
PRIOR_STANCE_RAD = (0.0, 0.33, -0.155)  # pretrained:lower's measured stance (stage.height.stance_rad of lower_squat)


def squat_height_m(t_s: float) -> float:
    """h* of the squat at time ``t_s``: SQUAT_BY_M lower over SQUAT_OVER_S from SQUAT_AT_S."""
    return SQUAT_FROM_M - SQUAT_BY_M * min(1.0, max(0.0, (t_s - SQUAT_AT_S) / SQUAT_OVER_S))


def squat_torso_drop_m(t, torso_z) -> float:
    """The torso's drop from before the squat (after the start transient, before SQUAT_AT_S)
    to its end (from 1 s after h* stops)."""
    t, torso_z = np.asarray(t), np.asarray(torso_z)
    low = t >= SQUAT_AT_S + SQUAT_OVER_S + 1.0
    before = (t >= TRANSIENT_S) & (t < SQUAT_AT_S)
    return float(torso_z[before].mean() - torso_z[low].mean()) if low.any() and before.any() else float("nan")


def squat_numbers(t, torso_z, hand_z, hand_angle=None) -> dict:
    """The squat's measures from its traces (time [T] s, torso height [T] m, both hands' world
    height [T, 2] m, their roll/pitch error [T] rad): the torso's drop, and from 1 s after h*
    stops the mean |z - HAND_HEIGHT_M| of each hand, of the worse hand (the gate's: a tilted
    pair, one hand high and one low, holds its mean height and misses the pose) and of the
    two hands' mean height, and the roll/pitch error."""
    t, hand_z = np.asarray(t), np.asarray(hand_z)
    low = t >= SQUAT_AT_S + SQUAT_OVER_S + 1.0
    nan = float("nan")
    per_hand = np.abs(hand_z[low] - HAND_HEIGHT_M).mean(0) if low.any() else np.full(2, nan)
    out = {"torso_drop_m": squat_torso_drop_m(t, torso_z),
           "hand_height_error_m": float(np.abs(hand_z[low].mean(1) - HAND_HEIGHT_M).mean()) if low.any() else nan,
           "hand_height_error_left_m": float(per_hand[0]), "hand_height_error_right_m": float(per_hand[1]),
           "hand_height_error_worst_m": float(per_hand.max())}
    if hand_angle is not None:
        out["hand_orientation_error_rad"] = float(np.asarray(hand_angle)[low].mean()) if low.any() else nan
    return out


def default_squat_lower(delta_ref: str) -> str | None:
    """The delta policy's own lower policy when it has the height command (None: keep it),
    else ``SQUAT_LOWER``."""
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.scenarios.training import stage_env
    from locomanip.stages.delta import _trained_stage

    cfg, _, _ = stage_env(delta_ref, [])
    height = _trained_stage(ckpt_io.frozen_ref(cfg.stage, "lower_policy"), "lower_policy").get("height")
    return None if height is not None and height.enabled else SQUAT_LOWER


@dataclass
class Squat(Scenario):
    name: ClassVar[str] = "squat"
    keys: ClassVar[tuple[str, ...]] = ("delta", "lower", "duration_s")
    modes: ClassVar[tuple] = (WITH, ZERO, TORSO_FRAME)
    hold_goal: ClassVar[bool] = True  # as in walk: Alg. 1's resampling at 5 s would move the hands mid-squat
    duration_s: float = 10.0
    # None: the delta's own lower policy (the command line gives default_squat_lower(delta))
    lower: str | None = None

    def commands(self, t_s: float) -> Commands:
        return Commands(pelvis_height_m=squat_height_m(t_s))

    def header(self) -> dict:
        return {"scenario": self.name, "seed": self.seed, "lower": self.lower,
                "pelvis_command_m": [SQUAT_FROM_M, SQUAT_FROM_M - SQUAT_BY_M], "hand_height_m": HAND_HEIGHT_M}  # fmt: skip

    def measures(self, tr: dict) -> dict:
        return squat_numbers(tr["t"], tr["torso_z"], tr["hand_z"], tr["hand_angle"])

    def summary(self, out: dict) -> dict:
        from locomanip.scenarios.training import lower_squat_alone, stage_env

        lower = self.lower or stage_env(self.delta, [])[0].stage.lower_policy
        return {"prior_only": lower_squat_alone("pretrained:lower", self.duration_s, squat_height_m,
                                                posture_stance=PRIOR_STANCE_RAD, seed=self.seed),
                "trained_lower_alone": lower_squat_alone(lower, self.duration_s, squat_height_m, seed=self.seed)}  # fmt: skip

    def plot(self, result: dict, traces: dict, path) -> None:
        from locomanip.scenarios.plots import heights

        heights(self.name, traces, path, pelvis=True)
