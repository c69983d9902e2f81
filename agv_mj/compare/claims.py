"""The thesis's qualitative claims as checks on one trace (kinds of :data:`agv_mj.formats.case.CHECK_KINDS`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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


def _series(c, traces: dict, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Time and the checked quantity (value or rate) of ``name`` (``variant:column`` picks a variant's trace) in the window."""
    variant, _, column = name.rpartition(":")
    tr = traces[variant]
    t = tr["time_s"]
    y = tr[column]
    if c.of == "rate":
        y = np.gradient(y, t)
    t1 = c.t_end_s or t[-1]
    w = (t >= c.t_start_s - 1e-12) & (t <= t1 + 1e-12)
    return t[w], y[w]


def run_check(c, traces, engine: str) -> CheckResult:
    """Apply one qualitative check (an ``agv_mj.formats.case.Check``).

    ``traces`` maps variant name ('' for the case's own run) to a trace.
    """
    if not isinstance(traces, dict):
        traces = {"": traces}
    series = [_series(c, traces, s) for s in c.signals]
    ys = [np.abs(y) for _, y in series]
    kind, tol = c.kind, c.tol
    if kind == "near_zero":
        value = max(float(y.max()) for y in ys)
        passed, detail = value <= tol, f"max |.| = {value:.4g} (tol {tol:g})"
    elif kind == "settles":
        # The last 10 % of the window varies by at most tol.
        n = max(2, len(ys[0]) // 10)
        value = max(float(np.ptp(y[-n:])) for _, y in series)
        passed, detail = value <= tol, f"variation over the last {n} samples {value:.4g} (tol {tol:g})"
    elif kind == "decays":
        # Late mean at most tol x the peak.
        n = max(2, len(ys[0]) // 10)
        value = max(float(y[-n:].mean() / max(y.max(), 1e-300)) for y in ys)
        passed, detail = value <= tol, f"late mean / peak = {value:.3g} (tol {tol:g})"
    elif kind == "grows":
        # Rises through the window: every quarter's mean above the one before, and end / start >= tol.
        quarters = [[float(q.mean()) for q in np.array_split(y, 4)] for y in ys]
        rising = all(all(b > a for a, b in zip(q, q[1:])) for q in quarters)
        value = min(float(y[-1] / max(y[0], 1e-300)) for y in ys)
        need = max(tol, 1.0)
        passed, detail = (
            rising and value >= need,
            f"end / start = {value:.3g} (needs >= {need:g}), quarters {'rise' if rising else 'do not all rise'}",
        )
    elif kind == "larger":
        # The first signal's peak at least (1 + tol) times every other's.
        others = max(float(y.max()) for y in ys[1:])
        value = float(ys[0].max()) / max(others, 1e-300)
        passed, detail = (
            value >= 1.0 + tol and ys[0].max() > others,
            f"peak |{c.signals[0]}| / largest other peak = {value:.3g} (needs >= {1 + tol:g})",
        )
    elif kind == "ordered":
        peaks = [float(y.max()) for y in ys]
        value = min(b / max(a, 1e-300) for a, b in zip(peaks, peaks[1:]))
        passed, detail = (
            all(b > a for a, b in zip(peaks, peaks[1:])),
            "peaks " + " < ".join(f"{p:.4g}" for p in peaks) + ("" if value > 1 else " (not increasing)"),
        )
    else:  # oscillates: the checked quantity's extrema (sign changes of its rate)
        t, y = series[0]
        turns = int(np.sum(np.diff(np.sign(np.diff(y))) != 0))
        value = float(turns)
        passed, detail = turns >= tol, f"{turns} turning points in the window (needs >= {tol:g})"
    return CheckResult(c.claim, engine, value, bool(passed), c.holds == "yes", detail, c.reason)
