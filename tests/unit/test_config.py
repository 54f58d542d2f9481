import pytest

from locomanip import make_env
from locomanip.config.schema import Config
from locomanip.factory import compose, to_typed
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


@pytest.mark.parametrize("module", ["locomanip.stages.upper", "locomanip.stages.lower", "locomanip.stages.delta",
                                    "locomanip.stages.whole_body", "locomanip.scenario"])  # fmt: skip
def test_every_stage_module_imports_first_in_a_fresh_interpreter(module):
    """The schemas are registered on first composition, not at import: registering imports the
    stage modules, which import the schema, so a stage module imported first used to fail
    half-initialised (python -m locomanip.scenario squat's default lookup hit it)."""
    import subprocess
    import sys

    code = f"import {module}; from locomanip.factory import compose, to_typed; print(to_typed(compose(['stage=upper'])).stage.name)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)  # stderr in the assert
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1] == "upper"


def test_eval_applies_the_command_lines_stage_keys_over_the_checkpoints_stage():
    """``eval stage.<key>=...`` used to be dropped silently (the stage came whole from the
    checkpoint); now the keys named win, the rest stays the run's, and a bad value is refused."""
    from locomanip.factory import compose, to_typed
    from locomanip.rl import checkpoint as ckpt_io

    ckpt = ckpt_io.load("pretrained:lower")
    base = to_typed(compose(["stage=lower"]))
    plain = ckpt_io.config_from_checkpoint(ckpt, base)
    late = ckpt_io.config_from_checkpoint(ckpt, base, ["randomization.action_delay_ms=[10,10]"])
    assert tuple(plain.stage.randomization.action_delay_ms) == (0.0, 0.0)
    assert tuple(late.stage.randomization.action_delay_ms) == (10.0, 10.0)
    assert late.stage.rewards == plain.stage.rewards and late.stage.policy_obs == plain.stage.policy_obs
    with pytest.raises(ValueError, match=r"stage.randomization.action_delay_ms=\[-1.0, 10.0\]"):
        ckpt_io.config_from_checkpoint(ckpt, base, ["randomization.action_delay_ms=[-1,10]"])
