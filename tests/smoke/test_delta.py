"""The delta-command stage: F, the goal frames, the frozen policies and Table II's delta terms."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
import torch

from locomanip.factory import compose, to_typed
from locomanip.mdp import delta as D
from locomanip.mdp.math import quat_from_euler_xyz, quat_to_euler_xyz, quat_to_rot6d
from tests.helpers import stage_overrides

pytestmark = pytest.mark.smoke  # trains tiny policies

N = 3


@pytest.fixture(scope="module")
def delta_env():
    from locomanip.factory import make_training_env

    cfg = to_typed(compose(["stage=delta", f"env.num_envs={N}", *stage_overrides("delta")]))
    return make_training_env(cfg, seed=2)


def test_euler_quaternion_round_trip():
    g = torch.Generator().manual_seed(0)
    rpy = (torch.rand(50, 3, generator=g) - 0.5) * torch.tensor([3.0, 3.0, 6.0])  # |pitch| < pi/2
    back = quat_to_euler_xyz(quat_from_euler_xyz(*rpy.unbind(-1)))
    torch.testing.assert_close(back, rpy, atol=1e-5, rtol=0)


def test_heading_goal_to_torso_on_an_upright_yawed_torso():
    """Torso at (1, 2, 0.8) with yaw 90 deg: a heading-frame goal x=0.3 (ahead), y=0.1 (left),
    world height 0.9 lies 0.3 along world +y and 0.1 along world -x; in the torso frame that is
    (0.3, 0.1, 0.1); the orientation's yaw is relative to the heading."""
    psi = torch.tensor([math.pi / 2])
    tq = quat_from_euler_xyz(torch.zeros(1), torch.zeros(1), psi)
    goal = torch.tensor([[[0.3, 0.1, 0.9, 0.2, -0.3, 0.4]] * 2])
    pos_t, quat_t = D.goal_heading_to_torso(goal, torch.tensor([[1.0, 2.0, 0.8]]), tq)
    torch.testing.assert_close(pos_t[0, 0], torch.tensor([0.3, 0.1, 0.1]), atol=1e-6, rtol=0)
    torch.testing.assert_close(quat_to_euler_xyz(quat_t[0, 0]), torch.tensor([0.2, -0.3, 0.4]), atol=1e-5, rtol=0)


def test_composed_goal_reaches_the_frozen_upper_policy(delta_env):
    """a^h = (dz, droll, dpitch) per hand changes exactly z, roll, pitch of G^u_ref, and the
    frozen upper policy's goal input is that composed goal in the torso frame."""
    env = delta_env
    base = env.base_env
    td = env.reset()
    seen = {}
    upper = next(t for t in env.transform.transforms if getattr(t, "obs_keys", None) and "upper_hand_goal_torso" in t.obs_keys)
    orig = upper.frozen_action

    def spy(tdict):
        seen["goal"] = tdict.get("upper_hand_goal_torso").clone()
        seen["composed"] = tdict.get("hand_goal_w").clone()
        return orig(tdict)

    upper.frozen_action = spy
    try:
        ref = td["hand_goal_ref_w"].reshape(N, 2, 6).clone()
        a = torch.tensor([[1.0, -2.0, 3.0, 0.5, 0.0, -1.0]] * N)
        td["action"] = a
        s = base.state
        torso_pos, torso_quat = s.torso_pos_w.clone(), s.torso_quat_w.clone()
        env.step(td)
    finally:
        upper.frozen_action = orig
    composed = seen["composed"]
    want = ref.clone()
    want[..., 2:5] += 0.1 * a.reshape(N, 2, 3)
    torch.testing.assert_close(composed, want)
    assert torch.equal(composed[..., [0, 1, 5]], ref[..., [0, 1, 5]])  # x, y, yaw untouched
    pos, quat = D.goal_heading_to_torso(composed, torso_pos, torso_quat)
    torch.testing.assert_close(seen["goal"], torch.cat((pos.flatten(1), quat_to_rot6d(quat).flatten(1)), -1))
    torch.testing.assert_close(base.task.command("delta").action, a)


