"""The paper's own recipe stays runnable: experiment=paper_upper, paper_lower and paper_delta
each compose and train (smoke size), and hold none of the options docs/deviations.md lists as ours."""

import pytest

from locomanip.factory import compose, to_typed, train

pytestmark = pytest.mark.smoke


@pytest.mark.parametrize("stage", ["upper", "lower", "delta"])
def test_the_paper_recipe_trains(tmp_path, stage):
    cfg = to_typed(compose([f"stage={stage}", f"experiment=paper_{stage}", "smoke=true", "iterations=1",
                            "logger.wandb.mode=disabled", "logger.rerun.enabled=false"]))  # fmt: skip
    st = cfg.stage
    assert cfg.algo.actor_hidden == [512, 256, 128] and cfg.algo.lr_schedule == "adaptive" and cfg.algo.max_std is None
    assert st.workspace.collision_free is False
    if stage == "upper":
        assert st.orientation_encoding == "euler"
    if stage == "lower":
        assert "force_sign" not in st.policy_obs and st.force.scope == "env" and not any(st.obs_std_floor.values())
        assert (st.upper_action_ema, st.upper_ramp_iterations, st.gait.enabled) == (1.0, 0, False)
    cfg.run_dir = str(tmp_path / stage)
    assert train(cfg).is_dir()
