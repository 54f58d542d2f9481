"""The benchmark's measure groups: each runs once per seed on the policies it is given and
returns ``{measure name: value}`` (the names of ``conf/benchmark/measures.yaml``).

A group is ``fn(ctx, seed) -> dict``: ``ctx`` holds the policies by role (``upper``, ``lower``,
``delta``, ``upper_precise``, ``lower_squat``), the tier's sizes and a scratch folder. What a
seed changes is said in each group and in ``docs/benchmark.md``; seed 0 is the nominal model and
is never a benchmark seed (``run.py`` refuses seeds <= 0).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from locomanip.scenarios.squat import (
    PRIOR_STANCE_RAD,  # pretrained:lower's stance, the squat's zero-shot prior
)

DEFAULT_LETTERS = ("T", "J", "L", "U", "O")  # every shipped letter; ``letters=`` picks fewer


@dataclass
class Context:
    policies: dict[str, str]
    tier: dict
    scratch: Path
    letters: tuple[str, ...] = DEFAULT_LETTERS
    cache: dict = field(default_factory=dict)

    def letter_pairs(self) -> list[tuple[str, str]]:
        """The letters, two at a time (left hand, right hand); an odd one out is drawn by both."""
        ls = list(self.letters)
        if len(ls) % 2:
            ls.append(ls[-1])
        return [(ls[i], ls[i + 1]) for i in range(0, len(ls), 2)]


def _tmp(ctx: Context, name: str) -> Path:
    return Path(tempfile.mkdtemp(prefix=name + "_", dir=ctx.scratch))


def upper(ctx: Context, seed: int) -> dict:
    """The upper policy on ``upper_goals`` Alg. 1 goals drawn from ``seed``, the torso fixed;
    the seed also draws Table III's upper column (friction, hand masses, the initial joints),
    without the hand pushes, which would land inside the 0.5 s measuring window."""
    from locomanip import factory
    from locomanip.factory import compose, to_typed
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.rl.checkpoint import config_from_checkpoint
    from locomanip.stages.upper import evaluate

    ckpt = ckpt_io.load(ctx.policies["upper"])
    base = to_typed(compose(["stage=upper", f"eval.num_goals={ctx.tier['upper_goals']}", f"eval.seed={seed}",
                             "eval.randomization=true"]))  # fmt: skip
    cfg = config_from_checkpoint(ckpt, base)
    cfg.stage.randomization.hand_force_n = (0.0, 0.0)
    r = evaluate(cfg, ckpt, _tmp(ctx, "upper"), factory)
    return {"upper_position_error_m": r["position_error_m"], "upper_orientation_error_rad": r["orientation_error_rad"],
            "upper_action_rate": r["action_rate_per_step"],
            "upper_position_error_worst_hand_m": max(r["left"]["position_error_m"], r["right"]["position_error_m"])}  # fmt: skip


def lower_eval_config(ckpt: dict, episodes_per_cell: int, episode_s: float, seed: int, randomized: bool,
                      overrides: tuple[str, ...] = ()):
    """The lower groups' eval config for the loaded ``ckpt``: its own stage, the command grid
    with ``episodes_per_cell`` episodes of ``episode_s``, Table III drawn from ``seed``
    (``randomized``) or only the start (the nominal rows); ``overrides`` go on the command's
    config (e.g. ``env.num_threads=1``). ``scripts/lower_dr_parts.py`` starts from it too."""
    from locomanip.factory import compose, to_typed
    from locomanip.rl.checkpoint import config_from_checkpoint

    base = to_typed(compose(["stage=lower", f"eval.episodes_per_cell={episodes_per_cell}", f"eval.episode_s={episode_s}",
                             f"eval.seed={seed}", "eval.randomization=true", *overrides]))  # fmt: skip
    cfg = config_from_checkpoint(ckpt, base)
    cfg.stage.randomization.start_only = not randomized
    return cfg


def _lower(ctx: Context, seed: int, randomized: bool) -> dict:
    from locomanip import factory
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.stages.lower import evaluate

    ckpt = ckpt_io.load(ctx.policies["lower"])
    t = ctx.tier
    cfg = lower_eval_config(ckpt, t["lower_episodes_per_cell"], t["lower_episode_s"], seed, randomized)
    r = evaluate(cfg, ckpt, _tmp(ctx, "lower"), factory)
    suffix = "_dr" if randomized else ""
    out = {}
    for f in ("0", "20", "40"):
        m = r["by_force_n"][f]
        out[f"lower_f{f}_lin_vel_error_mps{suffix}"] = m["lin_vel_error_mps"]
        if f != "20":
            out[f"lower_f{f}_fall_rate{suffix}"] = m["fall_rate"]
    out[f"lower_f0_ang_vel_error_radps{suffix}"] = r["by_force_n"]["0"]["ang_vel_error_radps"]
    return out


def lower(ctx: Context, seed: int) -> dict:
    """The command grid on the nominal model; the seed draws each episode's start (initial
    joints x U(0.5, 1.5), the base's velocity U(-0.5, 0.5)): ``stage.randomization.start_only``."""
    return _lower(ctx, seed, randomized=False)


