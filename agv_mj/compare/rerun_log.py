"""Stream a comparison to Rerun: columnar sends, entity paths in one place, a blueprint.

Layout (all paths built by :class:`Paths`)::

    world/grid                       static ground grid
    world/<engine>/chassis           box, moving (transform columns)
    world/<engine>/wheels            wheel centres as points, moving
    world/<engine>/forces            ground force arrows per wheel, moving
    world/<engine>/trajectory        static line strip of the whole path
    signals/<signal>/<engine>        time series (one plot per signal, both engines)
    errors/<signal>                  analytic - mujoco

``<engine>`` is ``analytic`` (drawn as a translucent ghost) or ``mujoco``.
Every time series goes out with ``rr.send_columns`` (row-by-row logging costs
more than the physics).
"""

from __future__ import annotations

import numpy as np

COLORS = {"analytic": [80, 160, 255, 110], "mujoco": [255, 140, 40, 255]}
TIMELINE = "time"


class Paths:
    """Entity paths, defined once."""

    grid = "world/grid"

    @staticmethod
    def chassis(engine: str) -> str:
        return f"world/{engine}/chassis"

    @staticmethod
    def wheels(engine: str) -> str:
        return f"world/{engine}/wheels"

    @staticmethod
    def forces(engine: str) -> str:
        return f"world/{engine}/forces"

    @staticmethod
    def trajectory(engine: str) -> str:
        return f"world/{engine}/trajectory"

    @staticmethod
    def signal(name: str, engine: str) -> str:
        return f"signals/{name}/{engine}"

    @staticmethod
    def error(name: str) -> str:
        return f"errors/{name}"


def signal_names(spec) -> list[str]:
    """The time series shown: body u, v, r, p and per unit the wheel quantities."""
    out = ["u_mps", "v_mps", "r_radps", "p_radps", "yaw_rad"]
    for u in spec.units:
        out += [f"{u.name}.{c}" for c in ("slip_rad", "F_lat_N", "F_z_N", "omega_radps", "steer_rad", "current_A")]
    return out


def blueprint(spec, signals: list[str]):
    import rerun.blueprint as rrb

    body = [s for s in signals if "." not in s]
    units = [u.name for u in spec.units]
    per_unit = [
        rrb.Tabs(*[rrb.TimeSeriesView(origin=f"signals/{u}.{q}", name=f"{u} {q}") for u in units], name=q)
        for q in ("slip_rad", "F_lat_N", "F_z_N", "omega_radps", "steer_rad", "current_A")
    ]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin="world", name="vehicles (analytic ghost, MuJoCo solid)"),
                rrb.Tabs(*[rrb.TimeSeriesView(origin=f"errors/{s}", name=f"error {s}") for s in body], name="errors"),
            ),
            rrb.Vertical(
                rrb.Grid(*[rrb.TimeSeriesView(origin=f"signals/{s}", name=s) for s in body]),
                rrb.Grid(*per_unit),
            ),
        ),
        collapse_panels=True,
    )


def _yaw_quat(yaw: np.ndarray) -> np.ndarray:
    """Quaternions (x, y, z, w) of rotations about z, shape ``(k, 4)``."""
    h = 0.5 * yaw
    return np.stack([np.zeros_like(h), np.zeros_like(h), np.sin(h), np.cos(h)], axis=1)


