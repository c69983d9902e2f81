"""The sweep file: a vehicle, a run length, and the values each varied parameter takes.

::

    [sweep]
    model = "../models/concic3.toml"
    duration_s = 3.0
    [grid]
    "inputs.current_A.front.after" = [2.0, 4.0]
    "units.front.cornering_stiffness_N_per_rad" = [3000.0, 5000.0]

Every combination of the grid is one variant; a key is a path into the
vehicle file, with ``units.<name>`` selecting the unit of that name.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from agv_mj.formats.declare import Scalars, decl


@dataclass(frozen=True, kw_only=True)
class SweepHeader:
    """What is varied."""

    model: str = decl(doc="Vehicle file, relative to the sweep file.")
    duration_s: float | None = decl(None, doc="Run length (default: the vehicle's inputs.duration_s).", gt=0)


@dataclass(frozen=True, kw_only=True)
class SweepFile:
    """A sweep."""

    sweep: SweepHeader = decl(doc="The vehicle and the run.")
    grid: Mapping[str, Scalars] = decl(doc="Parameter path = [values]; every combination is a variant.", max_items=10_000)

    def check(self):
        return [] if self.grid else [(("grid",), None, "is required: at least one key = [values]")]
