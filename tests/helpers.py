from pathlib import Path

from locomanip.factory import compose, to_typed
from locomanip.log.metrics import read_metrics

REPO = Path(__file__).resolve().parents[1]


def load_script(name: str):
    """``scripts/<name>.py`` imported as a module (the scripts are not a package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


TIMING_KEYS = {"env_steps_per_s", "collect_env_steps_per_s", "collect_s", "update_s"}


_SMOKE_LOWER: list[str] = []


def smoke_lower_policy() -> str:
    """A tiny lower-stage policy (trained once per test session in smoke mode): the frozen
    lower policy of the delta stage's tests (``pretrained:lower`` is shipped, but a tiny one keeps them fast)."""
    if not _SMOKE_LOWER:
        import tempfile

        from locomanip.factory import train

        run = Path(tempfile.mkdtemp(prefix="smoke_lower_"))
        cfg = to_typed(compose(["stage=lower", "smoke=true", "logger.wandb.mode=disabled"]))
        cfg.run_dir = str(run)
        train(cfg)
        _SMOKE_LOWER.append(str(run))
    return _SMOKE_LOWER[0]


def stage_overrides(stage: str) -> list[str]:
    """What a stage needs to build in tests (the delta stage: a frozen lower policy)."""
    return [f"stage.lower_policy={smoke_lower_policy()}"] if stage == "delta" else []


def smoke_cfg(tmp_path, *overrides, stage="whole_body"):
    cfg = to_typed(
        compose([f"stage={stage}", "smoke=true", "logger.wandb.mode=disabled", *stage_overrides(stage), *overrides])
    )
    cfg.run_dir = str(tmp_path)
    return cfg


def metrics_without_timing(run_dir):
    return [{k: v for k, v in r.items() if k not in TIMING_KEYS} for r in read_metrics(run_dir / "metrics.jsonl")]
