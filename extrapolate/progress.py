"""A progress line for long loops (no dependency)."""
from __future__ import annotations

import sys
import time


class Progress:
    """Prints 'what k/total (percent), rate, ETA' at most every ``every``
    seconds: on one line rewritten in place (a terminal), or a line each
    (``lines=True``: a log file).  clock: a callable whose text is appended
    (the simulated time, say)."""

    def __init__(self, total, what, enabled=True, every=2.0, stream=None, lines=False,
                 clock=None):
        self.total, self.what, self.enabled = total, what, enabled
        self.every, self.lines, self.clock = every, lines, clock
        self.stream = stream or (sys.stdout if lines else sys.stderr)
        self.t0 = self.last = time.monotonic()

    def update(self, k):
        now = time.monotonic()
        if not self.enabled or (now - self.last < self.every and k < self.total):
            return
        self.last = now
        rate = k / max(now - self.t0, 1e-9)
        eta = (self.total - k) / rate if rate > 0 else float("inf")
        text = (f"{self.what} {k}/{self.total} ({100 * k / max(self.total, 1):.1f} %)  "
                f"{rate:.3g}/s  ETA {eta:.0f} s" + (f"  {self.clock()}" if self.clock else ""))
        if self.lines:
            print(text, file=self.stream, flush=True)
        else:
            print("\r" + text, end="", file=self.stream, flush=True)

    def close(self):
        if self.enabled and self.total and not self.lines:
            print(file=self.stream, flush=True)
