"""Drawing vehicles in Rerun: entity paths in one place, static geometry once, motion as columns.

Layout (every path from :class:`Paths`)::

    world                              ViewCoordinates: ISO 8855 (x forward, y left, z up)
    world/<engine>/<body>              the body's world pose over time (Transform3D columns)
    world/<engine>/<body>/<geom>       its visual geoms from the MuJoCo model (static)
    world/<engine>/forces/<kind>       per-wheel ground forces: longitudinal, lateral, normal
    world/<engine>/path                the path of the body-frame origin (static)
    world/<engine>/icr                 the instantaneous centre of rotation, where it exists

``<engine>`` is ``analytic`` (a translucent ghost) or ``mujoco``; both are
drawn by the same code from the same model (:mod:`agv_mj.view.geometry`).
"""

from __future__ import annotations

import numpy as np

from agv_mj.view.geometry import Geom, body_poses, visual_geoms

TIMELINE = "time"
COLORS = {"analytic": (70, 150, 255), "mujoco": (255, 140, 40)}
ALPHA = {"analytic": 110, "mujoco": 235}
FORCE_KINDS = ("longitudinal", "lateral", "normal")


class Paths:
    """Entity paths, defined once."""

    world = "world"

    @staticmethod
    def engine(engine: str) -> str:
        return f"world/{engine}"

    @staticmethod
    def body(engine: str, body: str) -> str:
        return f"world/{engine}/{body}"

    @staticmethod
    def geom(engine: str, body: str, geom: str) -> str:
        return f"world/{engine}/{body}/{geom}"

    @staticmethod
    def forces(engine: str, kind: str) -> str:
        return f"world/{engine}/forces/{kind}"

    @staticmethod
    def path(engine: str) -> str:
        return f"world/{engine}/path"

    @staticmethod
    def icr(engine: str) -> str:
        return f"world/{engine}/icr"

    @staticmethod
    def signal(name: str, engine: str) -> str:
        return f"signals/{name}/{engine}"

    @staticmethod
    def error(name: str) -> str:
        return f"errors/{name}/error"

    @staticmethod
    def tolerance(name: str) -> str:
        return f"errors/{name}/budget"

    report = "report"
    reference_path = "world/path/reference"

    @staticmethod
    def tracked(quantity: str, engine: str) -> str:
        return f"tracking/{quantity}/{engine}"

    @staticmethod
    def unit_current(unit: str, engine: str) -> str:
        return f"tracking/current_A/{unit}/{engine}"


def colour(engine: str, shade: float = 1.0, alpha: int | None = None) -> list[int]:
    r, g, b = (int(min(255, c * shade)) for c in COLORS[engine])
    return [r, g, b, ALPHA[engine] if alpha is None else alpha]


def _rotate(q_xyzw, v):
    x, y, z, w = q_xyzw
    u = np.array([x, y, z])
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def geom_archetype(g: Geom, rgba, fill: str = "solid"):
    """The Rerun archetype of one MuJoCo visual geom, in its body's frame (``fill``: solid, or majorwireframe for a ghost)."""
    import rerun as rr

    pos, q = np.array(g.pos), g.quat_xyzw
    if g.kind == "box":
        return rr.Boxes3D(half_sizes=[g.size[:3]], centers=[pos], quaternions=[q], colors=[rgba], fill_mode=fill)
    if g.kind == "cylinder":
        return rr.Cylinders3D(lengths=[2 * g.size[1]], radii=[g.size[0]], centers=[pos], quaternions=[q], colors=[rgba], fill_mode=fill)
    if g.kind == "capsule":
        base = pos - _rotate(q, np.array([0.0, 0.0, g.size[1]]))
        return rr.Capsules3D(lengths=[2 * g.size[1]], radii=[g.size[0]], translations=[base], quaternions=[q], colors=[rgba])
    return rr.Ellipsoids3D(half_sizes=[[g.size[0]] * 3], centers=[pos], colors=[rgba], fill_mode=fill)


GHOST = "analytic"  # the engine drawn as a see-through ghost over the other


def log_geometry(rec, sim, engine: str) -> None:
    """Static: every visual geom of the model under its body, in the engine's colour; a spoke on each wheel, so spin shows."""
    import rerun as rr

    ghost = engine == GHOST  # drawn see-through, as edges
    for g in visual_geoms(sim.model):
        wheel = g.body.endswith("_wheel")
        if wheel:
            rgba = colour(engine, 0.45, 140 if ghost else 255)
        elif g.body in ("chassis", "sprung"):
            rgba = colour(engine, 1.0, 255)
        else:
            rgba = colour(engine, 0.8)
        # The ghost shows through the solid vehicle; a chassis drawn as its edges shows the units under it.
        fill = "majorwireframe" if ghost or g.body in ("chassis", "sprung") else "solid"
        rr.log(Paths.geom(engine, g.body, g.name), geom_archetype(g, rgba, fill), static=True, recording=rec)
        if wheel and g.kind == "cylinder":
            R = g.size[0]
            rr.log(
                Paths.geom(engine, g.body, "spoke"),
                rr.LineStrips3D([[[-R, 0, 0], [R, 0, 0]], [[0, 0, -R], [0, 0, R]]], colors=[colour(engine, 1.2, 255)], radii=[0.006]),
                static=True,
                recording=rec,
            )


