"""The lower stage's force rule against the paper's equations (issue 9's listed tests)."""

import math

import torch

from locomanip.mdp.force import (
    curriculum_condition,
    extra_zero,
    heading_w,
    mix_uniform,
    reaction_wrench,
    sample_force,
    update_f_max,
)


def test_force_sampler_frequencies_match_0_1_0_4_0_5():
    n = 200_000
    f_max = torch.full((n,), 30.0)
    f = sample_force(f_max, torch.Generator().manual_seed(0))
    zero, at_max = (f == 0).float().mean(), (f == 30.0).float().mean()
    between = ((f > 0) & (f < 30.0)).float().mean()
    tol = 4 * math.sqrt(0.25 / n)  # four standard errors of a share
    assert abs(zero - 0.1) < tol and abs(between - 0.4) < tol and abs(at_max - 0.5) < tol
    inner = f[(f > 0) & (f < 30)]
    assert abs(inner.mean() - 15.0) < 0.2  # U(0, f_max)
    assert (sample_force(torch.zeros(100), torch.Generator().manual_seed(1)) == 0).all()


def test_mixed_cycles_draw_from_zero_to_the_cap_at_their_share_and_zero_mix_draws_nothing():
    n = 200_000
    base = torch.full((n,), 6.0)
    gen = torch.Generator().manual_seed(0)
    f = mix_uniform(base, 0.2, 50.0, gen)
    wide = f != 6.0
    assert abs(wide.float().mean() - 0.2) < 4 * math.sqrt(0.16 / n)
    assert abs(f[wide].mean() - 25.0) < 0.3 and f[wide].max() <= 50.0 and f[wide].min() >= 0.0
    # the paper's setting leaves both the forces and the generator untouched (resumable streams)
    g1, g2 = torch.Generator().manual_seed(1), torch.Generator().manual_seed(1)
    assert torch.equal(mix_uniform(base[:10], 0.0, 50.0, g1), base[:10])
    assert torch.equal(torch.rand(3, generator=g1), torch.rand(3, generator=g2))


def test_a_mix_share_outside_zero_one_is_refused_by_name():
    import pytest

    from locomanip.mdp.force import LowerForceRule

    class _Env:
        num_envs = 2

    with pytest.raises(ValueError, match=r"stage.force.mix_prob=1.5.*\[0, 1\]"):
        LowerForceRule(_Env(), mix_prob=1.5)


def test_extra_zero_cycles_come_at_their_share_and_zero_share_draws_nothing():
    n = 200_000
    base = torch.full((n,), 6.0)
    f = extra_zero(base, 0.25, torch.Generator().manual_seed(0))
    assert set(f.unique().tolist()) == {0.0, 6.0}
    assert abs((f == 0).float().mean() - 0.25) < 4 * math.sqrt(0.25 * 0.75 / n)
    g1, g2 = torch.Generator().manual_seed(1), torch.Generator().manual_seed(1)
    assert torch.equal(extra_zero(base[:10], 0.0, g1), base[:10])
    assert torch.equal(torch.rand(3, generator=g1), torch.rand(3, generator=g2))


def test_the_rule_applies_the_extra_zero_share_after_the_paper_sampling_and_refuses_bad_shares():
    import pytest

    from locomanip.mdp.force import LowerForceRule

    class _Env:
        num_envs = 2

    n = 100_000
    rule = LowerForceRule(_Env(), zero_prob=0.5)
    f = rule.sample(n, torch.full((n,), 30.0), torch.Generator().manual_seed(0))
    # the paper's 0.1 zeros, then half of the rest: 0.1 + 0.9 * 0.5
    assert abs((f == 0).float().mean() - 0.55) < 4 * math.sqrt(0.25 / n)
    with pytest.raises(ValueError, match=r"stage.force.zero_prob=-0.1.*\[0, 1\]"):
        LowerForceRule(_Env(), zero_prob=-0.1)


def _cycle(lin=0.1, ang=0.2, dis=5.0, force=20.0, f_max=20.0):
    t = lambda v: torch.tensor([v])
    return curriculum_condition(t(lin), t(ang), t(dis), t(force), t(f_max))


