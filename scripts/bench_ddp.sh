#!/usr/bin/env bash
# Data-parallel training throughput on this machine: three configurations at the same total env
# count, interleaved, ROUNDS rounds, medians (docs/performance.md, "Data-parallel training"):
#   1x1  python -m locomanip.train, env.num_threads=1 algo.torch_threads=1
#   1x2  python -m locomanip.train, env.num_threads=2 algo.torch_threads=2
#   2x1  torchrun --nproc_per_node=2 -m locomanip.train, 1 thread per rank
# Each run trains ITERS iterations; its first iteration is dropped (warm-up) and the median of
# the rest is the run's value. Numbers come from the runs' own metrics.jsonl: env-steps/s of
# whole iterations, and the split between collection, update and communication.
#
#   bash scripts/bench_ddp.sh                      # upper and lower, 1024 envs, 3 rounds
#   STAGES=upper NUM_ENVS=64 ITERS=3 ROUNDS=1 OUT=/tmp/b bash scripts/bench_ddp.sh   # a dry run
set -eu
OUT=${OUT:-docs/data}
STAGES=${STAGES:-upper lower}
NUM_ENVS=${NUM_ENVS:-1024}
ITERS=${ITERS:-6}
ROUNDS=${ROUNDS:-3}
PY=${PYTHON:-python}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
export WANDB_MODE=disabled PYTHONUNBUFFERED=1
COMMON="env.num_envs=$NUM_ENVS iterations=$ITERS logger.progress=false logger.rerun.enabled=false save_every=1000"
for round in $(seq 1 "$ROUNDS"); do
  for stage in $STAGES; do
    for conf in 1x1 1x2 2x1; do
      dir="$WORK/$stage-$conf-r$round"
      case $conf in
        1x1) $PY -m locomanip.train stage=$stage $COMMON env.num_threads=1 algo.torch_threads=1 run_dir="$dir" > "$dir.log" 2>&1 ;;
        1x2) $PY -m locomanip.train stage=$stage $COMMON env.num_threads=2 algo.torch_threads=2 run_dir="$dir" > "$dir.log" 2>&1 ;;
        2x1) OMP_NUM_THREADS=1 $PY -m torch.distributed.run --standalone --nproc_per_node=2 -m locomanip.train \
               stage=$stage $COMMON env.num_threads=1 algo.torch_threads=1 run_dir="$dir" > "$dir.log" 2>&1 ;;
      esac
      echo "round $round $stage $conf done"
    done
  done
done
mkdir -p "$OUT"
$PY - "$WORK" "$OUT/ddp_bench.json" "$NUM_ENVS" "$ITERS" "$ROUNDS" <<'PY'
import json, os, platform, statistics, sys, pathlib
work, out, n, iters, rounds = pathlib.Path(sys.argv[1]), sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
keys = ("env_steps_per_s", "collect_s", "update_s", "sync_s", "comm_s")
res = {"num_envs": n, "iterations_per_run": iters, "rounds": rounds, "dropped_iterations": 1,
       "host": {"machine": platform.machine(), "cpus": len(os.sched_getaffinity(0)), "python": platform.python_version()},
       "stages": {}}
for run in sorted(work.glob("*-r*")):
    if not run.is_dir():
        continue
    stage, conf, _ = run.name.split("-")
    rows = [json.loads(l) for l in (run / "metrics.jsonl").read_text().splitlines()][1:]
    per_run = {k: statistics.median(r.get(k, 0.0) for r in rows) for k in keys}
    res["stages"].setdefault(stage, {}).setdefault(conf, []).append(per_run)
for stage, confs in res["stages"].items():
    for conf, runs in list(confs.items()):
        confs[conf] = {"rounds": runs, **{k: statistics.median(r[k] for r in runs) for k in keys}}
    base = confs["1x1"]["env_steps_per_s"]
    for conf in confs.values():
        conf["speedup_vs_1x1"] = conf["env_steps_per_s"] / base
    print(f"{stage}: " + "  ".join(f"{c} {v['env_steps_per_s']:,.0f} env-steps/s (x{v['speedup_vs_1x1']:.2f}; collect "
                                   f"{v['collect_s']:.2f} s, update {v['update_s']:.2f} s, sync {v['sync_s']:.3f} s, "
                                   f"comm {v['comm_s']:.3f} s)" for c, v in confs.items()))
pathlib.Path(out).write_text(json.dumps(res, indent=1))
print(f"wrote {out}")
PY
