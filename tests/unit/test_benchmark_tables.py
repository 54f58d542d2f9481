"""The README's and docs/results.md's benchmark tables are generated from the committed
full-tier benchmark.json: a number typed by hand, or a stale table, fails here."""

from __future__ import annotations

import json

import pytest

from locomanip.benchmark import stats, tables


def _row(values, gate, unit="m", policy="pretrained:delta"):
    r = stats.summarise(values)
    r.update({"unit": unit, "paper": None, "gate": gate, "policy": policy, "sha256": "0" * 64})
    r["pass"], r["margin"] = stats.passes(gate, r), stats.margin(gate, r)
    return r


def test_render_replaces_only_the_marked_block():
    text = "a\n<!-- benchmark:headline -->\nold\n<!-- /benchmark:headline -->\nb\n"
    out = tables.render(text, "headline", "new\nrows")
    assert out == "a\n<!-- benchmark:headline -->\nnew\nrows\n<!-- /benchmark:headline -->\nb\n"
    with pytest.raises(ValueError, match="benchmark:policies"):
        tables.render(text, "policies", "x")


def test_headline_table_shows_interval_gate_and_verdict():
    result = {"tier": "full", "seeds": list(range(1, 11)),
              "measures": {"walk_oscillation_worst_m": _row([0.014, 0.016, 0.015], {"op": "<=", "value": 0.015})}}
    md = tables.headline_table(result)
    assert "| `walk_oscillation_worst_m` | 1.5 | [" in md and "≤ 1.5" in md and "**no**" in md


@pytest.mark.skipif(not tables.FULL.is_file(), reason="no committed full-tier benchmark yet")
def test_committed_tables_match_the_committed_benchmark():
    result = json.loads(tables.FULL.read_text())
    manifest = json.loads(tables.MANIFEST.read_text())
    for path in tables.TABLES:
        assert (tables.ROOT / path).read_text() == tables.rendered(path, result, manifest), (
            f"{path} is stale: run python -m locomanip.benchmark.tables")


@pytest.mark.skipif(not tables.FULL.is_file(), reason="no committed full-tier benchmark yet")
def test_manifest_names_each_policys_benchmark_rows():
    from locomanip.ship import benchmark_rows

    manifest = json.loads(tables.MANIFEST.read_text())
    result = json.loads(tables.FULL.read_text())
    for name, entry in manifest["policies"].items():
        assert entry["benchmark"] == benchmark_rows(entry["sha256"])
        for row in entry["benchmark"]["rows"]:
            assert result["measures"][row]["sha256"] == entry["sha256"]
    assert "walk_oscillation_worst_m" in manifest["policies"]["delta"]["benchmark"]["rows"]
