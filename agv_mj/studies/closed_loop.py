"""Closed-loop sweeps: every variant follows the sweep's path under the shipped controller, on each engine.

A sweep file with a ``[track]`` table is one (``docs/sweeps.md``). Each row is
one variant on one engine: its parameters, the tracking metrics and the
mission figures (:mod:`agv_mj.control.mission`) as columns, how far the two
engines' tracked points came apart, and a status (``ok``, ``diverged at ...``,
or why the variant could not run). The rows go through the same tasks, store
and backends as open-loop sweeps, so local and Ray runs give the same table.
"""

from __future__ import annotations

import math

from agv_mj.control.mission import mission_figures
from agv_mj.control.reference import reference_of
from agv_mj.control.run import compare_runs, track
from agv_mj.control.tracker import Gains
from agv_mj.errors import EngineError, SpecError

TRACK_METRICS = (
    "cross_track_rms_m",
    "cross_track_max_m",
    "heading_rms_rad",
    "peak_current_A",
    "final_along_error_m",
    "duration_s",
    "mechanical_drawn_J",
    "mechanical_drawn_per_metre_J_per_m",
    "max_friction_use",  # over the wheels with a friction-limited tyre (null: none, or MuJoCo)
)


def _metrics(run, spec) -> dict:
    m = run.metrics()
    f = mission_figures(run, spec)
    out = {k: float(m[k]) for k in TRACK_METRICS if k in m}
    out["duration_s"] = f["duration_s"]
    out["mechanical_drawn_J"] = f["mechanical_drawn_J"]
    per_m = f["mechanical_drawn_per_metre_J_per_m"]
    out["mechanical_drawn_per_metre_J_per_m"] = math.nan if per_m is None else per_m
    use = f["friction_use"]
    out["max_friction_use"] = max((w["max_friction_use"] for w in use.values()), default=None) if use else None  # null: none
    return out


def run_track_task(design, start: int, stop: int, engines) -> list[dict]:
    """Rows of variants ``start .. stop - 1`` of a closed-loop sweep (one per variant and engine)."""
    rows = []
    tol = design.file.sweep.tolerance_m
    for i in range(start, stop):
        var = design.variant(i)
        runs, results, status = {}, {}, "ok"
        try:
            spec, opts = design.build(var)
            reference = reference_of(design.track_path, design.speed_of(var), period_s=1.0 / Gains().rate_hz)  # track's gains
            for e in engines:
                runs[e] = run = track(spec, reference, e, model=opts["model"], analytic=opts["analytic"], mujoco=opts["mujoco"])
                results[e] = _metrics(run, spec)
                if run.time_s[-1] < reference.duration_s and status == "ok":
                    status = f"{e} diverged at t = {run.time_s[-1]:.4g} s"
        except (SpecError, EngineError) as ex:  # recorded in the rows (a bug in agv-mj is not: it propagates)
            status = "invalid: " + str(ex.problems[0]) if isinstance(ex, SpecError) else f"failed: {ex}"
        both = len(runs) == 2
        dis = compare_runs(runs)["point_distance_max_m"] if both else math.nan
        for e in engines:
            row = {"variant": i, "engine": e, **var}
            row.update(results.get(e, {k: math.nan for k in TRACK_METRICS}))
            row["disagreement_m"] = dis
            row["disagrees"] = bool(both and dis > tol)
            row["status"] = status
            rows.append(row)
    return rows
