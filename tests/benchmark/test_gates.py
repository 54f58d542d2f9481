"""Opt-in (``pytest -m benchmark``): the quick tier on the shipped policies, every gate asserted
at the unfavourable end of its interval. Not part of CI: it runs the whole quick tier."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.benchmark


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    from locomanip.benchmark.run import main

    return main(["tier=quick", f"out={tmp_path_factory.mktemp('benchmark')}"])


def test_every_gate_holds(quick):
    failing = {k: (r["mean"], r["ci95"], r["gate"]) for k, r in quick["measures"].items() if r["pass"] is False}
    assert not failing, f"{len(failing)} gates fail: {failing}"
