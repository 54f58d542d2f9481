"""The lower-body reward terms (Table II) against hand computations on constructed states."""

import math
from types import SimpleNamespace

import torch

from locomanip.mdp import rewards as R
from locomanip.mdp.events import FeetContactTracker


def _yaw_quat(yaw):
    return torch.tensor([[math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]])


def _env(**state):
    defaults = dict(
        root_quat_w=_yaw_quat(0.0), root_lin_vel_w=torch.zeros(1, 3), base_ang_vel_b=torch.zeros(1, 3),
        torso_quat_w=_yaw_quat(0.0), torso_ang_vel_w=torch.zeros(1, 3), joint_pos=torch.zeros(1, 3),
        joint_vel=torch.zeros(1, 3), joint_acc=torch.zeros(1, 3), joint_torque=torch.zeros(1, 3),
    )  # fmt: skip
    defaults.update({k: v for k, v in state.items() if k not in ("foot_force", "foot_vel")})
    st = SimpleNamespace(**defaults)
    st.foot_force_w = lambda: state.get("foot_force", torch.zeros(1, 2, 3))
    st.foot_lin_vel_w = lambda: state.get("foot_vel", torch.zeros(1, 2, 3))
    cmd = SimpleNamespace(lin_vel_x=torch.tensor([0.8]), ang_vel_z=torch.tensor([0.5]))
    task = SimpleNamespace(command=lambda name: cmd, default_pos=torch.tensor([0.1, -0.2, 0.3]))
    info = SimpleNamespace(joint_range=torch.tensor([[-1.0, 1.0], [0.0, 2.0], [-2.0, 0.0]]).numpy(),
                           actuated_joints=("a", "b", "c"))  # fmt: skip
    return SimpleNamespace(state=st, task=task, info=info, num_envs=1, step_dt_s=0.02)


def test_velocity_tracking_terms():
    # facing +y (yaw 90 deg), moving 0.5 m/s along world +y and 0.2 along world +x, 0.1 up
    env = _env(root_quat_w=_yaw_quat(math.pi / 2), root_lin_vel_w=torch.tensor([[0.2, 0.5, 0.1]]),
               base_ang_vel_b=torch.tensor([[0.3, -0.4, 0.1]]))  # fmt: skip
    # base frame: forward 0.5, lateral -0.2, up 0.1
    expect = math.exp(-((0.8 - 0.5) ** 2 + 0.2**2) / 0.25)
    assert abs(R.track_lin_vel_xy_exp(env).item() - expect) < 1e-5
    assert abs(R.lin_vel_z_l2(env).item() - 0.01) < 1e-6
    assert abs(R.track_ang_vel_z_exp(env).item() - math.exp(-(0.5 - 0.1) ** 2 / 0.25)) < 1e-6
    assert abs(R.ang_vel_xy_l2(env).item() - (0.09 + 0.16)) < 1e-6


def test_head_angular_velocity_is_taken_in_the_torso_frame():
    env = _env(torso_quat_w=_yaw_quat(math.pi / 2), torso_ang_vel_w=torch.tensor([[1.0, 0.0, 2.0]]))
    # world x is the torso's -y: ||w_xy||^2 = 1; the yaw rate does not count
    assert abs(R.head_ang_vel_xy_l2(env).item() - 1.0) < 1e-6


def test_joint_terms():
    env = _env(joint_pos=torch.tensor([[0.95, 1.0, -1.99]]), joint_vel=torch.tensor([[1.0, -2.0, 0.5]]),
               joint_acc=torch.tensor([[10.0, 0.0, -20.0]]), joint_torque=torch.tensor([[3.0, 4.0, -2.0]]))  # fmt: skip
    assert abs(R.joint_acc_l2(env).item() - 500.0) < 1e-4
    assert abs(R.joint_power_l1(env).item() - (3 + 8 + 1)) < 1e-6
    # soft ranges (90 %): [-0.9, 0.9], [0.1, 1.9], [-1.9, -0.1]: outside by 0.05, 0, 0.09
    assert abs(R.joint_pos_limits(env).item() - 0.14) < 1e-5
    dev = R.joint_deviation_l1(env, joints=["a", "c"])
    assert abs(dev.item() - (abs(0.95 - 0.1) + abs(-1.99 - 0.3))) < 1e-6