def test_each_condition_failing_alone_blocks_the_update():
    assert bool(_cycle()["all"])
    for bad in ({"lin": 0.3}, {"ang": 0.45}, {"dis": 4.0}, {"force": 12.0}):
        c = _cycle(**bad)
        assert not bool(c["all"]), bad
        assert update_f_max(torch.tensor([20.0]), c["all"]).item() == 20.0


def test_update_adds_two_newtons_and_caps_at_fifty():
    ok = torch.tensor([True, True, True, False])
    out = update_f_max(torch.tensor([0.0, 20.0, 49.0, 30.0]), ok)
    assert out.tolist() == [2.0, 22.0, 50.0, 30.0]
    assert update_f_max(torch.tensor([50.0]), torch.tensor([True])).item() == 50.0


def test_reaction_is_opposite_the_exerted_force_along_the_heading():
    yaw = torch.tensor([0.0, math.pi / 2])
    quat = torch.stack([torch.cos(yaw / 2), torch.zeros(2), torch.zeros(2), torch.sin(yaw / 2)], -1)
    h = heading_w(quat)
    torch.testing.assert_close(h, torch.tensor([[1.0, 0.0], [0.0, 1.0]]), atol=1e-6, rtol=0)
    w = reaction_wrench(torch.tensor([40.0, 35.0]), torch.tensor([1.0, -1.0]), h)
    # push while facing +x: reaction -40 N along x; pull while facing +y: reaction +35 N along y
    torch.testing.assert_close(w[:, 0, :3], torch.tensor([[-40.0, 0.0, 0.0], [0.0, 35.0, 0.0]]), atol=1e-5, rtol=0)
    assert (w[:, 0, 3:] == 0).all() and (w[:, 0, 2] == 0).all()  # horizontal, no torque


def _lower_force_env(seed=0, n=8, sign_obs="always"):
    from torchrl.envs import TransformedEnv

    from locomanip.envs.g1_env import G1Env
    from locomanip.factory import compose, to_typed
    from locomanip.managers import CommandManager
    from locomanip.mdp.commands import VelocityCommand
    from locomanip.mdp.force import LowerForceRule
    from locomanip.stages import whole_body
    from locomanip.transforms import ForceCommand

    task = whole_body.build(to_typed(compose(["stage=whole_body"])).stage)
    task.wrench_bodies = ("torso_link",)
    task.command_manager = CommandManager({"velocity": VelocityCommand(period_s=0.2, rest_prob=0.5)})
    base = G1Env(task, n, seed=seed, nan_actions="raise")
    rule = LowerForceRule(base)
    fc = ForceCommand(rule, n, cycle_steps=10, f_max_init_n=30.0, seed=seed, sign_obs=sign_obs)
    return TransformedEnv(base, fc), rule


def test_lower_rule_applies_the_reaction_on_the_torso_and_it_is_no_contact():
    from torchrl.envs.utils import check_env_specs

    env, rule = _lower_force_env()
    check_env_specs(env)
    env, rule = _lower_force_env()
    td = env.reset()
    base = env.base_env
    vx = base.task.command("velocity").lin_vel_x
    moving = vx != 0
    assert torch.equal(rule.sign[moving], torch.sign(vx[moving]))  # force opposite the motion
    assert set(rule.sign[~moving].tolist()) <= {-1.0, 1.0}
    td["action"] = torch.zeros(8, 29)
    out = env.step(td)
    torso = base.model.body("torso_link").id
    expected = reaction_wrench(env.transform.force, rule.sign, heading_w(base.state.root_quat_w))
    torch.testing.assert_close(base.sim.field("xfrc_applied")[:, torso].float(), expected[:, 0], atol=1e-3, rtol=1e-4)
    assert base.state.contact_force_norm([torso]).max() < 1e-6  # the reaction is not a contact
    torch.testing.assert_close(out["next", "force_sign"][:, 0], rule.sign)
    # the rule's per-cycle state is part of the transform's state (checkpointed with the env)
    state = env.transform.state_dict()
    other, other_rule = _lower_force_env(seed=3)
    other.transform.load_state_dict(state)
    assert torch.equal(other_rule.sign, rule.sign) and torch.equal(other_rule.lin_sum, rule.lin_sum)


