"""Table IV over training seeds: each group's runs at one common budget (800 iterations x 512 envs
x 24 steps = 9,842,688 env steps, last checkpoint, no selection), evaluated on the fixed held-out
goal set (1000 goals, eval.seed 12345), reported as mean and Student-t 95 % interval over seeds.

    python scripts/table4_seeds.py            # evaluates what is missing, prints the table
    python scripts/table4_seeds.py --no-eval  # only the table from the eval.json files there

Seed 0 of optimal sigma is the recipe run's milestone ``iter_000800.pt`` (the recipe is optimal
sigma; its anneal starts at 1100); every other run is
``python -m locomanip.train stage=upper experiment=upper_recipe iterations=800 ablation=<group> seed=<s>
run_dir=runs/upper/table4_<group>[_s<s>]`` (optimal sigma: ablation=none), kept as its stripped
``policy.pt`` once finished. Each eval lands in
``docs/data/upper_v2/table4_seeds/<group>_s<seed>/eval.json``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data" / "upper_v2" / "table4_seeds"
GROUPS = ("optimal_sigma", "poor_sigma", "wo_pose", "wo_joint")
PAPER = {"optimal_sigma": (0.03, 0.11), "poor_sigma": (0.17, 1.32), "wo_pose": (0.04, 0.21), "wo_joint": (0.05, 0.11)}
SEEDS = (0, 1, 2)
ITERATION = 800


def checkpoint(group: str, seed: int) -> Path:
    if group == "optimal_sigma" and seed == 0:
        return ROOT / "runs" / "upper" / "recipe" / "checkpoints" / f"iter_{ITERATION:06d}.pt"
    run = ROOT / "runs" / "upper" / (f"table4_{group}" if seed == 0 else f"table4_{group}_s{seed}")
    # a finished run keeps its stripped policy.pt (python -m locomanip.ship finish), one still
    # training its checkpoints/last.pt
    return run / "policy.pt" if (run / "policy.pt").is_file() else run / "checkpoints" / "last.pt"


def evaluate(group: str, seed: int) -> dict | None:
    out = DATA / f"{group}_s{seed}"
    if (out / "eval.json").is_file():
        return json.loads((out / "eval.json").read_text())
    ck = checkpoint(group, seed)
    if not ck.is_file():
        return None
    import torch

    if torch.load(ck, map_location="cpu", weights_only=True)["iteration"] + 1 != ITERATION:
        return None  # a run still training: not at the common budget yet
    subprocess.run([sys.executable, "-m", "locomanip.eval", "stage=upper", f"checkpoint={ck}", f"run_dir={out}"],
                   check=True, cwd=ROOT)  # fmt: skip
    (out / "eval.rrd").unlink(missing_ok=True)  # the trace is not needed for the table
    return json.loads((out / "eval.json").read_text())


def main(argv: list[str]) -> None:
    sys.path.insert(0, str(ROOT))
    from locomanip.benchmark.stats import summarise

    do_eval = "--no-eval" not in argv
    print("| group | seeds | env steps | position error [m], mean [95 % interval] | orientation error [rad], mean [95 % interval] "
          "| per seed [m / rad] | paper [m / rad] |")  # fmt: skip
    print("|---|---|---:|---|---|---|---:|")
    for g in GROUPS:
        evals = {}
        for s in SEEDS:
            r = evaluate(g, s) if do_eval else None
            if r is None and (DATA / f"{g}_s{s}" / "eval.json").is_file():
                r = json.loads((DATA / f"{g}_s{s}" / "eval.json").read_text())
            if r is not None:
                if r["iteration"] + 1 != ITERATION:
                    raise SystemExit(f"{g} seed {s}: iteration {r['iteration'] + 1}, not the common budget {ITERATION}")
                evals[s] = r
        if not evals:
            continue
        pos = summarise([r["position_error_m"] for r in evals.values()])
        ori = summarise([r["orientation_error_rad"] for r in evals.values()])
        steps = {r["trained_env_steps"] for r in evals.values()}
        per = ", ".join(f"{s}: {r['position_error_m']:.3f} / {r['orientation_error_rad']:.3f}" for s, r in evals.items())
        ci = lambda x: f"{x['mean']:.4f} [{x['ci95'][0]:.4f}, {x['ci95'][1]:.4f}]" if x["n"] > 1 else f"{x['mean']:.4f} (one seed)"  # noqa: E731
        print(f"| {g} | {', '.join(map(str, evals))} | {', '.join(f'{s:,}' for s in sorted(steps))} | {ci(pos)} | {ci(ori)} "
              f"| {per} | {PAPER[g][0]} / {PAPER[g][1]} |")  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:])
