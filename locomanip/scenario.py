"""Whole-body scenarios of the paper (Sec. IV-C), on the nominal model.

    python -m locomanip.scenario walk    delta=<ref> [duration_s=20] [out=<dir>]
    python -m locomanip.scenario payload delta=<ref> [mass_kg=4] [duration_s=12]
    python -m locomanip.scenario letters [lower=pretrained:lower] [upper=pretrained:upper_precise] [orientation=forward|reset] [query=per_arm|joint]
    python -m locomanip.scenario cart_push delta=<ref> [lower=<ref>] [duration_s=20]   (and cart_pull)
    python -m locomanip.scenario squat   [delta=pretrained:delta] [lower=<ref>] [duration_s=10]   (lower: the delta's own if it has h*, else pretrained:lower_squat)

``walk`` and ``payload`` run the delta stage's loop (frozen ``pretrained:upper`` and the lower
policy the delta checkpoint was trained with) twice: with the delta policy and with a^h = 0.
``walk`` and ``squat`` add a third arm, ``torso_frame_goal``: a^h = 0 with the upper policy's
goal held in the torso frame, the paper's baseline without the delta-command policy (our F
already moves the goal with the torso's measured pose, so a^h = 0 is a stronger baseline).
``walk`` holds G^u_ref's x, y and yaw at the hands' default-pose values, as ``deploy sim2sim``
does (Alg. 1's resampling every 5 s moves the hands' mean height, which the spread would count).
``letters`` runs the lower stage's loop (the upper policy on the robot standing under the lower
policy at a zero command, no delta) with the hands' goals tracing two letters (default a "T" left and a "J" right; ``shapes=[L,U]``,
any polyline of ``conf/letters.yaml`` or ``letters_file=``),
the palms pointing forward (``orientation``), each arm driven by a per-arm mirrored query of the
upper policy (``query=per_arm``, ``locomanip/rl/per_arm.py``; ``joint`` is the plain query).
Each writes ``scenario.json`` ({"scenario", "with_delta", "without_delta", ...}), a Rerun trace
and a PNG into its run folder; the last line is ``run dir: <path>``.

Measurement rules: the start transient (``TRANSIENT_S``, the robot settling from its reset
pose, as the paper excludes its "initial sharp drop") is left out; an oscillation amplitude is
half the 5-95 % spread of the mean of both hands' world height (robust to single spikes).
``cart_push`` / ``cart_pull``: the ``cart`` model variant (``robot/cart.py`` states the cart's
mass, bar, rolling resistance and the weld grip), commands from the paper's control-signal
figure (``_cart_commands``), the force on the robot from the cart through its hands (no torso
wrench). ``squat``: the hands hold 0.9 m while the pelvis command h* (the lower stage's squat
extension with its posture prior, ``experiment=lower_squat_posture``; the paper's G^l has no
height) lowers by 10 cm, G^u_ref's x, y and yaw held as in ``walk``; ``lower=``
runs the delta on such a lower policy in place of the one it was trained with (the cart
scenarios take it too: a lower policy trained against a cart-like load, ``experiment=lower_cart_ft``).
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from locomanip import measures
from locomanip.config.domain import choice, num
from locomanip.log.run_dir import output_dir

TRANSIENT_S = 2.0
SCENARIOS = ("walk", "payload", "letters", "cart_push", "cart_pull", "squat")
NOT_BUILT: dict[str, str] = {}
SQUAT_FROM_M, SQUAT_BY_M, SQUAT_AT_S, SQUAT_OVER_S = 0.78, 0.10, 4.0, 2.0
SQUAT_LOWER = "pretrained:lower_squat"  # the squat's default lower policy (experiment=lower_squat_posture)
HAND_HEIGHT_M = 0.9  # the hands' world-frame target in walk, payload and squat (zero roll, pitch)
# walk and squat also run the paper's baseline: a^h = 0 with the goal held in the torso frame
MODES = (("with_delta", True), ("without_delta", False), ("torso_frame_goal", False))


amplitude = measures.amplitude  # half the 5-95 % spread, defined in locomanip/measures.py


def _env(stage_ref: str, overrides: list[str], seed: int = 0):
    """The training env of ``stage_ref``'s stage (its saved config), 1 env: the nominal model
    for seed 0; a seed > 0 draws the stage's Table III (initial joints, friction, masses, the
    base's pushes) from that seed, without the hand pushes (the scenarios measure the hands)."""
    from locomanip.config import compose, to_typed
    from locomanip.envs import make_training_env
    from locomanip.eval import config_from_checkpoint
    from locomanip.rl import checkpoint as ckpt_io

    ckpt = ckpt_io.load(stage_ref)
    cfg = config_from_checkpoint(ckpt, to_typed(compose([f"stage={ckpt['stage']}", *overrides])))
    cfg.env.num_envs = 1
    cfg.env.nan_actions = "reset"
    cfg.stage.randomization.enabled = seed > 0
    if seed > 0:
        cfg.stage.randomization.hand_force_n = (0.0, 0.0)
    for k in ("upper_ramp_iterations", "disturbance_ramp_iterations"):
        if hasattr(cfg.stage, k):
            setattr(cfg.stage, k, 0)
    return cfg, ckpt, make_training_env


class _DeltaEpisode:
    """One env of the delta stage's loop on the nominal model (``_env``), its trained delta
    policy, and its force command; ``act`` runs one policy step (a^h = 0 without the delta)."""

    def __init__(self, delta_ref: str, duration_s: float, variant: str | None = None, lower: str | None = None,
                 seed: int = 0) -> None:  # fmt: skip
        """``lower``: a lower policy in place of the one the delta was trained with (the squat's
        height-commanded lower; the delta policy's inputs do not include the lower's)."""
        from locomanip.rl.policy import load_actor

        cfg, ckpt, make = _env(delta_ref, [], seed)
        if variant is not None:
            cfg.stage.model_variant = variant
        if lower is not None:
            cfg.stage.lower_policy = lower
        cfg.stage.episode_length_s = duration_s + 1.0
        self.env = make(cfg, seed=seed)
        self.base = self.env.base_env
        self.force = next((t for t in self.env.transform.transforms if hasattr(t, "rule")), None)
        self.actor = load_actor(ckpt)
        self.action_scale = float(cfg.stage.action_scale)  # a^h x scale -> m / rad
        self.steps = round(duration_s / self.base.step_dt_s)
        self.td = None

    def reset(self):
        self.td = self.env.reset()
        return self.td

    def act(self, use_delta: bool) -> bool:
        """One step; True when the robot fell."""
        from locomanip.transforms import POLICY_OBS_KEY

        a = self.actor.net(self.td[POLICY_OBS_KEY])[0]
        self.td["action"] = a if use_delta else torch.zeros_like(a)
        self.td = self.env.step(self.td)["next"]
        return bool(self.td["terminated"][0])


