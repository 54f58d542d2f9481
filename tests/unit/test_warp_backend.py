"""The mujoco-warp backend on Warp's CPU device against the mjbatch backend (issue: GPU
backend). Warp on the CPU is slow but runs the same kernels as on a GPU, so these tests check
the backend's contract and its physics here, where there is no GPU.

Agreement, and its stated tolerance: float32 (Warp) against float64 (MuJoCo) contact dynamics
are chaotic, so two free-running rollouts separate within ~10 policy steps (measured: 3 cm of
joint position after 10 steps of a standing robot). What must agree is the step: from the
same state and targets, one policy step (4 physics steps) of each backend. Measured over 40
steps of 4 standing envs with randomised friction and torso mass and a partial reset: median
errors 6e-6 rad (qpos), 4e-4 rad/s (qvel), 2e-4 rad/s (gyro), 3e-7 (torso quaternion),
0.05 N (vertical contact force, of ~390 N); the worst steps are contact onsets (a foot sphere
exactly at the floor: MuJoCo counts dist < 0, Warp dist <= 0), up to 4e-3 rad. The
tolerances below are about 10x the medians and hold for 80 % of steps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

pytest.importorskip("mujoco_warp")

from locomanip.robot.model import build_model
from locomanip.sim.mjbatch_sim import MjBatchSim
from locomanip.sim.warp_sim import WarpSim

N = 4


@pytest.fixture(scope="module")
def pair():
    model, _ = build_model("floating")
    return model, MjBatchSim(model, N, 4, 1), WarpSim(model, N, 4, "cpu")


def _randomise(sims, gen):
    a = sims[0]
    fr = a.model_field("geom_friction").clone()
    fr[:, :, 0] = torch.rand(N, fr.shape[1], generator=gen, dtype=torch.float64) * 0.4 + 0.6
    mass = a.model_field("body_mass").clone()
    mass[:, 15] += torch.tensor([1.0, -2.0, 3.0, 0.5], dtype=torch.float64)
    for s in sims:
        s.model_field("geom_friction").copy_(fr)
        s.model_field("body_mass").copy_(mass)
        s.set_const()


def test_one_step_agrees_within_float32_tolerance(pair):
    model, a, b = pair
    gen = torch.Generator().manual_seed(0)
    a.reset()
    b.reset()
    _randomise((a, b), gen)
    a.step()  # leave the keyframe's touching-feet knife edge
    ctrl0 = a.field("ctrl").clone()
    phase = torch.rand(N, ctrl0.shape[1], generator=gen, dtype=torch.float64) * 2 * math.pi
    err = {k: [] for k in ("qpos", "qvel", "gyro", "quat", "contact_z")}
    for s in range(40):
        if s == 20:  # a partial reset in the middle of the rollout
            a.reset([1])
            a.forward([1])
            a.step()
        b.set_state(a.get_state())
        ctrl = ctrl0 + 0.05 * torch.sin(2 * math.pi * s * 0.02 + phase)
        a.field("ctrl")[:] = ctrl
        b.field("ctrl")[:] = ctrl
        a.step()
        b.step()

        def diff(name, cols=slice(None)):
            return (a.field(name)[..., cols].float() - b.field(name)[..., cols]).abs().max().item()

        err["qpos"].append(diff("qpos"))
        err["qvel"].append(diff("qvel"))
        err["gyro"].append(diff("sensordata", slice(0, 3)))
        err["quat"].append(diff("sensordata", slice(18, 22)))
        err["contact_z"].append((a.field("cfrc_ext")[:, :, 5].float() - b.field("cfrc_ext")[:, :, 5]).abs().max().item())
    tol = {"qpos": 1e-4, "qvel": 1e-2, "gyro": 5e-3, "quat": 1e-5, "contact_z": 1.0}
    for k, v in err.items():
        v = np.asarray(v)
        assert np.median(v) < tol[k] / 5, (k, np.median(v))
        assert np.mean(v < tol[k]) >= 0.8, (k, np.sort(v)[-10:])


def test_partial_reset_and_forward_leave_other_envs_untouched(pair):
    model, a, b = pair
    b.reset()
    for _ in range(3):
        b.step()
    before = {k: b.field(k).clone() for k in ("qpos", "qvel", "sensordata", "cfrc_ext", "xpos")}
    b.reset([1])
    b.forward([1])
    a.reset([1])
    a.forward([1])
    others = torch.tensor([0, 2, 3])
    for k, v in before.items():
        assert torch.equal(b.field(k)[others], v[others]), k
    # the reset env is at the keyframe, with the keyframe's derived quantities
    assert torch.allclose(b.field("qpos")[1].double(), torch.as_tensor(model.key_qpos[0]), atol=1e-6)
    assert float(b.field("qvel")[1].abs().max()) == 0.0
    assert torch.allclose(b.field("xpos")[1].double(), a.field("xpos")[1], atol=1e-5)


def test_model_fields_are_per_env(pair):
    model, _, b = pair
    mass = b.model_field("body_mass")
    assert mass.shape == (N, model.nbody)
    before = mass.clone()
    mass[2, 15] = 42.0
    after = b.model_field("body_mass")
    assert float(after[2, 15]) == 42.0
    keep = torch.ones_like(before, dtype=torch.bool)
    keep[2, 15] = False
    assert torch.equal(after[keep], before[keep])
    mass.copy_(before)


def test_state_moves_between_backends(pair):
    """Checkpoints carry ``get_state`` in MuJoCo's integration layout on both backends."""
    model, a, b = pair
    a.reset()
    for _ in range(3):
        a.step()
    b.set_state(a.get_state())
    assert np.allclose(b.get_state(), a.get_state(), atol=1e-6)
    a.forward()  # after a step MuJoCo's derived fields are those of the state before it
    assert torch.allclose(b.field("xpos").double(), a.field("xpos"), atol=1e-5)


