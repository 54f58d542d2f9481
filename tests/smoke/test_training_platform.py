import math
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from locomanip.config.schema import RewardTermConfig
from locomanip.factory import train
from locomanip.rl import checkpoint as ckpt_io
from tests.helpers import metrics_without_timing, smoke_cfg

pytestmark = pytest.mark.smoke  # trains tiny policies


def test_same_seed_same_metrics(tmp_path):
    a = train(smoke_cfg(tmp_path / "a", "iterations=3"))
    b = train(smoke_cfg(tmp_path / "b", "iterations=3"))
    c = train(smoke_cfg(tmp_path / "c", "iterations=3", "seed=1"))
    ma, mb, mc = (metrics_without_timing(p) for p in (a, b, c))
    assert len(ma) == 3 and ma == mb
    assert ma != mc


def test_resume_after_2_equals_4_uninterrupted(tmp_path):
    full = train(smoke_cfg(tmp_path / "full", "iterations=4"))
    part = train(smoke_cfg(tmp_path / "part", "iterations=2"))
    resumed = train(smoke_cfg(tmp_path / "part", "iterations=4", f"resume={part}"))
    assert resumed == part
    assert metrics_without_timing(resumed) == metrics_without_timing(full)


@pytest.mark.parametrize("stage,extra", [
    ("upper", ["stage.goal_period_s=0.3", "stage.goal_move_s=[0.1,0.2]"]),  # goals on their way at the save
    ("lower", ["stage.height.enabled=true", "stage.height.posture=true", "stage.height.rate_mps=0.1",
               "stage.height.period_s=0.1"]),  # h* moving to its draw at the save
])  # fmt: skip
def test_resume_is_exact_with_moving_commands(tmp_path, stage, extra):
    """The commands that move between draws (a goal on its way, h* under its rate limit) are
    in the checkpoint: a run resumed at 2 of 4 iterations logs what the uninterrupted one does.
    Not the smoke tier: its 4-step episodes and 0.04 s goal period would reset them first."""
    from locomanip.factory import compose, to_typed

    def cfg(run, *more):
        c = to_typed(compose([f"stage={stage}", "logger.wandb.mode=disabled", "logger.rerun.enabled=false",
                              "env.num_envs=4", "algo.steps_per_env=8", "algo.minibatches=2", "algo.epochs=1",
                              "algo.actor_hidden=[32,32]", "algo.critic_hidden=[32,32]", "save_every=1",
                              "stage.episode_length_s=2.0", *extra, *more]))  # fmt: skip
        c.run_dir = str(run)
        return c

    full = train(cfg(tmp_path / "full", "iterations=4"))
    part = train(cfg(tmp_path / "part", "iterations=2"))
    resumed = train(cfg(tmp_path / "part", "iterations=4", f"resume={part}"))
    assert metrics_without_timing(resumed) == metrics_without_timing(full)


def test_killed_save_leaves_previous_checkpoint_intact(tmp_path, monkeypatch):
    path = tmp_path / "last.pt"
    ckpt_io.save_atomic({"format": 1, "iteration": 1}, path)

    def dying_save(obj, f, *a, **k):
        f.write(b"half a checkpoint")
        raise KeyboardInterrupt  # the process is killed mid-write

    monkeypatch.setattr(torch, "save", dying_save)
    with pytest.raises(KeyboardInterrupt):
        ckpt_io.save_atomic({"format": 1, "iteration": 2}, path)
    monkeypatch.undo()
    assert torch.load(path, weights_only=False)["iteration"] == 1
    assert [p.name for p in tmp_path.iterdir()] == ["last.pt"]  # no temp file left behind


def test_resume_rejects_missing_and_incompatible_checkpoints(tmp_path):
    with pytest.raises(ckpt_io.CheckpointError, match="does not exist"):
        train(smoke_cfg(tmp_path / "x", f"resume={tmp_path / 'nowhere'}"))
    run = train(smoke_cfg(tmp_path / "wb", "iterations=1"))
    other = torch.load(run / "checkpoints" / "last.pt", weights_only=False)
    other["stage"] = "delta"
    other[ckpt_io.HASH_KEY] = ckpt_io.content_sha256(other)  # an edit with its hash redone: the stage check's turn
    torch.save(other, tmp_path / "other_stage.pt")
    with pytest.raises(ckpt_io.CheckpointError, match=r"stage: checkpoint 'delta', run 'whole_body'"):
        train(smoke_cfg(tmp_path / "up", f"resume={tmp_path / 'other_stage.pt'}"))
    with pytest.raises(ckpt_io.CheckpointError, match=r"policy observation sizes"):
        train(smoke_cfg(tmp_path / "obs", f"resume={run}", "stage.policy_obs=[joint_pos_rel]"))