def lower_dr(ctx: Context, seed: int) -> dict:
    """The command grid with the lower stage's Table III drawn from the seed: friction, hand and
    torso masses, the start, the hand pushes and the base's pushes every U(10, 15) s."""
    return _lower(ctx, seed, randomized=True)


def walk(ctx: Context, seed: int) -> dict:
    """``scenario walk`` (v* = 0.7 m/s straight, hands at 0.9 m) at ``seed``: Table III of the
    delta stage without hand pushes (the measure is the hands), its base pushes included."""
    from locomanip.scenarios import make, training

    out, _ = training.run(make("walk", delta=ctx.policies["delta"], duration_s=ctx.tier["walk_s"], seed=seed))
    w, z, tf = out["with_delta"], out["without_delta"], out["torso_frame_goal"]
    return {"walk_oscillation_left_m": w["hand_height_oscillation_left_m"],
            "walk_oscillation_right_m": w["hand_height_oscillation_right_m"],
            "walk_oscillation_worst_m": w["hand_height_oscillation_worst_m"],
            "walk_oscillation_worst_zero_m": z["hand_height_oscillation_worst_m"],
            "walk_oscillation_worst_torso_frame_m": tf["hand_height_oscillation_worst_m"],
            "walk_peak_to_peak_worst_m": max(w["hand_height_peak_to_peak_left_m"], w["hand_height_peak_to_peak_right_m"]),
            "walk_reduction_worst_vs_zero": out["reduction_worst_vs_zero"],
            "walk_reduction_worst_vs_torso_frame": out["reduction_worst_vs_torso_frame"],
            "walk_yaw_drift_radps": w["yaw_drift_radps"], "walk_speed_mps": w["path_speed_mps"],
            "walk_fall_rate": float(w["fell"])}  # fmt: skip


def payload(ctx: Context, seed: int) -> dict:
    """``scenario payload`` (4 kg on the left palm at 4 s): the worst hand's drop, with the
    delta and at a^h = 0."""
    from locomanip.scenarios import make, training

    out, _ = training.run(make("payload", delta=ctx.policies["delta"], duration_s=ctx.tier["payload_s"], seed=seed))
    return {"payload_hand_drop_worst_m": out["with_delta"]["hand_height_drop_worst_m"],
            "payload_hand_drop_zero_m": out["without_delta"]["hand_height_drop_worst_m"]}


def _cart(ctx: Context, seed: int, kind: str, grip: str) -> dict:
    """The drive with the delta (the a^h = 0 arm is not run)."""
    from locomanip.scenarios import make, training

    sc = make(kind, delta=ctx.policies["delta"], duration_s=ctx.tier["cart_s"], grip=grip, seed=seed)
    r = training.run_delta_arm(sc, "with_delta", True)
    trace = r.pop("trace")
    return {**r, **sc.measures(trace)}


def cart_push(ctx: Context, seed: int) -> dict:
    """``scenario cart_push`` with the slide grip (no vertical support), with the delta; the seed
    also draws the cart's mass and rolling resistance x U(0.9, 1.1)."""
    r = _cart(ctx, seed, "cart_push", "slide")
    return {"cart_push_displacement_10s_m": r["cart_displacement_10s_m"], "cart_push_fall_rate": float(r["fell"]),
            "cart_vertical_support_n": r.get("cart_vertical_support_n", float("nan")),
            "cart_vertical_support_p95_n": r.get("cart_vertical_support_p95_n", float("nan")),
            "cart_lateral_force_n": r.get("cart_grip_lateral_n", float("nan")),
            "cart_grip_torque_nm": r.get("cart_grip_torque_nm", float("nan")), "cart_hand_force_n": r["hand_force_n"]}  # fmt: skip


def cart_pull(ctx: Context, seed: int) -> dict:
    r = _cart(ctx, seed, "cart_pull", "slide")
    return {"cart_pull_displacement_10s_m": r["cart_displacement_10s_m"], "cart_pull_fall_rate": float(r["fell"]),
            "cart_pull_hand_force_n": r["hand_force_n"]}  # fmt: skip


