"""Upper-body stage (Sec. III-B): torso fixed, the policy drives the 14 arm joints to hand
goals sampled by forward kinematics (Alg. 1), rewarded by the heuristic joint-space +
task-space reward whose (alpha_pose, sigma) advance on reward plateaus.

Episode: ``episode_length_s`` (10 s) with a new goal every ``goal_period_s`` (5 s); no
termination (the torso is fixed, nothing can fall), so every episode ends in a time-out.
"""

from __future__ import annotations

import torch

from locomanip.config.schema import UpperStageConfig
from locomanip.envs.task import RewardTerm, Task
from locomanip.mdp import rewards
from locomanip.mdp.goals import GoalSampler, HandGoals
from locomanip.mdp.math import quat_error_angle, quat_to_euler_xyz, quat_to_rot6d
from locomanip.mdp.randomization import HandPushes, ModelRandomizer, uniform
from locomanip.mdp.schedule import PlateauSchedule
from locomanip.robot import g1

ORIENTATION_ENCODINGS = {"rot6d": 6, "euler": 3}


# --- the heuristic reward (Eq. 6-8), one term per function -------------------------------
def heuristic_joint(task: UpperTask) -> torch.Tensor:
    """r_joint = exp(-||q^u - q^{u*}|| / sigma^2), as the paper writes it (norm, not squared)."""
    err = (task.env.state.joint_pos - task.goal_joint_pos).norm(dim=-1)
    return torch.exp(-err / task.schedule.current.sigma**2)


def heuristic_pose(task: UpperTask) -> torch.Tensor:
    """r_pose = sum_i ||d*_i - d_i|| + 1/2 sum_i ||Log(eta_i conj(eta*_i))||, i in {L, R}:
    a distance [m + rad], so its weight alpha_pose is negative."""
    pos_err, ori_err = task.tracking_errors()
    return pos_err.sum(-1) + 0.5 * ori_err.sum(-1)


