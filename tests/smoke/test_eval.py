import json
import math
from pathlib import Path

import pytest
import torch

from locomanip import eval as eval_mod
from locomanip import factory
from locomanip.factory import train
from locomanip.rl import checkpoint as ckpt_io
from locomanip.ship import strip
from locomanip.stages import upper as upper_stage
from tests.helpers import smoke_cfg

pytestmark = pytest.mark.smoke


@pytest.fixture(scope="module")
def upper_run(tmp_path_factory):
    return train(smoke_cfg(tmp_path_factory.mktemp("upper"), "iterations=2", stage="upper"))


def test_eval_writes_errors_and_trace(upper_run, tmp_path, capsys):
    out_dir = tmp_path / "eval"
    result = eval_mod.main(
        ["stage=upper", f"checkpoint={upper_run}", "eval.num_goals=8", "eval.settle_s=0.2",
         "eval.measure_s=0.1", f"run_dir={out_dir}"]  # fmt: skip
    )
    assert capsys.readouterr().out.strip().splitlines()[-1] == f"run dir: {out_dir}"
    saved = json.loads((out_dir / "eval.json").read_text())
    assert saved == result
    for key in ("position_error_m", "orientation_error_rad"):
        assert math.isfinite(saved[key]) and saved[key] >= 0
        assert saved[key] == pytest.approx((saved["left"][key] + saved["right"][key]) / 2, rel=1e-5)
    assert saved["num_goals"] == 8 and (out_dir / "eval.rrd").stat().st_size > 0
    ckpt = ckpt_io.load(str(upper_run))
    assert saved["trained_env_steps"] == ckpt["env_steps"] > 0
    assert saved["schedule_phase"] == ckpt_io.schedule_phase(ckpt) in (0, 1, 2)
    assert 0 <= saved["oracle_position_error_m"] and 0 <= saved["oracle_orientation_error_rad"]


def test_two_evals_started_in_the_same_second_keep_their_own_results(upper_run, tmp_path, monkeypatch):
    import time

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(time, "strftime", lambda fmt: "2026-12-15_15-51-06")
    args = ["stage=upper", f"checkpoint={upper_run}", "eval.settle_s=0.1", "eval.measure_s=0.04"]
    a = eval_mod.main(args + ["eval.num_goals=4"])
    b = eval_mod.main(args + ["eval.num_goals=6"])
    dirs = sorted((tmp_path / "runs" / "eval").iterdir())
    assert [d.name for d in dirs] == ["2026-12-15_15-51-06_upper", "2026-12-15_15-51-06_upper_2"]
    saved = [json.loads((d / "eval.json").read_text()) for d in dirs]
    assert [s["num_goals"] for s in saved] == [4, 6] and saved == [a, b]


def test_oracle_floor_drives_the_joints_to_the_goal(tmp_path):
    """Driving the PD targets to q* reaches the collision-free goals to ~1.6 cm (issue 7):
    the floor any policy is measured against."""
    from locomanip.factory import compose, to_typed

    cfg = to_typed(compose(["stage=upper", "eval.num_goals=32", "eval.settle_s=2.0", "eval.measure_s=0.2"]))
    floor = upper_stage.oracle(cfg, factory)
    assert floor["oracle_position_error_m"] < 0.03 and floor["oracle_orientation_error_rad"] < 0.1


def test_eval_goal_set_is_fixed(upper_run, tmp_path):
    args = ["stage=upper", f"checkpoint={upper_run}", "eval.num_goals=4", "eval.settle_s=0.1", "eval.measure_s=0.04"]
    a = eval_mod.main(args + [f"run_dir={tmp_path / 'a'}"])
    b = eval_mod.main(args + [f"run_dir={tmp_path / 'b'}"])
    assert a["position_error_m"] == b["position_error_m"]


def test_shipped_checkpoint_is_small_and_evaluates_the_same(upper_run, tmp_path):
    ckpt = ckpt_io.load(str(upper_run))
    stripped = strip(ckpt)
    assert "optimizer" not in stripped["ppo"] and "env" not in stripped
    torch.save(stripped, tmp_path / "upper.pt")
    args = ["stage=upper", "eval.num_goals=4", "eval.settle_s=0.1", "eval.measure_s=0.04"]
    full = eval_mod.main(args + [f"checkpoint={upper_run}", f"run_dir={tmp_path / 'f'}"])
    small = eval_mod.main(args + [f"checkpoint={tmp_path / 'upper.pt'}", f"run_dir={tmp_path / 's'}"])
    assert full["position_error_m"] == small["position_error_m"]


