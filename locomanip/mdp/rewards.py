"""Reward terms: ``fn(env, **params) -> Tensor[N]``, unweighted, picked by name
(``REWARDS``); the weight and params live in the stage config (``stage.rewards.<name>``).
Sign conventions follow the paper's Table II: penalties are returned positive and get
negative weights."""

from __future__ import annotations

import functools

import torch

from locomanip.mdp.math import quat_rotate_inv as quat_rotate_inverse
from locomanip.mdp.observations import joint_pos_from_default, joint_slice


def alive(env) -> torch.Tensor:
    return torch.ones(env.num_envs)


def upright(env) -> torch.Tensor:
    """||g_xy||^2 of the projected gravity ("straight body" in Table II)."""
    return env.state.projected_gravity_b[:, :2].square().sum(-1)


def action_rate(env) -> torch.Tensor:
    """||a_t - a_{t-1}||^2."""
    return (env.action - env.last_action).square().sum(-1)


def joint_vel_l2(env) -> torch.Tensor:
    """||qdot||^2 of the actuated joints (the arms on the fixed-torso model)."""
    return env.state.joint_vel.square().sum(-1)


def self_collision(env, threshold_n: float = 1.0) -> torch.Tensor:
    """1 where any body carries a contact force above ``threshold_n`` [N]. On the fixed-torso
    model there is no floor, so every contact is a self-collision."""
    return (env.state.contact_force_norm().amax(dim=-1) > threshold_n).float()


# --- the heuristic reward of the upper body (Eq. 6-8) --------------------------------------
def heuristic_joint(env, sigma: float, command: str = "hand_goal") -> torch.Tensor:
    """r_joint = exp(-||q^u - q^{u*}|| / sigma^2), as the paper writes it (norm, not squared);
    the phase curriculum sets ``sigma``."""
    goal = env.task.command(command)
    err = (env.state.joint_pos - goal.joint_pos).norm(dim=-1)
    return torch.exp(-err / sigma**2)


def heuristic_pose(env, command: str = "hand_goal") -> torch.Tensor:
    """r_pose = sum_i ||d*_i - d_i|| + 1/2 sum_i ||Log(eta_i conj(eta*_i))||, i in {L, R}:
    a distance [m + rad], so its weight alpha_pose is negative."""
    pos_err, ori_err = env.task.command(command).tracking_errors()
    return pos_err.sum(-1) + 0.5 * ori_err.sum(-1)


def hand_position_exp(env, std: float = 0.04, command: str = "hand_goal") -> torch.Tensor:
    """Ours (``experiment=upper_precise``): sum_i exp(-||d*_i - d_i||^2 / std^2) over both hands,
    torso frame. The paper's pose term is an L1 distance with weight alpha_pose: its slope is
    the same at 8 cm as at 1 cm. This kernel's slope peaks at std / sqrt(2) (2.8 cm at 4 cm),
    so it pays most for the last few centimetres, where the shipped policy stops (4 cm)."""
    pos_err, _ = env.task.command(command).tracking_errors()
    return torch.exp(-(pos_err / std) ** 2).sum(-1)


def hand_orientation_exp(env, std: float = 0.1, command: str = "hand_goal") -> torch.Tensor:
    """Ours (``experiment=upper``, since 2026-12-24): sum_i exp(-(angle(eta_i conj(eta*_i)) / std)^2)
    over both hands, torso frame, ``std`` in rad. The position kernel alone moved the held-out
    orientation error from 0.12 to 0.18 rad (``upper_precise``): the pose term's L1 pull on
    the angle is weak next to a kernel at its steepest. This is the same kernel on the angle,
    so that the last 0.1 rad pays as much as the last few centimetres."""
    _, ori_err = env.task.command(command).tracking_errors()
    return torch.exp(-(ori_err / std) ** 2).sum(-1)


REWARDS = {
    "alive": alive, "upright": upright, "action_rate": action_rate, "joint_vel": joint_vel_l2,
    "collision": self_collision, "heuristic_joint": heuristic_joint, "heuristic_pose": heuristic_pose,
    "hand_position_exp": hand_position_exp, "hand_orientation_exp": hand_orientation_exp,
}  # fmt: skip



