"""Export a trained policy to ONNX for a robot-side controller (ONNX Runtime, no training code).

    python -m locomanip.export checkpoint=<run dir | .pt | pretrained:<name>> [out=<dir>]

Writes ``<out>/<stage>.onnx`` (input ``obs`` [B, d], output ``action`` [B, n]: the policy's mean,
with the observation normaliser baked in) and ``<out>/<stage>.json``; the same metadata is in
the ONNX file's ``metadata_props`` under ``locomanip``:
joint names in action order, default pose, Kp, Kd and effort limits of those joints, the action
scale (q_des = default + scale * action), the observation layout (key, slice, unit and frame
of every input), the control rate and the opset. Default ``out``: ``exported/``.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import torch
from omegaconf import OmegaConf

from locomanip.rl import checkpoint as ckpt_io
from locomanip.rl.policy import load_actor
from locomanip.robot import g1
from locomanip.stages import stage_module

OPSET = 17
RATE_HZ = 1.0 / (g1.PHYSICS_DT_S * g1.DECIMATION)  # 50 Hz
# what each observation key means on the robot: (unit, frame / source)
OBS_MEANING = {
    "joint_pos_rel": ("rad", "q - q_default of the policy's joints, action order"),
    "joint_vel": ("rad/s", "joint velocities of the policy's joints"),
    "last_action": ("1", "the policy's previous output"),
    "base_ang_vel_b": ("rad/s", "IMU gyro, pelvis frame"),
    "projected_gravity_b": ("1", "unit gravity direction, IMU frame"),
    "hand_goal_torso": ("m, rot6d", "left then right palm goal: positions then rot6d orientations, torso frame"),
    "hand_pose_torso": ("m, rot6d", "the palms' own pose, torso frame"),
    "velocity_command": ("m/s, rad/s", "v*_x (heading frame), w*_z"),
    "force_command": ("N", "f*, the force to exert"),
    "force_sign": ("1", "+1 push, -1 pull; 0 while f* = 0 where force_sign_obs is with_force"),
    "height_command": ("m", "h*, the commanded pelvis height above the floor (squat extension)"),
    "delta_last_action": ("m, rad / action_scale", "the delta policy's previous a^h: per hand (height, roll, pitch), left then right"),
    "delta_target": ("m, rad", "G^h: per hand (height above the floor, roll, pitch), world frame, left then right"),
    "gait_phase": ("1", "sin, cos of 2 pi phi: the gait clock, phi = (t / gait_period_s) mod 1 from the start"),
    "delta_height_error": ("m", "d*_z - d_z per hand, left then right: the target height minus the palm's height above "
                                "the floor (torso world pose applied to the palm's forward-kinematics position)"),
    "delta_height_error_integral": ("m s", "per hand, left then right: the sum of dt x delta_height_error over the "
                                           "ticks since the reset (0 on the first), clipped to "
                                           "+-height_error_integral_clip_ms"),
}


class _Deterministic(torch.nn.Module):
    def __init__(self, net):
        super().__init__()
        self.net = net

    def forward(self, obs):
        return self.net(obs)[0]


def _meaning(key: str, frames: int) -> tuple[str, str]:
    """(unit, frame / source) of an observation key; a ``<key>_history`` is its base's."""
    from locomanip.transforms.history import history_base

    base = history_base(key)
    if base is not None and base in OBS_MEANING:
        unit, frame = OBS_MEANING[base]
        return unit, (f"the last obs_history_frames = {frames} ticks of {base} ({frame}), oldest first; "
                      "after a reset every slot holds the first tick's value")  # fmt: skip
    return OBS_MEANING.get(key, ("?", "?"))


def _gait_period_s(stage) -> float | None:
    """The period of the gait clock a stage's policy reads, if its stage has one."""
    gait = stage.get("gait")
    return float(gait.period_s) if gait and gait.enabled else None


def _joint_range(joints: list[str]) -> list[list[float]]:
    from locomanip.robot.model import build_model

    model = build_model("floating")[0]
    return [model.jnt_range[model.joint(j).id].tolist() for j in joints]


