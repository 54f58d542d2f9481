"""Deployment (issue: deployment): the numpy + onnxruntime controller against training.

The golden trace: along a rollout of the lower stage's training env (frozen upper policy,
force command, randomisation on), the deploy observation builder, fed only what a robot
provides (joint positions and velocities, the IMU quaternion and gyro) and the commands,
reproduces every policy's training observation; the controller's ONNX actions equal the torch
policies' actions.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

pytestmark = pytest.mark.smoke  # trains tiny policies

pytest.importorskip("onnxruntime")

from locomanip.deploy import Commands, Controller, RobotState
from locomanip.deploy.observations import delta_height_error
from locomanip.export import export, frozen_chain
from locomanip.transforms.force_command import find_force_command
from tests.helpers import smoke_cfg


def _train_and_export(tmp_path_factory, name: str, *overrides: str):
    """A smoke-trained lower policy (with ``overrides``) and ``pretrained:upper``, exported."""
    from locomanip.factory import train

    tmp = tmp_path_factory.mktemp(name)
    run = train(smoke_cfg(tmp / "lower_run", *overrides, stage="lower"))
    export(str(run), tmp / "exp")
    export("pretrained:upper", tmp / "exp")
    return run, tmp / "exp"


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    return _train_and_export(tmp_path_factory, "deploy")


@pytest.fixture(scope="module")
def exported_ema(tmp_path_factory):
    """A lower policy trained with the frozen arms low-passed (stage.upper_action_ema=0.5)."""
    return _train_and_export(tmp_path_factory, "deploy_ema", "stage.upper_action_ema=0.5")


@pytest.fixture(scope="module")
def exported_sign(tmp_path_factory):
    """A lower policy whose push/pull sign input reads 0 while f* = 0 (stage.force.sign_obs)."""
    return _train_and_export(tmp_path_factory, "deploy_sign", "stage.force.sign_obs=with_force")


SQUAT = ("stage.height.enabled=true", "stage.height.posture=true", "stage.height.rate_mps=0.5", "stage.height.period_s=0.3",
         "stage.height.stance_rad=[0.0,0.33,-0.155]",
         "stage.policy_obs=[joint_pos_rel,joint_vel,base_ang_vel_b,projected_gravity_b,last_action,velocity_command,"
         "force_command,force_sign,height_command]")  # fmt: skip


@pytest.fixture(scope="module")
def exported_squat(tmp_path_factory):
    """A height-commanded lower policy with the squat's posture prior (stage.height.posture)."""
    return _train_and_export(tmp_path_factory, "deploy_squat", *SQUAT)


def _robot_state(env, i: int) -> RobotState:
    s = env.state
    return RobotState(
        joint_pos=s.joint_pos[i].numpy(), joint_vel=s.joint_vel[i].numpy(),
        imu_quat_wxyz=s.sensor("imu_quat_w")[i].numpy(),
        imu_gyro=s.base_ang_vel_b[i].numpy(),
    )  # fmt: skip


def _commands(env, fc, i: int) -> Commands:
    vel, goal = env.task.command("velocity"), env.task.command("hand_goal")
    height = env.task.command_manager.terms.get("height")
    return Commands(lin_vel_x=float(vel.lin_vel_x[i]), ang_vel_z=float(vel.ang_vel_z[i]),
                    force_n=float(fc.force[i]), force_sign=float(fc.rule.sign[i]),
                    hand_goal_pos_torso=goal.pos[i].numpy(), hand_goal_quat_torso=goal.quat[i].numpy(),
                    **({"height_m": float(height.height_m[i])} if height is not None else {}))  # fmt: skip


