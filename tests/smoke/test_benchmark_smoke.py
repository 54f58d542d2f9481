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