def test_frozen_policies_get_no_gradient(delta_env):
    frozen = [t for t in delta_env.transform.transforms if hasattr(t, "frozen_action")]
    assert len(frozen) == 2
    for t in frozen:
        assert all(not p.requires_grad for p in t.actor.parameters())


def _fake_env(hand_pos_w, hand_quat_w, target, action, last_action):
    cmd = SimpleNamespace(target=target, action=action, last_action=last_action)
    env = SimpleNamespace(state=SimpleNamespace(hand_pos_w=lambda: hand_pos_w, hand_quat_w=lambda: hand_quat_w))
    env.task = SimpleNamespace(command=lambda name: cmd)
    cmd.target_quat_w = lambda: D.DeltaTargetCommand.target_quat_w(SimpleNamespace(env=env, target=target))
    return env


def test_delta_reward_terms_against_hand_computations():
    # left hand at 0.8 m, right at 1.0 m; targets 0.9 m both
    pos = torch.tensor([[[0.3, 0.2, 0.8], [0.3, -0.2, 1.0]]])
    # left hand: roll 0.3, pitch 0, yaw 1.0; right: identity
    ql = quat_from_euler_xyz(torch.tensor(0.3), torch.tensor(0.0), torch.tensor(1.0))
    quat = torch.stack([ql, torch.tensor([1.0, 0.0, 0.0, 0.0])])[None]
    target = torch.tensor([[[0.9, 0.0, 0.0], [0.9, 0.0, 0.2]]])  # right: pitch* 0.2
    a, a_prev = torch.tensor([[0.1, -0.2, 0.0, 0.3, 0.0, 0.0]]), torch.tensor([[0.0, 0.0, 0.0, 0.3, 0.1, 0.0]])
    env = _fake_env(pos, quat, target, a, a_prev)
    torch.testing.assert_close(D.hand_height_l2(env), torch.tensor([0.01 + 0.01]))
    # left: the target keeps the hand's yaw 1.0, so the error is the roll 0.3 alone; right: 0.2
    torch.testing.assert_close(D.hand_orientation_log(env), torch.tensor([0.5]), atol=1e-5, rtol=0)
    torch.testing.assert_close(D.delta_action_rate(env), torch.tensor([0.01 + 0.04 + 0.01]))
    torch.testing.assert_close(D.delta_action_l2(env), torch.tensor([0.01 + 0.04 + 0.09]))
    # the hand-height kernel (experiment=delta): both hands 0.1 m off at std 0.05 -> exp(-4) each, mean
    torch.testing.assert_close(D.hand_height_exp(env, std=0.05), torch.tensor([math.exp(-4.0)]))


