"""Integrators of the analytic engine: classical RK4 and adaptive Dormand-Prince 5(4), over a batch."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from agv_mj.errors import EngineError
from agv_mj.formats.options import AnalyticOptions
from agv_mj.formats.signals import Signal
from agv_mj.vehicle import stability


class InputArrays:
    """Schedules evaluated as arrays ``(B, n)`` for a model (one schedule per batch member)."""

    def __init__(self, model, schedules: list):
        for sch in schedules:
            model.vehicle.check_schedule(sch)  # the one input check of both engines
        self.model = model
        self.schedules = schedules
        self.has_voltage = any(s.voltage_V for s in schedules)
        self.has_brake = any(s.brake_Nm for s in schedules)
        # Steering that moves between its jumps (ramps, tables, sines) has a rate; constants and steps have none.
        self.has_steer_rate = any(type(sig).rate is not Signal.rate for s in schedules for sig in s.steer_rad.values())
        self._last_t, self._last = None, None
        # (batch member, unit column, signal) of each input group, looked up once: RK4 evaluates them three times a step.
        col = {name: j for j, name in enumerate(model.names)}
        self._signals = {
            group: [(b, col[name], sig) for b, sch in enumerate(schedules) for name, sig in getattr(sch, group).items()]
            for group in ("steer_rad", "current_A", "voltage_V", "brake_Nm")
        }

    def _eval(self, group: str, t: float, fill: float = 0.0, rate: bool = False) -> np.ndarray:
        out = np.full((len(self.schedules), self.model.n), fill)
        for b, j, sig in self._signals[group]:
            out[b, j] = float(sig.rate(t) if rate else sig(t))
        return out

    def at(self, t: float):
        """``(steer, current, voltage or None, steer rate or None, brake or None)`` at ``t`` (the last time is cached: RK4 asks twice).

        ``voltage`` is NaN for the units whose motor is driven by its current.
        """
        if self._last_t != t:
            volt = self._eval("voltage_V", t, np.nan) if self.has_voltage else None
            rate = self._eval("steer_rad", t, rate=True) if self.has_steer_rate else None
            brake = self._eval("brake_Nm", t) if self.has_brake else None
            self._last = (self._eval("steer_rad", t), self._eval("current_A", t), volt, rate, brake)
            self._last_t = t
        return self._last


def just_before(t: float) -> float:
    """The last double before ``t``: a step ending at ``t`` sees the inputs' left limit there (a jump at ``t`` starts the next step)."""
    return float(np.nextafter(t, -np.inf))


def rk4_step(model, q, t, dt, inputs: InputArrays, t_next: float | None = None):
    """One classical RK4 step for the batch ``q`` (``(B, nstate)``) from ``t`` to ``t_next`` (default ``t + dt``)."""
    f = lambda tt, qq: model.rhs(qq, *inputs.at(tt))  # noqa: E731
    k1 = f(t, q)
    k2 = f(t + dt / 2, q + dt / 2 * k1)
    k3 = f(t + dt / 2, q + dt / 2 * k2)
    k4 = f(just_before(t + dt if t_next is None else t_next), q + dt * k3)
    return q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


# Dormand-Prince 5(4) tableau.
_DP_C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1])
_DP_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
]
_DP_B5 = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
_DP_B4 = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])


def _dp_step(f, t, q, dt):
    ks = []
    for i in range(7):
        qi = q + dt * sum(a * k for a, k in zip(_DP_A[i], ks)) if i else q
        ks.append(f(just_before(t + dt) if _DP_C[i] == 1 else t + _DP_C[i] * dt, qi))
    q5 = q + dt * sum(b * k for b, k in zip(_DP_B5, ks))
    q4 = q + dt * sum(b * k for b, k in zip(_DP_B4, ks))
    return q5, q5 - q4


