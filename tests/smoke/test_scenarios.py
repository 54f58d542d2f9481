"""Smoke tier: every built scenario runs in seconds on tiny policies and writes its layout."""

from __future__ import annotations

import json

import numpy as np
import pytest

from locomanip import scenario
from locomanip.factory import train
from locomanip.scenarios import cart as cart_sc
from locomanip.scenarios import letters as letters_sc
from locomanip.scenarios import squat as squat_sc
from locomanip.scenarios.training import DeltaEpisode
from tests.helpers import smoke_cfg, smoke_lower_policy

pytestmark = pytest.mark.smoke


@pytest.fixture(scope="module")
def tiny_delta(tmp_path_factory):
    return str(train(smoke_cfg(tmp_path_factory.mktemp("delta"), stage="delta")))


@pytest.mark.parametrize("name,extra", [("walk", ["duration_s=2.5"]), ("payload", ["duration_s=5"])])
def test_delta_scenarios_write_both_arms(tmp_path, tiny_delta, name, extra):
    r = scenario.main([name, f"delta={tiny_delta}", f"out={tmp_path}", *extra])
    saved = json.loads((tmp_path / "scenario.json").read_text())
    assert saved["scenario"] == name and set(saved) >= {"with_delta", "without_delta"}
    key = "hand_height_oscillation_m" if name == "walk" else "hand_height_drop_m"
    for mode in ("with_delta", "without_delta"):
        assert key in saved[mode] and isinstance(saved[mode]["fell"], bool)
    if name == "walk":
        assert "reduction" in r and "reduction_vs_torso_frame_goal" in r
        assert key in saved["torso_frame_goal"]
        # per hand, the worst hand's reductions, the heading drift and the path speed (measures.py)
        for mode in ("with_delta", "without_delta", "torso_frame_goal"):
            m = saved[mode]
            assert m["hand_height_oscillation_worst_m"] == max(m["hand_height_oscillation_left_m"],
                                                               m["hand_height_oscillation_right_m"])  # fmt: skip
            assert {"yaw_drift_radps", "path_speed_mps", "displacement_m"} <= set(m)
        assert {"reduction_worst_vs_zero", "reduction_worst_vs_torso_frame"} <= set(r)
    import numpy as np

    trace = np.load(tmp_path / "trace.npz")  # every arm's trace, to recompute any number
    assert trace["with_delta/hand_z"].shape[1] == 2 and len(trace["with_delta/t"]) == len(trace["with_delta/hand_z"])
    assert (tmp_path / "scenario.png").stat().st_size > 0 and (tmp_path / "scenario.rrd").stat().st_size > 0


def test_letters_scenario(tmp_path):
    r = scenario.main(["letters", f"lower={smoke_lower_policy()}", "trace_s=0.5", f"out={tmp_path}"])
    assert set(r) >= {"left_rms_m", "right_rms_m", "left_coverage_rms_m", "right_coverage_rms_m", "fell"}
    assert {"left_plane_rms_m", "right_plane_rms_m"} <= set(r)


def test_letter_errors_see_a_hand_that_stays_on_one_stroke():
    t = scenario.letter_paths()["left"]  # the T
    stem = t[np.isclose(t[:, 1], 0.2)]  # the T's vertical stroke, y = 0.2
    rms, coverage = scenario.path_errors(stem, t)
    assert rms == pytest.approx(0.0, abs=1e-9)  # every hand point lies on the letter...
    bar = t[np.isclose(t[:, 2], 0.2)]
    # ...but the bar's points are up to 5 cm from the hand's path, by hand: RMS of |y - 0.2|
    assert coverage == pytest.approx(np.sqrt(np.sum((bar[:, 1] - 0.2) ** 2) / len(t)), rel=1e-6)
    assert coverage > 0.01
    off_plane = t + np.array([0.01, 0.0, 0.0])  # the whole letter 1 cm in front: 1 cm both ways
    assert scenario.path_errors(off_plane, t) == pytest.approx((0.01, 0.01), rel=1e-6)


def test_letter_paths_are_20_by_10_cm():
    for shapes in (("T", "J"), ("L", "U"), ("O", "O")):
        for p in scenario.letter_paths(shapes=shapes).values():
            assert p[:, 2].max() - p[:, 2].min() == pytest.approx(0.2, abs=1e-9)
            assert p[:, 1].max() - p[:, 1].min() == pytest.approx(0.1, abs=1e-9)


