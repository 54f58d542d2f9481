"""The benchmark's statistics, gates, argument checks and seeded draws (no policy runs)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from locomanip.benchmark import stats
from locomanip.benchmark.run import BenchmarkArgs, check_args, load_spec


def test_t_interval_matches_a_hand_computation():
    # x = 1, 2, 3, 4: mean 2.5, s = sqrt(5/3), t_{0.975, 3} = 3.182446305284263
    lo, hi = stats.t_interval([1.0, 2.0, 3.0, 4.0])
    half = 3.182446305284263 * math.sqrt(5 / 3) / 2
    assert lo == pytest.approx(2.5 - half, rel=1e-12) and hi == pytest.approx(2.5 + half, rel=1e-12)


def test_summary_counts_missing_seeds_and_ignores_them_in_the_interval():
    r = stats.summarise([1.0, None, float("nan"), 3.0])
    assert r["n"] == 2 and r["n_missing"] == 2 and r["mean"] == 2.0 and r["min"] == 1.0 and r["max"] == 3.0
    assert r["std"] == pytest.approx(math.sqrt(2.0))


def test_gate_holds_at_the_unfavourable_end_only():
    row = stats.summarise([0.9, 1.0, 1.1])  # mean 1.0, interval about [0.75, 1.25]
    assert stats.passes({"op": "<=", "value": 1.1}, row) is False  # the mean passes, the upper end does not
    assert stats.passes({"op": "<=", "value": 1.3}, row) is True
    assert stats.passes({"op": ">=", "value": 0.9}, row) is False
    assert stats.passes({"op": ">=", "value": 0.7}, row) is True
    assert stats.passes({"op": "between", "value": [0.7, 1.3]}, row) is True
    assert stats.passes({"op": "between", "value": [0.8, 1.3]}, row) is False
    assert stats.margin({"op": "<=", "value": 1.3}, row) == pytest.approx(1.3 - row["ci95"][1])
    assert stats.margin({"op": ">=", "value": 0.9}, row) == pytest.approx(row["ci95"][0] - 0.9)
    assert stats.passes(None, row) is None


def test_a_missing_seed_fails_its_gate_and_every_seed_counts_for_equality():
    assert stats.passes({"op": "<=", "value": 10.0}, stats.summarise([1.0, 1.0, None])) is False
    assert stats.passes({"op": "==", "value": 0.0}, stats.summarise([0.0] * 10)) is True
    assert stats.passes({"op": "==", "value": 0.0}, stats.summarise([0.0] * 9 + [1.0])) is False


def test_every_required_measure_is_in_the_measures_file_with_a_known_group():
    spec = load_spec()
    required = """upper_position_error_m upper_orientation_error_rad upper_action_rate lower_f0_lin_vel_error_mps
    lower_f0_ang_vel_error_radps lower_f0_fall_rate lower_f40_lin_vel_error_mps lower_f40_fall_rate
    lower_f0_lin_vel_error_mps_dr lower_f0_ang_vel_error_radps_dr lower_f0_fall_rate_dr lower_f40_lin_vel_error_mps_dr
    lower_f40_fall_rate_dr walk_oscillation_left_m walk_oscillation_right_m walk_oscillation_worst_m
    walk_reduction_worst_vs_zero walk_reduction_worst_vs_torso_frame walk_yaw_drift_radps walk_speed_mps
    payload_hand_drop_worst_m cart_push_displacement_10s_m cart_pull_displacement_10s_m cart_push_fall_rate
    cart_pull_fall_rate cart_vertical_support_n cart_hand_force_n letters_rms_worst_m squat_torso_drop_m
    squat_hand_height_error_m squat_hand_height_error_worst_m squat_prior_only_torso_drop_m sim2sim_walk_fall_rate""".split()
    assert set(required) <= set(spec["measures"])
    assert {"smoke", "quick", "full"} <= set(spec["tiers"]) and spec["tiers"]["full"]["seeds"] == 10
    assert spec["tiers"]["quick"]["seeds"] >= 3


@pytest.mark.parametrize(("kw", "needle"), [
    ({"measures": ["walk_wobble"]}, "measures=['walk_wobble'] unknown"),
    ({"seeds": [0, 1]}, "seeds=[0, 1]"),
    ({"seeds": [-2]}, "integer > 0"),
    ({"seeds": [1, 1]}, "repeats"),
    ({"seeds": [1001], "split": "test"}, "not all test seeds"),
    ({"seeds": [3], "split": "validation"}, "not all validation seeds"),
    ({"letters": ["T", "Q"]}, "unknown ['Q']"),
    ({"reuse": "/nowhere/benchmark.json"}, "reuse='/nowhere/benchmark.json' is not a file"),
])  # fmt: skip
def test_bad_requests_fail_in_one_line_naming_the_key(kw, needle):
    with pytest.raises(ValueError) as e:
        check_args(BenchmarkArgs(**kw), load_spec())
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_seeds_default_to_the_tier_and_split():
    spec = load_spec()
    assert check_args(BenchmarkArgs(tier="full"), spec)[0] == list(range(1, 11))
    assert check_args(BenchmarkArgs(tier="quick", split="validation"), spec)[0] == [1001, 1002, 1003]


def test_a_policy_of_the_wrong_stage_is_refused_naming_its_key():
    from locomanip.benchmark.run import check_policies

    with pytest.raises(Exception, match="upper"):
        check_policies(BenchmarkArgs(upper="pretrained:lower"), {"upper"})


def test_cli_refuses_an_unknown_key_and_tier():
    from locomanip import cli_args

    with pytest.raises(Exception, match="unknown keys"):
        cli_args.parse("benchmark", BenchmarkArgs, ["tiers=full"])
    with pytest.raises(Exception, match="tier"):
        cli_args.parse("benchmark", BenchmarkArgs, ["tier=huge"])


def test_cart_draw_is_nominal_at_seed_0_and_within_ten_percent_otherwise():
    from locomanip.robot import cart

    assert cart.draw(0) == (cart.MASS_KG, cart.RESISTANCE_N)
    draws = [cart.draw(s) for s in range(1, 50)]
    masses = np.array([m for m, _ in draws])
    crr = np.array([r / (m * cart.GRAVITY) for m, r in draws])
    assert (masses >= 0.9 * cart.MASS_KG).all() and (masses <= 1.1 * cart.MASS_KG).all() and masses.std() > 1.0
    assert (crr >= 0.9 * cart.ROLLING_RESISTANCE).all() and (crr <= 1.1 * cart.ROLLING_RESISTANCE + 1e-12).all()
    assert cart.draw(3) == cart.draw(3) and cart.draw(3) != cart.draw(4)


def test_markdown_report_marks_pass_and_fail():
    from locomanip.benchmark.report import markdown

    row = {**stats.summarise([0.01, 0.012, 0.011]), "unit": "m", "paper": 0.015, "gate": {"op": "<=", "value": 0.015},
           "policy": "pretrained:delta", "sha256": "ab" * 32}
    row["pass"], row["margin"] = stats.passes(row["gate"], row), stats.margin(row["gate"], row)
    bad = {**row, "pass": False}
    md = markdown({"tier": "quick", "split": "test", "seeds": [1, 2, 3], "measures": {"a_m": row, "b_m": bad},
                   "policies": {"delta": {"ref": "pretrained:delta", "path": "x.pt", "sha256": "ab" * 32}}})
    assert "| `a_m` | cm | 1.1 |" in md and "pass" in md and "FAIL" in md and "1 of 2 gates pass" in md


def test_reuse_needs_the_same_frozen_policies_under_the_role():
    """A lower row measured over one frozen upper is not reused for the same lower file run over
    another upper (the frozen upper moves the arms the lower balances against); nor is a row of
    a benchmark.json that recorded no frozen policies, while an upper row (over none) still is."""
    from locomanip.benchmark import run

    spec = load_spec()
    names = [m for m, row in spec["measures"].items() if row["group"] == "lower"]

    def prior(frozen):
        rec = {"sha256": "a" * 64} if frozen is None else {"sha256": "a" * 64, "frozen": frozen}
        return {"tier": "full", "split": "test", "seeds": [1], "policies": {"lower": rec, "upper": {"sha256": "b" * 64}},
                "measures": {m: {"values": [0.1]} for m in names} | {"upper_position_error_m": {"values": [0.04]}}}

    now = {"lower": {"sha256": "a" * 64, "frozen": {"upper_policy": "u" * 64}}, "upper": {"sha256": "b" * 64, "frozen": {}}}
    key = run.group_key(now, ["lower"])
    assert key == {"lower": "a" * 64, "lower/weights": None, "lower/upper_policy": "u" * 64, "lower/lower_policy": None,
                   "lower/squat_policy": None}
    args = ("lower", 1, key, "full", "test", run.DEFAULT_LETTERS, spec, names)
    assert run.reusable(prior({"upper_policy": "u" * 64}), *args) == {m: 0.1 for m in names}
    assert run.reusable(prior({"upper_policy": "v" * 64}), *args) is None  # another frozen upper
    assert run.reusable(prior(None), *args) is None  # frozen policies not recorded
    up = ("upper", 1, run.group_key(now, ["upper"]), "full", "test", run.DEFAULT_LETTERS, spec, ["upper_position_error_m"])
    assert run.reusable(prior(None), *up) == {"upper_position_error_m": 0.04}


def test_a_shipped_file_reuses_the_rows_of_the_checkpoint_it_was_stripped_from():
    """Shipping a delta re-ran every delta group (16-35 min) though the file holds the weights
    the rows were measured on: reuse matched the file's sha256 only. It also matches by the
    weights' sha256; a row of other weights, or over another frozen policy, is still run again."""
    from locomanip.benchmark import run

    spec = load_spec()
    names = [m for m, row in spec["measures"].items() if row["group"] == "squat"]
    frozen = {"upper_policy": "u" * 64, "lower_policy": "l" * 64, "squat_policy": "s" * 64}

    def policies(file_sha, weights, upper="u" * 64):
        rec = {"sha256": file_sha, "frozen": frozen | {"upper_policy": upper}}
        return {"delta": rec if weights is None else rec | {"weights_sha256": weights}}

    def prior(pol):
        return {"tier": "full", "split": "test", "seeds": [1], "policies": pol, "measures": {m: {"values": [0.01]} for m in names}}

    def reuse(earlier, now):
        return run.reusable(prior(earlier), "squat", 1, run.group_key(now, ["delta"]), "full", "test", run.DEFAULT_LETTERS,
                            spec, names)  # fmt: skip

    shipped = policies("f" * 64, "w" * 64)
    assert reuse(policies("c" * 64, "w" * 64), shipped) == {m: 0.01 for m in names}  # the run's checkpoint
    assert reuse(policies("f" * 64, None), shipped) is not None  # an earlier file without weights: by its file
    assert reuse(policies("c" * 64, None), shipped) is None
    assert reuse(policies("c" * 64, "x" * 64), shipped) is None  # other weights
    assert reuse(policies("c" * 64, "w" * 64), policies("f" * 64, "w" * 64, upper="v" * 64)) is None  # another upper