# --- locomotion (Table II, lower-body column) -----------------------------------------------


def _heading_frame_vel(env) -> torch.Tensor:
    """Root linear velocity [N, 3] in the base frame (IsaacLab's root_lin_vel_b)."""
    s = env.state
    return quat_rotate_inverse(s.root_quat_w, s.root_lin_vel_w)


def track_lin_vel_xy_exp(env, std: float = 0.5, command: str = "velocity") -> torch.Tensor:
    """exp(-||v*_xy - v_xy||^2 / std^2); v* = (v*_x, 0) and v in the base frame."""
    c = env.task.command(command)
    v = _heading_frame_vel(env)
    err = (c.lin_vel_x - v[:, 0]).square() + v[:, 1].square()
    return torch.exp(-err / std**2)


def lin_vel_z_l2(env) -> torch.Tensor:
    """v_z^2 of the root (base frame)."""
    return _heading_frame_vel(env)[:, 2].square()


def track_ang_vel_z_exp(env, std: float = 0.5, command: str = "velocity") -> torch.Tensor:
    """exp(-(w*_z - w_z)^2 / std^2), w from the IMU gyro."""
    c = env.task.command(command)
    return torch.exp(-(c.ang_vel_z - env.state.base_ang_vel_b[:, 2]).square() / std**2)


def ang_vel_xy_l2(env) -> torch.Tensor:
    """||w_xy||^2 of the root (IMU gyro)."""
    return env.state.base_ang_vel_b[:, :2].square().sum(-1)


def head_ang_vel_xy_l2(env) -> torch.Tensor:
    """||w^head_xy||^2: the head is rigid on the torso link; its angular velocity in the torso frame."""
    s = env.state
    return quat_rotate_inverse(s.torso_quat_w, s.torso_ang_vel_w)[:, :2].square().sum(-1)


def is_terminated(env) -> torch.Tensor:
    """1 where a termination term fired this step (not on time-outs)."""
    return env.task.termination_manager.last.float()


def joint_acc_l2(env, first: int = 0, count: int | None = None) -> torch.Tensor:
    """||qddot||^2 of the actuated joints (or a slice: the learner's joints)."""
    return env.state.joint_acc[:, joint_slice(first, count)].square().sum(-1)


def joint_power_l1(env, first: int = 0, count: int | None = None) -> torch.Tensor:
    """sum_i |tau_i * qdot_i| [W]."""
    s, sl = env.state, joint_slice(first, count)
    return (s.joint_torque[:, sl] * s.joint_vel[:, sl]).abs().sum(-1)


def joint_pos_limits(env, soft_ratio: float = 0.9, first: int = 0, count: int | None = None) -> torch.Tensor:
    """sum_i of how far q_i is outside the soft range: the joint range shrunk about its middle
    to ``soft_ratio`` of its width (the paper writes the upper side; both sides count here)."""
    sl = joint_slice(first, count)
    rng = torch.as_tensor(env.info.joint_range, dtype=torch.float32)[sl]
    mid, half = rng.mean(-1), 0.5 * (rng[:, 1] - rng[:, 0]) * soft_ratio
    q = env.state.joint_pos[:, sl]
    return ((q - (mid + half)).clamp_min(0) + ((mid - half) - q).clamp_min(0)).sum(-1)


def undesired_contacts(env, threshold_n: float = 1.0) -> torch.Tensor:
    """1 where any body but the feet carries a contact force above ``threshold_n`` (the
    floating model's collision penalty: the feet touch the floor by design)."""
    f = env.state.contact_force_norm()  # bodies 1.. (world excluded)
    feet = [b - 1 for b in env.info.foot_bodies]
    f[:, feet] = 0.0
    return (f.amax(-1) > threshold_n).float()


def feet_air_time(env, max_air_s: float = 0.4, min_command_mps: float = 0.1, tracker: str = "feet") -> torch.Tensor:
    """0.3 * min(T_air, 0.4) summed over feet at touchdown, only while |v*_x| > 0.1 m/s (Table
    II; the 0.3 is the table's factor, the weight 0.15 is separate)."""
    t = env.task.event_manager[tracker]
    moving = env.task.command("velocity").lin_vel_x.abs() > min_command_mps
    r = (0.3 * t.last_air_time_s.clamp(max=max_air_s) * t.first_contact).sum(-1)
    return r * moving


