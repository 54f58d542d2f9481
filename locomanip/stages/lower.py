"""Lower-body stage (Sec. III-C): the floating G1 walks to a velocity command while exerting
a commanded force f*; the frozen upper policy drives the arms from its own Alg. 1 goals.

- Actions: the 15 lower joints (waist, legs) at scale 0.1; the 14 arm joints come from the
  frozen ``stage.upper_policy`` (``FrozenPolicyAction``, scale 0.5), which reads the arms'
  state and its own last action under ``upper_*`` keys and the hand goals ``hand_goal_torso``.
- G^l = [v*_x, w*_z, f*, s]: the velocity command cycles every ``velocity.period_s``; the
  force command (``ForceCommand`` + ``mdp.force.LowerForceRule``) shares the cycle. ``s`` is
  the push (+1) / pull (-1) sign, our extension for commands at rest (see mdp/force.py).
- Terminations: a fall (pelvis below 0.4 m or tilted past 60 deg) and the time-out.
"""

from __future__ import annotations

import copy
import itertools
import math
import sys
from dataclasses import dataclass, field

import numpy as np
import torch

from locomanip.config.domain import choice, num, pair
from locomanip.config.registry import register
from locomanip.config.schema import RandomizationConfig, StageConfig, WorkspaceConfig
from locomanip.robot import g1 as _g1

LOWER, UPPER = slice(0, 15), slice(15, 29)


@dataclass
class VelocityConfig:
    lin_vel_x: tuple[float, float] = pair((-0.6, 1.0))  # m/s (Sec. IV-A)
    ang_vel_z: tuple[float, float] = pair((-math.pi / 2, math.pi / 2))  # rad/s
    period_s: float = num(10.0, gt=0.0)  # the command cycle: 4 m is reachable above 0.4 m/s
    rest_prob: float = num(0.1, ge=0.0, le=1.0)  # ours: cycles at zero velocity (pushing from rest)


@dataclass
class ForceConfig:
    enabled: bool = True
    curriculum: bool = True  # False: f_max never moves (the no-curriculum ablation)
    # paper: f* = 0 w.p. 0.1, U(0, f_max) w.p. 0.4, f_max w.p. 0.5; max: the no-sampling ablation
    sampling: str = choice("paper", ("paper", "max", "uniform"))
    f_max_init_n: float = num(0.0, ge=0.0)  # <= cap_n
    step_n: float = num(2.0, ge=0.0)  # delta f
    cap_n: float = num(50.0, ge=0.0)  # f^max
    eps_lin: float = num(0.3, gt=0.0)  # m/s
    eps_ang: float = num(0.45, gt=0.0)  # rad/s
    eps_dis_m: float = num(4.0)  # any finite value (<= 0: the distance condition always holds)
    # ours: env (each env its own f_max, the default) | global (one f_max for the batch, raised
    # by delta f when any cycle sampled at it meets C; mdp/force.py says why both exist)
    scope: str = choice("env", ("env", "global"))
    # ours (0 = the paper): the share of cycles with f* ~ U(0, cap_n) whatever f_max is, so the
    # policy meets forces above the curriculum before the curriculum asks for them
    mix_prob: float = num(0.0, ge=0.0, le=1.0)
    # ours (0 = the paper): the share of cycles set to f* = 0 on top of the paper's 0.1, after
    # the mix; more walking without force, where the robot walked slowest (docs/results.md)
    zero_prob: float = num(0.0, ge=0.0, le=1.0)
    # ours: what the push/pull sign input reads. always: s, also when f* = 0 (the runs so far).
    # with_force: s where f* > 0, 0 where f* = 0 (nothing to lean against). Measured at 3959 of
    # runs/lower/walk_global (commit 77cb5f7): at f* = 0 the input alone moved the standing robot at +0.19 m/s
    # (s = +1) or -0.19 m/s (s = -1), and at s = 0 it drifted 0.02 (docs/results.md)
    sign_obs: str = choice("always", ("always", "with_force"))
    # ours (0 / (1, 1) = the paper's constant reaction): a cart-like load while f* > 0. The
    # reaction along the heading becomes -(s f* r + m a), with a load mass m ~ U(load_mass_kg)
    # and a resistance scale r ~ U(load_resistance_scale) drawn per cycle, and a the pelvis'
    # forward acceleration low-passed with load_filter_s (mdp/force.py, ``cart_load``). The
    # constant reaction taught a lean for f* that a cart does not return: it resists with
    # m a + its rolling resistance (22-24 N at a steady 0.8 m/s under f* = 40 N, 97-123 N in
    # the impulses when stepping starts; docs/results.md).
    load_mass_kg: tuple[float, float] = pair((0.0, 0.0), ge=0.0)
    load_resistance_scale: tuple[float, float] = pair((1.0, 1.0), ge=0.0)
    load_filter_s: float = num(0.1, ge=0.0)


