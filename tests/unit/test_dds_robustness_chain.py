"""scripts/dds_robustness.py walks the shipped lower beside the upper it was trained with."""

from locomanip.rl import checkpoint as ckpt_io
from tests.helpers import load_script


def test_the_latency_sweep_runs_the_lower_beside_its_own_upper_not_the_newest():
    refs = load_script("dds_robustness").chain_refs()
    assert refs["lower"] == "pretrained:lower"
    upper = ckpt_io.policy_sha256(ckpt_io.resolve(refs["upper"]))
    assert upper.startswith("aa1cbfa1"), refs  # the upper pretrained:lower was trained and benchmarked beside
    assert upper != ckpt_io.policy_sha256(ckpt_io.PRETRAINED_DIR / "upper.pt")  # a newer upper ships
