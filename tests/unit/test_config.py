import pytest

from locomanip import make_env
from locomanip.config import compose, to_typed
from locomanip.config.schema import Config
from locomanip.stages.whole_body import WholeBodyStageConfig


def test_default_config_composes_to_typed_objects():
    cfg = to_typed(compose(["stage=whole_body"]))
    assert isinstance(cfg, Config)
    assert isinstance(cfg.stage, WholeBodyStageConfig)
    assert cfg.algo.actor_hidden == [512, 256, 128]


def test_unknown_stage_names_the_key_and_choices():
    with pytest.raises(Exception, match=r"stage/nope[\s\S]*whole_body"):
        compose(["stage=nope"])


def test_wrong_type_names_the_key():
    with pytest.raises(Exception, match=r"num_envs"):
        compose(["env.num_envs=lots"])


def test_unknown_key_is_rejected():
    with pytest.raises(Exception, match=r"num_env"):
        compose(["env.num_env=4"])


def test_make_env_rejects_bad_input_before_building():
    with pytest.raises(ValueError, match=r"stage/walk"):
        make_env("walk", 2)
    with pytest.raises(ValueError, match=r"nan_actions"):
        make_env("whole_body", 2, env__nan_actions="ignore")
