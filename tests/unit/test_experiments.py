"""Every named experiment composes into the typed config with its stage (a broken defaults
chain or a key the schema lacks would otherwise fail only when someone resumes a run), each
branch differs from its parent by what its file says, and the shipped policies' flat files hold
their source runs' values."""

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


@pytest.mark.parametrize("name", ["upper", "upper_precise", "lower", "lower_squat", "delta"])
def test_shipped_experiment_files_hold_the_source_runs_values(name):
    """``experiment=shipped/<name>`` composes to the shipped policy's source run, value for value
    (the keys the run recorded; fields added to the schemas since keep their defaults)."""
    import json
    from pathlib import Path

    import yaml
    from omegaconf import OmegaConf

    from locomanip.config import compose, to_typed

    root = Path(__file__).resolve().parents[2]
    entry = json.loads((root / "locomanip" / "pretrained" / "manifest.json").read_text())["policies"][name]
    assert entry["experiment"] == f"conf/experiment/shipped/{name}.yaml"
    run = yaml.safe_load((root / entry["source_config"]).read_text())
    cfg = OmegaConf.to_container(OmegaConf.structured(to_typed(compose([f"stage={entry['stage']}", f"experiment=shipped/{name}"]))))

    def same(want, have, path):
        if isinstance(want, dict):
            for k, v in want.items():
                assert k in have, f"{path}.{k} missing"
                same(v, have[k], f"{path}.{k}")
        elif isinstance(want, list):
            assert [list(x) if isinstance(x, tuple) else x for x in have] == want, path
        else:
            assert have == want or (isinstance(have, tuple) and list(have) == want), f"{path}: {have!r} != {want!r}"

    for key in ("stage", "env", "algo"):
        same(run[key], cfg[key], key)
