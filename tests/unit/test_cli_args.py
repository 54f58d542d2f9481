"""scenario, sim2sim, export and deploy bench take their arguments through Hydra against a
schema: a typo fails instead of running the default (``scenario`` ignored unknown keys), a
policy of the wrong stage fails before any work, and a bare word says which key it may mean."""

from __future__ import annotations

import pytest

from locomanip import scenario
from locomanip.deploy.__main__ import main as deploy
from locomanip.export import main as export
from locomanip.rl.checkpoint import CheckpointError


@pytest.mark.parametrize(("argv", "match"), [
    (["walk", "durration_s=5"], r"unknown keys \['durration_s'\]"),
    (["walk", "lower=pretrained:lower"], r"scenario walk: does not take \['lower'\]"),
    (["walk", "duration_s=-1"], "duration_s=-1.0: must be a finite number > 0.0"),
    (["walk", "duration_s=abc"], "Error merging override duration_s=abc"),
    (["payload", "mass_kg=-4"], "mass_kg=-4.0: must be"),
    (["squat", "delta=pretrained:lower"], "delta='pretrained:lower' is a 'lower' policy; delta= takes a delta checkpoint"),
    (["letters", "upper=pretrained:delta"], "upper='pretrained:delta' is a 'delta' policy"),
    (["jump"], "scenario 'jump' unknown"),
])  # fmt: skip
def test_scenario_arguments_are_checked_before_any_work(argv, match):
    from hydra.errors import ConfigCompositionException

    with pytest.raises((ValueError, CheckpointError, ConfigCompositionException), match=match):
        scenario.main(argv)


def test_scenario_walk_runs_on_the_shipped_delta_by_default():
    name, args = scenario.parse_args(["walk", "duration_s=3"])
    assert name == "walk" and args == {"delta": "pretrained:delta", "duration_s": 3.0}


@pytest.mark.parametrize(("argv", "match"), [
    (["pretrained:upper"], r"arguments are key=value, got \['pretrained:upper'\]; did you mean checkpoint=pretrained:upper"),
    (["checkpoint=pretrained:upper", "outt=x"], r"unknown keys \['outt'\]"),
    (["out=x"], "checkpoint=<run dir"),
])  # fmt: skip
def test_export_arguments(argv, match):
    with pytest.raises(ValueError, match=match):
        export(argv)


@pytest.mark.parametrize(("argv", "match"), [
    (["sim2sim", "scenario=run"], "scenario='run': must be one of"),
    (["sim2sim", "delta=pretrained:upper"], "delta='pretrained:upper' is a 'upper' policy"),
    (["sim2sim", "duration_s=0"], "duration_s=0.0: must be"),
    (["bench", "ticks=0"], "ticks=0: must be"),
    (["bench", "lower=pretrained:../x"], "plain name"),
])  # fmt: skip
def test_deploy_arguments(argv, match):
    with pytest.raises((ValueError, CheckpointError), match=match):
        deploy(argv)