class UpperTask(Task):
    name = "upper"
    variant = "fixed_torso"

    def __init__(self, cfg: UpperStageConfig) -> None:
        super().__init__(g1.UPPER_JOINTS, cfg.action_scale)
        if cfg.orientation_encoding not in ORIENTATION_ENCODINGS:
            raise ValueError(
                f"stage.orientation_encoding={cfg.orientation_encoding!r}; allowed: {sorted(ORIENTATION_ENCODINGS)}"
            )
        self.cfg = cfg
        self.episode_length_s = cfg.episode_length_s
        self.schedule = PlateauSchedule(cfg.schedule, cfg.plateau_window, cfg.plateau_threshold)
        self.sampler = GoalSampler(cfg.workspace)
        s = self.schedule.current
        self.reward_terms = {
            "heuristic_joint": RewardTerm(heuristic_joint, s.alpha_joint, {}),
            "heuristic_pose": RewardTerm(heuristic_pose, s.alpha_pose, {}),
            "collision": RewardTerm(rewards.self_collision, cfg.collision_weight, {}),
            "action_rate": RewardTerm(rewards.action_rate, cfg.action_rate.start, {}),
            "joint_vel": RewardTerm(rewards.joint_vel_l2, cfg.joint_vel.start, {}),
        }
        self.fixed_goals: HandGoals | None = None  # eval: one held-out goal per env

    def bind(self, env) -> None:
        super().bind(env)
        n = env.num_envs
        self.default_pos = torch.as_tensor(env.info.default_joint_pos, dtype=torch.float32)
        self.goal_joint_pos = torch.zeros(n, 14)
        self.goal_pos = torch.zeros(n, 2, 3)
        self.goal_quat = torch.zeros(n, 2, 4)
        self.goal_quat[..., 0] = 1.0
        self.goal_timer_s = torch.zeros(n)
        self.episode_phase = torch.zeros(n, dtype=torch.long)
        self.period_steps = max(1, int(round(self.cfg.goal_period_s / env.step_dt_s)))
        self._err_sum = torch.zeros(2, 2)  # [pos/ori, hand]
        self._err_count = 0
        r = self.cfg.randomization
        self.randomizer = ModelRandomizer(r, env.sim, env.info.hand_bodies) if r.enabled else None
        self.pushes = HandPushes(r, env.sim, env.info.hand_bodies, env.step_dt_s) if r.enabled else None

    # --- goals --------------------------------------------------------------------------
    def set_fixed_goals(self, goals: HandGoals) -> None:
        """Pin goal i to env i (evaluation on a held-out set); no resampling."""
        if goals.joint_pos.shape[0] != self.env.num_envs:
            raise ValueError(f"{goals.joint_pos.shape[0]} goals for {self.env.num_envs} envs")
        self.fixed_goals = goals

    def _resample(self, ids: torch.Tensor) -> None:
        if ids.numel() == 0:
            return
        if self.fixed_goals is not None:
            g = HandGoals(*(x[ids] for x in (self.fixed_goals.joint_pos, self.fixed_goals.pos_torso,
                                                self.fixed_goals.quat_torso)))  # fmt: skip
        else:
            g = self.sampler.sample(ids.numel(), self.env.rng)
        self.goal_joint_pos[ids], self.goal_pos[ids], self.goal_quat[ids] = g.joint_pos, g.pos_torso, g.quat_torso
        self.goal_timer_s[ids] = 0.0

    # --- hooks --------------------------------------------------------------------------
    def reset_envs(self, env_ids: torch.Tensor) -> None:
        env = self.env
        if self.randomizer is not None:
            self.randomizer.apply(env_ids, env.rng)
            self.pushes.reset(env_ids, env.rng)
            # Table III: initial joint positions x U(0.5, 1.5) of the default
            scale = uniform(self.cfg.randomization.joint_pos_scale, (env_ids.numel(), 14), env.rng)
            qpos = env.sim.field("qpos")
            adr = torch.as_tensor(env.info.qpos_adr)
            qpos[env_ids[:, None], adr] = self.default_pos.double() * scale
        self.episode_phase[env_ids] = self.schedule.index
        self._resample(env_ids)

    def pre_physics(self) -> None:
        if self.pushes is not None:
            self.pushes.step(self.env.rng)

    def post_physics(self) -> None:
        self.goal_timer_s += self.env.step_dt_s
        if self.fixed_goals is None:
            due = (self.env.episode_step % self.period_steps == 0) & (self.env.episode_step > 0)
            self._resample(due.nonzero().flatten())
        pos_err, ori_err = self.tracking_errors()
        self._err_sum[0] += pos_err.mean(0)
        self._err_sum[1] += ori_err.mean(0)
        self._err_count += 1

    def tracking_errors(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-hand position error [m] and orientation error [rad], torso frame: [N, 2] each."""
        s = self.env.state
        pos_err = (s.hand_pos_torso() - self.goal_pos).norm(dim=-1)
        ori_err = quat_error_angle(s.hand_quat_torso(), self.goal_quat)
        return pos_err, ori_err

    def joint_vel(self) -> torch.Tensor:
        return self.env.state.joint_vel

    def on_iteration(self, iteration: int) -> None:
        for name in ("action_rate", "joint_vel"):
            self.reward_terms[name].weight = getattr(self.cfg, name).at(iteration)

    def on_episodes_end(self, env_ids: torch.Tensor, episode_reward: torch.Tensor) -> None:
        if self.schedule.add(episode_reward.tolist(), self.episode_phase[env_ids].tolist()):
            self._apply_schedule()

    def _apply_schedule(self) -> None:
        s = self.schedule.current
        self.reward_terms["heuristic_joint"].weight = s.alpha_joint
        self.reward_terms["heuristic_pose"].weight = s.alpha_pose

    # --- observations -------------------------------------------------------------------
    def _encode(self, quat: torch.Tensor) -> torch.Tensor:  # [N, 2, 4] -> [N, 2 * k]
        enc = quat_to_rot6d(quat) if self.cfg.orientation_encoding == "rot6d" else quat_to_euler_xyz(quat)
        return enc.flatten(1)

    def observation_dims(self) -> dict[str, int]:
        k = ORIENTATION_ENCODINGS[self.cfg.orientation_encoding]
        return {
            "joint_pos_rel": 14, "joint_vel": 14, "last_action": 14, "hand_goal_torso": 2 * (3 + k),
            # privileged (critic) inputs; also usable by the policy where a config says so
            "goal_joint_error": 14,  # q* - q [rad]: what the joint-space term rewards
            "hand_pose_error": 8,  # goal - hand position [m, torso frame] x2, orientation error [rad] x2
            "hand_pose_torso": 2 * (3 + k),  # the hands' own pose, torso frame
        }  # fmt: skip

    def observations(self) -> dict[str, torch.Tensor]:
        s = self.env.state
        hand_pos, hand_quat = s.hand_pos_torso(), s.hand_quat_torso()
        ori_err = quat_error_angle(hand_quat, self.goal_quat)
        return {
            "joint_pos_rel": s.joint_pos - self.default_pos,
            "joint_vel": s.joint_vel,
            "last_action": self.env.action.clone(),
            "hand_goal_torso": torch.cat((self.goal_pos.flatten(1), self._encode(self.goal_quat)), dim=-1),
            "goal_joint_error": self.goal_joint_pos - s.joint_pos,
            "hand_pose_error": torch.cat(((self.goal_pos - hand_pos).flatten(1), ori_err), dim=-1),
            "hand_pose_torso": torch.cat((hand_pos.flatten(1), self._encode(hand_quat)), dim=-1),
        }

    # --- logging ------------------------------------------------------------------------
    def metrics(self) -> dict[str, float]:
        mean_new, mean_old = self.schedule.means()
        out = {
            "schedule_phase": self.schedule.index,
            "sigma": self.schedule.current.sigma,
            "alpha_pose": self.schedule.current.alpha_pose,
            "alpha_joint": self.schedule.current.alpha_joint,
            "weight/action_rate": self.reward_terms["action_rate"].weight,
            "weight/joint_vel": self.reward_terms["joint_vel"].weight,
            # the plateau rule's inputs: mean return of the newest 100 episodes of this phase,
            # of the 100 before, and |difference| (advance when < plateau_threshold)
            "plateau_mean_new": mean_new,
            "plateau_mean_old": mean_old,
            "plateau_criterion": self.schedule.criterion(),
        }
        if self._err_count:
            e = self._err_sum / self._err_count
            out.update({
                "position_error_m": float(e[0].mean()), "orientation_error_rad": float(e[1].mean()),
                "left_position_error_m": float(e[0, 0]), "left_orientation_error_rad": float(e[1, 0]),
                "right_position_error_m": float(e[0, 1]), "right_orientation_error_rad": float(e[1, 1]),
            })  # fmt: skip
            self._err_sum.zero_()
            self._err_count = 0
        return out

    def trace(self, env_id: int) -> tuple[dict[str, float], dict]:
        s = self.env.state
        pos, quat = s.hand_pos_torso()[env_id], s.hand_quat_torso()[env_id]
        pos_err, ori_err = self.tracking_errors()
        scalars: dict[str, float] = {"torso/height_m": float(s.torso_pos_w[env_id, 2])}
        for h, side in enumerate(("left", "right")):
            for a, axis in enumerate("xyz"):
                scalars[f"hand/{side}/pos_torso_{axis}/goal"] = float(self.goal_pos[env_id, h, a])
                scalars[f"hand/{side}/pos_torso_{axis}/actual"] = float(pos[h, a])
            rpy_goal, rpy = quat_to_euler_xyz(self.goal_quat[env_id, h]), quat_to_euler_xyz(quat[h])
            for a, axis in enumerate(("roll", "pitch", "yaw")):
                scalars[f"hand/{side}/{axis}_torso/goal"] = float(rpy_goal[a])
                scalars[f"hand/{side}/{axis}_torso/actual"] = float(rpy[a])
            scalars[f"error/{side}/position_m"] = float(pos_err[env_id, h])
            scalars[f"error/{side}/orientation_rad"] = float(ori_err[env_id, h])
            if self.pushes is not None:
                scalars[f"force/{side}_hand_n"] = float(
                    self.pushes.force[env_id, h].norm() * (self.pushes.push_left_s[env_id, h] > 0)
                )
        scalars["schedule/sigma"] = self.schedule.current.sigma
        points = {"hands/goal_torso": self.goal_pos[env_id].numpy(), "hands/actual_torso": pos.numpy()}
        return scalars, points

    # --- state --------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "schedule": self.schedule.state_dict(),
            "goal_joint_pos": self.goal_joint_pos.clone(), "goal_pos": self.goal_pos.clone(),
            "goal_quat": self.goal_quat.clone(), "goal_timer_s": self.goal_timer_s.clone(),
            "episode_phase": self.episode_phase.clone(),
            "weights": {k: t.weight for k, t in self.reward_terms.items()},
            "err": (self._err_sum.clone(), self._err_count),
            "pushes": None if self.pushes is None else (
                self.pushes.next_push_s.clone(), self.pushes.push_left_s.clone(), self.pushes.force.clone()
            ),
        }  # fmt: skip

    def load_state_dict(self, state: dict) -> None:
        self.schedule.load_state_dict(state["schedule"])
        self.goal_joint_pos.copy_(state["goal_joint_pos"])
        self.goal_pos.copy_(state["goal_pos"])
        self.goal_quat.copy_(state["goal_quat"])
        self.goal_timer_s.copy_(state["goal_timer_s"])
        self.episode_phase.copy_(state["episode_phase"] if "episode_phase" in state else state["episode_stage"])
        for k, w in state["weights"].items():
            self.reward_terms[k].weight = w
        self._err_sum.copy_(state["err"][0])
        self._err_count = state["err"][1]
        if self.pushes is not None and state["pushes"] is not None:
            for dst, src in zip((self.pushes.next_push_s, self.pushes.push_left_s, self.pushes.force), state["pushes"]):
                dst.copy_(src)
