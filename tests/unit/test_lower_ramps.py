"""The lower stage's own options beyond the paper (each off by default): the arm-motion ramp,
the disturbance ramp and legged_gym's only-positive reward clip."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict

from locomanip.managers.managers import RewardManager, RewardTerm
from locomanip.mdp.curricula import LinearGain
from locomanip.transforms import FrozenPolicyAction
from tests.unit.test_transforms import _frozen_actor


def test_linear_gain_follows_the_iteration_and_zero_means_full():
    g = LinearGain(200, "upper_gain")
    assert g.value == 0.0
    for it, want in ((0, 0.0), (50, 0.25), (199, 0.995), (200, 1.0), (5000, 1.0)):
        g.on_iteration(it)
        assert g.value == pytest.approx(want)
    assert g.metrics() == {"curriculum/upper_gain": 1.0}
    off = LinearGain(0, "x")
    assert off.value == 1.0
    off.on_iteration(0)
    assert off.value == 1.0
    with pytest.raises(ValueError, match="iterations must be >= 0"):
        LinearGain(-1, "x")


def test_frozen_policy_action_is_scaled_by_its_gain():
    actor = _frozen_actor(28, 7)
    gain = LinearGain(100, "upper_gain")
    t = FrozenPolicyAction(actor, ["o"], [0, 2, 4, 6, 8, 10, 12], gain=lambda: gain.value)
    td = TensorDict({"o": torch.randn(3, 28), "action": torch.ones(3, 7)}, [3])
    full = actor(td["o"])[0].detach()
    gain.on_iteration(0)
    out = t._inv_call(td.clone())["action"]
    assert torch.equal(out[:, 0::2], torch.zeros(3, 7))  # arms held at the default pose
    assert torch.equal(out[:, 1::2], torch.ones(3, 7))  # the learner's slots untouched
    gain.on_iteration(25)
    torch.testing.assert_close(t._inv_call(td.clone())["action"][:, 0::2], 0.25 * full)
    gain.on_iteration(100)
    assert torch.equal(t._inv_call(td.clone())["action"][:, 0::2], full)


def _const(v):
    return lambda env: torch.tensor(v)


def test_only_positive_clips_the_step_total_before_the_termination_penalty():
    env = type("E", (), {"num_envs": 3, "step_dt_s": 0.5})()
    terms = {
        "track": RewardTerm(_const([1.0, 1.0, 0.0]), 1.0),
        "penalty": RewardTerm(_const([0.5, 3.0, 1.0]), -1.0),
        "termination": RewardTerm(_const([0.0, 0.0, 1.0]), -200.0),
    }
    plain, _ = RewardManager(terms).compute(env)
    clipped, values = RewardManager(terms, only_positive=True).compute(env)
    # dt 0.5: track 0.5/0.5/0, penalty -0.25/-1.5/-0.5, termination 0/0/-100
    torch.testing.assert_close(plain, torch.tensor([0.25, -1.0, -100.5]))
    torch.testing.assert_close(clipped, torch.tensor([0.25, 0.0, -100.0]))
    torch.testing.assert_close(values["penalty"], torch.tensor([-0.25, -1.5, -0.5]))  # logs unclipped


def _lower_env(**overrides):
    from locomanip import make_env

    return make_env("lower", 8, seed=3, **overrides)


def test_disturbance_gain_zero_starts_at_the_default_pose_at_rest():
    env = _lower_env(stage__disturbance_ramp_iterations=100)
    env.task.on_iteration(0)
    env.reset()
    q = env.sim.field("qpos")[:, 7:]
    default = torch.as_tensor(env.info.default_joint_pos, dtype=torch.float32).double()
    torch.testing.assert_close(q, default.expand_as(q))
    assert float(env.sim.field("qvel")[:, [0, 1, 5]].abs().max()) == 0.0
    # the paper's configuration scales the joints by U(0.5, 1.5) and sets a root velocity
    paper = _lower_env()
    paper.reset()
    assert float((paper.sim.field("qpos")[:, 7:] - default).abs().max()) > 0.01
    assert float(paper.sim.field("qvel")[:, [0, 1, 5]].abs().max()) > 0.01


def test_disturbance_gain_scales_the_root_velocity_of_the_same_draw():
    half = _lower_env(stage__disturbance_ramp_iterations=100)
    half.task.on_iteration(50)
    half.reset()
    full = _lower_env()
    full.reset()
    # same seed, same draws: the initial root velocity is halved
    torch.testing.assert_close(half.sim.field("qvel")[:, [0, 1, 5]], 0.5 * full.sim.field("qvel")[:, [0, 1, 5]])


def test_gait_clock_and_its_rewards_against_hand_computations():
    from types import SimpleNamespace

    from locomanip.mdp import rewards as R
    from locomanip.mdp.events import GaitClock

    clock = GaitClock(period_s=0.8, offset=0.5, stance=0.55)
    env = SimpleNamespace(num_envs=2, step_dt_s=0.02)
    clock.bind(env)
    for _ in range(10):  # 0.2 s = a quarter cycle
        clock.post_physics()
    torch.testing.assert_close(clock.leg_phase(), torch.tensor([[0.25, 0.75], [0.25, 0.75]]))
    assert clock.stance_legs().tolist() == [[True, False], [True, False]]
    feet = SimpleNamespace(contact=torch.tensor([[1.0, 0.0], [1.0, 1.0]]))
    z = torch.zeros(2, 20, 3)
    z[:, 7, 2], z[:, 13, 2] = 0.035, torch.tensor([0.10, 0.035])
    fake = SimpleNamespace(task=SimpleNamespace(event_manager={"feet": feet, "gait": clock}),
                           state=SimpleNamespace(foot_pos_w=lambda: z[:, [7, 13]]))
    # env 0 matches both legs; env 1 has its right foot down in its swing phase
    torch.testing.assert_close(R.gait_contact(fake), torch.tensor([2.0, 1.0]))
    # only swinging feet count: env 0's right foot at 0.10 m against 0.08 m; env 1 has none
    torch.testing.assert_close(R.feet_swing_height(fake, height_m=0.08), torch.tensor([0.02**2, 0.0]))
    # feet_phase: the right leg is 0.2 of its 0.45 swing in, so z* = 0.035 + 0.08 sin(pi 0.2 / 0.45)
    z_star = 0.035 + 0.08 * math.sin(math.pi * 0.2 / 0.45)
    want = torch.tensor([math.exp(-((0.10 - z_star) ** 2) / 0.05**2), math.exp(-((0.035 - z_star) ** 2) / 0.05**2)])
    torch.testing.assert_close(R.feet_phase(fake, swing_height_m=0.08, stand_height_m=0.035, std_m=0.05), want)
    # a planted foot earns less than one on the curve: the gradient points up (the reason for the term)
    assert want[1] < want[0] < 1.0
    # swing_joint_ref: env 0 stands at the default pose, env 1 has the right leg on the swing curve
    from locomanip.robot import g1

    q = torch.as_tensor(g1.DEFAULT_JOINT_POS, dtype=torch.float32).repeat(2, 1)
    lift = math.sin(math.pi * 0.2 / 0.45)
    for name, off in (("hip_pitch", -0.3), ("knee", 0.6), ("ankle_pitch", -0.3)):
        q[1, g1.JOINT_NAMES.index(f"right_{name}_joint")] += off * lift
    fake.state.joint_pos = q
    got = R.swing_joint_ref(fake, hip_pitch_rad=-0.3, knee_rad=0.6, ankle_pitch_rad=-0.3, std_rad=0.5)
    standing = math.exp(-(0.3**2 + 0.6**2 + 0.3**2) * lift**2 / 0.5**2)
    torch.testing.assert_close(got, torch.tensor([standing, 1.0]))


def test_height_command_and_its_reward():
    from types import SimpleNamespace

    from locomanip.mdp import rewards as R

    cmd = SimpleNamespace(height_m=torch.tensor([0.78, 0.68]))
    env = SimpleNamespace(task=SimpleNamespace(command=lambda name: cmd),
                          state=SimpleNamespace(root_pos_w=torch.tensor([[0.0, 0.0, 0.78], [0.0, 0.0, 0.78]])))
    torch.testing.assert_close(R.track_base_height(env, std=0.05), torch.tensor([1.0, float(torch.exp(torch.tensor(-4.0)))]))