def test_a_shipped_file_has_the_weights_sha256_of_the_checkpoint_it_was_stripped_from(upper_run, tmp_path):
    """The benchmark reuses a run checkpoint's rows for the file shipped from it by this key
    (their file sha256s differ); other weights give another key."""
    import hashlib

    from locomanip.ship import weights_sha256

    ckpt = ckpt_io.load(str(upper_run))
    ckpt_io.save_atomic(strip(ckpt), tmp_path / "upper.pt")
    shipped = ckpt_io.load(str(tmp_path / "upper.pt"))
    files = (Path(ckpt["path"]), tmp_path / "upper.pt")
    assert len({hashlib.sha256(f.read_bytes()).digest() for f in files}) == 2
    assert weights_sha256(shipped) == weights_sha256(ckpt)
    actor = ckpt["ppo"]["actor"]
    name = next(k for k, v in actor.items() if isinstance(v, torch.Tensor) and v.is_floating_point())
    actor[name] = actor[name] + 1e-3
    assert weights_sha256(ckpt) != weights_sha256(shipped)


def test_eval_rejects_wrong_stage_checkpoint(tmp_path):
    run = train(smoke_cfg(tmp_path / "wb", "iterations=1"))
    with pytest.raises(ckpt_io.CheckpointError, match="stage 'whole_body'"):
        eval_mod.main(["stage=upper", f"checkpoint={run}", f"run_dir={tmp_path / 'e'}"])
    with pytest.raises(ckpt_io.CheckpointError, match="no shipped policy 'squat'"):
        eval_mod.main(["stage=upper", "checkpoint=pretrained:squat", f"run_dir={tmp_path / 'e'}"])
    with pytest.raises(ckpt_io.CheckpointError, match="stage 'lower'"):
        eval_mod.main(["stage=upper", "checkpoint=pretrained:lower", f"run_dir={tmp_path / 'e'}"])


def test_pretrained_delta_is_shipped_with_its_feedback_inputs_on_the_shipped_base_policies():
    """The shipped delta policy (the manifest names its run and iteration): it reads the gait
    clock, the hands' height errors and their integral, and its frozen upper and lower policies
    are shipped ones, the lower pinned to the file ``pretrained:lower`` holds now (a delta runs
    over the lower it was trained over; a later lower ship leaves that pin on an archived file)."""
    from omegaconf import OmegaConf

    ckpt = ckpt_io.load("pretrained:delta")
    assert ckpt["stage"] == "delta"  # its iteration and env steps: the manifest's test (test_provenance.py)
    keys = set(ckpt["obs_dims"]["policy_keys"])
    assert {"gait_phase", "delta_height_error", "delta_height_error_integral"} <= keys and ckpt["act_dim"] == 6
    st = OmegaConf.create(ckpt["config_yaml"]).stage
    assert st.upper_policy == "pretrained:upper" and st.lower_policy.split("@")[0] == "pretrained:lower"
    assert ckpt_io.resolve(st.lower_policy) == ckpt_io.resolve("pretrained:lower")
    assert "optimizer" not in ckpt["ppo"] and set(ckpt["ppo"]) == {"actor", "critic"}


def test_pretrained_upper_precise_is_shipped_and_is_the_letters_default(tmp_path):
    """The letters policy (issue 11): runs/upper/precise at iteration 4859, pretrained:upper's run
    fine-tuned with the 4 cm hand-position kernel and the std cap; same inputs as pretrained:upper.
    Its gate numbers are docs/results.md's (python -m locomanip.scenario letters)."""
    from omegaconf import OmegaConf

    from locomanip import scenario

    ckpt = ckpt_io.load("pretrained:upper_precise")
    assert ckpt["stage"] == "upper"
    assert ckpt["obs_dims"] == ckpt_io.load("pretrained:upper")["obs_dims"]
    cfg = OmegaConf.create(ckpt["config_yaml"])
    assert cfg.algo.max_std == 0.1 and cfg.stage.workspace.get("mirror", True)
    assert "optimizer" not in ckpt["ppo"] and set(ckpt["ppo"]) == {"actor", "critic"}
    r = scenario.main(["letters", "trace_s=0.2", f"out={tmp_path}"])
    assert (r["upper"], r["query"], r["orientation"]) == ("pretrained:upper_precise", "per_arm", "forward")


