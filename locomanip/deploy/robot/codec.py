"""Between the state machine's arrays and the G1's messages: LowCmd out (with its CRC),
LowState in. Motor slot ``i`` of a message is the G1's i-th joint in its motor order (the
vendored model's joint order, ``deploy.policy.model_joint_names``); slots past 28 are unused.
"""

from __future__ import annotations

import numpy as np

from locomanip.deploy.robot import messages as msgs
from locomanip.deploy.robot.crc import NUM_MOTORS, lowcmd_crc, lowstate_crc
from locomanip.deploy.robot.fsm import Command, Sample

# the G1 29-DoF's own value of LowState.mode_machine is echoed back; mode_pr 0 is the ankles'
# pitch / roll mode, which is how the policies' ankle joints are defined
MODE_PR_PITCH_ROLL = 0


def motor_slots(joint_names: list[str]) -> np.ndarray:
    """Each controller joint's motor slot."""
    from locomanip.deploy.policy import model_joint_names

    robot = model_joint_names()
    missing = [j for j in joint_names if j not in robot]
    if missing:
        raise ValueError(f"robot: joints {missing} are not G1 motors (metadata of another robot?); G1: {robot}")
    return np.array([robot.index(j) for j in joint_names])


def lowcmd(cmd: Command, slots: np.ndarray, mode_machine: int, state_tick: int | None = None) -> msgs.LowCmd_:
    """The LowCmd of a tick, its CRC set. Every value is checked finite first: a non-finite
    one raises (the state machine never produces one; this is the last line). ``state_tick``
    (simulation only): the tick of the LowState it was computed from, in ``reserve[0]``, so the
    bridge can measure the loop's latency; on the robot the reserve stays 0."""
    arrays = (cmd.q, cmd.dq, cmd.tau, cmd.kp, cmd.kd)
    if not all(np.isfinite(a).all() for a in arrays):
        raise ValueError("robot: refusing to send a non-finite motor command")
    m = msgs.LowCmd_(mode_pr=MODE_PR_PITCH_ROLL, mode_machine=int(mode_machine))
    if state_tick is not None:
        m.reserve = [int(state_tick) & 0xFFFFFFFF, 0, 0, 0]
    for k, i in enumerate(slots):
        c = m.motor_cmd[int(i)]
        c.mode = 1
        c.q, c.dq, c.tau, c.kp, c.kd = (float(cmd.q[k]), float(cmd.dq[k]), float(cmd.tau[k]), float(cmd.kp[k]),
                                        float(cmd.kd[k]))  # fmt: skip
    m.crc = lowcmd_crc(m)
    return m


def lowcmd_arrays(m: msgs.LowCmd_) -> dict[str, np.ndarray]:
    """Per motor slot [35]: mode, q, dq, tau, kp, kd (the bridge's view of a command)."""
    out = {k: np.array([getattr(c, k) for c in m.motor_cmd], dtype=np.float64) for k in ("q", "dq", "tau", "kp", "kd")}
    out["mode"] = np.array([c.mode for c in m.motor_cmd], dtype=np.int64)
    out["state_tick"] = int(m.reserve[0])
    return out


def crc_ok(m) -> bool:
    calc = lowcmd_crc(m) if isinstance(m, msgs.LowCmd_) else lowstate_crc(m)
    return int(m.crc) == calc


def lowstate(q, dq, tau_est, quat_wxyz, gyro, acc, tick_ms: int, remote: bytes = b"", mode_machine: int = 5) -> msgs.LowState_:
    """A LowState of the first ``len(q)`` motor slots (the bridge's), its CRC set."""
    s = msgs.LowState_(mode_pr=MODE_PR_PITCH_ROLL, mode_machine=int(mode_machine), tick=int(tick_ms) & 0xFFFFFFFF)
    s.imu_state.quaternion = [float(x) for x in quat_wxyz]
    s.imu_state.gyroscope = [float(x) for x in gyro]
    s.imu_state.accelerometer = [float(x) for x in acc]
    for i in range(len(q)):
        m = s.motor_state[i]
        m.mode, m.q, m.dq, m.tau_est = 1, float(q[i]), float(dq[i]), float(tau_est[i])
    raw = bytes(remote)[: len(s.wireless_remote)]
    s.wireless_remote = list(raw) + [0] * (len(s.wireless_remote) - len(raw))
    s.crc = lowstate_crc(s)
    return s


def sample(s: msgs.LowState_, slots: np.ndarray, t_s: float) -> Sample:
    """The state machine's view of a LowState, the controller's joint order."""
    motors = s.motor_state
    return Sample(t_s=t_s, q=np.array([motors[int(i)].q for i in slots], dtype=np.float64),
                  dq=np.array([motors[int(i)].dq for i in slots], dtype=np.float64),
                  imu_quat_wxyz=np.asarray(s.imu_state.quaternion, dtype=np.float64),
                  imu_gyro=np.asarray(s.imu_state.gyroscope, dtype=np.float64),
                  remote=bytes(bytearray(int(b) & 0xFF for b in s.wireless_remote)), tick_ms=int(s.tick))  # fmt: skip


assert NUM_MOTORS == 35