def commanded_episode(delta_ref: str, vx: float, duration_s: float, hold_goal: bool = False,
                      lower: str | None = None, seed: int = 0) -> _DeltaEpisode:  # fmt: skip
    """A reset ``_DeltaEpisode`` under the scenarios' commands: v*_x = ``vx``, w* = 0, f* = 0,
    both hands' targets at HAND_HEIGHT_M with zero roll and pitch. ``hold_goal``: G^u_ref's x, y
    and yaw are the hands' default-pose values and never resampled (as ``deploy sim2sim``
    commands them)."""
    ep = _DeltaEpisode(delta_ref, duration_s, lower=lower, seed=seed)
    base = ep.base
    base.task.command("velocity").fixed = (vx, 0.0)
    base.task.command("delta").fixed = (HAND_HEIGHT_M, 0.0, 0.0)
    if ep.force is not None:
        ep.force.rule.fixed = (0.0, 1.0)
    ep.reset()
    if hold_goal:
        from locomanip.mdp.goals import HandGoals

        goal, s = base.task.command("hand_goal"), base.state
        goal.set_fixed_goals(HandGoals(goal.joint_pos.clone(), s.hand_pos_torso().clone(), s.hand_quat_torso().clone()))
        ep.reset()  # observations (G^u_ref) from the held goal
    return ep


def _run_delta_loop(delta_ref: str, vx: float, duration_s: float, use_delta: bool, payload=None, squat=False,
                    hold_goal: bool = False, torso_frame_goal: bool = False, lower: str | None = None,
                    seed: int = 0) -> dict:  # fmt: skip
    """One episode of the delta stage's loop (``commanded_episode``).
    ``torso_frame_goal`` (with a^h = 0): from the end of the start transient on, the upper
    policy's goal is held in the torso frame (``HeadingGoalToTorso.torso_frame_height_m`` at
    the torso's height then), the paper's baseline without the delta-command policy."""
    from locomanip.mdp.math import quat_rotate_inv, yaw_of
    from locomanip.transforms import HeadingGoalToTorso

    ep = commanded_episode(delta_ref, vx, duration_s, hold_goal, lower=lower, seed=seed)
    env, base = ep.env, ep.base
    to_torso = next(t for t in env.transform.transforms if isinstance(t, HeadingGoalToTorso))
    height = base.task.command_manager.terms.get("height") if squat else None
    if squat and height is None:
        raise ValueError("scenario squat: the lower policy has no height command; give lower=<ref> of one "
                         "trained with stage.height.enabled=true (experiment=lower_squat_posture)")  # fmt: skip
    from locomanip.mdp.delta import hand_world_errors

    tr = {"t": [], "torso_z": [], "pelvis_z": [], "pelvis_cmd_z": [], "hand_z": [], "hand_angle": [], "v_x": [], "v_err": [],
          "base_xy": [], "base_yaw": [], "hand_pos_w": [], "hand_pos_torso": []}  # fmt: skip
    fell = False
    with torch.no_grad():
        for k in range(ep.steps):
            t = (k + 1) * base.step_dt_s
            if payload is not None and abs(t - payload["at_s"]) < base.step_dt_s / 2:
                mass = base.sim.model_field("body_mass")
                mass[0, payload["body"]] += payload["mass_kg"]
                base.sim.set_const()
            if height is not None:  # the pelvis lowers by 10 cm over 2 s from t = 4 s
                height.pin(squat_height_m(t))
            if torso_frame_goal and to_torso.torso_frame_height_m is None and t >= TRANSIENT_S:
                to_torso.torso_frame_height_m = float(base.state.torso_pos_w[0, 2])
            fell = ep.act(use_delta)
            s = base.state
            tr["t"].append(t)
            tr["torso_z"].append(float(s.torso_pos_w[0, 2]))
            tr["pelvis_z"].append(float(s.root_pos_w[0, 2]))
            tr["pelvis_cmd_z"].append(float(height.height_m[0]) if height is not None else float("nan"))
            tr["hand_z"].append(s.hand_pos_w()[0, :, 2].tolist())
            tr["hand_angle"].append(float(hand_world_errors(base)[1][0]))  # roll/pitch from the target's
            tr["v_x"].append(float(s.root_lin_vel_w[0, 0]))
            tr["base_xy"].append(s.root_pos_w[0, :2].tolist())
            tr["base_yaw"].append(float(yaw_of(s.root_quat_w[0])))
            tr["hand_pos_w"].append(s.hand_pos_w()[0].tolist())
            tr["hand_pos_torso"].append(s.hand_pos_torso()[0].tolist())
            v_b = quat_rotate_inv(s.root_quat_w, s.root_lin_vel_w)[0]
            tr["v_err"].append(float(torch.hypot(vx - v_b[0], v_b[1])))
            if fell:
                break
    env.close()
    arr = {k: np.asarray(v) for k, v in tr.items()}
    return {"fell": fell, "duration_s": float(arr["t"][-1]) if len(arr["t"]) else 0.0, "trace": arr}


