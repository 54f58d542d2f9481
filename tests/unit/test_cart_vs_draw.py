"""``scripts/cart_vs_draw.py``: a cart measure per seed beside the cart each seed draws."""

import json

import numpy as np
import pytest

from locomanip.robot.cart import draw
from tests.helpers import load_script


def _script():
    return load_script("cart_vs_draw")


def test_each_seed_is_listed_with_its_draw_and_the_correlations_are_numpys(tmp_path, capsys):
    seeds = [1001, 1002, 1003, 1004]
    values = [0.1, -1.5, -2.0, -0.4]
    data = {"candidates": {"a": {"seeds": seeds, "measures": {"cart_pull_displacement_10s_m": {"values": values}}}}}
    path = tmp_path / "selection.json"
    path.write_text(json.dumps(data))
    _script().main([str(path)])
    out = capsys.readouterr().out.splitlines()
    assert len([line for line in out if line.strip().startswith("seed ")]) == 4
    mass, res = np.asarray([draw(s) for s in seeds]).T
    assert f"seed 1002: -1.50  mass {mass[1]:.1f} kg  resistance {res[1]:.1f} N" in out[2]
    assert out[-1].strip() == (f"correlation with mass {np.corrcoef(values, mass)[0, 1]:+.2f}, "
                               f"with resistance {np.corrcoef(values, res)[0, 1]:+.2f} (4 seeds)")  # fmt: skip


def test_an_unknown_measure_is_refused_by_name(tmp_path):
    path = tmp_path / "b.json"
    path.write_text('{"seeds": [1], "measures": {"cart_pull_displacement_10s_m": {"values": [0.0]}}}')
    with pytest.raises(SystemExit, match="measure='walk_speed_mps': not in"):
        _script().main([str(path), "measure=walk_speed_mps"])
