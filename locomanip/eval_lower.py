"""``python -m locomanip.eval stage=lower``: velocity tracking and falls on a fixed command grid.

The grid (issue 9): v*_x in {0, 0.5, 1.0} m/s x w*_z in {0, +1, -1} rad/s x f* in {0, 20, 40} N
(pushing: the reaction acts backwards along the heading). Each cell runs
``eval.episodes_per_cell`` episodes of ``eval.episode_s`` on the nominal model (no
randomisation), all cells of one force level in parallel, deterministic policy (its mean).
Per episode: the mean over its steps before any fall of ||(v*_x, 0) - v_xy|| (base frame) and of
|w*_z - w_z|, and whether it fell. Cells, force levels and the total average these.
"""

from __future__ import annotations

import copy
import itertools

import torch

from locomanip.envs import make_training_env
from locomanip.mdp.math import quat_rotate_inv
from locomanip.robot import g1
from locomanip.transforms import POLICY_OBS_KEY

VX, WZ, FORCES = (0.0, 0.5, 1.0), (0.0, 1.0, -1.0), (0.0, 20.0, 40.0)


def _metrics(lin, ang, fell) -> dict:
    return {"lin_vel_error_mps": float(lin.mean()), "ang_vel_error_radps": float(ang.mean()),
            "fall_rate": float(fell.float().mean())}  # fmt: skip


@torch.no_grad()
def evaluate_lower(cfg, ckpt: dict, run_dir) -> dict:
    from locomanip.log.rerun_log import RerunTrace
    from locomanip.rl.policy import load_actor

    ev = cfg.eval
    cells = list(itertools.product(VX, WZ))
    per = ev.episodes_per_cell
    step_dt = cfg.env.decimation * g1.PHYSICS_DT_S
    steps = max(1, round(ev.episode_s / step_dt))
    cfg = copy.deepcopy(cfg)
    cfg.env.num_envs = len(cells) * per
    cfg.env.nan_actions = "reset"
    cfg.stage.randomization.enabled = ev.randomization
    cfg.stage.episode_length_s = (steps + 1) * step_dt  # no time-out inside the episode
    cfg.stage.velocity.period_s = cfg.stage.episode_length_s * 10  # pinned anyway
    actor = load_actor(ckpt)
    vx = torch.tensor([c[0] for c in cells]).repeat_interleave(per)
    wz = torch.tensor([c[1] for c in cells]).repeat_interleave(per)
    out_cells, by_force, totals = [], {}, []
    trace = RerunTrace(run_dir / "eval.rrd", recording="eval-lower")
    t_offset = 0
    for force in FORCES:
        env = make_training_env(cfg, seed=ev.seed)
        base = env.base_env
        base.task.command("velocity").fixed = (vx, wz)
        fc = next(t for t in env.transform.transforms if hasattr(t, "rule"))
        fc.rule.fixed = (force, 1.0)
        td = env.reset()
        lin_sum, ang_sum = torch.zeros(cfg.env.num_envs), torch.zeros(cfg.env.num_envs)
        alive_steps = torch.zeros(cfg.env.num_envs)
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
            fell |= td["terminated"].reshape(-1)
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
        for i, (cx, cw) in enumerate(cells):
            sl = slice(i * per, (i + 1) * per)
            out_cells.append({"vx": cx, "wz": cw, "force_n": force, **_metrics(lin_mean[sl], ang_mean[sl], fell[sl])})
        by_force[f"{force:g}"] = _metrics(lin_mean, ang_mean, fell)
        totals.append((lin_mean, ang_mean, fell))
        env.close()
    trace.close()
    lin, ang, fell = (torch.cat(x) for x in zip(*totals))
    return {
        "total": _metrics(lin, ang, fell), "by_force_n": by_force, "cells": out_cells,
        "episodes_per_cell": per, "episode_s": ev.episode_s, "randomization": ev.randomization,
        "trained_env_steps": ckpt["env_steps"], "curriculum_fmax_n": ckpt.get("curriculum_fmax_n"),
    }  # fmt: skip
