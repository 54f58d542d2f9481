"""upper_query=per_arm (ours): each arm's action from a query in which the other arm mirrors it."""

import numpy as np
import pytest
import torch

from locomanip.factory import compose, make_training_env, to_typed
from locomanip.mdp.goals import mirror_pose
from locomanip.mdp.math import quat_from_euler_xyz
from locomanip.mdp.observations import encode_quat
from locomanip.rl.per_arm import PerArmQuery
from locomanip.rl.policy import load_actor
from locomanip.robot import g1

SIGN = torch.as_tensor(g1.ARM_MIRROR_SIGN, dtype=torch.float32)


def _obs(q_l, q_r, v_l, v_r, a_l, a_r, pos, quat):
    goal = torch.cat((pos.flatten(1), encode_quat(quat, "rot6d")), -1)
    return torch.cat((q_l, q_r, v_l, v_r, a_l, a_r, goal), -1)


def _random_pose(n, gen):
    pos = torch.rand(n, 3, generator=gen) * 0.3 + torch.tensor([0.2, 0.1, -0.1])
    rpy = (torch.rand(n, 3, generator=gen) - 0.5) * 2.0
    return pos, quat_from_euler_xyz(rpy[:, 0], rpy[:, 1], rpy[:, 2])


def test_per_arm_query_mirrors_the_other_arm_and_changes_nothing_on_a_symmetric_input():
    actor = load_actor("pretrained:upper")
    wrap = PerArmQuery(actor.net, actor.obs_keys, actor.obs_dims)
    gen = torch.Generator().manual_seed(0)
    n = 5
    q_l, v_l, a_l = (torch.randn(n, 7, generator=gen) * 0.3 for _ in range(3))
    p_l, quat_l = _random_pose(n, gen)
    p_m, quat_m = mirror_pose(p_l, quat_l)  # the left goal's mirror image, by its own function
    sym = _obs(q_l, q_l * SIGN, v_l, v_l * SIGN, a_l, a_l * SIGN, torch.stack((p_l, p_m), 1), torch.stack((quat_l, quat_m), 1))
    # a mirror-symmetric situation is left as it is: the wrapper's action is the network's
    torch.testing.assert_close(wrap.symmetric(sym, 0), sym, atol=1e-6, rtol=0)
    torch.testing.assert_close(wrap.symmetric(sym, 1), sym, atol=1e-6, rtol=0)
    torch.testing.assert_close(wrap(sym)[0], actor.net(sym)[0], atol=1e-5, rtol=0)
    # an asymmetric one: the left arm's action is the network's on the left's mirrored situation,
    # and no input of the right arm changes it
    q_r, v_r, a_r = (torch.randn(n, 7, generator=gen) * 0.3 for _ in range(3))
    p_r, quat_r = _random_pose(n, gen)
    p_r = p_r * torch.tensor([1.0, -1.0, 1.0])
    asym = _obs(q_l, q_r, v_l, v_r, a_l, a_r, torch.stack((p_l, p_r), 1), torch.stack((quat_l, quat_r), 1))
    loc = wrap(asym)[0]
    torch.testing.assert_close(loc[:, :7], actor.net(sym)[0][:, :7], atol=1e-5, rtol=0)
    other = _obs(q_l, q_r * 0.5, v_l, -v_r, a_l, a_r + 1.0, torch.stack((p_l, p_r + 0.05), 1), torch.stack((quat_l, quat_l), 1))
    torch.testing.assert_close(wrap(other)[0][:, :7], loc[:, :7], atol=1e-5, rtol=0)
    assert (actor.net(other)[0][:, :7] - actor.net(asym)[0][:, :7]).abs().max() > 1e-3  # the plain query does change
    # and the right arm's action is the network's on the right's mirrored situation
    p_rm, quat_rm = mirror_pose(p_r, quat_r)
    sym_r = _obs(q_r * SIGN, q_r, v_r * SIGN, v_r, a_r * SIGN, a_r, torch.stack((p_rm, p_r), 1), torch.stack((quat_rm, quat_r), 1))
    torch.testing.assert_close(loc[:, 7:], actor.net(sym_r)[0][:, 7:], atol=1e-5, rtol=0)


