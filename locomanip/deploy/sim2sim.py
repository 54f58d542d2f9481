"""Sim-to-sim: the deploy controller against a MuJoCo model that differs from training.

    python -m locomanip.deploy sim2sim scenario=walk|stand|squat|cart_push|cart_pull [lower=<ref>] [upper=<ref>]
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

``cart_push`` / ``cart_pull`` (need ``delta``): the ``cart`` model variant at 2 ms x 10, the
palms welded to the cart at 2 s, the commands of ``python -m locomanip.scenario cart_push``
(the paper's control-signal figure) and its numbers (cart displacement, speed, hand force,
hand-height error, falls), with that scenario's delta run as the training side.

``squat`` (needs ``delta`` and a height-commanded ``lower``, default ``pretrained:lower_squat``):
h* lowers by 10 cm as in ``python -m locomanip.scenario squat``, with its ``torso_drop_m`` and
``hand_height_error_m``; the controller moves the default pose by the lower policy's posture.

``transport=dds`` (every scenario; the cart needs delta) runs the same scenario a second time over DDS: the MuJoCo
bridge and the robot controller as two processes on an isolated loopback domain
(``run_dds``, ``deploy/robot``), with ``latency_ms``, ``drop`` and ``noise`` for the bridge and
``torso`` (estimate | sim) for the controller; its measures go under ``dds`` in the JSON,
beside the in-process ones.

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

from locomanip.deploy.physics import base_velocity_and_fall
from locomanip.log.run_dir import output_dir
from locomanip.scenarios.measures import amplitude

SCENARIOS = ("walk", "stand", "squat")  # scenario objects of locomanip/scenarios (their commands)
CART_SCENARIOS = ("cart_push", "cart_pull")


def commanded_velocity(scenario: str) -> tuple[float, float]:
    """(v*_x m/s, w*_z rad/s) of ``scenario`` (constant for walk, stand and squat)."""
    from locomanip.scenarios import make

    c = make(scenario, delta=None).commands(0.0)
    return c.lin_vel_x_mps, c.ang_vel_z_radps
SIM_DT_S, SUBSTEPS = 0.002, 10
TRANSIENT_S = 2.0  # start transient left out of the oscillation and error statistics


def _summary(t, v_err, hand_z, fell, duration_s, scenario) -> dict:
    keep = t >= TRANSIENT_S
    out = {"duration_s": float(duration_s), "fell": bool(fell),
           "lin_vel_error_mps": float(np.mean(v_err[keep])) if keep.any() else float("nan")}  # fmt: skip
    if scenario == "walk":
        out["hand_height_oscillation_m"] = amplitude(hand_z[keep].mean(axis=1)) if keep.any() else float("nan")
    return out


def _sim_model(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy (``build_model`` is cached: the training env shares its model)."""
    m = copy.copy(model)
    m.opt.timestep = SIM_DT_S
    return m


class StartAndPushes:
    """What a seed > 0 changes in sim-to-sim, Table III's floating-base terms drawn from it: the
    joints start at the default pose x U(0.5, 1.5) per joint, the root at an xy velocity and yaw
    rate ~ U(-0.5, 0.5), and every U(10, 15) s the root's xy velocity is set to U(-1, 1) m/s
    (the training env's ``InitialJointScale``, ``RootVelocityReset`` and ``PushRobot``)."""

    JOINT_SCALE, ROOT_VELOCITY, PUSH_INTERVAL_S, PUSH_VELOCITY = (0.5, 1.5), (-0.5, 0.5), (10.0, 15.0), (-1.0, 1.0)

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng([seed, 0x5125])
        self.next_push_s = float(self.rng.uniform(*self.PUSH_INTERVAL_S))
        self.pushes = 0

    def start(self, robot: "_Robot") -> None:
        d = robot.data
        d.qpos[robot.qadr] = d.qpos[robot.qadr] * self.rng.uniform(*self.JOINT_SCALE, size=len(robot.qadr))
        v = self.rng.uniform(*self.ROOT_VELOCITY, size=3)
        d.qvel[robot.root_v + 0], d.qvel[robot.root_v + 1], d.qvel[robot.root_v + 5] = v
        mujoco.mj_forward(robot.model, d)

    def tick(self, robot: "_Robot", dt_s: float) -> None:
        self.next_push_s -= dt_s
        if self.next_push_s <= 0.0:
            robot.data.qvel[robot.root_v : robot.root_v + 2] = self.rng.uniform(*self.PUSH_VELOCITY, size=2)
            self.next_push_s = float(self.rng.uniform(*self.PUSH_INTERVAL_S))
            self.pushes += 1


