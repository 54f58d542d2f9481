"""The robot controller's state machine on the shipped policies, tick by tick, without a
transport: wait -> ramp -> hold -> run, and damp on stop, e-stop, a stale state, a NaN, a joint
past its limit; in damp the stiffness is zero, the targets finite, and it stays there."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("onnxruntime")

from locomanip.deploy import Commands, Controller
from locomanip.deploy.robot.estimator import KinematicEstimator
from locomanip.deploy.robot.fsm import FsmConfig, Mode, Sample, StateMachine

DT = 0.02


@pytest.fixture(scope="module")
def exported(exported_pretrained):
    return exported_pretrained  # the shipped policies as ONNX (tests/conftest.py)


def _machine(exported, **cfg):
    ctrl = Controller(lower=exported / "lower.onnx", upper=exported / "upper.onnx")
    return StateMachine(ctrl, FsmConfig(ramp_s=0.2, **cfg)), KinematicEstimator(ctrl.joint_names)


def _sample(fsm, t, q=None):
    c = fsm.controller
    q = c.default + 0.05 if q is None else q
    return Sample(t, np.array(q, float), np.zeros(len(q)), np.array([1.0, 0, 0, 0]), np.zeros(3))  # a copy


def _to_run(fsm, est):
    """start -> ramp (0.2 s) -> hold -> run; returns the time of the next tick."""
    t = 0.0
    assert fsm.tick(t, None, ()) is None and fsm.mode == Mode.WAIT  # nothing read: nothing sent
    assert fsm.tick(t, _sample(fsm, t), ()) is None and fsm.mode == Mode.WAIT  # not started
    t += DT
    first = fsm.tick(t, _sample(fsm, t), {"start"})
    assert fsm.mode == Mode.RAMP and np.allclose(first.q, fsm.controller.default + 0.05)  # from the measured pose
    while fsm.mode == Mode.RAMP:
        t += DT
        out = fsm.tick(t, _sample(fsm, t), ())
    np.testing.assert_allclose(out.q, fsm.controller.default)
    assert fsm.mode == Mode.HOLD and np.array_equal(out.kp, fsm.controller.kp)
    t += DT
    fsm.tick(t, _sample(fsm, t, fsm.controller.default), {"run"}, est, Commands(lin_vel_x=0.3))
    assert fsm.mode == Mode.RUN
    return t + DT


def _assert_damp(out, fsm, reason):
    assert fsm.mode == Mode.DAMP and out.mode == Mode.DAMP
    assert np.all(out.kp == 0) and np.all(out.kd == fsm.cfg.damping_kd)
    assert all(np.isfinite(a).all() for a in (out.q, out.dq, out.tau, out.kp, out.kd))
    assert any(reason in r for r in fsm.reasons), fsm.reasons


def test_wait_ramp_hold_run_in_order(exported):
    fsm, est = _machine(exported)
    t = _to_run(fsm, est)
    out = fsm.tick(t, _sample(fsm, t, fsm.controller.default), (), est, Commands(lin_vel_x=0.3))
    assert out.mode == Mode.RUN and np.isfinite(out.q).all()
    assert [(f, to) for _, f, to, _ in fsm.transitions] == [("wait", "ramp"), ("ramp", "hold"), ("hold", "run")]


@pytest.mark.parametrize("fault", ["stop", "estop", "stale", "nan_state", "nan_action", "limit"])
def test_each_fault_damps_and_damp_is_latched(exported, fault):
    fsm, est = _machine(exported)
    t = _to_run(fsm, est)
    cmd = Commands(lin_vel_x=0.3)
    s = _sample(fsm, t, fsm.controller.default)
    events = ()
    reason = {"stop": "stop", "estop": "e-stop", "stale": "stale LowState", "nan_state": "q is not finite",
              "nan_action": "policy:", "limit": "beyond their limits"}[fault]  # fmt: skip
    if fault in ("stop", "estop"):
        events = {fault}
    elif fault == "stale":
        t += 2.5 * DT  # the last state is now older than 2 periods
        s = None
    elif fault == "nan_state":
        s.q[4] = np.nan
    elif fault == "limit":
        s.q[0] = fsm.controller.joint_range[0, 1] + 0.2
    elif fault == "nan_action":
        policy = fsm.controller.policies[0]

        class NaN:
            def __getattr__(self, name):
                return getattr(policy, name)

            def __call__(self, obs):
                return np.full(policy.act_dim, np.nan, np.float32)

        fsm.controller.swap(policy.stage, NaN())
    out = fsm.tick(t, s, events, est, cmd)
    _assert_damp(out, fsm, reason)
    if s is not None and np.isfinite(s.q).all():  # the target is the measured pose, inside the range
        np.testing.assert_allclose(out.q, np.clip(s.q, fsm.lo, fsm.hi))
    for k in range(3):  # a clean state and every event after: still damp
        t += DT
        out = fsm.tick(t, _sample(fsm, t, fsm.controller.default), {"start", "run"}, est, cmd)
        _assert_damp(out, fsm, reason)


def test_targets_move_no_faster_than_the_slew_limit_and_stay_in_range(exported):
    fsm, _ = _machine(exported, max_target_step_rad=0.01)
    c = fsm.controller
    far = c.joint_range[:, 0] + 0.02  # near the lower ends: the ramp to the default pose is long
    t = DT
    prev = fsm.tick(t, _sample(fsm, t, far), {"start"})
    for _ in range(10):
        t += DT
        out = fsm.tick(t, _sample(fsm, t, far), ())
        assert np.abs(out.q - prev.q).max() <= 0.01 + 1e-12
        assert np.all(out.q >= c.joint_range[:, 0]) and np.all(out.q <= c.joint_range[:, 1])
        prev = out


def test_bad_settings_are_refused_before_any_tick():
    with pytest.raises(ValueError, match=r"robot.ramp_s=0.0: must be a finite number > 0"):
        FsmConfig(ramp_s=0.0)
    with pytest.raises(ValueError, match=r"robot.joint_margin_rad=-1: must be a finite number >= 0"):
        FsmConfig(joint_margin_rad=-1)


def test_the_estimator_gives_what_the_simulator_knows(exported):
    """Along 20 s of the in-process walk (sim2sim's robot): the palms' torso-frame pose and the
    torso's orientation from the encoders and the IMU equal the simulator's; the torso's height
    from the soles is within millimetres (the contacts' penetration). Its spread is noise on the
    delta policy's height input; taken from the lower ankle instead it is 0.5 mm wider here."""
    import mujoco

    from locomanip.deploy.sim2sim import _Robot
    from locomanip.robot import g1

    ctrl = Controller(lower=exported / "lower.onnx", upper=exported / "upper.onnx")
    robot, est = _Robot(ctrl), KinematicEstimator(ctrl.joint_names)
    cmd = robot.hold_commands(ctrl, 0.7, 0.0)
    m, d = robot.model, robot.data
    torso, pelvis = m.body("torso_link").id, m.body("pelvis").id
    palms = [m.site(s).id for s in g1.HAND_SITES]
    z_err, hand_err, quat_err = [], [], []
    for _ in range(1000):
        st = robot.state()
        mujoco.mj_kinematics(m, d)  # the poses of this very state (the sensors lag a substep)
        e = est(Sample(0.0, d.qpos[robot.qadr].copy(), d.qvel[robot.dadr].copy(), d.xquat[pelvis].copy(), np.zeros(3)))
        r_t = d.xmat[torso].reshape(3, 3)
        want = np.stack([r_t.T @ (d.site_xpos[p] - d.xpos[torso]) for p in palms])
        z_err.append(float(e.torso_pos_w[2]) - d.xpos[torso][2])
        quat_err.append(1.0 - abs(float(np.dot(e.torso_quat_w, d.xquat[torso]))))
        hand_err.append(float(np.abs(e.hand_pos_torso - want).max()))
        robot.apply(ctrl.step(st, cmd))
    assert max(quat_err) < 1e-6 and max(hand_err) < 1e-5
    z = np.asarray(z_err[100:])  # after the start
    # the soles' spread depends on the gait of the lower policy the shipped delta's chain pins:
    # 1.44 mm under pretrained:lower@2cc46ec9 (1.93 mm from the lower ankle), 1.75 mm (mean
    # 1.45 mm) under @c673d7f3; single impacts press a sole into the floor by up to ~1 cm for a
    # step, so no bound on the maximum
    assert abs(z.mean()) < 0.002 and z.std() < 0.002, (z.mean(), z.std(), z.max())


def test_a_cart_schedule_on_the_robot_commands_the_drive():
    """``deploy robot commands=cart_push``: the schedule never saw the grasp, so it stayed at
    rest (v* = 0 for the whole run) while f* ramped; told of the grasp at the scenario's grasp
    time, it drives from the force ramp's end, the scenario's rule when the cart's speed is not
    measured."""
    from locomanip.deploy.robot.run import _scheduled
    from locomanip.scenarios import make
    from locomanip.scenarios.cart import CART, DRIVE_S, RAMP_END_S

    for name in ("cart_push", "cart_pull"):
        sc = make(name, delta=None, lower=None)
        v = {t: _scheduled(sc, t, 0.9).lin_vel_x_mps for t in np.arange(0.0, 20.0, 0.02).round(2)}
        assert v[round(RAMP_END_S - 0.1, 2)] == 0.0
        assert v[round(RAMP_END_S + 0.1, 2)] == CART[name]["v_mps"]
        assert v[round(RAMP_END_S + DRIVE_S + 0.1, 2)] == 0.0
