"""A one-line progress bar on stderr, shown only on a terminal (quiet when piped)."""

from __future__ import annotations

import sys
import threading
import time

# Set by the CLI's SIGINT and SIGTERM handler. The KeyboardInterrupt it raises can be lost where Python cannot pass it on (a
# finaliser, a callback from C); every progress report raises it again, so a run still stops at its next report.
INTERRUPTED = threading.Event()


class ProgressBar:
    """Call with the fraction done; shows the rate and the time left once the run takes a while."""

    def __init__(self, label: str, stream=None, total: int | None = None, unit: str = ""):
        self.label, self.stream = label, stream or sys.stderr
        self.total, self.unit = total, unit
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()

    def __call__(self, frac: float) -> None:
        if INTERRUPTED.is_set():
            raise KeyboardInterrupt
        if not self.enabled:
            return
        n = int(30 * frac)
        el = time.perf_counter() - self.t0
        left = f", {el * (1 - frac) / frac:.0f} s left" if 0 < frac < 1 else ""
        if self.total and el > 0:
            left = f", {frac * self.total / el:.3g} {self.unit}/s" + left
        self.stream.write(f"\r{self.label} [{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}%{left}   ")
        if frac >= 1:
            self.stream.write("\n")
        self.stream.flush()
