"""One test per upper-stage defect of issue 7; each fails on the code before its fix."""

import mujoco
import pytest
import torch
from tensordict import TensorDict

from locomanip import make_env
from locomanip.config.schema import RampCurriculumConfig, WorkspaceConfig
from locomanip.mdp import rewards
from locomanip.mdp.goals import GoalSampler
from locomanip.rl.models import RunningNorm


def _zero_action(env):
    return TensorDict({"action": torch.zeros(env.num_envs, env.num_actions)}, batch_size=[env.num_envs])


def test_hand_pushes_are_not_counted_as_collisions():
    """Defect 1: cfrc_ext includes xfrc_applied, so a pushed free hand read as a 'contact'
    (17 % of steps penalised with zero actions). Only contact forces count now."""
    # start at the default pose, where nothing touches
    env = make_env("upper", 64, seed=0, stage__randomization__joint_pos_scale=[1.0, 1.0])
    env.reset()
    hands = list(env.info.hand_bodies)
    td, pushed, penalised = _zero_action(env), 0, 0.0
    for _ in range(250):  # 5 s: every hand is pushed at least once (interval 2-5 s)
        env.step(td)
        pushed += int((env.sim.field("xfrc_applied")[:, hands, :3].norm(dim=-1) > 1.0).any(-1).sum())
        penalised += float(rewards.self_collision(env).sum())
    assert pushed > 500  # pushes above the 1 N threshold were acting on many steps
    # was 17 % of env-steps; what is left are pushes that really press a hand into the body
    assert penalised / (64 * 250) < 0.002


def test_a_real_self_collision_is_still_penalised():
    sampler = GoalSampler(WorkspaceConfig(collision_free=False))
    goals = sampler.sample(400, torch.Generator().manual_seed(0))
    colliding = goals.joint_pos[sampler.in_collision(goals.joint_pos.double())][:8]
    env = make_env("upper", 8, seed=0, stage__randomization__enabled=False)
    env.reset()
    default = torch.as_tensor(env.info.default_joint_pos, dtype=torch.float32)
    td = TensorDict({"action": (colliding - default) / env.action_scale}, batch_size=[8])
    hits = torch.zeros(8)
    for _ in range(50):
        env.step(td)
        hits = torch.maximum(hits, rewards.self_collision(env))
    assert hits.mean() >= 0.75  # the arms press into each other or the torso


def test_sampled_goals_are_collision_free_by_default():
    """Defect 3: 25.6 % of Alg. 1's goals are in self-collision at their own q*."""
    gen = torch.Generator().manual_seed(0)
    raw = GoalSampler(WorkspaceConfig(collision_free=False))
    g = raw.sample(1000, gen)
    frac = float(raw.in_collision(g.joint_pos.double()).float().mean())
    assert 0.20 < frac < 0.31
    filt = GoalSampler(WorkspaceConfig())
    g = filt.sample(1000, torch.Generator().manual_seed(0))
    # checked with MuJoCo's full mj_forward, independently of the filter's own call
    model, data, adr = filt._cmodel, mujoco.MjData(filt._cmodel), filt._cinfo.qpos_adr
    for q in g.joint_pos.double().numpy():
        data.qpos[adr] = q
        mujoco.mj_forward(model, data)
        assert data.ncon == 0


def test_normaliser_does_not_blow_up_inputs_constant_at_reset():
    """Defect 4: with a zero variance from the warm start, the first move of a constant input
    was divided by 1e-4 and clipped at 10."""
    norm = RunningNorm(3)
    norm.update(torch.tensor([[0.0, 1.0, 2.0]]).repeat(512, 1))  # constant columns
    out = norm(torch.tensor([[0.01, 1.01, 2.01]]))
    assert out.abs().max() <= 1.0 + 1e-6  # 0.01 / (0 + 0.01)


def test_first_rollout_of_the_upper_stage_is_not_clipped():
    from locomanip.factory import compose, make_training_env, to_typed
    from locomanip.rl.ppo import PPO

    cfg = to_typed(compose(["stage=upper", "env.num_envs=64", "algo.steps_per_env=8"]))
    env = make_training_env(cfg)
    ppo = PPO(env, cfg.algo, seed=0)
    ppo.td = env.reset()
    ppo.warm_start_normalizers(ppo.td)
    rollout, _ = ppo.collect()
    x = ppo.actor_net.norm(rollout["policy_obs"].reshape(-1, rollout["policy_obs"].shape[-1]))
    assert float((x.abs() >= 10.0).float().mean()) < 0.01  # was 0.6


def test_weight_ramp_modes():
    lin, step, off = (RampCurriculumConfig(True, "action_rate", -0.1, 3000, m) for m in ("linear", "step", "off"))
    assert abs(lin.at(1500, -1e-4) - (-1e-4 + 0.5 * (-0.1 + 1e-4))) < 1e-12 and lin.at(9000, -1e-4) == -0.1
    assert step.at(2999, -1e-4) == -1e-4 and step.at(3000, -1e-4) == -0.1
    assert off.at(10**6, -1e-4) == -1e-4


def test_std_floor_keeps_an_input_that_starts_moving_late_off_the_clip():
    """The lower stage's f* is 0 N for the whole of training until the curriculum's first raise;
    with the running statistics of ~70 M samples at 0 N, 2 N read as +10 (the clip), and so
    did 40 N: the policy could not tell forces apart. A floor of 10 N reads them as 0.2 and 4."""
    norm = RunningNorm(2)
    norm.update(torch.tensor([[0.0, 0.0]]).repeat(1_000_000, 1))
    norm.update(torch.tensor([[2.0, 2.0]]).repeat(1_000, 1))  # the first raised cycles
    norm.std_floor[1] = 10.0
    out = norm(torch.tensor([[2.0, 2.0], [40.0, 40.0]]))
    assert out[0, 0] == 10.0 and out[1, 0] == 10.0  # without a floor: both at the clip
    torch.testing.assert_close(out[:, 1], (torch.tensor([2.0, 40.0]) - norm.mean[1]) / (10.0 + 1e-2))
    # a checkpoint saved before the floor existed loads as "no floor"
    old = {k: v for k, v in norm.state_dict().items() if k != "std_floor"}
    again = RunningNorm(2)
    again.load_state_dict(old)
    assert torch.equal(again.std_floor, torch.zeros(2))


def test_lower_stage_floors_the_force_input_of_both_networks_only():
    from locomanip.factory import compose, make_training_env, to_typed
    from locomanip.rl.ppo import PPO

    cfg = to_typed(compose(["stage=lower", "env.num_envs=4"]))
    assert dict(cfg.stage.obs_std_floor) == {"force_command": 10.0}
    env = make_training_env(cfg)
    ppo = PPO(env, cfg.algo, 0, cfg.stage.obs_std_floor)
    for net, group in ((ppo.actor_net, "policy"), (ppo.critic_net, "critic")):
        keys = ppo.policy_keys if group == "policy" else ppo.critic_keys
        at = sum(ppo.obs_dims[group][: keys.index("force_command")])
        expect = torch.zeros(sum(ppo.obs_dims[group]))
        expect[at] = 10.0
        assert torch.equal(net.norm.std_floor, expect)
    # a resume keeps the config's floor over the checkpoint's
    state = ppo.state_dict()
    state["actor"]["norm.std_floor"].zero_()
    ppo.load_state_dict(state, weights_only=True)
    assert ppo.actor_net.norm.std_floor.max() == 10.0
    with pytest.raises(ValueError, match=r"stage.obs_std_floor has keys \['hand_goal_torso'\]"):
        PPO(env, cfg.algo, 0, {"hand_goal_torso": 1.0})