@pytest.mark.parametrize("which", ["exported", "exported_ema", "exported_sign", "exported_squat"])
def test_golden_trace_observations_and_actions_match_training(which, request):
    """Also with the arm filter (``exported_ema``): the controller reads it from the lower
    policy's metadata and filters the upper policy's output as training did. And with the
    sign input zeroed while f* = 0 (``exported_sign``): the user still sets the sign, the
    builder reads the rule from the metadata. And with the squat's posture prior
    (``exported_squat``): the default pose of joint_pos_rel and of the PD targets follows h*."""
    from locomanip.factory import compose, make_training_env, to_typed
    from locomanip.rl.policy import load_actor
    from locomanip.stages.lower import UPPER_KEYS

    run, exp = request.getfixturevalue(which)
    ema = 0.5 if which == "exported_ema" else 1.0
    ctrl = Controller(lower=exp / "lower.onnx", upper=exp / "upper.onnx")
    assert ctrl.action_ema == {"upper": ema}
    sign_obs = "with_force" if which == "exported_sign" else "always"
    cfg = to_typed(compose(["stage=lower", "env.num_envs=4", f"stage.upper_action_ema={ema}",
                            f"stage.force.sign_obs={sign_obs}", *(SQUAT if which == "exported_squat" else ())]))  # fmt: skip
    cfg.stage.velocity.period_s = 0.5  # several commands inside the trace
    cfg.stage.force.f_max_init_n = 30.0  # forces of 0 N (p = 0.1) and above in the trace
    env = make_training_env(cfg, seed=5)
    base = env.base_env
    fc = find_force_command(env)
    fp = next(t for t in env.transform.transforms if hasattr(t, "frozen_action"))
    lower = load_actor(str(run))
    td = env.reset()
    checked, seen_zero_force, seen_force, seen_squat = 0, False, False, False
    for step in range(60):
        with torch.no_grad():
            td["action"] = lower.net(td["policy_obs"])[0] * 3.0  # large enough to clip sometimes
        td = env.step(td)["next"]
        upper_obs = torch.cat([td[UPPER_KEYS[k]] for k in load_actor("pretrained:upper").obs_keys], -1)
        for i in range(env.num_envs):
            if td["done"][i]:
                continue
            ctrl.last_action = {"lower": base.action[i, :15].numpy().copy(), "upper": base.action[i, 15:].numpy().copy()}
            state, cmd = _robot_state(base, i), _commands(base, fc, i)
            seen_zero_force |= cmd.force_n == 0
            seen_force |= cmd.force_n > 0
            np.testing.assert_allclose(ctrl.observation("lower", state, cmd), td["policy_obs"][i].numpy(), atol=2e-6, rtol=0)
            np.testing.assert_allclose(ctrl.observation("upper", state, cmd), upper_obs[i].numpy(), atol=2e-6, rtol=0)
            if step % 10 == 0:  # the controller's actions against torch's, from the same inputs
                out = ctrl.step(state, cmd)
                assert out.status.ok, out.status
                with torch.no_grad():
                    a_low = lower.net(td["policy_obs"][i : i + 1])[0][0].clamp(-10, 10)
                    a_up = fp.frozen_action(td[i : i + 1])[0].clamp(-10, 10)
                np.testing.assert_allclose(ctrl.last_action["lower"], a_low.numpy(), atol=1e-5)
                np.testing.assert_allclose(ctrl.last_action["upper"], a_up.numpy(), atol=1e-5)
                want = base.default_ctrl.numpy().copy()
                if base.task.pose_offset is not None:
                    want += base.task.pose_offset[i].double().numpy()
                    seen_squat |= float(base.task.pose_offset[i].abs().max()) > 0.05
                want[:15] += 0.1 * a_low.double().numpy()
                want[15:] += 0.5 * a_up.double().numpy()
                np.testing.assert_allclose(out.q_des, want, atol=1e-5)
            checked += 1
    assert checked > 150
    if which == "exported_sign":  # both cases of the rule occurred in the trace
        assert seen_zero_force and seen_force
    if which == "exported_squat":  # the actions were checked mid-squat, not only standing
        assert seen_squat and ctrl.lower.posture is not None
    else:
        assert ctrl.lower.posture is None


def test_metadata_round_trips_and_is_complete(exported):
    from locomanip.deploy.policy import OnnxPolicy
    from locomanip.export import read_metadata
    from locomanip.robot import g1

    _, exp = exported
    for stage, joints, scale in (("lower", g1.LOWER_JOINTS, 0.1), ("upper", g1.UPPER_JOINTS, 0.5)):
        p = OnnxPolicy(exp / f"{stage}.onnx")
        import json

        assert read_metadata(exp / f"{stage}.onnx") == json.loads((exp / f"{stage}.json").read_text()) == p.meta
        assert p.joint_names == list(joints) and p.action_scale == scale
        idx = [g1.JOINT_NAMES.index(j) for j in joints]
        np.testing.assert_array_equal(p.kp, g1.KP[idx])
        np.testing.assert_array_equal(p.kd, g1.KD[idx])
        np.testing.assert_array_equal(p.effort_limit, g1.EFFORT_LIMIT[idx])
        np.testing.assert_array_equal(p.default64, g1.DEFAULT_JOINT_POS[idx])
        assert p.meta["rate_hz"] == 50.0 and p.meta["opset"] >= 17
        spans = [(e["start"], e["stop"]) for e in p.layout]
        assert spans[0][0] == 0 and spans[-1][1] == p.obs_dim
        assert all(a[1] == b[0] for a, b in zip(spans, spans[1:]))
        assert all(e["unit"] != "?" and e["frame"] != "?" for e in p.layout)


