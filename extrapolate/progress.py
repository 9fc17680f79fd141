"""A progress line on stderr for long loops (no dependency)."""
from __future__ import annotations

import sys
import time


class Progress:
    """Prints 'what k/total, rate, ETA' at most every ``every`` seconds."""

    def __init__(self, total, what, enabled=True, every=2.0, stream=sys.stderr):
        self.total, self.what, self.enabled = total, what, enabled
        self.every, self.stream = every, stream
        self.t0 = self.last = time.monotonic()

    def update(self, k):
        now = time.monotonic()
        if not self.enabled or (now - self.last < self.every and k < self.total):
            return
        self.last = now
        rate = k / max(now - self.t0, 1e-9)
        eta = (self.total - k) / rate if rate > 0 else float("inf")
        print(f"\r{self.what} {k}/{self.total}  {rate:.3g}/s  ETA {eta:.0f} s",
              end="", file=self.stream, flush=True)

    def close(self):
        if self.enabled and self.total:
            print(file=self.stream, flush=True)
