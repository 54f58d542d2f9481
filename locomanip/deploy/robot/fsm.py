"""The robot controller's safety state machine, one call per 50 Hz tick, free of any transport.

    wait --state--> (start) --> ramp --(done)--> hold --(run)--> run
      any state with a LowState --(stop, e-stop, stale state, bad input or output,
                                   a joint past its limit)--> damp

* **wait**: no LowState yet, or the user has not started; nothing is commanded (``tick``
  returns None: no LowCmd goes out, so the robot keeps what its own firmware does).
* **ramp**: the targets move from the measured pose to the policies' default pose over
  ``ramp_s``, with the exported Kp / Kd.
* **hold**: the default pose.
* **run**: the exported policies (``deploy.Controller``: upper, upper -> lower or
  delta -> upper -> lower), their own checks included (deploy/safety.py).
* **damp**: zero stiffness, ``damping_kd`` on every joint, the measured pose as target, no
  feed-forward. It is latched: leaving it takes a restart, as on the vendor's own damping mode.

Every command leaving here is finite, has targets inside the joints' ranges and moves no
target more than ``max_target_step_rad`` per tick (ramp and run).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np


class Mode(str, enum.Enum):
    WAIT = "wait"
    RAMP = "ramp"
    HOLD = "hold"
    RUN = "run"
    DAMP = "damp"


# what a user or a schedule can ask for; e-stop and stop both damp (stop is the orderly one)
EVENTS = ("start", "run", "stop", "estop")


@dataclass
class FsmConfig:
    ramp_s: float = 3.0  # wait -> default pose
    stale_periods: float = 2.0  # no LowState for longer than this many control periods: damp
    joint_margin_rad: float = 0.1  # a measured joint this far past its range: damp
    max_target_step_rad: float = 0.25  # per tick, ramp and run (a 12.5 rad/s target slew at 50 Hz)
    damping_kd: float = 2.0  # N m s / rad, every joint, in damp
    auto_start: bool = False  # true: wait -> ramp as soon as a LowState arrives (simulation)

    def __post_init__(self) -> None:
        for key in ("ramp_s", "stale_periods", "max_target_step_rad", "damping_kd"):
            v = getattr(self, key)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"robot.{key}={v!r}: must be a finite number > 0")
        if not (np.isfinite(self.joint_margin_rad) and self.joint_margin_rad >= 0):
            raise ValueError(f"robot.joint_margin_rad={self.joint_margin_rad!r}: must be a finite number >= 0")


@dataclass
class Sample:
    """What the controller has read of the robot at a tick (SI, the controller's joint order)."""

    t_s: float  # when it was received, on the controller's clock
    q: np.ndarray  # [n] rad
    dq: np.ndarray  # [n] rad/s
    imu_quat_wxyz: np.ndarray
    imu_gyro: np.ndarray
    remote: bytes = b""
    tick_ms: int = 0  # the LowState's own tick


@dataclass
class Command:
    """One tick's motor command, the controller's joint order."""

    mode: Mode
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    reasons: tuple[str, ...] = ()


@dataclass
class StateMachine:
    """``StateMachine(controller, FsmConfig())``; ``tick(now_s, sample, events, state_fn, cmd)``
    once per period. ``controller`` is a ``deploy.Controller``; ``state_fn(sample)`` makes the
    ``RobotState`` it reads (the estimator fills the torso and hands); ``cmd`` the ``Commands``."""

    controller: object
    cfg: FsmConfig = field(default_factory=FsmConfig)

    def __post_init__(self) -> None:
        c = self.controller
        self.mode = Mode.WAIT
        self.reasons: tuple[str, ...] = ()
        self.transitions: list[tuple[float, str, str, tuple[str, ...]]] = []  # (t, from, to, why)
        self.period_s = 1.0 / float(c.rate_hz)
        self.lo, self.hi = c.joint_range[:, 0], c.joint_range[:, 1]
        self.last_q: np.ndarray | None = None
        self._ramp_from: np.ndarray | None = None
        self._ramp_t0 = 0.0
        self._started = self.cfg.auto_start
        self._last_sample: Sample | None = None

    # -- the transitions ------------------------------------------------------------------
    def _go(self, now_s: float, mode: Mode, reasons=()) -> None:
        if mode != self.mode:
            self.transitions.append((float(now_s), self.mode.value, mode.value, tuple(reasons)))
            self.mode, self.reasons = mode, tuple(reasons)

    def damp(self, now_s: float, reasons) -> None:
        self._go(now_s, Mode.DAMP, reasons)

    def _sample_problems(self, s: Sample) -> list[str]:
        out = []
        for name in ("q", "dq", "imu_quat_wxyz", "imu_gyro"):
            if not np.isfinite(np.asarray(getattr(s, name), dtype=np.float64)).all():
                out.append(f"LowState {name} is not finite")
        if not out:
            m = self.cfg.joint_margin_rad
            past = np.flatnonzero((s.q < self.lo - m) | (s.q > self.hi + m))
            if past.size:
                names = [self.controller.joint_names[k] for k in past[:4]]
                out.append(f"joints {names} beyond their limits by more than {m} rad")
        return out

    # -- one tick ----------------------------------------------------------------------------
    def tick(self, now_s: float, sample: Sample | None, events=(), state_fn=None, cmd=None) -> Command | None:
        """The command to send this tick, or None (wait: send nothing). ``sample``: the newest
        LowState read (None if none ever came); ``events``: from ``EVENTS``."""
        events = set(events)
        unknown = events - set(EVENTS)
        if unknown:
            raise ValueError(f"robot: unknown events {sorted(unknown)}; allowed: {list(EVENTS)}")
        if sample is not None:
            self._last_sample = sample
        s = self._last_sample
        if self.mode == Mode.DAMP:
            return self._damping(s)
        if s is None:  # nothing read yet: nothing to command
            if events & {"stop", "estop"}:
                self.damp(now_s, ["e-stop" if "estop" in events else "stop"])
            return None
        if "estop" in events:
            self.damp(now_s, ["e-stop"])
        elif "stop" in events:
            self.damp(now_s, ["stop"])
        elif now_s - s.t_s > self.cfg.stale_periods * self.period_s:
            age_ms = 1e3 * (now_s - s.t_s)
            self.damp(now_s, [f"stale LowState: none for {age_ms:.0f} ms (> {self.cfg.stale_periods:g} periods)"])
        else:
            bad = self._sample_problems(s)
            if bad:
                self.damp(now_s, bad)
        if self.mode == Mode.DAMP:
            return self._damping(s)
        if self.mode == Mode.WAIT:
            if "start" in events:
                self._started = True
            if not self._started:
                return None
            self._go(now_s, Mode.RAMP, ["started"])
            self._ramp_from, self._ramp_t0 = np.asarray(s.q, np.float64).copy(), now_s
            self.last_q = self._ramp_from.copy()
        c = self.controller
        if self.mode == Mode.RAMP:
            a = min(1.0, (now_s - self._ramp_t0) / self.cfg.ramp_s)
            target = (1.0 - a) * self._ramp_from + a * c.default
            if a >= 1.0:
                self._go(now_s, Mode.HOLD, ["ramp done"])
            return self._send(now_s, Mode.RAMP if a < 1.0 else Mode.HOLD, target, s)
        if self.mode == Mode.HOLD:
            if "run" not in events:
                return self._send(now_s, Mode.HOLD, c.default.copy(), s)
            c.reset()
            self._go(now_s, Mode.RUN, ["run"])
        # run
        state = state_fn(s) if state_fn is not None else None
        jc = c.step(state, cmd)
        if not jc.status.ok:
            self.damp(now_s, ("policy: " + "; ".join(jc.status.reasons),))
            return self._damping(s)
        return self._send(now_s, Mode.RUN, np.asarray(jc.q_des, np.float64), s)

    def _send(self, now_s: float, mode: Mode, target: np.ndarray, s: Sample) -> Command:
        c = self.controller
        target = np.clip(target, self.lo, self.hi)
        if self.last_q is not None:  # the slew limit
            step = self.cfg.max_target_step_rad
            target = np.clip(target, self.last_q - step, self.last_q + step)
        if not np.isfinite(target).all():  # cannot happen after the checks above; never send it
            self.damp(now_s, ["a non-finite target"])
            return self._damping(s)
        self.last_q = target
        n = len(target)
        return Command(mode, target, np.zeros(n), np.zeros(n), c.kp.copy(), c.kd.copy(), self.reasons)  # no feed-forward

    def _damping(self, s: Sample | None) -> Command:
        c = self.controller
        n = len(c.joint_names)
        q = c.default.copy()
        if s is not None:
            meas = np.asarray(s.q, dtype=np.float64)
            good = np.isfinite(meas)
            q[good] = np.clip(meas[good], self.lo[good], self.hi[good])
        return Command(Mode.DAMP, q, np.zeros(n), np.zeros(n), np.zeros(n), np.full(n, self.cfg.damping_kd), self.reasons)
