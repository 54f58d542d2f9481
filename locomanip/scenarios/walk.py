"""``walk``: v* = 0.7 m/s straight for 20 s, both hands' targets at 0.9 m with zero roll and
pitch; the hands' height oscillation per hand, the heading drift and the path speed.

G^u_ref's x, y and yaw are held at the hands' default-pose values, as ``deploy sim2sim``
commands them (Alg. 1's resampling every 5 s moves the hands' mean height, which the spread would
count). Three arms: with the delta, a^h = 0, and the paper's "without the policy", a^h = 0 with
the goal held in the torso frame (our F already moves the goal with the torso's measured pose,
so a^h = 0 is a stronger baseline).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from locomanip.scenarios import measures
from locomanip.scenarios.base import TORSO_FRAME, TRANSIENT_S, WITH, ZERO, Commands, Scenario

WALK_V_MPS = 0.7


@dataclass
class Walk(Scenario):
    name: ClassVar[str] = "walk"
    keys: ClassVar[tuple[str, ...]] = ("delta", "duration_s")
    modes: ClassVar[tuple] = (WITH, ZERO, TORSO_FRAME)
    hold_goal: ClassVar[bool] = True
    lin_vel_x_mps: ClassVar[float] = WALK_V_MPS

    def commands(self, t_s: float) -> Commands:
        return Commands(lin_vel_x_mps=self.lin_vel_x_mps)

    def header(self) -> dict:
        return {"scenario": self.name, "seed": self.seed,
                "command": {"v_x_mps": self.lin_vel_x_mps, "hand_height_m": Commands().hand_height_m},
                "transient_s": TRANSIENT_S}  # fmt: skip

    def measures(self, tr: dict) -> dict:
        keep = tr["t"] >= TRANSIENT_S
        h = tr["hand_z"][keep].mean(axis=1) if keep.any() else np.zeros(0)
        return {"hand_height_oscillation_m": measures.amplitude(h),  # the mean of both hands (kept for comparison)
                "hand_height_mean_m": float(h.mean()) if h.size else float("nan"),
                **measures.per_hand_oscillation(tr["t"], tr["hand_z"], TRANSIENT_S),
                "yaw_drift_radps": measures.yaw_drift_radps(tr["t"], tr["base_yaw"], TRANSIENT_S),
                "path_speed_mps": measures.path_speed_mps(tr["t"], tr["base_xy"], TRANSIENT_S),
                "displacement_m": measures.displacement_m(tr["base_xy"])}  # fmt: skip

    def summary(self, out: dict) -> dict:
        """The reductions: of the mean of both hands (kept for comparison) and, the gate's
        measure, of the worst hand against each baseline (a^h = 0; the torso-frame goal)."""
        w = out["with_delta"]["hand_height_oscillation_m"]
        worst = {m: out[m]["hand_height_oscillation_worst_m"] for m in ("with_delta", "without_delta", "torso_frame_goal")}
        return {"reduction": measures.reduction(w, out["without_delta"]["hand_height_oscillation_m"]),
                "reduction_vs_torso_frame_goal": measures.reduction(w, out["torso_frame_goal"]["hand_height_oscillation_m"]),
                "reduction_worst_vs_zero": measures.reduction(worst["with_delta"], worst["without_delta"]),
                "reduction_worst_vs_torso_frame": measures.reduction(worst["with_delta"], worst["torso_frame_goal"])}  # fmt: skip


@dataclass
class Stand(Walk):
    """Standing (v* = 0) with the walk's hand targets: sim-to-sim's quiet case."""

    name: ClassVar[str] = "stand"
    lin_vel_x_mps: ClassVar[float] = 0.0
