"""Delta-command stage (Sec. III-D): both base policies frozen, the learner outputs a^h in R^6
(height, roll, pitch of each hand, world frame) that F adds to the baseline upper goal.

The loop, outermost first (``transforms``): the learner's a^h -> ``DeltaGoal`` (F, on the
heading-frame G^u_ref of ``mdp/delta.py``) -> ``HeadingGoalToTorso`` (the composed goal in
the torso frame) -> frozen ``stage.upper_policy`` (arms) -> frozen ``stage.lower_policy``
(waist and legs, with its own velocity command and a ``ForceCommand`` sampled as in its
training, no curriculum) -> ``G1Env``.

Where G^u_ref comes from in training: x, y and yaw from the upper stage's Alg. 1 sampler
(resampled every ``goal_period_s``), z, roll and pitch from the targets G^h (resampled every
``target_period_s``). With a^h = 0 the frozen upper policy is asked for the target height and
orientation as if the torso stood upright at its nominal pose, so a^h is exactly the
correction for the torso's real motion; a reference taken from the robot's current pose
instead would make a^h depend on where the arms happen to be.

Terminations: a fall (pelvis below 0.4 m or tilted past 60 deg) and the time-out.
"""

from __future__ import annotations

import copy
import math
import sys
from dataclasses import dataclass, field

import torch

from locomanip.config.domain import choice, num, pair
from locomanip.config.registry import register
from locomanip.config.schema import StageConfig, WorkspaceConfig
from locomanip.robot import arm_mirror
from locomanip.robot import g1 as _g1
from locomanip.stages.lower import ForceConfig, LowerRandomizationConfig, VelocityConfig


@dataclass
class DeltaTargetConfig:
    height_m: tuple[float, float] = pair((0.85, 1.0), gt=0.0)  # d*_z (Sec. IV-A)
    angle_rad: tuple[float, float] = pair((-math.pi / 2, math.pi / 2), ge=-math.pi, le=math.pi)  # roll*, pitch*
    period_s: float = num(5.0, gt=0.0)
    level_prob: float = num(0.0, ge=0.0, le=1.0)  # ours (0 = the paper): share of targets with roll* = pitch* = 0
    # ours, read only with the input delta_height_error_integral: its clip [m s] (mdp/delta.py)
    integral_clip_ms: float = num(0.1, gt=0.0)
    # ours: the integral adds only errors within +-this [m] (conditional integration; None: every
    # error). The start's 10-20 cm transient otherwise winds it to the clip in the first second
    integral_window_m: float | None = num(None, gt=0.0)


@dataclass
class Config(StageConfig):
    """``stage=delta``: the defaults here; conf/stage/delta.yaml sets what differs (its inputs and
    Table II's terms)."""

    name: str = "delta"
    action_scale: float = num(0.1, gt=0.0)  # Table I: a^h x 0.1 -> m / rad
    episode_length_s: float = num(20.0, gt=0.0)
    iterations: int = num(3000, ge=0)  # Table I
    upper_policy: str = "pretrained:upper"
    lower_policy: str = "pretrained:lower"  # the shipped walking policy
    # Ours ("" / 0 = the paper, whose delta trains on the walking policy alone): a
    # height-commanded lower policy (experiment=lower_squat) drives the legs of the first
    # round(squat_share * num_envs) envs, its h* drawn as in its own training, so the delta
    # also learns to hold the hands through the squat it runs in (scenario squat); the other
    # envs run lower_policy at the standing height. The two must share the gait clock, the
    # push/pull sign input and the arms' filter.
    squat_policy: str = ""
    squat_share: float = num(0.0, ge=0.0, le=1.0)
    # How the frozen upper policy is asked for its arms' action: "joint" (the paper: one query
    # for both arms) or "per_arm" (ours, rl/per_arm.py: each arm from a mirrored query). Alg. 1
    # trains the upper policy on mirror-image goal pairs only, so under one query a goal offset
    # on one hand moves both (docs/results.md, "The payload through the goal channel").
    upper_query: str = choice("joint", arm_mirror.QUERIES)
    goal_period_s: float = num(5.0, gt=0.0)
    target: DeltaTargetConfig = field(default_factory=DeltaTargetConfig)
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)
    velocity: VelocityConfig = field(default_factory=VelocityConfig)
    # the lower policy's force command, sampled as in its training but with f_max fixed
    # the lower policy's force command as in its training, f_max fixed at 40 N
    force: ForceConfig = field(default_factory=lambda: ForceConfig(curriculum=False, f_max_init_n=40.0))
    randomization: LowerRandomizationConfig = field(default_factory=LowerRandomizationConfig)
    min_pelvis_height_m: float = num(0.4, ge=0.0)
    max_tilt_cos: float = num(0.5, ge=-1.0, le=1.0)
    model_variant: str = choice("floating", ("floating", "cart", "cart_slide"))  # the cart scenarios (robot/cart.py)


