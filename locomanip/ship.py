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


def main(argv: list[str] | None = None) -> str:
    args = sys.argv[1:] if argv is None else argv
    if len(args) not in (1, 2):
        raise SystemExit("usage: python -m locomanip.ship <run dir | .pt> [name]")
    ckpt = ckpt_io.load(args[0])
    name = args[1] if len(args) == 2 else ckpt["stage"]
    path = ckpt_io.PRETRAINED_DIR / f"{name}.pt"
    ckpt_io.save_atomic(strip(ckpt), path)
    print(f"shipped {ckpt['path']} (iteration {ckpt['iteration']}, {ckpt['env_steps']:,} env steps) as {path}")
    return str(path)


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.ship")
