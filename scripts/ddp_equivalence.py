"""Learning equivalence of data-parallel training: 2 ranks x 512 envs against 1 rank x 1024 envs,
the upper recipe, the same iterations, training seeds 0-2 (docs/performance.md).

The runs (one core per rank, so a 2-rank run uses both cores of this machine):

    C="stage=upper experiment=upper_recipe env.num_envs=1024 iterations=150 save_every=50"
    python -m locomanip.train $C seed=<s> run_dir=<runs>/r1_s<s>
    torchrun --standalone --nproc_per_node=2 -m locomanip.train $C seed=<s> run_dir=<runs>/r2_s<s>

then ``python scripts/ddp_equivalence.py <runs>`` evaluates each last checkpoint on the 1000
held-out goals (``locomanip.eval``, goal seed 12345), writes docs/data/ddp_equivalence.json
(curves every 5 iterations, evals, wall times) and docs/figures/ddp_equivalence.png. The
agreement rule: the two configurations' Student-t 95 % intervals over seeds overlap, for the
final held-out errors and for the training curves at every 25th iteration.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {"r1": "1 rank x 1024 envs", "r2": "2 ranks x 512 envs"}
SEEDS = (0, 1, 2)
CURVE_KEYS = ("reward_mean", "position_error_m", "orientation_error_rad")


def _eval(run: Path, out: Path) -> dict:
    if not (out / "eval.json").is_file():
        subprocess.run([sys.executable, "-m", "locomanip.eval", "stage=upper", f"checkpoint={run}", f"run_dir={out}",
                        "logger.rerun.enabled=false"], check=True, cwd=ROOT)  # fmt: skip
        (out / "eval.rrd").unlink(missing_ok=True)
    return json.loads((out / "eval.json").read_text())


def main(argv: list[str]) -> None:
    sys.path.insert(0, str(ROOT))
    from locomanip.benchmark.stats import summarise
    from locomanip.log.metrics import read_metrics

    runs = Path(argv[0])
    data = ROOT / "docs" / "data" / "ddp_equivalence"
    res: dict = {"command": __doc__.split("then")[0].strip(), "configs": {}}
    for c, label in CONFIGS.items():
        cfg: dict = {"label": label, "seeds": {}}
        for s in SEEDS:
            rows = read_metrics(runs / f"{c}_s{s}" / "metrics.jsonl")
            ev = _eval(runs / f"{c}_s{s}", data / f"{c}_s{s}")
            cfg["seeds"][s] = {
                "curve": {k: [r.get(k) for r in rows[::5]] for k in ("iteration", "env_steps", *CURVE_KEYS)},
                "eval": {k: ev[k] for k in ("position_error_m", "orientation_error_rad", "iteration", "trained_env_steps")},
                "eval_worst_hand_position_m": max(ev["left"]["position_error_m"], ev["right"]["position_error_m"]),
                "train_wall_s": sum(r["collect_s"] + r["update_s"] + r.get("sync_s", 0.0) for r in rows),
                "schedule_phase": rows[-1].get("schedule_phase"),
            }  # fmt: skip
        for k in ("position_error_m", "orientation_error_rad"):
            cfg[k] = summarise([cfg["seeds"][s]["eval"][k] for s in SEEDS])
        cfg["train_wall_s"] = summarise([cfg["seeds"][s]["train_wall_s"] for s in SEEDS])
        res["configs"][c] = cfg

    def overlap(a, b):
        return a["ci95"][0] <= b["ci95"][1] and b["ci95"][0] <= a["ci95"][1]

    r1, r2 = res["configs"]["r1"], res["configs"]["r2"]
    checks = {k: overlap(r1[k], r2[k]) for k in ("position_error_m", "orientation_error_rad")}
    n_points = len(r1["seeds"][0]["curve"]["iteration"])
    for k in CURVE_KEYS:
        for i in range(0, n_points, 5):  # every 25th iteration
            vals = [[cfg["seeds"][s]["curve"][k][i] for s in SEEDS] for cfg in (r1, r2)]
            if any(v is None for v in vals[0] + vals[1]):
                continue
            checks[f"{k}@{r1['seeds'][0]['curve']['iteration'][i]}"] = overlap(summarise(vals[0]), summarise(vals[1]))
    res["agree"] = checks
    res["all_agree"] = all(checks.values())
    (ROOT / "docs" / "data" / "ddp_equivalence.json").write_text(json.dumps(res, indent=1))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    for ax, k in zip(axes, CURVE_KEYS, strict=True):
        for c, color in (("r1", "tab:blue"), ("r2", "tab:orange")):
            for s in SEEDS:
                cur = res["configs"][c]["seeds"][s]["curve"]
                ax.plot([x / 1e6 for x in cur["env_steps"]], cur[k], color=color, alpha=0.8,
                        label=CONFIGS[c] if s == 0 else None)  # fmt: skip
        ax.set_xlabel("env steps [M]")
        ax.set_title(k.replace("_", " "))
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.suptitle("upper recipe, 1024 envs in total, training seeds 0-2: one rank against two")
    fig.tight_layout()
    fig.savefig(ROOT / "docs" / "figures" / "ddp_equivalence.png", dpi=110)
    for c, cfg in res["configs"].items():
        p, o = cfg["position_error_m"], cfg["orientation_error_rad"]
        print(f"{cfg['label']}: position {p['mean']:.4f} [{p['ci95'][0]:.4f}, {p['ci95'][1]:.4f}] m, orientation "
              f"{o['mean']:.4f} [{o['ci95'][0]:.4f}, {o['ci95'][1]:.4f}] rad, per seed "
              + ", ".join(f"{cfg['seeds'][s]['eval']['position_error_m']:.4f}" for s in SEEDS)
              + f"; training wall {cfg['train_wall_s']['mean']:.0f} s")  # fmt: skip
    print(f"agree: {sum(checks.values())} of {len(checks)} checks; all: {res['all_agree']}")


if __name__ == "__main__":
    main(sys.argv[1:])
