"""The delta stage's two training extensions (ours, off in the paper's recipe): the squat policy
on a share of the envs (``stage.squat_policy`` / ``squat_share``) and a held hand payload
(``stage.randomization.hand_load_*``)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
import torch

from locomanip.config.schema import RandomizationConfig
from locomanip.factory import compose, make_training_env, to_typed
from locomanip.mdp.randomization import HandPushes, uniform

pytestmark = pytest.mark.smoke  # builds envs over the shipped lower policies

N = 4
SQUAT = ["stage.lower_policy=pretrained:lower", "stage.squat_policy=pretrained:lower_squat", "stage.squat_share=0.5"]


def _pushes(**cfg):
    sim = SimpleNamespace(num_envs=3, xfrc=torch.zeros(3, 5, 6, dtype=torch.float64))
    sim.field = lambda name: sim.xfrc
    return HandPushes(RandomizationConfig(**cfg), sim, (2, 4), step_dt_s=0.02), sim


def test_hand_payload_is_m_g_down_on_its_hand_from_its_onset():
    p, sim = _pushes(hand_force_n=(0.0, 0.0), hand_load_prob=1.0, hand_load_kg=(2.0, 2.0), hand_load_onset_s=(0.1, 0.1))
    gen = torch.Generator().manual_seed(0)
    p.reset(torch.arange(3), gen)
    for _ in range(4):  # 0.08 s: not yet on
        p.step(gen)
    assert float(sim.xfrc.abs().max()) == 0.0
    for _ in range(2):  # 0.12 s: on, and it stays
        p.step(gen)
    torch.testing.assert_close(sim.xfrc[:, [2, 4], 2], torch.full((3, 2), -2.0 * 9.81, dtype=torch.float64))
    assert float(sim.xfrc[:, [2, 4], :2].abs().max()) == 0.0 and float(sim.xfrc[:, [0, 1, 3]].abs().max()) == 0.0
    p.reset(torch.tensor([1]), gen)  # a reset env waits for its own new onset
    p.step(gen)
    assert float(sim.xfrc[1].abs().max()) == 0.0 and float(sim.xfrc[0, 2, 2]) == pytest.approx(-19.62)


def test_hand_payload_prob_zero_draws_nothing_more_than_the_pushes():
    """Off (the default, every shipped run): the generator advances exactly as the pushes alone
    draw it, so the paper's runs and their resumes stay bit-identical."""
    p, _ = _pushes()
    gen = torch.Generator().manual_seed(3)
    p.reset(torch.arange(3), gen)
    ref = torch.Generator().manual_seed(3)
    uniform((2.0, 5.0), (3, 2), ref)
    assert torch.equal(gen.get_state(), ref.get_state())
    assert float(p.load_kg.abs().max()) == 0.0


@pytest.fixture(scope="module")
def squat_env():
    cfg = to_typed(compose(["stage=delta", f"env.num_envs={N}", *SQUAT]))
    env = make_training_env(cfg, seed=1)
    yield env
    env.close()


def test_squat_share_runs_the_squat_policy_on_the_first_envs_and_the_walker_on_the_rest(squat_env):
    from locomanip.transforms import FrozenPolicySplit

    split = next(t for t in squat_env.transform.transforms if isinstance(t, FrozenPolicySplit))
    assert split.first_envs == N // 2
    td = squat_env.reset()
    td["action"] = torch.zeros(N, 6)
    for _ in range(60):
        td = squat_env.step(td)["next"]
        td["action"] = torch.zeros(N, 6)
    h = squat_env.base_env.task.command("height")
    # the walker's envs stand at h* = nominal with no posture offset; the squat policy's draw h*
    assert torch.equal(h.height_m[2:], torch.full((2,), 0.78))
    assert float(squat_env.base_env.task.pose_offset[2:].abs().max()) == 0.0
    assert bool((h.target_m[:2] >= 0.68).all() and (h.target_m[:2] <= 0.78).all())
    # each env's legs get its own policy's action (the squat policy reads h*, the walker not)
    from locomanip.transforms import FrozenPolicyAction

    a, walker, squatter = split.frozen_action(td), FrozenPolicyAction.frozen_action(split, td), split.other.frozen_action(td)
    torch.testing.assert_close(a[:2], squatter[:2])
    torch.testing.assert_close(a[2:], walker[2:])
    assert float((walker[:2] - squatter[:2]).abs().max()) > 1e-3  # two different policies
    # the squat policy's weights stay out of the env's state: a walking run resumes into it
    assert not [k for k in squat_env.transform.state_dict() if "other" in k]


def test_squat_share_is_checked_against_the_lower_policy():
    def build(*overrides):
        make_training_env(to_typed(compose(["stage=delta", "env.num_envs=2", *overrides])), seed=0)

    with pytest.raises(ValueError, match=r"stage.squat_share=0.5: needs stage.squat_policy"):
        build("stage.lower_policy=pretrained:lower", "stage.squat_share=0.5")
    with pytest.raises(ValueError, match=r"stage.squat_policy='pretrained:lower' was trained without the height"):
        build("stage.lower_policy=pretrained:lower", "stage.squat_policy=pretrained:lower", "stage.squat_share=0.5")


def test_scenarios_run_the_delta_on_one_lower_policy_without_training_payloads(tmp_path):
    """A delta trained with the extensions is measured as any other: its scenarios' one env
    runs its own lower policy (or the scenario's lower=) and no random payload."""
    from locomanip.factory import train
    from locomanip.scenarios.training import stage_env
    from tests.helpers import smoke_cfg

    run = train(smoke_cfg(tmp_path, *SQUAT, "stage.randomization.hand_load_prob=0.5", "env.num_envs=4", stage="delta"))
    cfg, _, _ = stage_env(str(run), [], seed=3)
    assert cfg.stage.squat_share == 0.0 and cfg.stage.randomization.hand_load_prob == 0.0
    assert cfg.stage.squat_policy == "pretrained:lower_squat"  # recorded, and pinned in the run
    assert "pretrained:lower_squat" in dict(cfg.stage.frozen_sha256)


def test_a_walking_delta_run_resumes_with_the_squat_share(tmp_path):
    """The shipped delta's lineage was trained without the squat policy; resuming it with
    squat_share adds the height command to the env, which the saved rollout state lacks (it
    failed with a None in the squat policy's input). The new key comes from the restored env."""
    from locomanip.factory import train
    from locomanip.rl import checkpoint as ckpt_io
    from tests.helpers import smoke_cfg

    walk = ["stage.lower_policy=pretrained:lower", "env.num_envs=4"]
    run = train(smoke_cfg(tmp_path / "walk", *walk, "iterations=1", stage="delta"))
    resumed = train(smoke_cfg(tmp_path / "walk", *walk, *SQUAT, "iterations=2", f"resume={run}", stage="delta"))
    ckpt = ckpt_io.load(str(resumed))
    assert ckpt["iteration"] == 1 and "height_command" in ckpt["ppo"]["td"].keys()
