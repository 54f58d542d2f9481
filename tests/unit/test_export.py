"""ONNX export: the runtime reproduces the torch policy, the metadata round-trips."""

import json

import numpy as np
import onnxruntime as ort
import torch

from locomanip.export import export, read_metadata
from locomanip.rl.policy import load_actor


def test_onnx_runtime_matches_torch_and_metadata_round_trips(tmp_path):
    onnx_path, json_path = export("pretrained:upper", tmp_path)
    meta = read_metadata(onnx_path)
    assert meta == json.loads(json_path.read_text())
    for key in ("joint_names", "default_joint_pos_rad", "kp", "kd", "effort_limit_nm", "action_scale",
                "observation", "rate_hz", "opset"):  # fmt: skip
        assert key in meta
    assert len(meta["joint_names"]) == meta["action_dim"] == 14 and meta["rate_hz"] == 50.0
    assert meta["observation"][-1]["stop"] == meta["observation_dim"] == 60
    assert [o["key"] for o in meta["observation"]] == ["joint_pos_rel", "joint_vel", "last_action", "hand_goal_torso"]
    actor = load_actor("pretrained:upper")
    obs = torch.randn(64, meta["observation_dim"]) * 2
    want = actor.net(obs)[0].detach().numpy()
    sess = ort.InferenceSession(str(onnx_path))
    got = sess.run(["action"], {"obs": obs.numpy().astype(np.float32)})[0]
    assert np.abs(got - want).max() < 1e-5


def test_a_stages_export_entries_come_from_its_own_hook(monkeypatch):
    """export names no stage: a stage's command ranges and other controller entries come from
    its module's ``export_metadata``, and a stage without one exports no command ranges."""
    import types

    from locomanip import export as export_mod
    from locomanip.config import registry

    with_hook = types.ModuleType("fake_with_hook")
    with_hook.export_metadata = lambda stage_cfg: {"command_ranges": {"speed": [0.0, stage_cfg["top"]]}, "extra": 1}
    monkeypatch.setitem(registry._STAGES, "fake_with_hook", with_hook)
    monkeypatch.setitem(registry._STAGES, "fake_plain", types.ModuleType("fake_plain"))
    assert export_mod._stage_metadata("fake_with_hook", {"top": 2.0}) == {"command_ranges": {"speed": [0.0, 2.0]}, "extra": 1}
    assert export_mod._stage_metadata("fake_plain", {}) == {"command_ranges": {}}


def test_every_policy_observation_a_stage_or_experiment_can_name_has_a_deploy_reader():
    """The robot side serves observations by key (deploy/observations.py's OBSERVATIONS): a key a
    policy is trained on but the robot side cannot compute would fail only on the robot."""
    from pathlib import Path

    from locomanip.config import CONF_DIR
    from locomanip.deploy.observations import OBSERVATIONS, history_base
    from locomanip.factory import compose, to_typed

    keys = {}
    for stage in ("upper", "lower", "delta"):
        for exp in [None] + sorted(p.stem for p in (Path(CONF_DIR) / "experiment").glob("*.yaml")):
            try:
                cfg = to_typed(compose([f"stage={stage}"] + ([f"experiment={exp}"] if exp else [])))
            except Exception:  # noqa: BLE001  (an experiment of another stage)
                continue
            if cfg.stage.name == stage:
                keys.update({k: f"stage={stage} experiment={exp}" for k in cfg.stage.policy_obs})
    # a <key>_history is served from its base key's reader (the controller keeps the frames)
    missing = {k: where for k, where in keys.items() if k not in OBSERVATIONS and history_base(k) not in OBSERVATIONS}
    assert not missing, missing
    assert {"joint_pos_rel", "hand_goal_torso", "velocity_command", "delta_target", "joint_vel_history"} <= set(keys)


def test_the_integral_input_has_one_name_in_training_and_on_the_robot():
    """The controller keeps the delta's height-error integral only where the policy's layout
    names deploy's INTEGRAL_KEY, and training keeps it only where the obs lists name the stage's:
    a rename on one side alone would feed the robot's policy a zero it never saw in training."""
    from locomanip.deploy.observations import INTEGRAL_KEY as robot_key
    from locomanip.mdp.delta import delta_height_error_integral
    from locomanip.stages.delta import INTEGRAL_KEY as training_key

    assert robot_key == training_key == delta_height_error_integral.__name__
