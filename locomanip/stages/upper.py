"""Upper-body stage (Sec. III-B): torso fixed, the policy drives the 14 arm joints to hand
goals sampled by forward kinematics (Alg. 1), rewarded by the heuristic joint-space +
task-space reward whose (alpha_pose, sigma) advance on reward plateaus.

Episode: ``episode_length_s`` (10 s) with a new goal every ``goal_period_s`` (5 s); no
termination (the torso is fixed, nothing can fall), so every episode ends in a time-out.
"""

from __future__ import annotations

import copy
import sys
from dataclasses import dataclass, field

import numpy as np
import torch
from tensordict import TensorDict

from locomanip.config.domain import choice, num, pair
from locomanip.config.registry import register
from locomanip.config.schema import (
    RandomizationConfig,
    StageConfig,
    UpperCurriculumConfig,
    WorkspaceConfig,
)
from locomanip.robot import g1 as _g1


@dataclass
class Config(StageConfig):
    """``stage=upper``: the defaults here; conf/stage/upper.yaml sets what differs (its inputs,
    terms and schedule)."""

    name: str = "upper"
    action_scale: float = num(0.5, gt=0.0)  # Table I
    episode_length_s: float = num(10.0, gt=0.0)
    goal_period_s: float = num(5.0, gt=0.0)  # a new goal every goal_period_s: twice per episode
    # ours ([0, 0] = the paper: each new goal is a jump): a new goal within an episode moves
    # there over U(goal_move_s) seconds (HandGoalCommand), for tracing paths (experiment=upper_precise)
    goal_move_s: list[float] = pair([0.0, 0.0], ge=0.0)
    orientation_encoding: str = choice("rot6d", ("rot6d", "euler"))  # rot6d: continuous for the network; euler: the paper's
    curriculum: UpperCurriculumConfig = field(default_factory=UpperCurriculumConfig)
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)


UpperStageConfig = Config  # the name other modules import

OBSERVATION_TERMS = ("joint_pos_rel", "joint_vel", "last_action", "hand_goal_torso",
                     "goal_joint_error", "hand_pose_error", "hand_pose_torso")  # fmt: skip
ENCODED = ("hand_goal_torso", "hand_pose_torso")  # take stage.orientation_encoding


def build(cfg: Config):
    from locomanip.managers import (
        CommandManager,
        CurriculumManager,
        EventManager,
        ManagerTask,
        ObservationManager,
    )
    from locomanip.mdp.commands import HandGoalCommand
    from locomanip.mdp.curricula import PhaseCurriculum, RewardWeightRamp
    from locomanip.mdp.events import randomization_events
    from locomanip.mdp.observations import OBSERVATIONS, ORIENTATION_ENCODINGS
    from locomanip.robot import g1
    from locomanip.stages.common import reward_manager

    if cfg.orientation_encoding not in ORIENTATION_ENCODINGS:
        raise ValueError(
            f"stage.orientation_encoding={cfg.orientation_encoding!r}; allowed: {sorted(ORIENTATION_ENCODINGS)}"
        )
    enc = {"encoding": cfg.orientation_encoding}
    observations = ObservationManager(
        {k: (OBSERVATIONS[k], enc if k in ENCODED else {}) for k in OBSERVATION_TERMS}
    )
    curricula = {}
    if cfg.curriculum.phase.enabled:
        curricula["phase"] = PhaseCurriculum(cfg.curriculum.phase)
    for name in ("action_rate", "joint_vel"):
        ramp = getattr(cfg.curriculum, name)
        if ramp.enabled:
            curricula[name] = RewardWeightRamp(ramp)
    return ManagerTask(
        name="upper", variant="fixed_torso", action_joints=g1.UPPER_JOINTS, action_scale=cfg.action_scale,
        episode_length_s=cfg.episode_length_s, observations=observations,
        rewards=reward_manager(cfg.rewards),
        events=EventManager(randomization_events(cfg.randomization)),
        commands=CommandManager({"hand_goal": HandGoalCommand(cfg.workspace, cfg.goal_period_s, tuple(cfg.goal_move_s))}),
        curricula=CurriculumManager(curricula),
    )  # fmt: skip