def test_a_letter_given_in_a_file_is_traced_and_an_unknown_one_is_refused(tmp_path):
    f = tmp_path / "mine.yaml"
    f.write_text("V: [[-0.05, 0.2], [0.0, 0.0], [0.05, 0.2]]\n")
    v = scenario.letter_paths(shapes=("V", "V"), letters_file=f)["right"]
    assert v[0].tolist() == pytest.approx([0.35, -0.25, 0.2]) and v[:, 2].min() == 0.0
    with pytest.raises(ValueError, match=r"unknown letters \['Q'\]"):
        scenario.letter_paths(shapes=("T", "Q"))
    f.write_text("W: [[0.0, 0.2]]\n")
    with pytest.raises(ValueError, match="letter 'W'.*at least two"):
        scenario.letter_paths(shapes=("W", "W"), letters_file=f)


def test_the_time_aligned_error_counts_a_hand_that_lags():
    path = scenario.letter_paths()["left"]
    lagging = np.concatenate([path[:10], path[:-10]])  # on the letter, 10 samples behind
    assert scenario.path_errors(lagging, path)[0] == pytest.approx(0.0, abs=1e-9)
    want = np.sqrt(np.mean(np.sum((lagging - path) ** 2, axis=-1)))
    assert letters_sc.time_aligned_rms(lagging, path) == pytest.approx(want) and want > 0.005


def test_squat_needs_a_lower_policy_with_a_height_command(tmp_path, tiny_delta):
    with pytest.raises(ValueError, match="experiment=lower_squat"):
        scenario.main(["squat", f"delta={tiny_delta}", f"lower={smoke_lower_policy()}", "duration_s=1", f"out={tmp_path}"])


def test_squat_scenario_with_the_height_extension(tmp_path, tiny_delta):
    # experiment=lower_squat sets 15000 iterations: a smoke run must name its own
    squat_lower = train(smoke_cfg(tmp_path / "lower", "experiment=lower_squat", "iterations=3", "stage.height.posture=true",
                                  "stage.height.rate_mps=0.1", stage="lower"))  # fmt: skip
    delta = train(smoke_cfg(tmp_path / "delta", f"stage.lower_policy={squat_lower}", stage="delta"))
    # the delta stage runs the frozen lower policy's height command as it was trained, posture included
    assert squat_sc.default_squat_lower(str(delta)) is None  # its own lower has h*: kept
    assert squat_sc.default_squat_lower(tiny_delta) == squat_sc.SQUAT_LOWER
    ep = DeltaEpisode(str(delta), 1.0)
    height = ep.base.task.command("height")
    assert (height.posture, height.rate_mps) == (True, 0.1) and ep.base.task.pose_offset is not None
    ep.env.close()
    r = scenario.main(["squat", f"delta={delta}", "duration_s=2", f"out={tmp_path / 'out'}"])
    assert {"torso_drop_m", "hand_height_error_m", "fell"} <= set(r["with_delta"])
    # each part's share: the posture prior alone on the walking policy, the squat lower policy alone
    assert r["prior_only"]["posture_prior_imposed"] and r["prior_only"]["lower"] == "pretrained:lower"
    assert not r["trained_lower_alone"]["posture_prior_imposed"] and "torso_drop_m" in r["trained_lower_alone"]
    # lower=: a delta trained on a lower policy without the height command squats on one with it
    r = scenario.main(["squat", f"delta={tiny_delta}", f"lower={squat_lower}", "duration_s=2", f"out={tmp_path / 'o2'}"])
    assert r["lower"] == str(squat_lower) and {"torso_drop_m", "fell"} <= set(r["with_delta"])


@pytest.mark.parametrize(("name", "grip"), [("cart_push", "slide"), ("cart_pull", "weld")])
def test_cart_scenarios_write_their_layout(tmp_path, tiny_delta, name, grip):
    r = scenario.main([name, f"delta={tiny_delta}", "duration_s=2.5", f"out={tmp_path}", f"lower={smoke_lower_policy()}",
                       f"grip={grip}"])  # fmt: skip
    assert r["cart"]["mass_kg"] == 112.8 and r["cart"]["bar_height_m"] == 0.9 and r["cart"]["grip"] == grip
    assert r["lower"] == smoke_lower_policy()  # lower=: the cart on another lower policy
    for mode in ("with_delta", "without_delta"):
        assert {"cart_displacement_m", "hand_force_n", "fell"} <= set(r[mode])
        assert isinstance(r[mode]["fell"], bool)


