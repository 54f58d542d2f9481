"""The robot controller: the exported policies on the G1's low-level DDS interface at 50 Hz.

    python -m locomanip.deploy robot upper=exported/upper.onnx [lower=exported/lower.onnx]
        [delta=exported/delta.onnx] interface=<the robot's network interface> [domain=0]
        [commands=remote|keyboard|walk|stand|squat|cart_push|cart_pull] [duration_s=...]

Each tick reads the newest ``rt/lowstate`` (a state whose CRC does not check is ignored and
counted), runs the safety state machine (``fsm.py``: wait -> ramp -> hold -> run -> damp) and
publishes one ``rt/lowcmd`` with its CRC. What the policies read beyond the LowState comes from
the encoders' forward kinematics (``estimator.py``). ``commands``: the wireless remote's sticks
and buttons (``remote.py``), the keyboard (a line each: ``s`` start, ``r`` run, ``e`` or an
empty line e-stop, ``w`` / ``x`` speed +- 0.1 m/s, ``a`` / ``d`` turn), or a scenario's schedule
(simulation). The remote's e-stop works whatever ``commands`` is.

Writes ``robot.npz`` (every tick: time, mode, the sent targets and gains, the measured joints,
v*_x, w*_z), the same in ``robot.rrd`` (Rerun) and ``robot.json`` (the transitions with their reasons, the counts); the last line
is ``run dir: <path>``.
"""

from __future__ import annotations

import json
import sys
import threading
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from locomanip.deploy.robot import codec, dds
from locomanip.deploy.robot import messages as msgs
from locomanip.deploy.robot.fsm import FsmConfig, Mode, StateMachine
from locomanip.deploy.robot.remote import actions, decode, velocity

SCHEDULES = ("walk", "stand", "squat", "cart_push", "cart_pull")
COMMAND_SOURCES = ("remote", "keyboard", *SCHEDULES)
MODES = [m.value for m in Mode]


@dataclass
class RobotArgs:
    upper: str | None = None
    lower: str | None = None
    delta: str | None = None
    domain: int = 0
    interface: str = dds.LOOPBACK
    commands: str = "remote"
    duration_s: float | None = None  # None: until damp (plus 1 s) or Ctrl-C
    auto_start: bool = False  # ramp as soon as a LowState arrives (simulation); else the start button
    hold_s: float | None = None  # with a schedule: run this long after the hold begins (else the A button)
    ramp_s: float = 3.0
    stale_periods: float = 2.0
    joint_margin_rad: float = 0.1
    max_target_step_rad: float = 0.25
    damping_kd: float = 2.0
    torso: str = "estimate"  # estimate (encoders + IMU) | sim (the bridge's simulator pose; simulation only)
    inject: str | None = None  # "nan@<t>": the policy outputs NaN t s after run starts (tests the damp path)
    hand_height_m: float = 0.9  # delta chain: G^h's height, as the scenarios
    out: str | None = None

    def __post_init__(self) -> None:
        if self.commands not in COMMAND_SOURCES:
            raise ValueError(f"robot: commands={self.commands!r}; allowed: {list(COMMAND_SOURCES)}")
        if self.torso not in ("estimate", "sim"):
            raise ValueError(f"robot: torso={self.torso!r}; allowed: ['estimate', 'sim']")
        if self.upper is None:
            raise ValueError("robot: upper=<exported upper.onnx> is required (python -m locomanip.export)")
        for key in ("upper", "lower", "delta"):
            v = getattr(self, key)
            if v is not None and not Path(v).is_file():
                raise ValueError(f"robot: {key}={v!r}: no such ONNX file (python -m locomanip.export checkpoint=...)")
        if self.inject is not None:
            name, _, at = self.inject.partition("@")
            if name != "nan" or not at.replace(".", "", 1).isdigit():
                raise ValueError(f"robot: inject={self.inject!r}; allowed: nan@<seconds>")


