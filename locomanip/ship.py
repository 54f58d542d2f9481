"""Ship a trained policy with the package: ``python -m locomanip.ship <run dir | .pt> [name]``.

Writes ``locomanip/pretrained/<name>.pt`` (default name: the stage), loadable anywhere a
checkpoint is taken as ``checkpoint=pretrained:<name>``. Only what inference and a frozen
downstream stage need is kept: weights with their normaliser statistics, observation layout,
config and provenance; optimiser, simulator and RNG states are dropped.
"""

from __future__ import annotations

import sys

from locomanip.rl import checkpoint as ckpt_io

KEEP = ("format", "stage", "ablation", "iteration", "env_steps", "obs_dims", "act_dim", "config_yaml", "run_dir",
        "schedule_phase", "curriculum_fmax_n")


def strip(ckpt: dict) -> dict:
    out = {k: ckpt.get(k) for k in KEEP}
    out["schedule_phase"] = ckpt_io.schedule_phase(ckpt)
    out["ppo"] = {"actor": ckpt["ppo"]["actor"], "critic": ckpt["ppo"]["critic"]}
    out["source_checkpoint"] = ckpt["path"]
    return out


def weights_sha256(ckpt: dict) -> str:
    """sha256 of what evaluating the loaded checkpoint ``ckpt`` reads (``strip`` without the
    path it came from): the same for a run's ``last.pt`` and the file shipped from it, whose
    file sha256s differ, so the benchmark reuses the run's rows for the shipped file."""
    kept = strip(ckpt)
    kept.pop("source_checkpoint")
    return ckpt_io.content_sha256(kept)


MANIFEST = ckpt_io.PRETRAINED_DIR / "manifest.json"
REPO = ckpt_io.PRETRAINED_DIR.parents[1]


def _repo_relative(path) -> str:
    from locomanip.log.run_dir import portable

    return portable(str(path), REPO)


def manifest_entry(name: str) -> dict:
    """What pins and explains one shipped policy: its file's sha256 (``sha256sum``), its
    content sha256 (the pin runs record), where it came from and the frozen policies it ran on."""
    import hashlib

    from omegaconf import OmegaConf

    path = ckpt_io.PRETRAINED_DIR / f"{name}.pt"
    ckpt = ckpt_io.load(f"pretrained:{name}")
    stage = OmegaConf.create(ckpt["config_yaml"]).stage
    frozen = {k: stage.get(k) for k in ckpt_io.FROZEN_KEYS if stage.get(k)}
    pins = dict(stage.get("frozen_sha256") or {})
    run = _repo_relative(ckpt.get("run_dir") or "")
    file_sha = hashlib.sha256(path.read_bytes()).hexdigest()
    return {
        "file": _repo_relative(path), "stage": ckpt["stage"],
        "sha256": file_sha, "content_sha256": ckpt_io.policy_sha256(path),
        "source_run": run, "source_checkpoint": ckpt.get("source_checkpoint"),
        "iteration": ckpt["iteration"], "env_steps": ckpt["env_steps"],
        # the flat experiment file of its recipe (scripts/shipped_experiments.py), else the run's resolved config
        "experiment": (f"conf/experiment/{name}.yaml" if (REPO / "conf" / "experiment" / f"{name}.yaml").is_file()
                       else f"{run}/config.yaml"),
        "source_config": f"{run}/config.yaml",
        "frozen_policies": {k: {"ref": ref, "content_sha256": pins.get(ref)} for k, ref in frozen.items()},
        "benchmark": benchmark_rows(file_sha),
    }


BENCHMARK = REPO / "docs" / "data" / "benchmark" / "full.json"


def benchmark_rows(file_sha256: str) -> dict | None:
    """The rows of the committed full-tier benchmark measured on this very file (matched by its
    sha256, so a re-shipped policy has none until the benchmark is run again)."""
    import json

    if not BENCHMARK.is_file():
        return None
    result = json.loads(BENCHMARK.read_text())
    rows = sorted(name for name, r in result["measures"].items() if r.get("sha256") == file_sha256)
    return {"file": _repo_relative(BENCHMARK), "tier": result["tier"], "seeds": result["seeds"], "rows": rows}


