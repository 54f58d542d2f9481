"""Guard of the scenario objects: on the shipped policies, seed 0 (the nominal model) reproduces
the JSON that the runners before them wrote (commit 32d668c, ``tests/data/golden/``), number for
number. Every key the old runner wrote must be there with the same value; new keys may be added.
The delta is pinned to the version those files were written with (iteration 979, archived since
``pretrained:delta`` moved on), so the guard reads the scenario code, not a newer policy."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from locomanip import scenario

pytestmark = pytest.mark.smoke
GOLDEN = Path(__file__).resolve().parents[1] / "data" / "golden"
GOLDEN_DELTA = "pretrained:delta@886c8a74"  # locomanip/pretrained/archive/delta@886c8a74.pt


def _same(old, new, path=""):
    if isinstance(old, dict):
        for k, v in old.items():
            assert k in new, f"{path}{k} missing"
            _same(v, new[k], f"{path}{k}.")
    else:
        assert new == old, f"{path}: {new!r} != {old!r}"


@pytest.mark.parametrize(("name", "args"), [("walk", ["duration_s=5"]), ("cart_push", ["grip=weld", "duration_s=9"])])
def test_seed_0_reproduces_the_old_runners_json(tmp_path, name, args):
    r = scenario.main([name, *args, f"delta={GOLDEN_DELTA}", f"out={tmp_path}"])
    _same(json.loads((GOLDEN / f"{name}_seed0.json").read_text()), json.loads(json.dumps(r)))
