"""``scripts/cart_push_falls.py``: the push watcher sees each Table III base push with the
velocity it set, ``pushes=off`` sets none while the clock runs, and the event is restored."""

import pytest
import torch

from locomanip.mdp import events as ev
from tests.helpers import load_script


class _Sim:
    def __init__(self):
        self.qvel = torch.tensor([[0.8, 0.0, 0.0], [0.5, 0.1, 0.0]], dtype=torch.float64)

    def field(self, name):
        assert name == "qvel"
        return self.qvel


class _Env:
    num_envs, step_dt_s = 2, 0.02

    def __init__(self):
        self.sim, self.rng = _Sim(), torch.Generator().manual_seed(0)


def _push_term():
    term = ev.PushRobot((10.0, 15.0), (-1.0, 1.0))
    term.bind(_Env())
    # env 0 is due this step, env 1 is not
    term.next_s = torch.tensor([0.01, 5.0], dtype=torch.float64)
    return term


def test_each_push_is_logged_with_the_velocity_before_and_the_one_it_set():
    script = load_script("cart_push_falls")
    original = ev.PushRobot.pre_physics
    log, calls, restore = script.watch_pushes(True)
    try:
        term = _push_term()
        term.pre_physics()
        term.pre_physics()  # env 0's next push is 10-15 s away now
    finally:
        restore()
    assert ev.PushRobot.pre_physics is original
    assert calls == [2] and len(log) == 1
    call, before, after = log[0]
    assert call == 1 and before == pytest.approx([0.8, 0.0])
    assert after == pytest.approx(term.env.sim.qvel[0, :2].tolist()) and after != before
    assert term.env.sim.qvel[1, :2].tolist() == pytest.approx([0.5, 0.1])  # env 1 was not due
    assert 10.0 - 0.02 <= float(term.next_s[0]) <= 15.0


def test_pushes_off_sets_no_velocity_and_runs_the_clock():
    script = load_script("cart_push_falls")
    log, calls, restore = script.watch_pushes(False)
    try:
        term = _push_term()
        term.pre_physics()
    finally:
        restore()
    assert log == [] and calls == [1]
    assert term.env.sim.qvel[:, :2].flatten().tolist() == pytest.approx([0.8, 0.0, 0.5, 0.1])
    assert term.next_s.tolist() == pytest.approx([-0.01, 4.98])


def test_bad_input_is_refused_by_name():
    script = load_script("cart_push_falls")
    with pytest.raises(SystemExit, match="pushes='maybe'; allowed: on, off"):
        script.main(["pretrained:delta", "pushes=maybe"])
    with pytest.raises(SystemExit, match="scenario='walk'; allowed"):
        script.main(["pretrained:delta", "scenario=walk"])
    with pytest.raises(SystemExit, match="unknown keys \\['seed'\\]"):
        script.main(["pretrained:delta", "seed=3"])