@dataclass
class GaitConfig:
    enabled: bool = False
    period_s: float = num(0.8, gt=0.0)
    offset: float = num(0.5, ge=0.0, le=1.0)  # right leg behind the left, in cycles
    stance: float = num(0.55, gt=0.0, lt=1.0)  # share of the cycle in stance


@dataclass
class HeightConfig:
    enabled: bool = False
    range_m: tuple[float, float] = pair((0.68, 0.78))  # pelvis height; 0.78 m stands, 0.68 m is 10 cm lower
    period_s: float = num(10.0, gt=0.0)
    # ours (0 = a new draw is a step in h*): h* moves to each draw at most this fast [m/s], from
    # nominal_m at every reset
    rate_mps: float = num(0.0, ge=0.0)
    # ours (false = the first squat runs): the posture prior, the legs' default pose follows h*
    # (robot/squat.py says why the 0.1 action scale cannot squat without it)
    posture: bool = False
    nominal_m: float = num(0.78, gt=0.0)  # the h* at which the posture is the default pose
    # the (hip pitch, knee, ankle pitch) offsets from the default pose the policy stands at: the
    # posture's IK starts there (robot/squat.py; 0 = the default pose)
    stance_rad: tuple[float, float, float] = num((0.0, 0.0, 0.0), ge=-1.5, le=1.5)


@dataclass
class LowerRandomizationConfig(RandomizationConfig):
    """Table III, lower-body column (friction, hand mass, initial joints and hand pushes as the
    upper column, plus the floating-base terms)."""

    torso_mass_offset_kg: tuple[float, float] = pair((-5.0, 5.0))
    root_velocity: tuple[float, float] = pair((-0.5, 0.5))
    push_interval_s: tuple[float, float] = pair((10.0, 15.0), gt=0.0)
    push_velocity: tuple[float, float] = pair((-1.0, 1.0))


