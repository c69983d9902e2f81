"""Sweeps: variants of a vehicle by grid, list and random sampling, run on both engines in tasks.

A :class:`Design` is the sweep file made concrete: the table of parameter
values (one row per variant, in a fixed order), built without running
anything. Variants are cut into tasks of ``chunk`` consecutive variants; a
task (:func:`run_task`) builds its variants' vehicles, runs the MuJoCo
rollout batch and the analytic batch, and returns one row per variant and
engine with the summary metrics and the engines' disagreement. Tasks are
pure functions of (sweep file, range): any backend may run them, in any
order, any number of times (a retried task gives the same rows).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from agv_mj.control.reference import load_path
from agv_mj.engines import NAMES, simulate_batch
from agv_mj.errors import EngineError, Problem, SpecError
from agv_mj.formats.files import read_toml
from agv_mj.formats.options import AnalyticOptions, ModelOptions, MujocoOptions
from agv_mj.formats.shipped import resolve
from agv_mj.formats.signals import Schedule
from agv_mj.formats.sweep import LatinHypercube, Normal, SweepFile, Uniform
from agv_mj.formats.trace import Trace
from agv_mj.formats.validate import did_you_mean, parse, revalidate
from agv_mj.vehicle.load import parse_spec, set_path

OPTION_GROUPS = {"model": ModelOptions, "analytic": AnalyticOptions, "mujoco": MujocoOptions}
ENGINES = NAMES


def sample(dist, n: int, rng: np.random.Generator) -> np.ndarray:
    if isinstance(dist, Uniform):
        return rng.uniform(dist.low, dist.high, n)
    if isinstance(dist, Normal):
        return rng.normal(dist.mean, dist.std, n)
    assert isinstance(dist, LatinHypercube)
    strata = (rng.permutation(n) + rng.uniform(0.0, 1.0, n)) / n
    return dist.low + (dist.high - dist.low) * strata


@dataclass(frozen=True)
class Design:
    path: Path
    sha256: str
    model_path: Path
    base: dict
    file: SweepFile
    keys: tuple[str, ...]
    values: dict  # key -> (n,) array of that parameter's value per variant
    duration_s: float
    track_path: object = None  # closed-loop sweeps: the PathFile every variant follows

    @property
    def n(self) -> int:
        return len(next(iter(self.values.values())))

    @property
    def chunk(self) -> int:
        return self.file.sweep.chunk

    def variant(self, i: int) -> dict:
        return {k: _py(self.values[k][i]) for k in self.keys}

    def tasks(self) -> list[tuple[int, int]]:
        c = self.chunk
        return [(a, min(a + c, self.n)) for a in range(0, self.n, c)]

    def build(self, var: dict):
        """``(spec, options by group)`` of one variant."""
        doc = copy.deepcopy(self.base)
        opts = {g: cls() for g, cls in OPTION_GROUPS.items()}
        for k, v in var.items():
            if k == SPEED_KEY:
                continue  # the closed loop's speed (speed_of), not the vehicle's
            if k.startswith("options."):
                _, group, field_name = k.split(".", 2)
                opts[group] = replace(opts[group], **{field_name: v})
            else:
                set_path(doc, k, v, str(self.path), f"variant {var}")
        spec = parse_spec(doc, file=f"{self.model_path} with {var}")
        for o in opts.values():
            revalidate(o, f"{self.path}: variant {var}")
        return spec, opts

    def speed_of(self, var: dict) -> float | None:
        """A closed-loop variant's cruise speed: its own (track.speed_mps), else the [track] table's, else the path's."""
        return var.get(SPEED_KEY, self.file.track.speed_mps if self.file.track else None)


SPEED_KEY = "track.speed_mps"  # the one closed-loop key a sweep can vary


def _py(x):
    return x.item() if isinstance(x, np.generic) else x


def _key_problems(file: str, sf: SweepFile) -> list[Problem]:
    out = []
    for table in ("grid", "list", "random"):
        for k in getattr(sf, table):
            if k.startswith("track."):
                if k != SPEED_KEY:
                    out.append(Problem(file, f"{table}.{k}", None, "is no closed-loop key", choices=(SPEED_KEY,)))
                elif sf.track is None:
                    out.append(Problem(file, f"{table}.{k}", None, "needs a [track] table (path = ...): it varies the closed loop's speed"))
                else:
                    vals = [getattr(sf, table)[k]] if table == "random" else list(getattr(sf, table)[k])
                    bad = [v for v in vals if not isinstance(v, (int, float)) or isinstance(v, bool) or not 1e-3 <= v <= 100]
                    if table != "random" and bad:
                        out.append(Problem(file, f"{table}.{k}", bad[0], "must be a speed >= 0.001 and <= 100 m/s"))
            elif k.startswith("options."):
                parts = k.split(".")
                if len(parts) != 3 or parts[1] not in OPTION_GROUPS:
                    out.append(Problem(file, f"{table}.{k}", None, "an option key is options.<group>.<key>", choices=tuple(OPTION_GROUPS)))
                elif parts[2] not in OPTION_GROUPS[parts[1]].__dataclass_fields__:
                    names = sorted(OPTION_GROUPS[parts[1]].__dataclass_fields__)
                    out.append(
                        Problem(
                            file, f"{table}.{k}", None, f"is no {parts[1]} option", choices=tuple(names), hint=did_you_mean(parts[2], names)
                        )
                    )
    return out