def metadata(ckpt: dict) -> dict:
    stage = ckpt["stage"]
    saved = OmegaConf.create(ckpt["config_yaml"])
    joints = list(stage_module(stage).ACTION_JOINTS)  # each stage declares the joints its policy drives
    idx = [g1.JOINT_NAMES.index(j) for j in joints]
    dims, keys = ckpt["obs_dims"]["policy"], ckpt["obs_dims"]["policy_keys"]
    layout, start = [], 0
    frames = int(saved.stage.get("obs_history_frames", 0) or 0)
    for k, d in zip(keys, dims):
        unit, frame = _meaning(k, frames)
        layout.append({"key": k, "start": start, "stop": start + d, "unit": unit, "frame": frame})
        start += d
    return {
        "stage": stage, "checkpoint": ckpt["path"], "iteration": ckpt["iteration"], "env_steps": ckpt["env_steps"],
        "joint_names": joints, "default_joint_pos_rad": g1.DEFAULT_JOINT_POS[idx].tolist(),
        "joint_range_rad": _joint_range(joints),
        "kp": g1.KP[idx].tolist(), "kd": g1.KD[idx].tolist(), "effort_limit_nm": g1.EFFORT_LIMIT[idx].tolist(),
        "action_scale": float(saved.stage.action_scale), "action_clip": float(saved.env.action_clip),
        "observation": layout, "observation_dim": start, "action_dim": ckpt["act_dim"],
        "rate_hz": RATE_HZ, "opset": OPSET,
        "orientation_encoding": saved.stage.get("orientation_encoding"),
        "gait_period_s": _gait_period_s(saved.stage),
        # the ticks each <key>_history input spans (this one and the ones before; 0: none)
        "obs_history_frames": frames,
        "squat_posture": None, "upper_action_ema": None,
        # what the force_sign input reads at f* = 0: the sign (always) or 0 (with_force)
        "force_sign_obs": (saved.stage.get("force") or {}).get("sign_obs", "always") if "force_sign" in keys else None,
        "action_meaning": "q_des = default_joint_pos_rad + action_scale * action",
        # where the policy sits in the deployed chain (role, order, the stages it needs beside it)
        "chain": chain_entry(stage),
        # what only this stage's controller needs (its command ranges, ...): the stage's own hook
        **_stage_metadata(stage, saved.stage),
    }  # fmt: skip


# a stage that declares no CHAIN: a joint policy that runs alone or beside others
DEFAULT_CHAIN = {"role": "joint_targets", "order": 1, "requires": []}


def chain_entry(stage: str) -> dict:
    """The stage's ``CHAIN`` declaration (role ``joint_targets`` or ``hand_goals``, ``order``
    ascending within a tick, ``requires``: stages that must be loaded beside it)."""
    return dict(getattr(stage_module(stage), "CHAIN", DEFAULT_CHAIN))


def _stage_metadata(stage: str, stage_cfg) -> dict:
    """A stage's own export entries: ``export_metadata(stage_cfg) -> dict`` in its module, if
    it has one (``command_ranges``, the squat posture, the arm filter, ...)."""
    fn = getattr(stage_module(stage), "export_metadata", None)
    return {"command_ranges": {}} | ({} if fn is None else fn(stage_cfg))


def export(ref: str, out: str | Path = "exported") -> tuple[Path, Path]:
    import onnx

    ckpt = ckpt_io.load(ref)
    actor = load_actor(ckpt)
    meta = metadata(ckpt)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    onnx_path, json_path = out / f"{meta['stage']}.onnx", out / f"{meta['stage']}.json"
    model = _Deterministic(actor.net).eval()
    dummy = torch.zeros(1, meta["observation_dim"])
    torch.onnx.export(model, (dummy,), str(onnx_path), input_names=["obs"], output_names=["action"],
                      dynamic_axes={"obs": {0: "batch"}, "action": {0: "batch"}}, opset_version=OPSET,
                      dynamo=False)  # fmt: skip
    proto = onnx.load(str(onnx_path))
    entry = proto.metadata_props.add()
    entry.key, entry.value = "locomanip", json.dumps(meta)
    onnx.save(proto, str(onnx_path))
    json_path.write_text(json.dumps(meta, indent=2))
    return onnx_path, json_path


def as_onnx(ref: str | None, out: str | Path) -> str | None:
    """``ref`` itself if it is an ``.onnx`` file (or None), else the policy exported into ``out``."""
    if ref is None or str(ref).endswith(".onnx"):
        return ref
    return str(export(ref, out)[0])


def read_metadata(onnx_path: str | Path) -> dict:
    import onnx

    props = {p.key: p.value for p in onnx.load(str(onnx_path)).metadata_props}
    return json.loads(props["locomanip"])


def frozen_chain(ref: str) -> dict[str, str]:
    """``{"lower": ..., "upper": ...}``: the frozen policies the delta checkpoint ``ref`` was
    trained over, each pinned to the content sha256 its run recorded (a newer
    ``pretrained:upper`` is another policy as far as the delta is concerned)."""
    refs = ckpt_io.frozen_refs(ckpt_io.load(ref))
    return {k: refs.get(f"{k}_policy") for k in ("lower", "upper")}


@dataclass
class ExportArgs:
    checkpoint: str | None = None  # a run folder, a .pt file or pretrained:<name>
    out: str = "exported"
    chain: bool = True  # a delta: also its own frozen lower and upper policies (lower.onnx, upper.onnx)


def main(argv: list[str] | None = None) -> tuple[Path, Path]:
    from locomanip import cli_args

    args = cli_args.parse("export", ExportArgs, sys.argv[1:] if argv is None else argv)
    if not args.checkpoint:
        raise ValueError("export: checkpoint=<run dir | .pt | pretrained:<name>> is required")
    onnx_path, json_path = export(args.checkpoint, args.out)
    meta = json.loads(json_path.read_text())
    print(f"exported {meta['stage']} ({meta['observation_dim']} -> {meta['action_dim']}) to {onnx_path} and {json_path}")
    if args.chain and meta["stage"] == "delta":
        for role, ref in frozen_chain(args.checkpoint).items():
            path, _ = export(ref, args.out)
            print(f"exported the delta's {role} policy {ref} to {path}")
    return onnx_path, json_path


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.export")