class _Robot:
    """The 2 ms x 10 MuJoCo robot the controller drives: what it reads (a ``RobotState``:
    encoders, IMU sensors, the torso pose a state estimate gives) and how a ``JointCommand``
    reaches the actuators (PD gains and limits written every tick)."""

    def __init__(self, controller, variant: str = "floating") -> None:
        from locomanip.robot.model import build_model

        self.model = model = _sim_model(build_model(variant)[0])
        self.data = data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, 0)
        mujoco.mj_forward(model, data)
        actuated = [model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)]
        self.act = np.array([actuated.index(j) for j in controller.joint_names])
        self.qadr = np.array([model.jnt_qposadr[model.joint(j).id] for j in controller.joint_names])
        self.dadr = np.array([model.jnt_dofadr[model.joint(j).id] for j in controller.joint_names])
        # the free joint comes first in every variant (the cart's joints are added after it)
        self.root_q, self.root_v = model.jnt_qposadr[0], model.jnt_dofadr[0]

    def sensor(self, name):
        s = self.model.sensor(name)
        return self.data.sensordata[s.adr[0] : s.adr[0] + s.dim[0]].copy()

    def state(self):
        from locomanip.deploy.controller import RobotState

        f32 = np.float32
        return RobotState(joint_pos=self.data.qpos[self.qadr].astype(f32), joint_vel=self.data.qvel[self.dadr].astype(f32),
                          imu_quat_wxyz=self.sensor("imu_quat_w").astype(f32), imu_gyro=self.sensor("imu_ang_vel").astype(f32),
                          torso_pos_w=self.sensor("torso_pos_w").astype(f32),
                          torso_quat_w=self.sensor("torso_quat_w").astype(f32),
                          # the palms in the torso frame: on a robot, forward kinematics of the encoders
                          hand_pos_torso=np.stack([self.sensor(f"{h}_hand_pos_torso") for h in ("left", "right")]).astype(f32),
                          hand_quat_torso=np.stack([self.sensor(f"{h}_hand_quat_torso") for h in ("left", "right")]).astype(f32))  # fmt: skip

    def apply(self, jc) -> None:
        m, a = self.model, self.act
        m.actuator_gainprm[a, 0] = jc.kp
        m.actuator_biasprm[a, 1] = -jc.kp
        m.actuator_biasprm[a, 2] = -jc.kd
        m.actuator_forcerange[a, 0] = -jc.effort_limit
        m.actuator_forcerange[a, 1] = jc.effort_limit
        self.data.ctrl[a] = jc.q_des
        mujoco.mj_step(m, self.data, nstep=SUBSTEPS)

    def tick(self, controller, cmd, tr: dict, t_s: float):
        """One 50 Hz tick: the controller on the robot's state, the physics, the common traces
        (time, torso and hand heights, v_x, tick latency); returns (base velocity, fell)."""
        state = self.state()
        t0 = time.perf_counter()
        jc = controller.step(state, cmd)
        tr["tick_ms"].append((time.perf_counter() - t0) * 1e3)
        tr.setdefault("damped", []).append(not jc.status.ok)  # a tick the safety checks refused
        self.apply(jc)
        v_b, fell = self.base()
        tr["t"].append(t_s)
        tr["torso_z"].append(float(self.sensor("torso_pos_w")[2]))
        tr["hand_z"].append([float(self.sensor("left_hand_pos_w")[2]), float(self.sensor("right_hand_pos_w")[2])])
        tr["v_x"].append(float(v_b[0]))
        self.record_3d(controller, cmd, tr)
        return v_b, fell

    def record_3d(self, controller, cmd, tr: dict) -> None:
        """What the Rerun scene shows of a tick (``log/robot3d.record_frame``): every body's pose,
        the hand goals the joint policies read, f*."""
        from locomanip.log.robot3d import record_frame

        goal = controller.last_hand_goal_torso
        if goal is None:
            goal = (cmd.hand_goal_pos_torso, cmd.hand_goal_quat_torso)
        hands = np.stack([self.sensor(f"{h}_hand_pos_w") for h in ("left", "right")])
        record_frame(tr, self.data.xpos, self.data.xquat, self.sensor("torso_pos_w"), self.sensor("torso_quat_w"), hands,
                     goal, float(cmd.force_n) * float(cmd.force_sign))  # fmt: skip

    def base(self):
        """(base-frame linear velocity [3], whether the fall rule holds)."""
        return base_velocity_and_fall(self.data, self.root_q, self.root_v)

    def hold_commands(self, controller, vx: float, wz: float, hand_height_m: float | None = None):
        """Commands that hold the hands at their default-pose pose (torso frame), or with a
        delta policy at ``hand_height_m`` (default: the training-side scenario's) with zero
        roll and pitch (x, y, yaw as at the start)."""
        from locomanip.deploy.controller import Commands
        from locomanip.scenarios.base import HAND_HEIGHT_M

        s = self.sensor
        cmd = Commands(lin_vel_x=vx, ang_vel_z=wz,
                       hand_goal_pos_torso=np.stack([s("left_hand_pos_torso"), s("right_hand_pos_torso")]),
                       hand_goal_quat_torso=np.stack([s("left_hand_quat_torso"), s("right_hand_quat_torso")]))  # fmt: skip
        if controller.delta is not None:
            from locomanip.deploy.goals import yaw_of

            cmd.hand_ref_heading = np.concatenate([cmd.hand_goal_pos_torso[:, :2],
                                                   yaw_of(cmd.hand_goal_quat_torso)[:, None]], -1).astype(np.float32)  # fmt: skip
            h = HAND_HEIGHT_M if hand_height_m is None else hand_height_m
            cmd.hand_target_w = np.array([(h, 0.0, 0.0)] * 2, dtype=np.float32)
        return cmd


