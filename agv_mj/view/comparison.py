"""A comparison as a Rerun recording: both vehicles drawn from the MuJoCo model, the signals, the errors against their budgets, the report.

One application id, ``agv-mj``; the recording is named after the case and
carries its provenance as properties (case, vehicle file and its SHA-256,
agv-mj, MuJoCo and Rerun versions, the engines' options). Everything moving is
sent as columns (``rr.send_columns``). Entity paths: :class:`agv_mj.view.draw.Paths`.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict

import numpy as np

from agv_mj.formats.options import ENGINE_NAMES
from agv_mj.view import draw
from agv_mj.view.draw import TIMELINE, Paths, colour
from agv_mj.view.geometry import analytic_states

APPLICATION_ID = "agv-mj"
ENGINES = ENGINE_NAMES


def signal_names(spec) -> list[str]:
    """The time series shown: body u, v, r, p, yaw and per unit the wheel quantities."""
    out = ["u_mps", "v_mps", "r_radps", "p_radps", "yaw_rad"]
    for u in spec.units:
        out += [f"{u.name}.{c}" for c in ("slip_rad", "F_lat_N", "F_long_N", "F_z_N", "omega_radps", "steer_rad", "current_A")]
    return out


def blueprint(result):
    import rerun.blueprint as rrb

    spec = result.case.spec
    body = [s for s in signal_names(spec) if "." not in s]
    budgeted = [b.name for b in result.budgets]
    quantities = ("slip_rad", "F_lat_N", "F_long_N", "F_z_N", "omega_radps", "steer_rad", "current_A")
    per_unit = [
        rrb.Tabs(*[rrb.TimeSeriesView(origin=f"signals/{u.name}.{q}", name=f"{u.name} {q}") for u in spec.units], name=q)
        for q in quantities
    ]
    start = (float(result.mujoco["X_m"][0]), float(result.mujoco["Y_m"][0]))
    position, target = draw.eye(spec, start)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(
                    origin="world",
                    name="vehicles: MuJoCo solid, analytic ghost (forces: see report)",
                    line_grid=rrb.LineGrid3D(visible=True, spacing=0.5),
                    eye_controls=rrb.EyeControls3D(
                        position=position, look_target=target, eye_up=[0, 0, 1], tracking_entity=Paths.body("mujoco", "chassis")
                    ),
                ),
                rrb.Horizontal(
                    rrb.TextDocumentView(origin=Paths.report, name="report"),
                    rrb.Tabs(
                        *[rrb.TimeSeriesView(origin=f"errors/{s}", name=f"error {s}") for s in budgeted], name="errors and their budgets"
                    ),
                    column_shares=[1, 1.4],
                ),
                row_shares=[1.5, 1],
            ),
            rrb.Vertical(rrb.Grid(*[rrb.TimeSeriesView(origin=f"signals/{s}", name=s) for s in body]), rrb.Grid(*per_unit)),
            column_shares=[1.25, 1],
        ),
        collapse_panels=True,
    )


def report_markdown(result, scale: float) -> str:
    from agv_mj.compare.report import format_report

    verdict = "**PASS**" if result.ok else "**FAIL**"
    claims = "\n".join(
        f"- {'holds' if c.passed else 'does not hold'} ({c.engine}): {c.claim}" + ("" if c.expected else f" -- *why:* {c.reason}")
        for c in result.checks
    )
    return (
        f"# {result.case.name}: {verdict}\n\n{result.case.description}\n\n"
        f"Force arrows: 1 m = {1 / scale:.4g} N (longitudinal light, lateral medium, normal dark); MuJoCo orange, analytic blue.\n\n"
        + (f"## Claims\n\n{claims}\n\n" if claims else "")
        + "## Report\n\n```\n"
        + format_report(result)
        + "\n```\n"
    )


def _properties(rec, result) -> None:
    import mujoco
    import rerun as rr

    from agv_mj.version import __version__

    case = result.case
    # The vehicle file the case names (its overrides are recorded beside it: the spec's source then describes both).
    src = case.model_path
    sha = hashlib.sha256(src.read_bytes()).hexdigest() if src.is_file() else ""
    rec.send_recording_name(case.name)
    options = json.dumps({"model": asdict(case.model), "analytic": asdict(case.analytic), "mujoco": asdict(case.mujoco)}, default=str)
    rr.send_property(
        "case",
        rr.AnyValues(
            name=case.name,
            file=str(case.path),
            vehicle=str(src),
            vehicle_sha256=sha,
            overrides=json.dumps(case.overrides, default=str),
            passed=bool(result.ok),
            agv_mj=__version__,
            mujoco=mujoco.__version__,
            rerun=rr.__version__,
            options=options,
        ),
        recording=rec,
    )


def log_comparison(result, rec) -> None:
    """Send a comparison :class:`~agv_mj.compare.run.Result` to the recording ``rec``."""
    import rerun as rr

    from agv_mj.mujoco.simulator import Simulator

    case = result.case
    spec = case.spec
    _properties(rec, result)
    rr.log(Paths.world, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, recording=rec)  # ISO 8855: x forward, y left, z up
    sim = Simulator(case.vehicle, options=replace_step(case.mujoco, result.mujoco))
    traces = {"analytic": result.analytic, "mujoco": result.mujoco}
    states = {"analytic": analytic_states(sim, result.analytic, case.schedule), "mujoco": result.mujoco.states}
    scale = 1.0
    for engine in ENGINES:
        tr = traces[engine]
        draw.log_geometry(rec, sim, engine)
        if states[engine] is not None:
            draw.log_motion(rec, sim, engine, tr, states[engine])
        scale = draw.log_forces(rec, spec, engine, tr)
        draw.log_path_and_icr(rec, engine, tr)
        times = [rr.TimeColumn(TIMELINE, duration=tr["time_s"])]
        for name in signal_names(spec):
            rr.log(
                Paths.signal(name, engine),
                rr.SeriesLines(colors=[colour(engine, 1.0, 255)[:3]], names=[engine]),
                static=True,
                recording=rec,
            )
            rr.send_columns(Paths.signal(name, engine), indexes=times, columns=rr.Scalars.columns(scalars=tr[name]), recording=rec)
    # Errors with their budgets: what is allowed at the case's step (MuJoCo's discretisation + documented + floor).
    t = result.analytic["time_s"]
    times = [rr.TimeColumn(TIMELINE, duration=t)]
    for b in result.budgets:
        err = result.analytic[b.name] - np.interp(t, result.mujoco["time_s"], result.mujoco[b.name])
        rr.log(Paths.error(b.name), rr.SeriesLines(colors=[[60, 200, 120]], names=["analytic - MuJoCo"]), static=True, recording=rec)
        rr.send_columns(Paths.error(b.name), indexes=times, columns=rr.Scalars.columns(scalars=err), recording=rec)
        rr.log(
            Paths.tolerance(b.name),
            rr.SeriesLines(colors=[[200, 60, 60], [200, 60, 60]], names=["+ budget", "- budget"], widths=[1.0, 1.0]),
            static=True,
            recording=rec,
        )
        bounds = np.column_stack([np.full(len(t), b.allowed), np.full(len(t), -b.allowed)])
        rr.send_columns(Paths.tolerance(b.name), indexes=times, columns=rr.Scalars.columns(scalars=bounds), recording=rec)
    rr.log(Paths.report, rr.TextDocument(report_markdown(result, scale), media_type=rr.MediaType.MARKDOWN), static=True, recording=rec)


def replace_step(options, mujoco_trace):
    """The MuJoCo options with the step the run used (the drawing model must be the run's)."""
    from dataclasses import replace

    return replace(options, timestep_s=mujoco_trace.meta.get("dt_s", options.timestep_s))


def _stream(result, sink) -> None:
    import rerun as rr

    rec = rr.RecordingStream(APPLICATION_ID)
    rec.set_sinks(sink, default_blueprint=blueprint(result))
    log_comparison(result, rec)
    rec.flush()
    rec.disconnect()


def write_recording(result, path) -> None:
    """Write ``result`` as an ``.rrd`` file at ``path`` (callers make it atomic)."""
    import rerun as rr

    _stream(result, rr.FileSink(str(path)))


def stream_recording(result, *, spawn: bool = False, connect: str | None = None) -> None:
    """Stream ``result`` to a spawned viewer or to a running one (gRPC URL, '' for the default)."""
    import rerun as rr

    if spawn:
        rr.spawn(connect=False)
    _stream(result, rr.GrpcSink(connect) if connect else rr.GrpcSink())
