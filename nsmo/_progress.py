"""Progress of long work: a line updated in place on a terminal, plain periodic lines otherwise (CI logs)."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """``Progress("protected run")(fraction)``: on a terminal the line ``protected run:  40 %`` is rewritten in
    place; elsewhere a line is printed at every ``step`` (default 20 %). Silent with ``quiet``. Written to stderr,
    so the results on stdout stay clean."""

    def __init__(self, label: str, *, quiet: bool = False, step: float = 0.2, stream=None):
        self.label, self.quiet, self.step = label, quiet, step
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._next = step
        self._last = 0.0
        self._t0 = time.perf_counter()

    def __call__(self, fraction: float) -> None:
        if self.quiet:
            return
        if self.tty:
            now = time.perf_counter()
            if now - self._last >= 0.2 or fraction >= 1.0:
                self._last = now
                end = "\n" if fraction >= 1.0 else ""
                self.stream.write(f"\r{self.label}: {100 * fraction:3.0f} %  ({now - self._t0:.1f} s){end}")
                self.stream.flush()
        elif fraction >= self._next - 1e-12 or fraction >= 1.0:
            while self._next <= fraction + 1e-12:
                self._next += self.step
            self.stream.write(f"{self.label}: {100 * min(fraction, 1.0):.0f} %\n")
            self.stream.flush()
