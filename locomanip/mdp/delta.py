"""The delta-command stage's terms (paper Sec. III-D, Table II's delta column).

Frames. G^h, the delta targets, are per hand (d*_z, roll*, pitch*): the hand's height above
the floor and its roll and pitch, all in the world frame; yaw is free. G^u_ref, the baseline
upper goal, is per hand (x, y, z, roll, pitch, yaw) in the *heading frame* (origin under the
torso, z up, x along the torso's heading): x, y and yaw come from the upper stage's own Alg. 1
goal sampler (torso frame, read as heading frame), and z, roll, pitch are the targets G^h
themselves, so with a^h = 0 the upper policy is asked for the target pose as if the torso were
upright at its nominal height. F adds a^h to z, roll and pitch (``DeltaGoal``); the result is
converted to the torso frame for the frozen upper policy (``goal_heading_to_torso``).
"""

from __future__ import annotations

import math

import torch

from locomanip.managers.managers import TermBase
from locomanip.mdp.math import (
    quat_conj,
    quat_error_angle,
    quat_from_euler_xyz,
    quat_mul,
    quat_rotate_inv,
    yaw_of,
)


class DeltaTargetCommand(TermBase):
    """G^h per env and hand: d*_z ~ U(height_m), roll*, pitch* ~ U(angle_rad), resampled at
    reset and every ``period_s``; ``fixed`` pins (height, roll, pitch) for evaluation. Also keeps
    the delta policy's action a^h and its previous value (``record``, called by ``DeltaGoal``),
    which its observations and the action terms read.

    ``integrate`` (ours; off in the paper's chain, on where a policy reads the
    ``delta_height_error_integral`` input) also keeps each hand's clipped integral of
    d*_z - d_z [m s]: +dt x the error the policy observes at every step (after the step's
    resample, so it is the error against the target the policy sees), clipped to
    +-``integral_clip_ms`` (no wind-up past it), 0 at reset. A policy that sees only the error
    and its last action has to learn integral action; the squat's and the payload's residual
    errors are steady ones (docs/results.md, "The goal channel can hold the squat").
    ``integral_window_m`` (ours; None: off) adds only the errors within +-it (conditional
    integration): the start's transient, 10-20 cm for the first second, otherwise fills the
    integral to its clip before the hands first reach their target."""

    def __init__(self, height_m=(0.85, 1.0), angle_rad=(-math.pi / 2, math.pi / 2), period_s: float = 5.0,
                 level_prob: float = 0.0, integral_clip_ms: float = 0.1, integrate: bool = False,
                 integral_window_m: float | None = None) -> None:  # fmt: skip
        if not 0.0 <= level_prob <= 1.0:
            raise ValueError(f"stage.target.level_prob={level_prob}; allowed: 0 to 1")
        if not integral_clip_ms > 0.0:
            raise ValueError(f"stage.target.integral_clip_ms={integral_clip_ms}; allowed: > 0 (m s)")
        if integral_window_m is not None and not integral_window_m > 0.0:
            raise ValueError(f"stage.target.integral_window_m={integral_window_m}; allowed: > 0 (m) or null (off)")
        self.integral_clip_ms, self.integrate = float(integral_clip_ms), bool(integrate)
        self.integral_window_m = None if integral_window_m is None else float(integral_window_m)
        self.height_m, self.angle_rad, self.period_s = tuple(height_m), tuple(angle_rad), period_s
        # ours (0 = the paper): the share of targets with roll* = pitch* = 0, level hands, the
        # pose every scenario of the paper holds (walk, squat, payload, the cart's bar)
        self.level_prob = level_prob
        self.fixed: tuple[float, float, float] | None = None

    def bind(self, env) -> None:
        super().bind(env)
        n = env.num_envs
        self.target = torch.zeros(n, 2, 3)  # [hand, (z m, roll rad, pitch rad)]
        self.action = torch.zeros(n, 6)
        self.last_action = torch.zeros(n, 6)
        self.height_error_int = torch.zeros(n, 2)  # [hand] m s (integral_clip_ms > 0)
        self.step_dt_s = env.step_dt_s
        self.period_steps = max(1, round(self.period_s / env.step_dt_s))

    def _resample(self, ids) -> None:
        if ids.numel() == 0:
            return
        if self.fixed is not None:
            self.target[ids] = torch.tensor(self.fixed, dtype=torch.float32)
            return
        g, n = self.env.rng, ids.numel()
        lo, hi = self.height_m
        self.target[ids, :, 0] = lo + (hi - lo) * torch.rand(n, 2, generator=g)
        lo, hi = self.angle_rad
        self.target[ids, :, 1:] = lo + (hi - lo) * torch.rand(n, 2, 2, generator=g)
        if self.level_prob > 0.0:
            level = torch.rand(n, generator=g) < self.level_prob  # both hands level together
            self.target[ids[level], :, 1:] = 0.0

    def reset(self, env_ids):
        self._resample(env_ids)
        self.action[env_ids] = 0.0
        self.last_action[env_ids] = 0.0
        self.height_error_int[env_ids] = 0.0

    def post_physics(self):
        due = (self.env.episode_step % self.period_steps == 0) & (self.env.episode_step > 0)
        self._resample(due.nonzero().flatten())
        if self.integrate:  # off: the hands' forward kinematics are not computed for it
            c, err = self.integral_clip_ms, hand_height_error_m(self.target, self.env)
            if self.integral_window_m is not None:
                err = torch.where(err.abs() <= self.integral_window_m, err, torch.zeros_like(err))
            self.height_error_int.copy_((self.height_error_int + self.step_dt_s * err).clamp(-c, c))

    def record(self, delta: torch.Tensor) -> None:
        self.last_action.copy_(self.action)
        self.action.copy_(delta)

    def target_quat_w(self) -> torch.Tensor:
        """[N, 2, 4] target orientation: (roll*, pitch*) with each hand's current yaw."""
        yaw = yaw_of(self.env.state.hand_quat_w())
        return quat_from_euler_xyz(self.target[..., 1], self.target[..., 2], yaw)

    def state_dict(self) -> dict:
        return {"target": self.target.clone(), "action": self.action.clone(), "last_action": self.last_action.clone(),
                "height_error_int": self.height_error_int.clone()}  # fmt: skip

    def load_state_dict(self, state: dict) -> None:
        for k, v in state.items():
            getattr(self, k).copy_(v)