def _tick_stats(summary: dict, arr: dict) -> dict:
    summary["tick_ms_p50"] = float(np.percentile(arr["tick_ms"], 50))
    summary["tick_ms_p99"] = float(np.percentile(arr["tick_ms"], 99))
    summary["damped_ticks"] = int(np.sum(arr.get("damped", 0)))  # ticks the controller refused (deploy/safety.py)
    return summary


def run_deploy(controller, scenario: str, duration_s: float, seed: int = 0) -> tuple[dict, dict]:
    """The controller in a 2 ms x 10 MuJoCo under the scenario object ``scenario``'s schedule
    (``locomanip/scenarios``: walk, stand, squat); returns (summary, traces). ``seed`` > 0: the
    start and the pushes of ``StartAndPushes`` (after the hands' goals are read at the default
    pose)."""
    from locomanip.scenarios import make
    from locomanip.scenarios.squat import squat_numbers

    sc = make(scenario, delta=None, lower=None, duration_s=duration_s)
    c0 = sc.commands(0.0)
    robot = _Robot(controller)
    cmd = robot.hold_commands(controller, c0.lin_vel_x_mps, c0.ang_vel_z_radps)
    disturb = StartAndPushes(seed) if seed > 0 else None
    if disturb is not None:
        disturb.start(robot)
    controller.reset()
    ticks = round(duration_s * controller.rate_hz)
    tr = {k: [] for k in ("t", "torso_z", "hand_z", "v_x", "v_err", "tick_ms")}
    fell_at = None
    if scenario == "squat" and controller.lower.posture is None and "height_command" not in [
            e["key"] for e in controller.lower.layout]:  # fmt: skip
        raise ValueError("sim2sim squat: the lower policy has no height command (experiment=lower_squat)")
    for k in range(ticks):
        c = sc.commands((k + 1) / controller.rate_hz)  # the tick's end, as the training-side loop reads it
        if c.pelvis_height_m is not None:
            cmd.height_m = c.pelvis_height_m
        if disturb is not None:
            disturb.tick(robot, 1 / controller.rate_hz)
        v_b, fell = robot.tick(controller, cmd, tr, (k + 1) / controller.rate_hz)
        tr["v_err"].append(float(np.hypot(cmd.lin_vel_x - v_b[0], v_b[1])))
        if fell:
            fell_at = (k + 1) / controller.rate_hz
            break
    arr = {k: np.asarray(v) for k, v in tr.items()}
    summary = _summary(arr["t"], arr["v_err"], arr["hand_z"], fell_at is not None,
                       fell_at if fell_at is not None else duration_s, scenario)  # fmt: skip
    if scenario == "squat":
        summary.update(squat_numbers(arr["t"], arr["torso_z"], arr["hand_z"]))
    if scenario == "walk" and len(arr["t"]):
        from locomanip.scenarios import measures

        summary.update(measures.per_hand_oscillation(arr["t"], arr["hand_z"], TRANSIENT_S))
    summary["seed"], summary["pushes"] = seed, disturb.pushes if disturb is not None else 0
    return _tick_stats(summary, arr), arr