def walk(args: dict) -> dict:
    ref = _require(args, "delta")
    duration = float(args.get("duration_s", 20.0))
    seed = int(args.get("seed", 0))
    out = {"scenario": "walk", "seed": seed, "command": {"v_x_mps": 0.7, "hand_height_m": HAND_HEIGHT_M}, "transient_s": TRANSIENT_S}
    traces = {}
    for mode, use in MODES:
        r = _run_delta_loop(ref, 0.7, duration, use, hold_goal=True, torso_frame_goal=mode == "torso_frame_goal", seed=seed)
        tr = r.pop("trace")
        keep = tr["t"] >= TRANSIENT_S
        h = tr["hand_z"][keep].mean(axis=1) if keep.any() else np.zeros(0)
        out[mode] = {**r, "hand_height_oscillation_m": amplitude(h),  # the mean of both hands (kept for comparison)
                     "hand_height_mean_m": float(h.mean()) if h.size else float("nan"),
                     **measures.per_hand_oscillation(tr["t"], tr["hand_z"], TRANSIENT_S),
                     "yaw_drift_radps": measures.yaw_drift_radps(tr["t"], tr["base_yaw"], TRANSIENT_S),
                     "path_speed_mps": measures.path_speed_mps(tr["t"], tr["base_xy"], TRANSIENT_S),
                     "displacement_m": measures.displacement_m(tr["base_xy"])}  # fmt: skip
        traces[mode] = tr
    w, b = out["with_delta"]["hand_height_oscillation_m"], out["without_delta"]["hand_height_oscillation_m"]
    out["reduction"] = _reduction(w, b)
    out["reduction_vs_torso_frame_goal"] = _reduction(w, out["torso_frame_goal"]["hand_height_oscillation_m"])
    # the gate's measure: the worst hand, against each baseline (a^h = 0; the paper's torso-frame goal)
    worst = {m: out[m]["hand_height_oscillation_worst_m"] for m in ("with_delta", "without_delta", "torso_frame_goal")}
    out["reduction_worst_vs_zero"] = measures.reduction(worst["with_delta"], worst["without_delta"])
    out["reduction_worst_vs_torso_frame"] = measures.reduction(worst["with_delta"], worst["torso_frame_goal"])
    return out, traces


def _reduction(with_delta: float, baseline: float) -> float:
    return float(1.0 - with_delta / baseline) if baseline and np.isfinite(baseline) and baseline > 0 else float("nan")


def payload(args: dict) -> dict:
    from locomanip.robot.model import build_model

    ref = _require(args, "delta")
    duration = float(args.get("duration_s", 12.0))
    mass = float(args.get("mass_kg", 4.0))
    model = build_model("floating")[0]
    body = int(model.site("left_palm").bodyid[0])
    at = 4.0
    seed = int(args.get("seed", 0))
    out = {"scenario": "payload", "mass_kg": mass, "hand": "left", "attached_at_s": at, "seed": seed}
    traces = {}
    for mode, use in (("with_delta", True), ("without_delta", False)):
        r = _run_delta_loop(ref, 0.0, duration, use, payload={"at_s": at, "body": body, "mass_kg": mass}, seed=seed)
        tr = r.pop("trace")
        drops = measures.hand_drops(tr["t"], tr["hand_z"], at, duration)
        out[mode] = {**r, "hand_height_drop_m": drops[0], "hand_height_drop_right_m": drops[1],
                     "hand_height_drop_worst_m": float(np.max(np.abs(drops)))}  # fmt: skip
        traces[mode] = tr
    return out, traces


def _default_squat_lower(delta_ref: str) -> str | None:
    """The delta policy's own lower policy when it has the height command (None: keep it),
    else ``SQUAT_LOWER``."""
    from locomanip.stages.delta import _trained_stage

    cfg, _, _ = _env(delta_ref, [])
    from locomanip.rl import checkpoint as ckpt_io

    height = _trained_stage(ckpt_io.frozen_ref(cfg.stage, "lower_policy"), "lower_policy").get("height")
    return None if height is not None and height.enabled else SQUAT_LOWER


def squat(args: dict) -> dict:
    ref = args.setdefault("delta", "pretrained:delta")
    if "lower" not in args:
        args["lower"] = _default_squat_lower(ref)
    duration = float(args.get("duration_s", 10.0))
    seed = int(args.get("seed", 0))
    out = {"scenario": "squat", "seed": seed, "lower": args.get("lower"), "pelvis_command_m": [SQUAT_FROM_M, SQUAT_FROM_M - SQUAT_BY_M], "hand_height_m": HAND_HEIGHT_M}
    traces = {}
    for mode, use in MODES:
        # hold_goal as in walk: Alg. 1's resampling at 5 s would move the hands mid-squat
        r = _run_delta_loop(ref, 0.0, duration, use, squat=True, hold_goal=True,
                            torso_frame_goal=mode == "torso_frame_goal", lower=args.get("lower"), seed=seed)  # fmt: skip
        tr = r.pop("trace")
        out[mode] = {**r, **squat_numbers(tr["t"], tr["torso_z"], tr["hand_z"], tr["hand_angle"])}
        traces[mode] = tr
    # each part's share of the torso drop, without the delta: the posture prior alone on the walking
    # policy (zero-shot), and the squat-trained lower policy alone
    out["prior_only"] = lower_squat_alone("pretrained:lower", duration, posture_stance=PRIOR_STANCE_RAD, seed=seed)
    out["trained_lower_alone"] = lower_squat_alone(args.get("lower") or _env(ref, [])[0].stage.lower_policy, duration,
                                                   seed=seed)  # fmt: skip
    return out, traces


PRIOR_STANCE_RAD = (0.0, 0.33, -0.155)  # pretrained:lower's measured stance (stage.height.stance_rad of lower_squat)


def lower_squat_alone(lower_ref: str, duration_s: float, posture_stance: tuple[float, ...] | None = None,
                      seed: int = 0) -> dict:  # fmt: skip
    """The squat's h* on a lower policy alone, standing in its own stage's env (frozen upper
    arms, no delta): the torso drop the legs make. ``posture_stance`` imposes the posture prior
    (``stage.height.posture``) from that stance on a policy trained without a height command,
    the prior's share of the squat, credited apart from the trained policy's."""
    from locomanip.transforms import POLICY_OBS_KEY

    cfg, ckpt, make = _env(lower_ref, [], seed)
    if posture_stance is not None:
        impose_posture(cfg, posture_stance)
    if not cfg.stage.height.enabled:
        raise ValueError(f"{lower_ref}: no height command; give posture_stance to impose the posture prior")
    cfg.stage.episode_length_s = duration_s + 1.0
    env, base, height, actor = standing_env(cfg, ckpt, make, "height", seed)
    td = env.reset()
    t, torso_z, fell = [], [], False
    with torch.no_grad():
        for k in range(round(duration_s / base.step_dt_s)):
            tk = (k + 1) * base.step_dt_s
            height.pin(squat_height_m(tk))
            td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
            td = env.step(td)["next"]
            t.append(tk)
            torso_z.append(float(base.state.torso_pos_w[0, 2]))
            if bool(td["terminated"][0]):
                fell = True
                break
    env.close()
    return {"lower": lower_ref, "posture_prior_imposed": posture_stance is not None, "fell": fell,
            "torso_drop_m": squat_torso_drop_m(t, torso_z)}