# the input that makes DeltaTargetCommand keep the hands' height-error integral
INTEGRAL_KEY = "delta_height_error_integral"

# the query of the arms without the delta (a^h = 0, the torso-frame goal, eval's baseline): the
# paper's chain whatever the delta's stage.upper_query, so every delta meets the same baseline
BASELINE_UPPER_QUERY = "joint"

LOWER_KEYS = {"joint_pos_rel": "lower_joint_pos_rel", "joint_vel": "lower_joint_vel",
              "base_ang_vel_b": "base_ang_vel_b", "projected_gravity_b": "projected_gravity_b",
              "last_action": "lower_last_action", "velocity_command": "velocity_command",
              "force_command": "force_command", "force_sign": "force_sign",
              "gait_phase": "gait_phase", "height_command": "height_command"}  # fmt: skip
UPPER_KEYS = {"joint_pos_rel": "upper_joint_pos_rel", "joint_vel": "upper_joint_vel",
              "last_action": "upper_last_action", "hand_goal_torso": "upper_hand_goal_torso",
              "hand_pose_torso": "upper_hand_pose_torso"}  # fmt: skip


_FROZEN: dict[tuple, dict] = {}


def _load_frozen(ref: str, what: str) -> dict:
    """A frozen policy's checkpoint, read once per file version: building the stage needs its
    config (action scale, gait, height) and its weights, in ``build`` and in ``transforms``.
    Keyed by path, size and mtime, so a checkpoint rewritten on disk is read again."""
    from locomanip.rl import checkpoint as ckpt_io

    try:
        path = ckpt_io.resolve(ref)
        st = path.stat()
        key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
        if key not in _FROZEN:
            while len(_FROZEN) >= 4:  # a few file versions: the current lower and upper pair
                _FROZEN.pop(next(iter(_FROZEN)))
            _FROZEN[key] = ckpt_io.load(ref)
        return _FROZEN[key]
    except ckpt_io.CheckpointError as e:
        raise ckpt_io.CheckpointError(f"stage.{what}={ref!r}: {e}") from None


def _trained_stage(ref: str, what: str):
    """The stage config a frozen policy was trained with."""
    from omegaconf import OmegaConf

    return OmegaConf.create(_load_frozen(ref, what)["config_yaml"]).stage


def _trained_action_scale(ref: str, what: str) -> float:
    return float(_trained_stage(ref, what).action_scale)


