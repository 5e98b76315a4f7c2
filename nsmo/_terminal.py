"""The command line's dealings with the terminal: warnings as one line each, and SIGTERM/SIGHUP unwound like Ctrl-C."""

from __future__ import annotations

import contextlib
import signal
import sys
import warnings

__all__ = ["command_session"]


def _terminate(signum, frame):
    """SIGTERM/SIGHUP: unwind like Ctrl-C, so that output folders are cleaned up."""
    raise KeyboardInterrupt


@contextlib.contextmanager
def command_session():
    """While a command runs: a warning is one line naming what it is about (``nsmo: warning: ...``), not Python's
    file:line and source excerpt, and SIGTERM/SIGHUP raise KeyboardInterrupt; Python's warning display is restored
    afterwards."""
    shown = warnings.showwarning
    warnings.showwarning = lambda message, category, *rest: print(f"nsmo: warning: {message}", file=sys.stderr)
    for sig in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None)):
        if sig is not None:
            try:
                signal.signal(sig, _terminate)
            except ValueError:   # not the main thread (e.g. called from a test runner's worker)
                pass
    try:
        yield
    finally:
        warnings.showwarning = shown