@dataclass
class Config(StageConfig):
    """``stage=lower``: the defaults here; conf/stage/lower.yaml sets what differs (its inputs
    and Table II's terms)."""

    name: str = "lower"
    action_scale: float = num(0.1, gt=0.0)  # Table I
    upper_action_scale: float = num(0.5, gt=0.0)  # the frozen upper policy's own scale
    episode_length_s: float = num(20.0, gt=0.0)
    upper_policy: str = "pretrained:upper"
    goal_period_s: float = num(5.0, gt=0.0)  # the frozen upper policy's goals are resampled this often
    # Ours, not the paper's (0 = the paper: the arms move from iteration 0). The frozen upper
    # policy's action is scaled by min(1, iteration / upper_ramp_iterations): with the arms at
    # the default pose the PD-held robot stands passively, with the upper policy's arm motion it
    # falls forward in ~1.3 s (measured, zero lower actions), so early training starts near
    # the standing equilibrium and the arm disturbance grows as the policy learns to balance.
    upper_ramp_iterations: int = num(0, ge=0)
    # Ours (1 = the paper: no filter). An exponential low-pass on the frozen upper policy's arm
    # action, a = ema * a_upper + (1 - ema) * a_prev. The shipped upper policy was trained on a
    # fixed torso and its targets jitter; on the floating robot that jitter yaws the pelvis, and
    # the gyro's |w_z|, which the angular-velocity error sees, is more than halved at ema 0.3
    # (0.55 -> 0.23 rad/s, hand error 5.1 -> 4.5 cm; docs/results.md, "From stepping to walking").
    upper_action_ema: float = num(1.0, gt=0.0, le=1.0)
    # Ours ("joint" = the paper: one query of the frozen upper policy for both arms).
    # "per_arm": each arm's action from a query in which the other arm mirrors it
    # (locomanip/rl/per_arm.py), for two different hand goals at once (the letters scenario)
    upper_query: str = "joint"
    # Ours (legged_gym's only_positive_rewards; False = the paper as written): each step's
    # reward is clipped at 0 before the termination penalty is added (RewardManager).
    only_positive_rewards: bool = False
    # Ours (0 = the paper): the disturbances of Table III (initial joint scale, root velocity,
    # pushes, hand forces; not the model parameters) grow from 0 to their full range over this
    # many iterations. Zero actions with the full set fall in 98 % of 10 s episodes (median
    # 1.3 s), without them in 11 %: the policy first learns to walk, then to recover.
    disturbance_ramp_iterations: int = num(0, ge=0)
    # Ours (off = the paper): a gait clock the policy observes (add gait_phase to policy_obs and
    # critic_obs) and the gait_contact / feet_swing_height rewards read (experiment=lower).
    gait: GaitConfig = field(default_factory=lambda: GaitConfig())
    # Ours (off = the paper): a pelvis-height command h* for the squat scenario; add
    # height_command to the observation groups and a track_base_height reward to use it.
    height: HeightConfig = field(default_factory=lambda: HeightConfig())
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)
    velocity: VelocityConfig = field(default_factory=VelocityConfig)
    force: ForceConfig = field(default_factory=ForceConfig)
    randomization: LowerRandomizationConfig = field(default_factory=LowerRandomizationConfig)
    min_pelvis_height_m: float = num(0.4, ge=0.0)
    max_tilt_cos: float = num(0.5, ge=-1.0, le=1.0)

    def __post_init__(self) -> None:
        from locomanip.rl.per_arm import QUERIES

        if self.upper_query not in QUERIES:
            raise ValueError(f"stage.upper_query={self.upper_query!r}: allowed {list(QUERIES)}")


