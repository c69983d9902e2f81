"""The thesis's qualitative claims as checks on one trace (kinds of :data:`agv_mj.formats.case.CHECK_KINDS`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agv_mj.formats.trace import Trace


@dataclass(frozen=True)
class CheckResult:
    claim: str
    engine: str
    value: float
    passed: bool
    expected: bool
    detail: str
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.passed == self.expected


def _window(tr: Trace, c) -> np.ndarray:
    t = tr["time_s"]
    t1 = c.t_end_s or t[-1]
    return (t >= c.t_start_s - 1e-12) & (t <= t1 + 1e-12)


def run_check(c, tr: Trace, engine: str) -> CheckResult:
    """Apply one qualitative check (an ``agv_mj.formats.case.Check``) to ``tr``."""
    w = _window(tr, c)
    ys = [np.abs(tr[s][w]) for s in c.signals]
    kind, tol = c.kind, c.tol
    if kind == "near_zero":
        value = max(float(y.max()) for y in ys)
        passed, detail = value <= tol, f"max |.| = {value:.4g} (tol {tol:g})"
    elif kind == "settles":
        # The last 10 % of the window varies by less than tol.
        n = max(2, len(ys[0]) // 10)
        value = max(float(np.ptp(tr[s][w][-n:])) for s in c.signals)
        passed, detail = value <= tol, f"variation over the last {n} samples {value:.4g} (tol {tol:g})"
    elif kind == "decays":
        # Late mean below tol x early peak.
        n = max(2, len(ys[0]) // 10)
        value = max(float(y[-n:].mean() / max(y.max(), 1e-300)) for y in ys)
        passed, detail = value <= tol, f"late mean / peak = {value:.3g} (tol {tol:g})"
    elif kind == "grows":
        # Rises through the window: the end exceeds the start by the factor tol.
        value = min(float(y[-1] / max(y[0], 1e-300)) for y in ys)
        passed, detail = value >= max(tol, 1.0), f"end / start = {value:.3g} (needs >= {max(tol, 1.0):g})"
    else:  # larger: every one of the first group exceeds every other, by peak |.|
        value = float(ys[0].max() - max(y.max() for y in ys[1:]))
        passed, detail = value > tol, f"peak |{c.signals[0]}| - largest other peak = {value:.4g}"
    return CheckResult(c.claim, engine, value, bool(passed), c.holds == "yes", detail, c.reason)