def build(cfg: Config):
    from locomanip.managers import (
        CommandManager,
        EventManager,
        ManagerTask,
        ObservationManager,
        TerminationManager,
    )
    from locomanip.mdp import delta as D
    from locomanip.mdp import events as ev
    from locomanip.mdp.commands import HandGoalCommand, VelocityCommand
    from locomanip.mdp.observations import OBSERVATIONS as O
    from locomanip.mdp.terminations import fell
    from locomanip.robot import g1
    from locomanip.stages.common import reward_manager

    lo, up = {"first": 0, "count": 15}, {"first": 15, "count": 14}
    observations = ObservationManager({
        # the delta policy's s_t: all 29 joints, IMU, a_{t-1} of the whole robot
        "joint_pos_rel": (O["joint_pos_rel"], {}), "joint_vel": (O["joint_vel"], {}),
        "base_ang_vel_b": (O["base_ang_vel_b"], {}), "projected_gravity_b": (O["projected_gravity_b"], {}),
        "last_action": (O["last_action"], {}),
        "delta_last_action": (D.delta_last_action, {}), "delta_target": (D.delta_target, {}),
        "delta_height_error": (D.delta_height_error, {}),  # ours (experiment=delta)
        "delta_height_error_integral": (D.delta_height_error_integral, {}),  # ours (opt-in)
        # privileged (critic): root velocity and the hands' world poses (Table I)
        "base_lin_vel_b": (O["base_lin_vel_b"], {}), "hand_pose_w": (D.hand_pose_w, {}),
        # G^u_ref for DeltaGoal
        "hand_goal_ref_w": (D.hand_goal_ref_heading, {}),
        # the frozen policies' own inputs
        "lower_joint_pos_rel": (O["joint_pos_rel"], lo), "lower_joint_vel": (O["joint_vel"], lo),
        "lower_last_action": (O["last_action"], lo), "velocity_command": (O["velocity_command"], {}),
        "upper_joint_pos_rel": (O["joint_pos_rel"], up), "upper_joint_vel": (O["joint_vel"], up),
        "upper_last_action": (O["last_action"], up),
        # read only by an upper policy trained with it (stage.policy_obs with hand_pose_torso)
        "upper_hand_pose_torso": (O["hand_pose_torso"], {}),
    })  # fmt: skip
    r = cfg.randomization
    events = {"feet": ev.FeetContactTracker()}
    if r.enabled:  # Table III's delta column: every term
        events.update(ev.start_only(r, ev.with_action_delay(r, {
            "model": ev.ModelRandomization(r), "torso_mass": ev.BodyMassOffset(g1.TORSO_BODY, r.torso_mass_offset_kg),
            "hand_pushes": ev.HandPushEvent(r), "initial_joints": ev.InitialJointScale(r.joint_pos_scale),
            "root_velocity": ev.RootVelocityReset(r.root_velocity),
            "push": ev.PushRobot(r.push_interval_s, r.push_velocity),
        })))  # fmt: skip
    v, t = cfg.velocity, cfg.target
    commands = {
        "velocity": VelocityCommand(tuple(v.lin_vel_x), tuple(v.ang_vel_z), v.period_s, v.rest_prob),
        "hand_goal": HandGoalCommand(cfg.workspace, cfg.goal_period_s),
        "delta": D.DeltaTargetCommand(t.height_m, t.angle_rad, t.period_s, t.level_prob, t.integral_clip_ms,
                                      integrate=INTEGRAL_KEY in (*cfg.policy_obs, *cfg.critic_obs),
                                      integral_window_m=t.integral_window_m),
    }
    # the frozen lower policy's own extensions (gait clock, height command), as it was trained
    from locomanip.rl import checkpoint as ckpt_io

    lower_ref, upper_ref = ckpt_io.frozen_ref(cfg, "lower_policy"), ckpt_io.frozen_ref(cfg, "upper_policy")
    lower_stage = _trained_stage(lower_ref, "lower_policy")
    gait, height = lower_stage.get("gait"), lower_stage.get("height")
    share = 1.0
    squat = squat_lower(cfg)
    if squat is not None:  # the squat policy's h*, on its share of the envs
        height, share = _trained_stage(squat, "squat_policy").height, float(cfg.squat_share)
    if gait is not None and gait.enabled:
        events["gait"] = ev.GaitClock(gait.period_s, gait.offset, gait.stance)
        observations.terms["gait_phase"] = (O["gait_phase"], {})
    if height is not None and height.enabled:
        from locomanip.mdp.commands import HeightCommand

        commands["height"] = HeightCommand.from_config(height, active_share=share)
        observations.terms["height_command"] = (O["height_command"], {})
    # the frozen policies' own action scales, as they were trained
    scale = [_trained_action_scale(lower_ref, "lower_policy")] * 15 + \
        [_trained_action_scale(upper_ref, "upper_policy")] * 14
    return ManagerTask(
        name="delta", variant=cfg.model_variant, action_joints=g1.JOINT_NAMES, action_scale=scale,
        episode_length_s=cfg.episode_length_s, observations=observations, rewards=reward_manager(cfg.rewards),
        terminations=TerminationManager({"fell": (fell, {"min_pelvis_height_m": cfg.min_pelvis_height_m,
                                                         "max_tilt_cos": cfg.max_tilt_cos})}),
        events=EventManager(events), commands=CommandManager(commands),
        wrench_bodies=(g1.TORSO_BODY,) if cfg.force.enabled else (),
    )  # fmt: skip