def squat_numbers(t, torso_z, hand_z, hand_angle=None) -> dict:
    """The squat's measures from its traces (time [T] s, torso height [T] m, both hands' world
    height [T, 2] m, their roll/pitch error [T] rad): the torso's drop from before the squat
    (after the start transient, before SQUAT_AT_S) to its end (from 1 s after h* stops), and
    there the mean |mean hand height - HAND_HEIGHT_M| and roll/pitch error."""
    t, hand_z = np.asarray(t), np.asarray(hand_z)
    low = t >= SQUAT_AT_S + SQUAT_OVER_S + 1.0
    nan = float("nan")
    out = {"torso_drop_m": squat_torso_drop_m(t, torso_z),
           "hand_height_error_m": float(np.abs(hand_z[low].mean(1) - HAND_HEIGHT_M).mean()) if low.any() else nan}
    if hand_angle is not None:
        out["hand_orientation_error_rad"] = float(np.asarray(hand_angle)[low].mean()) if low.any() else nan
    return out


def squat_torso_drop_m(t, torso_z) -> float:
    """The torso's drop from before the squat (after the start transient, before SQUAT_AT_S)
    to its end (from 1 s after h* stops)."""
    t, torso_z = np.asarray(t), np.asarray(torso_z)
    low = t >= SQUAT_AT_S + SQUAT_OVER_S + 1.0
    before = (t >= TRANSIENT_S) & (t < SQUAT_AT_S)
    return float(torso_z[before].mean() - torso_z[low].mean()) if low.any() and before.any() else float("nan")


def squat_height_m(t_s: float) -> float:
    """h* of the squat at time ``t_s``: SQUAT_BY_M lower over SQUAT_OVER_S from SQUAT_AT_S."""
    return SQUAT_FROM_M - SQUAT_BY_M * min(1.0, max(0.0, (t_s - SQUAT_AT_S) / SQUAT_OVER_S))


LETTERS_FILE = Path(__file__).resolve().parents[1] / "conf" / "letters.yaml"
LETTER_PLANE_X_M, LETTER_CENTRE_Y_M = 0.35, 0.2  # the letters' plane ahead of the torso; each hand's centre |y|
SIDES = ("left", "right")