def load_design(path: str | Path) -> Design:
    """Read and check a sweep file; every parameter's values are checked on the base vehicle before any run."""
    path = Path(path)
    file = str(path)
    sf = parse(SweepFile, read_toml(path), file)
    problems = _key_problems(file, sf)
    if problems:
        raise SpecError(problems)
    model_path = (path.parent / sf.sweep.model).resolve()
    base = read_toml(model_path, what=f"{file}: sweep.model")
    rng = np.random.default_rng(sf.sweep.seed)
    S = sf.sweep.samples if sf.random else 1
    rand = {k: sample(d, S, rng) for k, d in sf.random.items()}
    grid_keys = list(sf.grid)
    combos = list(itertools.product(*(sf.grid[k] for k in grid_keys))) or [()]
    L = len(next(iter(sf.list.values()))) if sf.list else 1
    n = len(combos) * L * S
    values = {}
    idx = np.arange(n)
    g, rest = np.divmod(idx, L * S)
    l, s = np.divmod(rest, S)
    for j, k in enumerate(grid_keys):
        values[k] = np.array([combos[gi][j] for gi in g], dtype=object if isinstance(combos[0][j], str) else None)
    for k, vals in sf.list.items():
        values[k] = np.asarray(vals, dtype=object if isinstance(vals[0], str) else None)[l]
    for k, vals in rand.items():
        values[k] = vals[s]
    keys = tuple(grid_keys) + tuple(sf.list) + tuple(sf.random)
    track_path, track_bytes = None, b""
    if sf.track is not None:
        local = path.parent / sf.track.path
        track_file = Path(local if local.exists() else resolve(sf.track.path, "paths"))
        track_path = load_path(track_file)
        track_bytes = track_file.read_bytes()
    sha = hashlib.sha256(path.read_bytes() + Path(model_path).read_bytes() + track_bytes).hexdigest()
    d = Design(path, sha, model_path, base, sf, keys, values, 0.0, track_path)
    # Each parameter's distinct values (a random one's extremes) on the base vehicle: the field checks, before any run.
    problems = []
    for k in keys:
        vals = values[k]
        probe = [vals.min(), vals.max()] if k in rand else list(dict.fromkeys(_py(v) for v in vals))
        for v in probe:
            try:
                d.build({k: _py(v)})
            except SpecError as e:
                problems += [
                    replace(p, file=file, path=f"{_table(sf, k)}.{k}", value=_py(v)) if p.file != file else p for p in e.problems[:1]
                ]
                break
    if problems:
        raise SpecError(problems)
    spec0, _ = d.build({})
    duration = float(sf.sweep.duration_s or (spec0.inputs.duration_s if spec0.inputs else 5.0))
    return replace(d, duration_s=duration)


def _table(sf, k):
    return next(t for t in ("grid", "list", "random") if k in getattr(sf, t))


def stop_distance(trace: Trace, schedule: Schedule | None) -> float:
    """The path length [m] from the first output time at which any brake pulls (``inputs.brake_Nm`` above 0) to the run's end; NaN
    without brakes or when the vehicle still moves at the end (above 1 mm/s: the run was too short to stop)."""
    t = trace["time_s"]
    if schedule is None or not schedule.brake_Nm:
        return float("nan")
    on = np.any([np.abs(sig(t)) > 0 for sig in schedule.brake_Nm.values()], axis=0)
    if not on.any() or np.hypot(trace["u_mps"][-1], trace["v_mps"][-1]) > 1e-3:
        return float("nan")
    k = int(np.flatnonzero(on)[0])
    return float(np.sum(np.hypot(np.diff(trace["X_m"][k:]), np.diff(trace["Y_m"][k:]))))


