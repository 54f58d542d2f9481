"""Progress: a tqdm bar on a terminal; on a non-TTY (CI logs) one plain line every k iterations."""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, total: int, start: int, enabled: bool, print_every: int, log_file=None) -> None:
        """``log_file``: an open text file that also receives every progress line."""
        self.total, self.done = total, start
        self.log_file = log_file
        self.print_every = max(1, print_every)
        self.t0, self.start = time.perf_counter(), start
        self.bar = None
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=start, unit="it", dynamic_ncols=True)

    def update(self, iteration: int, sps: float, reward: float | None) -> None:
        self.done = iteration + 1
        r = "n/a" if reward is None else f"{reward:.3f}"
        if self.log_file is not None:
            self.log_file.write(f"iter {self.done}/{self.total}  env-steps/s {sps:,.0f}  reward {r}\n")
            self.log_file.flush()
        if self.bar is not None:
            self.bar.set_postfix_str(f"env-steps/s {sps:,.0f} reward {r}")
            self.bar.update(1)
            return
        if self.done % self.print_every == 0 or self.done == self.total:
            elapsed = time.perf_counter() - self.t0
            rate = (self.done - self.start) / elapsed if elapsed > 0 else 0.0
            eta = (self.total - self.done) / rate if rate > 0 else float("nan")
            print(
                f"iter {self.done}/{self.total}  env-steps/s {sps:,.0f}  reward {r}  eta {eta:,.0f} s",
                flush=True,
            )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
