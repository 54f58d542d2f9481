"""Every fact about the Unitree G1 (29 DoF) that locomanip relies on, in one place.

Joint order is the model's (and Unitree's motor-index) order: left leg, right leg, waist,
left arm, right arm. Every per-joint array below is in that order.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ASSET_DIR = Path(__file__).resolve().parent.parent / "assets" / "g1"
G1_XML = ASSET_DIR / "g1.xml"

JOINT_NAMES: tuple[str, ...] = (
    "left_hip_pitch_joint", "left_hip_roll_joint", "left_hip_yaw_joint",
    "left_knee_joint", "left_ankle_pitch_joint", "left_ankle_roll_joint",
    "right_hip_pitch_joint", "right_hip_roll_joint", "right_hip_yaw_joint",
    "right_knee_joint", "right_ankle_pitch_joint", "right_ankle_roll_joint",
    "waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint",
    "left_shoulder_pitch_joint", "left_shoulder_roll_joint", "left_shoulder_yaw_joint",
    "left_elbow_joint", "left_wrist_roll_joint", "left_wrist_pitch_joint", "left_wrist_yaw_joint",
    "right_shoulder_pitch_joint", "right_shoulder_roll_joint", "right_shoulder_yaw_joint",
    "right_elbow_joint", "right_wrist_roll_joint", "right_wrist_pitch_joint", "right_wrist_yaw_joint",
)  # fmt: skip
NUM_JOINTS = len(JOINT_NAMES)  # 29

# The paper's split (Sec. III-A): n^l = 15 lower-body joints (waist, hip, knee, ankle) and
# n^u = 14 upper-body joints (shoulder, elbow, wrist).
LOWER_JOINTS: tuple[str, ...] = JOINT_NAMES[:15]
UPPER_JOINTS: tuple[str, ...] = JOINT_NAMES[15:]
LEFT_ARM_JOINTS: tuple[str, ...] = JOINT_NAMES[15:22]
RIGHT_ARM_JOINTS: tuple[str, ...] = JOINT_NAMES[22:]
LOWER_IDX = np.arange(0, 15)
UPPER_IDX = np.arange(15, 29)

# Mirroring a left-arm joint vector onto the right arm through the torso's x-z plane: pitch
# axes (y) keep their sign, roll (x) and yaw (z) axes flip it. Order follows LEFT_ARM_JOINTS.
ARM_MIRROR_SIGN = np.array([1.0, -1.0, -1.0, 1.0, -1.0, 1.0, -1.0])

TORSO_BODY = "torso_link"
PELVIS_BODY = "pelvis"
# The model has no *_rubber_hand body; the end-effector is the palm site on the wrist-yaw link.
HAND_SITES: tuple[str, str] = ("left_palm", "right_palm")
HAND_BODIES: tuple[str, str] = ("left_wrist_yaw_link", "right_wrist_yaw_link")
ELBOW_BODIES: tuple[str, str] = ("left_elbow_link", "right_elbow_link")
FOOT_BODIES: tuple[str, str] = ("left_ankle_roll_link", "right_ankle_roll_link")
IMU_SITE = "imu_in_pelvis"


def _per_joint(values: dict[str, float], default: float | None = None) -> np.ndarray:
    """Expand a {substring: value} table to a per-joint array; first matching key wins."""
    out = []
    for name in JOINT_NAMES:
        for key, v in values.items():
            if key in name:
                out.append(v)
                break
        else:
            if default is None:
                raise KeyError(f"no entry for joint {name!r} in {list(values)}")
            out.append(default)
    return np.asarray(out, dtype=np.float64)


# Default pose [rad]: slightly bent knees so the standing robot is not at a kinematic
# singularity, elbows bent so the hands sit in front of the torso (the arm workspace centre).
DEFAULT_JOINT_POS = _per_joint(
    {
        "hip_pitch": -0.1,
        "knee": 0.3,
        "ankle_pitch": -0.2,
        "left_shoulder_roll": 0.2,
        "right_shoulder_roll": -0.2,
        "shoulder_pitch": 0.2,
        "elbow": 0.6,
    },
    default=0.0,
)

# Motor families (Unitree spec sheets, as used by mjlab's g1_constants): effort limit [N m] and
# reflected rotor inertia = armature [kg m^2] (two-stage planetary: J1 (g2 g3)^2 + J2 g3^2 + J3).
# Waist roll/pitch and ankles are 4-bar linkages driven by two 5020 motors: twice the effort
# and armature at the nominal configuration.
EFFORT_LIMIT = _per_joint(
    {
        "hip_pitch": 88.0, "hip_yaw": 88.0, "waist_yaw": 88.0,   # 7520-14
        "hip_roll": 139.0, "knee": 139.0,                       # 7520-22
        "ankle": 50.0, "waist": 50.0,                          # 2 x 5020 linkage
        "wrist_pitch": 5.0, "wrist_yaw": 5.0,                  # 4010
        "shoulder": 25.0, "elbow": 25.0, "wrist_roll": 25.0,   # 5020
    }
)  # fmt: skip
ARMATURE = _per_joint(
    {
        "hip_pitch": 0.010178, "hip_yaw": 0.010178, "waist_yaw": 0.010178,
        "hip_roll": 0.025102, "knee": 0.025102,
        "ankle": 0.007219, "waist": 0.007219,
        "wrist_pitch": 0.00425, "wrist_yaw": 0.00425,
        "shoulder": 0.003610, "elbow": 0.003610, "wrist_roll": 0.003610,
    }
)  # fmt: skip

# Joint-space PD gains, tau = Kp (q_des - q) - Kd qdot (paper Eq. 4). Chosen so the robot
# stands passively at the default pose with zero actions (tests/unit/test_robot.py):
# - legs: the standing robot is an inverted pendulum (m g h ~ 230 N m/rad) held by hip, knee and
#   ankle springs in series. Measured over 10 s with zero actions: ankle kp 40 or 100 falls,
#   ankle 200 (hip 150, knee 200) stands with 4 deg pelvis lean, and these values
#   (hip 200 / knee 300 / ankle 400) stand with < 0.1 deg lean and 1 mm sag. The ankle still
#   saturates its 50 N m limit beyond 0.125 rad error, as the real motor would.
# - waist: kp 200 keeps the heavy torso (about 1/3 of the mass) upright.
# - arms: kp 100 gives ~0.03 rad gravity sag on the shoulder, small against the 0.5 action
#   scale; the 5 N m wrist motors get kp 20 so a full action stays inside their effort limit.
# Damping ratio about 0.5-1 for the link inertias; kd never exceeds what a 5 ms explicit
# step tolerates because the PD bias is integrated implicitly (implicitfast).
KP = _per_joint(
    {
        "hip": 200.0, "knee": 300.0, "ankle": 400.0, "waist": 200.0,
        "shoulder": 100.0, "elbow": 100.0, "wrist_roll": 40.0,
        "wrist_pitch": 20.0, "wrist_yaw": 20.0,
    }
)  # fmt: skip
KD = _per_joint(
    {
        "hip": 5.0, "knee": 8.0, "ankle": 8.0, "waist": 5.0,
        "shoulder": 2.0, "elbow": 2.0, "wrist_roll": 1.0,
        "wrist_pitch": 0.5, "wrist_yaw": 0.5,
    }
)  # fmt: skip

# Action scales lambda of Table I: q_des = lambda * a + q_default.
ACTION_SCALE_UPPER = 0.5
ACTION_SCALE_LOWER = 0.1
ACTION_SCALE_DELTA = 0.1

# Simulation timing: 200 Hz physics, 50 Hz policy (the deployed controller's rate).
PHYSICS_DT_S = 0.005
DECIMATION = 4