def test_nonfinite_metrics_stop_the_run(tmp_path, monkeypatch):
    from locomanip.rl import ppo

    real_update = ppo.PPO.update

    def bad_update(self, rollout, *args):
        out = real_update(self, rollout, *args)
        out["loss_value"] = float("nan")
        return out

    monkeypatch.setattr(ppo.PPO, "update", bad_update)
    with pytest.raises(FloatingPointError, match="loss_value"):
        train(smoke_cfg(tmp_path, "iterations=1"))


def test_wandb_offline_mirror_writes_a_run(tmp_path):
    run = train(smoke_cfg(tmp_path, "iterations=1", "logger.wandb.mode=offline"))
    assert list((run / "wandb").glob("offline-run-*")), "no offline wandb run written"


def test_view_finds_the_recording(tmp_path):
    run = train(smoke_cfg(tmp_path, "iterations=1"))
    out = subprocess.run(
        [sys.executable, "-m", "locomanip.view", str(run), "--print"], capture_output=True, text=True, check=True
    )
    files = [Path(line) for line in out.stdout.split()]
    assert files and all(f.suffix == ".rrd" and f.stat().st_size > 0 for f in files)
    # the viewer's own loader accepts the file, and the env-0 traces are in it
    rerun_cli = str(Path(sys.executable).with_name("rerun"))
    subprocess.run([rerun_cli, "rrd", "verify", str(files[0])], check=True, capture_output=True)
    printed = subprocess.run([rerun_cli, "rrd", "print", str(files[0])], check=True, capture_output=True, text=True)
    assert "torso/height_m" in printed.stdout


def test_metrics_are_finite_and_complete(tmp_path):
    run = train(smoke_cfg(tmp_path, "iterations=2"))
    rows = metrics_without_timing(run)
    required = {"iteration", "env_steps", "reward_mean", "episode_length_mean", "loss_policy",
                "loss_value", "approx_kl", "clip_fraction", "explained_variance", "learning_rate"}
    for row in rows:
        assert required <= row.keys()
        assert any(k.startswith("reward/") for k in row)
        assert all(math.isfinite(v) for v in row.values() if isinstance(v, float))


def test_training_without_entropy_bonus(tmp_path):
    run = train(smoke_cfg(tmp_path, "iterations=1", "algo.entropy_coef=0.0"))
    row = metrics_without_timing(run)[0]
    assert row["loss_entropy"] == 0.0 and math.isfinite(row["loss_policy"])


def test_resume_with_a_changed_reward_weight_uses_it(tmp_path):
    """A reward term's weight is checkpoint state (curricula move it), but a weight the
    resume's config changes wins: ``resume=... stage.rewards.collision.weight=-3`` trains with
    -3 and says so in train.log; unchanged terms keep the checkpoint's running values."""
    part = train(smoke_cfg(tmp_path / "part", "iterations=2", stage="upper"))
    before = ckpt_io.load(str(part))["env"]["task"]["rewards"]
    cfg = smoke_cfg(tmp_path / "part", "iterations=3", f"resume={part}", "stage.rewards.collision.weight=-3.0",
                    stage="upper")  # fmt: skip
    cfg.stage.rewards["alive"] = RewardTermConfig(weight=0.5)  # a term new to this resume (as an experiment adds one)
    train(cfg)
    after = ckpt_io.load(str(part))["env"]["task"]["rewards"]
    full = ckpt_io.load(str(train(smoke_cfg(tmp_path / "full", "iterations=3", stage="upper"))))["env"]["task"]["rewards"]
    assert before["collision"]["weight"] == -1.0 and after["collision"]["weight"] == -3.0
    # the others go on from the checkpoint as in an uninterrupted run (the weight curricula)
    changed = ("collision", "alive")
    assert {k: v for k, v in after.items() if k not in changed} == {k: v for k, v in full.items() if k not in changed}
    log = (part / "train.log").read_text()
    assert "resume: reward collision.weight -1.0 -> -3.0" in log
    # a term the checkpoint's run did not have is reported as added, not as a change of old values
    assert after["alive"]["weight"] == 0.5 and "resume: reward alive added (weight 0.5" in log


