import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from locomanip import make_env
from locomanip.envs import NonFiniteActionError


def _rand_actions(env, gen):
    return torch.rand(env.num_envs, env.num_actions, generator=gen) * 2 - 1


def test_check_env_specs_passes(whole_body_env):
    check_env_specs(whole_body_env)


def test_partial_reset_touches_only_masked_envs(whole_body_env):
    env = whole_body_env
    gen = torch.Generator().manual_seed(1)
    td = env.reset()
    for _ in range(10):
        td["action"] = _rand_actions(env, gen)
        td = env.step(td)["next"]
    qpos_before = env.sim.field("qpos").clone()
    qvel_before = env.sim.field("qvel").clone()
    steps_before = env.episode_step.clone()
    mask = torch.tensor([False, True, False, False])
    td["_reset"] = mask[:, None]
    out = env.reset(td)
    keep = ~mask
    assert torch.equal(env.sim.field("qpos")[keep], qpos_before[keep])
    assert torch.equal(env.sim.field("qvel")[keep], qvel_before[keep])
    assert torch.equal(env.episode_step[keep], steps_before[keep])
    assert env.episode_step[1] == 0
    assert not torch.equal(env.sim.field("qpos")[1], qpos_before[1])
    assert torch.isfinite(out["joint_pos_rel"]).all()


def _trajectory(seed, backend="mjbatch"):
    env = make_env("whole_body", 3, seed=seed, env__backend=backend)
    gen = torch.Generator().manual_seed(seed)
    td = env.reset()
    obs = []
    for _ in range(25):
        td["action"] = _rand_actions(env, gen)
        _, td = env.step_and_maybe_reset(td)
        obs.append(td["joint_pos_rel"].clone())
    return torch.stack(obs)


def test_same_seed_same_trajectory(backend):
    a, b, c = _trajectory(3, backend), _trajectory(3, backend), _trajectory(4, backend)
    assert torch.equal(a, b)
    assert not torch.equal(a, c)


@pytest.mark.parametrize("direction", [(1.0, 0.0), (0.0, -1.0)])
def test_torso_wrench_pushes_the_way_it_points(whole_body_env, direction):
    env = whole_body_env
    td = env.reset()
    start = env.state.torso_pos_w[:, :2].clone()
    push = torch.zeros(env.num_envs, 3)
    push[0, :2] = 150.0 * torch.tensor(direction)  # env 0 pushed, the others not
    for _ in range(10):
        env.sim.apply_wrench("torso_link", push)
        td["action"] = torch.zeros(env.num_envs, env.num_actions)
        td = env.step(td)["next"]
    moved = env.state.torso_pos_w[:, :2] - start
    # relative to the unpushed envs (which settle a little on their own)
    rel = moved[0] - moved[1]
    d = torch.tensor(direction)
    along, across = rel @ d, (rel - (rel @ d) * d).norm()
    assert along > 0.03, rel
    assert across < 0.2 * along, rel
    assert torch.allclose(moved[1], moved[2]) and torch.allclose(moved[1], moved[3])


def test_nan_action_raises_by_default(whole_body_env):
    env = whole_body_env
    td = env.reset()
    action = torch.zeros(env.num_envs, env.num_actions)
    action[2, 5] = float("nan")
    td["action"] = action
    with pytest.raises(NonFiniteActionError, match=r"envs \[2\].*env.nan_actions=reset"):
        env.step(td)


def test_nan_action_reset_mode_counts_and_ends_only_that_env(backend):
    env = make_env("whole_body", 4, env__nan_actions="reset", env__backend=backend)
    td = env.reset()
    action = torch.zeros(env.num_envs, env.num_actions)
    action[1, 0] = float("inf")
    td["action"] = action
    out = env.step(td)["next"]
    assert out["nan_action"].squeeze(-1).tolist() == [False, True, False, False]
    assert out["terminated"].squeeze(-1).tolist() == [False, True, False, False]
    assert env.counters["nan_action"] == 1
    assert torch.isfinite(env.sim.field("qpos")).all()
    assert torch.isfinite(out["joint_pos_rel"]).all()


def test_unstable_sim_resets_only_that_env_and_counts_it(whole_body_env):
    env = whole_body_env
    td = env.reset()
    td["action"] = torch.zeros(env.num_envs, env.num_actions)
    td = env.step(td)["next"]
    qvel = env.sim.field("qvel")
    qvel[3] = 1e12  # blow env 3 up
    td["action"] = torch.zeros(env.num_envs, env.num_actions)
    out = env.step(td)["next"]
    assert out["sim_unstable"].squeeze(-1).tolist() == [False, False, False, True]
    assert out["terminated"][3].item() and not out["terminated"][:3].any()
    assert env.counters["sim_unstable"] == 1
    for key in ("joint_pos_rel", "joint_vel", "projected_gravity_b"):
        assert torch.isfinite(out[key]).all()
    assert np.isfinite(env.sim.field("qpos").cpu().numpy()).all()
