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
