"""Observation terms: ``fn(env, **params) -> Tensor[N, d]``, picked by name
(``OBSERVATIONS``). Names carry frames and units; dimensions are derived by the manager."""

from __future__ import annotations

import torch

from locomanip.mdp.math import quat_error_angle, quat_rotate_inv, quat_to_euler_xyz, quat_to_rot6d

ORIENTATION_ENCODINGS = {"rot6d": 6, "euler": 3}


def encode_quat(quat: torch.Tensor, encoding: str) -> torch.Tensor:
    """[N, H, 4] -> [N, H * k]: rot6d (continuous, for networks) or euler xyz (the paper's)."""
    enc = quat_to_rot6d(quat) if encoding == "rot6d" else quat_to_euler_xyz(quat)
    return enc.flatten(1)


def joint_slice(first: int, count: int | None) -> slice:
    """Columns [first, first + count) of a per-joint tensor (all from ``first`` if count is None):
    the learner's part of the joints or the action beside a frozen policy."""
    return slice(first, None if count is None else first + count)


def joint_pos_from_default(env, idx) -> torch.Tensor:
    """q - q_default [rad] of the actuated joints ``idx`` (a slice or index list); with a per-env
    pose offset (``Task.pose_offset``, the squat's posture) q_default is the offset pose."""
    rel = env.state.joint_pos[:, idx] - env.task.default_pos[idx]
    offset = getattr(env.task, "pose_offset", None)
    return rel if offset is None else rel - offset[:, idx].to(rel)


def joint_pos_rel(env, first: int = 0, count: int | None = None) -> torch.Tensor:
    """q - q_default [rad] of the actuated joints (or the slice [first, first + count))."""
    return joint_pos_from_default(env, joint_slice(first, count))


def joint_vel(env, first: int = 0, count: int | None = None) -> torch.Tensor:  # [rad/s]
    return env.state.joint_vel[:, joint_slice(first, count)]


def last_action(env, first: int = 0, count: int | None = None) -> torch.Tensor:
    """a_{t-1}: the action applied this step (a slice of it beside a frozen policy)."""
    return env.action[:, joint_slice(first, count)].clone()


def base_lin_vel_b(env) -> torch.Tensor:
    """Root linear velocity in the base frame [m/s] (privileged: no such sensor on the robot)."""
    s = env.state
    return quat_rotate_inv(s.root_quat_w, s.root_lin_vel_w)


def velocity_command(env, command: str = "velocity") -> torch.Tensor:
    """[v*_x (m/s), w*_z (rad/s)]."""
    c = env.task.command(command)
    return torch.stack((c.lin_vel_x, c.ang_vel_z), -1)


def base_ang_vel_b(env) -> torch.Tensor:  # IMU gyro, pelvis frame [rad/s]
    return env.state.base_ang_vel_b


def projected_gravity_b(env) -> torch.Tensor:  # gravity direction, IMU frame
    return env.state.projected_gravity_b


def hand_goal_torso(env, encoding: str = "rot6d", command: str = "hand_goal") -> torch.Tensor:
    """Both palms' goal positions [m] then orientations, torso frame."""
    g = env.task.command(command)
    return torch.cat((g.pos.flatten(1), encode_quat(g.quat, encoding)), dim=-1)


def goal_joint_error(env, command: str = "hand_goal") -> torch.Tensor:
    """q* - q [rad] (privileged: what the joint-space term rewards)."""
    return env.task.command(command).joint_pos - env.state.joint_pos


def hand_pose_error(env, command: str = "hand_goal") -> torch.Tensor:
    """Goal - hand position [m, torso frame] x2, then orientation error [rad] x2 (privileged)."""
    g, s = env.task.command(command), env.state
    ori_err = quat_error_angle(s.hand_quat_torso(), g.quat)
    return torch.cat(((g.pos - s.hand_pos_torso()).flatten(1), ori_err), dim=-1)


def hand_pose_torso(env, encoding: str = "rot6d") -> torch.Tensor:
    """The hands' own pose, torso frame: positions [m] then orientations."""
    s = env.state
    return torch.cat((s.hand_pos_torso().flatten(1), encode_quat(s.hand_quat_torso(), encoding)), dim=-1)


def gait_phase(env, clock: str = "gait") -> torch.Tensor:
    """[sin 2 pi phi, cos 2 pi phi] of the gait clock's left-leg phase (``GaitClock``)."""
    phi = env.task.event_manager[clock].phase
    return torch.stack((torch.sin(2 * torch.pi * phi), torch.cos(2 * torch.pi * phi)), -1)


def height_command(env, command: str = "height") -> torch.Tensor:
    """h* [m], the commanded pelvis height (the squat extension)."""
    return env.task.command(command).height_m[:, None].clone()


OBSERVATIONS = {
    "gait_phase": gait_phase,
    "height_command": height_command,
    "joint_pos_rel": joint_pos_rel, "joint_vel": joint_vel, "last_action": last_action,
    "base_ang_vel_b": base_ang_vel_b, "projected_gravity_b": projected_gravity_b,
    "hand_goal_torso": hand_goal_torso, "goal_joint_error": goal_joint_error,
    "hand_pose_error": hand_pose_error, "hand_pose_torso": hand_pose_torso,
    "base_lin_vel_b": base_lin_vel_b, "velocity_command": velocity_command,
}  # fmt: skip
