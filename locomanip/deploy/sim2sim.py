"""Sim-to-sim: the deploy controller against a MuJoCo model that differs from training.

    python -m locomanip.deploy sim2sim scenario=walk|stand [lower=<ref>] [upper=<ref>]
                                       [delta=<ref>] [duration_s=20] [out=<dir>] [train_side=true]

What differs from training: the physics runs at dt 2 ms with 10 substeps per 50 Hz tick (training:
5 ms x 4), the PD gains and effort limits are the ones the controller commands each tick, there is
no randomisation, and the controller reads only what a robot provides (joint encoders, the IMU's
quaternion and gyro). ``lower`` / ``upper`` are checkpoints (exported here first) or ``.onnx``
files. ``train_side=true`` (default) also runs the same commands in the training env with the
torch policies, so each number has its training-side value beside it.

``delta=<ref>`` runs the whole delta -> upper -> lower chain: the hands' world-frame targets are
0.9 m high with zero roll and pitch (as ``python -m locomanip.scenario walk``), G^u_ref's x, y
and yaw their default-pose values; the lower policy defaults to the one the delta checkpoint
was trained with, and the training side is the delta stage's loop with the same commands. The
torso's world pose the controller needs comes from the simulator (a robot's state estimate).

Writes ``sim2sim.json`` (``duration_s``, ``fell``, ``lin_vel_error_mps`` and, for ``walk``,
``hand_height_oscillation_m``; ``training_side`` the same from the training env), a Rerun trace
and a PNG of torso and hand heights; the last line is ``run dir: <path>``.
"""

from __future__ import annotations

import copy
import json
import time
from pathlib import Path

import mujoco
import numpy as np

SCENARIOS = {"walk": (0.7, 0.0), "stand": (0.0, 0.0)}  # (v*_x m/s, w*_z rad/s)
SIM_DT_S, SUBSTEPS = 0.002, 10
TRANSIENT_S = 2.0  # start transient left out of the oscillation and error statistics
MIN_PELVIS_Z_M, MAX_TILT_COS = 0.4, 0.5  # the training fall rule


def _oscillation(h: np.ndarray) -> float:
    """Amplitude of a height trace: half the 5-95 % spread (robust to single spikes)."""
    if h.size < 2:
        return float("nan")
    lo, hi = np.percentile(h, [5, 95])
    return float((hi - lo) / 2)


def _summary(t, v_err, hand_z, fell, duration_s, scenario) -> dict:
    keep = t >= TRANSIENT_S
    out = {"duration_s": float(duration_s), "fell": bool(fell),
           "lin_vel_error_mps": float(np.mean(v_err[keep])) if keep.any() else float("nan")}  # fmt: skip
    if scenario == "walk":
        out["hand_height_oscillation_m"] = _oscillation(hand_z[keep].mean(axis=1)) if keep.any() else float("nan")
    return out


