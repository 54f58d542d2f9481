"""Nothing unsafe reaches a motor: every input of the 50 Hz controller, corrupted with NaN, inf,
a huge value or a zero quaternion, on the upper, upper -> lower and delta -> upper -> lower
chains, gives a finite damping command with its reason, and the first clean tick after it is
exactly the tick the controller would have sent had the bad one never come (nothing it keeps
absorbed the bad value). Before these checks one NaN joint position gave NaN targets on 15-29
joints, and the NaN stayed in ``last_action`` for every later tick."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("onnxruntime")

from locomanip.deploy import Commands, Controller, RobotState
from locomanip.deploy.safety import SafetyLimits
from locomanip.robot import g1


@pytest.fixture(scope="module")
def exported(exported_pretrained):
    return exported_pretrained  # the shipped policies as ONNX (tests/conftest.py)


CHAINS = ("upper", "upper_lower", "delta_upper_lower")


def _controller(exp, chain: str) -> Controller:
    lower = None if chain == "upper" else exp / "lower.onnx"
    delta = exp / "delta.onnx" if chain == "delta_upper_lower" else None
    return Controller(lower=lower, upper=exp / "upper.onnx", delta=delta)


def _state(ctrl: Controller, k: int = 0) -> RobotState:
    """A plausible state near the default pose (``k`` moves it a little, tick by tick)."""
    rng = np.random.default_rng(k)
    n = len(ctrl.joint_names)
    q = ctrl.default + rng.normal(0, 0.02, n)
    return RobotState(joint_pos=q.astype(np.float32), joint_vel=rng.normal(0, 0.2, n).astype(np.float32),
                      imu_quat_wxyz=np.array([1.0, 0.01 * k, 0.0, 0.0]) / np.hypot(1.0, 0.01 * k),
                      imu_gyro=rng.normal(0, 0.1, 3), torso_pos_w=np.array([0.0, 0.0, 1.05]),
                      torso_quat_w=np.array([1.0, 0.0, 0.0, 0.0]),
                      hand_pos_torso=np.array([[0.3, 0.2, 0.1], [0.3, -0.2, 0.1]]),
                      hand_quat_torso=np.array([[1.0, 0.0, 0.0, 0.0]] * 2))  # fmt: skip


def _cmd(k: int = 0) -> Commands:
    return Commands(lin_vel_x=0.5, ang_vel_z=0.1 * (k % 3), force_n=20.0)


STATE_FIELDS = ("joint_pos", "joint_vel", "imu_quat_wxyz", "imu_gyro", "torso_pos_w", "torso_quat_w",
                "hand_pos_torso", "hand_quat_torso")  # fmt: skip
QUAT_FIELDS = ("imu_quat_wxyz", "torso_quat_w", "hand_quat_torso", "hand_goal_quat_torso")
COMMAND_FIELDS = ("lin_vel_x", "ang_vel_z", "force_n", "force_sign", "height_m", "hand_goal_pos_torso",
                  "hand_goal_quat_torso", "hand_ref_heading", "hand_target_w")  # fmt: skip
BAD = ("nan", "inf", "-inf", "huge", "zero_quat")


def _cases(fields):
    """(field, fault) pairs: every fault of every field, a zero quaternion only for quaternions."""
    return [(f, how) for f in fields for how in BAD if how != "zero_quat" or f in QUAT_FIELDS]


# which state fields each chain reads: the delta chain the torso pose, the shipped delta policy the palms' pose
CHAIN_STATE = {"upper": STATE_FIELDS[:4], "upper_lower": STATE_FIELDS[:4], "delta_upper_lower": STATE_FIELDS}


def _corrupt(value, how: str):
    a = np.array(value, dtype=np.float64, copy=True)
    if how == "zero_quat":
        return np.zeros_like(a)
    v = {"nan": np.nan, "inf": np.inf, "-inf": -np.inf, "huge": 1e6}[how]
    if a.ndim == 0:
        return float(v)
    a.reshape(-1)[-1] = v  # one element: a single bad channel must be caught, not only a whole bad array
    if how == "huge":
        a[...] = v
    return a


def _assert_safe_damp(ctrl: Controller, out, state) -> None:
    assert out.status.mode == "damp" and out.status.reasons, out.status
    for a in (out.q_des, out.kp, out.kd, out.effort_limit):
        assert np.isfinite(a).all()
    assert (out.kp == 0).all() and (out.kd > 0).all()
    lo, hi = ctrl.joint_range[:, 0], ctrl.joint_range[:, 1]
    assert ((out.q_des >= lo) & (out.q_des <= hi)).all()


def _assert_recovers(exp, chain: str, bad_tick) -> None:
    """Ticks clean, bad, clean against a controller that only saw the two clean ticks."""
    ctrl, ref = _controller(exp, chain), _controller(exp, chain)
    for c in (ctrl, ref):
        assert c.step(_state(c, 1), _cmd(1)).status.ok
    bad_tick(ctrl)
    a, b = ctrl.step(_state(ctrl, 2), _cmd(2)), ref.step(_state(ref, 2), _cmd(2))
    assert a.status.ok and b.status.ok
    np.testing.assert_array_equal(a.q_des, b.q_des)
    for stage in ref.last_action:
        np.testing.assert_array_equal(ctrl.last_action[stage], ref.last_action[stage])
    assert ctrl.ticks == ref.ticks == 2


@pytest.mark.parametrize(("chain", "field", "how"),
                         [(c, f, h) for c in CHAINS for f, h in _cases(CHAIN_STATE[c])])  # fmt: skip
def test_a_bad_state_gives_damping_and_the_next_clean_tick_is_clean(exported, chain, field, how):
    assert _controller(exported, "delta_upper_lower")._needs_hands  # the shipped delta reads the palms

    def bad(ctrl):
        state = _state(ctrl, 7)
        state = dataclasses.replace(state, **{field: _corrupt(getattr(state, field), how)})
        out = ctrl.step(state, _cmd(7))
        _assert_safe_damp(ctrl, out, state)
        assert field in " ".join(out.status.reasons)

    _assert_recovers(exported, chain, bad)


@pytest.mark.parametrize("chain", CHAINS)
@pytest.mark.parametrize(("field", "how"), _cases(COMMAND_FIELDS))
def test_a_bad_command_gives_damping_or_is_clamped_into_the_trained_range(exported, chain, field, how):
    """Non-finite commands and non-rotations damp; a huge finite command is clamped into
    what the policy was trained on (and reported), never passed through."""

    def bad(ctrl):
        cmd = _cmd(7)
        cmd = dataclasses.replace(cmd, **{field: _corrupt(getattr(cmd, field), how)})
        out = ctrl.step(_state(ctrl, 7), cmd)
        for a in (out.q_des, out.kp, out.kd):
            assert np.isfinite(a).all()
        if how == "huge" and field != "hand_goal_quat_torso":
            assert out.status.ok, out.status
            if field in ctrl.command_ranges or field in ("hand_goal_pos_torso", "hand_ref_heading"):
                assert any(field in c for c in out.status.clamped), out.status
            # the clamped tick moved the controller's state: the recovery check needs a clean start
            ctrl.reset()
            ctrl.step(_state(ctrl, 1), _cmd(1))
        else:
            _assert_safe_damp(ctrl, out, _state(ctrl, 7))
            assert field in " ".join(out.status.reasons)

    _assert_recovers(exported, chain, bad)


@pytest.mark.parametrize("chain", CHAINS)
def test_a_nan_policy_output_never_leaves_the_controller(exported, chain):
    """A policy that returns NaN (a corrupted ONNX file, an overflow) damps; its NaN is not
    kept as the next tick's last action."""

    class NaNOnce:
        def __init__(self, policy):
            self.policy, self.armed = policy, True

        def __getattr__(self, name):
            return getattr(self.policy, name)

        def __call__(self, obs):
            out = self.policy(obs)
            if self.armed:
                self.armed = False
                return np.full_like(out, np.nan)
            return out

    for stage in ("upper", "lower", "delta"):
        probe = _controller(exported, chain)
        if getattr(probe, stage) is None:
            continue

        def bad(ctrl, stage=stage):
            wrapped = NaNOnce(getattr(ctrl, stage))
            ctrl.swap(stage, wrapped)
            out = ctrl.step(_state(ctrl, 7), _cmd(7))
            _assert_safe_damp(ctrl, out, _state(ctrl, 7))
            assert f"{stage} policy output is not finite" in out.status.reasons

        _assert_recovers(exported, chain, bad)


