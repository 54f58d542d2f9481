"""Every named experiment composes into the typed config with its stage (a key the schema
lacks would otherwise fail only when someone resumes a run), and the shipped policies' flat
files hold their source runs' values."""

from pathlib import Path

import pytest

from locomanip.factory import compose, to_typed

EXPERIMENTS = sorted(p.stem for p in (Path(__file__).parents[2] / "conf" / "experiment").glob("*.yaml"))


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_experiment_composes_with_its_stage(name):
    # <stage>_<what>, or paper_<stage> for the paper's own recipes
    stage = name.split("_", 1)[1] if name.startswith("paper_") else name.split("_", 1)[0]
    cfg = to_typed(compose([f"stage={stage}", f"experiment={name}"]))
    assert cfg.stage.name == stage


@pytest.mark.parametrize("name", ["upper", "upper_precise", "lower", "lower_squat", "delta"])
def test_shipped_experiment_files_hold_the_source_runs_values(name):
    """``experiment=<name>`` composes to the shipped policy's source run, value for value
    (the keys the run recorded; fields added to the schemas since keep their defaults)."""
    import json
    from pathlib import Path

    import yaml
    from omegaconf import OmegaConf

    from locomanip.factory import compose, to_typed

    root = Path(__file__).resolve().parents[2]
    entry = json.loads((root / "locomanip" / "pretrained" / "manifest.json").read_text())["policies"][name]
    assert entry["experiment"] == f"conf/experiment/{name}.yaml"
    run = yaml.safe_load((root / entry["source_config"]).read_text())
    cfg = OmegaConf.to_container(OmegaConf.structured(to_typed(compose([f"stage={entry['stage']}", f"experiment={name}"]))))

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