def test_resume_logs_every_config_key_it_changes(tmp_path):
    """A branch (``resume=... algo.entropy_coef=0.01``) says in train.log what it changed, so
    a run folder tells its own lineage; the keys it did not change are not listed."""
    part = train(smoke_cfg(tmp_path / "part", "iterations=1", stage="upper"))
    train(smoke_cfg(tmp_path / "part", "iterations=2", f"resume={part}", "algo.entropy_coef=0.01", stage="upper"))
    lines = [ln for ln in (part / "train.log").read_text().splitlines() if ln.startswith("resume: config")]
    assert [ln.split(" (")[0] for ln in lines] == ["resume: config algo.entropy_coef 0.005 -> 0.01",
                                                   "resume: config iterations 1 -> 2"]


def test_max_std_caps_the_policy_std_from_the_start_and_on_a_resume(tmp_path):
    """algo.max_std: the action std never exceeds the cap, in a fresh run (init_std above it)
    and in a run resumed with a cap from a checkpoint trained without one."""
    capped = train(smoke_cfg(tmp_path / "capped", "iterations=2", "algo.init_std=1.0", "algo.max_std=0.3"))
    assert all(r["action_std"] <= 0.3 + 1e-6 for r in metrics_without_timing(capped))
    free = train(smoke_cfg(tmp_path / "free", "iterations=1", "algo.init_std=1.0"))
    assert metrics_without_timing(free)[-1]["action_std"] > 0.9
    train(smoke_cfg(tmp_path / "free", "iterations=2", "algo.init_std=1.0", "algo.max_std=0.2", f"resume={free}"))
    log_std = ckpt_io.load(str(free))["ppo"]["actor"]["log_std"]
    assert float(log_std.exp().max()) <= 0.2 + 1e-6


def test_max_std_must_be_positive():
    from locomanip.factory import compose, to_typed

    with pytest.raises(ValueError, match=r"algo.max_std=0.0: must be a finite number > 0.0"):
        to_typed(compose(["stage=upper", "algo.max_std=0.0"]))


def test_init_from_adds_an_input_with_zero_weights_and_keeps_the_policy(tmp_path):
    """init_from=<ckpt> (a fresh run from a policy trained without one input): the start
    actor and critic give the checkpoint's outputs whatever the new input holds, the kept
    inputs keep their normaliser statistics, and train.log names what was added."""
    from locomanip.factory import make_training_env
    from locomanip.rl.trainer import Trainer

    full = smoke_cfg(tmp_path / "x").stage.policy_obs
    fewer = [k for k in full if k != "last_action"]
    src = train(smoke_cfg(tmp_path / "src", "iterations=2", f"stage.policy_obs=[{','.join(fewer)}]"))
    old = ckpt_io.load(str(src))
    t = Trainer(smoke_cfg(tmp_path / "dst", "iterations=1", f"init_from={src}"), make_training_env)
    assert t.ppo.policy_keys == list(full) and t.start_iteration == 0
    d = dict(zip(t.ppo.policy_keys, t.ppo.obs_dims["policy"]))
    g = torch.Generator().manual_seed(0)
    obs = {k: torch.randn(5, n, generator=g) for k, n in d.items()}
    new_in = torch.cat([obs[k] for k in t.ppo.policy_keys], -1)
    old_in = torch.cat([obs[k] for k in old["obs_dims"]["policy_keys"]], -1)
    from locomanip.rl.models import ActorNet

    ref = ActorNet(old_in.shape[-1], t.ppo.num_actions, t.cfg.algo.actor_hidden, t.cfg.algo.activation, 1.0)
    ref.load_state_dict(old["ppo"]["actor"])
    with torch.no_grad():
        torch.testing.assert_close(t.ppo.actor_net(new_in)[0], ref(old_in)[0])
        torch.testing.assert_close(t.ppo.actor_net.log_std, ref.log_std)
        obs["last_action"] = obs["last_action"] + 100.0  # the new input does not move the start policy
        moved = torch.cat([obs[k] for k in t.ppo.policy_keys], -1)
        torch.testing.assert_close(t.ppo.actor_net(moved)[0], ref(old_in)[0])
    i = t.ppo.policy_keys.index("joint_vel")
    start = sum(t.ppo.obs_dims["policy"][:i])
    j = old["obs_dims"]["policy_keys"].index("joint_vel")
    ostart = sum(old["obs_dims"]["policy"][:j])
    n = d["joint_vel"]
    torch.testing.assert_close(t.ppo.actor_net.norm.mean[start:start + n], old["ppo"]["actor"]["norm.mean"][ostart:ostart + n])
    run = t.run()
    assert "init_from: actor: kept" in (run / "train.log").read_text()
    assert "added (zero weights) ['last_action']" in (run / "train.log").read_text()
    with pytest.raises(ValueError, match="resume=.* and init_from="):
        train(smoke_cfg(tmp_path / "both", f"resume={src}", f"init_from={src}"))