# --- observations ------------------------------------------------------------------------


def delta_target(env, command: str = "delta") -> torch.Tensor:
    """G^h [N, 6]: (d*_z m, roll* rad, pitch* rad) of the left hand, then the right."""
    return env.task.command(command).target.flatten(1).clone()


def delta_last_action(env, command: str = "delta") -> torch.Tensor:
    """a^h_{t-1} [N, 6]."""
    return env.task.command(command).action.clone()


def delta_height_error(env, command: str = "delta") -> torch.Tensor:
    """[N, 2] d*_z - d_z per hand [m], world frame (ours, ``experiment=delta``): the
    feedback the paper's s_t lacks. Deployable where the delta chain already runs: the hand's
    world height is the torso's world pose (the state estimate F needs) applied to the hand's
    torso-frame position from the joint encoders' forward kinematics."""
    return hand_height_error_m(env.task.command(command).target, env)


def hand_height_error_m(target: torch.Tensor, env) -> torch.Tensor:
    """[N, 2] d*_z - d_z per hand [m], world frame, of the targets ``target`` [N, 2, 3]."""
    return target[..., 0] - env.state.hand_pos_w()[..., 2]


def delta_height_error_integral(env, command: str = "delta") -> torch.Tensor:
    """[N, 2] the clipped integral of d*_z - d_z per hand since the reset [m s] (ours;
    ``DeltaTargetCommand``'s doc; zeros where no policy of the stage reads it)."""
    return env.task.command(command).height_error_int.clone()


def hand_goal_ref_heading(env, goal: str = "hand_goal", command: str = "delta") -> torch.Tensor:
    """G^u_ref [N, 12] = per hand (x, y, z, roll, pitch, yaw), heading frame (module doc)."""
    g, t = env.task.command(goal), env.task.command(command)
    yaw = yaw_of(g.quat)  # [N, 2]
    ref = torch.cat((g.pos[..., :2], t.target, yaw[..., None]), -1)  # [N, 2, 6]
    return ref.flatten(1)


def hand_pose_w(env) -> torch.Tensor:
    """Both hands' world pose [N, 2 x 3 + 2 x 4] (privileged, critic): heights matter, so
    positions are relative to the floor's origin; orientations as quaternions."""
    s = env.state
    return torch.cat((s.hand_pos_w().flatten(1), s.hand_quat_w().flatten(1)), -1)


