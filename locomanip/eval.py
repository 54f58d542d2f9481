"""Evaluate an upper-body policy on a fixed held-out goal set.

    python -m locomanip.eval stage=upper checkpoint=<run dir | .pt | pretrained:upper> [eval.num_goals=1000]

Goals: ``eval.num_goals`` goals from Alg. 1 with the fixed seed ``eval.seed`` (the same set on
every call), one per env, all evaluated in parallel on the nominal model (no randomisation
unless ``eval.randomization=true``). Each env starts at the default pose with its goal; after
``eval.settle_s`` the errors are averaged over the next ``eval.measure_s`` (the hand has
settled), then over goals and hands. Writes ``eval.json`` and a Rerun trace (env 0 over time,
plus every goal against its reached pose) into ``runs/eval/<time>_<stage>/``; the last printed
line is ``run dir: <path>``.
"""

from __future__ import annotations

import copy
import json
import sys
import time
from datetime import datetime
from pathlib import Path

import torch
from omegaconf import OmegaConf
from tensordict import TensorDict

from locomanip.config import compose, to_typed
from locomanip.config.schema import Config, PPOConfig, stage_schemas
from locomanip.envs import make_env_from_config
from locomanip.rl import checkpoint as ckpt_io
from locomanip.rl.policy import check_obs_dims, load_actor
from locomanip.rl.ppo import concat_obs
from locomanip.robot import g1



def config_from_checkpoint(ckpt: dict, base: Config) -> Config:
    """The training run's stage and algo config (so observations and networks match), with
    this command's env, eval and logger settings."""
    from locomanip.stages import upgrade_config

    saved = OmegaConf.create(ckpt["config_yaml"])
    name = saved.stage.name
    stage = upgrade_config(name, OmegaConf.to_container(saved.stage))  # older layouts too
    cfg = copy.deepcopy(base)
    cfg.stage = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(stage_schemas()[name]), stage))
    cfg.algo = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(PPOConfig), saved.algo))
    return cfg


def _upper_eval_env(cfg: Config):
    """The eval env (one pinned held-out goal per env) and its step counts."""
    ev = cfg.eval
    cfg = copy.deepcopy(cfg)
    cfg.env.num_envs = ev.num_goals
    cfg.env.nan_actions = "reset"
    cfg.stage.randomization.enabled = ev.randomization
    cfg.stage.workspace.collision_free = True  # the held-out set is collision-free for every run
    step_dt = cfg.env.decimation * g1.PHYSICS_DT_S
    settle_steps, measure_steps = round(ev.settle_s / step_dt), max(1, round(ev.measure_s / step_dt))
    cfg.stage.episode_length_s = (settle_steps + measure_steps + 1) * step_dt  # no time-out inside
    cfg.stage.goal_period_s = cfg.stage.episode_length_s * 10  # goals are pinned anyway
    env = make_env_from_config(cfg, seed=ev.seed)
    command = env.task.command("hand_goal")
    goals = command.sampler.sample(ev.num_goals, torch.Generator().manual_seed(ev.seed))
    command.set_fixed_goals(goals)
    return cfg, env, goals, settle_steps, measure_steps, step_dt


