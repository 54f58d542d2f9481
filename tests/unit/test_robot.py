import mujoco
import numpy as np
import pytest
import torch

from locomanip.robot import g1
from locomanip.robot.model import build_model


@pytest.mark.parametrize("variant", ["floating", "fixed_torso"])
def test_model_compiles_with_expected_actuators(variant):
    model, info = build_model(variant)
    assert model.nu == len(info.actuated_joints)
    expected = g1.JOINT_NAMES if variant == "floating" else g1.UPPER_JOINTS
    assert info.actuated_joints == expected
    assert model.opt.timestep == pytest.approx(g1.PHYSICS_DT_S)


def test_joint_groups_partition_the_29_joints():
    assert len(g1.JOINT_NAMES) == 29 == len(set(g1.JOINT_NAMES))
    upper, lower = set(g1.UPPER_JOINTS), set(g1.LOWER_JOINTS)
    assert len(upper) == 14 and len(lower) == 15
    assert upper.isdisjoint(lower) and upper | lower == set(g1.JOINT_NAMES)
    assert all(("shoulder" in j or "elbow" in j or "wrist" in j) for j in upper)
    assert all(any(k in j for k in ("waist", "hip", "knee", "ankle")) for j in lower)
    model, _ = build_model("floating")
    model_joints = {model.joint(i).name for i in range(model.njnt)} - {"floating_base_joint"}
    assert model_joints == set(g1.JOINT_NAMES)


def test_pd_law_matches_the_paper():
    """tau = Kp (q_des - q) - Kd qdot, clipped to the effort limit."""
    model, info = build_model("floating")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    rng = np.random.default_rng(0)
    data.qpos[info.qpos_adr] += rng.uniform(-0.05, 0.05, model.nu)
    data.qvel[info.dof_adr] = rng.uniform(-1, 1, model.nu)
    q_des = info.default_joint_pos + rng.uniform(-0.1, 0.1, model.nu)
    data.ctrl[:] = q_des
    mujoco.mj_forward(model, data)
    q, qd = data.qpos[info.qpos_adr], data.qvel[info.dof_adr]
    tau = g1.KP * (q_des - q) - g1.KD * qd
    tau = np.clip(tau, -g1.EFFORT_LIMIT, g1.EFFORT_LIMIT)
    np.testing.assert_allclose(data.actuator_force, tau, rtol=1e-9, atol=1e-9)


def test_fixed_torso_holds_lower_body_at_default_pose():
    model, info = build_model("fixed_torso")
    assert model.nq == 14 and model.nv == 14  # only the arms move
    fm, finfo = build_model("floating")
    # the baked-in legs sit where the floating model's default pose puts them (torso frame)
    d1, d2 = mujoco.MjData(model), mujoco.MjData(fm)
    mujoco.mj_resetDataKeyframe(fm, d2, 0)
    mujoco.mj_forward(model, d1)
    mujoco.mj_forward(fm, d2)
    for body in ("left_ankle_roll_link", "right_knee_link", "torso_link"):
        b1, b2 = model.body(body).id, fm.body(body).id
        rel1 = d1.xpos[b1] - d1.xpos[model.body("pelvis").id]
        rel2 = d2.xpos[b2] - d2.xpos[fm.body("pelvis").id]
        np.testing.assert_allclose(rel1, rel2, atol=1e-9)


def test_floating_g1_stands_10s_under_pd_with_zero_actions(whole_body_env):
    env = whole_body_env
    td = env.reset()
    z0 = env.state.root_pos_w[:, 2].clone()
    for _ in range(int(10.0 / env.step_dt_s)):
        td["action"] = torch.zeros(env.num_envs, env.num_actions)
        td = env.step(td)["next"]
        assert not td["done"].any()
    z = env.state.root_pos_w[:, 2]
    assert (z - z0).abs().max() < 0.05, f"pelvis moved {(z - z0).tolist()} m"