def feet_slide(env, tracker: str = "feet") -> torch.Tensor:
    """sum_feet 1[contact] * ||v^foot_xy||."""
    t = env.task.event_manager[tracker]
    return (t.contact * env.state.foot_lin_vel_w()[..., :2].norm(dim=-1)).sum(-1)


def feet_stumble(env, ratio: float = 5.0) -> torch.Tensor:
    """1 where a foot's horizontal contact force exceeds ``ratio`` times its vertical one."""
    f = env.state.foot_force_w()
    return (f[..., :2].norm(dim=-1) > ratio * f[..., 2].abs()).any(-1).float()


def feet_force(env, threshold_n: float = 500.0, max_n: float = 400.0) -> torch.Tensor:
    """sum_feet min(max(F_z - 500, 0), 400) [N]."""
    return (env.state.foot_force_w()[..., 2] - threshold_n).clamp(min=0.0, max=max_n).sum(-1)


def joint_deviation_l1(env, joints: list[str]) -> torch.Tensor:
    """sum |q - q_default| over the named joints (q_default moved by ``Task.pose_offset``)."""
    idx = [env.info.actuated_joints.index(j) for j in joints]
    return joint_pos_from_default(env, idx).abs().sum(-1)


def action_rate_of(env, first: int = 0, count: int | None = None) -> torch.Tensor:
    """||a_t - a_{t-1}||^2 over a slice of the action (the learner's part beside a frozen policy)."""
    sl = joint_slice(first, count)
    return (env.action[:, sl] - env.last_action[:, sl]).square().sum(-1)


REWARDS.update({
    "track_lin_vel_xy": track_lin_vel_xy_exp, "lin_vel_z": lin_vel_z_l2, "track_ang_vel_z": track_ang_vel_z_exp,
    "ang_vel_xy": ang_vel_xy_l2, "head_ang_vel_xy": head_ang_vel_xy_l2, "termination": is_terminated,
    "joint_acc": joint_acc_l2, "joint_power": joint_power_l1, "joint_pos_limits": joint_pos_limits,
    "undesired_contacts": undesired_contacts, "feet_air_time": feet_air_time, "feet_slide": feet_slide,
    "feet_stumble": feet_stumble, "feet_force": feet_force, "joint_deviation": joint_deviation_l1,
    "action_rate_of": action_rate_of,
})  # fmt: skip

def gait_contact(env, tracker: str = "feet", clock: str = "gait") -> torch.Tensor:
    """Number of feet (0..2) whose contact matches the gait clock's stance (ours, off in the
    paper's configuration; unitree_rl_gym's G1 "contact" term)."""
    contact = env.task.event_manager[tracker].contact > 0
    return (contact == env.task.event_manager[clock].stance_legs()).float().sum(-1)


def feet_swing_height(env, height_m: float = 0.08, tracker: str = "feet") -> torch.Tensor:
    """sum over swinging feet of (z_foot - height_m)^2 [m^2] (foot body origin; 0.035 m when
    standing). Ours, with ``gait_contact``."""
    z = env.state.foot_pos_w()[..., 2]
    swing = 1.0 - env.task.event_manager[tracker].contact
    return ((z - height_m).square() * swing).sum(-1)


def feet_phase(env, swing_height_m: float = 0.08, stand_height_m: float = 0.035, std_m: float = 0.05,
               clock: str = "gait") -> torch.Tensor:
    """exp(-sum_feet (z_foot - z*(phi))^2 / std^2), a reward for following the gait clock's
    swing-height curve (ours, after MuJoCo Playground's G1 "feet_phase"): z* is the standing
    height in stance and rises as stand + swing_height * sin(pi * s) over the swing, s in [0, 1).
    Unlike ``feet_swing_height`` (0 for a foot that never leaves the floor) its gradient points
    from a planted foot to a lifted one, which is what a policy that only stands needs."""
    s = env.task.event_manager[clock].swing_progress()
    target = stand_height_m + swing_height_m * torch.sin(torch.pi * s)
    z = env.state.foot_pos_w()[..., 2]
    return torch.exp(-(z - target).square().sum(-1) / std_m**2)