def build(cfg: Config):
    from locomanip.managers import (
        CommandManager,
        CurriculumManager,
        EventManager,
        ManagerTask,
        ObservationManager,
        TerminationManager,
    )
    from locomanip.mdp import events as ev
    from locomanip.mdp.commands import HandGoalCommand, VelocityCommand
    from locomanip.mdp.curricula import LinearGain
    from locomanip.mdp.observations import OBSERVATIONS as O
    from locomanip.mdp.terminations import fell
    from locomanip.robot import g1
    from locomanip.stages.common import reward_manager

    lo = {"first": 0, "count": 15}
    up = {"first": 15, "count": 14}
    observations = ObservationManager({
        "joint_pos_rel": (O["joint_pos_rel"], lo), "joint_vel": (O["joint_vel"], lo),
        "base_ang_vel_b": (O["base_ang_vel_b"], {}), "projected_gravity_b": (O["projected_gravity_b"], {}),
        "last_action": (O["last_action"], lo), "velocity_command": (O["velocity_command"], {}),
        "base_lin_vel_b": (O["base_lin_vel_b"], {}),  # privileged (critic)
        **({"gait_phase": (O["gait_phase"], {})} if cfg.gait.enabled else {}),
        **({"height_command": (O["height_command"], {})} if cfg.height.enabled else {}),
        # the frozen upper policy's own inputs
        "upper_joint_pos_rel": (O["joint_pos_rel"], up), "upper_joint_vel": (O["joint_vel"], up),
        "upper_last_action": (O["last_action"], up), "hand_goal_torso": (O["hand_goal_torso"], {}),
        # read only by an upper policy trained with it (stage.policy_obs with hand_pose_torso)
        "upper_hand_pose_torso": (O["hand_pose_torso"], {}),
    })  # fmt: skip
    r = cfg.randomization
    events = {"feet": ev.FeetContactTracker()}
    if cfg.gait.enabled:
        events["gait"] = ev.GaitClock(cfg.gait.period_s, cfg.gait.offset, cfg.gait.stance)
    dist = LinearGain(cfg.disturbance_ramp_iterations, "disturbance_gain")
    if r.enabled:
        events.update(ev.start_only(r, ev.with_action_delay(r, {
            "model": ev.ModelRandomization(r), "torso_mass": ev.BodyMassOffset(g1.TORSO_BODY, r.torso_mass_offset_kg),
            "hand_pushes": ev.HandPushEvent(r, dist), "initial_joints": ev.InitialJointScale(r.joint_pos_scale, dist),
            "root_velocity": ev.RootVelocityReset(r.root_velocity, dist),
            "push": ev.PushRobot(r.push_interval_s, r.push_velocity, dist),
        })))  # fmt: skip
    v = cfg.velocity
    commands = {
        "velocity": VelocityCommand(tuple(v.lin_vel_x), tuple(v.ang_vel_z), v.period_s, v.rest_prob),
        "hand_goal": HandGoalCommand(cfg.workspace, cfg.goal_period_s),
    }
    if cfg.height.enabled:
        from locomanip.mdp.commands import HeightCommand

        commands["height"] = HeightCommand.from_config(cfg.height)
    scale = [cfg.action_scale] * 15 + [cfg.upper_action_scale] * 14
    return ManagerTask(
        name="lower", variant="floating", action_joints=g1.JOINT_NAMES, action_scale=scale,
        episode_length_s=cfg.episode_length_s, observations=observations, rewards=reward_manager(cfg.rewards, cfg.only_positive_rewards),
        terminations=TerminationManager({"fell": (fell, {"min_pelvis_height_m": cfg.min_pelvis_height_m,
                                                         "max_tilt_cos": cfg.max_tilt_cos})}),
        events=EventManager(events), commands=CommandManager(commands),
        wrench_bodies=(g1.TORSO_BODY,) if cfg.force.enabled else (),
        curricula=CurriculumManager({"upper_gain": LinearGain(cfg.upper_ramp_iterations, "upper_gain"),
                                     "disturbance_gain": dist}),  # fmt: skip
    )  # fmt: skip


UPPER_KEYS = {"joint_pos_rel": "upper_joint_pos_rel", "joint_vel": "upper_joint_vel",
              "last_action": "upper_last_action", "hand_goal_torso": "hand_goal_torso",
              "hand_pose_torso": "upper_hand_pose_torso"}  # fmt: skip


def force_command(cfg, base_env, sign_obs: str | None = None):
    """The ``ForceCommand`` transform of ``cfg.stage.force`` on the stage's velocity cycle
    (the lower stage's, and the delta stage's for its frozen lower policy, which passes the
    ``sign_obs`` that policy was trained with)."""
    from locomanip.mdp.force import LowerForceRule
    from locomanip.transforms import ForceCommand

    f = cfg.stage.force
    rule = LowerForceRule(base_env, eps_lin=f.eps_lin, eps_ang=f.eps_ang, eps_dis_m=f.eps_dis_m,
                          step_n=f.step_n, cap_n=f.cap_n, sampling=f.sampling, curriculum=f.curriculum,
                          mix_prob=f.mix_prob, zero_prob=f.zero_prob, load_mass_kg=tuple(f.load_mass_kg),
                          load_resistance_scale=tuple(f.load_resistance_scale), load_filter_s=f.load_filter_s)  # fmt: skip
    cycle = base_env.task.command("velocity").period_steps
    return ForceCommand(rule, base_env.num_envs, cycle, f.f_max_init_n, seed=cfg.seed + 7919, scope=f.scope,
                        sign_obs=f.sign_obs if sign_obs is None else sign_obs)  # fmt: skip