def _sim_model(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy (``build_model`` is cached: the training env shares its model)."""
    m = copy.copy(model)
    m.opt.timestep = SIM_DT_S
    return m


HAND_TARGET_W = (0.9, 0.0, 0.0)  # delta chain: d*_z [m], roll*, pitch* [rad], both hands


def run_deploy(controller, scenario: str, duration_s: float) -> tuple[dict, dict]:
    """The controller in a 2 ms x 10 MuJoCo; returns (summary, traces)."""
    from locomanip.deploy.controller import Commands, RobotState
    from locomanip.robot.model import build_model

    model = _sim_model(build_model("floating")[0])
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    actuated = [model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)]
    act_of_joint = np.array([actuated.index(j) for j in controller.joint_names])
    qadr = np.array([model.jnt_qposadr[model.joint(j).id] for j in controller.joint_names])
    dadr = np.array([model.jnt_dofadr[model.joint(j).id] for j in controller.joint_names])

    def sensor(name):
        s = model.sensor(name)
        return data.sensordata[s.adr[0] : s.adr[0] + s.dim[0]].copy()

    # hands held at their default-pose pose in the torso frame (reachable by construction)
    cmd = Commands(lin_vel_x=SCENARIOS[scenario][0], ang_vel_z=SCENARIOS[scenario][1],
                   hand_goal_pos_torso=np.stack([sensor("left_hand_pos_torso"), sensor("right_hand_pos_torso")]),
                   hand_goal_quat_torso=np.stack([sensor("left_hand_quat_torso"), sensor("right_hand_quat_torso")]))  # fmt: skip
    if controller.delta is not None:
        from locomanip.deploy.goals import yaw_of

        cmd.hand_ref_heading = np.concatenate([cmd.hand_goal_pos_torso[:, :2],
                                               yaw_of(cmd.hand_goal_quat_torso)[:, None]], -1).astype(np.float32)  # fmt: skip
        cmd.hand_target_w = np.array([HAND_TARGET_W] * 2, dtype=np.float32)
    controller.reset()
    ticks = round(duration_s * controller.rate_hz)
    tr = {k: [] for k in ("t", "torso_z", "hand_z", "v_x", "v_err", "tick_ms")}
    fell_at = None
    for k in range(ticks):
        state = RobotState(joint_pos=data.qpos[qadr].astype(np.float32), joint_vel=data.qvel[dadr].astype(np.float32),
                           imu_quat_wxyz=sensor("imu_quat_w").astype(np.float32),
                           imu_gyro=sensor("imu_ang_vel").astype(np.float32),
                           torso_pos_w=sensor("torso_pos_w").astype(np.float32),
                           torso_quat_w=sensor("torso_quat_w").astype(np.float32))  # fmt: skip
        t0 = time.perf_counter()
        jc = controller.step(state, cmd)
        tr["tick_ms"].append((time.perf_counter() - t0) * 1e3)
        # the commanded PD law: gains and limits from the controller, every tick
        model.actuator_gainprm[act_of_joint, 0] = jc.kp
        model.actuator_biasprm[act_of_joint, 1] = -jc.kp
        model.actuator_biasprm[act_of_joint, 2] = -jc.kd
        model.actuator_forcerange[act_of_joint, 0] = -jc.effort_limit
        model.actuator_forcerange[act_of_joint, 1] = jc.effort_limit
        data.ctrl[act_of_joint] = jc.q_des
        mujoco.mj_step(model, data, nstep=SUBSTEPS)
        quat = data.qpos[3:7]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat)
        v_b = rot.reshape(3, 3).T @ data.qvel[0:3]
        tr["t"].append((k + 1) / controller.rate_hz)
        tr["torso_z"].append(float(sensor("torso_pos_w")[2]))
        tr["hand_z"].append([float(sensor("left_hand_pos_w")[2]), float(sensor("right_hand_pos_w")[2])])
        tr["v_x"].append(float(v_b[0]))
        tr["v_err"].append(float(np.hypot(cmd.lin_vel_x - v_b[0], v_b[1])))
        up_z = rot.reshape(3, 3)[2, 2]
        if data.qpos[2] < MIN_PELVIS_Z_M or up_z < MAX_TILT_COS:
            fell_at = (k + 1) / controller.rate_hz
            break
    arr = {k: np.asarray(v) for k, v in tr.items()}
    summary = _summary(arr["t"], arr["v_err"], arr["hand_z"], fell_at is not None,
                       fell_at if fell_at is not None else duration_s, scenario)  # fmt: skip
    summary["tick_ms_p50"] = float(np.percentile(arr["tick_ms"], 50))
    summary["tick_ms_p99"] = float(np.percentile(arr["tick_ms"], 99))
    return summary, arr


def run_training_side(lower_ckpt: str, upper_ref: str, scenario: str, duration_s: float) -> dict:
    """The same commands in the training env (5 ms x 4, torch policies, no randomisation)."""
    import torch

    from locomanip.config import compose, to_typed
    from locomanip.envs import make_training_env
    from locomanip.mdp.math import quat_rotate_inv
    from locomanip.rl.policy import load_actor
    from locomanip.transforms import POLICY_OBS_KEY

    cfg = to_typed(compose(["stage=lower", "env.num_envs=1", f"stage.upper_policy={upper_ref}"]))
    cfg.stage.randomization.enabled = False
    cfg.stage.episode_length_s = duration_s + 1.0
    cfg.stage.force.enabled = True
    env = make_training_env(cfg, seed=0)
    base = env.base_env
    vx, wz = SCENARIOS[scenario]
    base.task.command("velocity").fixed = (torch.tensor([vx]), torch.tensor([wz]))
    fc = next(t for t in env.transform.transforms if hasattr(t, "rule"))
    fc.rule.fixed = (0.0, 1.0)
    goal = base.task.command("hand_goal")
    td = env.reset()
    s = base.state
    # hold the hands at their default-pose pose, as the deploy side does
    goal.pos[:] = s.hand_pos_torso()
    goal.quat[:] = s.hand_quat_torso()
    goal.period_steps = 10**9  # never resampled
    actor = load_actor(lower_ckpt)
    steps = round(duration_s / base.step_dt_s)
    t, v_err, hand_z = [], [], []
    fell_at = None
    with torch.no_grad():
        for k in range(steps):
            td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
            td = env.step(td)["next"]
            v_b = quat_rotate_inv(s.root_quat_w, s.root_lin_vel_w)[0]
            t.append((k + 1) * base.step_dt_s)
            v_err.append(float(torch.hypot(vx - v_b[0], v_b[1])))
            hand_z.append([float(s.sensor("left_hand_pos_w")[0, 2]), float(s.sensor("right_hand_pos_w")[0, 2])])
            if bool(td["terminated"][0]):
                fell_at = (k + 1) * base.step_dt_s
                break
    env.close()
    return _summary(np.asarray(t), np.asarray(v_err), np.asarray(hand_z), fell_at is not None,
                    fell_at if fell_at is not None else duration_s, scenario)  # fmt: skip


def run_training_side_delta(delta_ref: str, scenario: str, duration_s: float) -> dict:
    """The delta stage's loop with the commands of ``run_deploy`` (torch policies, 5 ms x 4)."""
    from locomanip.scenario import _run_delta_loop

    if HAND_TARGET_W != (0.9, 0.0, 0.0):  # _run_delta_loop's targets
        raise AssertionError("HAND_TARGET_W and the scenario loop disagree")
    r = _run_delta_loop(delta_ref, SCENARIOS[scenario][0], duration_s, True, hold_goal=True)
    tr = r["trace"]
    return _summary(tr["t"], tr["v_err"], tr["hand_z"], r["fell"], r["duration_s"], scenario)


def _plot(arr: dict, path: Path, scenario: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax[0].plot(arr["t"], arr["torso_z"], "k", label="torso")
    ax[0].plot(arr["t"], arr["hand_z"][:, 0], "b", label="left hand")
    ax[0].plot(arr["t"], arr["hand_z"][:, 1], "r", label="right hand")
    ax[0].set_ylabel("height, world [m]")
    ax[0].legend(loc="lower right")
    ax[1].plot(arr["t"], arr["v_x"], "k", label="v_x")
    ax[1].axhline(SCENARIOS[scenario][0], color="g", ls="--", label="v*_x")
    ax[1].set_ylabel("[m/s]")
    ax[1].set_xlabel("time [s]")
    ax[1].legend(loc="lower right")
    fig.suptitle(f"sim2sim {scenario} (2 ms x 10)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(args: dict) -> Path:
    from locomanip.deploy.controller import Controller
    from locomanip.log.rerun_log import RerunTrace

    allowed = {"scenario", "lower", "upper", "delta", "duration_s", "out", "train_side"}
    unknown = set(args) - allowed
    if unknown:
        raise ValueError(f"sim2sim: unknown keys {sorted(unknown)}; allowed: {sorted(allowed)}")
    scenario = args.get("scenario", "walk")
    if scenario not in SCENARIOS:
        raise ValueError(f"sim2sim: scenario={scenario!r}; allowed: {sorted(SCENARIOS)} "
                         "(cart_push needs the cart of the delta-command stage)")  # fmt: skip
    delta = args.get("delta")
    if delta is not None and "lower" not in args and not str(delta).endswith(".onnx"):
        from omegaconf import OmegaConf

        from locomanip.rl import checkpoint as ckpt_io

        args = {**args, "lower": OmegaConf.create(ckpt_io.load(delta)["config_yaml"]).stage.lower_policy}
    lower, upper = args.get("lower", "pretrained:lower"), args.get("upper", "pretrained:upper")
    duration_s = float(args.get("duration_s", 20.0))
    out = Path(args.get("out", f"runs/sim2sim/{scenario}_{time.strftime('%Y-%m-%d_%H-%M-%S')}"))
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for name, ref in (("lower", lower), ("upper", upper), ("delta", delta)):
        if ref is None:
            paths[name] = None
        elif str(ref).endswith(".onnx"):
            paths[name] = ref
        else:
            from locomanip.export import export

            paths[name] = str(export(ref, out / "exported")[0])
    controller = Controller(lower=paths["lower"], upper=paths["upper"], delta=paths["delta"])
    summary, arr = run_deploy(controller, scenario, duration_s)
    result = {"scenario": scenario, "physics": {"dt_s": SIM_DT_S, "substeps": SUBSTEPS}, "lower": str(lower),
              "upper": str(upper), "delta": None if delta is None else str(delta), **summary}  # fmt: skip
    if str(args.get("train_side", "true")).lower() == "true":
        if delta is not None and not str(delta).endswith(".onnx"):
            result["training_side"] = run_training_side_delta(delta, scenario, duration_s)
        elif delta is None and not str(lower).endswith(".onnx"):
            result["training_side"] = run_training_side(lower, upper, scenario, duration_s)
    (out / "sim2sim.json").write_text(json.dumps(result, indent=2))
    trace = RerunTrace(out / "sim2sim.rrd", recording=f"sim2sim-{scenario}")
    for i in range(0, len(arr["t"]), 2):
        trace.log(i, float(arr["t"][i]), {"torso/height_m": float(arr["torso_z"][i]),
                                          "hands/left_height_m": float(arr["hand_z"][i, 0]),
                                          "hands/right_height_m": float(arr["hand_z"][i, 1]),
                                          "base/v_x_mps": float(arr["v_x"][i]),
                                          "command/v_x_mps": SCENARIOS[scenario][0]}, {})  # fmt: skip
    trace.close()
    _plot(arr, out / "sim2sim.png", scenario)
    keys = ("duration_s", "fell", "lin_vel_error_mps", "hand_height_oscillation_m", "tick_ms_p50", "tick_ms_p99")
    print("sim2sim " + scenario + ": " + ", ".join(f"{k}={result[k]}" for k in keys if k in result))
    if "training_side" in result:
        print("training side: " + ", ".join(f"{k}={v}" for k, v in result["training_side"].items()))
    print(f"run dir: {out}")
    return out
