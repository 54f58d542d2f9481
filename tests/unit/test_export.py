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