def goal_heading_to_torso(goal: torch.Tensor, torso_pos_w: torch.Tensor, torso_quat_w: torch.Tensor):
    """Heading-frame goals [N, 2, 6] (x, y, world z, roll, pitch, yaw) -> torso-frame
    (pos [N, 2, 3], quat [N, 2, 4]) for the upper policy."""
    psi = yaw_of(torso_quat_w)  # [N]
    c, s = torch.cos(psi)[:, None], torch.sin(psi)[:, None]
    x, y = goal[..., 0], goal[..., 1]
    pos_w = torch.stack((torso_pos_w[:, None, 0] + c * x - s * y, torso_pos_w[:, None, 1] + s * x + c * y, goal[..., 2]), -1)
    quat_w = quat_from_euler_xyz(goal[..., 3], goal[..., 4], goal[..., 5] + psi[:, None])
    tq = torso_quat_w[:, None].expand_as(quat_w)
    pos_t = quat_rotate_inv(tq, pos_w - torso_pos_w[:, None])
    quat_t = quat_mul(quat_conj(tq), quat_w)
    return pos_t, quat_t


# --- rewards -------------------------------------------------------------------------------


def hand_height_l2(env, command: str = "delta") -> torch.Tensor:
    """sum over hands of (d*_z - d_z)^2 [m^2] (Table II: end-effector height, -10)."""
    return delta_height_error(env, command).square().sum(-1)


HAND_REDUCE = ("mean", "worst")  # how a two-hand term combines its hands (``params.reduce``)


def _check_reduce(reduce: str) -> None:
    """``mean`` is the shipped form; ``worst`` pays the worse hand alone, so a better hand cannot
    pay for a worse one (the walk's gate is the worst hand)."""
    if reduce not in HAND_REDUCE:
        raise ValueError(f"params.reduce={reduce!r}; allowed: {list(HAND_REDUCE)}")


def hand_height_exp(env, std: float = 0.03, command: str = "delta", reduce: str = "mean") -> torch.Tensor:
    """mean over hands (``reduce=worst``: the lower of the two) of exp(-(d*_z - d_z)^2 / std^2)
    (ours, ``experiment=delta``): Table II's -10 (d*_z - d_z)^2 is worth 0.004 per step at a
    2 cm error, too flat to climb from the kinematic baseline's 2 cm oscillation to the gate's
    1.2 cm; a narrow kernel has its slope there."""
    _check_reduce(reduce)
    k = torch.exp(-delta_height_error(env, command).square() / std**2)
    return k.amin(-1) if reduce == "worst" else k.mean(-1)


def hand_vel_z_l2(env, reduce: str = "mean") -> torch.Tensor:
    """sum over hands (``reduce=worst``: twice the larger, the same scale) of v_z^2 [m^2/s^2],
    the palms' world-frame vertical velocity (ours, ``experiment=delta``). The walk's gate is
    the hands' gait-frequency oscillation, a zero-mean part of the height error that the height
    terms weigh together with its mean offset; v_z is that part alone, and its sign at each step
    says which way a^h must push. A 1.7 cm, 2.5 Hz oscillation is v_z^2 ~ 0.036 per hand."""
    _check_reduce(reduce)
    v2 = env.state.hand_lin_vel_w()[..., 2].square()
    return 2.0 * v2.amax(-1) if reduce == "worst" else v2.sum(-1)


def hand_orientation_log(env, command: str = "delta") -> torch.Tensor:
    """sum over hands of ||Log(eta (x) eta*^-1)|| [rad], the target's yaw being the hand's own
    (Table II: end-effector orientation, -6)."""
    t = env.task.command(command)
    return quat_error_angle(env.state.hand_quat_w(), t.target_quat_w()).sum(-1)


def delta_action_rate(env, command: str = "delta") -> torch.Tensor:
    """||a^h_t - a^h_{t-1}||^2 (Table II: action rate, -0.5)."""
    t = env.task.command(command)
    return (t.action - t.last_action).square().sum(-1)


def delta_action_l2(env, command: str = "delta") -> torch.Tensor:
    """||a^h_t||^2 (Table II: action, -0.02)."""
    return env.task.command(command).action.square().sum(-1)


def hand_world_errors(env, command: str = "delta") -> tuple[torch.Tensor, torch.Tensor]:
    """Per env: mean over hands of |d*_z - d_z| [m] and of the roll/pitch error [rad]."""
    t = env.task.command(command)
    h = delta_height_error(env, command).abs().mean(-1)
    ang = quat_error_angle(env.state.hand_quat_w(), t.target_quat_w()).mean(-1)
    return h, ang
