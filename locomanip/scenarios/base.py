"""What every scenario is: a schedule of commands and events, its measures and its plot.

A scenario object says *what* happens (``commands(t)``, ``events(t)``) and *what is measured*
(``measures(trace)``, ``summary``); a runner says *where*: ``training.py`` drives the training
env with the torch policies, ``locomanip.deploy.sim2sim`` the ONNX controller in a 2 ms x 10
MuJoCo. Both read the same objects, so a scenario is defined once.

Measurement rules: the start transient (``TRANSIENT_S``, the robot settling from its reset
pose, which the paper leaves out as its "initial sharp drop") is left out of every statistic.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

TRANSIENT_S = 2.0
HAND_HEIGHT_M = 0.9  # the hands' world-frame target in walk, payload and squat (zero roll, pitch)
# the arms a delta scenario runs: with the delta, a^h = 0, and the paper's baseline without the
# delta-command policy (a^h = 0 with the upper policy's goal held in the torso frame)
WITH, ZERO, TORSO_FRAME = ("with_delta", True), ("without_delta", False), ("torso_frame_goal", False)


@dataclass
class Commands:
    """The commands of one instant: G^l (v*_x, w*_z, f*, push/pull sign), the hands' world-frame
    target height (the delta's G^h, zero roll and pitch) and, for the squat, the pelvis h*."""

    lin_vel_x_mps: float = 0.0
    ang_vel_z_radps: float = 0.0
    force_n: float = 0.0
    force_sign: float = 1.0
    hand_height_m: float = HAND_HEIGHT_M
    pelvis_height_m: float | None = None


@dataclass(frozen=True)
class Event:
    """Something that happens to the world at an instant: ``grasp`` (the palms take the cart's
    handle) or ``payload`` (``mass_kg`` added to the ``hand`` palm's body)."""

    name: str
    mass_kg: float = 0.0
    hand: str = "left"


@dataclass
class Scenario:
    """The base of every scenario. Subclasses set ``name`` and override what they change."""

    name: ClassVar[str] = ""
    # the command-line keys it takes (beyond seed and out), and its defaults
    keys: ClassVar[tuple[str, ...]] = ()
    modes: ClassVar[tuple[tuple[str, bool], ...]] = (WITH, ZERO)
    variant: ClassVar[str | None] = None  # the robot model variant (robot/model.py); None: the stage's
    hold_goal: ClassVar[bool] = False  # G^u_ref's x, y, yaw held at the hands' default pose, never resampled
    # the clock the schedule reads: "end" (t = (k + 1) dt, the end of step k) or "start" (t = k dt)
    clock: ClassVar[str] = "end"
    # False: the commands at t = 0 are pinned once, before the reset; True: written every step
    schedule_changes: ClassVar[bool] = False
    runner: ClassVar[str] = "delta"  # the training runner's loop: "delta", or the scenario's own

    duration_s: float = 20.0
    seed: int = 0
    delta: str | None = "pretrained:delta"
    lower: str | None = None  # a lower policy in place of the one the delta was trained with

    def start(self) -> None:
        """Forget what the last episode observed (each arm starts the schedule anew)."""

    def setup(self, ep) -> None:
        """The training runner's episode before its reset: pin the commands at t = 0."""
        ep.pin(self.commands(0.0))

    def trace_setup(self, ep):
        """Whatever ``record`` needs each step (ids, bound fields); None by default."""
        return None

    def record(self, ep, trace: dict, extra) -> None:
        """Append the scenario's own trace entries after a training-env step."""

    def commands(self, t_s: float) -> Commands:
        return Commands()

    def events(self, t_s: float, dt_s: float) -> list[Event]:
        """The events that happen in the step that reads the clock at ``t_s``."""
        return []

    def observe(self, t_s: float, obs: dict) -> None:
        """What the schedule reacts to: an event's outcome (the grasp's cart position) and, after
        a step, the cart's speed; the runners pass them in."""

    def header(self) -> dict:
        """The scenario's settings, at the top of ``scenario.json``."""
        return {"scenario": self.name, "seed": self.seed}

    def measures(self, trace: dict) -> dict:
        """One arm's numbers from its trace (``trace["t"]`` the clock of each recorded step)."""
        return {}

    def summary(self, result: dict) -> dict:
        """Numbers across the arms (a reduction against a baseline)."""
        return {}

    def plot(self, result: dict, traces: dict, path: Path) -> None:
        from locomanip.scenarios.plots import heights

        heights(self.name, traces, path)
