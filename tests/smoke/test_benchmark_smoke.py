"""The benchmark end to end on the shipped policies at the smoke tier, a few groups: the layout
users read (every row's n, interval, gate and verdict), and a killed run resuming from its raw
records."""

from __future__ import annotations

import json

import pytest

from locomanip.benchmark.run import main

pytestmark = pytest.mark.smoke
MEASURES = "measures=[upper_position_error_m,upper_action_rate,cart_pull_displacement_10s_m,cart_pull_fall_rate," \
           "sim2sim_walk_fall_rate]"


def test_smoke_tier_writes_rows_with_intervals_and_resumes(tmp_path):
    r = main(["tier=smoke", "seeds=[1,2]", MEASURES, f"out={tmp_path}"])
    saved = json.loads((tmp_path / "benchmark.json").read_text())
    assert saved["tier"] == "smoke" and saved["seeds"] == [1, 2] and set(saved["measures"]) == set(r["measures"])
    for name, row in saved["measures"].items():
        assert row["n"] == 2 and row["n_missing"] == 0 and len(row["ci95"]) == 2 and len(row["values"]) == 2, name
        assert row["ci95"][0] <= row["mean"] <= row["ci95"][1]
        assert len(row["sha256"]) == 64 and row["policy"].startswith("pretrained:")
        assert isinstance(row["pass"], bool) and row["gate"] is not None
    up = saved["measures"]["upper_position_error_m"]["values"]
    assert up[0] != up[1]  # a seed changes the goals
    md = (tmp_path / "benchmark.md").read_text()
    assert "`upper_position_error_m`" in md and "gates pass" in md
    raw = sorted(p.name for p in (tmp_path / "raw").iterdir())
    assert raw == ["cart_pull_s1.json", "cart_pull_s2.json", "sim2sim_walk_s1.json", "sim2sim_walk_s2.json",
                   "upper_s1.json", "upper_s2.json"]
    # a second run with the same out= reuses every finished record: same numbers, no new work
    (tmp_path / "raw" / "upper_s2.json").unlink()  # as if killed before this one finished
    again = main(["tier=smoke", "seeds=[1,2]", MEASURES, f"out={tmp_path}"])
    assert again["measures"]["upper_position_error_m"]["values"] == up
    assert again["measures"]["cart_pull_fall_rate"] == saved["measures"]["cart_pull_fall_rate"]


def test_reuse_takes_only_the_records_whose_policies_match(tmp_path, monkeypatch):
    """``reuse=<benchmark.json>``: a new benchmark takes an earlier run's (group, seed) values where
    the group's policies have the same sha256 and re-runs the rest (a new delta re-runs only the
    delta's groups)."""
    from locomanip.benchmark import groups, run

    first = main(["tier=smoke", "seeds=[1,2]", "measures=[upper_position_error_m,upper_action_rate]",
                  f"out={tmp_path / 'a'}"])  # fmt: skip
    prior = json.loads((tmp_path / "a" / "benchmark.json").read_text())
    calls = []

    def fake(ctx, seed):
        calls.append(seed)
        return {"upper_position_error_m": 1.0 + seed, "upper_action_rate": 0.5, "upper_orientation_error_rad": 0.1,
                "upper_position_error_worst_hand_m": 1.0}  # fmt: skip

    monkeypatch.setitem(groups.GROUPS, "upper", fake)
    again = main(["tier=smoke", "seeds=[1,2]", "measures=[upper_position_error_m,upper_action_rate]",
                  f"reuse={tmp_path / 'a' / 'benchmark.json'}", f"out={tmp_path / 'b'}"])  # fmt: skip
    assert calls == [] and again["reused"] == {"upper": {"from": str(tmp_path / "a" / "benchmark.json"), "seeds": [1, 2]}}
    assert again["measures"]["upper_position_error_m"]["values"] == first["measures"]["upper_position_error_m"]["values"]
    # the same weights in another file (a shipped file and its run's checkpoint) are reused
    prior["policies"]["upper"]["sha256"] = "0" * 64
    moved = tmp_path / "moved.json"
    moved.write_text(json.dumps(prior))
    assert main(["tier=smoke", "seeds=[1,2]", "measures=[upper_position_error_m,upper_action_rate]",
                 f"reuse={moved}", f"out={tmp_path / 'm'}"])["reused"] == {"upper": {"from": str(moved), "seeds": [1, 2]}}  # fmt: skip
    assert calls == []
    # another upper policy (here: the earlier run's file and weights changed) is run again, seed by seed
    prior["policies"]["upper"]["weights_sha256"] = "0" * 64
    other = tmp_path / "other.json"
    other.write_text(json.dumps(prior))
    third = main(["tier=smoke", "seeds=[1,2]", "measures=[upper_position_error_m,upper_action_rate]",
                  f"reuse={other}", f"out={tmp_path / 'c'}"])  # fmt: skip
    assert calls == [1, 2] and third["reused"] == {}
    assert third["measures"]["upper_position_error_m"]["values"] == [2.0, 3.0]
    # another tier is never reused
    calls.clear()
    main(["tier=quick", "seeds=[1]", "measures=[upper_position_error_m]", f"reuse={tmp_path / 'a' / 'benchmark.json'}",
          f"out={tmp_path / 'd'}"])  # fmt: skip
    assert calls == [1]
    assert run.reusable(prior, "upper", 3, {"upper": prior["policies"]["upper"]["sha256"]}, "smoke", "test",
                        run.DEFAULT_LETTERS, run.load_spec(), ["upper_position_error_m"]) is None  # a seed the earlier run lacks


def test_a_record_written_before_a_measure_existed_is_run_again(tmp_path, monkeypatch):
    """A raw record in ``out=`` without one of its group's measures (written before the measure
    was added) was taken as finished, and the new row came out with that seed missing."""
    from locomanip.benchmark import groups

    calls = []

    def fake(ctx, seed):
        calls.append(seed)
        return {"upper_position_error_m": 0.02, "upper_action_rate": 0.1 * seed, "upper_orientation_error_rad": 0.1,
                "upper_position_error_worst_hand_m": 0.02}  # fmt: skip

    monkeypatch.setitem(groups.GROUPS, "upper", fake)
    args = ["tier=smoke", "seeds=[1,2]", "measures=[upper_position_error_m,upper_action_rate]", f"out={tmp_path}"]
    main(args)
    assert calls == [1, 2]
    rec = json.loads((tmp_path / "raw" / "upper_s2.json").read_text())
    del rec["values"]["upper_action_rate"]  # as an older version wrote it
    (tmp_path / "raw" / "upper_s2.json").write_text(json.dumps(rec))
    again = main(args)
    assert calls == [1, 2, 2]  # only the record that lacks it
    assert again["measures"]["upper_action_rate"]["n_missing"] == 0
    assert again["measures"]["upper_action_rate"]["values"] == pytest.approx([0.1, 0.2])