class _NaNAfter:
    """A policy that returns NaN from a time on (``inject=nan@<t>``)."""

    def __init__(self, policy, clock) -> None:
        self.policy, self.clock = policy, clock

    def __getattr__(self, name):
        return getattr(self.policy, name)

    def __call__(self, obs):
        out = self.policy(obs)
        return np.full_like(out, np.nan) if self.clock() else out


class _Keyboard:
    """Lines on stdin -> events and speed changes (a thread; reading never blocks the loop)."""

    def __init__(self) -> None:
        self.events: set[str] = set()
        self.dv, self.dw = 0.0, 0.0
        self.lock = threading.Lock()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in sys.stdin:
            key = line.strip()[:1]
            with self.lock:
                if key in ("", "e"):
                    self.events.add("estop")
                elif key == "s":
                    self.events.add("start")
                elif key == "r":
                    self.events.add("run")
                elif key == "q":
                    self.events.add("stop")
                self.dv += {"w": 0.1, "x": -0.1}.get(key, 0.0)
                self.dw += {"a": 0.2, "d": -0.2}.get(key, 0.0)

    def take(self) -> set[str]:
        with self.lock:
            out, self.events = self.events, set()
        return out


def _hold_commands(cmd, state, delta: bool, hand_height_m: float):
    """The hands' goals at their pose when run starts (as sim2sim holds them)."""
    from locomanip.deploy.goals import yaw_of

    cmd = replace(cmd, hand_goal_pos_torso=state.hand_pos_torso.copy(), hand_goal_quat_torso=state.hand_quat_torso.copy())
    if delta:
        cmd.hand_ref_heading = np.concatenate([cmd.hand_goal_pos_torso[:, :2],
                                               yaw_of(cmd.hand_goal_quat_torso)[:, None]], -1).astype(np.float32)  # fmt: skip
        cmd.hand_target_w = np.array([(hand_height_m, 0.0, 0.0)] * 2, dtype=np.float32)
    return cmd


def _scheduled(schedule, t_s: float, hand_z_m: float):
    """The schedule's commands ``t_s`` into the run. A cart schedule is told of the grasp at the
    scenario's grasp time (the bridge takes the bar then, and a robot's operator closes the grip
    then): without it the schedule never leaves its rest and never commands v*. The cart's speed
    is not measured here, so its drive starts at the force ramp's end, the scenario's own rule
    when the cart has not moved by then."""
    from locomanip.scenarios.cart import GRASP_S, Cart

    if isinstance(schedule, Cart) and not schedule.grasped and t_s >= GRASP_S:
        schedule.observe(t_s, {"event": "grasp", "cart_x_m": 0.0, "hand_z_m": hand_z_m})
    return schedule.commands(t_s)


def _rerun(path: Path, arrays: dict, joint_names: list[str]) -> None:
    """Every tick into a Rerun recording: the mode, the commands, and per joint the measured
    position beside the sent target (``python -m locomanip.view <run dir>``)."""
    from locomanip.log.rerun_log import RerunTrace

    t = arrays["t_s"]
    if not len(t):
        return
    series = {"robot/mode": arrays["mode"], "command/v_x_mps": arrays["v_cmd"], "command/w_z_radps": arrays["w_cmd"],
              "robot/kp_mean": np.nan_to_num(arrays["kp"].mean(1), nan=0.0)}  # fmt: skip
    for k, name in enumerate(joint_names):
        series[f"joints/{name}/q_rad"] = arrays["q"][:, k]
        series[f"joints/{name}/q_des_rad"] = arrays["q_des"][:, k]
    trace = RerunTrace(path, recording="robot")
    trace.log_series(t, series)
    trace.close()


