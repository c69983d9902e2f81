"""A tracking run as a Rerun recording.

The reference path, both vehicles drawn from the MuJoCo model, their tracked
points, errors and currents.

Entity paths: :class:`agv_mj.view.draw.Paths`; the path is static, everything
moving is sent as columns.
"""

from __future__ import annotations

import numpy as np

from agv_mj.vehicle.prepared import prepare
from agv_mj.view import draw
from agv_mj.view.draw import TIMELINE, Paths, colour
from agv_mj.view.geometry import analytic_states

APPLICATION_ID = "agv-mj"


def blueprint(spec, runs: dict):
    import rerun.blueprint as rrb

    position, target = draw.eye(spec, (0.0, 0.0))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                origin="world",
                name="reference path (green), MuJoCo solid, analytic ghost",
                line_grid=rrb.LineGrid3D(visible=True, spacing=0.5),
                eye_controls=rrb.EyeControls3D(
                    position=position, look_target=target, eye_up=[0, 0, 1], tracking_entity=Paths.body(next(iter(runs)), "chassis")
                ),
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="tracking/cross_track_m", name="cross-track error [m]"),
                rrb.TimeSeriesView(origin="tracking/heading_error_rad", name="heading error [rad]"),
                rrb.Tabs(
                    *[
                        rrb.TimeSeriesView(origin=f"tracking/current_A/{u.name}", name=f"{u.name} current [A]")
                        for u in spec.units
                        if u.driven
                    ],
                    name="currents",
                ),
            ),
            column_shares=[1.4, 1],
        ),
        collapse_panels=True,
    )


def _states(sim, run) -> dict:
    """The run as MuJoCo configurations: MuJoCo's own qpos, or the analytic state drawn on the model."""
    from agv_mj.analytic.model import IPHI, ITH, IX, IY, NBODY
    from agv_mj.formats.signals import Schedule, Signal

    spec = sim.spec
    names = [u.name for u in spec.units]
    ideal = run.steer[:, [names.index(n) for n in sim.forks.names]]
    if run.qpos is not None:
        return {"qpos": run.qpos, "ideal": ideal}
    q = run.states
    trace = {"time_s": run.time_s, "X_m": q[:, IX], "Y_m": q[:, IY], "yaw_rad": q[:, ITH], "roll_rad": q[:, IPHI]}
    arr = sim.vehicle.arrays
    heading = run.steer.copy()
    for j, i in enumerate(arr.sw_idx):
        heading[:, i] = q[:, NBODY + j]
    for i, n in enumerate(names):
        trace[f"{n}.steer_rad"] = heading[:, i]
        trace[f"{n}.omega_radps"] = run.omega[:, i]
    sched = Schedule(
        duration_s=float(run.time_s[-1]),
        steer_rad={n: Signal.table(run.time_s, run.steer[:, names.index(n)]) for n in sim.forks.names} if len(run.time_s) > 1 else {},
    )
    return analytic_states(sim, trace, sched)


def log_tracking(vehicle, reference, runs: dict, rec) -> None:
    """Send tracking runs of ``vehicle`` (a spec, or the prepared vehicle the runs used) to ``rec``."""
    import rerun as rr

    from agv_mj.mujoco.simulator import Simulator

    rr.log(Paths.world, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, recording=rec)  # ISO 8855: x forward, y left, z up
    tr = reference.track
    pts = np.column_stack([tr.x, tr.y, np.full(len(tr.x), 0.002)])[:: max(1, len(tr.x) // 4000)]
    rr.log(Paths.reference_path, rr.LineStrips3D([pts], colors=[[40, 200, 90]], radii=[0.004]), static=True, recording=rec)
    vehicle = prepare(vehicle)
    spec = vehicle.spec
    sim = Simulator(vehicle)
    for engine, run in runs.items():
        times = [rr.TimeColumn(TIMELINE, duration=run.time_s)]
        draw.log_geometry(rec, sim, engine)
        draw.log_motion(rec, sim, engine, {"time_s": run.time_s}, _states(sim, run))
        p3 = np.column_stack([run.point_xy, np.full(len(run.time_s), 0.004)])
        rr.log(
            Paths.path(engine),
            rr.LineStrips3D([p3[:: max(1, len(p3) // 4000)]], colors=[colour(engine, 1.0, 255)], radii=[0.003]),
            static=True,
            recording=rec,
        )
        for q, values in (("cross_track_m", run.cross_track_m), ("heading_error_rad", run.heading_err_rad)):
            rr.log(
                Paths.tracked(q, engine), rr.SeriesLines(colors=[colour(engine, 1.0, 255)[:3]], names=[engine]), static=True, recording=rec
            )
            rr.send_columns(Paths.tracked(q, engine), indexes=times, columns=rr.Scalars.columns(scalars=values), recording=rec)
        for i, u in enumerate(spec.units):
            if u.driven:
                path = Paths.unit_current(u.name, engine)
                rr.log(path, rr.SeriesLines(colors=[colour(engine, 1.0, 255)[:3]], names=[engine]), static=True, recording=rec)
                rr.send_columns(path, indexes=times, columns=rr.Scalars.columns(scalars=run.current[:, i]), recording=rec)


def write_recording(vehicle, reference, runs: dict, path) -> None:
    import rerun as rr

    vehicle = prepare(vehicle)
    rec = rr.RecordingStream(APPLICATION_ID)
    rec.set_sinks(rr.FileSink(str(path)), default_blueprint=blueprint(vehicle.spec, runs))
    log_tracking(vehicle, reference, runs, rec)
    rec.flush()
    rec.disconnect()
