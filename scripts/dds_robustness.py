"""How much added latency and message loss the walk survives over DDS (docs/deploy.md).

    python scripts/dds_robustness.py [out=docs/data/deploy/dds_robustness.json] [duration_s=20] [parts=dds,in_process]

The shipped lower and the upper it was trained beside (its pin), exported to ONNX, walks at 0.7 m/s (the walk scenario's
schedule) for ``duration_s`` against the MuJoCo bridge over loopback DDS (``sim2sim.run_dds``),
once per setting: added command latency in ms with no loss, message loss (each LowState and
LowCmd lost with that probability) with no added latency, sensor noise, and the simulator's
torso pose instead of the estimate. Each row: fell, lin-velocity error, worst hand's
oscillation, the bridge's late steps and the loop's own latency (state published -> command
acting, added latency included). A second table holds the same walk in process (sim2sim's
2 ms x 10 robot, no DDS) with each new command acting a fixed number of 2 ms substeps late:
the latency the chain itself tolerates, without the transport's own. ``parts=in_process`` runs
that table alone: it is simulated time only, so unlike the DDS rows it does not need an idle
machine.
"""

from __future__ import annotations

import json
import platform
import sys
import tempfile
import time
from pathlib import Path

LATENCY_MS = (0, 2, 4, 6, 8, 10, 15)
DROP = (0.02, 0.05, 0.1, 0.2, 0.3, 0.5)
IN_PROCESS_LATENCY_MS = (0, 4, 8, 10, 12, 14, 16, 18, 20)


def in_process_latency(paths: dict, latency_ms: float, duration_s: float) -> dict:
    """The walk in process with the command acting ``latency_ms`` late (2 ms resolution)."""
    import mujoco

    from locomanip.deploy import Controller
    from locomanip.deploy.sim2sim import SUBSTEPS, _Robot

    c = Controller(lower=paths["lower"], upper=paths["upper"])
    robot = _Robot(c)
    c.reset()
    cmd = robot.hold_commands(c, 0.7, 0.0)
    late = round(latency_ms / 2.0)
    prev, fell_at = None, None
    m, a = robot.model, robot.act
    for k in range(round(duration_s * c.rate_hz)):
        jc = c.step(robot.state(), cmd)
        for sub in range(SUBSTEPS):
            use = jc if (sub >= late or prev is None) else prev
            m.actuator_gainprm[a, 0], m.actuator_biasprm[a, 1], m.actuator_biasprm[a, 2] = use.kp, -use.kp, -use.kd
            robot.data.ctrl[a] = use.q_des
            mujoco.mj_step(m, robot.data)
        prev = jc
        if robot.base()[1]:
            fell_at = (k + 1) / c.rate_hz
            break
    return {"latency_ms": 2.0 * late, "fell": fell_at is not None, "fell_at_s": fell_at}


def chain_refs(lower: str = "pretrained:lower") -> dict[str, str]:
    """The lower policy and the upper it was trained beside (the lower's pin), not whatever
    ``pretrained:upper`` is now: a newer shipped upper is another policy to this lower."""
    from locomanip.rl import checkpoint as ckpt_io

    return {"upper": ckpt_io.frozen_refs(ckpt_io.load(lower))["upper_policy"], "lower": lower}


def main(argv: list[str]) -> None:
    from locomanip.deploy.sim2sim import run_dds
    from locomanip.export import export

    args = dict(a.split("=", 1) for a in argv)
    unknown = set(args) - {"out", "duration_s", "parts"}
    if unknown:
        raise SystemExit(f"unknown option(s) {sorted(unknown)}; allowed: out=, duration_s=, parts=")
    parts = set(args.get("parts", "dds,in_process").split(","))
    if not parts or parts - {"dds", "in_process"}:
        raise SystemExit(f"parts={args['parts']!r}: allowed are dds and in_process, comma-separated")
    out = Path(args.get("out", "docs/data/deploy/dds_robustness.json"))
    duration_s = float(args.get("duration_s", 20))
    tmp = Path(tempfile.mkdtemp(prefix="dds_robust_"))
    refs = chain_refs()
    paths = {role: str(export(ref, tmp / "exp")[0]) for role, ref in refs.items()}
    settings = [({"latency_ms": v}, "estimate") for v in LATENCY_MS] + [({"drop": p}, "estimate") for p in DROP]
    settings += [({"noise": "true"}, "estimate"), ({}, "sim")]
    settings = settings if "dds" in parts else []
    rows = []
    for k, (opts, torso) in enumerate(settings):
        run_out = tmp / f"run{k}"
        run_out.mkdir()
        t0 = time.time()
        r = run_dds(paths, "walk", duration_s, run_out, opts, torso=torso)
        row = {**opts, "torso": torso, "fell": r["fell"], "duration_s": r["duration_s"],
               "lin_vel_error_mps": r["lin_vel_error_mps"], "walk_oscillation_worst_m": r.get("hand_height_oscillation_worst_m"),
               "late_steps": r["bridge"]["late_steps"], "bridge_steps": r["bridge"]["steps"],
               "loop_latency_ms_p50": r["bridge"].get("loop_latency_ms_p50"),
               "loop_latency_ms_p99": r["bridge"].get("loop_latency_ms_p99"),
               "controller_tick_ms_p50": r["controller"].get("tick_ms_p50"), "wall_s": time.time() - t0}  # fmt: skip
        rows.append(row)
        print(json.dumps(row), flush=True)
    in_process = []
    for lat in IN_PROCESS_LATENCY_MS if "in_process" in parts else ():
        row = in_process_latency(paths, lat, duration_s)
        in_process.append(row)
        print(json.dumps(row), flush=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"command": "python scripts/dds_robustness.py " + " ".join(argv), "duration_s": duration_s,
                               "scenario": "walk", "chain": f"{refs['upper']} -> {refs['lower']} (ONNX)",
                               "host": f"{platform.machine()}, {platform.processor() or 'cpu'}, python {platform.python_version()}",
                               "rows": rows, "in_process_latency": in_process}, indent=2))  # fmt: skip
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1:])
