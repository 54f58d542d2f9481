#!/usr/bin/env bash
# Re-measure every number in docs/performance.md (run on an otherwise idle machine).
set -euo pipefail
mkdir -p docs/data
python -m locomanip.bench out=docs/data/bench_whole_body.json seconds=4
python -m locomanip.bench stage=upper out=docs/data/bench_upper.json seconds=4
python -m locomanip.bench_train stage=upper iterations=3 out=docs/data/train_upper_default.json
python -m locomanip.bench_train stage=upper experiment=upper_cpu iterations=3 out=docs/data/train_upper_cpu.json
