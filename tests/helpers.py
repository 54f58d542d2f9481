from locomanip.config import compose, to_typed
from locomanip.log.metrics import read_metrics

TIMING_KEYS = {"env_steps_per_s", "collect_env_steps_per_s", "collect_s", "update_s"}


def smoke_cfg(tmp_path, *overrides, stage="whole_body"):
    cfg = to_typed(
        compose([f"stage={stage}", "smoke=true", "logger.wandb.mode=disabled", *overrides])
    )
    cfg.run_dir = str(tmp_path)
    return cfg


def metrics_without_timing(run_dir):
    return [{k: v for k, v in r.items() if k not in TIMING_KEYS} for r in read_metrics(run_dir / "metrics.jsonl")]
