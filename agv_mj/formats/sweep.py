"""The sweep file: a vehicle, a run length, and the values each varied parameter takes.

::

    [sweep]
    model = "../models/concic3.toml"
    duration_s = 3.0
    samples = 100            # random samples (with [random])
    seed = 1
    [grid]                   # every combination
    "inputs.current_A.front.after" = [2.0, 4.0]
    [list]                   # varied together, row by row (equal lengths)
    "units.front.cornering_stiffness_N_per_rad" = [3000.0, 5000.0]
    "units.rear.cornering_stiffness_N_per_rad" = [3000.0, 5000.0]
    [random]                 # sampled: uniform, normal or Latin hypercube
    "body.mass_kg" = { dist = "lhs", low = 100.0, high = 300.0 }

The variants are every grid combination, times every list row, times every
random sample (the same samples for each grid and list combination: common
random numbers). A key is a path into the vehicle file (``units.<name>``
selects the unit of that name) or an engine option: ``options.model.<key>``,
``options.analytic.<key>``, ``options.mujoco.<key>``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, ClassVar, Mapping

from agv_mj.formats.declare import Scalars, Tagged, decl, register_tagged

MAX_VARIANTS = 1_000_000


@dataclass(frozen=True, kw_only=True)
class _Bounded:
    low: float = decl(doc="Lower bound.")
    high: float = decl(doc="Upper bound.")

    def check(self):
        return [] if self.high > self.low else [(("high",), self.high, f"must be > low = {self.low}")]


@dataclass(frozen=True, kw_only=True)
class Uniform(_Bounded):
    TAG: ClassVar[str] = "uniform"
    dist: ClassVar[str] = "uniform"


@dataclass(frozen=True, kw_only=True)
class Normal:
    TAG: ClassVar[str] = "normal"
    dist: ClassVar[str] = "normal"
    mean: float = decl(doc="Mean.")
    std: float = decl(doc="Standard deviation.", gt=0)


@dataclass(frozen=True, kw_only=True)
class LatinHypercube(_Bounded):
    TAG: ClassVar[str] = "lhs"
    dist: ClassVar[str] = "lhs"


Distribution = register_tagged(
    Annotated[
        Uniform | Normal | LatinHypercube,
        Tagged(
            "dist",
            "How the parameter is sampled: uniform, normal, or Latin hypercube (one sample in each of `samples` equal "
            "strata, strata shuffled per parameter).",
        ),
    ]
)


@dataclass(frozen=True, kw_only=True)
class SweepHeader:
    """What is varied, and how the work is cut."""

    model: str = decl(doc="Vehicle file, relative to the sweep file.")
    duration_s: float | None = decl(None, doc="Run length (default: the vehicle's inputs.duration_s).", gt=0, le=1e4)
    samples: int = decl(1, doc="Random samples per grid and list combination (with [random]).", ge=1, le=MAX_VARIANTS)
    seed: int = decl(0, doc="Seed of the random samples (numpy's PCG64).", ge=0)
    chunk: int = decl(32, doc="Variants per task: each task runs their MuJoCo and analytic batches.", ge=1, le=100_000)
    tolerance_m: float = decl(0.01, doc="The engines disagree where their final positions lie further apart than this.", gt=0)


@dataclass(frozen=True, kw_only=True)
class TrackTable:
    """A closed-loop sweep: every variant follows a path under the shipped controller (``agv-mj track``)."""

    path: str = decl(doc="Path file, relative to the sweep file, or the name of a shipped path (paths/*.toml).")
    speed_mps: float | None = decl(None, doc="Cruise speed (default: the path's); vary it as the key track.speed_mps.", ge=1e-3, le=100.0)


@dataclass(frozen=True, kw_only=True)
class SweepFile:
    """A sweep."""

    sweep: SweepHeader = decl(doc="The vehicle, the run and the task size.")
    track: TrackTable | None = decl(None, doc="Makes it a closed-loop sweep: the tracking metrics and mission figures are the columns.")
    grid: Mapping[str, Scalars] = decl({}, doc="Parameter path = [values]; every combination is a variant.", max_items=100)
    list: Mapping[str, Scalars] = decl({}, doc="Parameter path = [values]; varied together, row by row (all of one length).", max_items=100)
    random: Mapping[str, Distribution] = decl({}, doc="Parameter path = {dist = ...}; sampled `samples` times with `seed`.", max_items=100)

    def count(self) -> int:
        n = 1
        for v in self.grid.values():
            n *= len(v)
        if self.list:
            n *= len(next(iter(self.list.values())))
        return n * (self.sweep.samples if self.random else 1)

    def check(self):
        out = []
        if not (self.grid or self.list or self.random):
            out.append((("grid",), None, "is required: at least one key = [values] in [grid], [list] or [random]"))
        lengths = {k: len(v) for k, v in self.list.items()}
        if len(set(lengths.values())) > 1:
            first = next(iter(lengths))
            for k, n in lengths.items():
                if n != lengths[first]:
                    out.append(
                        (
                            ("list", k),
                            n,
                            f"has {n} values, {first!r} has {lengths[first]}: list parameters vary together and need one length",
                        )
                    )
        seen = {}
        for table in ("grid", "list", "random"):
            for k in getattr(self, table):
                if k in seen:
                    out.append(((table, k), None, f"is also varied in [{seen[k]}]"))
                seen[k] = table
        if self.sweep.samples > 1 and not self.random:
            out.append((("sweep", "samples"), self.sweep.samples, "needs a [random] table to sample"))
        if not out and self.count() > MAX_VARIANTS:
            out.append((("sweep",), self.count(), f"variants: at most {MAX_VARIANTS}"))
        return out
