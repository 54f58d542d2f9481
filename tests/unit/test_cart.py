"""The cart of the pushing and pulling scenarios: what docs/results.md and robot/cart.py say."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from locomanip.robot import cart
from locomanip.robot.model import build_model


@pytest.fixture(scope="module")
def model():
    return build_model("cart")[0]


def test_mass_bar_height_and_resistance(model):
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, 0)
    mujoco.mj_forward(model, d)
    assert model.body_subtreemass[model.body("cart").id] == pytest.approx(112.8)
    assert cart.bar_pos_w(model, d)[2] == pytest.approx(0.9)
    jx = model.joint("cart_x").id
    assert model.dof_frictionloss[model.jnt_dofadr[jx]] == pytest.approx(0.02 * 112.8 * 9.81)
    # the robot's joint addresses come before the cart's: the training layout is unchanged
    assert model.jnt_qposadr[jx] == build_model("floating")[0].nq


@pytest.mark.parametrize("push_n,moves", [(15.0, False), (60.0, True)])
def test_rolling_resistance_holds_small_pushes(model, push_n, moves):
    """Below C_rr m g = 22.1 N the cart stays; at 60 N it accelerates by (60 - 22.1) / 112.8."""
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, 0)
    body = model.body("cart").id
    jx = model.joint("cart_x").qposadr[0]
    x0 = d.qpos[jx]
    for _ in range(200):  # 1 s
        d.xfrc_applied[body, 0] = push_n
        mujoco.mj_step(model, d)
    moved = d.qpos[jx] - x0
    if moves:
        a = (push_n - cart.RESISTANCE_N) / cart.MASS_KG
        assert moved == pytest.approx(0.5 * a * 1.0**2, rel=0.1)  # damping makes it a little less
    else:
        assert abs(moved) < 2e-3


def test_grasp_welds_the_palms_to_the_bar_without_a_jump(model):
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, 0)
    mujoco.mj_forward(model, d)
    m = mujoco.MjModel.__copy__(model)
    cart.grasp(m, d)
    mujoco.mj_forward(m, d)
    rows = np.flatnonzero(d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
    assert rows.size == 12  # two welds, six rows each
    assert np.abs(d.efc_pos[rows]).max() < 1e-9
    bar = cart.bar_pos_w(m, d)
    palms = d.site_xpos[[m.site("left_palm").id, m.site("right_palm").id]]
    np.testing.assert_allclose(bar[:2], palms.mean(0)[:2], atol=1e-9)


def _loaded_grasp(variant: str, steps: int = 300):
    """The robot grasping the cart at its default pose while its pelvis is pushed down 80 N:
    the grip's vertical force over the last half, and the last state."""
    import mujoco

    from locomanip.robot import cart
    from locomanip.robot.model import build_model

    m, info = build_model(variant)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    cart.grasp(m, d)
    d.ctrl[:] = m.key_ctrl[0]
    fz = []
    for _ in range(steps):
        d.xfrc_applied[info.pelvis_body, 2] = -80.0
        mujoco.mj_step(m, d)
        fz.append(cart.grip_wrench(m, d.cfrc_ext, d.subtree_com, d.site_xpos)[0][2])
    return np.mean(fz[steps // 2 :]), m, d


def test_the_sliding_handle_gives_no_vertical_support_and_the_weld_does():
    """The weld holds the robot up (the shortcut the cart scenarios used); the handle that
    slides freely along the vertical gives no vertical force."""
    weld, _, _ = _loaded_grasp("cart")
    slide, _, _ = _loaded_grasp("cart_slide")
    assert weld > 5.0
    assert abs(slide) < 0.1


def test_the_grip_wrench_is_the_welds_generalized_force_on_the_robot():
    """grip_wrench (from cfrc_ext of the palms) against J^T f of the weld rows alone: the
    force on the free joint's translational dofs is the net force the grip puts on the robot."""
    import mujoco

    from locomanip.robot import cart

    _, m, d = _loaded_grasp("cart", steps=50)
    f, _ = cart.grip_wrench(m, d.cfrc_ext, d.subtree_com, d.site_xpos)
    only_welds = np.where(d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY, d.efc_force, 0.0)
    qfrc = np.zeros(m.nv)
    mujoco.mj_mulJacTVec(m, d, qfrc, only_welds)
    np.testing.assert_allclose(f, qfrc[:3], atol=1e-6)
