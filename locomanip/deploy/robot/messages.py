"""The G1's low-level DDS messages (``unitree_hg.msg.dds_``), written from the published field
layout, and the topics they travel on. Type names, field order and sizes must match the robot's
exactly, or DDS does not match the reader to the writer.

No ``from __future__ import annotations`` here: cyclonedds reads the field annotations as live
types.
"""

from dataclasses import dataclass, field

import cyclonedds.idl.annotations as annotate
from cyclonedds import idl
from cyclonedds.idl import types

from locomanip.deploy.robot.crc import NUM_MOTORS

TOPIC_LOWCMD = "rt/lowcmd"
TOPIC_LOWSTATE = "rt/lowstate"
# simulation only: the torso's world pose a state estimator would give (the bridge publishes
# the simulator's; on the robot the controller estimates it from the encoders and the IMU)
TOPIC_SIM_TORSO = "rt/locomanip/sim_torso"


@dataclass
@annotate.final
@annotate.autoid("sequential")
class MotorCmd_(idl.IdlStruct, typename="unitree_hg.msg.dds_.MotorCmd_"):
    mode: types.uint8 = 0  # 1 enabled (the PD runs), 0 disabled
    q: types.float32 = 0.0  # rad
    dq: types.float32 = 0.0  # rad/s
    tau: types.float32 = 0.0  # N m, feed-forward
    kp: types.float32 = 0.0
    kd: types.float32 = 0.0
    reserve: types.uint32 = 0


def _motor_cmds():
    return [MotorCmd_() for _ in range(NUM_MOTORS)]


@dataclass
@annotate.final
@annotate.autoid("sequential")
class LowCmd_(idl.IdlStruct, typename="unitree_hg.msg.dds_.LowCmd_"):
    mode_pr: types.uint8 = 0  # ankle command mode: 0 pitch / roll
    mode_machine: types.uint8 = 0  # echo of LowState.mode_machine (the robot's type)
    motor_cmd: types.array[MotorCmd_, NUM_MOTORS] = field(default_factory=_motor_cmds)
    reserve: types.array[types.uint32, 4] = field(default_factory=lambda: [0] * 4)
    crc: types.uint32 = 0


@dataclass
@annotate.final
@annotate.autoid("sequential")
class IMUState_(idl.IdlStruct, typename="unitree_hg.msg.dds_.IMUState_"):
    quaternion: types.array[types.float32, 4] = field(default_factory=lambda: [1.0, 0.0, 0.0, 0.0])  # w, x, y, z
    gyroscope: types.array[types.float32, 3] = field(default_factory=lambda: [0.0] * 3)  # rad/s, IMU frame
    accelerometer: types.array[types.float32, 3] = field(default_factory=lambda: [0.0] * 3)  # m/s^2, IMU frame
    rpy: types.array[types.float32, 3] = field(default_factory=lambda: [0.0] * 3)
    temperature: types.int16 = 0


@dataclass
@annotate.final
@annotate.autoid("sequential")
class MotorState_(idl.IdlStruct, typename="unitree_hg.msg.dds_.MotorState_"):
    mode: types.uint8 = 0
    q: types.float32 = 0.0
    dq: types.float32 = 0.0
    ddq: types.float32 = 0.0
    tau_est: types.float32 = 0.0
    temperature: types.array[types.int16, 2] = field(default_factory=lambda: [0, 0])
    vol: types.float32 = 0.0
    sensor: types.array[types.uint32, 2] = field(default_factory=lambda: [0, 0])
    motorstate: types.uint32 = 0
    reserve: types.array[types.uint32, 4] = field(default_factory=lambda: [0] * 4)


def _motor_states():
    return [MotorState_() for _ in range(NUM_MOTORS)]


@dataclass
@annotate.final
@annotate.autoid("sequential")
class LowState_(idl.IdlStruct, typename="unitree_hg.msg.dds_.LowState_"):
    version: types.array[types.uint32, 2] = field(default_factory=lambda: [0, 0])
    mode_pr: types.uint8 = 0
    mode_machine: types.uint8 = 0
    tick: types.uint32 = 0  # ms
    imu_state: IMUState_ = field(default_factory=IMUState_)
    motor_state: types.array[MotorState_, NUM_MOTORS] = field(default_factory=_motor_states)
    wireless_remote: types.array[types.uint8, 40] = field(default_factory=lambda: [0] * 40)
    reserve: types.array[types.uint32, 4] = field(default_factory=lambda: [0] * 4)
    crc: types.uint32 = 0


@dataclass
@annotate.final
@annotate.autoid("sequential")
class SimTorso_(idl.IdlStruct, typename="locomanip.msg.SimTorso_"):
    """The simulator's torso pose (simulation only; see TOPIC_SIM_TORSO)."""

    tick: types.uint32 = 0  # ms, the LowState tick it belongs to
    pos_w: types.array[types.float32, 3] = field(default_factory=lambda: [0.0] * 3)  # m, z above the floor
    quat_w: types.array[types.float32, 4] = field(default_factory=lambda: [1.0, 0.0, 0.0, 0.0])
