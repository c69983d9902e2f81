"""``agv-mj track``: drive a path in closed loop on either engine or both; errors, currents, the engines' difference."""

from __future__ import annotations

import sys

from agv_mj.cli.options import shipped
from agv_mj.formats.options import ENGINE_NAMES as NAMES


def register(sub) -> None:
    t = sub.add_parser("track", help="follow a path in closed loop (inverse dynamics + Kanayama + wheel-speed PI) on one engine or both")
    t.add_argument("file", type=shipped("models"), help="vehicle TOML file, or the name of a shipped vehicle (agv-mj models)")
    t.add_argument("path", type=shipped("paths"), help="path TOML file, or the name of a shipped path (paths/*.toml)")
    t.add_argument("--speed", type=float, metavar="V", help="cruise speed [m/s]: scales the path's speed profile (default: the path's)")
    t.add_argument("--engine", default="both", choices=[*NAMES, "both"], help="which engine (default: both)")
    t.add_argument("--json", metavar="OUT.json", help="write the metrics as JSON")
    t.add_argument("--plot", metavar="OUT.png", help="write a figure: the paths and the cross-track errors")
    t.add_argument("--save", metavar="OUT.rrd", help="write a Rerun recording: the reference path and both vehicles")
    t.set_defaults(func=run)


def run(args) -> int:
    import json
    import math

    from agv_mj.errors import Problem, SpecError
    from agv_mj.formats.files import atomic_write, check_output, require_outputs

    if args.speed is not None and not (math.isfinite(args.speed) and 1e-3 <= args.speed <= 100):
        raise SpecError([Problem("command line", "--speed", args.speed, "must be a number >= 0.001 and <= 100")])
    inputs = [args.file, args.path]
    require_outputs(
        check_output(args.json, flag="--json", suffixes=(".json",), inputs=inputs),
        check_output(args.plot, flag="--plot", suffixes=(".png", ".svg", ".pdf"), inputs=inputs),
        check_output(args.save, flag="--save", suffixes=(".rrd",), inputs=inputs),
    )
    from agv_mj.analytic.run import model_of
    from agv_mj.api import prepare
    from agv_mj.control.linear import closed_loop_eigenvalues
    from agv_mj.control.mission import mission_figures
    from agv_mj.control.reference import load_path, reference_of
    from agv_mj.control.run import compare_runs, controller_vehicle, track
    from agv_mj.control.tracker import Gains

    vehicle = prepare(args.file)
    spec = vehicle.spec
    from agv_mj.formats.forces import tyre_note

    note = tyre_note(spec.units)
    if note:
        print(note, file=sys.stderr)
    path = load_path(args.path)
    ref = reference_of(path, args.speed, period_s=1.0 / Gains().rate_hz)  # an endless run refused before the path is tabulated
    engines = NAMES if args.engine == "both" else (args.engine,)
    lam = closed_loop_eigenvalues(model_of(controller_vehicle(vehicle)), ref.plan.cruise_mps)
    print(f"{spec.name} on {path.path.name} at {ref.plan.cruise_mps:g} m/s ({path.length_m:.3g} m, {ref.duration_s:.4g} s)")
    print(
        "closed-loop eigenvalues at cruise (analytic model, 1/s): " + ", ".join(_c(x) for x in lam[:6]) + (" ..." if len(lam) > 6 else "")
    )
    runs, missions = {}, {}
    for e in engines:
        runs[e] = r = track(vehicle, ref, e)
        missions[e] = mission_figures(r, spec)
        m = r.metrics()
        print(
            f"  {e:<8} cross-track RMS {m['cross_track_rms_m'] * 1e3:.3f} mm, max {m['cross_track_max_m'] * 1e3:.3f} mm; "
            f"heading RMS {m['heading_rms_rad'] * 1e3:.3f} mrad; peak current {m['peak_current_A']:.3g} A; "
            f"motors drew {missions[e]['mechanical_drawn_J']:.4g} J"
            + ("" if r.time_s[-1] >= ref.duration_s else f"; DIVERGED at t = {r.time_s[-1]:.3g} s")
        )
    out = {
        "vehicle": spec.name,
        "path": path.path.name,
        "cruise_mps": ref.plan.cruise_mps,
        "engines": {e: {**r.metrics(), "mission": missions[e]} for e, r in runs.items()},
        "closed_loop_eigenvalues_per_s": [[float(x.real), float(x.imag)] for x in lam],
    }
    if len(runs) == 2:
        d = compare_runs(runs)
        out["difference"] = d
        print(
            f"  engines differ: cross-track RMS by {d['cross_track_rms_difference_m'] * 1e3:.3f} mm; tracked points "
            f"at most {d['point_distance_max_m'] * 1e3:.3f} mm apart"
        )
    if args.json:
        atomic_write(args.json, lambda tmp: tmp.write_text(json.dumps(out, indent=2) + "\n"))
        print(f"wrote {args.json}")
    if args.plot:
        atomic_write(args.plot, lambda tmp: _plot(ref, runs, tmp, args.plot))
        print(f"wrote {args.plot}")
    if args.save:
        from agv_mj.view.tracking import write_recording

        atomic_write(args.save, lambda tmp: write_recording(vehicle, ref, runs, tmp))
        print(f"wrote {args.save}")
    diverged = any(r.time_s[-1] < ref.duration_s for r in runs.values())
    return 1 if diverged else 0


def _c(x) -> str:
    return f"{x.real:.3g}" if abs(x.imag) < 1e-9 else f"{x.real:.3g}{x.imag:+.3g}j"


def _plot(ref, runs, tmp, name) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {"analytic": "tab:blue", "mujoco": "tab:orange"}
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 5))
    a.plot(ref.track.x, ref.track.y, color="tab:green", lw=3, alpha=0.4, label="reference path")
    for e, r in runs.items():
        a.plot(r.point_xy[:, 0], r.point_xy[:, 1], color=colours[e], lw=1, label=f"{e}: tracked point")
        b.plot(r.time_s, r.cross_track_m * 1e3, color=colours[e], label=e)
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("X [m]")
    a.set_ylabel("Y [m]")
    a.legend()
    a.set_title("path (ground frame, ISO 8855)")
    b.set_xlabel("time [s]")
    b.set_ylabel("cross-track error [mm] (left positive)")
    b.legend()
    b.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(tmp, format=str(name).rsplit(".", 1)[-1])
    plt.close(fig)
