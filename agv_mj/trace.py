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

from dataclasses import dataclass
from pathlib import Path

import numpy as np

BODY_COLUMNS = ("time_s", "X_m", "Y_m", "yaw_rad", "roll_rad", "u_mps", "v_mps", "p_radps", "r_radps")
UNIT_COLUMNS = ("slip_rad", "F_lat_N", "F_long_N", "F_z_N", "omega_radps", "steer_rad", "current_A")


@dataclass(frozen=True)
class Trace:
    """Columns by name, each an array of shape ``(k,)``."""

    columns: dict
    units: tuple[str, ...]
    engine: str = "analytic"

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def names(self) -> list[str]:
        return list(self.columns)

    @classmethod
    def from_states(cls, model, inputs, t: np.ndarray, Q: np.ndarray, engine: str = "analytic") -> "Trace":
        """Evaluate wheel quantities of the analytic model at the sampled states ``Q`` (``(k, nstate)``)."""
        from agv_mj.analytic import IPHI, IP, IR, ITH, IU, IV, IX, IY

        cols = {
            "time_s": t,
            "X_m": Q[:, IX],
            "Y_m": Q[:, IY],
            "yaw_rad": Q[:, ITH],
            "roll_rad": Q[:, IPHI],
            "u_mps": Q[:, IU],
            "v_mps": Q[:, IV],
            "p_radps": Q[:, IP],
            "r_radps": Q[:, IR],
        }
        per = {c: np.zeros((len(t), model.n)) for c in UNIT_COLUMNS}
        for j, tj in enumerate(t):
            steer, current, volt = inputs.at(float(tj))
            _, w, fo, F_z = model.evaluate(Q[j : j + 1], steer, current, volt)
            per["slip_rad"][j] = fo["alpha"][0]
            per["F_lat_N"][j] = fo["F_n"][0]
            per["F_long_N"][j] = fo["F_ground_long"][0]
            per["F_z_N"][j] = F_z[0]
            per["omega_radps"][j] = fo["omega"][0]
            per["steer_rad"][j] = w["psi"][0]
            per["current_A"][j] = fo["current"][0]
        for i, name in enumerate(model.names):
            for c in UNIT_COLUMNS:
                cols[f"{name}.{c}"] = per[c][:, i]
        return cls(cols, tuple(model.names), engine)

    def write(self, path: str | Path) -> Path:
        """Write ``.csv`` or ``.npz`` (by suffix), atomically: a failed write leaves no file."""
        path = Path(path)
        tmp = path.with_name(path.name + ".part")
        if path.suffix == ".npz":
            with open(tmp, "wb") as fh:
                np.savez(fh, **self.columns)
        elif path.suffix == ".csv":
            data = np.column_stack([self.columns[c] for c in self.columns])
            np.savetxt(tmp, data, delimiter=",", header=",".join(self.columns), comments="", fmt="%.9g")
        else:
            raise ValueError(f"trace file {path}: suffix {path.suffix!r} is not supported; valid choices: .csv, .npz")
        tmp.replace(path)
        return path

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