def test_sign_input_reads_zero_without_force_and_the_reaction_keeps_its_sign():
    import pytest

    env, rule = _lower_force_env(sign_obs="with_force")
    fc = env.transform
    rule.fixed = (0.0, -1.0)  # no force, a pull's sign
    td = env.reset()
    assert (td["force_sign"] == 0).all() and (fc.force == 0).all()
    assert (rule.sign == -1).all()  # the rule keeps it
    rule.fixed = (20.0, -1.0)
    td = env.reset()
    assert (td["force_sign"] == -1).all()
    td["action"] = torch.zeros(8, 29)
    out = env.step(td)
    assert (out["next", "force_sign"] == -1).all()
    torso = env.base_env.model.body("torso_link").id
    expected = reaction_wrench(fc.force, rule.sign, heading_w(env.base_env.state.root_quat_w))
    torch.testing.assert_close(env.base_env.sim.field("xfrc_applied")[:, torso].float(), expected[:, 0], atol=1e-3, rtol=1e-4)
    # the default is the runs so far: the sign is observed whatever f* is
    env, rule = _lower_force_env()
    rule.fixed = (0.0, -1.0)
    assert (env.reset()["force_sign"] == -1).all()
    with pytest.raises(ValueError, match=r"stage.force.sign_obs='never'.*with_force"):
        _lower_force_env(sign_obs="never")


def test_cart_load_against_hand_computations():
    from locomanip.mdp.force import cart_load

    f, s = torch.tensor([40.0, 35.0, 0.0]), torch.tensor([1.0, -1.0, 1.0])
    r, m, a = torch.tensor([0.5, 1.0, 1.0]), torch.tensor([100.0, 100.0, 100.0]), torch.tensor([0.3, -0.2, 1.0])
    # push: 0.5 x 40 resisted + 100 kg x 0.3 m/s^2 = 50 N against the robot; pull (walking back,
    # speeding up backwards): -35 - 20 = -55 N, the cart pulls the robot forward; f* = 0: nothing held
    torch.testing.assert_close(cart_load(f, s, r, m, a), torch.tensor([50.0, -55.0, 0.0]))
    w = reaction_wrench(cart_load(f, s, r, m, a), torch.ones(3), torch.tensor([[1.0, 0.0]] * 3))
    torch.testing.assert_close(w[:, 0, 0], torch.tensor([-50.0, 55.0, 0.0]))


def test_lower_rule_with_a_cart_load_applies_resistance_and_filtered_inertia():
    """stage.force.load_*: the torso reaction is -(s f* r + m a~) along the heading, a~ the
    pelvis' forward acceleration low-passed with load_filter_s, recomputed here by hand from
    the velocities; the draws stay in their ranges; the paper's defaults make no draws."""
    import pytest

    from locomanip.mdp.force import LowerForceRule

    env, rule = _lower_force_env()
    base = env.base_env
    cart = LowerForceRule(base, load_mass_kg=(50.0, 120.0), load_resistance_scale=(0.5, 1.0), load_filter_s=0.1)
    env.transform.rule = cart
    cart.fixed = (40.0, 1.0)
    td = env.reset()
    assert ((cart.load_mass >= 50) & (cart.load_mass <= 120)).all() and (cart.load_mass.std() > 0)
    assert ((cart.load_scale >= 0.5) & (cart.load_scale <= 1.0)).all()
    h = heading_w(base.state.root_quat_w)
    v_prev = (base.state.root_lin_vel_w[:, :2] * h).sum(-1)
    a_f = torch.zeros(8)
    torso = base.model.body("torso_link").id
    g = torch.Generator().manual_seed(0)
    for _ in range(5):
        h = heading_w(base.state.root_quat_w)
        v = (base.state.root_lin_vel_w[:, :2] * h).sum(-1)
        a_f = a_f + (base.step_dt_s / 0.1) * ((v - v_prev) / base.step_dt_s - a_f)
        v_prev = v
        want = -(40.0 * cart.load_scale + cart.load_mass * a_f)[:, None] * h
        td["action"] = 0.5 * torch.randn(8, 29, generator=g)
        td = env.step(td)["next"]
        torch.testing.assert_close(base.sim.field("xfrc_applied")[:, torso, :2].float(), want, atol=1e-2, rtol=1e-4)
    assert a_f.abs().max() > 0.01  # the inertia term really acted
    assert not rule.cart and cart.cart
    with pytest.raises(ValueError, match=r"stage.force.load_mass_kg=\[10.0, 5.0\]"):
        LowerForceRule(base, load_mass_kg=(10.0, 5.0))
