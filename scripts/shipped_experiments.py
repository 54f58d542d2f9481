"""One flat experiment file per shipped policy, from its source run's resolved config.

    python scripts/shipped_experiments.py      # writes conf/experiment/<name>.yaml

``python -m locomanip.train stage=<stage> experiment=<name>`` then trains with every value
the shipped policy's last run used (its stage, env and algo), in one file, no inheritance.
A lineage that branched used other values before its last branch: the manifest's
``source_run`` and docs/runs.md name the runs; ``tests/unit/test_experiments.py`` checks that the
files match the source runs value for value.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "conf" / "experiment"
KEEP = ("stage", "env", "algo", "ablation", "seed", "iterations", "save_every", "milestone_every")  # the recipe, not the run's bookkeeping


def flat(run_config: dict) -> dict:
    return {k: run_config[k] for k in KEEP if k in run_config}


def main() -> None:
    manifest = json.loads((ROOT / "locomanip" / "pretrained" / "manifest.json").read_text())
    OUT.mkdir(parents=True, exist_ok=True)
    for name, p in manifest["policies"].items():
        cfg = yaml.safe_load((ROOT / p.get("source_config", p["experiment"])).read_text())
        head = (f"# @package _global_\n# pretrained:{name}: the resolved config of its source run {p['source_run']} "
                f"(iteration {p['iteration']}, {p['env_steps']:,} env steps),\n# written by scripts/shipped_experiments.py. "
                f"Train with: python -m locomanip.train stage={p['stage']} experiment={name}\n")  # fmt: skip
        (OUT / f"{name}.yaml").write_text(head + yaml.safe_dump(flat(cfg), sort_keys=False))
        print(f"wrote {OUT / name}.yaml")


if __name__ == "__main__":
    sys.exit(main())