def log_motion(rec, sim, engine: str, trace, states: dict) -> None:
    """Each drawn body's world pose at the trace's samples, as columns."""
    import rerun as rr

    times = [rr.TimeColumn(TIMELINE, duration=trace["time_s"])]
    for body, (pos, quat) in body_poses(sim, states).items():
        rr.send_columns(
            Paths.body(engine, body), indexes=times, columns=rr.Transform3D.columns(translation=pos, quaternion=quat), recording=rec
        )


def force_scale(spec) -> float:
    """Metres of arrow per newton: the static wheel load draws a third of the vehicle's length."""
    xs = [u.position_m[0] for u in spec.units]
    length = max(0.3, max(xs) - min(xs))
    return (length / 3.0) / max(spec.weight_N / len(spec.units), 1e-9)


def log_forces(rec, spec, engine: str, trace) -> float:
    """Per-wheel ground forces at the contact points: longitudinal and lateral along the wheel's axes, normal up.

    Returns the scale [m/N].
    """
    import rerun as rr

    t = trace["time_s"]
    times = [rr.TimeColumn(TIMELINE, duration=t)]
    scale = force_scale(spec)
    yaw = trace["yaw_rad"][:, None]
    X, Y = trace["X_m"][:, None], trace["Y_m"][:, None]
    bx = np.array([u.wheel_centre_xy(0.0)[0] for u in spec.units])[None]
    by = np.array([u.wheel_centre_xy(0.0)[1] for u in spec.units])[None]
    cx, cy = X + np.cos(yaw) * bx - np.sin(yaw) * by, Y + np.sin(yaw) * bx + np.cos(yaw) * by
    head = yaw + np.stack([trace[f"{u.name}.steer_rad"] for u in spec.units], axis=1)
    col = lambda q: np.stack([trace[f"{u.name}.{q}"] for u in spec.units], axis=1)  # noqa: E731
    n = len(spec.units)
    origins = np.stack([cx, cy, np.zeros_like(cx)], axis=-1).reshape(-1, 3)
    vecs = {
        "longitudinal": np.stack([np.cos(head) * col("F_long_N"), np.sin(head) * col("F_long_N"), 0 * cx], axis=-1),
        "lateral": np.stack([-np.sin(head) * col("F_lat_N"), np.cos(head) * col("F_lat_N"), 0 * cx], axis=-1),
        "normal": np.stack([0 * cx, 0 * cx, col("F_z_N")], axis=-1),
    }
    shades = {"longitudinal": 1.25, "lateral": 0.8, "normal": 0.55}
    for kind in FORCE_KINDS:
        rr.log(
            Paths.forces(engine, kind),
            rr.Arrows3D.from_fields(colors=[colour(engine, shades[kind], 255)], radii=[0.008]),
            static=True,
            recording=rec,
        )
        rr.send_columns(
            Paths.forces(engine, kind),
            indexes=times,
            columns=rr.Arrows3D.columns(origins=origins, vectors=(vecs[kind] * scale).reshape(-1, 3)).partition([n] * len(t)),
            recording=rec,
        )
    return scale


def log_path_and_icr(rec, engine: str, trace) -> None:
    """The path (static) and the instantaneous centre of rotation (where |r| > 1e-3 rad/s and it lies within 50 m)."""
    import rerun as rr

    t = trace["time_s"]
    pts = np.stack([trace["X_m"], trace["Y_m"], np.full_like(t, 0.002)], axis=1)
    rr.log(Paths.path(engine), rr.LineStrips3D([pts], colors=[colour(engine, 1.0, 255)], radii=[0.006]), static=True, recording=rec)
    u, v, r, yaw = trace["u_mps"], trace["v_mps"], trace["r_radps"], trace["yaw_rad"]
    with np.errstate(divide="ignore", invalid="ignore"):
        ix, iy = -v / r, u / r  # body frame
        ok = (np.abs(r) > 1e-3) & (np.hypot(ix, iy) < 50.0)
        wx = trace["X_m"] + np.cos(yaw) * ix - np.sin(yaw) * iy
        wy = trace["Y_m"] + np.sin(yaw) * ix + np.cos(yaw) * iy
    positions = np.stack([wx, wy, np.full_like(t, 0.01)], axis=1)[ok]
    rr.log(
        Paths.icr(engine),
        rr.Points3D.from_fields(colors=[colour(engine, 1.0, 255)], radii=[0.03], labels=["centre of rotation"]),
        static=True,
        recording=rec,
    )
    rr.send_columns(
        Paths.icr(engine),
        indexes=[rr.TimeColumn(TIMELINE, duration=t)],
        columns=rr.Points3D.columns(positions=positions).partition(ok.astype(int)),
        recording=rec,
    )


def eye(spec, start=(0.0, 0.0)) -> tuple[list[float], list[float]]:
    """``(position, look_target)`` of a 3D camera that sees the vehicle whole.

    Behind, beside and above it, at a distance set by its size.
    """
    xs = [u.position_m[0] for u in spec.units]
    ys = [u.position_m[1] for u in spec.units]
    size = max(0.3, max(xs) - min(xs), max(ys) - min(ys))
    x0, y0 = start
    return [x0 - 1.05 * size, y0 - 1.15 * size, 0.75 * size], [x0 + 0.1 * size, y0, 0.05 * size]