def resolved(model, options: AnalyticOptions, schedule=None) -> AnalyticOptions:
    """``options`` with the step chosen (the longest stable one) where none was given; a given RK4 step beyond the limit is refused.

    ``schedule``: the run's inputs (its brakes stiffen the spins at rest)."""
    v = model.vehicle
    if options.dt_s is None:
        return replace(options, dt_s=v.stable_step(stability.RK4_LIMIT, schedule) if options.method == "rk4" else stability.BASE_STEP_S)
    if options.method == "rk4" and options.check_step:
        problem = v.step_problem(options.dt_s, stability.RK4_LIMIT, "dt_s", schedule)
        if problem:
            raise EngineError(problem + ", or the adaptive rk45")
    return options


def integrate(
    model,
    inputs: InputArrays,
    duration_s: float,
    *,
    options: AnalyticOptions = AnalyticOptions(),
    output_dt_s: float = 0.01,
    q0=None,
    progress=None,
):
    """Integrate the batch from ``q0`` (default: at rest) for ``duration_s``.

    ``options.method``: ``"rk4"`` (fixed step ``dt_s``) or ``"rk45"``
    (Dormand-Prince with error control: each step keeps
    ``|err| <= atol + rtol |q|`` in every component; ``dt_s`` is the first
    trial step). Returns ``(t, q)`` sampled every ``output_dt_s``: shapes
    ``(k,)`` and ``(k, B, nstate)``. ``progress(frac)`` is called now and then.
    """
    options = resolved(model, options, list(inputs.schedules))
    dt_s, rtol, atol = options.dt_s, options.rtol, options.atol
    B = len(inputs.schedules)
    q = model.initial_state(B) if q0 is None else np.array(q0, dtype=float).reshape(B, model.nstate)
    n_out = int(round(duration_s / output_dt_s))
    t_out = np.arange(n_out + 1) * output_dt_s
    Q = np.empty((n_out + 1, B, model.nstate))
    Q[0] = q
    # Steps end where an input jumps; an ideal steering jump re-matches the wheels' spin there.
    jumps = np.array(sorted(set().union(*(s.jumps() for s in inputs.schedules))))
    steer_jumps = set().union(*(s.jumps(("steer_rad",)) for s in inputs.schedules))
    t = 0.0
    f = lambda tt, qq: model.rhs(qq, *inputs.at(tt))  # noqa: E731
    h = dt_s
    for j in range(1, n_out + 1):
        t0, t_end = t, float(t_out[j])
        inside = jumps[(jumps > t0) & (jumps < t_end)]
        if options.method == "rk4":
            steps = max(1, int(round(output_dt_s / dt_s)))
            marks = sorted({t0 + k * (t_end - t0) / steps for k in range(steps)} | set(inside.tolist()))
            for k, t in enumerate(marks):
                if t in steer_jumps and t > 0:
                    q = model.steering_jump(q, inputs.at(just_before(t))[0], inputs.at(t)[0])
                t_next = marks[k + 1] if k + 1 < len(marks) else t_end
                q = rk4_step(model, q, t, t_next - t, inputs, t_next)
        else:
            stops = [*inside.tolist(), t_end]
            matched = None
            while t < t_end - 1e-14:
                if t in steer_jumps and t > 0 and t != matched:  # once, even when the step there is rejected
                    q = model.steering_jump(q, inputs.at(just_before(t))[0], inputs.at(t)[0])
                    matched = t
                stop = next(x for x in stops if x > t + 1e-14)
                hh = min(h, stop - t)
                q_new, err = _dp_step(f, t, q, hh)
                scale = atol + rtol * np.maximum(np.abs(q), np.abs(q_new))
                e = float(np.max(np.abs(err) / scale)) if q.size else 0.0
                if e <= 1.0 or hh < 1e-10:
                    t = stop if hh == stop - t else t + hh
                    q = q_new
                h = hh * min(5.0, max(0.2, 0.9 * (e + 1e-16) ** -0.2))
        t = t_end
        Q[j] = q
        if not np.all(np.isfinite(q)):
            raise EngineError(f"the state became non-finite at t = {t_end:.4g} s")
        if progress is not None and (j % 50 == 0 or j == n_out):
            progress(j / n_out)
    return t_out, Q
