"""Wall time of the benchmark's lower grid at f* = 0 (72 episodes, Table III from one seed) at a
thread count, the number behind ``threads=`` in docs/benchmark.md.

    python scripts/time_lower_threads.py <threads: 0 = the defaults> [episode_s=4.0] [seed=1001]

Prints the thread counts, the wall time (after one short warm-up run in the same process) and
the f* = 0 lin error, which must not depend on the thread count.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def main(argv: list[str]) -> None:
    import torch

    from locomanip import factory
    from locomanip.benchmark.groups import lower_eval_config
    from locomanip.benchmark.run import thread_count
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.stages.lower import evaluate

    n = int(argv[0]) if argv else 0
    kw = dict(a.split("=", 1) for a in argv[1:])
    episode_s, seed = float(kw.get("episode_s", 4.0)), int(kw.get("seed", 1001))
    ckpt = ckpt_io.load("pretrained:lower")
    with thread_count(n):
        evaluate(lower_eval_config(ckpt, 8, 0.2, seed, True), ckpt, Path(tempfile.mkdtemp()), factory, forces=(0.0,))
        t = time.perf_counter()
        r = evaluate(lower_eval_config(ckpt, 8, episode_s, seed, True), ckpt, Path(tempfile.mkdtemp()), factory,
                     forces=(0.0,))  # fmt: skip
        wall = time.perf_counter() - t
        print(f"threads={n} torch={torch.get_num_threads()} wall_s={wall:.2f} "
              f"lin_f0={r['by_force_n']['0']['lin_vel_error_mps']:.6f}")  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:])
