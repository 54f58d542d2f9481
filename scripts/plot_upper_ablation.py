"""Figure in the style of the paper's upper-body ablation figure: left-hand position and
orientation errors during training for the four groups, from the runs' metrics.jsonl.

    python scripts/plot_upper_ablation.py out=docs/figures/upper_ablation.png [max_steps=N] <run dir>[::label] ...

Each run folder's ablation name (from its config.yaml) labels its curves unless ``::label``
gives another.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import yaml

from locomanip.log.metrics import read_metrics

LABELS = {"none": "optimal σ", "optimal_sigma": "optimal σ", "poor_sigma": "poor σ", "wo_pose": "w/o pose", "wo_joint": "w/o joint"}


def smooth(y: np.ndarray, k: int = 5) -> np.ndarray:
    if len(y) < k:
        return y
    return np.convolve(np.pad(y, (k // 2, k - 1 - k // 2), mode="edge"), np.ones(k) / k, mode="valid")


def main(argv: list[str]) -> None:
    out = Path("docs/figures/upper_ablation.png")
    runs = []
    max_steps = None  # cut every curve at this many env steps (a common budget)
    for a in argv:
        if a.startswith("out="):
            out = Path(a[4:])
        elif a.startswith("max_steps="):
            max_steps = int(float(a[10:]))
        else:
            path, _, label = a.partition("::")
            runs.append((Path(path), label or None))
    if not runs:
        raise SystemExit(__doc__)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    styles = ["-", "--", ":", "-."]  # identical curves stay visible on top of each other
    for i, (run, label) in enumerate(runs):
        ablation = yaml.safe_load((run / "config.yaml").read_text())["ablation"]
        rows = read_metrics(run / "metrics.jsonl")
        if max_steps is not None:
            rows = [r for r in rows if r["env_steps"] <= max_steps]
        steps = np.array([r["env_steps"] for r in rows]) / 1e6
        for ax, key in zip(axes, ("left_position_error_m", "left_orientation_error_rad")):
            y = np.array([r[key] for r in rows], dtype=float)
            ax.plot(steps, smooth(y), styles[i % len(styles)], lw=2.2 - 0.4 * (i % 4),
                    label=label or LABELS.get(ablation, ablation))
    axes[0].set_ylabel("left hand position error [m]")
    axes[1].set_ylabel("left hand orientation error [rad]")
    for ax in axes:
        ax.set_xlabel("env steps [millions]")
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1:])