def run_deploy_cart(controller, kind: str, duration_s: float, grip: str = "slide") -> tuple[dict, dict]:
    """``cart_push`` / ``cart_pull`` with the controller: the cart scenario object's grasp and
    commands (``locomanip/scenarios/cart.py``) on its grip's model variant at 2 ms x 10, the
    force on the robot from the cart only, its measures (``drive_measures``)."""
    from locomanip.robot import cart
    from locomanip.scenarios import make
    from locomanip.scenarios.cart import drive_measures

    if controller.delta is None:
        raise ValueError(f"sim2sim {kind}: needs delta=<ref> (the hands hold the bar at {cart.BAR_HEIGHT_M} m "
                         "in the world frame, as the training-side scenario)")  # fmt: skip
    if grip not in cart.GRIPS:
        raise ValueError(f"sim2sim {kind}: grip={grip!r}; allowed: {list(cart.GRIPS)}")
    sc = make(kind, delta=None, grip=grip, duration_s=duration_s)
    robot = _Robot(controller, sc.variant)
    m, d = robot.model, robot.data
    jx, dx = m.joint("cart_x").qposadr[0], m.joint("cart_x").dofadr[0]
    cmd = robot.hold_commands(controller, 0.0, 0.0, cart.BAR_HEIGHT_M)
    cmd.force_sign = sc.commands(0.0).force_sign
    controller.reset()
    ticks = round(duration_s * controller.rate_hz)
    tr = {k: [] for k in ("t", "torso_z", "hand_z", "v_x", "cart_x", "cart_v", "hand_force", "tick_ms", "grip_force_w",
                          "grip_torque")}  # fmt: skip
    fell, dt = False, 1 / controller.rate_hz
    sc.start()
    for k in range(ticks):
        t = k * dt
        for e in sc.events(t, dt):  # the grasp
            hand_z = float(np.mean([robot.sensor(f"{h}_hand_pos_w")[2] for h in ("left", "right")]))
            cart.grasp(m, d)
            sc.observe(t, {"event": e.name, "cart_x_m": float(d.qpos[jx]), "hand_z_m": hand_z})
        c = sc.commands(t)
        cmd.lin_vel_x, cmd.force_n = c.lin_vel_x_mps, c.force_n
        _, fell = robot.tick(controller, cmd, tr, t + dt)
        qv, acc = float(d.qvel[dx]), float(d.qacc[dx])
        sc.observe(t, {"cart_v_mps": qv})
        tr["cart_x"].append(float(d.qpos[jx]))
        tr["cart_v"].append(qv)
        tr["hand_force"].append(sc.push_n(acc, qv) if sc.grasped else 0.0)
        f_grip, tau_grip = cart.grip_wrench(m, d.cfrc_ext, d.subtree_com, d.site_xpos)
        tr["grip_force_w"].append(f_grip.tolist())
        tr["grip_torque"].append(tau_grip.tolist())
        if fell:
            break
    arr = {k: np.asarray(v) for k, v in tr.items()}
    t = arr["t"]
    summary = {"duration_s": float(t[-1]) if t.size else 0.0, "fell": bool(fell),
               **drive_measures(t, arr["cart_x"], arr["cart_v"], arr["hand_force"], arr["hand_z"], arr["grip_force_w"],
                                arr["grip_torque"], sc.x0, sc.moving_since),
               "grasped": sc.grasped, "grip": grip}  # fmt: skip
    return _tick_stats(summary, arr), arr