def test_controller_refuses_a_wrong_policy(exported):
    _, exp = exported
    with pytest.raises(ValueError, match="is a 'upper' policy, expected 'lower'"):
        Controller(lower=exp / "upper.onnx", upper=exp / "upper.onnx")
    with pytest.raises(ValueError, match="is a 'lower' policy, expected 'delta'"):
        Controller(lower=exp / "lower.onnx", upper=exp / "upper.onnx", delta=exp / "lower.onnx")


class _Amplified:
    """An exported policy whose outputs are multiplied by ``gain`` (a smoke policy's offsets are
    tiny); everything else is the policy's."""

    def __init__(self, policy, gain: float) -> None:
        self.policy, self.gain = policy, gain

    def __getattr__(self, name):
        return getattr(self.policy, name)

    def __call__(self, obs):
        return self.policy(obs) * np.float32(self.gain)


@pytest.fixture(scope="module")
def exported_delta(tmp_path_factory):
    """A smoke-trained delta policy over a smoke-trained lower one, all three exported."""
    from locomanip.factory import train
    from tests.helpers import smoke_lower_policy

    tmp = tmp_path_factory.mktemp("deploy_delta")
    lower = smoke_lower_policy()
    run = train(smoke_cfg(tmp / "delta_run", stage="delta"))
    for ref in (str(run), lower, "pretrained:upper"):
        export(ref, tmp / "exp")
    return run, lower, tmp / "exp"


GAIT_LOWER_OBS = ["joint_pos_rel", "joint_vel", "base_ang_vel_b", "projected_gravity_b", "last_action",
                  "velocity_command", "force_command", "force_sign", "gait_phase"]


@pytest.fixture(scope="module")
def exported_delta_fb(tmp_path_factory):
    """experiment=delta_integral (the gait clock, the hand-height errors and their integral
    as inputs; experiment=delta and one more) over a smoke lower policy with the gait clock,
    all three exported."""
    from locomanip.factory import train

    tmp = tmp_path_factory.mktemp("deploy_delta_fb")
    o = ",".join(GAIT_LOWER_OBS)
    lower = str(train(smoke_cfg(tmp / "lower", "stage.gait.enabled=true", f"stage.policy_obs=[{o}]",
                                f"stage.critic_obs=[{o}]", stage="lower")))  # fmt: skip
    # squat_share=0: experiment=delta's squat policy (pretrained:lower_squat) does not share this smoke lower's inputs
    run = train(smoke_cfg(tmp / "delta_run", "experiment=delta_integral", "iterations=2", f"stage.lower_policy={lower}",
                          "stage.squat_share=0", stage="delta"))  # fmt: skip
    # experiment=delta pins the upper it names (pretrained:upper@aa1cbfa1), which a newer
    # pretrained:upper file is not: export the delta's own chain
    for ref in (str(run), lower, frozen_chain(str(run))["upper"]):
        export(ref, tmp / "exp")
    return run, lower, tmp / "exp"


@pytest.fixture(scope="module")
def exported_delta_fb_window(exported_delta_fb, tmp_path_factory):
    """``exported_delta_fb``'s lower, a delta whose integral adds only errors within 5 cm
    (``stage.target.integral_window_m``), exported with its chain."""
    from locomanip.factory import train

    _, lower, _ = exported_delta_fb
    tmp = tmp_path_factory.mktemp("deploy_delta_fb_window")
    run = train(smoke_cfg(tmp / "delta_run", "experiment=delta_integral", "iterations=2", f"stage.lower_policy={lower}",
                          "stage.squat_share=0", f"stage.target.integral_window_m={WINDOW_M}", stage="delta"))  # fmt: skip
    for ref in (str(run), lower, frozen_chain(str(run))["upper"]):
        export(ref, tmp / "exp")
    return run, lower, tmp / "exp"


WINDOW_M = 0.05


