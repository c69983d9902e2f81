"""Input signals of time: constant, step, ramp, piecewise-linear table, sine.

A :class:`Signal` is immutable and callable on a float or an array of times
(shape ``(k,)`` in, ``(k,)`` out). :class:`Schedule` groups the signals of one
run: motor currents (or voltages) per driven unit and steering angles per
steered unit, keyed by unit name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np

SIGNAL_TYPES = ("constant", "step", "ramp", "table", "sine")


@dataclass(frozen=True)
class Signal:
    """A scalar function of time ``t`` [s].

    ``params`` holds the type's fields exactly as in the file format
    (see ``docs/spec.md``, section *inputs*).
    """

    type: str
    params: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self):
        if self.type not in SIGNAL_TYPES:
            raise ValueError(f"signal type {self.type!r} is not one of {', '.join(SIGNAL_TYPES)}")
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))

    # Convenience constructors for Python users.
    @classmethod
    def constant(cls, value: float) -> "Signal":
        return cls("constant", {"value": float(value)})

    @classmethod
    def step(cls, after: float, *, time_s: float = 0.0, before: float = 0.0) -> "Signal":
        return cls("step", {"time_s": float(time_s), "before": float(before), "after": float(after)})

    @classmethod
    def ramp(cls, to: float, *, end_s: float, start_s: float = 0.0, frm: float = 0.0) -> "Signal":
        return cls("ramp", {"start_s": float(start_s), "end_s": float(end_s), "from": float(frm), "to": float(to)})

    @classmethod
    def table(cls, time_s, value) -> "Signal":
        return cls("table", {"time_s": tuple(map(float, time_s)), "value": tuple(map(float, value))})

    @classmethod
    def sine(cls, amplitude: float, frequency_hz: float, *, phase_rad=0.0, offset=0.0, start_s=0.0) -> "Signal":
        return cls(
            "sine",
            {
                "amplitude": float(amplitude),
                "frequency_hz": float(frequency_hz),
                "phase_rad": float(phase_rad),
                "offset": float(offset),
                "start_s": float(start_s),
            },
        )

    def scaled(self, k: float) -> "Signal":
        """The signal multiplied by ``k`` (used by frame conversion)."""
        p = dict(self.params)
        for key in ("value", "before", "after", "from", "to", "amplitude", "offset"):
            if key in p:
                p[key] = k * p[key]
        if self.type == "table":
            p["value"] = tuple(k * v for v in p["value"])
        return Signal(self.type, p)

    def problems(self) -> list[str]:
        """Consistency problems that a field-by-field check cannot see."""
        p = self.params
        out = []
        if self.type == "ramp" and not p["end_s"] > p["start_s"]:
            out.append(f"end_s = {p['end_s']} must be > start_s = {p['start_s']}")
        if self.type == "table":
            t, v = p["time_s"], p["value"]
            if len(t) != len(v):
                out.append(f"time_s has {len(t)} entries but value has {len(v)}; they must match")
            elif any(b <= a for a, b in zip(t, t[1:])):
                out.append(f"time_s = {list(t)} must be strictly increasing")
        return out

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        p = self.params
        if self.type == "constant":
            return np.full_like(t, p["value"])
        if self.type == "step":
            return np.where(t < p["time_s"], p["before"], p["after"])
        if self.type == "ramp":
            s = np.clip((t - p["start_s"]) / (p["end_s"] - p["start_s"]), 0.0, 1.0)
            return p["from"] + s * (p["to"] - p["from"])
        if self.type == "table":
            return np.interp(t, p["time_s"], p["value"])
        # sine
        w = 2.0 * math.pi * p["frequency_hz"]
        val = p["offset"] + p["amplitude"] * np.sin(w * t + p["phase_rad"])
        return np.where(t < p["start_s"], p["offset"], val)


@dataclass(frozen=True)
class Schedule:
    """Inputs of one run, keyed by unit name. Units not named get 0."""

    duration_s: float = 5.0
    current_A: Mapping[str, Signal] = field(default_factory=dict)
    voltage_V: Mapping[str, Signal] = field(default_factory=dict)
    steer_rad: Mapping[str, Signal] = field(default_factory=dict)

    def __post_init__(self):
        for name in ("current_A", "voltage_V", "steer_rad"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))


def signal_from_table(d: Mapping) -> Signal:
    """Build a :class:`Signal` from an already-validated file table."""
    params = {k: v for k, v in d.items() if k != "type"}
    return Signal(d["type"], params)
