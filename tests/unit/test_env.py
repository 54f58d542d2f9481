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


# --- the actuation latency (stage.randomization.action_delay_ms) ---------------------------
# Table III's draws pinned to one value each, so two envs differ only by the latency.
_PINNED = {"stage__randomization__static_friction": [0.8, 0.8], "stage__randomization__dynamic_friction": [0.6, 0.6],
           "stage__randomization__hand_mass_scale": [1.0, 1.0], "stage__randomization__joint_pos_scale": [1.0, 1.0],
           "stage__randomization__hand_force_n": [0.0, 0.0]}  # fmt: skip


def _delay_env(delay_ms):
    return make_env("upper", 4, seed=5, stage__randomization__action_delay_ms=list(delay_ms), **_PINNED)


def test_a_whole_step_of_latency_is_the_action_one_step_later():
    """20 ms at 5 ms x 4: every substep of step t runs on step t-1's targets, so the run equals
    the undelayed run fed the same actions one step later (the first step holds the reset's
    default targets, which an action of 0 commands)."""
    late, now = _delay_env((20.0, 20.0)), _delay_env((0.0, 0.0))
    gen = torch.Generator().manual_seed(2)
    actions = [_rand_actions(late, gen) for _ in range(4)]
    td_late, td_now = late.reset(), now.reset()
    assert torch.equal(late.task.action_delay_substeps, torch.full((4,), 4))
    assert now.task.action_delay_substeps is None  # the paper's configuration: no extra draw
    for t in range(4):
        td_late["action"] = actions[t]
        td_now["action"] = actions[t - 1] if t else torch.zeros_like(actions[0])
        td_late, td_now = late.step(td_late)["next"], now.step(td_now)["next"]
    assert torch.equal(late.sim.field("qpos"), now.sim.field("qpos"))
    assert torch.equal(late.sim.field("qvel"), now.sim.field("qvel"))


def test_a_partial_latency_holds_the_old_targets_for_its_substeps_then_the_new():
    """10 ms = 2 substeps: the env's step equals 2 substeps on the old targets and 2 on the new,
    done by hand on an undelayed twin."""
    late, twin = _delay_env((10.0, 10.0)), _delay_env((0.0, 0.0))
    late.reset(), twin.reset()
    gen = torch.Generator().manual_seed(3)
    a0, a1 = _rand_actions(late, gen), _rand_actions(late, gen)
    td = late.reset()
    td["action"] = a0
    td = late.step(td)["next"]
    td["action"] = a1
    late.step(td)
    idx = twin.action_ctrl_idx
    old = twin.default_ctrl[idx] + twin.action_scale * a0.double()
    new = twin.default_ctrl[idx] + twin.action_scale * a1.double()
    twin.ctrl[:, idx] = twin.default_ctrl[idx].to(twin.ctrl)  # step 0: the reset's targets for 2 substeps
    twin.sim.step(nstep=2)
    twin.ctrl[:, idx] = old.to(twin.ctrl)
    twin.sim.step(nstep=2)
    twin.sim.step(nstep=2)  # step 1: a0's targets held for 2 substeps, then a1's
    twin.ctrl[:, idx] = new.to(twin.ctrl)
    twin.sim.step(nstep=2)
    assert torch.equal(late.sim.field("qpos"), twin.sim.field("qpos"))
    assert not torch.equal(late.sim.field("qpos"), _stepped_without_delay(a0, a1))


def _stepped_without_delay(a0, a1):
    env = _delay_env((0.0, 0.0))
    td = env.reset()
    for a in (a0, a1):
        td["action"] = a
        td = env.step(td)["next"]
    return env.sim.field("qpos")


def test_the_latency_is_drawn_per_episode_over_its_range_and_resumes():
    env = make_env("upper", 64, seed=1, stage__randomization__action_delay_ms=[5.0, 15.0])
    env.reset()
    drawn = env.task.action_delay_substeps.clone()
    assert set(drawn.tolist()) == {1, 2, 3}  # 5, 10 and 15 ms at 5 ms per substep
    state = env.get_env_state()
    env.reset_envs(torch.arange(64))  # new episodes draw again
    assert not torch.equal(env.task.action_delay_substeps, drawn)
    env.set_env_state(state)  # a checkpoint puts the episode's draw back
    assert torch.equal(env.task.action_delay_substeps, drawn)


def test_a_latency_longer_than_a_policy_step_is_refused():
    with pytest.raises(ValueError, match=r"stage.randomization.action_delay_ms=\[0.0, 25.0\]: must be at most one policy step \(20 ms\)"):
        make_env("upper", 2, stage__randomization__action_delay_ms=[0.0, 25.0])


def test_the_training_log_carries_the_mean_drawn_latency():
    env = make_env("upper", 64, seed=1, stage__randomization__action_delay_ms=[5.0, 15.0])
    env.reset()
    mean_ms = float(env.task.action_delay_substeps.double().mean()) * 5.0
    assert env.task.metrics()["randomization/action_delay_ms"] == pytest.approx(mean_ms)
    assert "randomization/action_delay_ms" not in make_env("upper", 2).task.metrics()