@pytest.mark.parametrize("which", ["exported_delta", "exported_delta_fb", "exported_delta_fb_window"])
def test_delta_chain_golden_trace_matches_training(which, request):
    """The delta -> upper -> lower chain against the delta stage's training env: the delta
    policy's observation equals training's, and the joint targets the controller sends (after
    F, the heading -> torso conversion and both frozen policies) equal the actions the env
    applied in the same state. ``exported_delta_fb``: also the gait clock and the hand-height
    errors, which the builder makes from the torso pose and the palms' torso-frame positions;
    ``_window``: the integral adds only errors within the window, on both sides."""
    from locomanip.factory import compose, make_training_env, to_typed
    from locomanip.mdp.math import yaw_of
    from locomanip.rl.policy import load_actor

    run, lower, exp = request.getfixturevalue(which)
    fb, window = which.startswith("exported_delta_fb"), which.endswith("_window")
    ctrl = Controller(lower=exp / "lower.onnx", upper=exp / "upper.onnx", delta=exp / "delta.onnx")
    ctrl.swap("delta", _Amplified(ctrl.delta, 3.0))  # as the env's actions below: large offsets, so F matters
    cfg = to_typed(compose(["stage=delta", "env.num_envs=4", f"stage.lower_policy={lower}",
                            *(["experiment=delta_integral", "stage.squat_share=0"] if fb else []),
                            *([f"stage.target.integral_window_m={WINDOW_M}"] if window else [])]))  # fmt: skip
    assert ctrl._integral_window_m == (WINDOW_M if window else None)  # from the export's metadata
    if fb:
        assert {"gait_phase", "delta_height_error", "delta_height_error_integral"} <= set(cfg.stage.policy_obs)
    cfg.stage.velocity.period_s = 0.5
    env = make_training_env(cfg, seed=3)
    base = env.base_env
    fc = find_force_command(env)
    delta = load_actor(str(run))
    td = env.reset()
    checked = 0
    before = torch.zeros(env.num_envs, 2)  # the integral one step back: the controller's last clean tick
    outside = inside = 0  # errors the window leaves out and takes in, where the integral is compared
    for step in range(40):
        # the controller's tick from the state the env is about to act in
        ticks = []
        for i in range(env.num_envs):
            s = base.state
            state = RobotState(joint_pos=s.joint_pos[i].numpy(), joint_vel=s.joint_vel[i].numpy(),
                               imu_quat_wxyz=s.sensor("imu_quat_w")[i].numpy(), imu_gyro=s.base_ang_vel_b[i].numpy(),
                               torso_pos_w=s.torso_pos_w[i].numpy(), torso_quat_w=s.torso_quat_w[i].numpy(),
                               hand_pos_torso=s.hand_pos_torso()[i].numpy(), hand_quat_torso=s.hand_quat_torso()[i].numpy())  # fmt: skip
            ctrl.ticks = int(base.episode_step[i])  # the env's gait clock counts its own episode's steps
            goal, dc = base.task.command("hand_goal"), base.task.command("delta")
            cmd = _commands(base, fc, i)
            cmd.hand_ref_heading = torch.cat((goal.pos[i, :, :2], yaw_of(goal.quat[i])[:, None]), -1).numpy()
            cmd.hand_target_w = dc.target[i].numpy()
            ctrl.last_action = {"lower": base.action[i, :15].numpy().copy(), "upper": base.action[i, 15:].numpy().copy(),
                                "delta": dc.action[i].numpy().copy()}  # fmt: skip
            ctrl.height_error_integral = before[i].numpy().copy()
            if fb and ctrl.ticks > 0:
                e = np.abs(delta_height_error(state, cmd))
                outside, inside = outside + int((e > WINDOW_M).sum()), inside + int((e <= WINDOW_M).sum())
            # fb: the float32 clock's sin / cos differ from training's by up to ~2e-6 past 40 steps
            np.testing.assert_allclose(ctrl.observation("delta", state, cmd), td["policy_obs"][i].numpy(),
                                       atol=5e-6 if fb else 2e-6, rtol=0)  # fmt: skip
            ticks.append(ctrl.step(state, cmd).q_des)
        with torch.no_grad():
            td["action"] = delta.net(td["policy_obs"])[0] * 3.0
        before = base.task.command("delta").height_error_int.clone()
        td = env.step(td)["next"]
        for i in range(env.num_envs):
            if td["done"][i]:
                continue
            want = base.default_ctrl.numpy().copy()
            want[:15] += 0.1 * base.action[i, :15].double().numpy()
            want[15:] += 0.5 * base.action[i, 15:].double().numpy()
            np.testing.assert_allclose(ticks[i], want, atol=5e-5)
            checked += 1
    assert checked > 100
    if fb:  # the integral input was compared at values that tell a wrong sum from a right one
        assert before.abs().max() > 1e-3
        assert outside > 0 and inside > 0  # errors on both sides of the window were compared