@torch.no_grad()
def oracle_upper(cfg: Config) -> dict:
    """The floor of the task on the same goals: the PD targets set straight to the goal's own
    joints q* (no policy, no randomisation unless eval.randomization), measured exactly as a
    policy is. What is left is the PD law's steady-state error under gravity."""
    cfg, env, goals, settle_steps, measure_steps, _ = _upper_eval_env(cfg)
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
def evaluate_upper(cfg: Config, ckpt: dict, run_dir: Path) -> dict:
    from locomanip.log.rerun_log import RerunTrace

    ev = cfg.eval
    cfg, env, goals, settle_steps, measure_steps, step_dt = _upper_eval_env(cfg)
    actor = load_actor(ckpt)
    check_obs_dims(actor, env.observation_spec)
    policy, keys = actor.net, actor.obs_keys
    td = env.reset()
    trace = RerunTrace(run_dir / "eval.rrd", recording=f"eval-{cfg.stage.name}")
    pos_sum, ori_sum = torch.zeros(ev.num_goals, 2), torch.zeros(ev.num_goals, 2)
    for step in range(settle_steps + measure_steps):
        loc, _ = policy(concat_obs(td, keys))
        td["action"] = loc
        td = env.step(td)["next"]
        if step >= settle_steps:
            pos_err, ori_err = env.task.command("hand_goal").tracking_errors()
            pos_sum += pos_err
            ori_sum += ori_err
        scalars, points = env.task.trace(0)
        trace.log(step, step * step_dt, scalars, points)
    pos, ori = pos_sum / measure_steps, ori_sum / measure_steps  # [goals, hand]
    floor = oracle_upper(cfg)
    reached = env.state.hand_pos_torso()
    trace.log(settle_steps + measure_steps, (settle_steps + measure_steps) * step_dt, {},
              {"all_goals/goal_torso": goals.pos_torso.reshape(-1, 3).numpy(),
               "all_goals/reached_torso": reached.reshape(-1, 3).numpy()})  # fmt: skip
    trace.close()
    return {
        "position_error_m": float(pos.mean()),
        "orientation_error_rad": float(ori.mean()),
        "left": {"position_error_m": float(pos[:, 0].mean()), "orientation_error_rad": float(ori[:, 0].mean())},
        "right": {"position_error_m": float(pos[:, 1].mean()), "orientation_error_rad": float(ori[:, 1].mean())},
        "position_error_m_median": float(pos.median()),
        "orientation_error_rad_median": float(ori.median()),
        "num_goals": ev.num_goals,
        "goal_seed": ev.seed,
        "settle_s": ev.settle_s,
        "measure_s": ev.measure_s,
        "randomization": ev.randomization,
        "sim_unstable": env.counters["sim_unstable"],
        **floor,
    }


def main(argv: list[str] | None = None) -> dict:
    overrides = sys.argv[1:] if argv is None else argv
    base = to_typed(compose(overrides))
    from locomanip.stages import STAGES, evaluator

    evaluate = evaluator(base.stage.name)
    if evaluate is None:
        allowed = [s for s in STAGES if evaluator(s) is not None]
        raise ValueError(f"eval: stage={base.stage.name!r} has no evaluation; allowed: {allowed}")
    if not base.checkpoint:
        raise SystemExit("eval: checkpoint=<run dir | .pt | pretrained:upper> is required")
    ckpt = ckpt_io.load(base.checkpoint)
    if ckpt["stage"] != base.stage.name:
        raise ckpt_io.CheckpointError(
            f"checkpoint {ckpt['path']!r} is of stage {ckpt['stage']!r}, not stage={base.stage.name!r}"
        )
    cfg = config_from_checkpoint(ckpt, base)
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    run_dir = Path(base.run_dir) if base.run_dir else Path("runs") / "eval" / f"{stamp}_{cfg.stage.name}"
    run_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    result = evaluate(cfg, ckpt, run_dir)
    result.update({"checkpoint": ckpt["path"], "ablation": ckpt.get("ablation"), "iteration": ckpt["iteration"],
                   "trained_env_steps": ckpt["env_steps"], "schedule_phase": ckpt_io.schedule_phase(ckpt),
                   "eval_wall_s": time.perf_counter() - t0})  # fmt: skip
    (run_dir / "eval.json").write_text(json.dumps(result, indent=2))
    print(summary(cfg.stage.name, result))
    print(f"run dir: {run_dir}")
    return result


def summary(stage: str, r: dict) -> str:
    """The one line an eval prints above ``run dir:``."""
    if stage == "upper":
        return (
            f"position error {r['position_error_m']:.4f} m  orientation error {r['orientation_error_rad']:.4f} rad  "
            f"({r['num_goals']} goals; oracle floor {r['oracle_position_error_m']:.4f} m / "
            f"{r['oracle_orientation_error_rad']:.4f} rad; {r['trained_env_steps']:,} env steps, phase {r['schedule_phase']})"
        )
    if stage == "lower":
        parts = [f"f*={f} N: lin {m['lin_vel_error_mps']:.3f} m/s ang {m['ang_vel_error_radps']:.3f} rad/s "
                 f"falls {m['fall_rate']:.1%}" for f, m in r["by_force_n"].items()]  # fmt: skip
        return "; ".join(parts) + f"  ({r['trained_env_steps']:,} env steps, f_max {r['curriculum_fmax_n']})"
    return json.dumps(r)


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.eval")
