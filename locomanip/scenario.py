"""``python -m locomanip.scenario <name> [key=value ...]``: one whole-body scenario of the paper
(Sec. IV-C) on the training env, the shipped policies by default.

    python -m locomanip.scenario walk    [delta=<ref>] [duration_s=20] [seed=0] [out=<dir>]
    python -m locomanip.scenario payload [delta=<ref>] [mass_kg=4] [duration_s=12]
    python -m locomanip.scenario letters [lower=pretrained:lower] [upper=pretrained:upper_precise] [shapes=[T,J]]
                                         [letters_file=<yaml>] [orientation=forward|reset] [query=per_arm|joint]
    python -m locomanip.scenario cart_push [delta=<ref>] [lower=<ref>] [grip=slide|weld] [duration_s=20]   (and cart_pull)
    python -m locomanip.scenario squat   [delta=pretrained:delta] [lower=<ref>] [duration_s=10]

The scenarios are objects in ``locomanip/scenarios/`` (one file each: what each commands, when,
and what it measures); this module is the command line. Each run writes ``scenario.json``, the
traces as ``trace.npz`` (anyone can recompute a number), a Rerun trace and a PNG into its folder
(``out=`` or ``runs/scenario/<name>_<time>``); the last line is ``run dir: <path>``. ``seed=0``
is the nominal model; a seed > 0 draws Table III (without hand pushes) and the cart's mass and
rolling resistance from it (docs/benchmark.md).
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from locomanip.config.domain import choice, num
from locomanip.log.run_dir import output_dir
from locomanip.scenarios import REGISTRY, make
from locomanip.scenarios.base import HAND_HEIGHT_M, TRANSIENT_S  # noqa: F401  (the scripts' import path)
from locomanip.scenarios.letters import letter_paths, letter_shapes, path_errors  # noqa: F401
from locomanip.scenarios.squat import SQUAT_LOWER, squat_height_m, squat_numbers  # noqa: F401

SCENARIOS = tuple(REGISTRY)


@dataclass
class ScenarioArgs:
    """Every scenario's arguments; each scenario's ``keys`` say which it takes."""

    name: str = choice("walk", SCENARIOS)
    delta: str | None = None  # walk, payload, cart, squat: default pretrained:delta
    lower: str | None = None
    upper: str | None = None
    duration_s: float | None = num(None, gt=0.0)
    mass_kg: float | None = num(None, ge=0.0)
    orientation: str | None = None
    query: str | None = None
    trace_s: float | None = num(None, gt=0.0)
    shapes: list[str] | None = None  # letters: the left hand's letter, then the right's (conf/letters.yaml)
    letters_file: str | None = None  # letters: a yaml of your own letters, same layout
    grip: str | None = None  # the cart: slide (default, no vertical support) | weld
    # 0: the nominal model; > 0 draws Table III (no hand pushes) and the cart's mass and
    # rolling resistance from this seed (docs/benchmark.md)
    seed: int | None = num(None, ge=0)
    out: str | None = None
    rerun3d: bool | None = None  # false: scalar traces only in scenario.rrd (default: the robot in 3D too)


POLICY_KEYS = {"delta": "delta", "lower": "lower", "upper": "upper"}  # key -> the stage its checkpoint must be


def parse_args(argv: list[str]) -> tuple[str, dict]:
    """(name, the given arguments) through Hydra; a key the scenario does not take, a policy of
    the wrong stage or a bad value fails in one line before anything runs."""
    from locomanip import cli_args
    from locomanip.rl import checkpoint as ckpt_io

    if not argv:
        raise ValueError(f"scenario: usage python -m locomanip.scenario <name> [key=value ...]; names: {list(SCENARIOS)}")
    if "=" not in argv[0] and argv[0] not in SCENARIOS:
        raise ValueError(f"scenario {argv[0]!r} unknown; allowed: {list(SCENARIOS)}")
    parsed = cli_args.given(cli_args.parse("scenario", ScenarioArgs, argv, positional="name"))
    name = parsed.pop("name", "walk")
    keys = REGISTRY[name].keys
    extra = sorted(set(parsed) - set(keys) - {"out", "seed", "rerun3d"})
    if extra:
        raise ValueError(f"scenario {name}: does not take {extra}; it takes {list(keys) + ['seed', 'out', 'rerun3d']}")
    for key, stage in POLICY_KEYS.items():
        if key in parsed and not str(parsed[key]).endswith(".onnx"):
            ckpt_io.require_stage(parsed[key], stage, key)
    if "delta" in keys:
        parsed.setdefault("delta", "pretrained:delta")
    return name, parsed


def _flat_arrays(tree: dict, prefix: str = "") -> dict:
    """``{"with_delta": {"t": ...}}`` -> ``{"with_delta/t": ...}``: the traces as npz arrays."""
    out = {}
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flat_arrays(v, key + "/"))
        else:
            out[key] = np.asarray(v)
    return out


def _rerun(name: str, traces: dict, path: Path, variant: str = "floating", robot3d: bool = True) -> None:
    """Scalar traces of every arm; with ``robot3d`` the first arm's robot in 3D (log/robot3d.py)."""
    from locomanip.log.rerun_log import RerunTrace

    rr = RerunTrace(path, recording=f"scenario-{name}")
    if name == "letters":
        for side in ("left", "right"):
            for i, p in enumerate(traces["hand"][side]):
                rr.log(i, i * 0.02, {f"hands/{side}_y_torso_m": float(p[1]), f"hands/{side}_z_torso_m": float(p[2])}, {})
    else:
        for mode, tr in traces.items():
            for i in range(0, len(tr["t"]), 2):
                scalars = {f"{mode}/torso_height_m": float(tr["torso_z"][i]), f"{mode}/left_hand_height_m": float(tr["hand_z"][i, 0]),
                           f"{mode}/right_hand_height_m": float(tr["hand_z"][i, 1]), f"{mode}/base_v_x_mps": float(tr["v_x"][i]),
                           f"{mode}/hand_roll_pitch_error_rad": float(tr["hand_angle"][i])}  # fmt: skip
                if np.isfinite(tr["pelvis_cmd_z"][i]):
                    scalars.update({f"{mode}/pelvis_height_m": float(tr["pelvis_z"][i]),
                                    f"{mode}/command/pelvis_height_m": float(tr["pelvis_cmd_z"][i])})  # fmt: skip
                rr.log(i, float(tr["t"][i]), scalars, {})
        if robot3d and traces:
            from locomanip.log.robot3d import log_run

            log_run(rr, variant, next(iter(traces.values())))
    rr.close()


def main(argv: list[str] | None = None) -> dict:
    from locomanip.scenarios import training

    name, args = parse_args(sys.argv[1:] if argv is None else argv)
    out_dir = output_dir(args.pop("out", None), "runs/scenario", name + "_{stamp}")
    args_3d = args.pop("rerun3d", True)
    if name == "squat" and "lower" not in args:
        from locomanip.scenarios.squat import default_squat_lower

        args["lower"] = default_squat_lower(args["delta"])
    sc = make(name, **args)
    result, traces = training.run(sc)
    (out_dir / "scenario.json").write_text(json.dumps(result, indent=2))
    np.savez_compressed(out_dir / "trace.npz", **_flat_arrays(traces))  # anyone can recompute a number
    _rerun(name, traces, out_dir / "scenario.rrd", getattr(sc, "variant", None) or "floating",
           str(args_3d).lower() == "true")  # fmt: skip
    sc.plot(result, traces, out_dir / "scenario.png")
    print(json.dumps(result, default=str))
    print(f"run dir: {out_dir}")
    return result


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.scenario")