def summarise(trace: Trace, schedule: Schedule | None = None) -> dict:
    """Final pose and speed, the largest yaw rate and slip angle of any unit; with brakes, the distance from the brakes to the stop."""
    slip = max(float(np.max(np.abs(trace[f"{u}.slip_rad"]))) for u in trace.units)
    braked = {"stop_distance_m": stop_distance(trace, schedule)} if schedule is not None and schedule.brake_Nm else {}
    return {
        **braked,
        "final_X_m": float(trace["X_m"][-1]),
        "final_Y_m": float(trace["Y_m"][-1]),
        "final_yaw_rad": float(trace["yaw_rad"][-1]),
        "final_u_mps": float(trace["u_mps"][-1]),
        "max_abs_r_radps": float(np.max(np.abs(trace["r_radps"]))),
        "max_abs_slip_rad": slip,
    }


METRICS = ("final_X_m", "final_Y_m", "final_yaw_rad", "final_u_mps", "max_abs_r_radps", "max_abs_slip_rad")
BRAKE_METRICS = ("stop_distance_m",)  # a sweep whose vehicle's inputs brake


def _batch(engine: str, specs, schedules, duration_s: float, opts: dict, threads: int) -> list[Trace]:
    """One engine's batch of runs with a variant's options (``opts`` by group: model, analytic, mujoco)."""
    return simulate_batch(specs, schedules, duration_s, engine=engine, **opts, workers=threads)


def run_task(design: Design, start: int, stop: int, engines=ENGINES, threads: int = 1) -> list[dict]:
    """Rows of variants ``start .. stop - 1``: per variant and engine its metrics, and (both engines) their disagreement.

    A variant that the spec refuses (a combination of values) or an engine
    cannot run gives rows with ``status`` naming why, not an exception: one
    bad corner does not stop a study.
    """
    if design.file.track is not None:
        from agv_mj.studies.closed_loop import run_track_task

        return run_track_task(design, start, stop, engines)
    built, status = {}, {}
    for i in range(start, stop):
        try:
            built[i] = design.build(design.variant(i))
        except SpecError as e:
            status[i] = "invalid: " + str(e.problems[0])
    results = {e: {} for e in engines}
    # Variants sharing options run as one batch per engine.
    groups: dict[tuple, list[int]] = {}
    for i, (_, opts) in built.items():
        groups.setdefault(tuple(sorted((g, repr(o)) for g, o in opts.items())), []).append(i)
    for idx in groups.values():
        specs = [built[i][0] for i in idx]
        opts = built[idx[0]][1]
        schedules = [s.inputs or Schedule() for s in specs]
        for e in engines:
            try:
                for i, sch, tr in zip(idx, schedules, _batch(e, specs, schedules, design.duration_s, opts, threads)):
                    results[e][i] = summarise(tr, sch)
            except (EngineError, SpecError):  # an engine refusing a batch: run its variants one by one to name the one
                for i, s, sch in zip(idx, specs, schedules):
                    try:
                        results[e][i] = summarise(_batch(e, [s], [sch], design.duration_s, opts, 1)[0], sch)
                    except (EngineError, SpecError) as ex:  # recorded in the row (a bug in agv-mj is not: it propagates)
                        status.setdefault(i, f"{e} failed: {ex}")
    tol = design.file.sweep.tolerance_m
    empty = {k: float("nan") for k in (*(BRAKE_METRICS if design.base.get("inputs", {}).get("brake_Nm") else ()), *METRICS)}
    rows = []
    for i in range(start, stop):
        var = design.variant(i)
        both = set(engines) == set(ENGINES) and all(i in results[e] for e in ENGINES)
        if both:
            a, m = results["analytic"][i], results["mujoco"][i]
            dis = float(np.hypot(a["final_X_m"] - m["final_X_m"], a["final_Y_m"] - m["final_Y_m"]))
        for e in engines:
            row = {"variant": i, "engine": e, **var}
            row.update(results[e].get(i, empty))
            row["disagreement_m"] = dis if both else float("nan")
            row["disagrees"] = bool(both and dis > tol)
            row["status"] = status.get(i, "ok")
            rows.append(row)
    return rows


def timed_task(design_path: str, sha256: str, start: int, stop: int, engines=ENGINES) -> tuple[list[dict], float]:
    """:func:`run_task` from the sweep file's path (for workers), and its compute time; the file must still be the one the sweep started
    with.
    """
    t0 = time.perf_counter()
    design = _design(design_path)
    if design.sha256 != sha256:
        raise SpecError([Problem(design_path, "", None, "changed while the sweep ran (its SHA-256 differs): start it again")])
    rows = run_task(design, start, stop, engines)
    return rows, time.perf_counter() - t0


_CACHE: dict = {}


def _design(path: str) -> Design:
    """The design of ``path``, loaded once per process (a worker runs many tasks of one sweep)."""
    p = Path(path)
    key = (str(p.resolve()), p.stat().st_mtime_ns)
    if key not in _CACHE:
        _CACHE.clear()
        _CACHE[key] = load_design(p)
    return _CACHE[key]