def run_training_side(lower_ckpt: str, upper_ref: str, scenario: str, duration_s: float) -> dict:
    """The same commands in the training env (5 ms x 4, torch policies, no randomisation)."""
    import torch

    from locomanip.factory import compose, make_training_env, to_typed
    from locomanip.mdp.math import quat_rotate_inv
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.rl.checkpoint import config_from_checkpoint
    from locomanip.rl.policy import load_actor
    from locomanip.transforms import POLICY_OBS_KEY

    # the checkpoint's own stage config: its observations (a gait clock), its arm filter
    ckpt = ckpt_io.load(lower_ckpt)  # once: its config and its actor
    cfg = config_from_checkpoint(ckpt, to_typed(compose(["stage=lower", "env.num_envs=1"])))
    cfg.stage.upper_policy = upper_ref
    cfg.stage.upper_ramp_iterations = cfg.stage.disturbance_ramp_iterations = 0  # trained to the end
    cfg.stage.randomization.enabled = False
    cfg.stage.episode_length_s = duration_s + 1.0
    cfg.stage.force.enabled = True
    env = make_training_env(cfg, seed=0)
    base = env.base_env
    vx, wz = commanded_velocity(scenario)
    base.task.command("velocity").fixed = (torch.tensor([vx]), torch.tensor([wz]))
    from locomanip.transforms.force_command import find_force_command

    find_force_command(env).pin(0.0, 1.0)
    goal = base.task.command("hand_goal")
    td = env.reset()
    s = base.state
    # hold the hands at their default-pose pose, as the deploy side does
    goal.pos[:] = s.hand_pos_torso()
    goal.quat[:] = s.hand_quat_torso()
    goal.period_steps = 10**9  # never resampled
    actor = load_actor(ckpt)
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


def run_training_side_delta(delta_ref: str, scenario: str, duration_s: float, lower: str | None = None) -> dict:
    """The delta stage's loop under the same scenario object as ``run_deploy`` (torch policies,
    5 ms x 4), with the delta."""
    from locomanip.scenarios import make
    from locomanip.scenarios.squat import squat_numbers
    from locomanip.scenarios.training import run_delta_arm

    r = run_delta_arm(make(scenario, delta=delta_ref, lower=lower, duration_s=duration_s), "with_delta", True)
    tr = r["trace"]
    out = _summary(tr["t"], tr["v_err"], tr["hand_z"], r["fell"], r["duration_s"], scenario)
    return {**out, **squat_numbers(tr["t"], tr["torso_z"], tr["hand_z"])} if scenario == "squat" else out


DDS_RAMP_S, DDS_HOLD_S = 1.0, 1.0  # the robot controller's ramp and hold before it runs


