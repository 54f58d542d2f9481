"""The 50 Hz chain of the paper's deployment (Sec. IV-C): delta -> upper -> lower.

Each tick reads a ``RobotState`` and the user's ``Commands`` and returns a ``JointCommand``
(targets and gains for every joint; the robot's joint PD law tau = Kp (q_des - q) - Kd dq).
The delta policy's goal composition F needs the delta-command stage (not exported yet), so
``Controller`` runs the upper and lower policies and refuses a delta policy with a clear error.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from locomanip.deploy import observations as obs_builder
from locomanip.deploy.policy import OnnxPolicy


@dataclass
class RobotState:
    """What the robot provides, joints in ``Controller.joint_names`` order (SI units)."""

    joint_pos: np.ndarray  # [29] rad
    joint_vel: np.ndarray  # [29] rad/s
    imu_quat_wxyz: np.ndarray  # [4] IMU orientation (IMU frame -> world)
    imu_gyro: np.ndarray  # [3] rad/s, IMU frame
    hand_pos_torso: np.ndarray | None = None  # [2, 3] m (policies that observe their hands)
    hand_quat_torso: np.ndarray | None = None  # [2, 4]


def _default_goal_pos():
    return np.array([[0.3, 0.2, 0.1], [0.3, -0.2, 0.1]], dtype=np.float32)


def _default_goal_quat():
    return np.array([[1.0, 0.0, 0.0, 0.0]] * 2, dtype=np.float32)


@dataclass
class Commands:
    lin_vel_x: float = 0.0  # m/s, heading frame
    ang_vel_z: float = 0.0  # rad/s
    force_n: float = 0.0  # f*, the force to exert [N]
    force_sign: float = 1.0  # +1 push (lean forward), -1 pull
    height_m: float = 0.78  # h*, pelvis height (only policies trained with the squat extension)
    hand_goal_pos_torso: np.ndarray = field(default_factory=_default_goal_pos)  # [2, 3] m, left then right
    hand_goal_quat_torso: np.ndarray = field(default_factory=_default_goal_quat)  # [2, 4]


@dataclass
class JointCommand:
    q_des: np.ndarray  # [29] rad
    kp: np.ndarray  # [29] N m / rad
    kd: np.ndarray  # [29] N m s / rad
    effort_limit: np.ndarray  # [29] N m


class Controller:
    """``Controller(lower="exported/lower.onnx", upper="exported/upper.onnx")``; ``step``
    once per 20 ms tick. ``joint_names``: the robot's joint order (default: the lower policy's
    joints then the upper policy's, the G1's own order)."""

    def __init__(self, lower: str | OnnxPolicy, upper: str | OnnxPolicy, delta: str | OnnxPolicy | None = None,
                 joint_names: list[str] | None = None) -> None:  # fmt: skip
        if delta is not None:
            raise NotImplementedError("Controller: the delta policy's goal composition needs the delta-command "
                                      "stage's export; run the upper and lower policies (delta=None)")  # fmt: skip
        self.lower = lower if isinstance(lower, OnnxPolicy) else OnnxPolicy(lower)
        self.upper = upper if isinstance(upper, OnnxPolicy) else OnnxPolicy(upper)
        for p, want in ((self.lower, "lower"), (self.upper, "upper")):
            if p.stage != want:
                raise ValueError(f"Controller: {p.path} is a {p.stage!r} policy, expected {want!r}")
        self.joint_names = list(joint_names or (self.lower.joint_names + self.upper.joint_names))
        missing = [j for j in self.lower.joint_names + self.upper.joint_names if j not in self.joint_names]
        if missing:
            raise ValueError(f"Controller: joints {missing} are not in joint_names")
        self.policies = (self.upper, self.lower)
        self.index = {p.stage: np.array([self.joint_names.index(j) for j in p.joint_names]) for p in self.policies}
        self.rate_hz = float(self.lower.meta["rate_hz"])
        n = len(self.joint_names)
        self.kp, self.kd, self.effort_limit = np.zeros(n), np.zeros(n), np.zeros(n)
        self.default = np.zeros(n)
        for p in self.policies:
            i = self.index[p.stage]
            self.kp[i], self.kd[i], self.effort_limit[i], self.default[i] = p.kp, p.kd, p.effort_limit, p.default64
        self.reset()

    def reset(self) -> None:
        self.last_action = {p.stage: np.zeros(p.act_dim, dtype=np.float32) for p in self.policies}
        self.last_obs: dict[str, np.ndarray] = {}
        self.ticks = 0  # the controller's clock (a gait phase), as training's from a reset

    def observation(self, stage: str, state: RobotState, cmd: Commands) -> np.ndarray:
        p = self.upper if stage == "upper" else self.lower
        return obs_builder.build(p, state, cmd, self.last_action[stage], self.index[stage], self.ticks / self.rate_hz)

    def step(self, state: RobotState, cmd: Commands) -> JointCommand:
        q_des = self.default.copy()
        for p in self.policies:
            o = self.observation(p.stage, state, cmd)
            self.last_obs[p.stage] = o
            a = np.clip(p(o), -p.action_clip, p.action_clip).astype(np.float32)
            self.last_action[p.stage] = a
            i = self.index[p.stage]
            q_des[i] = p.default64 + p.action_scale * a.astype(np.float64)
        self.ticks += 1
        return JointCommand(q_des, self.kp.copy(), self.kd.copy(), self.effort_limit.copy())