def test_cart_commands_follow_the_control_signal_figure():
    push = [cart_sc.cart_commands("cart_push", t, None) for t in (0.0, 3.69, 3.7, 5.0, 6.29)]
    assert push[0] == push[1] == (0.0, 0.0)
    assert push[2] == (0.0, 5.0) and push[-1] == (0.0, 40.0)
    ramp = [cart_sc.cart_commands("cart_push", 3.7 + 0.01 * k, None)[1] for k in range(300)]
    assert all(b - a in (0.0, 5.0) for a, b in zip(ramp, ramp[1:]))  # 5 N steps
    assert ramp[0] == 5.0 and max(ramp) == 40.0
    assert cart_sc.cart_commands("cart_push", 7.0, 6.5) == (0.8, 40.0)
    assert cart_sc.cart_commands("cart_push", 16.8, 6.5) == (0.0, 40.0)  # stop: v first
    assert cart_sc.cart_commands("cart_push", 17.6, 6.5) == (0.0, 0.0)  # then the force
    assert cart_sc.cart_commands("cart_pull", 8.0, 6.3) == (-0.4, 35.0)


def test_in_plane_letter_error_leaves_out_the_depth_alone():
    t = scenario.letter_paths()["left"]  # the T
    deep = t + np.array([0.015, 0.0, 0.0])  # the letter drawn exactly, 1.5 cm too far forward
    assert scenario.path_errors(deep, t)[0] == pytest.approx(0.015, abs=1e-9)
    assert letters_sc.plane_rms(deep, t) == pytest.approx(0.0, abs=1e-9)
    side = t + np.array([0.015, 0.01, 0.0])  # and 1 cm sideways as well: only that is left
    assert letters_sc.plane_rms(side, t) <= 0.01 + 1e-9 and letters_sc.plane_rms(side, t) > 0.005


def test_letter_goal_points_the_palms_forward_by_the_smallest_rotation():
    import torch

    from locomanip.mdp.math import quat_error_angle, quat_rotate

    # the fixed-torso reset pose's palm orientations (left, right), as the scenario reads them
    reset = torch.tensor([[0.9168, 0.0897, 0.3864, 0.0463], [0.9168, -0.0897, 0.3864, -0.0463]])
    reset = reset / reset.norm(dim=-1, keepdim=True)
    ex = torch.tensor([[1.0, 0.0, 0.0]]).expand(2, 3)
    fwd = letters_sc.letter_goal_quat(reset, "forward")
    torch.testing.assert_close(quat_rotate(fwd, ex), ex, atol=1e-6, rtol=0)  # the hands point forward
    # the turn is the angle between the old pointing direction and forward: nothing more (no roll)
    x_reset = quat_rotate(reset, ex)
    torch.testing.assert_close(quat_error_angle(fwd, reset), torch.acos(x_reset[:, 0]), atol=1e-5, rtol=0)
    torch.testing.assert_close(letters_sc.letter_goal_quat(reset, "reset"), reset)
    with pytest.raises(ValueError, match="orientation='up'.*forward"):
        scenario.main(["letters", f"lower={smoke_lower_policy()}", "orientation=up", "trace_s=0.1"])


def test_the_squat_defaults_resolve_in_a_fresh_interpreter():
    """``python -m locomanip.scenario squat`` with no arguments: the default lower policy is looked
    up before anything else imported the stages (the config package's import-time registration
    made that a circular import; tests/unit/test_config.py checks the mechanism)."""
    import subprocess
    import sys

    code = "from locomanip.scenarios import squat; print(squat.default_squat_lower('pretrained:delta'))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "pretrained:lower_squat"


def test_the_walk_over_another_lower_reproduces_the_benchmarks_walk_without_one(tmp_path):
    """``scripts/cart_over_lower.py kinds=walk`` with no ``lower=`` runs the benchmark's own walk
    chain: its yaw drift, speed and worst hand at a seed are the walk scenario's with-delta arm
    (what ``benchmark`` reports), so a candidate lower policy is compared on the same walk."""
    from locomanip.scenarios import make, training
    from tests.helpers import load_script

    script = load_script("cart_over_lower")
    with pytest.raises(SystemExit, match=r"kinds=walk,run: \['run'\] unknown"):
        script.main(["delta=pretrained:delta", "kinds=walk,run"])
    got = script.main(["delta=pretrained:delta", "kinds=walk", "seeds=1001", "tier=smoke", f"out={tmp_path / 'w.json'}"])
    want = training.run(make("walk", delta="pretrained:delta", duration_s=4.0, seed=1001))[0]["with_delta"]
    walk = got["kinds"]["walk"]
    assert walk["yaw_drift_radps"]["values"] == [pytest.approx(want["yaw_drift_radps"], abs=1e-9)]
    assert walk["path_speed_mps"]["values"] == [pytest.approx(want["path_speed_mps"], abs=1e-9)]
    assert walk["hand_height_oscillation_worst_m"]["values"] == [pytest.approx(want["hand_height_oscillation_worst_m"], abs=1e-9)]
    assert walk["fell"]["values"] == [float(want["fell"])]
    assert json.loads((tmp_path / "w.json").read_text())["kinds"]["walk"]["fell"]["values"] == [float(want["fell"])]