def test_the_damping_command_holds_the_measured_pose_with_zero_stiffness(exported):
    ctrl = _controller(exported, "upper_lower")
    state = _state(ctrl, 3)
    q = np.array(state.joint_pos, dtype=np.float64)
    q[5] = np.nan
    out = ctrl.step(dataclasses.replace(state, joint_pos=q), _cmd())
    good = np.isfinite(q)
    np.testing.assert_allclose(out.q_des[good], q[good])
    assert out.q_des[5] == ctrl.default[5]  # no measurement: the default pose
    np.testing.assert_array_equal(out.kd, ctrl.kd)
    custom = Controller(lower=exported / "lower.onnx", upper=exported / "upper.onnx", limits=SafetyLimits(damping_kd=3.0))
    assert (custom.damping().kd == 3.0).all() and (custom.damping().kp == 0).all()


def test_a_finite_joint_beyond_its_range_and_a_dead_imu_damp(exported):
    ctrl = _controller(exported, "upper_lower")
    state = _state(ctrl)
    q = np.array(state.joint_pos, dtype=np.float64)
    k = ctrl.joint_names.index("left_knee_joint")
    q[k] = ctrl.joint_range[k, 1] + 0.3  # past the margin (0.2 rad)
    out = ctrl.step(dataclasses.replace(state, joint_pos=q), _cmd())
    assert not out.status.ok and "outside the joint range" in out.status.reasons[0]
    q[k] = ctrl.joint_range[k, 1] + 0.1  # within the margin: an encoder a little past its stop
    assert ctrl.step(dataclasses.replace(state, joint_pos=q), _cmd()).status.ok
    out = ctrl.step(dataclasses.replace(state, imu_quat_wxyz=np.zeros(4)), _cmd())
    assert not out.status.ok and "imu_quat_wxyz" in out.status.reasons[0]