def run_dds(paths: dict, scenario: str, duration_s: float, out: Path, bridge_opts: dict | None = None,
            torso: str = "estimate", grip: str = "slide", stale_periods: float | None = None) -> dict:  # fmt: skip
    """The same scenario over DDS: the MuJoCo bridge and the robot controller as two processes
    on an isolated loopback domain (``deploy/robot``), the controller's state machine going
    wait -> ramp -> hold -> run. The measures are those of ``run_deploy``, taken on the bridge's
    log from the moment the controller began to run. ``paths``: the ONNX files (lower, upper,
    delta); ``bridge_opts``: latency_ms, drop, noise, ...; ``torso``: what the controller reads
    as the torso's pose (``estimate``: the encoders' kinematics; ``sim``: the simulator's);
    ``stale_periods``: the controller's stale-state limit (None: the robot's default, 2 periods;
    a loaded machine can delay the bridge's state past 2 and damp a run that is otherwise fine)."""
    import os
    import subprocess
    import sys

    if scenario not in SCENARIOS and scenario not in CART_SCENARIOS:
        raise ValueError(f"sim2sim transport=dds: scenario={scenario!r}; allowed: {list(SCENARIOS + CART_SCENARIOS)}")
    domain = 100 + os.getpid() % 100  # one domain per run: two runs at once do not hear each other
    lead = DDS_RAMP_S + DDS_HOLD_S + 1.0
    robot_extra = [] if stale_periods is None else [f"stale_periods={stale_periods:g}"]
    if scenario in CART_SCENARIOS:  # the cart scene; the palms take the bar 2 s into the run, as in process
        from locomanip.robot import cart
        from locomanip.scenarios.cart import GRASP_S

        if paths.get("delta") is None:
            raise ValueError(f"sim2sim transport=dds: scenario={scenario} needs delta=<ref>")
        bridge_opts = {**(bridge_opts or {}), "scene": cart.GRIPS[grip], "grasp": DDS_RAMP_S + DDS_HOLD_S + GRASP_S}
        robot_extra.append(f"hand_height_m={cart.BAR_HEIGHT_M}")
    py = [sys.executable, "-m", "locomanip.deploy"]
    bridge = [*py, "bridge", f"domain={domain}", "interface=lo", f"duration_s={duration_s + lead + 1.0}",
              f"out={out / 'bridge'}", *(f"{k}={v}" for k, v in (bridge_opts or {}).items())]  # fmt: skip
    robot = [*py, "robot", f"domain={domain}", "interface=lo", f"commands={scenario}", "auto_start=true",
             f"ramp_s={DDS_RAMP_S}", f"hold_s={DDS_HOLD_S}", f"duration_s={duration_s + lead}", f"torso={torso}",
             f"out={out / 'robot'}", *robot_extra, *(f"{k}={v}" for k, v in paths.items() if v is not None)]  # fmt: skip
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    with open(out / "bridge.log", "w") as blog, open(out / "robot.log", "w") as rlog:
        b = subprocess.Popen(bridge, stdout=blog, stderr=subprocess.STDOUT, env=env)
        r = subprocess.Popen(robot, stdout=rlog, stderr=subprocess.STDOUT, env=env)
        try:
            r.wait(timeout=duration_s + lead + 120)
            b.wait(timeout=60)
        finally:
            for p in (r, b):
                if p.poll() is None:
                    p.kill()
    for name, p in (("robot", r), ("bridge", b)):
        if p.returncode != 0:
            tail = (out / f"{name}.log").read_text().strip().splitlines()[-3:]
            raise RuntimeError(f"sim2sim transport=dds: the {name} process failed ({p.returncode}): {' | '.join(tail)}")
    rob = json.loads((out / "robot" / "robot.json").read_text())
    br = json.loads((out / "bridge" / "bridge.json").read_text())
    log = np.load(out / "bridge" / "bridge.npz")
    if rob["run_started_wall_s"] is None:
        raise RuntimeError(f"sim2sim transport=dds: the controller never ran ({rob['mode']}: {rob['reasons']})")
    t = log["wall_s"] - rob["run_started_wall_s"]
    keep = (t >= 0) & (t <= duration_s)
    t, v_b, hand_z, fell_log = t[keep], log["v_b"][keep], log["hand_z"][keep], log["fell"][keep]
    fell = bool(fell_log.any())
    ran_s = float(t[np.argmax(fell_log)]) if fell else duration_s
    if scenario in CART_SCENARIOS:
        summary = {"duration_s": ran_s, "fell": fell, **_cart_numbers(t, log["cart_x"][keep], hand_z)}
    else:
        vx, _ = commanded_velocity(scenario)
        v_err = np.hypot(vx - v_b[:, 0], v_b[:, 1])
        summary = _summary(t, v_err, hand_z, fell, ran_s, scenario)
    if scenario == "walk" and len(t):
        from locomanip.scenarios import measures

        summary.update(measures.per_hand_oscillation(t, hand_z, TRANSIENT_S))
    if scenario == "squat":
        from locomanip.scenarios.squat import squat_numbers

        summary.update(squat_numbers(t, log["torso_z"][keep], hand_z))
    summary["controller"] = {k: rob[k] for k in ("mode", "reasons", "transitions", "ticks", "states", "sent",
                                                  "sent_crc_ok", "state_crc_failures", "chain", "stale_periods",
                                                  "tick_ms_p50", "tick_ms_p99") if k in rob}  # fmt: skip
    summary["bridge"] = {k: br[k] for k in ("steps", "late_steps", "commands", "applied", "crc_failures",
                                             "commands_dropped", "states_dropped", "latency_ms", "drop", "noise")}  # fmt: skip
    summary["bridge"].update({k: br[k] for k in ("loop_latency_ms_p50", "loop_latency_ms_p99") if k in br})
    summary["domain"], summary["torso"] = domain, torso
    return summary