def transforms(cfg, base_env) -> list:
    """Innermost first: the force command (its wrench and observation), then the frozen upper
    policy filling the arm joints 15..28 of the action."""
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.rl.policy import check_obs_dims, load_actor
    from locomanip.transforms import FrozenPolicyAction

    st = cfg.stage
    out = [force_command(cfg, base_env)] if st.force.enabled else []
    upper_ckpt = ckpt_io.load(ckpt_io.frozen_ref(st, "upper_policy"))  # the pinned file (frozen_sha256)
    actor = load_actor(upper_ckpt)
    unknown = [k for k in actor.obs_keys if k not in UPPER_KEYS]
    if unknown:
        raise ValueError(f"stage.upper_policy={st.upper_policy!r} reads {unknown}; the lower stage provides {sorted(UPPER_KEYS)}")
    check_obs_dims(actor, base_env.observation_spec, UPPER_KEYS)
    gain = base_env.task.curriculum("upper_gain")
    from locomanip.rl.per_arm import query_wrapper

    query = query_wrapper(st.upper_query, actor, upper_ckpt)
    out.append(FrozenPolicyAction(actor.net, [UPPER_KEYS[k] for k in actor.obs_keys], list(range(15, 29)),
                                  gain=lambda: gain.value, ema=st.upper_action_ema, prev_key="upper_last_action",
                                  query=query))  # fmt: skip
    return out


# --- evaluation ------------------------------------------------------------------------------


VX, WZ, FORCES = (0.0, 0.5, 1.0), (0.0, 1.0, -1.0), (0.0, 20.0, 40.0)
MIN_STEP_AIR_S = 0.1  # the shortest air phase that counts as a step in ``touchdowns_per_s``


def step_touchdowns(feet) -> torch.Tensor:
    """Touchdowns this step [N] that end at least ``MIN_STEP_AIR_S`` in the air: contact flicker
    under a rocking foot (a policy that only stands showed ~6 such one-step "touchdowns" per
    second) is not a step."""
    return ((feet.first_contact > 0) & (feet.last_air_time_s >= MIN_STEP_AIR_S)).sum(-1)


def _metrics(lin, ang, fell, steps_hz) -> dict:
    """The gate's three metrics, plus ``touchdowns_per_s`` (both feet, before any fall, after at
    least ``MIN_STEP_AIR_S`` in the air): ~0 for a policy that stands, 2.5 for the 0.8 s gait
    clock, so "does it step" is in eval.json."""
    return {"lin_vel_error_mps": float(lin.mean()), "ang_vel_error_radps": float(ang.mean()),
            "fall_rate": float(fell.float().mean()), "touchdowns_per_s": float(steps_hz.mean())}  # fmt: skip