# --- configs and states written before the term managers (checkpoint format 1) --------------
def upgrade_config(stage: dict) -> dict:
    """Map a pre-manager upper-stage config (``schedule``, ``plateau_*``, ``collision_weight``,
    ramps at the top level) onto ``rewards`` / ``curriculum``; a current one is returned as is."""
    if "rewards" in stage and "curriculum" in stage:
        return stage
    stage = dict(stage)
    ramps = {k: dict(stage.pop(k)) for k in ("action_rate", "joint_vel") if k in stage}
    stage["rewards"] = {
        "heuristic_joint": {"weight": 1.0, "params": {"sigma": 2.0}},
        "heuristic_pose": {"weight": 0.0, "params": {}},
        "collision": {"weight": stage.pop("collision_weight", -1.0), "params": {"threshold_n": 1.0}},
        **{k: {"weight": r.get("start", -1e-4), "params": {}} for k, r in ramps.items()},
    }
    stage["curriculum"] = {
        "phase": {"enabled": True, "schedule": stage.pop("schedule"),
                  "window": stage.pop("plateau_window", 100), "threshold": stage.pop("plateau_threshold", 1.5)},
        **{k: {"enabled": True, "term": k, "end": r["end"], "iterations": r.get("iterations", 3000),
               "mode": r.get("mode", "linear")} for k, r in ramps.items()},
    }  # fmt: skip
    return stage


def upgrade_state(state: dict) -> dict:
    """Map a pre-manager ``UpperTask`` state onto the managers' layout (resume of a run that
    was started before the refactor)."""
    if "commands" in state:
        return state
    phase = state.get("episode_phase", state.get("episode_stage"))
    out = {
        "commands": {"hand_goal": {"joint_pos": state["goal_joint_pos"], "pos": state["goal_pos"],
                                   "quat": state["goal_quat"], "timer_s": state["goal_timer_s"], "err": state["err"]}},
        "curricula": {"phase": {"schedule": state["schedule"], "episode_phase": phase}},
        "rewards": dict(state["weights"]),
        "events": {},
    }  # fmt: skip
    if state.get("pushes") is not None:
        nxt, left, force = state["pushes"]
        out["events"]["hand_pushes"] = {"next_push_s": nxt, "push_left_s": left, "force": force}
    return out


# --- evaluation ------------------------------------------------------------------------------


def _eval_env(cfg, factory):
    """The eval env (one pinned held-out goal per env) and its step counts; ``factory``
    (``locomanip.factory``) builds it."""
    from locomanip.robot import g1

    ev = cfg.eval
    cfg = copy.deepcopy(cfg)
    cfg.env.num_envs = ev.num_goals
    cfg.env.nan_actions = "reset"
    cfg.stage.randomization.enabled = ev.randomization
    cfg.stage.workspace.collision_free = True  # the held-out set is collision-free for every run
    cfg.stage.workspace.mirror = True  # and Alg. 1's mirrored pairs, whatever the run trained on
    step_dt = cfg.env.decimation * g1.PHYSICS_DT_S
    settle_steps, measure_steps = round(ev.settle_s / step_dt), max(1, round(ev.measure_s / step_dt))
    cfg.stage.episode_length_s = (settle_steps + measure_steps + 1) * step_dt  # no time-out inside
    cfg.stage.goal_period_s = cfg.stage.episode_length_s * 10  # goals are pinned anyway
    env = factory.make_env_from_config(cfg, seed=ev.seed)
    command = env.task.command("hand_goal")
    goals = command.sampler.sample(ev.num_goals, torch.Generator().manual_seed(ev.seed))
    command.set_fixed_goals(goals)
    return cfg, env, goals, settle_steps, measure_steps, step_dt


@torch.no_grad()
def oracle(cfg, factory) -> dict:
    """The floor of the task on the same goals: the PD targets set straight to the goal's own
    joints q* (no policy, no randomisation unless eval.randomization), measured exactly as a
    policy is. What is left is the PD law's steady-state error under gravity."""
    cfg, env, goals, settle_steps, measure_steps, _ = _eval_env(cfg, factory)
    env.reset()
    default = torch.as_tensor(env.info.default_joint_pos, dtype=torch.float32)
    action = (goals.joint_pos - default) / env.action_scale
    td = TensorDict({"action": action}, batch_size=[env.num_envs])
    pos_sum, ori_sum = torch.zeros(goals.joint_pos.shape[0], 2), torch.zeros(goals.joint_pos.shape[0], 2)
    for step in range(settle_steps + measure_steps):
        env.step(td)
        if step >= settle_steps:
            pos_err, ori_err = env.task.command("hand_goal").tracking_errors()
            pos_sum += pos_err
            ori_sum += ori_err
    env.close()
    return {"oracle_position_error_m": float((pos_sum / measure_steps).mean()),
            "oracle_orientation_error_rad": float((ori_sum / measure_steps).mean())}  # fmt: skip