def test_pretrained_lower_is_shipped_with_its_curriculum_at_the_cap():
    """The shipped walking policy: a lower-stage checkpoint whose force curriculum reached
    50 N. Its gate (100 episodes per cell) is docs/results.md's eval command, ~23 min on a core."""
    ckpt = ckpt_io.load("pretrained:lower")
    assert ckpt["stage"] == "lower" and ckpt["curriculum_fmax_n"] == 50.0
    assert "optimizer" not in ckpt["ppo"] and set(ckpt["ppo"]) == {"actor", "critic"}


def test_pretrained_upper_is_shipped_and_tracks_goals(tmp_path):
    """The shipped policy reached Stage III of the schedule and tracks held-out goals; the
    gate itself (1000 goals: <= 0.05 m, <= 0.20 rad) is docs/results.md's eval command."""
    ckpt = ckpt_io.load("pretrained:upper")
    assert ckpt["stage"] == "upper" and ckpt_io.schedule_phase(ckpt) == 2
    r = eval_mod.main(["stage=upper", "checkpoint=pretrained:upper", "eval.num_goals=100", f"run_dir={tmp_path}"])
    assert r["iteration"] == ckpt["iteration"] and r["trained_env_steps"] == ckpt["env_steps"]
    assert r["position_error_m"] < 0.06 and r["orientation_error_rad"] < 0.22  # 100 goals: some slack


def test_eval_smoothness_is_the_mean_action_change(upper_run, tmp_path, monkeypatch):
    """``action_rate_per_step`` is mean |a_t - a_{t-1}| over the measuring window: 0 for a
    constant action, 2 for one that flips between -1 and +1 every step."""
    import dataclasses

    import locomanip.rl.policy as policy_mod

    real = policy_mod.load_actor(str(upper_run))

    class Flip(torch.nn.Module):
        def __init__(self, flip):
            super().__init__()
            self.flip, self.k = flip, 0

        def forward(self, obs):
            self.k += 1
            sign = (-1.0) ** self.k if self.flip else 1.0
            a = torch.full((obs.shape[0], 14), sign)
            return a, torch.ones_like(a)

    args = ["stage=upper", f"checkpoint={upper_run}", "eval.num_goals=4", "eval.settle_s=0.1", "eval.measure_s=0.1"]
    out = {}
    for flip in (False, True):
        actor = dataclasses.replace(real, net=Flip(flip))
        monkeypatch.setattr(policy_mod, "load_actor", lambda *_a, _x=actor, **_k: _x)
        out[flip] = eval_mod.main(args + [f"run_dir={tmp_path / str(flip)}"])
    assert out[False]["action_rate_per_step"] == pytest.approx(0.0, abs=1e-7)
    assert out[True]["action_rate_per_step"] == pytest.approx(2.0, rel=1e-6)
    assert out[True]["arm_joint_speed_radps"] > out[False]["arm_joint_speed_radps"]


def test_pretrained_lower_squat_is_shipped_with_its_posture_and_is_the_squat_default():
    """The squat's lower policy (issue 11): runs/lower/squat_posture at iteration 899, pretrained:lower
    fine-tuned with h* and the posture prior from its stance. Its numbers are docs/results.md's
    (python -m locomanip.scenario squat, scripts/squat_probe.py)."""
    from omegaconf import OmegaConf

    from locomanip.robot.squat import leg_offsets

    ckpt = ckpt_io.load("pretrained:lower_squat")
    assert ckpt["stage"] == "lower"
    h = OmegaConf.create(ckpt["config_yaml"]).stage.height
    assert h.enabled and h.posture and h.rate_mps == 0.1 and list(h.stance_rad) == [0.0, 0.33, -0.155]
    assert "height_command" in ckpt["obs_dims"]["policy_keys"]
    assert "optimizer" not in ckpt["ppo"] and set(ckpt["ppo"]) == {"actor", "critic"}
    # the posture it was trained with: a 10 cm squat bends the knees by about 0.67 rad more
    assert float(leg_offsets(torch.tensor([0.10]), tuple(h.stance_rad))[0, 1]) == pytest.approx(0.668, abs=0.01)