@torch.no_grad()
def evaluate(cfg, ckpt: dict, run_dir, factory, forces: tuple[float, ...] = FORCES) -> dict:
    """``python -m locomanip.eval stage=lower``: the command grid v*_x in {0, 0.5, 1.0} m/s x
    w*_z in {0, +1, -1} rad/s x f* in {0, 20, 40} N (pushing: the reaction acts backwards along
    the heading), ``eval.episodes_per_cell`` episodes of ``eval.episode_s`` per cell on the
    nominal model, deterministic policy. Per episode: the mean over its steps before any fall
    of ||(v*_x, 0) - v_xy|| (base frame) and |w*_z - w_z|, and whether it fell. ``forces``
    picks a subset of the f* column (a diagnostic that needs only f* = 0)."""
    from locomanip.log.rerun_log import RerunTrace
    from locomanip.log.robot3d import log_run, record_env
    from locomanip.mdp.math import quat_rotate_inv
    from locomanip.rl.policy import load_actor
    from locomanip.robot import g1
    from locomanip.transforms import POLICY_OBS_KEY
    from locomanip.transforms.force_command import find_force_command

    ev = cfg.eval
    cells = list(itertools.product(VX, WZ))
    per = ev.episodes_per_cell
    step_dt = cfg.env.decimation * g1.PHYSICS_DT_S
    steps = max(1, round(ev.episode_s / step_dt))
    cfg = copy.deepcopy(cfg)
    cfg.env.num_envs = len(cells) * per
    cfg.env.nan_actions = "reset"
    cfg.stage.randomization.enabled = ev.randomization
    cfg.stage.upper_ramp_iterations = 0  # the arms move fully, as after training
    cfg.stage.disturbance_ramp_iterations = 0
    cfg.stage.episode_length_s = (steps + 1) * step_dt  # no time-out inside the episode
    cfg.stage.velocity.period_s = cfg.stage.episode_length_s * 10  # pinned anyway
    actor = load_actor(ckpt)
    vx = torch.tensor([c[0] for c in cells]).repeat_interleave(per)
    wz = torch.tensor([c[1] for c in cells]).repeat_interleave(per)
    out_cells, by_force, totals = [], {}, []
    trace = RerunTrace(run_dir / "eval.rrd", recording="eval-lower")
    frames: dict = {"t": []}
    t_offset = 0
    for force in forces:
        env = factory.make_training_env(cfg, seed=ev.seed)
        base = env.base_env
        variant = base.task.variant
        base.task.command("velocity").fixed = (vx, wz)
        find_force_command(env).pin(force, 1.0)
        td = env.reset()
        lin_sum, ang_sum = torch.zeros(cfg.env.num_envs), torch.zeros(cfg.env.num_envs)
        alive_steps, touchdowns = torch.zeros(cfg.env.num_envs), torch.zeros(cfg.env.num_envs)
        feet = base.task.event_manager["feet"]
        fell = torch.zeros(cfg.env.num_envs, dtype=torch.bool)
        for step in range(steps):
            td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
            td = env.step(td)["next"]
            s = base.state
            v_b = quat_rotate_inv(s.root_quat_w, s.root_lin_vel_w)
            alive = ~fell
            lin = torch.sqrt((vx - v_b[:, 0]) ** 2 + v_b[:, 1] ** 2)
            ang = (wz - s.base_ang_vel_b[:, 2]).abs()
            lin_sum += lin * alive
            ang_sum += ang * alive
            alive_steps += alive.float()
            touchdowns += step_touchdowns(feet) * alive
            fell |= td["terminated"].reshape(-1)
            if step % 2 == 0:  # the robot in 3D (env 0): its arms' goals as frames, f* as an arrow
                frames["t"].append((t_offset + step) * step_dt)
                goal = base.task.command("hand_goal") if "hand_goal" in base.task.command_manager.terms else None
                record_env(frames, base, None if goal is None else (goal.pos[0], goal.quat[0]), force)
            if step % 5 == 0:
                trace.log(t_offset + step, (t_offset + step) * step_dt, {
                    "torso/height_m": float(s.torso_pos_w[0, 2]), "base/v_x_mps": float(v_b[0, 0]),
                    "command/v_x_mps": float(vx[0]), "base/w_z_radps": float(s.base_ang_vel_b[0, 2]),
                    "command/w_z_radps": float(wz[0]), "force/command_n": force,
                    "force/applied_torso_n": float(s.sim.field("xfrc_applied")[0, base.wrench_body_ids[0], :3].norm()),
                    "feet/left_contact": float(s.foot_force_w()[0, 0, 2] > 1.0),
                    "feet/right_contact": float(s.foot_force_w()[0, 1, 2] > 1.0),
                }, {})  # fmt: skip
        t_offset += steps
        lin_mean, ang_mean = lin_sum / alive_steps.clamp_min(1), ang_sum / alive_steps.clamp_min(1)
        steps_hz = touchdowns / (alive_steps.clamp_min(1) * step_dt)
        for i, (cx, cw) in enumerate(cells):
            sl = slice(i * per, (i + 1) * per)
            out_cells.append({"vx": cx, "wz": cw, "force_n": force, **_metrics(lin_mean[sl], ang_mean[sl], fell[sl], steps_hz[sl])})
        by_force[f"{force:g}"] = _metrics(lin_mean, ang_mean, fell, steps_hz)
        totals.append((lin_mean, ang_mean, fell, steps_hz))
        env.close()
    log_run(trace, variant, {k: np.asarray(v) for k, v in frames.items()}, stride=1)
    trace.close()
    lin, ang, fell, steps_hz = (torch.cat(x) for x in zip(*totals))
    return {
        "total": _metrics(lin, ang, fell, steps_hz), "by_force_n": by_force, "cells": out_cells,
        "episodes_per_cell": per, "episode_s": ev.episode_s, "randomization": ev.randomization,
        "trained_env_steps": ckpt["env_steps"], "curriculum_fmax_n": ckpt.get("curriculum_fmax_n"),
    }  # fmt: skip


