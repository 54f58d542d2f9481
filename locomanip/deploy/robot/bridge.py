"""MuJoCo playing the G1 on its own DDS topics, in real time.

    python -m locomanip.deploy bridge [domain=1] [interface=lo] [scene=floating] [duration_s=30]
                                      [latency_ms=0] [drop=0] [noise=false] [pause=<t0>:<t1>]
                                      [remote=<button>@<t>,...] [fault=limit@<t>] [out=<dir>]

Each 2 ms physics step it takes the newest ``rt/lowcmd`` (a command whose CRC does not check is
dropped and counted, as the robot's firmware does), applies the motor-side PD of every enabled
motor, tau = Kp (q_des - q) + Kd (dq_des - dq) + tau_ff, clamped to the vendored model's effort
limits (a disabled motor gives no torque), steps, and publishes ``rt/lowstate``: motor q, dq,
tau_est, the pelvis IMU's quaternion, gyro and accelerometer, the wireless remote's 40 bytes, a
millisecond tick and the CRC. It also publishes the simulator's torso pose on a topic of its own
(``messages.TOPIC_SIM_TORSO``), which only a simulation has.

Before the first command the robot hangs still at the default pose, as a G1 on its gantry.
Options: ``latency_ms`` delays every command before it acts; ``drop`` is the probability that a
LowState or a LowCmd is lost; ``noise`` adds encoder and IMU noise; ``pause`` stops publishing
LowState between two times (a cable pulled); ``remote`` presses buttons for 0.2 s at given
times (``select@6`` is the e-stop); ``fault=limit@<t>`` makes the left hip pitch encoder read
0.5 rad past its range from ``t``. ``scene``: ``floating`` or a cart (``cart_slide``, ``cart``), whose bar the palms take at
``grasp=<t>``; ``payload=<kg>@<t>`` adds a mass to the left palm (the payload scenario).
Writes ``bridge.npz`` (50 Hz: wall time, torso and hand heights, base velocity, commanded gains)
and ``bridge.json`` (counts: steps, late steps, commands applied, CRC failures, dropped).
"""

from __future__ import annotations

import json
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from locomanip.deploy.physics import base_velocity_and_fall
from locomanip.deploy.robot import codec, dds
from locomanip.deploy.robot import messages as msgs
from locomanip.deploy.robot.remote import Remote

SIM_DT_S = 0.002  # 500 Hz, the rate of the robot's motor-side PD and of its LowState
LOG_EVERY = 10  # steps: the log is at 50 Hz
SCENES = ("floating", "cart", "cart_slide")  # robot/model.py variants; cart*: the 112.8 kg cart (weld / sliding grip)
PRESS_S = 0.2
NOISE = {"q": 0.002, "dq": 0.05, "gyro": 0.01, "acc": 0.05}  # std, SI units


def _times(spec: str | None) -> list[tuple[str, float]]:
    """``"select@6,A@2.5"`` -> [("select", 6.0), ("A", 2.5)]."""
    out = []
    for item in filter(None, (spec or "").split(",")):
        name, _, at = item.partition("@")
        try:
            out.append((name.strip(), float(at)))
        except ValueError:
            raise ValueError(f"bridge: {item!r}: expected <name>@<seconds>") from None
    return out


@dataclass
class BridgeArgs:
    domain: int = 1
    interface: str = dds.LOOPBACK
    scene: str = "floating"
    duration_s: float = 30.0
    latency_ms: float = 0.0
    drop: float = 0.0
    noise: bool = False
    pause: str | None = None  # "<t0>:<t1>" seconds from the first command
    remote: str | None = None  # "<button>@<t>,..." seconds from the first command
    fault: str | None = None  # "limit@<t>"
    grasp: float | None = None  # cart scenes: the palms take the bar this many seconds after the first command
    payload: str | None = None  # "<kg>@<t>": that mass is added to the left palm's body at t (the payload scenario)
    seed: int = 0
    out: str | None = None

    def __post_init__(self) -> None:
        if self.scene not in SCENES:
            raise ValueError(f"bridge: scene={self.scene!r}; allowed: {list(SCENES)}")
        if not 0.0 <= self.drop < 1.0:
            raise ValueError(f"bridge: drop={self.drop!r}; allowed: 0 <= drop < 1")
        if not self.latency_ms >= 0.0:
            raise ValueError(f"bridge: latency_ms={self.latency_ms!r}; allowed: >= 0")
        if self.duration_s <= 0:
            raise ValueError(f"bridge: duration_s={self.duration_s!r}; allowed: > 0")
        from locomanip.deploy.robot.remote import BUTTONS

        for name, _ in _times(self.remote):
            if name not in BUTTONS:
                raise ValueError(f"bridge: remote button {name!r}; allowed: {list(BUTTONS)}")
        for name, _ in _times(self.fault):
            if name != "limit":
                raise ValueError(f"bridge: fault={name!r}; allowed: limit@<t>")
        if self.payload is not None:
            kg, _, at = str(self.payload).partition("@")
            try:
                float(kg), float(at)
            except ValueError:
                raise ValueError(f"bridge: payload={self.payload!r}; expected <kg>@<seconds>") from None
        if self.grasp is not None and not self.scene.startswith("cart"):
            raise ValueError(f"bridge: grasp={self.grasp} needs a cart scene; scene={self.scene!r}")
        if self.pause is not None:
            parts = str(self.pause).split(":")
            try:
                if len(parts) != 2:
                    raise ValueError
                [float(x) for x in parts]
            except ValueError:
                raise ValueError(f"bridge: pause={self.pause!r}; expected <t0>:<t1> in seconds") from None


