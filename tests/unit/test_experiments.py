"""Every named experiment composes into the typed config with its stage (a broken defaults
chain or a key the schema lacks would otherwise fail only when someone resumes a run), and the
walking phase of the lower recipe carries the weights its docs state."""

from pathlib import Path

import pytest

from locomanip.config import compose, to_typed

EXPERIMENTS = sorted(p.stem for p in (Path(__file__).parents[2] / "conf" / "experiment").glob("*.yaml"))


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_experiment_composes_with_its_stage(name):
    # <stage>_<what>, or paper_<stage> for the paper's own recipes
    stage = name.split("_", 1)[1] if name.startswith("paper_") else name.split("_", 1)[0]
    cfg = to_typed(compose([f"stage={stage}", f"experiment={name}"]))
    assert cfg.stage.name == stage


def test_lower_walk_turns_the_shaping_off_filters_the_arms_and_caps_the_std():
    jointref_cfg = to_typed(compose(["stage=lower", "experiment=lower_jointref"]))
    walk_cfg = to_typed(compose(["stage=lower", "experiment=lower_walk"]))
    assert jointref_cfg.stage.upper_action_ema == 1.0 and walk_cfg.stage.upper_action_ema == 0.3
    assert jointref_cfg.algo.max_std is None and walk_cfg.algo.max_std == 0.2
    jointref, walk = jointref_cfg.stage.rewards, walk_cfg.stage.rewards
    assert jointref["swing_joint_ref"].weight == 5.0 and walk["swing_joint_ref"].weight == 0.0
    assert jointref["feet_phase"].weight == 5.0 and walk["feet_phase"].weight == 0.0
    # everything else is lower_jointref's
    assert {k: v.weight for k, v in walk.items() if k not in ("swing_joint_ref", "feet_phase")} == \
        {k: v.weight for k, v in jointref.items() if k not in ("swing_joint_ref", "feet_phase")}


def test_lower_force_is_lower_walk_with_one_f_max_for_the_batch():
    from omegaconf import OmegaConf

    walk = OmegaConf.to_container(OmegaConf.structured(to_typed(compose(["stage=lower", "experiment=lower_walk"]))))
    force = OmegaConf.to_container(OmegaConf.structured(to_typed(compose(["stage=lower", "experiment=lower_force"]))))
    assert walk["stage"]["force"].pop("scope") == "env" and force["stage"]["force"].pop("scope") == "global"
    assert walk == force


def test_lower_force_fast_is_lower_force_with_its_three_levers():
    from omegaconf import OmegaConf

    force = OmegaConf.to_container(OmegaConf.structured(to_typed(compose(["stage=lower", "experiment=lower_force"]))))
    fast = OmegaConf.to_container(OmegaConf.structured(to_typed(compose(["stage=lower", "experiment=lower_force_fast"]))))
    assert (force["stage"]["force"].pop("sign_obs"), fast["stage"]["force"].pop("sign_obs")) == ("always", "with_force")
    assert (force["stage"]["force"].pop("mix_prob"), fast["stage"]["force"].pop("mix_prob")) == (0.0, 0.2)
    lin_force = force["stage"]["rewards"].pop("track_lin_vel_xy")
    lin_fast = fast["stage"]["rewards"].pop("track_lin_vel_xy")
    assert (lin_force.pop("weight"), lin_fast.pop("weight")) == (1.0, 2.0) and lin_force == lin_fast
    assert force == fast


def test_lower_force_fine_adds_zero_share_and_two_narrow_kernels_and_ang2_doubles_the_ang_weight():
    from omegaconf import OmegaConf

    def cfg(name):
        return OmegaConf.to_container(OmegaConf.structured(to_typed(compose(["stage=lower", f"experiment={name}"]))))

    fast, fine, ang2 = cfg("lower_force_fast"), cfg("lower_force_fine"), cfg("lower_force_fine_ang2")
    assert (fast["stage"]["force"].pop("zero_prob"), fine["stage"]["force"].pop("zero_prob")) == (0.0, 0.3)
    lin = fine["stage"]["rewards"].pop("track_lin_fine")
    ang = fine["stage"]["rewards"].pop("track_ang_fine")
    assert (lin["func"], lin["weight"], lin["params"]) == ("track_lin_vel_xy", 1.0, {"std": 0.2})
    assert (ang["func"], ang["weight"], ang["params"]) == ("track_ang_vel_z", 0.5, {"std": 0.3})
    assert fast == fine
    ang2["stage"]["force"].pop("zero_prob")
    for k in ("track_lin_fine", "track_ang_fine"):
        ang2["stage"]["rewards"].pop(k)
    assert (fine["stage"]["rewards"]["track_ang_vel_z"].pop("weight"), ang2["stage"]["rewards"]["track_ang_vel_z"].pop("weight")) == (1.0, 2.0)
    assert fine == ang2