def squat_lower(stage_cfg) -> str | None:
    """The pinned reference of ``stage.squat_policy`` when ``squat_share`` > 0, checked against
    ``lower_policy`` (None: every env runs lower_policy). One-line errors name the key."""
    from locomanip.rl import checkpoint as ckpt_io

    share, ref = float(ckpt_io._field(stage_cfg, "squat_share") or 0.0), ckpt_io._field(stage_cfg, "squat_policy") or ""
    if share <= 0.0:
        return None
    if not ref:
        raise ValueError(f"stage.squat_share={share}: needs stage.squat_policy, a lower policy trained with "
                         "the height command (e.g. pretrained:lower_squat)")  # fmt: skip
    squat_ref, lower_ref = ckpt_io.frozen_ref(stage_cfg, "squat_policy"), ckpt_io.frozen_ref(stage_cfg, "lower_policy")
    sq, lo = _trained_stage(squat_ref, "squat_policy"), _trained_stage(lower_ref, "lower_policy")
    if sq.get("height") is None or not sq.height.enabled:
        raise ValueError(f"stage.squat_policy={ref!r} was trained without the height command (stage.height); "
                         "allowed: a lower policy of experiment=lower_squat, or stage.squat_share=0")  # fmt: skip
    same = {"gait": (sq.get("gait"), lo.get("gait")),
            "force.sign_obs": ((sq.get("force") or {}).get("sign_obs", "always"),
                               (lo.get("force") or {}).get("sign_obs", "always")),
            "upper_action_ema": (sq.get("upper_action_ema", 1.0), lo.get("upper_action_ema", 1.0))}  # fmt: skip
    for k, (a, b) in same.items():
        if a != b:
            raise ValueError(f"stage.squat_policy={ref!r}: its stage.{k}={a} differs from stage.lower_policy's {b}; "
                             "the two run in one env and must agree (stage.squat_share=0 trains over lower_policy "
                             "alone)")  # fmt: skip
    return squat_ref


def with_history_keys(keys: dict, obs_keys) -> dict:
    """``keys`` (a frozen policy's names -> the env's) with an entry for each of its history
    inputs whose base it maps: ``joint_vel_history`` -> ``keys["joint_vel"] + "_history"``, the
    key ``lower_history`` writes."""
    from locomanip.transforms.history import HISTORY_SUFFIX, history_base

    out = dict(keys)
    for k in obs_keys:
        b = history_base(k)
        if b is not None and b in keys:
            out[k] = keys[b] + HISTORY_SUFFIX
    return out


def lower_history(refs: dict[str, str]):
    """The ``ObservationHistory`` the frozen leg policies (``{"lower_policy": ref, ...}``) read,
    over the delta env's keys (``LOWER_KEYS``), or None when none reads a history. The policies
    run in one env, so their histories must span the same steps."""
    from locomanip.transforms.history import history_keys, history_transform

    keys, frames = [], {}
    for what, ref in refs.items():
        st = _trained_stage(ref, what)
        hist = history_keys(st.policy_obs)
        if hist:
            keys += hist
            frames[what] = int(st.get("obs_history_frames", 0))
    if len(set(frames.values())) > 1:
        raise ValueError(f"the frozen leg policies' histories span different steps ({frames}, "
                         "stage.obs_history_frames); they run in one env and must agree")  # fmt: skip
    return history_transform(next(iter(frames.values())), keys, LOWER_KEYS) if frames else None


def _frozen(ref: str, keys: dict, spec, action_ids: list[int], what: str, ema: float = 1.0, query: str = "joint"):
    """A frozen policy from ``ref`` reading ``keys`` (its names -> the env's) out of ``spec``;
    ``ema`` < 1 low-passes its action against ``keys["last_action"]`` (``FrozenPolicyAction``);
    ``query="per_arm"`` asks an upper policy once per arm (``PerArmQuery``)."""
    from locomanip.rl.policy import check_obs_dims, load_actor
    from locomanip.transforms import FrozenPolicyAction

    ckpt = _load_frozen(ref, what)
    actor = load_actor(ckpt)
    keys = with_history_keys(keys, actor.obs_keys)
    unknown = [k for k in actor.obs_keys if k not in keys]
    if unknown:
        raise ValueError(f"stage.{what}={ref!r} reads {unknown}; the delta stage provides {sorted(keys)}")
    check_obs_dims(actor, spec, keys)
    from locomanip.rl.per_arm import query_wrapper

    wrapper = query_wrapper(query, actor, ckpt)
    return ckpt, FrozenPolicyAction(actor.net, [keys[k] for k in actor.obs_keys], action_ids, ema=ema,
                                    prev_key=keys["last_action"] if ema < 1.0 else None, query=wrapper)  # fmt: skip