def test_delta_controller_needs_the_torso_pose(exported_delta):
    _, _, exp = exported_delta
    ctrl = Controller(lower=exp / "lower.onnx", upper=exp / "upper.onnx", delta=exp / "delta.onnx")
    state = RobotState(joint_pos=np.zeros(29), joint_vel=np.zeros(29), imu_quat_wxyz=np.array([1.0, 0, 0, 0]),
                       imu_gyro=np.zeros(3))  # fmt: skip
    out = ctrl.step(state, Commands())  # a robot loop gets the damping command and the reason, not an exception
    assert out.status.mode == "damp" and "torso_pos_w is missing" in out.status.reasons
    assert (out.kp == 0).all() and np.isfinite(out.q_des).all()


def test_sim2sim_smoke_run_completes(exported, tmp_path):
    from locomanip.deploy.sim2sim import main as sim2sim

    run, _ = exported
    out = sim2sim({"scenario": "walk", "lower": str(run), "upper": "pretrained:upper", "duration_s": "1",
                   "out": str(tmp_path / "s2s")})  # fmt: skip
    import json

    r = json.loads((out / "sim2sim.json").read_text())
    assert r["physics"] == {"dt_s": 0.002, "substeps": 10}
    for k in ("duration_s", "fell", "lin_vel_error_mps", "hand_height_oscillation_m"):
        assert k in r and k in r["training_side"]
    assert 0 < r["duration_s"] <= 1.0
    from locomanip.robot.model import build_model

    assert build_model("floating")[0].opt.timestep == 0.005  # training's cached model untouched
    assert (out / "sim2sim.png").stat().st_size > 0 and (out / "sim2sim.rrd").stat().st_size > 0


def test_sim2sim_training_side_uses_the_checkpoints_observations(tmp_path):
    """A lower policy trained with the gait clock (experiment=lower: 2 more inputs) runs
    on the training side too; it used to be built from the default stage (55 inputs, not 57)."""
    from locomanip.deploy.sim2sim import run_training_side
    from locomanip.factory import train

    run = train(smoke_cfg(tmp_path / "walk", "experiment=lower", "iterations=1", stage="lower"))
    r = run_training_side(str(run), "pretrained:upper", "walk", 0.5)
    assert 0 < r["duration_s"] <= 0.5 and "lin_vel_error_mps" in r


def test_sim2sim_rejects_unknown_scenarios():
    from locomanip.deploy.sim2sim import main as sim2sim

    with pytest.raises(ValueError, match=r"scenario='run'; allowed: \['squat', 'stand', 'walk', 'cart_push', 'cart_pull'\]"):
        sim2sim({"scenario": "run"})
    with pytest.raises(ValueError, match="scenario=cart_push needs delta=<ref>"):
        sim2sim({"scenario": "cart_push", "lower": "x.onnx"})


def test_gait_phase_observation_matches_training(tmp_path):
    """With the gait clock on, the controller's clock gives the training env's gait phase."""
    from locomanip.factory import make_training_env, train

    obs = ["joint_pos_rel", "joint_vel", "base_ang_vel_b", "projected_gravity_b", "last_action",
           "velocity_command", "force_command", "force_sign", "gait_phase"]
    over = ["stage.gait.enabled=true", f"stage.policy_obs=[{','.join(obs)}]", f"stage.critic_obs=[{','.join(obs)}]"]
    run = train(smoke_cfg(tmp_path / "run", *over, stage="lower"))
    export(str(run), tmp_path / "exp")
    export("pretrained:upper", tmp_path / "exp")
    ctrl = Controller(lower=tmp_path / "exp" / "lower.onnx", upper=tmp_path / "exp" / "upper.onnx")
    from locomanip.factory import compose, to_typed

    cfg = to_typed(compose(["stage=lower", "env.num_envs=1", *over]))
    env = make_training_env(cfg, seed=1)
    base = env.base_env
    fc = find_force_command(env)
    td = env.reset()
    for k in range(1, 30):
        td["action"] = torch.zeros(1, 15)
        td = env.step(td)["next"]
        ctrl.ticks = k
        ctrl.last_action = {"lower": base.action[0, :15].numpy().copy(), "upper": base.action[0, 15:].numpy().copy()}
        o = ctrl.observation("lower", _robot_state(base, 0), _commands(base, fc, 0))
        np.testing.assert_allclose(o[-2:], td["policy_obs"][0, -2:].numpy(), atol=2e-6, rtol=0)


