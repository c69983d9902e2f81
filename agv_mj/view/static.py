"""``agv-mj view``: one vehicle, before any simulation, as a Rerun recording.

The chassis and every unit drawn from the generated MuJoCo model (at the
``home`` pose, the given steering angles applied), each unit labelled with its
name and kind, the body axes, the steering columns and offsets, the mass
centre, and on the ground each wheel's axle line: where they meet is the
centre of rotation of that steering configuration, and the report says
whether they meet.
"""

from __future__ import annotations

import numpy as np

from agv_mj.view import draw
from agv_mj.view.draw import Paths
from agv_mj.view.geometry import axle_lines, body_poses, centre_of_rotation

APPLICATION_ID = "agv-mj"
MEET_TOL_M = 1e-3  # axle lines within this of one point meet there


def layout_text(spec, steer: dict, icr, miss: float, free_casters: bool = False) -> str:
    rows = "\n".join(
        f"| {u.name} | {u.kind} | {u.position_m[0]:.3f} | {u.position_m[1]:.3f} | {u.radius_m:.3f} | {u.offset_m:.3f} "
        f"| {steer.get(u.name, u.caster.initial_angle_rad if u.kind == 'caster' else 0.0):.4f} |"
        for u in spec.units
    )
    if icr is None:
        meet = "The axle lines are parallel: the vehicle can translate across them, it has no centre of rotation in this configuration."
    elif miss <= MEET_TOL_M:
        meet = (
            f"The axle lines meet at x = {icr[0]:.3f} m, y = {icr[1]:.3f} m (within {miss * 1e3:.2g} mm): "
            "the centre of rotation of this steering configuration."
        )
    else:
        meet = (
            f"The axle lines do **not** meet: the nearest point to all of them, x = {icr[0]:.3f} m, "
            f"y = {icr[1]:.3f} m, misses one by {miss:.3f} m, so the wheels must slip in this configuration."
        )
    if free_casters:
        meet += " Free casters are left out: they swivel to the centre the other wheels set."
    return (
        f"# {spec.name}\n\n{spec.description}\n\nBody frame: ISO 8855 (x forward, y left, z up), origin on the ground "
        f"below the mass centre.\n\n"
        "| unit | kind | x [m] | y [m] | R [m] | offset [m] | angle [rad] |\n| --- | --- | --- | --- | --- | --- | --- |\n"
        f"{rows}\n\n{meet}\n"
    )


def log_vehicle(rec, spec, steer: dict[str, float]) -> None:
    """Send the static view of ``spec`` at steering angles ``steer`` (unit name -> angle) to ``rec``."""
    import rerun as rr

    from agv_mj.formats.options import ModelOptions
    from agv_mj.mujoco.simulator import Simulator
    from agv_mj.vehicle.prepared import prepare

    sim = Simulator(prepare(spec, ModelOptions(steering="ideal")))
    m = sim.model
    rr.log(Paths.world, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, recording=rec)
    engine = "mujoco"
    draw.log_geometry(rec, sim, engine)
    qpos = (m.key_qpos[sim.home] if m.nkey else m.qpos0)[None].copy()
    ideal = np.array([[steer.get(name, 0.0) for name in sim.forks.names]])
    for body, (pos, quat) in body_poses(sim, {"qpos": qpos, "ideal": ideal}).items():
        rr.log(Paths.body(engine, body), rr.Transform3D(translation=pos[0], quaternion=quat[0]), static=True, recording=rec)
    # Labels at the wheel centres, the body axes, the mass centre.
    centres, labels = [], []
    for u in spec.units:
        x, y = u.wheel_centre_xy(steer.get(u.name, u.caster.initial_angle_rad if u.kind == "caster" else 0.0))
        centres.append([x, y, u.radius_m])
        labels.append(f"{u.name} ({u.kind.replace('_', '-')}{', type ' + u.steering.type if u.steering is not None else ''})")
    rr.log(
        "world/labels",
        rr.Points3D(centres, labels=labels, radii=[0.012], colors=[[255, 255, 255]], show_labels=True),
        static=True,
        recording=rec,
    )
    size = max(0.3, max(u.position_m[0] for u in spec.units) - min(u.position_m[0] for u in spec.units))
    rr.log(
        "world/axes",
        rr.Arrows3D(
            origins=[[0, 0, 0]] * 3,
            vectors=[[0.5 * size, 0, 0], [0, 0.5 * size, 0], [0, 0, 0.5 * size]],
            colors=[[230, 60, 60], [60, 200, 60], [70, 120, 255]],
            labels=["x forward", "y left", "z up"],
            radii=[0.008],
        ),
        static=True,
        recording=rec,
    )
    rr.log(
        "world/mass_centre",
        rr.Points3D([[0, 0, spec.body.cg_height_m]], labels=["mass centre"], radii=[0.025], colors=[[255, 220, 0]], show_labels=True),
        static=True,
        recording=rec,
    )
    # Axle lines on the ground, and where they meet.
    lines = axle_lines(spec, steer)
    # Free casters swivel to whatever centre the others set: they do not constrain it.
    fixing = [ln for ln, u in zip(lines, spec.units) if not (u.kind == "caster" and u.caster.swivel == "free")]
    icr, miss = centre_of_rotation(fixing) if len(fixing) >= 2 else (None, float("inf"))
    reach = 3.0 * size if icr is None else max(3.0 * size, 1.2 * max(float(np.linalg.norm(icr - p)) for p, _ in lines))
    strips = [[[*(p - reach * d), 0.003], [*(p + reach * d), 0.003]] for p, d in lines]
    rr.log("world/axle_lines", rr.LineStrips3D(strips, colors=[[200, 200, 200]], radii=[0.003]), static=True, recording=rec)
    if icr is not None:
        ok = miss <= MEET_TOL_M
        rr.log(
            "world/centre_of_rotation",
            rr.Points3D(
                [[icr[0], icr[1], 0.01]],
                labels=["centre of rotation" if ok else f"axles miss by {miss:.3f} m"],
                radii=[0.03],
                colors=[[80, 230, 120] if ok else [240, 70, 70]],
                show_labels=True,
            ),
            static=True,
            recording=rec,
        )
    rr.log(
        Paths.report,
        rr.TextDocument(layout_text(spec, steer, icr, miss, len(fixing) < len(lines)), media_type=rr.MediaType.MARKDOWN),
        static=True,
        recording=rec,
    )


def blueprint(spec):
    import rerun.blueprint as rrb

    position, target = draw.eye(spec)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                origin="world",
                name=f"{spec.name}: units, axes, axle lines",
                line_grid=rrb.LineGrid3D(visible=True, spacing=0.25),
                eye_controls=rrb.EyeControls3D(position=position, look_target=target, eye_up=[0, 0, 1]),
            ),
            rrb.TextDocumentView(origin=Paths.report, name="layout"),
            column_shares=[2.2, 1],
        ),
        collapse_panels=True,
    )


def record(spec, steer: dict[str, float], sink) -> None:
    import rerun as rr

    rec = rr.RecordingStream(APPLICATION_ID)
    rec.set_sinks(sink, default_blueprint=blueprint(spec))
    rec.send_recording_name(f"view {spec.name}")
    log_vehicle(rec, spec, steer)
    rec.flush()
    rec.disconnect()