def swing_joint_ref(env, hip_pitch_rad: float = -0.3, knee_rad: float = 0.6, ankle_pitch_rad: float = -0.3,
                    std_rad: float = 0.5, clock: str = "gait") -> torch.Tensor:
    """exp(-sum_legs ||q_leg - q*_leg(phi)||^2 / std^2) over hip pitch, knee and ankle pitch:
    joint-space guidance for the swing (ours; the lower-body analogue of the paper's
    joint-space term r^joint for the arms). q* is the default pose in stance and adds
    (hip, knee, ankle) x sin(pi * s) over the swing, s in [0, 1): a knee bend that lifts the
    foot ~8 cm. The policy's actions move these joints directly, so standing still sees its
    gradient at once; where to put the weight first is left to the policy (a lift without a
    weight shift falls)."""
    lift = torch.sin(torch.pi * env.task.event_manager[clock].swing_progress())  # [N, 2] left, right
    idx, q0 = _swing_joints()
    q = env.state.joint_pos[:, idx].view(-1, 2, 3)
    q0 = q0.to(q.dtype)
    offset = torch.tensor([hip_pitch_rad, knee_rad, ankle_pitch_rad], dtype=q.dtype)
    err = (q - (q0 + lift[..., None] * offset)).square().sum((-1, -2))
    return torch.exp(-err / std_rad**2)


@functools.cache
def _swing_joints() -> tuple[list[int], torch.Tensor]:
    """(hip pitch, knee, ankle pitch) of the left then the right leg: their g1.JOINT_NAMES
    indices and default pose [2, 3], looked up once rather than every step."""
    from locomanip.robot import g1

    idx = [g1.JOINT_NAMES.index(f"{side}_{j}_joint") for side in ("left", "right")
           for j in ("hip_pitch", "knee", "ankle_pitch")]  # fmt: skip
    return idx, torch.as_tensor(g1.DEFAULT_JOINT_POS[idx]).view(2, 3)


def track_base_height(env, std: float = 0.05, command: str = "height") -> torch.Tensor:
    """exp(-(h* - h)^2 / std^2) with h the pelvis height [m] (the squat extension)."""
    h = env.state.root_pos_w[:, 2]
    return torch.exp(-(env.task.command(command).height_m - h).square() / std**2)


def squat_knee_l2(env, gain_rad_per_m: float = 9.0, nominal_m: float = 0.76, max_drop_m: float = 0.12,
                  command: str = "height") -> torch.Tensor:
    """(mean knee angle - k*(h*))^2 [rad^2], k* = k_default + gain * clamp(nominal - h*, 0, max_drop):
    joint-space guidance for the squat (ours). A lower pelvis needs bent knees, and a knee
    follows the action at once, while the height term alone pays only after hips, knees and
    ankles have moved together (the policy kept its 0.76 m for any h*; docs/results.md). The
    gain is a straight-legged two-link estimate for 0.3 m links: ~0.9 rad of knee for 10 cm."""
    idx, q0 = _swing_joints()
    knees = env.state.joint_pos[:, [idx[1], idx[4]]].mean(-1)
    drop = (nominal_m - env.task.command(command).height_m).clamp(0.0, max_drop_m)
    return (knees - (float(q0[0, 1]) + gain_rad_per_m * drop)).square()


REWARDS.update({"gait_contact": gait_contact, "feet_swing_height": feet_swing_height,
                "feet_phase": feet_phase, "swing_joint_ref": swing_joint_ref, "track_base_height": track_base_height,
                "squat_knee_l2": squat_knee_l2})  # fmt: skip

# the delta-command stage's terms (locomanip/mdp/delta.py)
from locomanip.mdp import delta as _delta  # noqa: E402

REWARDS.update({
    "hand_height": _delta.hand_height_l2, "hand_height_exp": _delta.hand_height_exp,
    "hand_vel_z_l2": _delta.hand_vel_z_l2,
    "hand_orientation": _delta.hand_orientation_log,
    "delta_action_rate": _delta.delta_action_rate, "delta_action": _delta.delta_action_l2,
})  # fmt: skip
