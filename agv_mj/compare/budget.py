"""The error budget of a compared signal: MuJoCo's discretisation error, and what remains.

MuJoCo (semi-implicit Euler, and a slip law whose time constant is two steps)
converges in its step ``h`` at an order ``p`` near 1; the analytic engine's RK4
error is orders smaller at its step. From MuJoCo runs at ``h``, ``h/2`` and
``h/4`` the observed order ``p = log2(|m(h) - m(h/2)| / |m(h/2) - m(h/4)|)``
(held to [0.5, 3]) and Richardson extrapolation estimate MuJoCo's limit
``m* = m(h/4) + (m(h/4) - m(h/2)) / (2^p - 1)``; then

* ``disc`` = max |m(h) - m*|: MuJoCo's discretisation error at ``h``;
* ``limit`` = max |analytic - m*|: what remains of the difference between the
  engines once the discretisation is gone.

A signal passes when ``limit`` is within the case's documented modelling
difference (0 where both engines model the same vehicle) plus ``floor``: the
uncertainty of the extrapolation itself and 1e-9 of the signal's size. The
extrapolation's uncertainty is the larger of half its last correction and the
disagreement of the two extrapolations the runs allow (from h and h/2, and
from h/2 and h/4): where MuJoCo's error is not yet one clean power of h, the
two disagree by about the error that is left; and the spread between the
extrapolations at the integrator's nominal order 1 and at the observed order
(0 where they agree: MuJoCo's limit lies between them). Samples in the first ``SETTLE_TAUS`` slip time constants
after an input jump are left out: there MuJoCo's slip law (a first-order lag of
time constant ``tau = 2 h``) still carries ``exp(-t / tau)`` of the jump, an
error that is not a power of ``h`` and that extrapolation cannot remove (the
analytic engine takes the jump at once). So the tolerance comes from
the physics and the refinement, never from a measured error; it fails when the
engines converge to different answers, and also when the refinement does not
converge (the change from h/2 to h/4 is not below the change from h to h/2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agv_mj.compare.metrics import on_time_base


@dataclass(frozen=True)
class Budget:
    """One signal's budget (see module docstring); ``error`` is max |analytic - m(h)| at ``t_max_s``."""

    name: str
    error: float
    t_max_s: float
    rms: float
    disc: float
    limit: float
    order: float
    model_difference: float
    floor: float
    converges: bool
    note: str = ""

    @property
    def allowed(self) -> float:
        """The tolerance at the case's step: discretisation estimate + documented difference + floor."""
        return self.disc + self.model_difference + self.floor

    @property
    def ok(self) -> bool:
        return self.converges and self.limit <= self.model_difference + self.floor


def budget(name: str, a: np.ndarray, m: list[np.ndarray], model_difference: float = 0.0, note: str = "", t=None, keep=None) -> Budget:
    """The budget of signal ``name``: analytic ``a`` and MuJoCo ``m = [m(h), m(h/2), m(h/4)]`` on one time base ``t``.

    ``keep`` (a mask over the samples) leaves out the instants where an input
    jumps: there the analytic engine shows the inputs' right limit while
    MuJoCo's slip law takes a step to respond, at any step size.
    """
    if keep is not None:
        a, m, t = a[keep], [x[keep] for x in m], (t[keep] if t is not None else None)
    m1, m2, m4 = m
    d12, d24 = float(np.max(np.abs(m1 - m2))), float(np.max(np.abs(m2 - m4)))
    p = float(np.clip(np.log2(d12 / d24), 0.5, 3.0)) if d24 > 0 and d12 > 0 else 1.0
    star = m4 + (m4 - m2) / (2.0**p - 1.0)
    star12 = m2 + (m2 - m1) / (2.0**p - 1.0)
    scale = max(float(np.max(np.abs(a))), float(np.max(np.abs(m1))), 1e-300)
    # MuJoCo's integrator is first order: where the observed order is not 1, its limit lies between the extrapolations
    # at order 1 and at the observed order, so their spread is part of the uncertainty too (0 where p = 1).
    star1 = m4 + (m4 - m2)
    floor = max(0.5 * d24 / (2.0**p - 1.0), float(np.max(np.abs(star12 - star))), float(np.max(np.abs(star1 - star)))) + 1e-9 * scale
    err = np.abs(a - m1)
    k = int(np.argmax(err))
    return Budget(
        name=name,
        error=float(err[k]),
        t_max_s=float(t[k]) if t is not None else float("nan"),
        rms=float(np.sqrt(np.mean(err**2))),
        disc=float(np.max(np.abs(m1 - star))),
        limit=float(np.max(np.abs(a - star))),
        order=float(np.log2(d12 / d24)) if d24 > 0 and d12 > 0 else float("nan"),
        model_difference=model_difference,
        floor=floor,
        converges=d24 <= d12 or d12 <= floor,
        note=note,
    )


SETTLE_TAUS = 25.0  # exp(-25) = 1.4e-11 of a jump is left after this many slip time constants: below the floor's 1e-9


def at_jumps(t: np.ndarray, jumps, settle_s: float = 0.0) -> np.ndarray:
    """Mask of the samples that are neither at an input jump nor within ``settle_s`` after one."""
    keep = np.ones(len(t), dtype=bool)
    for tj in jumps:
        keep &= (t < tj - 1e-9) | (t > tj + settle_s + 1e-9)
    return keep


def signal_budgets(signals, a, ms, jumps=()) -> tuple[Budget, ...]:
    """Budgets of the case's signals (``SignalTolerance``) from the analytic trace and MuJoCo's three traces.

    Samples within :data:`SETTLE_TAUS` slip time constants (of the coarsest
    MuJoCo run) after an input jump are left out (module docstring).
    """
    t = a["time_s"]
    keep = at_jumps(t, jumps, SETTLE_TAUS * float(ms[0].meta.get("tau_slip_s") or 0.0))
    return tuple(budget(s.name, a[s.name], [on_time_base(t, m, s.name) for m in ms], s.model_difference, s.note, t, keep) for s in signals)


def pose_budget(final_pose, a, ms) -> tuple[Budget, Budget]:
    """Final position (distance) and yaw, budgeted like signals."""
    end = lambda tr: np.array([tr["X_m"][-1], tr["Y_m"][-1]])  # noqa: E731
    pa, pm = end(a), [end(m) for m in ms]
    d12, d24 = float(np.hypot(*(pm[0] - pm[1]))), float(np.hypot(*(pm[1] - pm[2])))
    p = float(np.clip(np.log2(d12 / d24), 0.5, 3.0)) if d24 > 0 and d12 > 0 else 1.0
    star = pm[2] + (pm[2] - pm[1]) / (2.0**p - 1.0)
    fl = 0.5 * d24 / (2.0**p - 1.0) + 1e-9 * max(float(np.hypot(*pa)), 1e-300)
    pos = Budget(
        "final position",
        float(np.hypot(*(pa - pm[0]))),
        float(a["time_s"][-1]),
        float("nan"),
        float(np.hypot(*(pm[0] - star))),
        float(np.hypot(*(pa - star))),
        float(np.log2(d12 / d24)) if d24 > 0 and d12 > 0 else float("nan"),
        final_pose.position_difference_m,
        fl,
        d24 <= d12 or d12 <= fl,
        final_pose.note,
    )
    yaw = budget(
        "final yaw",
        np.array([a["yaw_rad"][-1]]),
        [np.array([m["yaw_rad"][-1]]) for m in ms],
        final_pose.yaw_difference_rad,
        final_pose.note,
        a["time_s"][-1:],
    )
    return pos, yaw
