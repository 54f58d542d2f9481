"""Output folders of eval, scenario and sim2sim: two commands started in the same second
(two evals side by side, as the lower-stage branches are compared) must not share one, or the
later writer's eval.json replaces the other's (it happened: two 10-episode evals of different
checkpoints ended in one folder holding one result)."""

import time

from locomanip.log.run_dir import fresh_run_dir


def test_two_claims_in_the_same_second_get_two_folders(tmp_path, monkeypatch):
    monkeypatch.setattr(time, "strftime", lambda fmt: "2026-12-15_15-51-06")
    a = fresh_run_dir(tmp_path / "eval", "{stamp}_lower")
    b = fresh_run_dir(tmp_path / "eval", "{stamp}_lower")
    c = fresh_run_dir(tmp_path / "scenario", "letters_{stamp}")
    assert a.name == "2026-12-15_15-51-06_lower" and b.name == "2026-12-15_15-51-06_lower_2"
    assert c.name == "letters_2026-12-15_15-51-06"
    assert a.is_dir() and b.is_dir() and a != b