def test_lower_stage_drives_the_arms_by_per_arm_queries():
    cfg = to_typed(compose(["stage=lower", "env.num_envs=3", "stage.randomization.enabled=false", "stage.upper_query=per_arm"]))
    env = make_training_env(cfg)
    td = env.reset()
    upper = load_actor("pretrained:upper")
    obs = torch.cat([td[k] for k in ("upper_joint_pos_rel", "upper_joint_vel", "upper_last_action", "hand_goal_torso")], -1)
    expected = PerArmQuery(upper.net, upper.obs_keys, upper.obs_dims)(obs)[0].detach()
    td["action"] = torch.zeros(3, 15)
    env.step(td)
    base = env.base_env
    torch.testing.assert_close(base.sim.field("ctrl")[:, 15:], base.default_ctrl[15:] + 0.5 * expected.double().clamp(-10, 10))
    import pytest

    with pytest.raises(ValueError, match="stage.upper_query='both'"):
        to_typed(compose(["stage=lower", "stage.upper_query=both"]))


def test_the_deployed_per_arm_query_is_the_trained_one(exported_pretrained):
    """The robot side asks the exported upper policy per arm (numpy, one ONNX call on two
    mirrored inputs) and gets the action the training env's PerArmQuery gets from the torch
    network, on an input whose arms differ."""
    pytest.importorskip("onnxruntime")
    from locomanip.deploy.per_arm import PerArmPolicy
    from locomanip.deploy.policy import OnnxPolicy

    onnx = OnnxPolicy(exported_pretrained / "upper.onnx")
    from locomanip.export import frozen_chain

    actor = load_actor(frozen_chain("pretrained:delta")["upper"])  # the exported chain's upper
    wrap = PerArmQuery(actor.net, actor.obs_keys, actor.obs_dims)
    gen = torch.Generator().manual_seed(1)
    q_l, q_r, v_l, v_r, a_l, a_r = (torch.randn(1, 7, generator=gen) * 0.3 for _ in range(6))
    (p_l, quat_l), (p_r, quat_r) = _random_pose(1, gen), _random_pose(1, gen)
    obs = _obs(q_l, q_r, v_l, v_r, a_l, a_r, torch.stack((p_l, p_r * torch.tensor([1.0, -1.0, 1.0])), 1),
               torch.stack((quat_l, quat_r), 1))[0]  # fmt: skip
    want = wrap(obs[None])[0][0].detach().numpy()
    got = PerArmPolicy(onnx)(obs.numpy())
    np.testing.assert_allclose(got, want, atol=1e-4)
    assert np.abs(got - onnx(obs.numpy())).max() > 1e-3  # the single query differs on it


def test_the_controller_asks_the_upper_policy_as_the_delta_was_trained(exported_pretrained):
    """A delta exported with ``query_of: {upper: per_arm}`` makes the controller run the upper
    policy per arm; the lower's own entry (joint) does not override the delta's; an unknown
    query is refused before any tick."""
    pytest.importorskip("onnxruntime")
    import copy

    from locomanip.deploy import Controller
    from locomanip.deploy.per_arm import PerArmPolicy
    from locomanip.deploy.policy import OnnxPolicy

    def delta_with(query):
        d = OnnxPolicy(exported_pretrained / "delta.onnx")
        d.meta = copy.deepcopy(d.meta) | {"query_of": {"upper": query}}
        return d

    up, lo = exported_pretrained / "upper.onnx", exported_pretrained / "lower.onnx"
    assert OnnxPolicy(lo).meta["query_of"] == {"upper": "joint"}
    assert OnnxPolicy(exported_pretrained / "delta.onnx").meta["query_of"] == {"upper": "per_arm"}  # the shipped delta's
    per_arm = Controller(lower=lo, upper=up, delta=delta_with("per_arm"))
    joint = Controller(lower=lo, upper=up, delta=delta_with("joint"))
    assert isinstance(per_arm._ask(per_arm.upper), PerArmPolicy) and joint._ask(joint.upper) is joint.upper
    from locomanip.deploy import Commands, RobotState

    q = per_arm.default + 0.05 * np.sin(np.arange(len(per_arm.default)))  # the arms not mirror images
    state = RobotState(q.astype(np.float32), np.zeros(len(q), np.float32), np.array([1.0, 0, 0, 0]), np.zeros(3),
                       hand_pos_torso=np.array([[0.3, 0.2, 0.1], [0.3, -0.2, 0.1]]),
                       hand_quat_torso=np.array([[1.0, 0, 0, 0]] * 2),
                       torso_pos_w=np.array([0.0, 0.0, 1.05]), torso_quat_w=np.array([1.0, 0, 0, 0]))  # fmt: skip
    arms = [per_arm.joint_names.index(j) for j in per_arm.upper.joint_names]
    a, b = per_arm.step(state, Commands()), joint.step(state, Commands())
    assert a.status.mode == b.status.mode == "run", (a.status, b.status)
    assert np.abs(a.q_des[arms] - b.q_des[arms]).max() > 1e-3
    with pytest.raises(ValueError, match=r"query_of\['upper'\] = 'both'"):
        Controller(lower=lo, upper=up, delta=delta_with("both"))