def letter_shapes(letters_file: str | Path | None = None) -> dict[str, np.ndarray]:
    """Letter name -> its polyline [k, 2] of (y, z) points [m] (``conf/letters.yaml``, or a
    file of the same layout); a point list that is not (y, z) pairs fails naming the letter."""
    import yaml

    path = Path(letters_file) if letters_file else LETTERS_FILE
    if not path.is_file():
        raise ValueError(f"scenario letters: letters_file={str(path)!r} does not exist")
    raw = yaml.safe_load(path.read_text()) or {}
    out = {}
    for name, pts in raw.items():
        a = np.asarray(pts, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != 2 or len(a) < 2 or not np.isfinite(a).all():
            raise ValueError(f"scenario letters: letter {name!r} in {path}: need a list of at least two [y, z] points")
        out[str(name)] = a
    return out


def letter_paths(n: int = 200, shapes: tuple[str, str] = ("T", "J"), letters_file=None) -> dict[str, np.ndarray]:
    """Polylines [m, 3] in the torso frame, in the plane x = 0.35 m, sampled every 1/n of their
    length with the corners kept: ``shapes[0]`` for the left hand (centred at y = +0.2),
    ``shapes[1]`` for the right (y = -0.2). Keyed by side."""
    defs = letter_shapes(letters_file)
    unknown = [s for s in shapes if s not in defs]
    if unknown:
        raise ValueError(f"scenario letters: unknown letters {unknown}; known: {sorted(defs)} (add one to "
                         f"{LETTERS_FILE.name} or give letters_file=)")  # fmt: skip

    def along(points):
        p = np.asarray(points, dtype=np.float64)
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        s = np.concatenate([[0], np.cumsum(seg)])
        u = np.union1d(np.linspace(0, s[-1], n), s)  # the corners themselves are on the path
        return np.stack([np.interp(u, s, p[:, i]) for i in range(3)], -1)

    out = {}
    for side, name, y0 in zip(SIDES, shapes, (LETTER_CENTRE_Y_M, -LETTER_CENTRE_Y_M)):
        yz = defs[name]
        out[side] = along([[LETTER_PLANE_X_M, y0 + y, 0.0 + z] for y, z in yz])
    return out


def letter_goal_pos(paths: dict[str, np.ndarray], frac: float) -> torch.Tensor:
    """Both hands' goal positions [2, 3] (torso frame) a fraction ``frac`` of the way along
    their letters (left, then right)."""
    pts = [paths[k][min(int(frac * len(paths[k])), len(paths[k]) - 1)] for k in SIDES]
    return torch.as_tensor(np.stack(pts), dtype=torch.float32)


def impose_posture(cfg, stance_rad) -> None:
    """Give a lower stage config without a height command the squat's posture prior
    (``stage.height.posture``) from ``stance_rad``: the zero-shot check of the prior."""
    from locomanip.stages.lower import HeightConfig

    h = cfg.stage.height
    cfg.stage.height = HeightConfig(enabled=True, range_m=tuple(h.range_m), period_s=h.period_s, posture=True,
                                    nominal_m=h.nominal_m, stance_rad=tuple(stance_rad))  # fmt: skip


def standing_env(cfg, ckpt, make, command: str, seed: int = 0):
    """(env, its base env, the command term ``command`` never resampled, the checkpoint's
    actor): a lower-stage env standing still, whose ``command`` the caller sets each step."""
    from locomanip.rl.policy import load_actor

    env = make(cfg, seed=seed)
    base = env.base_env
    stand_still(env)
    term = base.task.command(command)
    term.period_steps = 10**9
    return env, base, term, load_actor(ckpt)


def stand_still(env) -> None:
    """Pin a lower-stage env's commands to standing: v* = 0 and, with a force command, f* = 0
    (push sign)."""
    env.base_env.task.command("velocity").fixed = (0.0, 0.0)
    fc = next((t for t in env.transform.transforms if hasattr(t, "rule")), None)
    if fc is not None:
        fc.rule.fixed = (0.0, 1.0)


def _dist_to_polyline(p: np.ndarray, line: np.ndarray) -> np.ndarray:
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.clip(((p[:, None] - a[None]) * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12)[None], 0, 1)
    proj = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(p[:, None] - proj, axis=-1).min(axis=1)


def path_errors(hand: np.ndarray, letter: np.ndarray) -> tuple[float, float]:
    """(RMS distance of the hand's points from the letter, RMS distance of the letter's points
    from the hand's path) [m]. The first is the issue's path error; it alone is blind to a hand
    that stays on one stroke (near the letter, but not drawing it), which the second sees."""
    if len(hand) < 2:
        return float("nan"), float("nan")
    d, c = _dist_to_polyline(hand, letter), _dist_to_polyline(letter, hand)
    return float(np.sqrt((d**2).mean())), float(np.sqrt((c**2).mean()))


LETTER_ORIENTATIONS = ("forward", "reset")


def letter_goal_quat(reset_quat: torch.Tensor, orientation: str = "forward") -> torch.Tensor:
    """Both palms' goal orientation [2, 4] (w, x, y, z, torso frame) while tracing the letters.
    ``reset``: the reset pose's (the palms point 45 deg down). ``forward``: that orientation
    turned by the smallest rotation that points the palm's x-axis (the direction the hand points,
    where the paper's LED sits) along the torso's forward axis, so the light faces the camera in
    front of the robot."""
    if orientation == "reset":
        return reset_quat.clone()
    from locomanip.mdp.math import quat_mul, quat_rotate

    x = quat_rotate(reset_quat, torch.tensor([[1.0, 0.0, 0.0]]).expand(reset_quat.shape[0], 3))
    fwd = torch.tensor([1.0, 0.0, 0.0]).expand_as(x)
    q_align = torch.cat(((1.0 + (x * fwd).sum(-1, keepdim=True)), torch.cross(x, fwd, dim=-1)), -1)
    q_align = q_align / q_align.norm(dim=-1, keepdim=True)
    return quat_mul(q_align, reset_quat)


def plane_rms(hand: np.ndarray, letter: np.ndarray) -> float:
    """The path error of ``hand`` projected onto the letter's plane x = const [m]: what a
    long-exposure photo from the front sees (the depth error left out). The gate is the 3-D
    ``path_errors``; this says how much of it is depth."""
    if len(hand) < 2:
        return float("nan")
    flat = np.column_stack([np.full(len(hand), letter[0, 0]), hand[:, 1:]])
    return path_errors(flat, letter)[0]


def letters(args: dict) -> dict:
    from locomanip.transforms import POLICY_OBS_KEY

    ref = args.get("lower", "pretrained:lower")
    # the precision fine-tune of pretrained:upper (experiment=upper_precise); the lower and delta
    # stages keep pretrained:upper, the policy they were trained with
    upper = args.get("upper", "pretrained:upper_precise")
    orientation = args.get("orientation", "forward")
    if orientation not in LETTER_ORIENTATIONS:
        raise ValueError(f"scenario letters: orientation={orientation!r}; allowed: {list(LETTER_ORIENTATIONS)}")
    from locomanip.rl.per_arm import QUERIES

    query = args.get("query", "per_arm")
    if query not in QUERIES:
        raise ValueError(f"scenario letters: query={query!r}; allowed: {list(QUERIES)}")
    seed = int(args.get("seed", 0))
    cfg, ckpt, make = _env(ref, [], seed)
    cfg.stage.upper_policy = upper
    cfg.stage.upper_query = query
    trace_s = float(args.get("trace_s", 8.0))
    cfg.stage.episode_length_s = TRANSIENT_S + trace_s + 2.0
    env, base, goal, actor = standing_env(cfg, ckpt, make, "hand_goal", seed)
    shapes = tuple(args.get("shapes", ("T", "J")))
    if len(shapes) != 2:
        raise ValueError(f"scenario letters: shapes={list(shapes)!r}: two letters, the left hand's then the right's")
    paths = letter_paths(shapes=shapes, letters_file=args.get("letters_file"))
    td = env.reset()
    quat = letter_goal_quat(base.state.hand_quat_torso()[0], orientation)
    steps_settle = round(TRANSIENT_S / base.step_dt_s)
    steps_trace = round(trace_s / base.step_dt_s)
    hand = {"left": [], "right": []}
    aimed = {"left": [], "right": []}  # the goal point at each instant (the time-aligned error's reference)
    fell = False
    with torch.no_grad():
        for k in range(steps_settle + steps_trace):
            goal.pos[0] = letter_goal_pos(paths, max(0, k - steps_settle) / max(1, steps_trace))
            goal.quat[0] = quat
            td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
            td = env.step(td)["next"]
            if k >= steps_settle:
                p = base.state.hand_pos_torso()[0].numpy()
                for i, side in enumerate(SIDES):
                    hand[side].append(p[i])
                    aimed[side].append(goal.pos[0, i].numpy().copy())
            if bool(td["terminated"][0]):
                fell = True
                break
    env.close()
    res = {"scenario": "letters", "seed": seed, "upper": upper, "orientation": orientation, "query": query, "fell": fell,
           "shapes": list(shapes), "plane_x_torso_m": LETTER_PLANE_X_M}
    for name, side in zip(shapes, SIDES):
        h = np.asarray(hand[side]).reshape(-1, 3)
        res[f"{side}_letter"] = name
        res[f"{side}_rms_m"], res[f"{side}_coverage_rms_m"] = path_errors(h, paths[side])
        res[f"{side}_plane_rms_m"] = plane_rms(h, paths[side])
        res[f"{side}_time_aligned_rms_m"] = time_aligned_rms(h, np.asarray(aimed[side]).reshape(-1, 3))
    res["rms_worst_m"] = max(res["left_rms_m"], res["right_rms_m"])
    return res, {"paths": paths, "hand": {k: np.asarray(v).reshape(-1, 3) for k, v in hand.items()},
                 "goal": {k: np.asarray(v).reshape(-1, 3) for k, v in aimed.items()}}


def time_aligned_rms(hand: np.ndarray, goal: np.ndarray) -> float:
    """RMS of the hand's distance to the goal point of the same instant (a hand that lags along
    the letter is counted, which the nearest-point RMS does not see)."""
    if len(hand) == 0:
        return float("nan")
    return float(np.sqrt(np.mean(np.sum((np.asarray(hand) - np.asarray(goal)) ** 2, axis=-1))))


# the paper's control-signal figure: rest, force ramp in 5 N steps, then the velocity command
CART = {"cart_push": {"force_n": 40.0, "sign": 1.0, "v_mps": 0.8},
        "cart_pull": {"force_n": 35.0, "sign": -1.0, "v_mps": -0.4}}  # fmt: skip
REST_S, RAMP_END_S, GRASP_S, MOVE_SPEED_MPS, DRIVE_S = 3.7, 6.3, 2.0, 0.05, 10.0


def _cart_commands(kind: str, t: float, moving_since: float | None) -> tuple[float, float]:
    """(v*_x, f*) at time t: rest until 3.7 s; f* up in 5 N steps until 6.3 s; v* once the
    cart moves (at the latest at 6.3 s) for 10 s; then v* = 0 and, 1 s later, f* = 0."""
    c = CART[kind]
    if t < REST_S:
        return 0.0, 0.0
    steps = int(c["force_n"] // 5)
    f = min(c["force_n"], 5.0 * (1 + int((t - REST_S) / ((RAMP_END_S - REST_S) / steps))))
    if moving_since is None:
        return 0.0, f
    if t < moving_since + DRIVE_S:
        return c["v_mps"], f
    return 0.0, (f if t < moving_since + DRIVE_S + 1.0 else 0.0)


def _run_cart(kind: str, delta_ref: str, duration_s: float, use_delta: bool, lower: str | None = None,
              grip: str = "slide", seed: int = 0) -> dict:  # fmt: skip
    """``grip``: ``slide`` (the palms on a handle free to slide vertically: no vertical support)
    or ``weld`` (the palms welded to the cart, which can carry the robot's weight); robot/cart.py."""
    from locomanip.robot import cart, g1

    if grip not in cart.GRIPS:
        raise ValueError(f"scenario {kind}: grip={grip!r}; allowed: {list(cart.GRIPS)}")
    ep = _DeltaEpisode(delta_ref, duration_s, variant=cart.GRIPS[grip], lower=lower, seed=seed)
    env, base, fc = ep.env, ep.base, ep.force
    if fc is None:
        raise ValueError(f"scenario {kind}: the delta checkpoint {delta_ref!r} was trained with stage.force.enabled=false; "
                         "the cart scenarios command the lower policy's force")  # fmt: skip
    vel, tgt = base.task.command("velocity"), base.task.command("delta")
    tgt.fixed = (cart.BAR_HEIGHT_M, 0.0, 0.0)
    fc.apply_wrench = False  # the force on the robot comes from the cart through its hands
    m = base.model
    jx, dx = m.joint("cart_x").qposadr[0], m.joint("cart_x").dofadr[0]
    sign = CART[kind]["sign"]
    # a seed > 0 draws the cart's mass and rolling resistance x U(0.9, 1.1) each
    mass_kg, resistance_n = cart.draw(seed)
    cart.set_cart_env(base.sim, m, mass_kg, resistance_n)
    ep.reset()
    tr = {k: [] for k in ("t", "torso_z", "hand_z", "v_x", "cart_x", "cart_v", "hand_force", "cmd_v", "cmd_f",
                          "grip_force_w", "grip_torque", "feet_force_z", "hand_pos_w", "hand_pos_torso")}  # fmt: skip
    feet = [m.body(b).id for b in g1.FOOT_BODIES]
    for name in ("subtree_com", "site_xpos"):
        base.sim.field(name)  # bound, so the steps fill them
    fell, grasped, moving_since, x0, grip_offset = False, False, None, None, None
    with torch.no_grad():
        for k in range(ep.steps):
            t = k * base.step_dt_s
            if not grasped and t >= GRASP_S:
                hand_z = float(base.state.hand_pos_w()[0, :, 2].mean())
                cart.grasp_env(base, 0)
                grasped, x0, grip_offset = True, float(base.sim.field("qpos")[0, jx]), cart.BAR_HEIGHT_M - hand_z
            qv = float(base.sim.field("qvel")[0, dx])
            if grasped and moving_since is None and t >= REST_S and (abs(qv) > MOVE_SPEED_MPS or t >= RAMP_END_S):
                moving_since = t
            v_cmd, f_cmd = _cart_commands(kind, t, moving_since)
            vel.fixed = (v_cmd, 0.0)
            vel.lin_vel_x[:], vel.ang_vel_z[:] = v_cmd, 0.0
            fc.rule.fixed = (f_cmd, sign)
            fc.force[:], fc.rule.sign[:] = f_cmd, sign
            fell = ep.act(use_delta)
            s = base.state
            acc = float(base.sim.field("qacc")[0, dx])
            qv = float(base.sim.field("qvel")[0, dx])
            # the hands' net horizontal push on the cart: its m a plus what resists the motion
            push = mass_kg * acc + cart.BEARING_DAMPING * qv + (resistance_n * np.sign(qv) if abs(qv) > 1e-3 else 0.0)
            tr["t"].append(t + base.step_dt_s)
            tr["torso_z"].append(float(s.torso_pos_w[0, 2]))
            tr["hand_z"].append(s.hand_pos_w()[0, :, 2].tolist())
            tr["v_x"].append(float(s.root_lin_vel_w[0, 0]))
            tr["cart_x"].append(float(base.sim.field("qpos")[0, jx]))
            tr["cart_v"].append(qv)
            tr["hand_force"].append(push if grasped else 0.0)
            tr["cmd_v"].append(v_cmd)
            tr["cmd_f"].append(f_cmd)
            cfrc = base.sim.field("cfrc_ext")[0].double().cpu().numpy()
            f_grip, tau_grip = cart.grip_wrench(m, cfrc, base.sim.field("subtree_com")[0].double().cpu().numpy(),
                                                base.sim.field("site_xpos")[0].double().cpu().numpy())  # fmt: skip
            tr["grip_force_w"].append(f_grip.tolist())
            tr["grip_torque"].append(tau_grip.tolist())
            tr["feet_force_z"].append(float(cfrc[feet, 5].sum()))
            tr["hand_pos_w"].append(s.hand_pos_w()[0].tolist())
            tr["hand_pos_torso"].append(s.hand_pos_torso()[0].tolist())
            if fell:
                break
    env.close()
    arr = {k: np.asarray(v) for k, v in tr.items()}
    t = arr["t"]
    drive = (t >= (moving_since or 1e9)) & (t < (moving_since or 1e9) + DRIVE_S)
    wrench = grip_summary(arr["grip_force_w"][drive], arr["grip_torque"][drive]) if drive.any() else {}
    out = {"fell": fell, "duration_s": float(t[-1]) if t.size else 0.0,
           "cart_displacement_m": float(arr["cart_x"][-1] - x0) if x0 is not None and t.size else 0.0,
           "cart_displacement_10s_m": float(arr["cart_x"][drive][-1] - x0) if drive.any() else 0.0,
           "cart_speed_mps": float(arr["cart_v"][drive].mean()) if drive.any() else 0.0,
           "hand_force_n": float(arr["hand_force"][drive].mean()) if drive.any() else float("nan"),
           "hand_height_error_m": float(np.abs(arr["hand_z"][t >= GRASP_S].mean(1) - cart.BAR_HEIGHT_M).mean()) if (t >= GRASP_S).any() else float("nan"),
           "velocity_command_at_s": moving_since, "grip_offset_m": grip_offset, "grip": grip,
           "cart_mass_kg": mass_kg, "cart_resistance_n": resistance_n, **wrench}  # fmt: skip
    return {**out, "trace": arr}


def grip_summary(force_w: np.ndarray, torque: np.ndarray) -> dict:
    """The grip's wrench on the robot over the drive: the vertical support (upward force, the
    help a real handle would not give), the lateral and horizontal forces, the torque."""
    fz = force_w[:, 2]
    tau = np.linalg.norm(torque, axis=-1)
    return {"cart_vertical_support_n": float(fz.mean()), "cart_vertical_support_p95_n": float(np.percentile(fz, 95)),
            "cart_grip_force_x_n": float(force_w[:, 0].mean()), "cart_grip_lateral_n": float(np.abs(force_w[:, 1]).mean()),
            "cart_grip_lateral_p95_n": float(np.percentile(np.abs(force_w[:, 1]), 95)),
            "cart_grip_torque_nm": float(tau.mean()), "cart_grip_torque_p95_nm": float(np.percentile(tau, 95))}  # fmt: skip


def cart_scenario(kind: str, args: dict) -> dict:
    from locomanip.robot import cart

    ref = _require(args, "delta")
    duration = float(args.get("duration_s", 20.0))
    grip = args.get("grip", "slide")
    seed = int(args.get("seed", 0))
    hold = {"slide": "each palm welded at the grasp (t = 2 s) to a handle free to slide vertically (no vertical support)",
            "weld": "each palm welded at the grasp (t = 2 s) to the cart, which cannot move vertically (it can carry the robot)"}
    out = {"scenario": kind, "cart": {"mass_kg": cart.MASS_KG, "bar_height_m": cart.BAR_HEIGHT_M,
                                      "rolling_resistance": cart.ROLLING_RESISTANCE, "resistance_n": cart.RESISTANCE_N,
                                      "grip": grip, "hold": hold.get(grip, grip)},
           "commands": CART[kind], "lower": args.get("lower"), "seed": seed}  # fmt: skip
    traces = {}
    for mode, use in (("with_delta", True), ("without_delta", False)):
        r = _run_cart(kind, ref, duration, use, lower=args.get("lower"), grip=grip, seed=seed)
        traces[mode] = r.pop("trace")
        out[mode] = r
    return out, traces


def _flat_arrays(tree: dict, prefix: str = "") -> dict:
    """``{"with_delta": {"t": ...}}`` -> ``{"with_delta/t": ...}``: the traces as npz arrays."""
    out = {}
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flat_arrays(v, key + "/"))
        else:
            out[key] = np.asarray(v)
    return out


def _require(args: dict, key: str) -> str:
    if key not in args:
        raise ValueError(f"scenario: {key}=<checkpoint> is required")
    return args[key]


def _plot(name: str, result: dict, traces: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if name == "letters":
        fig, ax = plt.subplots(1, 2, figsize=(7, 4))
        for a, side in zip(ax, SIDES):
            letter = result[f"{side}_letter"]
            p, h = traces["paths"][side], traces["hand"][side]
            a.plot(p[:, 1], p[:, 2], "k--", lw=2, label=letter)
            if len(h):
                a.plot(h[:, 1], h[:, 2], "r", lw=1, label=f"{side} hand")
            a.set_aspect("equal")
            a.invert_xaxis()
            a.set_xlabel("y, torso [m]")
            a.set_ylabel("z, torso [m]")
            a.set_title(f"{side}: RMS {result[f'{side}_rms_m'] * 100:.1f} cm, "
                        f"coverage {result[f'{side}_coverage_rms_m'] * 100:.1f} cm", fontsize=9)
            a.legend()
    else:
        fig, ax = plt.subplots(1, 1, figsize=(7, 3.5))
        for mode, color in (("torso_frame_goal", "c"), ("without_delta", "b"), ("with_delta", "r")):
            if mode not in traces:
                continue
            tr = traces[mode]
            ax.plot(tr["t"], tr["hand_z"].mean(axis=1), color, label=f"hands, {mode.replace('_', ' ')}")
        tr = traces["without_delta"]
        ax.plot(tr["t"], tr["torso_z"], "k", label="torso")
        if name == "squat":
            ax.plot(tr["t"], tr["pelvis_z"], "0.4", label="pelvis")
            ax.plot(tr["t"], tr["pelvis_cmd_z"], "0.4", ls="--", label="pelvis command h*")
        ax.axvline(TRANSIENT_S, color="gray", ls=":")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("height, world [m]")
        if name == "squat":  # six lines over the whole height range: the legend goes beside them
            fig.set_size_inches(9, 3.5)
            ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
        else:
            ax.legend(loc="lower right", fontsize=8)
    fig.suptitle(f"scenario {name}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


@dataclass
class ScenarioArgs:
    """Every scenario's arguments; ``SCENARIO_KEYS`` says which one a scenario takes."""

    name: str = choice("walk", SCENARIOS)
    delta: str | None = None  # walk, payload, cart, squat: default pretrained:delta
    lower: str | None = None
    upper: str | None = None
    duration_s: float | None = num(None, gt=0.0)
    mass_kg: float | None = num(None, ge=0.0)
    orientation: str | None = None
    query: str | None = None
    trace_s: float | None = num(None, gt=0.0)
    shapes: list[str] | None = None  # letters: the left hand's letter, then the right's (conf/letters.yaml)
    letters_file: str | None = None  # letters: a yaml of your own letters, same layout
    grip: str | None = None  # the cart: slide (default, no vertical support) | weld
    # 0: the nominal model; > 0 draws Table III (no hand pushes) and the cart's mass and
    # rolling resistance from this seed (docs/benchmark.md)
    seed: int | None = num(None, ge=0)
    out: str | None = None


SCENARIO_KEYS = {"walk": ("delta", "duration_s"), "payload": ("delta", "duration_s", "mass_kg"),
                 "letters": ("lower", "upper", "orientation", "query", "trace_s", "shapes", "letters_file"),
                 "cart_push": ("delta", "lower", "duration_s", "grip"), "cart_pull": ("delta", "lower", "duration_s", "grip"),
                 "squat": ("delta", "lower", "duration_s")}  # fmt: skip
POLICY_KEYS = {"delta": "delta", "lower": "lower", "upper": "upper"}  # key -> the stage its checkpoint must be


def parse_args(argv: list[str]) -> tuple[str, dict]:
    """(name, the given arguments) through Hydra; a key the scenario does not take, a policy of
    the wrong stage or a bad value fails in one line before anything runs."""
    from locomanip import cli_args
    from locomanip.rl import checkpoint as ckpt_io

    if not argv:
        raise ValueError(f"scenario: usage python -m locomanip.scenario <name> [key=value ...]; names: {list(SCENARIOS)}")
    if "=" not in argv[0] and argv[0] not in SCENARIOS:
        raise ValueError(f"scenario {argv[0]!r} unknown; allowed: {list(SCENARIOS)}")
    parsed = cli_args.given(cli_args.parse("scenario", ScenarioArgs, argv, positional="name"))
    name = parsed.pop("name", "walk")
    extra = sorted(set(parsed) - set(SCENARIO_KEYS[name]) - {"out", "seed"})
    if extra:
        raise ValueError(f"scenario {name}: does not take {extra}; it takes {list(SCENARIO_KEYS[name]) + ['seed', 'out']}")
    for key, stage in POLICY_KEYS.items():
        if key in parsed and not str(parsed[key]).endswith(".onnx"):
            ckpt_io.require_stage(parsed[key], stage, key)
    if "delta" in SCENARIO_KEYS[name]:
        parsed.setdefault("delta", "pretrained:delta")
    return name, parsed


def main(argv: list[str] | None = None) -> dict:
    from locomanip.log.rerun_log import RerunTrace

    name, args = parse_args(sys.argv[1:] if argv is None else argv)
    out_dir = output_dir(args.pop("out", None), "runs/scenario", name + "_{stamp}")
    runners = {"walk": walk, "payload": payload, "letters": letters,
               "cart_push": lambda a: cart_scenario("cart_push", a), "cart_pull": lambda a: cart_scenario("cart_pull", a),
               "squat": squat}  # fmt: skip
    result, traces = runners[name](args)
    (out_dir / "scenario.json").write_text(json.dumps(result, indent=2))
    np.savez_compressed(out_dir / "trace.npz", **_flat_arrays(traces))  # anyone can recompute a number
    rr = RerunTrace(out_dir / "scenario.rrd", recording=f"scenario-{name}")
    if name == "letters":
        for side in SIDES:
            for i, p in enumerate(traces["hand"][side]):
                rr.log(i, i * 0.02, {f"hands/{side}_y_torso_m": float(p[1]), f"hands/{side}_z_torso_m": float(p[2])}, {})
    else:
        for mode, tr in traces.items():
            for i in range(0, len(tr["t"]), 2):
                rr.log(i, float(tr["t"][i]), {f"{mode}/torso_height_m": float(tr["torso_z"][i]),
                                              f"{mode}/left_hand_height_m": float(tr["hand_z"][i, 0]),
                                              f"{mode}/right_hand_height_m": float(tr["hand_z"][i, 1]),
                                              f"{mode}/base_v_x_mps": float(tr["v_x"][i]),
                                              **({f"{mode}/hand_roll_pitch_error_rad": float(tr["hand_angle"][i])}
                                                 if "hand_angle" in tr else {}),
                                              **({f"{mode}/pelvis_height_m": float(tr["pelvis_z"][i]),
                                                  f"{mode}/command/pelvis_height_m": float(tr["pelvis_cmd_z"][i])}
                                                 if "pelvis_cmd_z" in tr and np.isfinite(tr["pelvis_cmd_z"][i]) else {})}, {})  # fmt: skip
    rr.close()
    _plot(name, result, traces, out_dir / "scenario.png")
    print(json.dumps({k: v for k, v in result.items()}, default=str))
    print(f"run dir: {out_dir}")
    return result


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.scenario")
