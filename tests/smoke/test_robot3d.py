"""The robot in 3D in the recordings a user opens with ``python -m locomanip.view``: sim2sim's and
a scenario's .rrd hold every G1 body with its meshes (static) and a transform at every logged
frame, the hand goals as frames, the commanded force as an arrow, and ``rerun rrd verify`` passes."""

from __future__ import annotations

import collections
import shutil
import subprocess

import numpy as np
import pytest

pytestmark = pytest.mark.smoke
pytest.importorskip("rerun")
pytest.importorskip("onnxruntime")

from locomanip.robot import g1


def _tree(path):
    """{entity: rows} of the temporal data and the set of static entities, from the file."""
    import rerun.chunk as rc

    rows, static, comps = collections.Counter(), set(), collections.defaultdict(set)
    for ch in rc.RrdReader(str(path)).stream():
        if ch.is_static:
            static.add(ch.entity_path)
        else:
            rows[ch.entity_path] += ch.num_rows
        comps[ch.entity_path] |= set(ch.to_record_batch().schema.names)
    return rows, static, comps


def _check(path, frames: int):
    rows, static, comps = _tree(path)
    bodies = {p.split("/")[3] for p in static if p.startswith("/world/robot/") and "/mesh_" in p}
    for b in ("pelvis", "torso_link", "left_ankle_roll_link", "right_wrist_yaw_link", *g1.FOOT_BODIES):
        assert b in bodies, b
    for b in bodies:  # each body with meshes moves at every frame
        assert rows[f"/world/robot/{b}"] == frames, b
        assert {"Transform3D:translation", "Transform3D:quaternion"} <= comps[f"/world/robot/{b}"]
    meshes = [p for p in static if "/mesh_" in p]
    assert len(meshes) >= 30 and all("Mesh3D:vertex_positions" in comps[p] for p in meshes)
    for side in ("left", "right"):
        assert rows[f"/world/goals/{side}"] == frames
    assert rows["/world/forces/commanded"] == frames
    rerun = shutil.which("rerun")
    if rerun:
        out = subprocess.run([rerun, "rrd", "verify", str(path)], capture_output=True, text=True, check=False)
        assert out.returncode == 0, out.stderr


def test_sim2sim_records_the_robot_in_3d(tmp_path):
    from locomanip.deploy.__main__ import main

    out = main(["sim2sim", "scenario=walk", "duration_s=1", "train_side=false", f"out={tmp_path}"])
    _check(out / "sim2sim.rrd", frames=25)  # 50 ticks, every second one


def test_a_scenario_records_the_robot_in_3d(tmp_path):
    from locomanip.scenario import main

    main(["walk", "duration_s=1", f"out={tmp_path}"])
    trace = np.load(tmp_path / "trace.npz")
    frames = len(np.arange(0, len(trace["with_delta/t"]), 2))
    _check(tmp_path / "scenario.rrd", frames=frames)
