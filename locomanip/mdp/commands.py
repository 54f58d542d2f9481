"""Command terms: what the policy is asked to do, sampled and resampled per env."""

from __future__ import annotations

import torch

from locomanip.config.schema import WorkspaceConfig
from locomanip.managers.managers import TermBase
from locomanip.mdp.goals import GoalSampler, HandGoals
from locomanip.mdp.math import quat_error_angle, quat_slerp, quat_to_euler_xyz


class HandGoalCommand(TermBase):
    """Both hands' goal poses in the torso frame, from Alg. 1 (``GoalSampler``), resampled
    every ``period_s`` within an episode and at every reset; ``set_fixed_goals`` pins one
    goal per env for evaluation. Keeps the tracking-error statistics for metrics."""

    def __init__(self, workspace: WorkspaceConfig, period_s: float, move_s: tuple[float, float] = (0.0, 0.0)) -> None:
        self.sampler = GoalSampler(workspace)
        self.period_s = period_s
        # ours (0 = the paper: a new goal is a jump): a goal resampled within an episode moves
        # to the new one over T ~ U(move_s) [s], position linearly and orientation by slerp, so
        # the policy also learns to follow a moving goal (tracing a path, the letters scenario)
        self.move_s = (float(move_s[0]), float(move_s[1]))
        self.fixed_goals: HandGoals | None = None

    def bind(self, env) -> None:
        super().bind(env)
        n = env.num_envs
        self.joint_pos = torch.zeros(n, 14)  # q* [rad], UPPER_JOINTS order
        self.pos = torch.zeros(n, 2, 3)  # [m], torso frame
        self.quat = torch.zeros(n, 2, 4)  # (w, x, y, z), torso frame
        self.quat[..., 0] = 1.0
        self.timer_s = torch.zeros(n)
        if self.moving:  # the path of a moving goal: from (the goal when it was resampled) to (the new one)
            self.from_pos, self.to_pos = self.pos.clone(), self.pos.clone()
            self.from_quat, self.to_quat = self.quat.clone(), self.quat.clone()
            self.move_dur_s = torch.zeros(n)
        self.period_steps = max(1, int(round(self.period_s / env.step_dt_s)))
        self._err_sum = torch.zeros(2, 2)  # [pos/ori, hand]
        self._err_count = 0

    def set_fixed_goals(self, goals: HandGoals) -> None:
        """Pin goal i to env i (evaluation on a held-out set); no resampling."""
        if goals.joint_pos.shape[0] != self.env.num_envs:
            raise ValueError(f"{goals.joint_pos.shape[0]} goals for {self.env.num_envs} envs")
        self.fixed_goals = goals

    def _resample(self, ids: torch.Tensor, move: bool = True) -> None:
        if ids.numel() == 0:
            return
        if self.fixed_goals is not None:
            f = self.fixed_goals
            g = HandGoals(f.joint_pos[ids], f.pos_torso[ids], f.quat_torso[ids])
        else:
            g = self.sampler.sample(ids.numel(), self.env.rng)
        if self.moving:
            start = self.fixed_goals is None and move
            self.from_pos[ids] = self.pos[ids] if start else g.pos_torso
            self.from_quat[ids] = self.quat[ids] if start else g.quat_torso
            self.to_pos[ids], self.to_quat[ids] = g.pos_torso, g.quat_torso
            lo, hi = self.move_s
            self.move_dur_s[ids] = lo + (hi - lo) * torch.rand(ids.numel(), generator=self.env.rng) if start else 0.0
        self.joint_pos[ids], self.pos[ids], self.quat[ids] = g.joint_pos, g.pos_torso, g.quat_torso
        self.timer_s[ids] = 0.0  # a moving goal is placed on its path by post_physics' _interpolate

    @property
    def moving(self) -> bool:
        return self.move_s[1] > 0.0

    def _interpolate(self) -> None:
        """The commanded goal at each env's timer: from -> to over move_dur_s (there at once
        when it is 0). q* (the joint-space term's target) is the new goal's from the start."""
        frac = torch.where(self.move_dur_s > 0, self.timer_s / self.move_dur_s.clamp(min=1e-9), 1.0).clamp(0.0, 1.0)
        self.pos.copy_(self.from_pos + frac[:, None, None] * (self.to_pos - self.from_pos))
        self.quat.copy_(quat_slerp(self.from_quat, self.to_quat, frac[:, None].expand(-1, 2)))

    def reset(self, env_ids):
        self._resample(env_ids, move=False)  # an episode starts at its goal

    def post_physics(self):
        env = self.env
        self.timer_s += env.step_dt_s
        if self.fixed_goals is None:
            due = (env.episode_step % self.period_steps == 0) & (env.episode_step > 0)
            self._resample(due.nonzero().flatten())
        if self.moving:
            self._interpolate()
        pos_err, ori_err = self.tracking_errors()
        self._err_sum[0] += pos_err.mean(0)
        self._err_sum[1] += ori_err.mean(0)
        self._err_count += 1

    def tracking_errors(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-hand position error [m] and orientation error [rad], torso frame: [N, 2] each."""
        s = self.env.state
        pos_err = (s.hand_pos_torso() - self.pos).norm(dim=-1)
        ori_err = quat_error_angle(s.hand_quat_torso(), self.quat)
        return pos_err, ori_err

    def metrics(self) -> dict:
        if not self._err_count:
            return {}
        e = self._err_sum / self._err_count
        out = {
            "position_error_m": float(e[0].mean()), "orientation_error_rad": float(e[1].mean()),
            "left_position_error_m": float(e[0, 0]), "left_orientation_error_rad": float(e[1, 0]),
            "right_position_error_m": float(e[0, 1]), "right_orientation_error_rad": float(e[1, 1]),
        }  # fmt: skip
        self._err_sum.zero_()
        self._err_count = 0
        return out

    def trace(self, env_id):
        s = self.env.state
        pos, quat = s.hand_pos_torso()[env_id], s.hand_quat_torso()[env_id]
        pos_err, ori_err = self.tracking_errors()
        scalars: dict[str, float] = {"torso/height_m": float(s.torso_pos_w[env_id, 2])}
        for h, side in enumerate(("left", "right")):
            for a, axis in enumerate("xyz"):
                scalars[f"hand/{side}/pos_torso_{axis}/goal"] = float(self.pos[env_id, h, a])
                scalars[f"hand/{side}/pos_torso_{axis}/actual"] = float(pos[h, a])
            rpy_goal, rpy = quat_to_euler_xyz(self.quat[env_id, h]), quat_to_euler_xyz(quat[h])
            for a, axis in enumerate(("roll", "pitch", "yaw")):
                scalars[f"hand/{side}/{axis}_torso/goal"] = float(rpy_goal[a])
                scalars[f"hand/{side}/{axis}_torso/actual"] = float(rpy[a])
            scalars[f"error/{side}/position_m"] = float(pos_err[env_id, h])
            scalars[f"error/{side}/orientation_rad"] = float(ori_err[env_id, h])
        points = {"hands/goal_torso": self.pos[env_id].numpy(), "hands/actual_torso": pos.numpy()}
        return scalars, points

    MOVE_KEYS = ("from_pos", "to_pos", "from_quat", "to_quat", "move_dur_s")

    def state_dict(self) -> dict:
        out = {"joint_pos": self.joint_pos.clone(), "pos": self.pos.clone(), "quat": self.quat.clone(),
               "timer_s": self.timer_s.clone(), "err": (self._err_sum.clone(), self._err_count)}  # fmt: skip
        if self.moving:
            out.update({k: getattr(self, k).clone() for k in self.MOVE_KEYS})
        return out

    def load_state_dict(self, state: dict) -> None:
        for k in ("joint_pos", "pos", "quat", "timer_s"):
            getattr(self, k).copy_(state[k])
        if self.moving:
            if "move_dur_s" in state:
                for k in self.MOVE_KEYS:
                    getattr(self, k).copy_(state[k])
            else:  # a checkpoint of a run without moving goals: each goal is where it is
                self.from_pos.copy_(self.pos), self.to_pos.copy_(self.pos)
                self.from_quat.copy_(self.quat), self.to_quat.copy_(self.quat)
                self.move_dur_s.zero_()
        self._err_sum.copy_(state["err"][0])
        self._err_count = state["err"][1]


class VelocityCommand(TermBase):
    """G^l's velocity part: v*_x [m/s] (heading frame) and w*_z [rad/s], resampled at reset
    and every ``period_s`` (the command cycle; Sec. IV-A: v*_x ~ U(-0.6, 1.0),
    w*_z ~ U(-pi/2, pi/2)). A share ``rest_prob`` of cycles commands zero velocity, so standing
    (and pushing from rest) is trained too."""

    def __init__(self, lin_vel_x: tuple[float, float] = (-0.6, 1.0),
                 ang_vel_z: tuple[float, float] = (-1.5707963267948966, 1.5707963267948966),
                 period_s: float = 10.0, rest_prob: float = 0.0) -> None:  # fmt: skip
        self.lin_range, self.ang_range, self.period_s, self.rest_prob = lin_vel_x, ang_vel_z, period_s, rest_prob
        # eval: pinned commands, (v*_x, w*_z) as floats (every env) or tensors [N] (per env)
        self.fixed: tuple | None = None

    def bind(self, env) -> None:
        super().bind(env)
        self.lin_vel_x = torch.zeros(env.num_envs)
        self.ang_vel_z = torch.zeros(env.num_envs)
        self.period_steps = max(1, int(round(self.period_s / env.step_dt_s)))
        # its own cycle counter (not the episode step): cycles stay aligned with the force
        # command's, which counts from the same resets, also in staggered first episodes
        self.cycle_step = torch.zeros(env.num_envs, dtype=torch.long)

    def _resample(self, ids: torch.Tensor) -> None:
        if ids.numel() == 0:
            return
        if self.fixed is not None:
            lin, ang = (torch.as_tensor(x, dtype=torch.float32) for x in self.fixed)
            self.lin_vel_x[ids] = lin[ids] if lin.ndim else lin
            self.ang_vel_z[ids] = ang[ids] if ang.ndim else ang
            return
        g, n = self.env.rng, ids.numel()
        lo, hi = self.lin_range
        self.lin_vel_x[ids] = lo + (hi - lo) * torch.rand(n, generator=g)
        lo, hi = self.ang_range
        self.ang_vel_z[ids] = lo + (hi - lo) * torch.rand(n, generator=g)
        if self.rest_prob > 0:
            rest = torch.rand(n, generator=g) < self.rest_prob
            self.lin_vel_x[ids[rest]] = 0.0
            self.ang_vel_z[ids[rest]] = 0.0

    def reset(self, env_ids):
        self._resample(env_ids)
        self.cycle_step[env_ids] = 0

    def post_physics(self):
        self.cycle_step += 1
        due = (self.cycle_step >= self.period_steps).nonzero().flatten()
        self._resample(due)
        self.cycle_step[due] = 0

    def state_dict(self) -> dict:
        return {"lin_vel_x": self.lin_vel_x.clone(), "ang_vel_z": self.ang_vel_z.clone(),
                "cycle_step": self.cycle_step.clone()}  # fmt: skip

    def load_state_dict(self, state: dict) -> None:
        for k in ("lin_vel_x", "ang_vel_z", "cycle_step"):
            getattr(self, k).copy_(state[k])


class HeightCommand(TermBase):
    """Ours (the squat extension of the lower stage; off in the paper's configuration, whose
    G^l has no height): a pelvis height h* [m] ~ U(range_m), resampled at reset and every
    ``period_s``; ``pin`` fixes it (the squat scenario).

    - ``rate_mps`` > 0: the h* the policy reads (``height_m``) moves towards the drawn one
      (``target_m``) at most that fast, and starts each episode at ``nominal_m`` (standing),
      so a new draw is a squat or a rise, not a step. 0 (the first runs): h* is the draw.
    - ``posture``: the posture prior (``robot/squat.py``). The default pose of the legs' pitch
      joints follows h*, ``Task.pose_offset`` = the leg IK offsets for a drop of
      ``nominal_m - h*`` from the legs' ``stance_rad``, so the policy's actions (scale 0.1)
      stay residuals of a squat they could not reach (0.88 rad of knee for 10 cm).
    - ``active_share`` < 1 (the delta stage's ``squat_share``): only the first
      round(active_share * N) envs draw h*; the others stand at ``nominal_m`` (no posture
      offset), where a lower policy without the height command drives the legs.
    """

    def __init__(self, range_m: tuple[float, float] = (0.68, 0.78), period_s: float = 10.0, rate_mps: float = 0.0,
                 posture: bool = False, nominal_m: float = 0.78, stance_rad=(0.0, 0.0, 0.0),
                 active_share: float = 1.0) -> None:  # fmt: skip
        if not 0.0 <= active_share <= 1.0:
            raise ValueError(f"HeightCommand active_share={active_share!r}: must be in [0, 1]")
        self.active_share = float(active_share)
        self.range_m, self.period_s = tuple(range_m), period_s
        self.rate_mps, self.posture, self.nominal_m = float(rate_mps), bool(posture), float(nominal_m)
        self.stance_rad = tuple(float(x) for x in stance_rad)
        if len(self.stance_rad) != 3:
            raise ValueError(f"stage.height.stance_rad={list(stance_rad)!r}: need (hip pitch, knee, ankle pitch) [rad]")
        self.fixed: float | torch.Tensor | None = None  # set by pin()

    @classmethod
    def from_config(cls, h, active_share: float = 1.0) -> HeightCommand:
        """From a ``stage.height`` config, typed or as saved in a checkpoint (which may predate
        ``rate_mps``, ``posture`` and ``nominal_m``: their defaults, the runs before them)."""
        get = h.get if hasattr(h, "get") else lambda k, d: getattr(h, k, d)
        return cls(tuple(get("range_m", (0.68, 0.78))), float(get("period_s", 10.0)), float(get("rate_mps", 0.0)),
                   bool(get("posture", False)), float(get("nominal_m", 0.78)), tuple(get("stance_rad", (0.0, 0.0, 0.0))),
                   active_share)  # fmt: skip

    def bind(self, env) -> None:
        super().bind(env)
        # standing until the first reset draws h*: a resume from a run without this command
        # (the delta's squat_share added to a walking run) starts its envs upright
        self.height_m = torch.full((env.num_envs,), self.nominal_m)
        self.target_m = torch.full((env.num_envs,), self.nominal_m)
        self.standing = torch.arange(env.num_envs) >= round(self.active_share * env.num_envs)
        self.period_steps = max(1, round(self.period_s / env.step_dt_s))
        if self.posture:
            from locomanip.robot.squat import LEG_JOINTS

            self._leg_idx = [env.info.actuated_joints.index(j) for j in LEG_JOINTS]
            env.task.pose_offset = torch.zeros(env.num_envs, len(env.info.actuated_joints))

    def pin(self, height_m) -> None:
        """h* = ``height_m`` (a float, or one per env) now and at every later draw, with no
        rate limit (the squat scenario and ``scripts/squat_probe.py``)."""
        self.fixed = height_m if isinstance(height_m, float | int) else torch.as_tensor(height_m, dtype=torch.float32).clone()
        self.target_m[:] = self.fixed
        self.height_m[:] = self.fixed
        self._apply_posture()

    def _resample(self, ids) -> None:
        if ids.numel() == 0:
            return
        if isinstance(self.fixed, torch.Tensor):
            self.target_m[ids] = self.fixed[ids]
        elif self.fixed is not None:
            self.target_m[ids] = float(self.fixed)
        else:
            lo, hi = self.range_m
            self.target_m[ids] = lo + (hi - lo) * torch.rand(ids.numel(), generator=self.env.rng)
            if self.active_share < 1.0:
                self.target_m[ids[self.standing[ids]]] = self.nominal_m

    def _apply_posture(self) -> None:
        if self.posture:
            from locomanip.robot.squat import leg_offsets

            self.env.task.pose_offset[:, self._leg_idx] = leg_offsets(self.nominal_m - self.height_m, self.stance_rad)

    def reset(self, env_ids):
        self._resample(env_ids)
        if self.rate_mps > 0 and self.fixed is None:
            self.height_m[env_ids] = self.nominal_m
        else:
            self.height_m[env_ids] = self.target_m[env_ids]
        self._apply_posture()

    def post_physics(self):
        due = (self.env.episode_step % self.period_steps == 0) & (self.env.episode_step > 0)
        self._resample(due.nonzero().flatten())
        if self.rate_mps > 0:
            step = self.rate_mps * self.env.step_dt_s
            self.height_m += (self.target_m - self.height_m).clamp(-step, step)
        else:
            self.height_m.copy_(self.target_m)
        self._apply_posture()

    def state_dict(self) -> dict:
        return {"height_m": self.height_m.clone(), "target_m": self.target_m.clone()}

    def load_state_dict(self, state: dict) -> None:
        self.height_m.copy_(state["height_m"])
        self.target_m.copy_(state.get("target_m", state["height_m"]))
        self._apply_posture()
