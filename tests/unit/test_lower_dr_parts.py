"""``scripts/lower_dr_parts.py`` turns on one part of Table III at a time: the part asked for
keeps its ranges, every other part is at its nominal value, and a base push (which *sets* the
xy velocity) is removed, not drawn as a zero-velocity stop."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))


def _cfg():
    from locomanip.factory import compose, to_typed

    return to_typed(compose(["stage=lower"]))


def test_each_row_leaves_its_part_drawn_and_the_others_nominal():
    import lower_dr_parts as L

    table = _cfg().stage.randomization
    for row in ("friction", "masses", "hand_pushes", "base_pushes"):
        cfg = _cfg()
        L.configure(cfg, row)
        r = cfg.stage.randomization
        assert r.enabled and not r.start_only
        for part, fields in L.NEUTRAL.items():
            for name, nominal in fields.items():
                want = getattr(table, name) if part == row else nominal
                assert tuple(getattr(r, name)) == tuple(want), (row, name)
    cfg = _cfg()
    L.configure(cfg, "base_pushes")
    assert tuple(cfg.stage.randomization.hand_force_n) == (0.0, 0.0)
    L.configure(cfg := _cfg(), "hand_pushes")
    assert min(cfg.stage.randomization.push_interval_s) > 1e6  # never due in a 20 s episode
    L.configure(cfg := _cfg(), "nominal")
    assert cfg.stage.randomization.start_only
    L.configure(cfg := _cfg(), "all")
    assert not cfg.stage.randomization.start_only and cfg.stage.randomization.hand_force_n == table.hand_force_n
