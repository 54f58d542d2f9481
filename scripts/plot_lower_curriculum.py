"""The paper's lower-body ablation figure ("curriculum reward" over iterations) redrawn from
runs' metrics.jsonl: the mean f_max of the force curriculum (the quantity the curriculum
rewards) and the share of command cycles meeting C, per run.

    python scripts/plot_lower_curriculum.py out.png runs/lower/<run> [runs/lower/<run> ...]

Each run is labelled by its folder name and its ablation (from config.yaml).
"""

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def series(run: Path):
    rows = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines() if x.strip()]
    it = [r["iteration"] for r in rows]
    return it, [r.get("force/f_max_mean_n", 0.0) for r in rows], [r.get("curriculum/share_all", 0.0) for r in rows]


def ablation(run: Path) -> str:
    cfg = run / "config.yaml"
    for line in cfg.read_text().splitlines() if cfg.exists() else []:
        if line.startswith("ablation:"):
            return line.split(":", 1)[1].strip()
    return "?"


def main(out: str, runs: list[str]) -> None:
    fig, ax = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for r in map(Path, runs):
        it, fmax, share = series(r)
        label = f"{r.name} ({ablation(r)})"
        ax[0].plot(it, fmax, label=label)
        ax[1].plot(it, share, label=label)
    ax[0].set_ylabel("mean f_max [N]")
    ax[0].axhline(50, color="gray", ls=":")
    ax[1].set_ylabel("cycles meeting C")
    ax[1].set_xlabel("iteration")
    ax[0].legend(fontsize=8)
    fig.suptitle("force curriculum (paper: lower-body ablation)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