def cart_push_weld(ctx: Context, seed: int) -> dict:
    """The push with the palms welded to the cart (which can carry the robot), beside."""
    r = _cart(ctx, seed, "cart_push", "weld")
    return {"cart_push_weld_displacement_10s_m": r["cart_displacement_10s_m"],
            "cart_push_weld_vertical_support_n": r.get("cart_vertical_support_n", float("nan"))}


def letters(ctx: Context, seed: int) -> dict:
    """``scenario letters`` on every letter (two at a time, standing under the lower policy):
    the worst hand's nearest-point RMS and time-aligned RMS over all of them."""
    from locomanip.scenarios import make, training

    rms, aligned = [], []
    for pair in ctx.letter_pairs():
        r, _ = training.run(make("letters", upper=ctx.policies["upper_precise"], lower=ctx.policies["lower"],
                                 trace_s=ctx.tier["letters_trace_s"], shapes=list(pair), seed=seed))  # fmt: skip
        rms.append(r["rms_worst_m"])
        aligned += [r["left_time_aligned_rms_m"], r["right_time_aligned_rms_m"]]
    return {"letters_rms_worst_m": float(np.max(rms)), "letters_time_aligned_worst_m": float(np.max(aligned))}


def squat(ctx: Context, seed: int) -> dict:
    """``scenario squat`` with the delta on ``lower_squat``, and each part's share of the torso
    drop: the posture prior alone (zero-shot on ``lower``), the squat lower policy alone."""
    from locomanip.scenarios import make, training
    from locomanip.scenarios.squat import squat_height_m

    d = ctx.tier["squat_s"]
    sc = make("squat", delta=ctx.policies["delta"], lower=ctx.policies["lower_squat"], duration_s=d, seed=seed)
    n = sc.measures(training.run_delta_arm(sc, "with_delta", True)["trace"])
    prior = training.lower_squat_alone(ctx.policies["lower"], d, squat_height_m, posture_stance=PRIOR_STANCE_RAD, seed=seed)
    trained = training.lower_squat_alone(ctx.policies["lower_squat"], d, squat_height_m, seed=seed)
    return {"squat_torso_drop_m": n["torso_drop_m"], "squat_hand_height_error_m": n["hand_height_error_m"],
            "squat_hand_height_error_worst_m": n["hand_height_error_worst_m"],
            "squat_prior_only_torso_drop_m": prior["torso_drop_m"],
            "squat_trained_lower_torso_drop_m": trained["torso_drop_m"]}  # fmt: skip


def sim2sim_walk(ctx: Context, seed: int) -> dict:
    """``deploy sim2sim scenario=walk`` with the delta -> upper -> lower chain exported to ONNX
    (the delta's own frozen policies), at 2 ms x 10; the seed draws the start and the pushes."""
    from locomanip.deploy.controller import Controller
    from locomanip.deploy.sim2sim import run_deploy
    from locomanip.export import as_onnx, frozen_chain

    if "onnx" not in ctx.cache:
        delta = ctx.policies["delta"]
        chain = frozen_chain(delta)
        d = ctx.scratch / "exported"
        ctx.cache["onnx"] = {"delta": as_onnx(delta, d), "lower": as_onnx(chain["lower"], d),
                             "upper": as_onnx(chain["upper"], d)}  # fmt: skip
    p = ctx.cache["onnx"]
    controller = Controller(lower=p["lower"], upper=p["upper"], delta=p["delta"])
    s, _ = run_deploy(controller, "walk", ctx.tier["sim2sim_s"], seed=seed)
    return {"sim2sim_walk_fall_rate": float(s["fell"]),
            "sim2sim_walk_oscillation_worst_m": s.get("hand_height_oscillation_worst_m", float("nan"))}


GROUPS = {"upper": upper, "lower": lower, "lower_dr": lower_dr, "walk": walk, "payload": payload,
          "cart_push": cart_push, "cart_pull": cart_pull, "cart_push_weld": cart_push_weld, "letters": letters,
          "squat": squat, "sim2sim_walk": sim2sim_walk}  # fmt: skip
# the policy roles each group reads (their sha256 goes into its rows)
ROLES = {"upper": ("upper",), "lower": ("lower",), "lower_dr": ("lower",), "walk": ("delta",), "payload": ("delta",),
         "cart_push": ("delta",), "cart_pull": ("delta",), "cart_push_weld": ("delta",),
         "letters": ("upper_precise", "lower"), "squat": ("delta", "lower_squat", "lower"), "sim2sim_walk": ("delta",)}  # fmt: skip