def test_wrench_reaches_the_body(pair):
    model, _, b = pair
    b.reset()
    force = torch.tensor([[30.0, 0.0, 0.0], [0.0, -12.0, 0.0]])
    b.apply_wrench("torso_link", force, env_ids=[0, 3])
    x = b.field("xfrc_applied")
    bid = model.body("torso_link").id
    assert torch.equal(x[[0, 3], bid, :3], force)
    assert float(x[[1, 2], bid].abs().max()) == 0.0
    b.reset()


# fields an env writes or that are the simulation's state: a partial forward leaves them alone
_INPUTS_AND_STATE = {"qpos", "qvel", "act", "ctrl", "xfrc_applied", "qfrc_applied", "mocap_pos", "mocap_quat",
                     "eq_active", "time"}


@pytest.mark.parametrize("stage", ["lower", "whole_body"])
def test_every_field_the_envs_read_survives_a_partial_forward(stage, monkeypatch):
    """A partial reset runs mujoco-warp's forward on every world and restores the fields in
    ``_DERIVED`` for the others. A term reading a derived field not in that list would see,
    on this backend only, values of the other envs' next state: fail here instead."""
    from locomanip.factory import compose, make_training_env, to_typed
    from locomanip.sim import warp_sim

    read = set()
    real = WarpSim.field
    monkeypatch.setattr(WarpSim, "field", lambda self, name: read.add(name) or real(self, name))
    cfg = to_typed(compose([f"stage={stage}", "env.num_envs=2", "env.backend=warp"]))
    env = make_training_env(cfg, seed=0)
    td = env.reset()
    for k in range(6):
        td["action"] = torch.zeros(env.action_spec.shape)
        _, td = env.step_and_maybe_reset(td)
        if k == 2:
            env.base_env.reset_envs(torch.tensor([0]))  # a partial reset, as after a fall
    env.close()
    unlisted = read - set(warp_sim._DERIVED) - _INPUTS_AND_STATE
    assert not unlisted, f"add {sorted(unlisted)} to warp_sim._DERIVED"