def write_manifest() -> dict:
    import json

    names = sorted(p.stem for p in ckpt_io.PRETRAINED_DIR.glob("*.pt"))
    archive = sorted(p.name for p in ckpt_io.ARCHIVE_DIR.glob("*.pt")) if ckpt_io.ARCHIVE_DIR.is_dir() else []
    out = {"about": "Each shipped policy, pinned: sha256 is the file's (sha256sum), content_sha256 the pin a run "
                    "records in stage.frozen_sha256 (pretrained:<name>@<first 8 hex> names it). A frozen policy's "
                    "content_sha256 is null where it was trained before pins were recorded.",
           "policies": {n: manifest_entry(n) for n in names}, "archive": archive}  # fmt: skip
    MANIFEST.write_text(json.dumps(out, indent=2) + "\n")
    return out


def finish(run: str, *, resumable: bool = False) -> list[str]:
    """Bring a run folder to the shape the repository keeps (``.gitignore`` lists it): its
    ``config.yaml``, its log compressed as ``metrics.jsonl.gz``, and one checkpoint: the
    stripped ``policy.pt`` (weights, normaliser, config, provenance; enough to evaluate it or
    freeze it under a later stage) or, with ``resumable``, ``checkpoints/last.pt`` whole and
    gzip-compressed (``last.pt.gz``), to continue it. Everything else (milestones, train.log, wandb, rerun, Hydra's files) goes.
    Refused while a training holds the folder. Returns what was removed."""
    import shutil
    from pathlib import Path

    from locomanip.log.metrics import compress
    from locomanip.log.run_dir import LOCK_FILE, RunFolderLock

    folder = Path(run)
    plain, packed = folder / "checkpoints" / "last.pt", folder / "checkpoints" / ckpt_io.RESUMABLE_GZ
    last = plain if plain.is_file() else packed  # a resume's plain last.pt is newer than the committed one
    if not (folder / "config.yaml").is_file() or not (last.is_file() or (folder / ckpt_io.FINISHED).is_file()):
        raise SystemExit(f"finish {run!r}: not a run folder (it needs config.yaml and checkpoints/last.pt, "
                         f"or {ckpt_io.FINISHED} once finished)")  # fmt: skip
    if resumable and not last.is_file():
        raise SystemExit(f"finish {run!r} --resumable: it has no checkpoints/last.pt to keep (already finished: "
                         f"its {ckpt_io.FINISHED} is stripped and does not resume)")  # fmt: skip
    removed = []
    with RunFolderLock(folder):  # a training still writing here makes this fail in one line
        if (folder / "metrics.jsonl").is_file():
            compress(folder / "metrics.jsonl")
        if last.is_file() and not resumable:
            ckpt_io.save_atomic(strip(ckpt_io.load(str(last))), folder / ckpt_io.FINISHED)
        keep = {"config.yaml", "metrics.jsonl.gz", LOCK_FILE} | ({"checkpoints"} if resumable else {ckpt_io.FINISHED})
        for p in sorted(folder.iterdir()):
            if p.name in keep:
                continue
            removed.append(p.name)
            shutil.rmtree(p) if p.is_dir() else p.unlink()
        if resumable:
            for p in sorted((folder / "checkpoints").iterdir()):
                if p != last:
                    removed.append(f"checkpoints/{p.name}")
                    p.unlink()
            if last == plain:
                compress(plain)
    (folder / LOCK_FILE).unlink(missing_ok=True)
    return removed


USAGE = ("usage: python -m locomanip.ship <run dir | .pt> [name] | manifest | finish <run dir> [--resumable]")


def main(argv: list[str] | None = None) -> str:
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["finish"]:
        runs = [a for a in args[1:] if a != "--resumable"]
        if len(runs) != 1:
            raise SystemExit(USAGE)
        removed = finish(runs[0], resumable="--resumable" in args)
        print(f"finished {runs[0]}: removed {', '.join(removed) or 'nothing'}")
        return runs[0]
    if args == ["manifest"]:
        write_manifest()
        print(f"wrote {MANIFEST}")
        return str(MANIFEST)
    if len(args) not in (1, 2):
        raise SystemExit(USAGE)
    ckpt = ckpt_io.load(args[0])
    name = args[1] if len(args) == 2 else ckpt["stage"]
    path = ckpt_io.PRETRAINED_DIR / f"{name}.pt"
    ckpt_io.save_atomic(strip(ckpt), path)
    write_manifest()
    print(f"shipped {ckpt['path']} (iteration {ckpt['iteration']}, {ckpt['env_steps']:,} env steps) as {path}")
    return str(path)


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.ship")