class SimRobot:
    """The vendored G1 at 2 ms, its actuators turned into the motor-side PD law."""

    def __init__(self, scene: str = "floating") -> None:
        from locomanip.deploy.policy import model_joint_names
        from locomanip.robot.model import build_model

        self.model = m = build_model(scene)[0]
        m.opt.timestep = SIM_DT_S
        self.data = d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        mujoco.mj_forward(m, d)
        self.joints = model_joint_names()
        actuated = [m.joint(m.actuator_trnid[i, 0]).name for i in range(m.nu)]
        self.act = np.array([actuated.index(j) for j in self.joints])
        self.qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in self.joints])
        self.dadr = np.array([m.jnt_dofadr[m.joint(j).id] for j in self.joints])
        self.effort = m.actuator_forcerange[self.act, 1].copy()
        self.range = m.jnt_range[[m.joint(j).id for j in self.joints]].copy()
        # force = gain * ctrl + b1 q + b2 dq with gain 1, ctrl = kp q* + kd dq* + tau_ff: the PD law
        m.actuator_gainprm[self.act, :] = 0.0
        m.actuator_gainprm[self.act, 0] = 1.0
        m.actuator_biasprm[self.act, :] = 0.0
        m.actuator_ctrllimited[self.act] = 0
        self.set_motors(np.zeros(len(self.joints)), np.zeros(len(self.joints)), np.zeros(len(self.joints)),
                        np.zeros(len(self.joints)), np.zeros(len(self.joints)), np.zeros(len(self.joints), bool))  # fmt: skip
        self.root_q, self.root_v = m.jnt_qposadr[0], m.jnt_dofadr[0]

    def sensor(self, name: str) -> np.ndarray:
        s = self.model.sensor(name)
        return self.data.sensordata[s.adr[0] : s.adr[0] + s.dim[0]].copy()

    def set_motors(self, q, dq, tau, kp, kd, enabled) -> None:
        m, a = self.model, self.act
        on = np.asarray(enabled, bool)
        kp, kd = np.where(on, kp, 0.0), np.where(on, kd, 0.0)
        m.actuator_biasprm[a, 1] = -kp
        m.actuator_biasprm[a, 2] = -kd
        self.data.ctrl[a] = np.where(on, kp * q + kd * dq + tau, 0.0)

    def base(self) -> tuple[np.ndarray, bool]:
        return base_velocity_and_fall(self.data, self.root_q, self.root_v)


