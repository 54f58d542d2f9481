"""Evaluate a trained policy with its stage's own evaluation.

    python -m locomanip.eval stage=<name> checkpoint=<run dir | .pt | pretrained:<name>> [eval.*=...]

The stage's file defines ``evaluate(cfg, ckpt, run_dir) -> dict`` and ``summary(result) -> str``
(``stage=upper``: errors on the fixed held-out goal set; ``stage=lower``: the command grid).
Writes ``eval.json`` (plus the stage's Rerun trace) into ``runs/eval/<time>_<stage>/`` or
``run_dir=``; the last printed line is ``run dir: <path>``.
"""

from __future__ import annotations

import copy
import json
import sys
import time
from pathlib import Path

from omegaconf import OmegaConf

from locomanip.config import compose, to_typed
from locomanip.config.schema import Config, PPOConfig, stage_schemas
from locomanip.log.run_dir import output_dir
from locomanip.rl import checkpoint as ckpt_io


def config_from_checkpoint(ckpt: dict, base: Config) -> Config:
    """The training run's stage and algo config (so observations and networks match), with
    this command's env, eval and logger settings."""
    from locomanip.stages import upgrade_config

    saved = OmegaConf.create(ckpt["config_yaml"])
    name = saved.stage.name
    stage = upgrade_config(name, OmegaConf.to_container(saved.stage))  # older layouts too
    cfg = copy.deepcopy(base)
    cfg.stage = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(stage_schemas()[name]), stage))
    cfg.algo = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(PPOConfig), saved.algo))
    return cfg


def main(argv: list[str] | None = None) -> dict:
    overrides = sys.argv[1:] if argv is None else argv
    base = to_typed(compose(overrides))
    from locomanip.stages import STAGES, evaluator, stage_module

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
    cfg = config_from_checkpoint(ckpt, base)
    run_dir = output_dir(base.run_dir, Path("runs") / "eval", "{stamp}_" + cfg.stage.name)
    t0 = time.perf_counter()
    result = evaluate(cfg, ckpt, run_dir)
    result.update({"checkpoint": ckpt["path"], "ablation": ckpt.get("ablation"), "iteration": ckpt["iteration"],
                   "trained_env_steps": ckpt["env_steps"], "schedule_phase": ckpt_io.schedule_phase(ckpt),
                   "eval_wall_s": time.perf_counter() - t0})  # fmt: skip
    (run_dir / "eval.json").write_text(json.dumps(result, indent=2))
    print(stage_module(cfg.stage.name).summary(result))
    print(f"run dir: {run_dir}")
    return result


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.eval")
