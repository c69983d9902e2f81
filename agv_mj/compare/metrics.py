"""Errors between the two traces of a case: per signal and for the final pose."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agv_mj.formats.trace import Trace


@dataclass(frozen=True)
class SignalResult:
    """One compared signal: max |analytic - mujoco| and its time, RMS, max over the analytic range, and the tolerances."""

    name: str
    max_abs: float
    t_max_s: float
    rms: float
    normalised: float
    tol_max_abs: float | None
    tol_normalised: float | None
    tol_rms: float | None = None
    note: str = ""

    @property
    def ok(self) -> bool:
        return (
            (self.tol_max_abs is None or self.max_abs <= self.tol_max_abs)
            and (self.tol_normalised is None or self.normalised <= self.tol_normalised)
            and (self.tol_rms is None or self.rms <= self.tol_rms)
        )

    def tolerance_text(self) -> str:
        parts = [
            f"abs {self.tol_max_abs:g}" if self.tol_max_abs is not None else "",
            f"norm {self.tol_normalised:g}" if self.tol_normalised is not None else "",
            f"rms {self.tol_rms:g}" if self.tol_rms is not None else "",
        ]
        return ", ".join(p for p in parts if p)


def on_time_base(t_ref, tr: Trace, col: str) -> np.ndarray:
    """Column of ``tr`` on the time base ``t_ref``."""
    return np.interp(t_ref, tr["time_s"], tr[col])


def signal_errors(signals, a: Trace, m: Trace) -> tuple[SignalResult, ...]:
    """:class:`SignalResult` of each declared signal tolerance (``agv_mj.formats.case.SignalTolerance``)."""
    t = a["time_s"]
    out = []
    for s in signals:
        ya, ym = a[s.name], on_time_base(t, m, s.name)
        err = np.abs(ya - ym)
        k = int(np.argmax(err))
        rng = float(np.ptp(ya))
        out.append(
            SignalResult(
                name=s.name,
                max_abs=float(err[k]),
                t_max_s=float(t[k]),
                rms=float(np.sqrt(np.mean(err**2))),
                normalised=float(err[k] / rng) if rng > 0 else float("inf") if err[k] > 0 else 0.0,
                tol_max_abs=s.max_abs,
                tol_normalised=s.normalised,
                tol_rms=s.rms,
                note=s.note,
            )
        )
    return tuple(out)


def final_pose_errors(a: Trace, m: Trace) -> tuple[float, float]:
    """Distance between the final positions [m] and the final yaw difference [rad]."""
    dpos = float(np.hypot(a["X_m"][-1] - m["X_m"][-1], a["Y_m"][-1] - m["Y_m"][-1]))
    dyaw = float(abs(a["yaw_rad"][-1] - m["yaw_rad"][-1]))
    return dpos, dyaw
