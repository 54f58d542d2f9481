"""scripts/dds_robustness.py walks the shipped lower beside the upper it was trained with."""

import importlib.util
from pathlib import Path

from locomanip.rl import checkpoint as ckpt_io

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "dds_robustness.py"


def _script():
    spec = importlib.util.spec_from_file_location("dds_robustness", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_latency_sweep_runs_the_lower_beside_its_own_upper_not_the_newest():
    refs = _script().chain_refs()
    assert refs["lower"] == "pretrained:lower"
    upper = ckpt_io.policy_sha256(ckpt_io.resolve(refs["upper"]))
    assert upper.startswith("aa1cbfa1"), refs  # the upper pretrained:lower was trained and benchmarked beside
    assert upper != ckpt_io.policy_sha256(ckpt_io.PRETRAINED_DIR / "upper.pt")  # a newer upper ships
