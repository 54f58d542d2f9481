"""Defaults live in one place: the schema's dataclass default. A group yaml under conf/ (a
stage, env, algo, logger) sets only what differs from it; term weights and parameters
(``stage.rewards``) live in the stage yaml alone, which the schema only types. A value written
twice drifts: changing the dataclass would silently change nothing."""

from pathlib import Path

import pytest
import yaml
from omegaconf import OmegaConf

from locomanip.config.registry import stage_schemas
from locomanip.config.schema import EnvConfig, LoggerConfig, PPOConfig

CONF = Path(__file__).resolve().parents[2] / "conf"
EXEMPT = {"defaults", "name", "rewards"}  # Hydra's list, the stage's own name, the terms


def _groups() -> dict[str, type]:
    import locomanip.stages  # noqa: F401  (registers them)

    out = {f"stage/{n}.yaml": s for n, s in stage_schemas().items()}
    out.update({"env/default.yaml": EnvConfig, "algo/ppo.yaml": PPOConfig, "logger/default.yaml": LoggerConfig})
    return out


def _same(a, b) -> bool:
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return float(a) == float(b)
    return a == b


def restated(values: dict, defaults: dict, path: tuple = ()) -> list[str]:
    """The dotted keys of ``values`` whose value equals the schema default at that key."""
    out = []
    for k, v in values.items():
        if (not path and k in EXEMPT) or k not in defaults:
            continue
        if isinstance(v, dict) and isinstance(defaults[k], dict):
            out += restated(v, defaults[k], (*path, k))
        elif _same(v, defaults[k]):
            out.append(".".join((*path, k)))
    return out


@pytest.mark.parametrize("name", sorted(_groups()))
def test_a_group_yaml_sets_only_what_differs_from_its_schema(name):
    schema = _groups()[name]
    values = yaml.safe_load((CONF / name).read_text()) or {}
    found = restated(values, OmegaConf.to_container(OmegaConf.structured(schema)))
    assert not found, f"conf/{name} restates the schema's defaults {found}: keep them in the dataclass only"


def test_the_check_sees_a_restated_default():
    defaults = {"a": 1.0, "b": {"c": [1, 2], "d": True}, "name": "x"}
    assert restated({"a": 1, "b": {"c": [1, 2], "d": 1}, "name": "x"}, defaults) == ["a", "b.c"]