def test_the_hand_terms_worst_hand_form_pays_only_the_worse_hand():
    """``params.reduce=worst``: left 0.05 m off, right 0.1 m off at std 0.05 -> exp(-4), the
    right hand's alone (the mean would be (exp(-1) + exp(-4)) / 2); v_z 0.1 / 0.3 m/s -> 2 x 0.09
    (the sum would be 0.01 + 0.09). An unknown reduce names the key and what is allowed."""
    pos = torch.tensor([[[0.3, 0.2, 0.85], [0.3, -0.2, 1.0]]])
    quat = torch.tensor([[[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]])
    target = torch.tensor([[[0.9, 0.0, 0.0], [0.9, 0.0, 0.0]]])
    env = _fake_env(pos, quat, target, torch.zeros(1, 6), torch.zeros(1, 6))
    torch.testing.assert_close(D.hand_height_exp(env, std=0.05, reduce="worst"), torch.tensor([math.exp(-4.0)]))
    torch.testing.assert_close(D.hand_height_exp(env, std=0.05), torch.tensor([(math.exp(-1.0) + math.exp(-4.0)) / 2]))
    env.state.hand_lin_vel_w = lambda: torch.tensor([[[0.0, 0.0, 0.1], [0.5, 0.0, -0.3]]])
    torch.testing.assert_close(D.hand_vel_z_l2(env, reduce="worst"), torch.tensor([2 * 0.09]))
    torch.testing.assert_close(D.hand_vel_z_l2(env), torch.tensor([0.01 + 0.09]))
    with pytest.raises(ValueError, match=r"params.reduce='max'; allowed: \['mean', 'worst'\]"):
        D.hand_height_exp(env, reduce="max")


def test_torso_frame_baseline_holds_the_goal_still_while_the_torso_bobs():
    """HeadingGoalToTorso.torso_frame_height_m (the scenarios' paper baseline): the upper
    policy's torso-frame goal is the heading goal minus that height, whatever the torso's
    real height and tilt; without it the goal moves against the torso's motion."""

    from tensordict import TensorDict

    from locomanip.transforms import HeadingGoalToTorso

    goal = torch.tensor([[[0.3, 0.2, 0.9, 0.0, 0.0, 0.0], [0.3, -0.2, 0.9, 0.0, 0.0, 0.0]]])
    state = SimpleNamespace(torso_pos_w=torch.tensor([[0.5, 0.0, 0.8]]),
                            torso_quat_w=quat_from_euler_xyz(torch.tensor([0.1]), torch.tensor([0.05]), torch.tensor([0.0])))
    t = HeadingGoalToTorso(SimpleNamespace(state=state), encoding="rot6d")
    out = []
    for h in (None, 0.78):
        t.torso_frame_height_m = h
        for z in (0.78, 0.82):  # the torso bobs by 4 cm
            state.torso_pos_w = torch.tensor([[0.5, 0.0, z]])
            out.append(t._inv_call(TensorDict({"hand_goal_w": goal}, [1]))["upper_hand_goal_torso"][0, :6].clone())
    assert not torch.allclose(out[0], out[1], atol=1e-3)  # live: the goal follows the torso
    torch.testing.assert_close(out[2], out[3])  # held in the torso frame
    torch.testing.assert_close(out[2], torch.tensor([0.3, 0.2, 0.12, 0.3, -0.2, 0.12]), atol=1e-6, rtol=0)


def test_target_sampling_ranges_and_resume_state(delta_env):
    cmd = delta_env.base_env.task.command("delta")
    delta_env.reset()
    t = cmd.target
    assert ((t[..., 0] >= 0.85) & (t[..., 0] <= 1.0)).all()
    assert (t[..., 1:].abs() <= math.pi / 2).all()
    state = cmd.state_dict()
    cmd.target.zero_()
    cmd.load_state_dict(state)
    assert torch.equal(cmd.target, t)


def test_delta_setup_reads_each_frozen_checkpoint_once(monkeypatch):
    """Building the delta env needs each frozen policy's config and weights several times;
    each file is read once (a 2 s torch.load each before)."""
    from locomanip.factory import compose, make_training_env, to_typed
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.stages import delta as delta_stage
    from tests.helpers import smoke_lower_policy

    lower = smoke_lower_policy()
    getattr(delta_stage, "_FROZEN", {}).clear()
    reads = []
    real = ckpt_io.load
    monkeypatch.setattr(ckpt_io, "load", lambda ref: reads.append(ref) or real(ref))
    cfg = to_typed(compose(["stage=delta", "env.num_envs=2", f"stage.lower_policy={lower}"]))
    make_training_env(cfg).close()
    assert sorted(reads) == sorted([lower, "pretrained:upper"])


def test_frozen_arms_are_filtered_as_in_the_frozen_lower_policys_training(tmp_path, delta_env):
    """A lower policy trained with stage.upper_action_ema=0.5 gets the same arm filter under the
    delta stage: the applied arm action is 0.5 * the upper policy's output + 0.5 * the last
    one (0 after a reset). The paper's lower (no filter) gets the raw output."""
    from locomanip.factory import make_training_env, train
    from tests.helpers import smoke_cfg

    lower = train(smoke_cfg(tmp_path, "stage.upper_action_ema=0.5", stage="lower"))
    cfg = to_typed(compose(["stage=delta", f"env.num_envs={N}", f"stage.lower_policy={lower}"]))
    for env, ema in ((make_training_env(cfg, seed=2), 0.5), (delta_env, 1.0)):
        upper = next(t for t in env.transform.transforms if getattr(t, "obs_keys", None) and "upper_hand_goal_torso" in t.obs_keys)
        raw = {}
        net_forward = upper.actor.forward

        def spy(obs, net_forward=net_forward, raw=raw):  # bound now: each loop pass has its own
            out = net_forward(obs)
            raw["a"] = out[0].detach().clone()
            return out

        upper.actor.forward = spy
        try:
            td = env.reset()
            td["action"] = torch.zeros(N, 6)
            env.step(td)
        finally:
            upper.actor.forward = net_forward
        torch.testing.assert_close(env.base_env.action[:, 15:].float(), (ema * raw["a"]).clamp(-10, 10))


def test_force_sign_input_reads_as_the_frozen_lower_policy_was_trained(tmp_path):
    """A lower policy trained with stage.force.sign_obs=with_force reads s = 0 at f* = 0; the
    delta stage used its own default (always: s = +1) and so fed the shipped lower policy an
    input it walks off with. The delta env's force command now takes the lower policy's."""
    from locomanip.factory import make_training_env, train
    from locomanip.transforms import ForceCommand
    from tests.helpers import smoke_cfg

    lower = train(smoke_cfg(tmp_path, "stage.force.sign_obs=with_force", stage="lower"))
    cfg = to_typed(compose(["stage=delta", f"env.num_envs={N}", f"stage.lower_policy={lower}"]))
    assert cfg.stage.force.sign_obs == "always"  # the delta stage's own value is not the one used
    env = make_training_env(cfg, seed=2)
    fc = next(t for t in env.transform.transforms if isinstance(t, ForceCommand))
    assert fc.sign_obs == "with_force"
    fc.pin(0.0, 1.0)
    td = env.reset()
    td["action"] = torch.zeros(N, 6)
    nxt = env.step(td)["next"]
    assert torch.equal(nxt["force_sign"], torch.zeros(N, 1))
    env.close()


def test_level_targets_share(delta_env):
    """stage.target.level_prob (ours; 0 in the paper's recipe): that share of G^h draws has
    roll* = pitch* = 0 for both hands, heights unchanged in range; 0 leaves the paper's draw."""
    from locomanip.mdp.delta import DeltaTargetCommand

    base = delta_env.base_env
    cmd = DeltaTargetCommand(level_prob=0.5)
    cmd.bind(base)
    ids = torch.arange(base.num_envs)
    level = 0
    for _ in range(200):
        cmd._resample(ids)
        flat = (cmd.target[..., 1:] == 0).all(-1).all(-1)
        level += int(flat.sum())
        assert ((cmd.target[..., 0] >= 0.85) & (cmd.target[..., 0] <= 1.0)).all()
    share = level / (200 * base.num_envs)
    assert 0.4 < share < 0.6
    paper = DeltaTargetCommand()
    paper.bind(base)
    paper._resample(ids)
    assert (paper.target[..., 1:] != 0).all()
    with pytest.raises(ValueError, match="level_prob"):
        DeltaTargetCommand(level_prob=1.5)


def test_hand_vertical_velocity_term_is_the_palms_world_z_rate(delta_env):
    """``hand_vel_z_l2`` (experiment=delta) is sum over hands of v_z^2, v_z the palm
    sites' world vertical velocity: across env steps, the sensor's mean over each step matches
    the world height's finite difference (a torso-frame or horizontal velocity would not)."""
    from locomanip.mdp.rewards import REWARDS

    env, base = delta_env, delta_env.base_env
    td = env.reset()
    g = torch.Generator().manual_seed(3)
    z, vz = [], []
    for _ in range(25):
        z.append(base.state.hand_pos_w()[..., 2].clone())
        vz.append(base.state.hand_lin_vel_w()[..., 2].clone())
        td["action"] = 3.0 * torch.randn(N, 6, generator=g)  # 30 cm goal jumps: the hands move
        td = env.step(td)["next"]
    z, vz = torch.stack(z), torch.stack(vz)
    rate = (z[1:] - z[:-1]) / base.step_dt_s
    mean_v = (vz[1:] + vz[:-1]) / 2
    assert rate.abs().mean() > 0.05  # the hands really moved vertically
    assert (rate - mean_v).square().mean().sqrt() < 0.3 * rate.square().mean().sqrt()
    v = base.state.hand_lin_vel_w()[..., 2]
    torch.testing.assert_close(REWARDS["hand_vel_z_l2"](base), v.square().sum(-1))


def test_a_delta_run_resumed_midway_equals_the_uninterrupted_run(tmp_path):
    """2 + 2 iterations give the numbers of 4 with the shipped recipe (hand load, squat share,
    per-arm query). The goal frame reads the torso's sensor pose at action time; the restore
    recomputed it at the saved qpos, one substep ahead of what the running env had, so every
    resumed delta run drifted from its uninterrupted twin (the env now saves the sensors)."""
    from locomanip.factory import train
    from tests.helpers import metrics_without_timing, smoke_cfg

    ov = ["experiment=delta", "stage.lower_policy=pretrained:lower", "stage.upper_query=per_arm", "env.num_envs=8"]
    full = train(smoke_cfg(tmp_path / "full", *ov, "iterations=4", stage="delta"))
    part = train(smoke_cfg(tmp_path / "part", *ov, "iterations=2", stage="delta"))
    resumed = train(smoke_cfg(tmp_path / "part", *ov, "iterations=4", f"resume={part}", stage="delta"))
    a, b = metrics_without_timing(resumed), metrics_without_timing(full)
    assert [r["iteration"] for r in a] == [0, 1, 2, 3]
    assert a == b


def test_a_branch_that_names_another_frozen_lower_policy_runs_that_one(tmp_path):
    """``resume=<delta run> stage.lower_policy=<other>``: the resumed env's frozen lower actor
    holds the other file's weights. The checkpoint kept the frozen actors' weights in the env's
    transform state and the restore loaded them over the new file's, so such a branch trained
    on beside the old lower while its config and pins named the new one."""
    from locomanip.factory import make_training_env, train
    from locomanip.rl.policy import load_actor
    from locomanip.rl.trainer import Trainer
    from locomanip.transforms.frozen_policy import FrozenPolicyAction
    from tests.helpers import smoke_cfg

    run = train(smoke_cfg(tmp_path / "run", "env.num_envs=4", "iterations=1", stage="delta"))  # over the smoke lower
    branch = smoke_cfg(tmp_path / "branch", "env.num_envs=4", "iterations=2", f"resume={run}",
                       "stage.lower_policy=pretrained:lower", stage="delta")  # fmt: skip
    trainer = Trainer(branch, make_training_env)
    frozen = [t for t in trainer.env.transform.transforms if isinstance(t, FrozenPolicyAction)]
    lower = next(t for t in frozen if "lower_joint_pos_rel" in t.obs_keys)
    want = load_actor("pretrained:lower").net.state_dict()
    have = lower.actor.state_dict()
    assert all(torch.equal(have[k], want[k]) for k in want)
    assert not any(".actor." in k for k in torch.load(run / "checkpoints" / "last.pt", weights_only=False)["env"]["transforms"])


@pytest.mark.parametrize("window", [False, True])
def test_height_error_integral_sums_dt_times_the_observed_error_and_clips(delta_env, window):
    """``delta_height_error_integral`` (ours, opt-in): each step adds dt x the height error
    the policy observes on that step, against the target after that step's resample; it is 0
    at reset and clipped at +-integral_clip_ms. Checked against a hand sum over a rollout.
    ``window``: ``integral_window_m`` set between the errors seen, so only those within it add."""
    from locomanip.mdp.delta import (
        DeltaTargetCommand,
        delta_height_error,
        delta_height_error_integral,
    )

    base = delta_env.base_env
    cmd = base.task.command("delta")
    saved = (cmd.integrate, cmd.integral_clip_ms, cmd.integral_window_m)
    cmd.integrate, cmd.integral_clip_ms = True, 0.004  # small: the clip is reached in a few steps
    try:
        td = delta_env.reset()
        ids = torch.arange(base.num_envs)
        cmd.reset(ids)
        w = float(delta_height_error(base).abs().median()) if window else None
        cmd.integral_window_m = w
        want = torch.zeros(base.num_envs, 2)
        clipped, left_out = False, 0
        for _ in range(12):
            td["action"] = torch.zeros(delta_env.action_spec.shape)
            td = delta_env.step(td)["next"]
            done = td["done"].flatten()
            err = delta_height_error(base)
            if window:
                left_out += int((err.abs() > w).sum())
                err = torch.where(err.abs() <= w, err, 0.0)
            want = (want + base.step_dt_s * err).clamp(-0.004, 0.004)
            want[done] = 0.0
            have = delta_height_error_integral(base)
            torch.testing.assert_close(have[~done], want[~done], atol=1e-7, rtol=0)
            want = have.clone()  # an env reset by TorchRL's autoreset restarts at 0 in both
            clipped |= bool((have.abs() == 0.004).any())
        assert clipped
        if window:
            assert left_out > 0  # the window left errors out of the sum
        cmd.reset(ids)
        assert (cmd.height_error_int == 0).all()
    finally:
        cmd.integrate, cmd.integral_clip_ms, cmd.integral_window_m = saved
    with pytest.raises(ValueError, match="integral_clip_ms"):
        DeltaTargetCommand(integral_clip_ms=0.0)
    with pytest.raises(ValueError, match="integral_window_m=0.0"):
        DeltaTargetCommand(integral_window_m=0.0)


def test_widen_adds_an_input_that_leaves_the_policy_unchanged_and_trains_on(tmp_path):
    """``python -m locomanip.rl.widen``: a trained delta gets the integral input. The widened
    actor gives the same actions whatever the new input reads (its first-layer columns are
    0), its critic the same values, the branch records its parent, and it resumes under
    experiment=delta_integral and trains, its new columns moving."""
    from locomanip.factory import train
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.rl.policy import load_actor
    from locomanip.rl.widen import main as widen_main
    from locomanip.rl.widen import widen
    from tests.helpers import smoke_cfg

    ov = ["experiment=delta", "stage.lower_policy=pretrained:lower", "env.num_envs=4"]
    # experiment=delta without the integral input (the shipped delta has it since 2026-12-24)
    pol = [k for k in to_typed(compose(["stage=delta", "experiment=delta"])).stage.policy_obs if k != "delta_height_error_integral"]
    cri = [k for k in to_typed(compose(["stage=delta", "experiment=delta"])).stage.critic_obs if k != "delta_height_error_integral"]
    without = [f"stage.policy_obs=[{','.join(pol)}]", f"stage.critic_obs=[{','.join(cri)}]",
               "~stage.obs_std_floor.delta_height_error_integral"]  # fmt: skip
    run = train(smoke_cfg(tmp_path / "run", *ov, *without, "iterations=1", stage="delta"))
    assert "delta_height_error_integral" not in ckpt_io.load(str(run))["obs_dims"]["policy_keys"]
    branch = tmp_path / "branch"
    widen_main([str(run), f"run_dir={branch}", "key=delta_height_error_integral", "dim=2"])
    old, new = ckpt_io.load(str(run)), ckpt_io.load(str(branch))
    assert new["obs_dims"]["policy_keys"][-1] == "delta_height_error_integral"
    assert new["obs_dims"]["policy"] == [*old["obs_dims"]["policy"], 2]
    assert new["obs_dims"]["critic"] == [*old["obs_dims"]["critic"], 2]
    a_old, a_new = load_actor(old).net, load_actor(new).net
    x = torch.randn(16, sum(old["obs_dims"]["policy"]))
    for extra in (torch.zeros(16, 2), 5.0 * torch.randn(16, 2)):
        torch.testing.assert_close(a_new(torch.cat((x, extra), -1))[0], a_old(x)[0], atol=0, rtol=0)
    assert "parent:" in new["config_yaml"] and f"@{old['iteration']}" in new["config_yaml"]
    with pytest.raises(SystemExit, match="already has checkpoints"):
        widen_main([str(run), f"run_dir={branch}", "key=delta_height_error_integral", "dim=2"])
    with pytest.raises(ValueError, match="already"):
        widen(ckpt_io.load(str(branch)), "delta_height_error_integral", 2)
    resumed = train(smoke_cfg(branch, "experiment=delta_integral", *ov[1:], "iterations=3", f"resume={branch}",
                              stage="delta"))  # fmt: skip
    after = ckpt_io.load(str(resumed))
    w = after["ppo"]["actor"]["mlp.0.weight"]
    assert w.shape[1] == sum(new["obs_dims"]["policy"])
    assert w[:, -2:].abs().sum() > 0  # the new input is being learnt
    assert after["iteration"] == 2