def run(a: RobotArgs) -> dict:
    from locomanip.deploy.controller import Commands, Controller
    from locomanip.deploy.robot.estimator import KinematicEstimator

    ctrl = Controller(lower=a.lower, upper=a.upper, delta=a.delta)
    slots = codec.motor_slots(ctrl.joint_names)
    fsm = StateMachine(ctrl, FsmConfig(ramp_s=a.ramp_s, stale_periods=a.stale_periods, joint_margin_rad=a.joint_margin_rad,
                                       max_target_step_rad=a.max_target_step_rad, damping_kd=a.damping_kd,
                                       auto_start=a.auto_start))  # fmt: skip
    estimator = KinematicEstimator(ctrl.joint_names)
    out = Path(a.out) if a.out else Path("runs/robot") / time.strftime("%Y%m%d_%H%M%S")
    out.mkdir(parents=True, exist_ok=True)
    dp = dds.participant(a.domain, a.interface)
    cmd_w = dds.Writer(dp, msgs.TOPIC_LOWCMD, msgs.LowCmd_)
    state_r = dds.Reader(dp, msgs.TOPIC_LOWSTATE, msgs.LowState_)
    torso_r = dds.Reader(dp, msgs.TOPIC_SIM_TORSO, msgs.SimTorso_) if a.torso == "sim" else None
    schedule = None
    if a.commands in SCHEDULES:
        from locomanip.scenarios import make

        schedule = make(a.commands, delta=None, lower=None)
    keyboard = _Keyboard() if a.commands == "keyboard" else None
    run_t0: list[float] = []  # when run began
    if a.inject is not None:
        at = float(a.inject.split("@")[1])
        for p in ctrl.policies[:1]:
            ctrl.swap(p.stage, _NaNAfter(p, lambda: bool(run_t0) and time.perf_counter() - run_t0[0] >= at))
    sim_torso = {"pos": None, "quat": None}

    def state_fn(sample):
        s = estimator(sample)
        if torso_r is not None:
            t = torso_r.latest()
            if t is not None:
                sim_torso["pos"], sim_torso["quat"] = np.asarray(t.pos_w, np.float32), np.asarray(t.quat_w, np.float32)
            if sim_torso["pos"] is not None:
                s.torso_pos_w, s.torso_quat_w = sim_torso["pos"], sim_torso["quat"]
        return s

    period = 1.0 / ctrl.rate_hz
    r = ctrl.command_ranges
    stick_ranges = (tuple(r.get("lin_vel_x", (0.0, 0.0))), tuple(r.get("ang_vel_z", (0.0, 0.0))))
    cmd = Commands()
    mode_machine = 0
    counts = {"ticks": 0, "states": 0, "state_crc_failures": 0, "sent": 0, "sent_crc_ok": 0}
    log: dict[str, list] = {k: [] for k in ("wall_s", "t_s", "mode", "sent", "q_des", "kp", "kd", "q", "v_cmd", "w_cmd")}
    tick_ms: list[float] = []
    hold_since = None
    damp_since = None
    last_sample = None
    t0 = time.perf_counter()
    next_t = t0
    try:
        while True:
            tick_start = time.perf_counter()
            now = tick_start - t0
            if a.duration_s is not None and now >= a.duration_s:
                break
            sample = None
            ls = state_r.latest()
            if ls is not None:
                if codec.crc_ok(ls):
                    sample = last_sample = codec.sample(ls, slots, now)
                    mode_machine = int(ls.mode_machine)
                    counts["states"] += 1
                else:
                    counts["state_crc_failures"] += 1
            events = set()
            if sample is not None:
                remote = decode(sample.remote)
                events |= actions(remote)
                if a.commands == "remote":  # the sticks, scaled into the ranges the policy was trained on
                    cmd.lin_vel_x, cmd.ang_vel_z = velocity(remote, *stick_ranges)
            if keyboard is not None:
                events |= keyboard.take()
                cmd.lin_vel_x, cmd.ang_vel_z = keyboard.dv, keyboard.dw
            if fsm.mode == Mode.HOLD:
                hold_since = now if hold_since is None else hold_since
                if a.hold_s is not None and now - hold_since >= a.hold_s:
                    events.add("run")
            if fsm.mode == Mode.HOLD and "run" in events and last_sample is not None:
                cmd = _hold_commands(cmd, estimator(last_sample), ctrl.goal_policy is not None, a.hand_height_m)
                run_t0.append(time.perf_counter())
            if schedule is not None and run_t0:
                c = _scheduled(schedule, time.perf_counter() - run_t0[0], a.hand_height_m)
                cmd.lin_vel_x, cmd.ang_vel_z, cmd.force_n, cmd.force_sign = (c.lin_vel_x_mps, c.ang_vel_z_radps,
                                                                            c.force_n, c.force_sign)  # fmt: skip
                if c.pelvis_height_m is not None:
                    cmd.height_m = c.pelvis_height_m
            command = fsm.tick(now, sample, events, state_fn, cmd)
            counts["ticks"] += 1
            sent = command is not None
            if sent:
                echo = last_sample.tick_ms if (a.interface == dds.LOOPBACK and last_sample is not None) else None
                m = codec.lowcmd(command, slots, mode_machine, echo)  # raises on a non-finite value: never sent
                cmd_w.write(m)
                counts["sent"] += 1
                counts["sent_crc_ok"] += codec.crc_ok(m)
                tick_ms.append((time.perf_counter() - tick_start) * 1e3)  # read, decide, send
            n = len(ctrl.joint_names)
            log["wall_s"].append(time.time())
            log["t_s"].append(now)
            log["mode"].append(MODES.index(fsm.mode.value))
            log["sent"].append(sent)
            log["q_des"].append(command.q if sent else np.full(n, np.nan))
            log["kp"].append(command.kp if sent else np.full(n, np.nan))
            log["kd"].append(command.kd if sent else np.full(n, np.nan))
            log["q"].append(last_sample.q if last_sample is not None else np.full(n, np.nan))
            log["v_cmd"].append(cmd.lin_vel_x)
            log["w_cmd"].append(cmd.ang_vel_z)
            if fsm.mode == Mode.DAMP:
                damp_since = now if damp_since is None else damp_since
                if a.duration_s is None and now - damp_since > 1.0:
                    break
            next_t += period
            sleep = next_t - time.perf_counter()
            if sleep > 0:
                time.sleep(sleep)
            else:
                next_t = time.perf_counter()
    except KeyboardInterrupt:
        fsm.damp(time.perf_counter() - t0, ["Ctrl-C"])
        if last_sample is not None:
            cmd_w.write(codec.lowcmd(fsm.tick(time.perf_counter() - t0, None, (), state_fn, cmd), slots, mode_machine))
    arrays = {k: np.asarray(v) for k, v in log.items()}
    np.savez_compressed(out / "robot.npz", **arrays, modes=np.array(MODES))
    _rerun(out / "robot.rrd", arrays, ctrl.joint_names)
    summary = {"mode": fsm.mode.value, "reasons": list(fsm.reasons),
               "transitions": [{"t_s": t, "from": f, "to": to, "why": list(w)} for t, f, to, w in fsm.transitions],
               "run_started_wall_s": None, "chain": [p.stage for p in ctrl.chain], "stale_periods": a.stale_periods,
               **counts}  # fmt: skip
    if tick_ms:
        summary["tick_ms_p50"], summary["tick_ms_p99"] = float(np.percentile(tick_ms, 50)), float(np.percentile(tick_ms, 99))
    if run_t0:
        summary["run_started_wall_s"] = time.time() - (time.perf_counter() - run_t0[0])
    (out / "robot.json").write_text(json.dumps(summary, indent=2))
    print("robot: " + ", ".join(f"{k}={summary[k]}" for k in ("mode", "reasons", "ticks", "states", "sent")))
    print(f"run dir: {out}")
    return summary