def summary(r: dict) -> str:
    """The line ``python -m locomanip.eval stage=lower`` prints above ``run dir:``."""
    parts = [f"f*={f} N: lin {m['lin_vel_error_mps']:.3f} m/s ang {m['ang_vel_error_radps']:.3f} rad/s "
             f"falls {m['fall_rate']:.1%} steps {m['touchdowns_per_s']:.2f}/s" for f, m in r["by_force_n"].items()]  # fmt: skip
    return "; ".join(parts) + f"  ({r['trained_env_steps']:,} env steps, f_max {r['curriculum_fmax_n']})"


# --- export ----------------------------------------------------------------------------------
def export_metadata(stage_cfg) -> dict:
    """The lower policy's own entries in the export metadata (``locomanip.export``): the ranges
    of its commands, which the controller clamps a user's command into (deploy/safety.py); the
    squat's posture prior as a table; and the low-pass the arms' action had while it learned
    (1 = none), which the controller applies to the upper policy's output."""
    ranges = {}
    vel = stage_cfg.get("velocity") or {}
    if vel:
        ranges["lin_vel_x"] = [float(x) for x in vel.lin_vel_x]
        ranges["ang_vel_z"] = [float(x) for x in vel.ang_vel_z]
    force = stage_cfg.get("force") or {}
    if force:
        ranges["force_n"] = [0.0, float(force.cap_n) if force.get("enabled", True) else 0.0]
    ranges["force_sign"] = [-1.0, 1.0]
    height = stage_cfg.get("height") or {}
    if height and height.get("enabled"):
        ranges["height_m"] = [float(x) for x in height.range_m]
    return {"command_ranges": ranges, "squat_posture": _squat_posture(stage_cfg),
            "upper_action_ema": float(stage_cfg.get("upper_action_ema", 1.0)),
            # the same, in the controller's generic form: a low-pass on another stage's action
            "action_ema_of": {"upper": float(stage_cfg.get("upper_action_ema", 1.0))},
            "query_of": {"upper": str(stage_cfg.get("upper_query", "joint"))}}


def _squat_posture(stage_cfg) -> dict | None:
    """The squat's posture prior of a height-commanded lower policy (``stage.height.posture``),
    as a table the controller interpolates: the legs' default pose follows h*."""
    height = stage_cfg.get("height")
    if not height or not height.enabled or not height.get("posture", False):
        return None
    from locomanip.robot.squat import LEG_JOINTS, posture_table

    drops, offsets = posture_table(tuple(float(x) for x in height.get("stance_rad", (0.0, 0.0, 0.0))))
    return {"joint_names": list(LEG_JOINTS), "nominal_m": float(height.get("nominal_m", 0.78)),
            "rate_mps": float(height.get("rate_mps", 0.0)), "drops_m": drops.tolist(), "offsets_rad": offsets.tolist(),
            "meaning": "offsets[joint] = interp(nominal_m - h*, drops_m, offsets_rad[:, joint]), 0 outside the"
                       " table's low end and its last row beyond it; add them to default_joint_pos_rad for"
                       " q_des and for joint_pos_rel of every policy (h* moved at most rate_mps in training)"}  # fmt: skip


# the joints this stage's policy drives: the 15 waist and leg joints (the frozen upper policy
# drives the arms). export writes them into the metadata (joint_names), which the controller reads
ACTION_JOINTS: tuple[str, ...] = tuple(_g1.LOWER_JOINTS)
# its place in the deployed chain: joint targets, last (the legs answer the arms' motion)
CHAIN = {"role": "joint_targets", "order": 2, "requires": []}

register("lower", sys.modules[__name__])
