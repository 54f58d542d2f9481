"""What the 50 Hz controller checks before it uses an input and before a target leaves it.

A robot's state can carry a NaN (a dropped encoder packet decoded as garbage), an all-zero
quaternion (a dead IMU), an absurd velocity (a glitch), and a user's command can carry any
float. Training never saw any of these, and a policy fed one returns targets that can throw the
robot. The controller therefore checks, every tick:

- the state: every array finite and of the right shape; joint positions within their range
  plus ``joint_pos_margin_rad``; joint speeds and gyro rates below their bounds; quaternions of
  norm within ``quat_norm_tol`` of 1;
- the commands: finite (a non-finite command is a bad input); a finite command outside the
  range the policy was trained on is clamped into it and reported (the operator's intent, read
  conservatively, rather than a fall from damping mid-stride);
- the outputs: every policy action finite, every joint target finite (and, with
  ``target_margin_rad`` set, within the joint's range widened by it: clamped there and reported).

A bad input or output gives the damping command (``damping``): zero stiffness, the joints'
damping gains, targets at the measured position (or the default pose where that is not
finite), and the reasons. No state of the controller is changed by such a tick.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

RUN, DAMP = "run", "damp"


@dataclass(frozen=True)
class SafetyLimits:
    """Bounds of what the controller accepts; the defaults are wide enough for any motion the
    policies were trained on (a fall included) and reject what no sensor should report."""

    joint_pos_margin_rad: float = 0.2  # beyond the joint's range: an encoder fault
    # rad/s: far above what a motor reaches (the light wrists pass 40 rad/s in the training env
    # under randomisation), so only a glitch trips it
    max_joint_vel_radps: float = 100.0
    max_gyro_radps: float = 20.0
    quat_norm_tol: float = 0.1  # |norm - 1| above this: not a rotation (a zero quaternion is 1 away)
    max_hand_pos_m: float = 1.5  # |palm position| in the torso frame (forward kinematics)
    max_torso_height_m: float = 3.0  # |torso z| of the state estimate
    # targets beyond the joint range by more than this are clamped there; None (the default):
    # not clamped, as in training, where the policies' targets pass the range (the shipped upper
    # policy's reach 0.8 rad past a shoulder's) and the PD torque is bounded by the effort limit
    target_margin_rad: float | None = None
    damping_kd: float | None = None  # N m s / rad in damping; None: each joint's own Kd

    def __post_init__(self) -> None:
        for name in ("joint_pos_margin_rad", "max_joint_vel_radps", "max_gyro_radps", "quat_norm_tol",
                     "max_hand_pos_m", "max_torso_height_m", "target_margin_rad"):  # fmt: skip
            v = getattr(self, name)
            if v is None and name == "target_margin_rad":
                continue
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"SafetyLimits.{name}={v!r}: must be a finite number > 0")
        if self.damping_kd is not None and not (np.isfinite(self.damping_kd) and self.damping_kd >= 0):
            raise ValueError(f"SafetyLimits.damping_kd={self.damping_kd!r}: must be >= 0, or None for each joint's Kd")


@dataclass(frozen=True)
class Status:
    """What a tick did: ``mode`` ``run`` (the policies' targets) or ``damp`` (the damping
    command); ``reasons``: why it damped; ``clamped``: inputs or targets moved into range."""

    mode: str = RUN
    reasons: tuple[str, ...] = ()
    clamped: tuple[str, ...] = field(default_factory=tuple)

    @property
    def ok(self) -> bool:
        return self.mode == RUN

    def __str__(self) -> str:
        return self.mode + (": " + "; ".join(self.reasons) if self.reasons else "") + (
            f" (clamped: {', '.join(self.clamped)})" if self.clamped else "")  # fmt: skip


def _array(name: str, value, shape: tuple[int, ...], problems: list[str]) -> np.ndarray | None:
    """``value`` as float64 of ``shape``, or None with the problem recorded."""
    if value is None:
        problems.append(f"{name} is missing")
        return None
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        problems.append(f"{name} is not numeric")
        return None
    if a.shape != shape:
        if a.size == int(np.prod(shape)):
            a = a.reshape(shape)
        else:
            problems.append(f"{name} has shape {a.shape}, expected {shape}")
            return None
    bad = ~np.isfinite(a)
    if bad.any():
        problems.append(f"{name} is not finite at {np.flatnonzero(bad.reshape(-1)).tolist()[:8]}")
        return None
    return a


def _quat(name: str, value, shape: tuple[int, ...], tol: float, problems: list[str]) -> None:
    q = _array(name, value, shape, problems)
    if q is not None:
        norm = np.linalg.norm(q.reshape(-1, 4), axis=-1)
        if (np.abs(norm - 1.0) > tol).any():
            problems.append(f"{name} has norm {np.round(norm, 4).tolist()}, not a rotation (tolerance {tol})")


def check_state(state, *, joint_range: np.ndarray, limits: SafetyLimits, needs_torso: bool,
                needs_hands: bool) -> list[str]:  # fmt: skip
    """The problems of a ``RobotState`` (empty: usable). ``joint_range``: [n, 2] rad."""
    n = len(joint_range)
    problems: list[str] = []
    q = _array("joint_pos", state.joint_pos, (n,), problems)
    if q is not None:
        lo, hi = joint_range[:, 0] - limits.joint_pos_margin_rad, joint_range[:, 1] + limits.joint_pos_margin_rad
        out = np.flatnonzero((q < lo) | (q > hi))
        if out.size:
            problems.append(f"joint_pos outside the joint range by more than {limits.joint_pos_margin_rad} rad "
                            f"at {out.tolist()[:8]}")  # fmt: skip
    dq = _array("joint_vel", state.joint_vel, (n,), problems)
    if dq is not None and (np.abs(dq) > limits.max_joint_vel_radps).any():
        problems.append(f"joint_vel above {limits.max_joint_vel_radps} rad/s at "
                        f"{np.flatnonzero(np.abs(dq) > limits.max_joint_vel_radps).tolist()[:8]}")  # fmt: skip
    _quat("imu_quat_wxyz", state.imu_quat_wxyz, (4,), limits.quat_norm_tol, problems)
    w = _array("imu_gyro", state.imu_gyro, (3,), problems)
    if w is not None and (np.abs(w) > limits.max_gyro_radps).any():
        problems.append(f"imu_gyro above {limits.max_gyro_radps} rad/s")
    if needs_torso:
        p = _array("torso_pos_w", state.torso_pos_w, (3,), problems)
        if p is not None and abs(p[2]) > limits.max_torso_height_m:
            problems.append(f"torso_pos_w height {p[2]:.3g} m beyond {limits.max_torso_height_m} m")
        _quat("torso_quat_w", state.torso_quat_w, (4,), limits.quat_norm_tol, problems)
    if needs_hands:
        h = _array("hand_pos_torso", state.hand_pos_torso, (2, 3), problems)
        if h is not None and (np.linalg.norm(h, axis=-1) > limits.max_hand_pos_m).any():
            problems.append(f"hand_pos_torso beyond {limits.max_hand_pos_m} m of the torso")
        _quat("hand_quat_torso", state.hand_quat_torso, (2, 4), limits.quat_norm_tol, problems)
    return problems


# Commands: (field, shape); the ranges come from the export metadata's ``command_ranges``
SCALAR_COMMANDS = ("lin_vel_x", "ang_vel_z", "force_n", "force_sign", "height_m")
ARRAY_COMMANDS = {"hand_goal_pos_torso": (2, 3), "hand_goal_quat_torso": (2, 4), "hand_ref_heading": (2, 3),
                  "hand_target_w": (2, 3)}  # fmt: skip


def check_commands(cmd, ranges: dict, limits: SafetyLimits) -> tuple[object, list[str], list[str]]:
    """(the commands to use, problems, what was clamped). ``ranges``: name -> [lo, hi] (or
    [[lo, hi] per column] for the per-hand arrays), as the policies were trained."""
    from dataclasses import replace

    problems: list[str] = []
    clamped: list[str] = []
    new = {}
    for name in SCALAR_COMMANDS:
        v = getattr(cmd, name)
        try:
            v = float(v)
        except (TypeError, ValueError):
            problems.append(f"command {name}={v!r} is not a number")
            continue
        if not np.isfinite(v):
            problems.append(f"command {name}={v} is not finite")
            continue
        if name in ranges:
            lo, hi = ranges[name]
            if not lo <= v <= hi:
                clamped.append(f"{name} {v:.4g} -> [{lo:.4g}, {hi:.4g}]")
                v = float(np.clip(v, lo, hi))
        new[name] = v
    for name, shape in ARRAY_COMMANDS.items():
        a = _array(f"command {name}", getattr(cmd, name), shape, problems)
        if a is None:
            continue
        if name == "hand_goal_quat_torso":
            norm = np.linalg.norm(a, axis=-1, keepdims=True)
            if (norm < 1.0 - limits.quat_norm_tol).any() or (norm > 1.0 + limits.quat_norm_tol).any():
                problems.append(f"command {name} has norm {np.round(norm[:, 0], 4).tolist()}, not a rotation")
                continue
            a = a / norm
        elif name in ("hand_goal_pos_torso", "hand_ref_heading"):  # positions (and a yaw) near the torso
            xyz = a[:, :3] if name == "hand_goal_pos_torso" else a[:, :2]
            r = np.linalg.norm(xyz, axis=-1, keepdims=True)
            if (r > limits.max_hand_pos_m).any():
                a = a.copy()
                a[:, : xyz.shape[1]] = xyz * np.minimum(1.0, limits.max_hand_pos_m / r)
                clamped.append(f"{name} to {limits.max_hand_pos_m} m of the torso")
            if name == "hand_ref_heading" and (np.abs(a[:, 2]) > np.pi).any():
                a = a.copy()
                a[:, 2] = np.angle(np.exp(1j * a[:, 2]))  # the yaw, wrapped into (-pi, pi]
                clamped.append(f"{name} yaw wrapped into (-pi, pi]")
        elif name in ranges:
            cols = np.asarray(ranges[name], dtype=np.float64)  # [3, 2]: per column (lo, hi)
            c = np.clip(a, cols[:, 0], cols[:, 1])
            if not np.array_equal(c, a):
                clamped.append(f"{name} into {cols.tolist()}")
            a = c
        new[name] = a.astype(np.float32)
    return (replace(cmd, **new) if not problems else cmd), problems, clamped
