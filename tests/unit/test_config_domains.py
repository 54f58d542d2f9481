"""Every config value is checked when the config is composed, with one line naming the key,
the value and what is allowed. Before, ``env.action_clip=-1`` trained with every action pinned
at -1, ``algo.clip_eps=-1`` made the clip bounds 0, ``iterations=-1`` wrote an ``iteration=-2``
checkpoint and ``env.decimation=100000`` hung, all with exit 0."""

from __future__ import annotations

import copy
import dataclasses
import os
import subprocess
import sys
import typing
from pathlib import Path

import pytest

from locomanip.config.domain import domain_of
from locomanip.config.schema import Config, check_config
from locomanip.factory import compose, to_typed
from locomanip.stages import STAGES, stage_module

REPO = Path(__file__).resolve().parents[2]


def _is_numeric(t) -> bool:
    if t in (int, float):
        return True
    return any(_is_numeric(a) for a in typing.get_args(t) if a is not type(None))


def _fields(cls, prefix: str):
    """(key, field, schema class) of every leaf field, nested dataclasses followed."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        t = hints[f.name]
        if dataclasses.is_dataclass(t):
            yield from _fields(t, f"{prefix}{f.name}.")
        else:
            yield f"{prefix}{f.name}", f, t


def _cases():
    out = {}
    for stage in sorted(STAGES):
        for key, f, t in [*_fields(Config, ""), *_fields(stage_module(stage).Config, "stage.")]:
            if key in ("stage", "stage.name") or not (_is_numeric(t) or domain_of(f) is not None):
                continue
            out.setdefault(key, (stage, f, t))  # a shared field once, in the first stage that has it
    return sorted(out.items())


CASES = _cases()


def test_every_numeric_field_declares_its_domain():
    missing = [key for key, (_, f, t) in CASES if _is_numeric(t) and domain_of(f) is None]
    assert not missing, f"numeric config fields without a domain (config/domain.py: num, pair): {missing}"
    assert len(CASES) > 90


_COMPOSED: dict[str, Config] = {}


def _composed(stage: str) -> Config:
    if stage not in _COMPOSED:
        _COMPOSED[stage] = to_typed(compose([f"stage={stage}"]))
    return copy.deepcopy(_COMPOSED[stage])


@pytest.mark.parametrize(("key", "case"), CASES, ids=[k for k, _ in CASES])
def test_an_out_of_domain_value_is_refused_in_one_line_naming_the_key(key, case):
    """The value set on the composed config and checked as ``to_typed`` checks it (the command
    line's parsing of such values is tried below, and in test_cli_errors.py)."""
    stage, f, _ = case
    cfg = _composed(stage)
    *path, leaf = key.split(".")
    node = cfg
    for part in path:
        node = getattr(node, part)
    bad = domain_of(f).bad_value(getattr(node, leaf))
    object.__setattr__(node, leaf, bad)
    with pytest.raises(ValueError) as e:
        check_config(cfg)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{key}="), msg
    assert "must be" in msg or "allowed" in msg, msg


@pytest.mark.parametrize(("args", "expect"), [
    (["algo.clip_eps=-1"], "algo.clip_eps=-1.0: must be"),
    (["env.decimation=100000"], "env.decimation=100000: must be a finite number >= 1 and <= 100"),
    (["algo.minibatches=100000"], "algo.minibatches=100000: must be <= env.num_envs * algo.steps_per_env"),
    (["stage=lower", "stage.velocity.lin_vel_x=[1.0,-0.5]"], "stage.velocity.lin_vel_x=[1.0, -0.5]: must be [low, high]"),
    (["algo.gamma=nan"], "algo.gamma=nan: must be"),
    (["iterations=-1"], "iterations=-1: must be a finite number >= 0"),
])  # fmt: skip
def test_harmful_values_of_the_issue_are_refused(args, expect):
    with pytest.raises(ValueError, match=expect.replace("[", r"\[").replace("*", r"\*")):
        to_typed(compose(args))


@pytest.mark.parametrize(("args", "expect"), [
    (["env.action_clip=-1"], "env.action_clip=-1.0: must be a finite number > 0.0"),
    (["stage=lower", "stage.force.f_max_init_n=60", "stage.force.cap_n=50"], "stage.force.f_max_init_n=60.0: must be <="),
])  # fmt: skip
def test_the_command_line_refuses_a_harmful_value_before_any_work(tmp_path, args, expect):
    env = dict(os.environ, WANDB_MODE="disabled")
    p = subprocess.run([sys.executable, "-m", "locomanip.train", *args], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=300, check=False)  # fmt: skip
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("locomanip.train: error: ") and expect in lines[0], p.stderr
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").rglob("metrics.jsonl"))
