"""What a benchmark seed changes, checked on the pieces that draw it (no policy runs)."""

from __future__ import annotations

import numpy as np
import pytest
import torch


def test_start_only_keeps_the_start_draws_and_nothing_else():
    from locomanip.factory import compose, to_typed
    from locomanip.stages.lower import build

    cfg = to_typed(compose(["stage=lower", "env.num_envs=2"]))
    cfg.stage.randomization.start_only = True
    events = set(build(cfg.stage).event_manager.terms)
    assert {"initial_joints", "root_velocity"} <= events
    assert not events & {"model", "torso_mass", "hand_pushes", "push"}
    cfg.stage.randomization.start_only = False
    assert {"model", "torso_mass", "hand_pushes", "push"} <= set(build(cfg.stage).event_manager.terms)


def test_sim2sim_seed_draws_the_start_and_the_pushes():
    from locomanip.deploy.sim2sim import StartAndPushes

    class Robot:  # the parts of sim2sim._Robot a disturbance touches
        def __init__(self):
            import mujoco

            from locomanip.robot.model import build_model

            self.model = build_model("floating")[0]
            self.data = mujoco.MjData(self.model)
            mujoco.mj_resetDataKeyframe(self.model, self.data, 0)
            self.qadr = np.arange(7, self.model.nq)
            self.root_v = 0

    a, b, c = Robot(), Robot(), Robot()
    q0 = a.data.qpos[a.qadr].copy()
    StartAndPushes(3).start(a)
    StartAndPushes(3).start(b)
    StartAndPushes(4).start(c)
    assert np.array_equal(a.data.qpos, b.data.qpos) and not np.array_equal(a.data.qpos, c.data.qpos)
    moved = q0 != 0
    ratio = a.data.qpos[a.qadr][moved] / q0[moved]
    assert ratio.min() >= 0.5 and ratio.max() <= 1.5 and ratio.std() > 0.05
    assert np.abs(a.data.qvel[:2]).max() <= 0.5 and abs(a.data.qvel[5]) <= 0.5
    d = StartAndPushes(3)
    first = d.next_push_s
    assert 10.0 <= first <= 15.0
    for _ in range(round(40 / 0.02)):  # 40 s: three or four pushes, each U(10, 15) s apart
        d.tick(a, 0.02)
    assert d.pushes in (3, 4)


def test_force_command_pin_and_hold():
    from locomanip.transforms.force_command import ForceCommand

    class Rule:
        fixed = None
        sign = torch.ones(3)

        def sample(self, n, f_max, gen):
            return torch.full((n,), float(self.fixed[0])) if self.fixed else torch.zeros(n)

    fc = ForceCommand(Rule(), num_envs=3, cycle_steps=10)
    fc.pin(20.0, -1.0)
    assert fc.rule.fixed == (20.0, -1.0) and float(fc.force.abs().sum()) == 0.0  # from the next cycle on
    fc.hold(35.0, -1.0)
    assert fc.force.tolist() == [35.0] * 3 and fc.rule.sign.tolist() == [-1.0] * 3
    with pytest.raises(AttributeError):
        ForceCommand.hold(object(), 1.0)
