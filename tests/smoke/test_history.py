"""The observation history (``<key>_history``, ``stage.obs_history_frames``): what it holds in
training, from a reset and across partial resets; that a run with it resumes bit for bit;
that the delta stage runs a frozen lower that reads it; and that the robot-side builder
reproduces it tick by tick from what a robot provides."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from locomanip.factory import compose, make_training_env, to_typed, train
from tests.helpers import metrics_without_timing, smoke_cfg

pytestmark = pytest.mark.smoke

FRAMES = 3
LOWER_OBS = ("joint_pos_rel,joint_vel,base_ang_vel_b,projected_gravity_b,last_action,velocity_command,force_command,"
             "force_sign")  # fmt: skip
HISTORY = ("stage.obs_history_frames=3",
           f"stage.policy_obs=[{LOWER_OBS},joint_vel_history,base_ang_vel_b_history,last_action_history]")  # fmt: skip


def test_history_holds_the_last_frames_oldest_first_and_restarts_at_a_reset():
    """Each env's history is its last FRAMES values, oldest first; an env that resets (a 0.2 s
    episode, 10 steps) holds its reset value in every slot, the others go on."""
    cfg = to_typed(compose(["stage=lower", "env.num_envs=3", "env.num_threads=1", *HISTORY]))
    cfg.stage.episode_length_s = 0.2
    env = make_training_env(cfg, seed=3)
    td = env.reset()
    seen: list[list[torch.Tensor]] = [[td["joint_vel"][i].clone()] * FRAMES for i in range(3)]
    gen = torch.Generator().manual_seed(0)
    resets = 0
    for _ in range(25):
        td["action"] = torch.randn(3, 15, generator=gen)
        stepped, td = env.step_and_maybe_reset(td)
        for i in range(3):
            if stepped["next", "done"][i]:
                seen[i] = [td["joint_vel"][i].clone()] * FRAMES
                resets += 1
            else:
                seen[i] = [*seen[i][1:], td["joint_vel"][i].clone()]
            torch.testing.assert_close(td["joint_vel_history"][i], torch.cat(seen[i]), rtol=0, atol=0)
            # the policy's input carries it where the config lists it
            assert td["policy_obs"].shape[-1] == 15 + 15 + 3 + 3 + 15 + 2 + 1 + 1 + FRAMES * (15 + 3 + 15)
    assert resets >= 3  # every env reset at least once inside the trace
    # this step's value is the newest frame
    torch.testing.assert_close(td["base_ang_vel_b_history"][:, -3:], td["base_ang_vel_b"])


def test_a_history_input_without_frames_is_refused_naming_the_key():
    cfg = to_typed(compose(["stage=lower", "env.num_envs=2", f"stage.policy_obs=[{LOWER_OBS},joint_vel_history]"]))
    with pytest.raises(ValueError, match=r"stage.obs_history_frames=0.*joint_vel_history.*>= 2"):
        make_training_env(cfg)


def test_a_lower_run_with_a_history_resumed_midway_equals_the_uninterrupted_run(tmp_path):
    """The history's buffers are checkpointed (CatFrames creates them lazily: a fresh env could
    neither save nor load them), so 2 + 2 iterations give the numbers of 4."""
    full = train(smoke_cfg(tmp_path / "full", "iterations=4", *HISTORY, stage="lower"))
    part = train(smoke_cfg(tmp_path / "part", "iterations=2", *HISTORY, stage="lower"))
    saved = torch.load(part / "checkpoints" / "last.pt", weights_only=False)["env"]["transforms"]
    assert any(k.endswith("_cat_buffers_joint_vel") for k in saved)
    resumed = train(smoke_cfg(tmp_path / "part", "iterations=4", f"resume={part}", *HISTORY, stage="lower"))
    assert metrics_without_timing(resumed) == metrics_without_timing(full)


@pytest.fixture(scope="module")
def history_lower(tmp_path_factory):
    """A smoke-trained lower policy that reads histories, and its export beside pretrained:upper."""
    from locomanip.export import export

    tmp = tmp_path_factory.mktemp("history")
    run = train(smoke_cfg(tmp / "lower_run", *HISTORY, stage="lower"))
    export(str(run), tmp / "exp")
    export("pretrained:upper", tmp / "exp")
    return run, tmp / "exp"


def test_the_delta_stage_runs_a_frozen_lower_that_reads_a_history(history_lower):
    """The delta env keeps the frozen lower's histories over its own keys (lower_joint_vel, ...)
    and the frozen lower's input is the one its own stage would build from them."""
    from locomanip.transforms.frozen_policy import FrozenPolicyAction

    run, _ = history_lower
    cfg = to_typed(compose(["stage=delta", "env.num_envs=2", "env.num_threads=1", f"stage.lower_policy={run}",
                            "stage.squat_share=0.0"]))  # fmt: skip
    env = make_training_env(cfg, seed=1)
    lower = next(t for t in env.transform.transforms if isinstance(t, FrozenPolicyAction) and "lower_joint_pos_rel" in t.obs_keys)
    assert lower.obs_keys[-3:] == ["lower_joint_vel_history", "base_ang_vel_b_history", "lower_last_action_history"]
    td = env.reset()
    frames = [td["lower_joint_vel"].clone()] * FRAMES
    for _ in range(4):
        td["action"] = torch.zeros(2, 6)
        td = env.step(td)["next"]
        frames = [*frames[1:], td["lower_joint_vel"].clone()]
    torch.testing.assert_close(td["lower_joint_vel_history"], torch.cat(frames, -1), rtol=0, atol=0)
    assert td["lower_last_action_history"].abs().sum() > 0  # the frozen lower's own actions, stepped