def test_feet_force_terms():
    f = torch.tensor([[[30.0, 40.0, 9.0], [0.0, 0.0, 1200.0]]])  # left stumbles (50 > 45), right heavy
    env = _env(foot_force=f)
    assert R.feet_stumble(env).item() == 1.0
    assert R.feet_force(env).item() == 400.0  # min(max(1200 - 500, 0), 400)
    env = _env(foot_force=torch.tensor([[[1.0, 1.0, 600.0], [0.0, 0.0, 300.0]]]))
    assert R.feet_stumble(env).item() == 0.0 and R.feet_force(env).item() == 100.0


def test_feet_air_time_slide_and_tracker():
    t = FeetContactTracker()
    t.env = SimpleNamespace(num_envs=1)
    t.bind(t.env)
    steps = [(True, True), (False, True), (False, True), (False, True), (True, True)]  # left flies 3 steps
    for c in steps:
        t.update(torch.tensor([c]), 0.02)
    assert t.first_contact.tolist() == [[1.0, 0.0]]
    assert abs(t.last_air_time_s[0, 0].item() - 0.06) < 1e-6 and t.air_time_s[0, 0].item() == 0.0
    env = _env(foot_vel=torch.tensor([[[0.3, 0.4, 0.0], [1.0, 0.0, 0.0]]]))
    env.task.event_manager = {"feet": t}
    assert abs(R.feet_air_time(env).item() - 0.3 * 0.06) < 1e-6  # commanded 0.8 m/s > 0.1
    assert abs(R.feet_slide(env).item() - (0.5 + 1.0)) < 1e-6  # both feet in contact now
    env.task.command("velocity").lin_vel_x.fill_(0.05)
    assert R.feet_air_time(env).item() == 0.0  # standing: no air-time reward


def test_action_rate_of_a_slice():
    env = SimpleNamespace(action=torch.tensor([[1.0, 2.0, 3.0, 4.0]]), last_action=torch.tensor([[0.0, 0.0, 1.0, 1.0]]))
    assert R.action_rate_of(env, first=2).item() == 4.0 + 9.0
    assert R.action_rate_of(env, first=0, count=2).item() == 1.0 + 4.0


def test_standing_robot_touches_the_floor_with_its_feet_only(whole_body_env):
    env = whole_body_env
    env.reset()
    td = env.reset()
    td["action"] = torch.zeros(env.num_envs, env.num_actions)
    for _ in range(10):
        td = env.step(td)["next"]
        td["action"] = torch.zeros(env.num_envs, env.num_actions)
    assert (env.state.foot_force_w()[..., 2] > 50).all()  # standing on both feet
    assert (R.undesired_contacts(env) == 0).all()
    assert R.is_terminated(env).shape == (env.num_envs,) and not R.is_terminated(env).any()


def test_squat_knee_guidance_against_a_hand_computation():
    """squat_knee_l2 (ours): (mean knee - (k_default + gain * clamp(nominal - h*, 0, max)))^2."""
    from locomanip.mdp.rewards import squat_knee_l2
    from locomanip.robot import g1

    n = len(g1.JOINT_NAMES)
    q = torch.zeros(3, n)
    lk, rk = g1.JOINT_NAMES.index("left_knee_joint"), g1.JOINT_NAMES.index("right_knee_joint")
    q[:, lk] = torch.tensor([0.3, 1.0, 0.9])
    q[:, rk] = torch.tensor([0.3, 0.6, 1.5])
    h = torch.tensor([0.76, 0.70, 0.50])  # no drop; 6 cm; past the 12 cm clamp
    cmd = SimpleNamespace(height_m=h)
    env = SimpleNamespace(state=SimpleNamespace(joint_pos=q), task=SimpleNamespace(command=lambda name: cmd))
    k0 = g1.DEFAULT_JOINT_POS[lk]
    expected = torch.tensor([(0.3 - k0) ** 2, (0.8 - (k0 + 9.0 * 0.06)) ** 2, (1.2 - (k0 + 9.0 * 0.12)) ** 2])
    torch.testing.assert_close(squat_knee_l2(env, gain_rad_per_m=9.0, nominal_m=0.76, max_drop_m=0.12), expected.float(),
                               rtol=1e-5, atol=1e-6)  # fmt: skip
