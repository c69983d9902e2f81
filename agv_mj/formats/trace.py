"""Traces: the time series both engines write (same names, same units).

A trace is a table with one row per output time. Columns (ISO 8855, SI):

* ``time_s``; pose ``X_m``, ``Y_m``, ``yaw_rad``, ``roll_rad``;
* body velocities at the body-frame origin ``u_mps``, ``v_mps``, ``p_radps``, ``r_radps``;
* per unit ``<name>.slip_rad``, ``<name>.F_lat_N`` (across the wheel),
  ``<name>.F_long_N`` (along the heading: the ground's force on the wheel,
  i.e. drive minus rolling resistance minus what accelerates the wheel's spin),
  ``<name>.F_z_N``, ``<name>.omega_radps`` (wheel spin), ``<name>.steer_rad``
  (steering or caster angle relative to the body), ``<name>.current_A``.

Files: ``.csv`` (header row of column names) or ``.npz`` (one array per column).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from agv_mj.formats.files import atomic_write

SUFFIXES = (".csv", ".npz")
BODY_COLUMNS = ("time_s", "X_m", "Y_m", "yaw_rad", "roll_rad", "u_mps", "v_mps", "p_radps", "r_radps")
UNIT_COLUMNS = ("slip_rad", "F_lat_N", "F_long_N", "F_z_N", "omega_radps", "steer_rad", "current_A")


@dataclass(frozen=True)
class Trace:
    """Columns by name, each an array of shape ``(k,)``."""

    columns: dict
    units: tuple[str, ...]
    engine: str = "analytic"
    meta: dict = field(default_factory=dict, compare=False)  # what produced it: the engine's step and options
    # The engine's own configuration at the samples, for drawing (not written to files):
    # MuJoCo's ``qpos`` (k, nq) and the ideally steered forks' angles (k, n_ideal).
    states: dict | None = field(default=None, compare=False)

    @classmethod
    def from_arrays(
        cls, t, body: dict, per_unit: dict, units, engine: str, meta: dict | None = None, states: dict | None = None
    ) -> "Trace":
        """A trace from body columns (``(k,)`` each) and per-unit columns (``(k, n)`` each, unit order)."""
        cols = {"time_s": t, **{c: body[c] for c in BODY_COLUMNS[1:]}}
        for i, name in enumerate(units):
            for c in UNIT_COLUMNS:
                cols[f"{name}.{c}"] = per_unit[c][:, i]
        return cls(cols, tuple(units), engine, dict(meta or {}), states)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def names(self) -> list[str]:
        return list(self.columns)

    def to_dict(self) -> dict:
        """Column name -> list of floats (JSON-ready), with the engine and what produced the trace."""
        return {
            "engine": self.engine,
            "meta": dict(self.meta),
            "columns": {k: np.asarray(v, dtype=float).tolist() for k, v in self.columns.items()},
        }

    def to_pandas(self):
        """A ``pandas.DataFrame``, one column per trace column, indexed by ``time_s`` (``pip install agv-mj[dataframe]``)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Trace.to_pandas needs pandas: pip install 'agv-mj[dataframe]'") from None
        df = pd.DataFrame({k: np.asarray(v) for k, v in self.columns.items()})
        df.attrs.update({**{str(k): v for k, v in self.meta.items()}, "engine": self.engine})
        return df.set_index("time_s")

    def to_arrow(self):
        """A ``pyarrow.Table`` with the engine and options as schema metadata (``pip install agv-mj[dataframe]``)."""
        try:
            import pyarrow as pa
        except ImportError:
            raise ImportError("Trace.to_arrow needs pyarrow: pip install 'agv-mj[dataframe]'") from None
        meta = {**{str(k): str(v) for k, v in self.meta.items()}, "engine": self.engine}
        return pa.table({k: np.asarray(v) for k, v in self.columns.items()}).replace_schema_metadata(meta)

    def write(self, path: str | Path) -> Path:
        """Write ``.csv`` or ``.npz`` (by suffix), atomically: a failed write leaves no file."""
        path = Path(path)
        if path.suffix not in SUFFIXES:
            raise ValueError(f"trace file {path}: suffix {path.suffix!r} is not supported; valid choices: {', '.join(SUFFIXES)}")

        def write(tmp: Path) -> None:
            if path.suffix == ".npz":
                with open(tmp, "wb") as fh:
                    np.savez(fh, **self.columns)
            else:
                data = np.column_stack([self.columns[c] for c in self.columns])
                np.savetxt(tmp, data, delimiter=",", header=",".join(self.columns), comments="", fmt="%.9g")

        return atomic_write(path, write)

    @classmethod
    def read(cls, path: str | Path) -> "Trace":
        path = Path(path)
        if path.suffix == ".npz":
            with np.load(path) as z:
                cols = {k: z[k] for k in z.files}
        else:
            with open(path) as fh:
                header = fh.readline().strip().split(",")
            data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
            cols = {h: data[:, i] for i, h in enumerate(header)}
        units = tuple(dict.fromkeys(k.split(".")[0] for k in cols if "." in k))
        return cls(cols, units)