def test_the_controller_builds_the_history_as_training_does_across_resets(history_lower):
    """Along a training rollout with partial resets, a controller per env (its ``history``
    committed each tick, emptied at a reset) builds the lower's whole input, histories included,
    from what a robot provides; the export names the frames."""
    from locomanip.deploy import Controller
    from locomanip.rl.policy import load_actor
    from locomanip.transforms.force_command import find_force_command
    from tests.smoke.test_deploy import _commands, _robot_state

    run, exp = history_lower
    ctrl = Controller(lower=exp / "lower.onnx", upper=exp / "upper.onnx")
    assert ctrl.lower.meta["obs_history_frames"] == FRAMES
    cfg = to_typed(compose(["stage=lower", "env.num_envs=3", "env.num_threads=1", *HISTORY]))
    cfg.stage.episode_length_s = 0.3
    cfg.stage.force.f_max_init_n = 30.0
    env = make_training_env(cfg, seed=5)
    base, fc = env.base_env, find_force_command(env)
    lower = load_actor(str(run))
    td = env.reset()
    history: list[dict] = [{} for _ in range(3)]
    resets = 0
    for _ in range(30):
        for i in range(3):
            ctrl.last_action = {"lower": base.action[i, :15].numpy().copy(), "upper": base.action[i, 15:].numpy().copy()}
            ctrl.history = {"lower": history[i], "upper": {}}
            out: dict = {}
            o = ctrl.observation("lower", _robot_state(base, i), _commands(base, fc, i), history_out=out)
            np.testing.assert_allclose(o, td["policy_obs"][i].numpy(), atol=2e-6, rtol=0)
            history[i] = out
        with torch.no_grad():
            td["action"] = lower.net(td["policy_obs"])[0] * 3.0
        stepped, td = env.step_and_maybe_reset(td)
        for i in range(3):
            if stepped["next", "done"][i]:
                history[i], resets = {}, resets + 1
    assert resets >= 3


def test_widen_adds_a_history_with_its_base_statistics_and_the_policy_unchanged(tmp_path):
    """``rl.widen ... frames=3 key=joint_vel_history``: the history's normaliser entries are
    joint_vel's, once per frame (with variance 0 the 1e-2 eps divided it: a widened lower read
    its joint angles as +-10 and walked at 0.84 m/s error after 2 iterations, against 0.17), the
    saved rollout holds joint_vel in every frame, the actions are unchanged, and the branch trains."""
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.rl.policy import load_actor
    from locomanip.rl.widen import main as widen_main

    run = train(smoke_cfg(tmp_path / "run", "iterations=1", stage="lower"))
    branch = tmp_path / "branch"
    with pytest.raises(SystemExit, match="frames="):
        widen_main([str(run), f"run_dir={branch}", "groups=policy", "key=joint_vel_history", "dim=45"])
    widen_main([str(run), f"run_dir={branch}", "groups=policy", "frames=3", "key=joint_vel_history", "dim=45"])
    old, new = ckpt_io.load(str(run)), ckpt_io.load(str(branch))
    keys, dims = old["obs_dims"]["policy_keys"], old["obs_dims"]["policy"]
    i = keys.index("joint_vel")
    s = slice(sum(dims[:i]), sum(dims[: i + 1]))
    for buf in ("mean", "var"):
        torch.testing.assert_close(new["ppo"]["actor"][f"norm.{buf}"][-45:], old["ppo"]["actor"][f"norm.{buf}"][s].repeat(3))
    td = new["ppo"]["td"]
    torch.testing.assert_close(td["joint_vel_history"], td["joint_vel"].repeat(1, 3))
    a_old, a_new = load_actor(str(run)), load_actor(str(branch))
    obs = td["policy_obs"]
    torch.testing.assert_close(a_new.net(obs)[0], a_old.net(obs[:, :-45])[0])
    resumed = train(smoke_cfg(branch, "iterations=2", f"resume={branch}", "stage.obs_history_frames=3",
                              f"stage.policy_obs=[{','.join(keys)},joint_vel_history]", stage="lower"))  # fmt: skip
    assert ckpt_io.load(str(resumed))["iteration"] == 1