def test_a_clean_tick_sends_the_policies_targets_unchanged(exported):
    """The checks change nothing on a clean tick: the targets are default + scale * action,
    with the stiffness the policies were trained with."""
    ctrl = _controller(exported, "upper_lower")
    out = ctrl.step(_state(ctrl), _cmd())
    assert out.status.ok and not out.status.clamped
    want = ctrl.default.copy()
    for p in ctrl.policies:
        want[ctrl.index[p.stage]] += p.action_scale * ctrl.last_action[p.stage].astype(np.float64)
    np.testing.assert_allclose(out.q_des, want)
    np.testing.assert_array_equal(out.kp, ctrl.kp)


from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_ANY_FLOAT = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32), st.floats(-3.0, 3.0, width=32))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), chain=st.sampled_from(CHAINS))
def test_any_input_gives_finite_targets_and_a_consistent_status(exported, data, chain):
    """Random inputs, each field either plausible or arbitrary (NaN, inf, subnormal, huge):
    the targets and gains are always finite; a tick either runs with the policies' stiffness
    or damps with zero stiffness and a reason."""
    ctrl = _CACHE.setdefault(chain, _controller(exported, chain))
    ctrl.reset()
    state, cmd = _state(ctrl, 0), _cmd(0)
    for name in (*STATE_FIELDS, *COMMAND_FIELDS):
        target = state if name in STATE_FIELDS else cmd
        if data.draw(st.booleans(), label=f"corrupt {name}"):
            shape = np.shape(getattr(target, name))
            values = data.draw(st.lists(_ANY_FLOAT, min_size=int(np.prod(shape)), max_size=int(np.prod(shape))),
                               label=name)  # fmt: skip
            new = np.array(values, dtype=np.float64).reshape(shape) if shape else float(values[0])
            target = dataclasses.replace(target, **{name: new})
            state, cmd = (target, cmd) if name in STATE_FIELDS else (state, target)
    for _ in range(2):  # the second tick reads whatever the first kept
        out = ctrl.step(state, cmd)
        for a in (out.q_des, out.kp, out.kd, out.effort_limit):
            assert np.isfinite(a).all()
        if out.status.ok:
            np.testing.assert_array_equal(out.kp, ctrl.kp)
            assert all(np.isfinite(a).all() for a in ctrl.last_action.values())
        else:
            assert (out.kp == 0).all() and out.status.reasons


_CACHE: dict[str, Controller] = {}
