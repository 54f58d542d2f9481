"""The squat extension's posture prior (robot/squat.py) and its height command: the leg IK
against MuJoCo's kinematics, the rate limit, and that the default pose the actions and
joint_pos_rel are measured from follows h*."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch

from locomanip.robot import g1
from locomanip.robot.model import build_model
from locomanip.robot.squat import LEG_JOINTS, MAX_DROP_M, leg_offsets, posture_table


def _feet(model, data, offsets: np.ndarray):
    """Both feet's positions and rotations in the pelvis frame at the default pose + offsets."""
    data.qpos[:] = model.key_qpos[0]
    data.qpos[:3], data.qpos[3:7] = 0.0, (1.0, 0.0, 0.0, 0.0)
    for name, off in zip(LEG_JOINTS, offsets, strict=True):
        data.qpos[model.joint(name).qposadr[0]] += off
    mujoco.mj_kinematics(model, data)
    ids = [model.body(f"{s}_ankle_roll_link").id for s in ("left", "right")]
    return data.xpos[ids].copy(), data.xmat[ids].reshape(2, 3, 3).copy()


@pytest.mark.parametrize("drop_m,stance", [(0.03, (0.0, 0.0, 0.0)), (0.10, (0.0, 0.0, 0.0)), (0.10, (0.0, 0.33, -0.155))])
def test_posture_lowers_the_pelvis_by_the_drop_with_the_feet_flat_under_it(drop_m, stance):
    model, _ = build_model("floating")
    data = mujoco.MjData(model)
    base = np.tile(stance, 2)  # the legs' stance, from the default pose
    p0, r0 = _feet(model, data, base)
    off = leg_offsets(torch.tensor([drop_m]), stance)[0].double().numpy()
    p, r = _feet(model, data, base + off)
    # the feet rise by the drop towards the pelvis (the pelvis lowers over them), nothing else
    np.testing.assert_allclose(p - p0, [[0.0, 0.0, drop_m]] * 2, atol=2e-4)
    np.testing.assert_allclose(r, r0, atol=2e-3)  # still flat
    if drop_m == 0.10 and not any(stance):  # the numbers robot/squat.py quotes for a 10 cm squat
        np.testing.assert_allclose(off[:3], [-0.40, 0.88, -0.48], atol=0.01)


def test_leg_offsets_interpolate_the_table_and_clamp():
    drops, table = posture_table()
    mid = leg_offsets(torch.tensor([(drops[3] + drops[4]) / 2]))[0]
    torch.testing.assert_close(mid, torch.as_tensor((table[3] + table[4]) / 2, dtype=torch.float32))
    out = leg_offsets(torch.tensor([-0.05, 0.0, 1.0]))
    torch.testing.assert_close(out[0], torch.zeros(6))  # a rise is the default pose
    torch.testing.assert_close(out[1], torch.zeros(6))
    torch.testing.assert_close(out[2], torch.as_tensor(table[-1], dtype=torch.float32))
    assert drops[-1] == pytest.approx(MAX_DROP_M)


def _squat_env(**height):
    from locomanip import make_env

    items = {f"stage__height__{k}": v for k, v in {"enabled": True, **height}.items()}
    return make_env("lower", 2, seed=0, stage__randomization__enabled=False, **items)


def test_the_default_pose_follows_h_star_through_the_posture():
    env = _squat_env(posture=True, rate_mps=0.0)
    env.reset()
    cmd = env.task.command("height")
    cmd.pin(torch.tensor([0.78, 0.68]))
    legs = [g1.JOINT_NAMES.index(j) for j in LEG_JOINTS]
    want = leg_offsets(torch.tensor([0.0, 0.10]))
    torch.testing.assert_close(env.task.pose_offset[:, legs], want)
    others = [i for i in range(29) if i not in legs]
    assert float(env.task.pose_offset[:, others].abs().max()) == 0.0
    # zero actions hold the offset pose: the PD target is default + offset
    from tensordict import TensorDict

    env.step(TensorDict({"action": torch.zeros(2, 29)}, [2]))
    default = torch.as_tensor(g1.DEFAULT_JOINT_POS, dtype=torch.float32)
    torch.testing.assert_close(env.ctrl[:, legs].float(), default[legs] + want)
    # joint_pos_rel is measured from the offset pose
    from locomanip.mdp.observations import joint_pos_rel

    q = env.state.joint_pos
    torch.testing.assert_close(joint_pos_rel(env), q - default - env.task.pose_offset)


def test_without_the_posture_nothing_moves_the_default_pose():
    env = _squat_env(posture=False)
    env.reset()
    env.task.command("height").pin(0.68)
    assert env.task.pose_offset is None


def test_h_star_moves_to_each_draw_at_the_rate_from_standing():
    env = _squat_env(posture=True, rate_mps=0.1, range_m=[0.68, 0.70])
    env.reset()
    cmd = env.task.command("height")
    torch.testing.assert_close(cmd.height_m, torch.full((2,), 0.78))  # every episode starts standing
    assert bool((cmd.target_m <= 0.70).all())
    from tensordict import TensorDict

    for k in range(1, 11):
        env.step(TensorDict({"action": torch.zeros(2, 29)}, [2]))
        torch.testing.assert_close(cmd.height_m, torch.full((2,), 0.78 - 0.1 * env.step_dt_s * k))
    # the posture follows the rate-limited h*, not the draw
    legs = [g1.JOINT_NAMES.index(j) for j in LEG_JOINTS]
    torch.testing.assert_close(env.task.pose_offset[:, legs], leg_offsets(0.78 - cmd.height_m))


def test_with_the_posture_zero_actions_squat_and_without_it_they_stand():
    """The bug this fixes: at the 0.1 action scale no policy of ours lowered the pelvis. With
    the posture the PD-held robot itself lowers by most of the commanded 10 cm within the 1 s
    of lowering (balance afterwards is the policy's job: with zero actions it tips back later)."""
    from tensordict import TensorDict

    drops = {}
    for posture in (False, True):
        env = _squat_env(posture=posture, rate_mps=0.1, range_m=[0.68, 0.68], period_s=100.0)
        env.reset()
        z0 = env.state.root_pos_w[:, 2].clone()
        for _ in range(50):  # 1 s: h* from 0.78 to 0.68 m at 0.1 m/s
            td = env.step(TensorDict({"action": torch.zeros(2, 29)}, [2]))
            assert not td["next", "terminated"].any()
        drops[posture] = float((z0 - env.state.root_pos_w[:, 2]).mean())
    assert drops[False] < 0.01
    assert drops[True] > 0.08


def test_height_config_is_checked_and_old_checkpoints_keep_their_behaviour():
    from locomanip.factory import compose, to_typed
    from locomanip.mdp.commands import HeightCommand
    from locomanip.stages.lower import HeightConfig

    with pytest.raises(ValueError, match="stage.height.rate_mps=-1.0: must be"):
        to_typed(compose(["stage=lower", "stage.height.rate_mps=-1.0"]))
    with pytest.raises(ValueError, match=r"stage.height.range_m=\[0.7, 0.9\]"):
        to_typed(compose(["stage=lower", "stage.height.range_m=[0.7,0.9]"]))
    assert HeightConfig().range_m == (0.68, 0.78)
    old = HeightCommand.from_config({"enabled": True, "range_m": [0.68, 0.78], "period_s": 10.0})
    assert (old.rate_mps, old.posture, old.nominal_m, old.stance_rad) == (0.0, False, 0.78, (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="stage.height.stance_rad"):
        HeightCommand(stance_rad=(0.0, 0.3))