@torch.no_grad()
def evaluate(cfg, ckpt: dict, run_dir, factory) -> dict:
    """``python -m locomanip.eval stage=upper``: errors on the fixed held-out goal set
    (``eval.num_goals`` Alg. 1 goals with the fixed seed ``eval.seed``, collision-free, one per
    env, nominal model unless ``eval.randomization``). Each arm starts at the default pose;
    after ``eval.settle_s`` the errors are averaged over ``eval.measure_s``, then over goals and
    hands; ``oracle_*`` is the floor on the same goals."""
    from locomanip.log.rerun_log import RerunTrace
    from locomanip.log.robot3d import log_run, record_env
    from locomanip.rl.policy import check_obs_dims, load_actor
    from locomanip.rl.ppo import concat_obs

    ev = cfg.eval
    cfg, env, goals, settle_steps, measure_steps, step_dt = _eval_env(cfg, factory)
    actor = load_actor(ckpt)
    check_obs_dims(actor, env.observation_spec)
    policy, keys = actor.net, actor.obs_keys
    td = env.reset()
    trace = RerunTrace(run_dir / "eval.rrd", recording=f"eval-{cfg.stage.name}")
    frames: dict = {"t": []}
    pos_sum, ori_sum = torch.zeros(ev.num_goals, 2), torch.zeros(ev.num_goals, 2)
    # smoothness while holding the goals: the held-out errors do not see chatter, and a
    # chattering upper policy shakes the floating robot of the later stages
    rate_sum, rate_n, speed_sum, prev = 0.0, 0, 0.0, None
    for step in range(settle_steps + measure_steps):
        loc, _ = policy(concat_obs(td, keys))
        td["action"] = loc
        td = env.step(td)["next"]
        a = loc.clamp(-cfg.env.action_clip, cfg.env.action_clip)  # what the env applied
        if step >= settle_steps:
            pos_err, ori_err = env.task.command("hand_goal").tracking_errors()
            pos_sum += pos_err
            ori_sum += ori_err
            if prev is not None:
                rate_sum, rate_n = rate_sum + float((a - prev).abs().mean()), rate_n + 1
            speed_sum += float(env.state.joint_vel.abs().mean())
        prev = a
        scalars, points = env.task.trace(0)
        trace.log(step, step * step_dt, scalars, points)
        if step % 2 == 0:  # the robot in 3D (env 0), its goals as frames
            frames["t"].append(step * step_dt)
            goal = env.task.command("hand_goal")
            record_env(frames, env, (goal.pos[0], goal.quat[0]))
    pos, ori = pos_sum / measure_steps, ori_sum / measure_steps  # [goals, hand]
    floor = oracle(cfg, factory)
    reached = env.state.hand_pos_torso()
    trace.log(settle_steps + measure_steps, (settle_steps + measure_steps) * step_dt, {},
              {"all_goals/goal_torso": goals.pos_torso.reshape(-1, 3).numpy(),
               "all_goals/reached_torso": reached.reshape(-1, 3).numpy()})  # fmt: skip
    log_run(trace, env.task.variant, {k: np.asarray(v) for k, v in frames.items()}, stride=1)
    trace.close()
    return {
        "position_error_m": float(pos.mean()),
        "orientation_error_rad": float(ori.mean()),
        "left": {"position_error_m": float(pos[:, 0].mean()), "orientation_error_rad": float(ori[:, 0].mean())},
        "right": {"position_error_m": float(pos[:, 1].mean()), "orientation_error_rad": float(ori[:, 1].mean())},
        "position_error_m_median": float(pos.median()),
        # mean over joints, goals and the measuring window (after settle_s)
        "action_rate_per_step": rate_sum / max(1, rate_n),
        "arm_joint_speed_radps": speed_sum / measure_steps,
        "orientation_error_rad_median": float(ori.median()),
        "num_goals": ev.num_goals,
        "goal_seed": ev.seed,
        "settle_s": ev.settle_s,
        "measure_s": ev.measure_s,
        "randomization": ev.randomization,
        "sim_unstable": env.counters["sim_unstable"],
        **floor,
    }



def summary(r: dict) -> str:
    """The line ``python -m locomanip.eval stage=upper`` prints above ``run dir:``."""
    return (
        f"position error {r['position_error_m']:.4f} m  orientation error {r['orientation_error_rad']:.4f} rad  "
        f"|a_t - a_t-1| {r.get('action_rate_per_step', float('nan')):.3f}  "
        f"({r['num_goals']} goals; oracle floor {r['oracle_position_error_m']:.4f} m / "
        f"{r['oracle_orientation_error_rad']:.4f} rad; {r['trained_env_steps']:,} env steps, phase {r['schedule_phase']})"
    )


# the joints this stage's policy drives: the 14 arm joints. export writes them into the
# metadata (joint_names), which the controller reads
ACTION_JOINTS: tuple[str, ...] = tuple(_g1.UPPER_JOINTS)
# its place in the deployed chain (export writes it; deploy/controller.py reads only that):
# joint targets, after the goal policies and before the legs
CHAIN = {"role": "joint_targets", "order": 1, "requires": []}

register("upper", sys.modules[__name__])