def test_sim2sim_runs_the_delta_chain(exported_delta, tmp_path):
    """``delta=<ref>``: the three-policy chain in the 2 ms x 10 model, the lower policy taken
    from the delta checkpoint, with the delta stage's loop as the training side."""
    import json

    from locomanip.deploy.sim2sim import main as sim2sim

    run, lower, _ = exported_delta
    out = sim2sim({"scenario": "walk", "delta": str(run), "duration_s": "1", "out": str(tmp_path / "s2s")})
    r = json.loads((out / "sim2sim.json").read_text())
    assert r["delta"] == str(run) and r["lower"] == frozen_chain(str(run))["lower"] and r["lower"].startswith(lower)
    assert (out / "exported" / "delta.onnx").exists()
    for k in ("duration_s", "fell", "lin_vel_error_mps", "hand_height_oscillation_m"):
        assert k in r and k in r["training_side"]
    assert 0 < r["duration_s"] <= 1.0 and 0 < r["training_side"]["duration_s"] <= 1.0


def test_sim2sim_cart_push_runs_the_chain_on_the_cart(exported_delta, tmp_path):
    """The cart in the 2 ms x 10 model: the palms are welded at 2 s, and the numbers of the
    training-side cart scenario come out on both sides."""
    import json

    from locomanip.deploy.sim2sim import main as sim2sim

    run, _, _ = exported_delta
    out = sim2sim({"scenario": "cart_push", "delta": str(run), "duration_s": "4", "out": str(tmp_path / "cart")})
    r = json.loads((out / "sim2sim.json").read_text())
    for k in ("duration_s", "fell", "cart_displacement_m", "hand_force_n", "hand_height_error_m"):
        assert k in r and k in r["training_side"]
    assert r["grasped"] is True and r["duration_s"] > 2.0
    assert abs(r["hand_height_error_m"]) < 0.5


def test_sim2sim_squat_runs_the_chain_on_a_posture_policy(exported_squat, tmp_path):
    """``scenario=squat``: h* lowers 10 cm from 4 s as in the training-side scenario; the
    controller moves the legs' default pose by the lower policy's posture, so even a tiny policy
    lowers the torso, and both sides report the squat's numbers."""
    import json

    from locomanip.deploy.sim2sim import main as sim2sim
    from locomanip.factory import train

    lower_run, _ = exported_squat
    delta = train(smoke_cfg(tmp_path / "delta", f"stage.lower_policy={lower_run}", stage="delta"))
    with pytest.raises(ValueError, match="scenario=squat needs delta"):
        sim2sim({"scenario": "squat", "lower": str(lower_run)})
    out = sim2sim({"scenario": "squat", "delta": str(delta), "lower": str(lower_run), "duration_s": "7.5",
                   "out": str(tmp_path / "s2s")})  # fmt: skip
    r = json.loads((out / "sim2sim.json").read_text())
    for k in ("torso_drop_m", "hand_height_error_m", "fell"):
        assert k in r and k in r["training_side"]
    # the tiny policy stands through it in the controller (it falls on the training side at 4.8 s)
    assert not r["fell"] and r["torso_drop_m"] > 0.05


def test_sim2sim_with_a_delta_runs_the_upper_and_lower_it_was_trained_over(monkeypatch, tmp_path):
    """``deploy sim2sim delta=<ref>`` without upper= or lower= exports the frozen policies the
    delta's run pinned, not whatever ``pretrained:upper`` is now (a newer upper policy is another
    policy for the delta); ``export checkpoint=<delta>`` writes the same three files."""
    from locomanip import export as export_mod
    from locomanip.deploy import sim2sim

    class Exported(Exception):
        pass

    seen = []

    def record(ref, out):
        seen.append(str(ref))
        if len(seen) == 3:
            raise Exported
        return ref

    monkeypatch.setattr(export_mod, "as_onnx", record)
    with pytest.raises(Exported):
        sim2sim.main({"scenario": "walk", "delta": "pretrained:delta", "out": str(tmp_path / "s2s")})
    chain = export_mod.frozen_chain("pretrained:delta")
    assert seen == [chain["lower"], chain["upper"], "pretrained:delta"]
    assert chain["upper"].startswith("pretrained:upper@") and chain["lower"].startswith("pretrained:lower@")
    monkeypatch.undo()
    export_mod.main(["checkpoint=pretrained:delta", f"out={tmp_path / 'exp'}"])
    assert {p.name for p in (tmp_path / "exp").glob("*.onnx")} == {"delta.onnx", "upper.onnx", "lower.onnx"}
