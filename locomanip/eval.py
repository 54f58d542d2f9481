"""Evaluate a trained policy with its stage's own evaluation.

    python -m locomanip.eval stage=<name> checkpoint=<run dir | .pt | pretrained:<name>> [eval.*=...]

The stage's file defines ``evaluate(cfg, ckpt, run_dir, factory) -> dict`` (``factory``: ``locomanip.factory``, which builds its envs) and ``summary(result) -> str``
(``stage=upper``: errors on the fixed held-out goal set; ``stage=lower``: the command grid).
Writes ``eval.json`` (plus the stage's Rerun trace) into ``runs/eval/<time>_<stage>/`` or
``run_dir=``; the last printed line is ``run dir: <path>``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from locomanip import factory
from locomanip.factory import compose, to_typed
from locomanip.log.run_dir import output_dir
from locomanip.rl import checkpoint as ckpt_io
from locomanip.rl.checkpoint import config_from_checkpoint
from locomanip.stages import STAGES, evaluator, stage_module


def main(argv: list[str] | None = None) -> dict:
    overrides = sys.argv[1:] if argv is None else argv
    base = to_typed(compose(overrides))

    evaluate = evaluator(base.stage.name)
    if evaluate is None:
        allowed = [s for s in STAGES if evaluator(s) is not None]
        raise ValueError(f"eval: stage={base.stage.name!r} has no evaluation; allowed: {allowed}")
    if not base.checkpoint:
        raise SystemExit("eval: checkpoint=<run dir | .pt | pretrained:upper> is required")
    ckpt = ckpt_io.load(base.checkpoint)
    if ckpt["stage"] != base.stage.name:
        raise ckpt_io.CheckpointError(
            f"checkpoint {ckpt['path']!r} is of stage {ckpt['stage']!r}, not stage={base.stage.name!r}"
        )
    # the stage is the checkpoint's; keys the command line names on it go on top
    stage_overrides = [o.split(".", 1)[1] for o in overrides if o.startswith("stage.")]
    cfg = config_from_checkpoint(ckpt, base, stage_overrides)
    run_dir = output_dir(base.run_dir, Path("runs") / "eval", "{stamp}_" + cfg.stage.name)
    t0 = time.perf_counter()
    result = evaluate(cfg, ckpt, run_dir, factory)
    result.update({"checkpoint": ckpt["path"], "ablation": ckpt.get("ablation"), "iteration": ckpt["iteration"],
                   "trained_env_steps": ckpt["env_steps"], "schedule_phase": ckpt_io.schedule_phase(ckpt),
                   "stage_overrides": stage_overrides, "eval_wall_s": time.perf_counter() - t0})  # fmt: skip
    (run_dir / "eval.json").write_text(json.dumps(result, indent=2))
    print(stage_module(cfg.stage.name).summary(result))
    print(f"run dir: {run_dir}")
    return result


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.eval")
