"""The lower-body stage: frozen upper policy, privileged critic, force curriculum on resume,
the ablations as configs and as smoke trainings."""

import pytest
import torch

from locomanip.factory import compose, make_training_env, to_typed, train
from locomanip.rl.policy import load_actor
from locomanip.rl.ppo import group_keys
from tests.helpers import metrics_without_timing, smoke_cfg

pytestmark = pytest.mark.smoke
# every cycle meets C as soon as f* = f_max (2-step cycles): the curriculum moves in a smoke run
MOVING = ["stage.velocity.period_s=0.04", "stage.force.eps_dis_m=-1.0", "stage.force.eps_lin=100.0",
          "stage.force.eps_ang=100.0"]  # fmt: skip


def test_frozen_upper_policy_drives_the_arms_and_the_critic_alone_sees_the_root_velocity():
    cfg = to_typed(compose(["stage=lower", "env.num_envs=4", "stage.randomization.enabled=false"]))
    env = make_training_env(cfg)
    policy_keys, critic_keys = group_keys(env)
    assert "base_lin_vel_b" in critic_keys and "base_lin_vel_b" not in policy_keys
    assert env.action_spec.shape == (4, 15)  # the learner drives waist and legs only
    td = env.reset()
    upper = load_actor("pretrained:upper")
    obs = torch.cat([td[k] for k in ("upper_joint_pos_rel", "upper_joint_vel", "upper_last_action", "hand_goal_torso")], -1)
    expected = upper.net(obs)[0].detach()
    td["action"] = torch.zeros(4, 15)
    env.step(td)
    base = env.base_env
    ctrl = base.sim.field("ctrl")
    torch.testing.assert_close(ctrl[:, 15:], base.default_ctrl[15:] + 0.5 * expected.double().clamp(-10, 10))
    assert all(not p.requires_grad for p in env.transform.transforms[1].actor.parameters())


def test_lower_resume_restores_the_force_curriculum_exactly(tmp_path):
    full = train(smoke_cfg(tmp_path / "full", "iterations=4", *MOVING, stage="lower"))
    part = train(smoke_cfg(tmp_path / "part", "iterations=2", *MOVING, stage="lower"))
    resumed = train(smoke_cfg(tmp_path / "part", "iterations=4", f"resume={part}", *MOVING, stage="lower"))
    a, b = metrics_without_timing(resumed), metrics_without_timing(full)
    assert a == b
    assert b[-1]["force/f_max_mean_n"] > 0  # the curriculum did move


@pytest.mark.parametrize("ablation", ["none", "no_curriculum", "no_force_sampling"])
def test_each_lower_ablation_trains(tmp_path, ablation):
    run = train(smoke_cfg(tmp_path, "iterations=2", f"ablation={ablation}", stage="lower"))
    assert (run / "checkpoints" / "last.pt").is_file()


def test_lower_ablation_configs_change_only_the_force_command():
    base = to_typed(compose(["stage=lower"])).stage.force
    nc = to_typed(compose(["stage=lower", "ablation=no_curriculum"])).stage.force
    ns = to_typed(compose(["stage=lower", "ablation=no_force_sampling"])).stage.force
    assert (nc.curriculum, nc.sampling, nc.f_max_init_n) == (False, "uniform", 50.0)
    assert (ns.curriculum, ns.sampling, ns.f_max_init_n) == (True, "max", base.f_max_init_n)


def test_a_curriculum_run_resumed_as_no_curriculum_samples_up_to_50_n(tmp_path):
    """Branching the ablation off a checkpoint (the contrast at a common budget): without the
    curriculum f_max is the config's 50 N, not the checkpoint's curriculum value."""
    part = train(smoke_cfg(tmp_path / "part", "iterations=2", *MOVING, stage="lower"))
    from locomanip.rl import checkpoint as ckpt_io

    assert ckpt_io.load(str(part))["curriculum_fmax_n"] < 50.0
    branch = train(smoke_cfg(tmp_path / "part", "iterations=3", f"resume={part}", "ablation=no_curriculum",
                             *MOVING, stage="lower"))  # fmt: skip
    last = metrics_without_timing(branch)[-1]
    assert last["force/f_max_mean_n"] == last["force/f_max_min_n"] == 50.0