def log_comparison(result, *, recording=None) -> None:
    """Send a :class:`agv_mj.compare.Result` to the active (or given) recording."""
    import rerun as rr

    spec = result.case.spec
    rec = dict(recording=recording) if recording is not None else {}
    rr.log(Paths.grid, _grid(), static=True, **rec)
    signals = signal_names(spec)
    for engine, tr in (("analytic", result.analytic), ("mujoco", result.mujoco)):
        t = tr["time_s"]
        times = [rr.TimeColumn(TIMELINE, duration=t)]
        yaw = tr["yaw_rad"]
        pos = np.stack([tr["X_m"], tr["Y_m"], np.zeros_like(t)], axis=1)
        xs = [u.position_m[0] for u in spec.units]
        ys = [u.position_m[1] for u in spec.units]
        half = [max(0.05, (max(xs) - min(xs)) / 2), max(0.05, (max(ys) - min(ys)) / 2), 0.03]
        rr.log(Paths.chassis(engine), rr.Boxes3D(half_sizes=[half], centers=[[0, 0, spec.body.cg_height_m]], colors=[COLORS[engine]]), static=True, **rec)
        rr.send_columns(Paths.chassis(engine), indexes=times, columns=rr.Transform3D.columns(translation=pos, quaternion=_yaw_quat(yaw)), **rec)
        # Wheel centres and ground forces in the world frame.
        n = len(spec.units)
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        bx = np.array([u.wheel_centre_xy(0.0)[0] for u in spec.units])[None]
        by = np.array([u.wheel_centre_xy(0.0)[1] for u in spec.units])[None]
        wx = tr["X_m"][:, None] + c * bx - s * by
        wy = tr["Y_m"][:, None] + s * bx + c * by
        wz = np.broadcast_to(np.array([u.radius_m for u in spec.units])[None], wx.shape)
        centres = np.stack([wx, wy, wz], axis=-1).reshape(-1, 3)
        rr.send_columns(
            Paths.wheels(engine), indexes=times, columns=rr.Points3D.columns(positions=centres).partition([n] * len(t)), **rec
        )
        head = np.stack([tr[f"{u.name}.steer_rad"] for u in spec.units], axis=1) + yaw[:, None]
        Fl = np.stack([tr[f"{u.name}.F_long_N"] for u in spec.units], axis=1)
        Fn = np.stack([tr[f"{u.name}.F_lat_N"] for u in spec.units], axis=1)
        scale = 1.0 / max(spec.weight_N / len(spec.units), 1.0)  # the static wheel load draws 1 m
        fx = (np.cos(head) * Fl - np.sin(head) * Fn) * scale
        fy = (np.sin(head) * Fl + np.cos(head) * Fn) * scale
        vec = np.stack([fx, fy, np.zeros_like(fx)], axis=-1).reshape(-1, 3)
        origins = np.stack([wx, wy, np.zeros_like(wx)], axis=-1).reshape(-1, 3)
        rr.send_columns(
            Paths.forces(engine), indexes=times, columns=rr.Arrows3D.columns(origins=origins, vectors=vec).partition([n] * len(t)), **rec
        )
        rr.log(Paths.trajectory(engine), rr.LineStrips3D([pos], colors=[COLORS[engine]]), static=True, **rec)
        for name in signals:
            rr.log(Paths.signal(name, engine), rr.SeriesLines(colors=[COLORS[engine][:3]], names=[engine]), static=True, **rec)
            rr.send_columns(Paths.signal(name, engine), indexes=times, columns=rr.Scalars.columns(scalars=tr[name]), **rec)
    t = result.analytic["time_s"]
    for name in signals:
        err = result.analytic[name] - np.interp(t, result.mujoco["time_s"], result.mujoco[name])
        rr.send_columns(Paths.error(name), indexes=[rr.TimeColumn(TIMELINE, duration=t)], columns=rr.Scalars.columns(scalars=err), **rec)


def _grid(half: float = 10.0, step: float = 1.0):
    import rerun as rr

    ticks = np.arange(-half, half + step / 2, step)
    lines = [[[x, -half, 0], [x, half, 0]] for x in ticks] + [[[-half, y, 0], [half, y, 0]] for y in ticks]
    return rr.LineStrips3D(lines, colors=[[120, 120, 120, 120]], radii=[0.003])


def write_recording(result, path) -> None:
    """Write ``result`` as an ``.rrd`` file at ``path`` (callers make it atomic)."""
    import rerun as rr

    spec = result.case.spec
    rec = rr.RecordingStream(f"agv-mj-{result.case.name}")
    rec.set_sinks(rr.FileSink(str(path)), default_blueprint=blueprint(spec, signal_names(spec)))
    log_comparison(result, recording=rec)
    rec.flush()
    rec.disconnect()


def stream_recording(result, *, spawn: bool = False, connect: str | None = None) -> None:
    """Stream ``result`` to a spawned viewer or to a running one (gRPC URL, '' for the default)."""
    import rerun as rr

    spec = result.case.spec
    rec = rr.RecordingStream(f"agv-mj-{result.case.name}")
    if spawn:
        rr.spawn(connect=False)
    sink = rr.GrpcSink(connect) if connect else rr.GrpcSink()
    rec.set_sinks(sink, default_blueprint=blueprint(spec, signal_names(spec)))
    log_comparison(result, recording=rec)
    rec.flush()
    rec.disconnect()