def transforms(cfg, base_env) -> list:
    """Innermost first: force command, frozen lower (joints 0..14), frozen upper (the
    remaining 14), the goal in the torso frame, F."""
    from torchrl.data import Unbounded

    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.stages.lower import force_command
    from locomanip.transforms import DeltaGoal, HeadingGoalToTorso

    st = cfg.stage
    lower_ref, upper_ref = ckpt_io.frozen_ref(st, "lower_policy"), ckpt_io.frozen_ref(st, "upper_policy")
    # the push/pull sign input reads as it did while the frozen lower policy learned: a policy
    # trained with sign_obs=with_force walks off when it reads s = +1 at f* = 0 (lower stage's
    # "push/pull sign input" section of docs/results.md); stage.force.sign_obs is not used here
    lower_force = _trained_stage(lower_ref, "lower_policy").get("force") or {}
    sign_obs = str(lower_force.get("sign_obs", "always"))
    out = [force_command(cfg, base_env, sign_obs=sign_obs)] if st.force.enabled else []
    squat_ref = squat_lower(st)
    legs = {"lower_policy": lower_ref} | ({"squat_policy": squat_ref} if squat_ref is not None else {})
    history = lower_history(legs)
    if history is not None:  # the legs' inputs over the steps before (transforms/history.py)
        out.append(history)
    spec = base_env.observation_spec.clone()
    for t in out:  # the force command's observations, as the frozen lower policy sees them
        spec = t.transform_observation_spec(spec)
    _, lower_t = _frozen(lower_ref, LOWER_KEYS, spec, list(range(15)), "lower_policy")
    if squat_ref is not None:  # the first envs' legs under the squat policy
        from locomanip.transforms import FrozenPolicySplit

        _, squat_t = _frozen(squat_ref, LOWER_KEYS, spec, list(range(15)), "squat_policy")
        # the envs whose h* is drawn (HeightCommand's own split, so the two cannot disagree)
        squatting = int((~base_env.task.command("height").standing).sum())
        lower_t = FrozenPolicySplit(lower_t, squat_t, squatting)
    # the upper policy reads its goal after HeadingGoalToTorso: check it as the env's goal
    up_spec = spec.clone()
    upper_ckpt = _load_frozen(upper_ref, "upper_policy")
    from locomanip.mdp.observations import ORIENTATION_ENCODINGS
    from locomanip.rl.policy import orientation_encoding

    encoding = orientation_encoding(upper_ckpt)

    up_spec["upper_hand_goal_torso"] = Unbounded(shape=(*spec.shape, 6 + 2 * ORIENTATION_ENCODINGS[encoding]))
    # the arms move as they did while the frozen lower policy learned: with its stage's
    # upper_action_ema filter (1, none, for the paper's recipe)
    ema = float(_trained_stage(lower_ref, "lower_policy").get("upper_action_ema", 1.0))
    _, upper_t = _frozen(upper_ref, UPPER_KEYS, up_spec, list(range(14)), "upper_policy", ema=ema,
                         query=st.upper_query)
    command = base_env.task.command("delta")
    out += [lower_t, upper_t, HeadingGoalToTorso(base_env, encoding=encoding),
            DeltaGoal(ref_key="hand_goal_ref_w", goal_key="hand_goal_w", scale=st.action_scale,
                      on_delta=command.record)]  # fmt: skip
    return out


# --- evaluation ------------------------------------------------------------------------------