def test_lower_eval_writes_the_command_grid(tmp_path, capsys):
    """``python -m locomanip.eval stage=lower``: eval.json has the issue's layout (total,
    by_force_n, 27 cells, trained_env_steps, curriculum_fmax_n), each with the gate's metrics and
    the step rate, and ``run dir:`` is the last line."""
    import json

    from locomanip import eval as eval_mod

    run = train(smoke_cfg(tmp_path / "run", "iterations=1", stage="lower"))
    capsys.readouterr()
    eval_mod.main(["stage=lower", f"checkpoint={run}", "eval.episodes_per_cell=1", "eval.episode_s=0.2",
                   f"run_dir={tmp_path / 'e'}"])  # fmt: skip
    assert capsys.readouterr().out.strip().splitlines()[-1] == f"run dir: {tmp_path / 'e'}"
    r = json.loads((tmp_path / "e" / "eval.json").read_text())
    keys = {"lin_vel_error_mps", "ang_vel_error_radps", "fall_rate", "touchdowns_per_s"}
    assert set(r["by_force_n"]) == {"0", "20", "40"} and len(r["cells"]) == 27
    assert all(keys <= set(m) for m in [r["total"], *r["by_force_n"].values(), *r["cells"]])
    assert {(c["vx"], c["wz"], c["force_n"]) for c in r["cells"]} == {
        (vx, wz, f) for vx in (0.0, 0.5, 1.0) for wz in (0.0, 1.0, -1.0) for f in (0.0, 20.0, 40.0)}
    assert r["trained_env_steps"] > 0 and r["curriculum_fmax_n"] == 0.0


def test_a_step_is_a_touchdown_after_a_real_air_phase():
    from types import SimpleNamespace

    from locomanip.stages.lower import MIN_STEP_AIR_S, step_touchdowns

    feet = SimpleNamespace(first_contact=torch.tensor([[1.0, 0.0], [1.0, 1.0], [0.0, 0.0]]),
                           last_air_time_s=torch.tensor([[0.02, 0.5], [0.3, MIN_STEP_AIR_S], [0.4, 0.4]]))
    # env 0: a one-step flicker and a foot still in the air; env 1: two steps; env 2: no touchdown
    assert step_touchdowns(feet).tolist() == [0, 2, 0]


def test_upper_action_ema_low_passes_the_frozen_arm_action():
    """stage.upper_action_ema=0.5: each step the arms get 0.5 * the upper policy's action plus
    0.5 * what they got last step (0, the default pose, right after a reset)."""
    cfg = to_typed(compose(["stage=lower", "env.num_envs=4", "stage.randomization.enabled=false",
                            "stage.upper_action_ema=0.5"]))  # fmt: skip
    env = make_training_env(cfg)
    upper = load_actor("pretrained:upper")
    keys = ("upper_joint_pos_rel", "upper_joint_vel", "upper_last_action", "hand_goal_torso")
    base = env.base_env
    td = env.reset()
    prev = torch.zeros(4, 14)
    for _ in range(3):
        raw = upper.net(torch.cat([td[k] for k in keys], -1))[0].detach()
        torch.testing.assert_close(td["upper_last_action"], prev)
        td["action"] = torch.zeros(4, 15)
        td = env.step(td)["next"]
        applied = base.action[:, 15:].float()
        torch.testing.assert_close(applied, (0.5 * raw + 0.5 * prev).clamp(-10, 10))
        prev = applied.clone()
    assert not torch.allclose(applied, raw)  # it did filter


def test_upper_action_ema_out_of_range_is_refused_before_any_work():
    with pytest.raises(ValueError, match=r"stage.upper_action_ema=0.0: must be a finite number > 0.0 and <= 1.0"):
        to_typed(compose(["stage=lower", "stage.upper_action_ema=0.0"]))


def test_an_upper_policy_that_reads_its_hand_pose_runs_frozen_in_the_lower_stage(tmp_path):
    """An upper policy with hand_pose_torso among its inputs: the lower
    stage feeds it the palms' own torso-frame pose (the state's, as the upper stage does) and
    the arms get that policy's action."""
    run = train(smoke_cfg(tmp_path / "up", "iterations=1", "stage.policy_obs=[joint_pos_rel,joint_vel,last_action,hand_goal_torso,hand_pose_torso]",
                          stage="upper"))  # fmt: skip
    upper = load_actor(str(run))
    assert upper.obs_keys[-1] == "hand_pose_torso" and upper.obs_dims[-1] == 18
    cfg = to_typed(compose(["stage=lower", "env.num_envs=3", "stage.randomization.enabled=false", f"stage.upper_policy={run}"]))
    env = make_training_env(cfg)
    td = env.reset()
    base = env.base_env
    s = base.state
    pose = td["upper_hand_pose_torso"]
    torch.testing.assert_close(pose[:, :6], s.hand_pos_torso().flatten(1))
    obs = torch.cat([td[k] for k in ("upper_joint_pos_rel", "upper_joint_vel", "upper_last_action", "hand_goal_torso",
                                     "upper_hand_pose_torso")], -1)  # fmt: skip
    expected = upper.net(obs)[0].detach()
    td["action"] = torch.zeros(3, 15)
    env.step(td)
    torch.testing.assert_close(base.sim.field("ctrl")[:, 15:], base.default_ctrl[15:] + 0.5 * expected.double().clamp(-10, 10))