def run(a: BridgeArgs) -> dict:
    out = Path(a.out) if a.out else Path("runs/bridge") / time.strftime("%Y%m%d_%H%M%S")
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(a.seed)
    robot = SimRobot(a.scene)
    d = robot.data
    dp = dds.participant(a.domain, a.interface)
    state_w = dds.Writer(dp, msgs.TOPIC_LOWSTATE, msgs.LowState_)
    torso_w = dds.Writer(dp, msgs.TOPIC_SIM_TORSO, msgs.SimTorso_)
    cmd_r = dds.Reader(dp, msgs.TOPIC_LOWCMD, msgs.LowCmd_)
    presses = _times(a.remote)
    faults = _times(a.fault)
    pause = tuple(float(x) for x in a.pause.split(":")) if a.pause else None
    n = len(robot.joints)
    pending: deque = deque()  # (act_at_s, arrays) commands waiting out the latency
    counts = {"steps": 0, "late_steps": 0, "commands": 0, "crc_failures": 0, "commands_dropped": 0,
              "states_dropped": 0, "states_paused": 0, "applied": 0}  # fmt: skip
    log: dict[str, list] = {k: [] for k in ("wall_s", "t_s", "torso_z", "hand_z", "v_b", "kp_mean", "fell", "cart_x")}
    started_at = None  # the first command's arrival: the robot leaves its gantry
    fell = grasped = loaded = False
    payload = tuple(float(x) for x in a.payload.split("@")) if a.payload else None
    cart_x = robot.model.joint("cart_x").qposadr[0] if a.scene.startswith("cart") else None
    loop_ms: list[float] = []
    t_wall0 = time.time()
    t0 = time.perf_counter()
    next_t = t0
    deadline = t0 + a.duration_s + 60.0  # the first command must come within a minute
    while True:
        now = time.perf_counter()
        if started_at is None and now > deadline:
            raise RuntimeError(f"bridge: no LowCmd on domain {a.domain} ({a.interface}) within 60 s")
        if started_at is not None and now - started_at > a.duration_s:
            break
        msg = cmd_r.latest()
        if msg is not None:
            if not codec.crc_ok(msg):
                counts["crc_failures"] += 1
            elif a.drop and rng.random() < a.drop:
                counts["commands_dropped"] += 1
            else:
                counts["commands"] += 1
                arr = codec.lowcmd_arrays(msg)
                pending.append((now + a.latency_ms * 1e-3, arr))
                if started_at is None:
                    started_at = now
        t_s = 0.0 if started_at is None else now - started_at
        while pending and pending[0][0] <= now:
            arr = pending.popleft()[1]
            robot.set_motors(arr["q"][:n], arr["dq"][:n], arr["tau"][:n], arr["kp"][:n], arr["kd"][:n], arr["mode"][:n] == 1)
            counts["applied"] += 1
            if arr["state_tick"]:  # the loop: from the state it read to the command acting
                loop_ms.append((now - t0) * 1e3 - arr["state_tick"])
        if a.grasp is not None and started_at is not None and not grasped and t_s >= a.grasp:
            from locomanip.robot import cart

            cart.grasp(robot.model, d)
            grasped = True
        if payload is not None and started_at is not None and not loaded and t_s >= payload[1]:
            body = int(robot.model.site("left_palm").bodyid[0])
            robot.model.body_mass[body] += payload[0]
            mujoco.mj_setConst(robot.model, d)
            loaded = True
        if started_at is not None:  # off the gantry: the physics runs
            mujoco.mj_step(robot.model, d)
            counts["steps"] += 1
        # the state, as the robot's sensors report it
        q = d.qpos[robot.qadr].copy()
        dq = d.qvel[robot.dadr].copy()
        gyro, acc = robot.sensor("imu_ang_vel"), robot.sensor("imu_lin_acc")
        if a.noise:
            q += rng.normal(0, NOISE["q"], n)
            dq += rng.normal(0, NOISE["dq"], n)
            gyro += rng.normal(0, NOISE["gyro"], 3)
            acc += rng.normal(0, NOISE["acc"], 3)
        for name, at in faults:
            if name == "limit" and started_at is not None and t_s >= at:
                q[0] = robot.range[0, 1] + 0.5
        buttons = frozenset(b for b, at in presses if started_at is not None and at <= t_s < at + PRESS_S)
        tick_ms = round((now - t0) * 1e3)
        if pause is not None and started_at is not None and pause[0] <= t_s < pause[1]:
            counts["states_paused"] += 1
        elif a.drop and rng.random() < a.drop:
            counts["states_dropped"] += 1
        else:
            state_w.write(codec.lowstate(q, dq, d.actuator_force[robot.act], robot.sensor("imu_quat_w"), gyro, acc,
                                         tick_ms, Remote(buttons).encode()))  # fmt: skip
            torso_w.write(msgs.SimTorso_(tick=tick_ms & 0xFFFFFFFF, pos_w=robot.sensor("torso_pos_w").tolist(),
                                         quat_w=robot.sensor("torso_quat_w").tolist()))  # fmt: skip
        if started_at is not None and counts["steps"] % LOG_EVERY == 0:
            v_b, f = robot.base()
            fell = fell or f
            log["wall_s"].append(time.time())
            log["t_s"].append(t_s)
            log["torso_z"].append(float(robot.sensor("torso_pos_w")[2]))
            log["hand_z"].append([float(robot.sensor(f"{h}_hand_pos_w")[2]) for h in ("left", "right")])
            log["v_b"].append(v_b.tolist())
            log["kp_mean"].append(float(-robot.model.actuator_biasprm[robot.act, 1].mean()))
            log["fell"].append(f)
            log["cart_x"].append(float(d.qpos[cart_x]) if cart_x is not None else float("nan"))
        next_t += SIM_DT_S
        sleep = next_t - time.perf_counter()
        if sleep > 0:
            time.sleep(sleep)
        elif sleep < -SIM_DT_S:  # more than a step behind: count it, and do not try to catch up
            counts["late_steps"] += 1
            next_t = time.perf_counter()
    np.savez_compressed(out / "bridge.npz", **{k: np.asarray(v) for k, v in log.items()}, wall0=t_wall0)
    summary = {"scene": a.scene, "duration_s": a.duration_s, "latency_ms": a.latency_ms, "drop": a.drop,
               "noise": a.noise, "fell": bool(fell), "sim_time_s": counts["steps"] * SIM_DT_S, **counts}  # fmt: skip
    if loop_ms:  # state published -> command applied, added latency included (simulation only)
        summary["loop_latency_ms_p50"] = float(np.percentile(loop_ms, 50))
        summary["loop_latency_ms_p99"] = float(np.percentile(loop_ms, 99))
    (out / "bridge.json").write_text(json.dumps(summary, indent=2))
    print("bridge: " + ", ".join(f"{k}={v}" for k, v in summary.items()))
    print(f"run dir: {out}")
    return summary
