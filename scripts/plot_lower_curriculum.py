"""The paper's lower-body ablation figure ("curriculum reward" over iterations) redrawn from
runs' metrics.jsonl, over env steps: the mean f_max of the force curriculum (the quantity the
curriculum rewards), the share of command cycles meeting C, and what the paper says the
curriculum protects, locomotion (episode length, velocity-tracking reward, falls), per run.

    python scripts/plot_lower_curriculum.py out.png runs/lower/<run> [runs/lower/<run> ...] [from_steps=N]

Each run is labelled by its folder name and its ablation (from config.yaml); ``from_steps``
starts the x axis there (a branch's common start).
"""

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


PANELS = (("force/f_max_mean_n", "mean f_max [N]"), ("curriculum/share_all", "cycles meeting C"),
          ("episode_length_mean", "episode length [steps]"), ("reward/track_lin_vel_xy", "lin track [1/s]"),
          ("termination/fell", "falls / iteration"))  # fmt: skip


def series(run: Path, from_steps: int = 0):
    rows = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines() if x.strip()]
    rows = [r for r in rows if r["env_steps"] >= from_steps]
    steps = [r["env_steps"] / 1e6 for r in rows]
    return steps, {k: [r.get(k, float("nan")) for r in rows] for k, _ in PANELS}


def ablation(run: Path) -> str:
    cfg = run / "config.yaml"
    for line in cfg.read_text().splitlines() if cfg.exists() else []:
        if line.startswith("ablation:"):
            return line.split(":", 1)[1].strip()
    return "?"


def main(out: str, runs: list[str]) -> None:
    from_steps = 0
    for a in [a for a in runs if a.startswith("from_steps=")]:
        from_steps = int(a.split("=", 1)[1])
        runs.remove(a)
    fig, ax = plt.subplots(len(PANELS), 1, figsize=(7, 2 * len(PANELS)), sharex=True)
    for r in map(Path, runs):
        steps, ys = series(r, from_steps)
        label = f"{r.name} ({ablation(r)})"
        for a, (k, _) in zip(ax, PANELS):
            a.plot(steps, ys[k], label=label, lw=1)
    for a, (_, name) in zip(ax, PANELS):
        a.set_ylabel(name, fontsize=8)
    ax[0].axhline(50, color="gray", ls=":")
    ax[-1].set_xlabel("env steps [M]")
    ax[0].legend(fontsize=8)
    fig.suptitle("force curriculum (paper: lower-body ablation)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