def test_a_benchmark_records_the_frozen_policies_each_role_runs_over():
    """The shipped lower runs over the upper it was trained beside (its legacy pin), the shipped
    delta over its run's pinned upper, lower and squat policies: those are in the reuse key."""
    from locomanip.benchmark import run
    from locomanip.rl import checkpoint as ckpt_io

    lower = run.frozen_of(ckpt_io.load("pretrained:lower"))
    assert lower == {"upper_policy": ckpt_io.policy_sha256(ckpt_io.resolve("pretrained:upper@aa1cbfa1"))}
    assert set(run.frozen_of(ckpt_io.load("pretrained:delta"))) == {"upper_policy", "lower_policy", "squat_policy"}
    assert run.frozen_of(ckpt_io.load("pretrained:upper")) == {}


def test_threads_sets_torch_and_every_simulator_inside_the_run_and_restores_them(tmp_path, monkeypatch):
    """``threads=1`` (two benchmarks side by side on two cores): inside the run torch and a
    simulator built with the default ``env.num_threads=0`` use one thread each; an explicit count
    still wins; after the run both are as before; the result records the setting."""
    import torch

    from locomanip import cli_args
    from locomanip.benchmark import groups
    from locomanip.benchmark.run import run
    from locomanip.robot.model import build_model
    from locomanip.sim.mjbatch_sim import MjBatchSim, default_threads

    model, _ = build_model("floating")
    seen = []

    def fake(ctx, seed):
        seen.append((torch.get_num_threads(), MjBatchSim(model, 2, 4).num_threads, MjBatchSim(model, 2, 4, 2).num_threads))
        return {"upper_position_error_m": 0.02, "upper_action_rate": 0.1, "upper_orientation_error_rad": 0.1,
                "upper_position_error_worst_hand_m": 0.02}  # fmt: skip

    monkeypatch.setitem(groups.GROUPS, "upper", fake)
    torch_before, sim_before = torch.get_num_threads(), default_threads()
    a = cli_args.parse("benchmark", BenchmarkArgs, ["tier=smoke", "seeds=[1]", "measures=[upper_action_rate]",
                                                    f"out={tmp_path}", "threads=1"])  # fmt: skip
    torch.set_num_threads(2)
    try:
        r = run(a)
        assert seen == [(1, 1, 2)] and r["host"]["threads"] == 1
        assert torch.get_num_threads() == 2 and default_threads() == sim_before
    finally:
        torch.set_num_threads(torch_before)
    with pytest.raises(Exception, match="threads"):
        cli_args.parse("benchmark", BenchmarkArgs, ["threads=-1"])
