"""One exported policy: its ONNX session and the metadata written beside it by
``locomanip.export`` (joint names, default pose, gains, action scale, observation layout)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

G1_XML = Path(__file__).resolve().parents[1] / "assets" / "g1" / "g1.xml"


def model_joint_range(joint_names: list[str]) -> np.ndarray:
    """[n, 2] rad: the joints' ranges in the vendored G1 model (for metadata exported before
    ``joint_range_rad`` was written); read as XML, so the controller needs no simulator."""
    import xml.etree.ElementTree as ET

    ranges = {j.get("name"): j.get("range") for j in ET.parse(G1_XML).iter("joint") if j.get("range")}
    missing = [j for j in joint_names if j not in ranges]
    if missing:
        raise ValueError(f"joints {missing} have no range in {G1_XML}")
    return np.array([[float(x) for x in ranges[j].split()] for j in joint_names])


def model_joint_names() -> list[str]:
    """The vendored G1 model's actuated joints, in the robot's motor order."""
    import xml.etree.ElementTree as ET

    return [j.get("name") for j in ET.parse(G1_XML).iter("joint") if j.get("range")]


class OnnxPolicy:
    """``OnnxPolicy("exported/lower.onnx")``: metadata from the file's ``metadata_props``
    (the JSON beside it has the same). ``__call__(obs [d] or [B, d]) -> action``."""

    def __init__(self, path: str | Path, threads: int = 1) -> None:
        import onnxruntime as ort

        self.path = Path(path)
        opts = ort.SessionOptions()
        # one thread: at 50 Hz a [1, d] MLP is latency-bound; thread hand-offs cost more
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
        self.session = ort.InferenceSession(str(self.path), opts, providers=["CPUExecutionProvider"])
        props = self.session.get_modelmeta().custom_metadata_map
        if "locomanip" not in props:
            raise ValueError(f"{self.path}: no 'locomanip' metadata; export it with python -m locomanip.export")
        self.meta = json.loads(props["locomanip"])
        self.stage = self.meta["stage"]
        self.joint_names = list(self.meta["joint_names"])
        # float32 for observations (as training computes them), float64 for the PD targets
        self.default64 = np.asarray(self.meta["default_joint_pos_rad"], dtype=np.float64)
        self.default = self.default64.astype(np.float32)
        self.kp = np.asarray(self.meta["kp"], dtype=np.float64)
        self.kd = np.asarray(self.meta["kd"], dtype=np.float64)
        self.effort_limit = np.asarray(self.meta["effort_limit_nm"], dtype=np.float64)
        self.action_scale = float(self.meta["action_scale"])
        self.action_clip = float(self.meta["action_clip"])
        self.obs_dim, self.act_dim = int(self.meta["observation_dim"]), int(self.meta["action_dim"])
        self.layout = list(self.meta["observation"])
        self.posture = self.meta.get("squat_posture")
        jr = self.meta.get("joint_range_rad")
        self.joint_range = None if jr is None else np.asarray(jr, dtype=np.float64).reshape(-1, 2)

        if self.posture is not None:
            self._posture_drops = np.asarray(self.posture["drops_m"], dtype=np.float64)
            self._posture_table = np.asarray(self.posture["offsets_rad"], dtype=np.float64)

    def pose_offset(self, height_m: float) -> np.ndarray | None:
        """The squat posture's default-pose offsets [rad] of ``posture["joint_names"]`` at
        h* = ``height_m`` (None without a posture prior): what ``stage.height.posture`` added in
        training."""
        if self.posture is None:
            return None
        drop = float(self.posture["nominal_m"]) - float(height_m)
        return np.array([np.interp(drop, self._posture_drops, col) for col in self._posture_table.T])

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float32)
        single = x.ndim == 1
        if single:
            x = x[None]
        if x.shape[-1] != self.obs_dim:
            raise ValueError(f"{self.stage} policy takes {self.obs_dim} inputs, got {x.shape[-1]}")
        out = self.session.run(["action"], {"obs": x})[0]
        return out[0] if single else out
