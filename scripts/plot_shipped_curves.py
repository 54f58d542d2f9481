"""The learning curves of the shipped policies, over env steps, from their committed lineages
(the manifest's ``source_run``, read through ``parent:`` links), with each policy's env steps,
iterations and training time up to its shipped iteration.

    python scripts/plot_shipped_curves.py docs/figures/shipped_learning_curves.png [table.json]

Training time is the sum of each iteration's ``collect_s + update_s`` (the lineage's own time,
not the wall clock between its first and last line, which includes pauses between resumes).
Curves are smoothed over 50 iterations; the vertical line is the shipped iteration.
"""

import json
import sys
from pathlib import Path

import matplotlib
import numpy as np
import yaml

matplotlib.use("Agg")
import matplotlib.pyplot as plt

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from locomanip.log.metrics import read_lineage

# what each policy's training curve shows: (metrics key, axis label, scale). Unweighted
# quantities where a lineage changed reward weights on the way (the lower's tracking weights, the
# delta's v_z term); the delta's hand-height term kept its weight along the lineage.
PANELS = {
    "upper": (("position_error_m", "hand position error [cm]", 100.0),
              ("orientation_error_rad", "hand orientation error [rad]", 1.0)),
    "upper_precise": (("position_error_m", "hand position error [cm]", 100.0),
                      ("orientation_error_rad", "hand orientation error [rad]", 1.0)),
    "lower": (("episode_length_mean", "episode length [steps]", 1.0),
              ("force/f_max_mean_n", "curriculum f_max [N]", 1.0)),
    "lower_squat": (("episode_length_mean", "episode length [steps]", 1.0),
                    ("reward/track_base_height", "torso-height reward [1/s]", 1.0)),
    "delta": (("reward/hand_height", "hand-height reward [1/s]", 1.0),
              ("episode_length_mean", "episode length [steps]", 1.0)),
}  # fmt: skip


def smooth(x: np.ndarray, n: int = 50) -> np.ndarray:
    if len(x) < n:
        return x
    kernel = np.ones(n) / n
    head = np.array([x[: i + 1].mean() for i in range(n - 1)])
    return np.concatenate([head, np.convolve(x, kernel, mode="valid")])


def lineage(source_run: str, iteration: int) -> list[dict]:
    rows = [r for r in read_lineage(REPO / source_run) if r["iteration"] <= iteration]
    if not rows or rows[-1]["iteration"] != iteration:
        raise SystemExit(f"{source_run}: its log does not reach the shipped iteration {iteration}")
    return rows


def summary(name: str, entry: dict, rows: list[dict]) -> dict:
    train_s = float(sum(r.get("collect_s", 0.0) + r.get("update_s", 0.0) for r in rows))
    config = yaml.safe_load((REPO / entry["source_run"] / "config.yaml").read_text())
    return {"policy": name, "run": entry["source_run"], "iteration": entry["iteration"],
            "env_steps": int(rows[-1]["env_steps"]), "training_h": round(train_s / 3600, 2),
            "mean_env_steps_per_s": round(rows[-1]["env_steps"] / train_s),
            # a fine-tune's steps and hours are its own, on top of the policy it started from
            "init_from": config.get("init_from")}  # fmt: skip


def main(out: str, table: str | None = None) -> None:
    manifest = json.loads((REPO / "locomanip/pretrained/manifest.json").read_text())["policies"]
    names = sorted(manifest, key=lambda n: ("upper", "lower", "delta").index(manifest[n]["stage"]))
    fig, axes = plt.subplots(2, len(names), figsize=(3.4 * len(names), 5.6), squeeze=False)
    rows_out = []
    for col, name in enumerate(names):
        entry = manifest[name]
        rows = lineage(entry["source_run"], entry["iteration"])
        rows_out.append(summary(name, entry, rows))
        steps = np.array([r["env_steps"] for r in rows]) / 1e6
        for row, (key, label, scale) in enumerate(PANELS[name]):
            ax = axes[row][col]
            y = np.array([r.get(key, np.nan) for r in rows], dtype=float) * scale
            ok = np.isfinite(y)
            ax.plot(steps[ok], smooth(y[ok]), lw=1)
            ax.axvline(steps[-1], color="k", lw=0.6, ls="--")
            ax.set_ylabel(label, fontsize=8)
            ax.tick_params(labelsize=7)
            if row == 0:
                start = f" from {rows_out[-1]['init_from']}" if rows_out[-1]["init_from"] else ""
                ax.set_title(f"{name}\n{rows_out[-1]['env_steps'] / 1e6:.1f} M steps, "
                             f"{rows_out[-1]['training_h']:.1f} h{start}", fontsize=8)  # fmt: skip
            else:
                ax.set_xlabel("env steps [M]", fontsize=8)
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    text = json.dumps(rows_out, indent=1)
    if table:
        Path(table).write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        raise SystemExit(__doc__)
    main(*sys.argv[1:])
