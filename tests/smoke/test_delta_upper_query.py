"""``stage.upper_query`` in the delta stage (ours; "joint" is the paper's single query): how a
one-hand goal offset reaches the hands, and that a run can change the query on resume."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from locomanip.factory import compose, make_training_env, to_typed

pytestmark = pytest.mark.smoke  # builds envs over the shipped policies


def _hands_after_left_offset(query: str, offset_units: float) -> np.ndarray:
    """Both hands' mean world height [2] over the last 0.5 s of 2.5 s standing (nominal model),
    with a^h_z = ``offset_units`` on the left hand only, in the payload scenario's own loop."""
    from locomanip.scenarios import make
    from locomanip.scenarios.training import run_delta_arm

    def left_only(ep, t_s):
        a = torch.zeros(1, 6)
        a[0, 0] = offset_units  # a^h layout: left z, roll, pitch, right z, roll, pitch
        return a

    sc = make("payload", delta="pretrained:delta", duration_s=2.5, seed=0)
    z = run_delta_arm(sc, "probe", True, controller=left_only, upper_query=query)["trace"]["hand_z"]
    return z[-25:].mean(0)


def test_per_arm_query_moves_the_offset_hand_alone_where_the_single_query_moves_both():
    """Alg. 1 trains the upper policy on mirror-image goal pairs: asked with one query, a 10 cm
    goal offset on the left hand lifts both hands about equally; asked per arm, the left hand
    alone follows it. A one-sided payload needs the second."""
    joint = _hands_after_left_offset("joint", 1.0) - _hands_after_left_offset("joint", 0.0)
    per_arm = _hands_after_left_offset("per_arm", 1.0) - _hands_after_left_offset("per_arm", 0.0)
    assert per_arm[0] > 0.05 and abs(per_arm[1]) < 0.01, per_arm  # left up by most of the 10 cm, right still
    assert joint[1] > 0.5 * joint[0] > 0.0, joint  # the single query: the right hand rises with the left
    assert per_arm[0] > 1.5 * joint[0], (per_arm, joint)  # and the offset hand's gain is larger per arm


def test_a_delta_run_resumes_with_the_other_upper_query(tmp_path):
    """A run made with the single query resumes with ``upper_query=per_arm`` (it failed on the
    wrapper's extra key prefix while checkpoints held the frozen weights; a checkpoint of an older
    run still holds them under ``actor.*``, and the restore ignores them), and the resumed env
    asks the upper policy per arm."""
    from locomanip.factory import train
    from locomanip.rl import checkpoint as ckpt_io
    from tests.helpers import smoke_cfg

    walk = ["stage.lower_policy=pretrained:lower", "env.num_envs=4"]
    run = train(smoke_cfg(tmp_path / "walk", *walk, "iterations=1", stage="delta"))
    resumed = train(smoke_cfg(tmp_path / "walk", *walk, "stage.upper_query=per_arm", "iterations=2", f"resume={run}",
                              stage="delta"))  # fmt: skip
    ckpt = ckpt_io.load(str(resumed))
    assert ckpt["iteration"] == 1 and "upper_query: per_arm" in ckpt["config_yaml"]


def test_upper_query_is_checked():
    with pytest.raises(ValueError, match="stage.upper_query='both'"):
        to_typed(compose(["stage=delta", "stage.upper_query=both"]))


def test_per_arm_delta_env_uses_the_wrapper_and_keeps_the_state_keys():
    from locomanip.rl.per_arm import PerArmQuery
    from locomanip.transforms import FrozenPolicyAction

    def upper_of(query):
        cfg = to_typed(compose(["stage=delta", "env.num_envs=2", "stage.lower_policy=pretrained:lower",
                                "stage.randomization.enabled=false", f"stage.upper_query={query}"]))  # fmt: skip
        env = make_training_env(cfg)
        ups = [t for t in env.transform.transforms if isinstance(t, FrozenPolicyAction) and t.action_ids.numel() == 14]
        return env, ups[0]

    env_j, up_j = upper_of("joint")
    env_p, up_p = upper_of("per_arm")
    assert not up_j._query and isinstance(up_p._query[0], PerArmQuery)
    assert sorted(env_j.transform.state_dict()) == sorted(env_p.transform.state_dict())


def test_the_arms_without_the_delta_are_the_papers_chain(monkeypatch):
    """Whatever query a delta was trained with, its scenario baselines (a^h = 0, the torso-frame
    goal) ask the upper policy with the paper's one query, so every delta's reduction is against
    the same baseline; the delta's own arm uses its own query."""
    from locomanip.scenarios import make, training

    calls = []

    def fake(sc, mode, use_delta, controller=None, upper_query=None):
        calls.append((mode, use_delta, upper_query))
        return {"fell": False, "duration_s": 0.0, "trace": {}}

    monkeypatch.setattr(training, "run_delta_arm", fake)
    sc = make("walk", delta="pretrained:delta", duration_s=1.0)
    monkeypatch.setattr(type(sc), "measures", lambda self, tr: {})
    monkeypatch.setattr(type(sc), "summary", lambda self, out: {})
    training.run(sc)
    assert {m: q for m, use, q in calls if not use} == {"without_delta": "joint", "torso_frame_goal": "joint"}
    assert [q for m, use, q in calls if use] == [None]
