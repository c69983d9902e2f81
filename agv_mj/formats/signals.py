"""Input signals of time and the input schedule of a run (the ``[inputs]`` table).

A signal is an immutable declared dataclass, callable on a float or an array
of times (shape ``(k,)`` in, ``(k,)`` out): ``constant``, ``step``, ``ramp``,
``table`` (piecewise linear) and ``sine``. A :class:`Schedule` groups the
signals of one run by unit name: motor currents (or voltages) of driven units
and steering angles of steered units; units not named get 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Annotated, ClassVar, Mapping

import numpy as np

from agv_mj.formats.declare import Tagged, decl, register_tagged


class Signal:
    """Base of the signal types, with constructors for Python users (``Signal.step(4.0, time_s=0.5)``)."""

    TAG: ClassVar[str]
    SCALED: ClassVar[tuple[str, ...]] = ()  # fields that scale with the signal's value

    @property
    def type(self) -> str:
        return self.TAG

    def scaled(self, k: float) -> "Signal":
        """The signal multiplied by ``k`` (frame conversion)."""
        return replace(self, **{f: _scale(getattr(self, f), k) for f in self.SCALED})

    def peak(self) -> float:
        """The largest ``|u(t)|`` (the value fields' largest magnitude; a sine's offset plus amplitude)."""
        vals = [x for f in self.SCALED for x in (getattr(self, f) if isinstance(getattr(self, f), tuple) else (getattr(self, f),))]
        return max((abs(x) for x in vals), default=0.0)

    def check(self) -> list[tuple[tuple, object, str]]:
        return []

    def jumps(self) -> tuple[float, ...]:
        """Times where the signal jumps (its left and right limits differ); continuous signals have none."""
        return ()

    def rate(self, t):
        """The right derivative at ``t`` (0 for constants and steps: a jump is an impulse, handled where it happens)."""
        return np.zeros_like(np.asarray(t, dtype=float))

    @staticmethod
    def constant(value: float) -> "Constant":
        return Constant(value=float(value))

    @staticmethod
    def step(after: float, *, time_s: float = 0.0, before: float = 0.0) -> "Step":
        return Step(time_s=float(time_s), before=float(before), after=float(after))

    @staticmethod
    def ramp(to: float, *, end_s: float, start_s: float = 0.0, frm: float = 0.0) -> "Ramp":
        return Ramp(start_s=float(start_s), end_s=float(end_s), from_=float(frm), to=float(to))

    @staticmethod
    def table(time_s, value) -> "Table":
        return Table(time_s=tuple(map(float, time_s)), value=tuple(map(float, value)))

    @staticmethod
    def sine(amplitude: float, frequency_hz: float, *, phase_rad=0.0, offset=0.0, start_s=0.0) -> "Sine":
        return Sine(
            amplitude=float(amplitude),
            frequency_hz=float(frequency_hz),
            phase_rad=float(phase_rad),
            offset=float(offset),
            start_s=float(start_s),
        )


def _scale(v, k):
    return tuple(k * x for x in v) if isinstance(v, tuple) else k * v


@dataclass(frozen=True, kw_only=True)
class Constant(Signal):
    """u(t) = value."""

    TAG: ClassVar[str] = "constant"
    SCALED: ClassVar[tuple[str, ...]] = ("value",)
    value: float = decl(doc="Value.")

    def __call__(self, t):
        return np.full_like(np.asarray(t, dtype=float), self.value)


@dataclass(frozen=True, kw_only=True)
class Step(Signal):
    """u(t) = before for t < time_s, else after."""

    TAG: ClassVar[str] = "step"
    SCALED: ClassVar[tuple[str, ...]] = ("before", "after")
    time_s: float = decl(0.0, doc="Step time.", ge=0)
    before: float = decl(0.0, doc="Value before the step.")
    after: float = decl(doc="Value from the step on.")

    def __call__(self, t):
        return np.where(np.asarray(t, dtype=float) < self.time_s, self.before, self.after)

    def jumps(self) -> tuple[float, ...]:
        return (self.time_s,) if self.before != self.after else ()


@dataclass(frozen=True, kw_only=True)
class Ramp(Signal):
    """Linear from `from` at start_s to `to` at end_s, held outside."""

    TAG: ClassVar[str] = "ramp"
    SCALED: ClassVar[tuple[str, ...]] = ("from_", "to")
    start_s: float = decl(0.0, doc="Ramp start.", ge=0)
    end_s: float = decl(doc="Ramp end (> start_s).", gt=0)
    from_: float = decl(0.0, doc="Value up to start_s.", key="from")
    to: float = decl(doc="Value from end_s on.")

    def check(self):
        return [] if self.end_s > self.start_s else [((), None, f"end_s = {self.end_s} must be > start_s = {self.start_s}")]

    def __call__(self, t):
        s = np.clip((np.asarray(t, dtype=float) - self.start_s) / (self.end_s - self.start_s), 0.0, 1.0)
        return self.from_ + s * (self.to - self.from_)

    def rate(self, t):
        t = np.asarray(t, dtype=float)
        return np.where((t >= self.start_s) & (t < self.end_s), (self.to - self.from_) / (self.end_s - self.start_s), 0.0)


@dataclass(frozen=True, kw_only=True)
class Table(Signal):
    """Piecewise linear through (time_s[k], value[k]), held outside."""

    TAG: ClassVar[str] = "table"
    SCALED: ClassVar[tuple[str, ...]] = ("value",)
    time_s: tuple[float, ...] = decl(doc="Increasing sample times.", max_items=100_000)
    value: tuple[float, ...] = decl(doc="Values, one per time.", max_items=100_000)

    def check(self):
        t, v = self.time_s, self.value
        if len(t) != len(v):
            return [((), None, f"time_s has {len(t)} entries but value has {len(v)}; they must match")]
        if any(b <= a for a, b in zip(t, t[1:])):
            return [((), None, f"time_s = {list(t)} must be strictly increasing")]
        return []

    def __call__(self, t):
        return np.interp(np.asarray(t, dtype=float), self.time_s, self.value)

    def rate(self, t):
        x, y = np.asarray(self.time_s, dtype=float), np.asarray(self.value, dtype=float)
        t = np.asarray(t, dtype=float)
        if len(x) < 2:
            return np.zeros_like(t)
        k = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)  # x[k] <= t < x[k + 1]
        return np.where((t >= x[0]) & (t < x[-1]), (y[k + 1] - y[k]) / (x[k + 1] - x[k]), 0.0)


@dataclass(frozen=True, kw_only=True)
class Sine(Signal):
    """u(t) = offset + amplitude * sin(2 pi frequency_hz t + phase_rad), from start_s on."""

    TAG: ClassVar[str] = "sine"
    SCALED: ClassVar[tuple[str, ...]] = ("amplitude", "offset")
    amplitude: float = decl(doc="Amplitude.")
    frequency_hz: float = decl(doc="Frequency.", gt=0)
    phase_rad: float = decl(0.0, doc="Phase.")
    offset: float = decl(0.0, doc="Offset.")
    start_s: float = decl(0.0, doc="Time before which the signal is `offset`.", ge=0)

    def jumps(self) -> tuple[float, ...]:
        return (self.start_s,) if self.start_s > 0 and math.sin(self.phase_rad) != 0 and self.amplitude != 0 else ()

    def peak(self) -> float:
        return abs(self.offset) + abs(self.amplitude)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        w = 2.0 * math.pi * self.frequency_hz
        val = self.offset + self.amplitude * np.sin(w * t + self.phase_rad)
        return np.where(t < self.start_s, self.offset, val)

    def rate(self, t):
        t = np.asarray(t, dtype=float)
        w = 2.0 * math.pi * self.frequency_hz
        return np.where(t < self.start_s, 0.0, self.amplitude * w * np.cos(w * t + self.phase_rad))


AnySignal = register_tagged(Annotated[Constant | Step | Ramp | Table | Sine, Tagged("type", "The signal's shape.")])
SIGNAL_TYPES = ("constant", "step", "ramp", "table", "sine")


@dataclass(frozen=True, kw_only=True)
class Schedule:
    """Input schedule: motor currents and steering angles as functions of time."""

    duration_s: float = decl(5.0, doc="Default simulation length.", gt=0)
    current_A: Mapping[str, AnySignal] = decl({}, doc="Motor current per driven unit name.")
    voltage_V: Mapping[str, AnySignal] = decl({}, doc="Motor voltage per driven unit name (needs back-EMF data).")
    steer_rad: Mapping[str, AnySignal] = decl({}, doc="Steering angle per steered unit name.")
    brake_Nm: Mapping[str, AnySignal] = decl(
        {}, doc="Brake torque on the wheel per unit name (N m, its magnitude; friction-limited where the tyre has slip_stiffness_N)."
    )

    def __post_init__(self):
        for name in ("current_A", "voltage_V", "steer_rad", "brake_Nm"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))

    def jumps(self, groups=("current_A", "voltage_V", "steer_rad", "brake_Nm")) -> tuple[float, ...]:
        """Sorted times where any signal of ``groups`` jumps (t = 0 included: the inputs step from rest)."""
        out = {0.0}
        for g in groups:
            for sig in getattr(self, g).values():
                out.update(sig.jumps())
        return tuple(sorted(out))

    def scaled_steering(self, k: float) -> "Schedule":
        """The schedule with every steering signal multiplied by ``k`` (frame conversion)."""
        return replace(self, steer_rad={n: s.scaled(k) for n, s in self.steer_rad.items()})
