"""The controller's chain comes from the export metadata, not from stage names: a policy of a
stage the controller has never heard of runs in the chain its ``chain`` entry declares, and a set
of policies that does not chain is refused in one line before any tick."""

from __future__ import annotations

import copy

import numpy as np
import pytest

pytest.importorskip("onnxruntime")

from locomanip.deploy import Commands, Controller, RobotState
from locomanip.deploy.policy import OnnxPolicy
from locomanip.robot import g1


@pytest.fixture(scope="module")
def exported(exported_pretrained):
    return exported_pretrained  # the shipped policies as ONNX (tests/conftest.py)


def _renamed(path, stage: str) -> OnnxPolicy:
    """The exported policy under another stage name (the same network and metadata otherwise)."""
    p = OnnxPolicy(path)
    p.meta = copy.deepcopy(p.meta) | {"stage": stage}
    p.stage = stage
    return p


def _ticks(ctrl: Controller, n: int = 5) -> np.ndarray:
    out = []
    for k in range(n):
        q = ctrl.default + 0.01 * np.sin(np.arange(len(ctrl.default)) + k)
        state = RobotState(q.astype(np.float32), np.zeros(len(q), np.float32), np.array([1.0, 0, 0, 0]),
                           np.zeros(3), torso_pos_w=np.array([0.0, 0.0, 1.05]), torso_quat_w=np.array([1.0, 0, 0, 0]),
                           hand_pos_torso=np.array([[0.3, 0.2, 0.1], [0.3, -0.2, 0.1]]),
                           hand_quat_torso=np.array([[1.0, 0, 0, 0]] * 2))  # fmt: skip
        out.append(ctrl.step(state, Commands(lin_vel_x=0.5, force_n=10.0)).q_des)
    return np.stack(out)


def test_the_exported_metadata_declares_each_policys_place_in_the_chain(exported):
    chain = {s: OnnxPolicy(exported / f"{s}.onnx").meta["chain"] for s in ("delta", "upper", "lower")}
    assert chain["delta"] == {"role": "hand_goals", "order": 0, "requires": ["upper", "lower"]}
    assert chain["upper"]["role"] == chain["lower"]["role"] == "joint_targets"
    assert chain["delta"]["order"] < chain["upper"]["order"] < chain["lower"]["order"]


def test_a_policy_of_an_unknown_stage_runs_where_its_metadata_puts_it(exported):
    """The delta -> upper -> lower chain with every stage renamed gives the same targets: the
    controller reads roles, order and requirements, never the stage's name."""
    plain = Controller(lower=exported / "lower.onnx", upper=exported / "upper.onnx", delta=exported / "delta.onnx")
    arms, legs, goals = (_renamed(exported / f"{s}.onnx", n) for s, n in
                         (("upper", "arms"), ("lower", "legs"), ("delta", "hold")))  # fmt: skip
    goals.meta["chain"] = goals.meta["chain"] | {"requires": ["arms", "legs"]}
    legs.meta["action_ema_of"] = {"arms": legs.meta["action_ema_of"]["upper"]}
    query = goals.meta["query_of"]["upper"]  # the shipped delta asks the upper policy per arm
    with pytest.raises(ValueError, match=r"query_of\['upper'\] = 'per_arm' in the metadata, but no policy of the chain has stage 'upper'"):
        Controller(policies=[legs, goals, arms])  # its word names the old stage: refused, not ignored
    goals.meta["query_of"] = {"arms": query}
    legs.meta["query_of"] = {"arms": legs.meta["query_of"]["upper"]}
    renamed = Controller(policies=[legs, goals, arms])  # any order in, the declared order out
    assert [p.stage for p in renamed.chain] == ["hold", "arms", "legs"]
    assert renamed.joint_names == list(g1.JOINT_NAMES) == plain.joint_names
    np.testing.assert_array_equal(_ticks(renamed), _ticks(plain))


def test_a_set_that_does_not_chain_is_refused_in_one_line(exported):
    with pytest.raises(ValueError, match=r"the delta policy needs the lower policy beside it \(loaded: delta -> upper\)"):
        Controller(upper=exported / "upper.onnx", delta=exported / "delta.onnx")
    alone = _renamed(exported / "delta.onnx", "hold")
    alone.meta["chain"] = alone.meta["chain"] | {"requires": []}
    with pytest.raises(ValueError, match=r"no policy drives joints among \['hold'\]"):
        Controller(policies=[alone])
    with pytest.raises(ValueError, match=r"offsets hand goals, but no loaded joint policy reads them"):
        Controller(lower=exported / "lower.onnx", policies=[alone])
    two = _renamed(exported / "upper.onnx", "upper")
    with pytest.raises(ValueError, match=r"one policy per stage, got \['upper', 'upper'\]"):
        Controller(upper=exported / "upper.onnx", policies=[two])
    bad = _renamed(exported / "upper.onnx", "arms")
    bad.meta["chain"] = {"role": "feet", "order": 1}
    with pytest.raises(ValueError, match=r"chain role 'feet', expected one of \('joint_targets', 'hand_goals'\)"):
        Controller(policies=[bad])
    fast = _renamed(exported / "lower.onnx", "legs")
    fast.meta["rate_hz"] = 100.0
    with pytest.raises(ValueError, match=r"different rates \[50.0, 100.0\] Hz"):
        Controller(upper=exported / "upper.onnx", policies=[fast])