@torch.no_grad()
def evaluate(cfg, ckpt: dict, run_dir, factory) -> dict:
    """``python -m locomanip.eval stage=delta``: ``eval.episodes_per_cell`` episodes of
    ``eval.episode_s`` on the nominal model for each v*_x in {0, 0.5} m/s (w*_z 0, f* 0),
    targets d*_z 0.9 m and roll* = pitch* = 0, with the trained delta policy and with a^h = 0
    (the baseline). Reports the mean |d*_z - d_z| and orientation error after a 2 s transient,
    and falls."""
    from locomanip.rl.policy import load_actor
    from locomanip.robot import g1
    from locomanip.transforms import POLICY_OBS_KEY

    ev = cfg.eval
    step_dt = cfg.env.decimation * g1.PHYSICS_DT_S
    steps = max(1, round(ev.episode_s / step_dt))
    transient = round(2.0 / step_dt)
    vxs = (0.0, 0.5)
    per = ev.episodes_per_cell
    cfg = copy.deepcopy(cfg)
    cfg.env.num_envs = len(vxs) * per
    cfg.env.nan_actions = "reset"
    cfg.stage.randomization.enabled = ev.randomization
    cfg.stage.randomization.hand_load_prob = 0.0  # the training's extensions off: the walking
    cfg.stage.squat_share = 0.0  # policy and the hands' targets alone are measured
    cfg.stage.episode_length_s = (steps + 1) * step_dt
    actor = load_actor(ckpt)
    vx = torch.tensor(vxs).repeat_interleave(per)
    out = {}
    delta_query = cfg.stage.upper_query
    for mode in ("with_delta", "without_delta"):
        # the baseline is the paper's chain, as in the scenarios (scenarios/training.py: run)
        cfg.stage.upper_query = delta_query if mode == "with_delta" else BASELINE_UPPER_QUERY
        env = factory.make_training_env(cfg, seed=ev.seed)
        base = env.base_env
        base.task.command("velocity").fixed = (vx, torch.zeros_like(vx))
        base.task.command("delta").fixed = (0.9, 0.0, 0.0)
        from locomanip.transforms.force_command import find_force_command

        fc = find_force_command(env)
        if fc is not None:
            fc.pin(0.0, 1.0)
        from locomanip.mdp.delta import hand_world_errors

        td = env.reset()
        h_sum, a_sum, n = torch.zeros(cfg.env.num_envs), torch.zeros(cfg.env.num_envs), torch.zeros(cfg.env.num_envs)
        fell = torch.zeros(cfg.env.num_envs, dtype=torch.bool)
        for k in range(steps):
            a = actor.net(td[POLICY_OBS_KEY])[0]
            td["action"] = a if mode == "with_delta" else torch.zeros_like(a)
            td = env.step(td)["next"]
            fell |= td["terminated"].reshape(-1)
            if k >= transient:
                h, ang = hand_world_errors(base)
                live = (~fell).float()
                h_sum += h * live
                a_sum += ang * live
                n += live
        env.close()
        seen = n > 0  # episodes with steps after the transient (NaN if none: nothing measured)
        out[mode] = {"hand_height_error_m": float((h_sum[seen] / n[seen]).mean()) if seen.any() else float("nan"),
                     "hand_orientation_error_rad": float((a_sum[seen] / n[seen]).mean()) if seen.any() else float("nan"),
                     "fall_rate": float(fell.float().mean())}  # fmt: skip
    out.update({"episodes_per_cell": per, "episode_s": ev.episode_s, "trained_env_steps": ckpt["env_steps"]})
    return out


def summary(r: dict) -> str:
    w, b = r["with_delta"], r["without_delta"]
    return (f"hand height error {w['hand_height_error_m']:.3f} m (without delta {b['hand_height_error_m']:.3f}), "
            f"orientation {w['hand_orientation_error_rad']:.3f} rad ({b['hand_orientation_error_rad']:.3f}), "
            f"falls {w['fall_rate']:.1%} ({b['fall_rate']:.1%})")  # fmt: skip


# --- export ----------------------------------------------------------------------------------
def export_metadata(stage_cfg) -> dict:
    """The delta policy's own entries in the export metadata (``locomanip.export``): the range
    of its world-frame hand targets G^h (the controller clamps a user's into it), what its
    action means, and the gait clock it reads, which is its frozen lower policy's."""
    from locomanip.rl import checkpoint as ckpt_io

    t = stage_cfg.target
    h, a = [float(x) for x in t.height_m], [float(x) for x in t.angle_rad]
    out = {"command_ranges": {"hand_target_w": [h, a, a]},
           # the clip of the delta_height_error_integral input (the controller keeps the integral)
           "height_error_integral_clip_ms": float(t.get("integral_clip_ms", 0.1)),
           "height_error_integral_window_m": None if t.get("integral_window_m") is None else float(t.integral_window_m),
           "action_meaning": "per hand (height m, roll rad, pitch rad) offsets of the world-frame goal, left then right;"
                             " G^u = F(G^u_ref, action_scale * action)",
           # how its stage asked the frozen upper policy (the controller asks it the same way)
           "query_of": {"upper": str(stage_cfg.get("upper_query", "joint"))}}  # fmt: skip
    if stage_cfg.get("lower_policy"):
        lower = _trained_stage(ckpt_io.frozen_ref(stage_cfg, "lower_policy"), "lower_policy")
        gait = lower.get("gait")
        out["gait_period_s"] = float(gait.period_s) if gait and gait.enabled else None
    return out


# the joints this stage's policy drives: none, its action is a^h (metres and radians once
# scaled); these are the 29 it observes. export writes them into the metadata (joint_names),
# which the controller reads
ACTION_JOINTS: tuple[str, ...] = tuple(_g1.JOINT_NAMES)
# its place in the deployed chain: first; its action offsets the hand goals of the policies that
# read them, and it was trained over both frozen policies, so it runs only with them
CHAIN = {"role": "hand_goals", "order": 0, "requires": ["upper", "lower"]}

register("delta", sys.modules[__name__])