def _cart_numbers(t, cart_x, hand_z) -> dict:
    """The cart's displacement (at the end and after the 10 s drive) and the hands' height error
    from the grasp on, as the cart scenario reports them, from the bridge's 50 Hz log."""
    from locomanip.robot import cart
    from locomanip.scenarios.cart import DRIVE_S, GRASP_S, MOVE_SPEED_MPS

    held = t >= GRASP_S
    if not held.any():
        return {"cart_displacement_m": 0.0, "cart_displacement_10s_m": 0.0, "hand_height_error_m": float("nan")}
    x0 = float(cart_x[held][0])
    v = np.gradient(cart_x, t) if len(t) > 1 else np.zeros_like(cart_x)
    moving = np.flatnonzero(held & (np.abs(v) > MOVE_SPEED_MPS))
    since = float(t[moving[0]]) if moving.size else None
    drive = (t >= since) & (t < since + DRIVE_S) if since is not None else np.zeros_like(held)
    return {"cart_displacement_m": float(cart_x[-1] - x0),
            "cart_displacement_10s_m": float(cart_x[drive][-1] - x0) if drive.any() else 0.0,
            "hand_height_error_m": float(np.abs(hand_z[held].mean(1) - cart.BAR_HEIGHT_M).mean()),
            "moving_since_s": since}  # fmt: skip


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
    if scenario in SCENARIOS:
        ax[1].axhline(commanded_velocity(scenario)[0], color="g", ls="--", label="v*_x")
    else:
        ax[1].plot(arr["t"], arr["cart_v"], "m", label="cart v_x")
    ax[1].set_ylabel("[m/s]")
    ax[1].set_xlabel("time [s]")
    ax[1].legend(loc="lower right")
    fig.suptitle(f"sim2sim {scenario} (2 ms x 10)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def sc_variant(scenario: str, args: dict) -> str:
    """The model variant a sim2sim scenario runs on."""
    if scenario in CART_SCENARIOS:
        from locomanip.robot import cart

        return cart.GRIPS[str(args.get("grip", "slide"))]
    return "floating"


def main(args: dict) -> Path:
    from locomanip.deploy.controller import Controller
    from locomanip.log.rerun_log import RerunTrace

    allowed = {"scenario", "lower", "upper", "delta", "duration_s", "out", "train_side", "grip", "seed", "transport",
               "latency_ms", "drop", "noise", "torso", "stale_periods", "rerun3d"}  # fmt: skip
    unknown = set(args) - allowed  # python -m locomanip.deploy parses them; a caller in Python may not
    if unknown:
        raise ValueError(f"sim2sim: unknown keys {sorted(unknown)}; allowed: {sorted(allowed)}")
    scenario = args.get("scenario", "walk")
    if scenario not in SCENARIOS and scenario not in CART_SCENARIOS:
        raise ValueError(f"sim2sim: scenario={scenario!r}; allowed: {sorted(SCENARIOS) + list(CART_SCENARIOS)}")
    delta = args.get("delta")
    if scenario == "squat" and delta is None:
        raise ValueError("sim2sim: scenario=squat needs delta=<ref> (the hands hold 0.9 m in the world frame while "
                         "the torso lowers, as in python -m locomanip.scenario squat)")  # fmt: skip
    if scenario == "squat" and "lower" not in args:
        from locomanip.scenarios.squat import SQUAT_LOWER

        args = {**args, "lower": SQUAT_LOWER}
    if scenario in CART_SCENARIOS and delta is None:
        raise ValueError(f"sim2sim: scenario={scenario} needs delta=<ref> (the hands hold the cart's bar in "
                         "the world frame, as in the training-side scenario)")  # fmt: skip
    if delta is not None and not str(delta).endswith(".onnx"):
        # the delta's chain is the upper and lower policies it was trained over, pinned by the
        # hashes its run recorded (a newer pretrained:upper is another policy for the delta)
        from locomanip.export import frozen_chain

        args = {**frozen_chain(delta), **args}
    lower, upper = args.get("lower", "pretrained:lower"), args.get("upper", "pretrained:upper")
    duration_s = float(args.get("duration_s", 20.0))
    out = output_dir(args.get("out"), "runs/sim2sim", scenario + "_{stamp}")
    from locomanip.export import as_onnx

    controller = Controller(lower=as_onnx(lower, out / "exported"), upper=as_onnx(upper, out / "exported"),
                            delta=as_onnx(delta, out / "exported"))  # fmt: skip
    cart = scenario in CART_SCENARIOS
    if cart:
        summary, arr = run_deploy_cart(controller, scenario, duration_s, grip=str(args.get("grip", "slide")))
    else:
        summary, arr = run_deploy(controller, scenario, duration_s, seed=int(args.get("seed", 0)))
    result = {"scenario": scenario, "physics": {"dt_s": SIM_DT_S, "substeps": SUBSTEPS}, "lower": str(lower),
              "upper": str(upper), "delta": None if delta is None else str(delta), **summary}  # fmt: skip
    if str(args.get("train_side", "true")).lower() == "true":
        if cart and not str(delta).endswith(".onnx"):
            from locomanip.scenarios import make
            from locomanip.scenarios.training import run_delta_arm

            sc = make(scenario, delta=delta, duration_s=duration_s, grip=str(args.get("grip", "slide")))
            side = run_delta_arm(sc, "with_delta", True)
            trace = side.pop("trace")
            result["training_side"] = {**side, **sc.measures(trace)}
        elif delta is not None and not str(delta).endswith(".onnx"):
            result["training_side"] = run_training_side_delta(delta, scenario, duration_s,
                                                              lower=args["lower"] if scenario == "squat" else None)  # fmt: skip
        elif delta is None and not str(lower).endswith(".onnx"):
            result["training_side"] = run_training_side(lower, upper, scenario, duration_s)
    if args.get("transport", "local") == "dds":
        paths = {"lower": controller.lower.path if controller.lower else None, "upper": controller.upper.path,
                 "delta": controller.delta.path if controller.delta else None}  # fmt: skip
        opts = {k: args[k] for k in ("latency_ms", "drop", "noise") if k in args}
        stale = args.get("stale_periods")
        result["dds"] = run_dds(paths, scenario, duration_s, out, opts, torso=str(args.get("torso", "estimate")),
                                grip=str(args.get("grip", "slide")),
                                stale_periods=None if stale is None else float(stale))  # fmt: skip
    (out / "sim2sim.json").write_text(json.dumps(result, indent=2))
    trace = RerunTrace(out / "sim2sim.rrd", recording=f"sim2sim-{scenario}")
    v_cmd = None if cart else commanded_velocity(scenario)[0]
    for i in range(0, len(arr["t"]), 2):
        scalars = {"torso/height_m": float(arr["torso_z"][i]), "hands/left_height_m": float(arr["hand_z"][i, 0]),
                   "hands/right_height_m": float(arr["hand_z"][i, 1]), "base/v_x_mps": float(arr["v_x"][i])}
        if cart:
            scalars.update({"cart/x_m": float(arr["cart_x"][i]), "cart/hand_force_n": float(arr["hand_force"][i])})
        else:
            scalars["command/v_x_mps"] = v_cmd
        trace.log(i, float(arr["t"][i]), scalars, {})
    if str(args.get("rerun3d", "true")).lower() == "true":
        from locomanip.log.robot3d import log_run

        log_run(trace, sc_variant(scenario, args), arr)
    trace.close()
    _plot(arr, out / "sim2sim.png", scenario)
    keys = ("duration_s", "fell", "lin_vel_error_mps", "hand_height_oscillation_m", "torso_drop_m", "hand_height_error_m",
            "cart_displacement_m",
            "cart_displacement_10s_m", "hand_force_n", "tick_ms_p50", "tick_ms_p99", "damped_ticks")
    print("sim2sim " + scenario + ": " + ", ".join(f"{k}={result[k]}" for k in keys if k in result))
    if "dds" in result:
        print("over DDS: " + ", ".join(f"{k}={result['dds'][k]}" for k in keys if k in result["dds"]))
    if "training_side" in result:
        print("training side: " + ", ".join(f"{k}={v}" for k, v in result["training_side"].items()))
    print(f"run dir: {out}")
    return out
