"""The robot controller against the MuJoCo bridge over real DDS, on an isolated loopback domain:
two processes, as on the robot. Each run goes wait -> ramp -> hold -> run and then meets one
fault, which must damp: the remote's e-stop bytes, a stale state (the bridge stops publishing),
a NaN action (injected), a joint past its limit (a faulty encoder). Every command sent carries
a CRC that checks and no NaN; in damp the stiffness is zero."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

pytestmark = pytest.mark.smoke  # real time: a few seconds of wall clock per run
pytest.importorskip("cyclonedds")
pytest.importorskip("onnxruntime")

MODES = ["wait", "ramp", "hold", "run", "damp"]


@pytest.fixture(scope="module")
def exported(exported_pretrained):
    return exported_pretrained  # the shipped policies as ONNX (tests/conftest.py)


# stale after 25 periods (0.5 s), not the robot's 2: a loaded machine delays the bridge's
# LowState past 40 ms now and then, which damped the other faults' runs for the wrong reason;
# the stale case's 1.5 s pause still trips it (the 2-period default: tests/unit/test_robot_fsm.py)
STALE = "stale_periods=25"


def _run(tmp_path, exported, name: str, bridge_opts=(), robot_opts=()):
    domain = 150 + (os.getpid() + hash(name)) % 50
    py = [sys.executable, "-m", "locomanip.deploy"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    bridge = subprocess.Popen([*py, "bridge", f"domain={domain}", "duration_s=5", f"out={tmp_path / 'bridge'}",
                               *bridge_opts], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, text=True)  # fmt: skip
    robot = subprocess.run([*py, "robot", f"domain={domain}", f"upper={exported / 'upper.onnx'}",
                            f"lower={exported / 'lower.onnx'}", "commands=stand", "auto_start=true", "ramp_s=0.5",
                            "hold_s=0.5", "duration_s=8", f"out={tmp_path / 'robot'}", STALE, *robot_opts],
                           capture_output=True, text=True, env=env, timeout=120, check=False)  # fmt: skip
    b_out = bridge.communicate(timeout=60)[0]
    assert robot.returncode == 0, robot.stdout[-2000:] + robot.stderr[-2000:]
    assert bridge.returncode == 0, b_out[-2000:]
    summary = json.loads((tmp_path / "robot" / "robot.json").read_text())
    log = np.load(tmp_path / "robot" / "robot.npz")
    # every tick is in the Rerun recording too: the mode and each joint's target beside its reading
    import rerun.chunk as rc

    rows: dict = {}
    for ch in rc.RrdReader(str(tmp_path / "robot" / "robot.rrd")).stream():
        if not ch.is_static:
            rows[ch.entity_path] = rows.get(ch.entity_path, 0) + ch.num_rows
    assert rows["/robot/mode"] == len(log["t_s"]) == summary["ticks"]
    assert rows["/joints/left_knee_joint/q_des_rad"] == rows["/joints/left_knee_joint/q_rad"] == summary["ticks"]
    br = json.loads((tmp_path / "bridge" / "bridge.json").read_text())
    return summary, log, br


def _check(summary, log, br, reason: str):
    path = [t["to"] for t in summary["transitions"]]
    assert path == ["ramp", "hold", "run", "damp"], summary["transitions"]
    assert any(reason in w for w in summary["transitions"][-1]["why"]), summary["transitions"][-1]
    # every command sent checks, and the bridge found none that did not
    assert summary["sent"] > 50 and summary["sent_crc_ok"] == summary["sent"]
    assert br["crc_failures"] == 0 and br["commands"] > 0
    sent = log["sent"].astype(bool)
    for key in ("q_des", "kp", "kd"):
        assert np.isfinite(log[key][sent]).all(), key  # no NaN ever sent
    damp = sent & (log["mode"] == MODES.index("damp"))
    assert damp.any() and np.all(log["kp"][damp] == 0.0) and np.all(log["kd"][damp] > 0.0)
    modes = log["mode"]
    assert np.all(np.diff(modes) >= 0)  # never back to an earlier state
    # wait sends nothing; every tick after it sends
    assert not sent[modes == 0].any() and sent[modes > 0].all()


def test_remote_estop_bytes_damp(tmp_path, exported):
    _check(*_run(tmp_path, exported, "estop", bridge_opts=["remote=select@2.5"]), "e-stop")


def test_a_stale_state_damps(tmp_path, exported):
    _check(*_run(tmp_path, exported, "stale", bridge_opts=["pause=2.5:4"]), "stale LowState")


def test_a_nan_action_damps(tmp_path, exported):
    _check(*_run(tmp_path, exported, "nan", robot_opts=["inject=nan@1.0"]), "policy:")


def test_a_joint_past_its_limit_damps(tmp_path, exported):
    _check(*_run(tmp_path, exported, "limit", bridge_opts=["fault=limit@2.5"]), "beyond their limits")


def test_bad_input_is_one_line(tmp_path, exported):
    py = [sys.executable, "-m", "locomanip.deploy", "robot"]
    cases = {
        ("interface=nosuch0", f"upper={exported / 'upper.onnx'}"): "interface='nosuch0' is not a network interface",
        ("upper=missing.onnx",): "upper='missing.onnx': no such ONNX file",
        (f"upper={exported / 'upper.onnx'}", f"delta={exported / 'upper.onnx'}"): "is a 'upper' policy, expected 'delta'",
        (f"upper={exported / 'upper.onnx'}", "commands=dance"): "commands='dance'; allowed",
    }
    for args, message in cases.items():
        r = subprocess.run([*py, *args, "duration_s=1"], capture_output=True, text=True, timeout=120, check=False)
        assert r.returncode != 0
        lines = [x for x in r.stderr.strip().splitlines() if x]
        assert len(lines) == 1 and message in lines[0], r.stderr


def test_sim2sim_over_dds_writes_its_numbers_beside_the_in_process_ones(tmp_path):
    """``deploy sim2sim transport=dds`` (short): both processes start and end by themselves, the
    controller runs the scenario, and the JSON has the DDS measures beside the in-process ones."""
    from locomanip.deploy.__main__ import main

    # the same margin as the fault runs (STALE): a loaded machine must not damp this run for a late state
    out = main(["sim2sim", "scenario=walk", "transport=dds", "duration_s=4", "train_side=false", f"out={tmp_path}", STALE])
    result = json.loads((out / "sim2sim.json").read_text())
    dds = result["dds"]
    assert [t["to"] for t in dds["controller"]["transitions"]] == ["ramp", "hold", "run"]
    assert dds["controller"]["stale_periods"] == 25.0  # the option reached the controller
    assert dds["controller"]["sent_crc_ok"] == dds["controller"]["sent"] and dds["bridge"]["crc_failures"] == 0
    assert not dds["fell"] and not result["fell"]
    assert dds["duration_s"] == result["duration_s"] == 4.0
    # the same policies on the same physics: the walk's speed error agrees loosely (the DDS side
    # adds its loop's latency, which a loaded machine lengthens, and the ramp and hold before it;
    # docs/deploy.md has the 20 s numbers: 0.095 against 0.073)
    assert abs(dds["lin_vel_error_mps"] - result["lin_vel_error_mps"]) < 0.25
