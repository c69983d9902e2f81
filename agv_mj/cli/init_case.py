"""``agv-mj init-case``: a comparison case for a user's vehicle to start from."""

from __future__ import annotations

from agv_mj.cli.options import shipped


def register(sub) -> None:
    c = sub.add_parser("init-case", help="write a comparison case for a vehicle: its inputs, the main signals, budget tolerances")
    c.add_argument("file", type=shipped("models"), help="vehicle TOML file, or the name of a shipped vehicle")
    c.add_argument("-o", "--output", required=True, metavar="CASE.toml", help="the case file to write (refused if it exists)")
    c.add_argument("--duration", type=float, default=None, help="run length [s] (default: the vehicle's inputs', else 3 s)")
    c.set_defaults(func=run)


def case_document(spec, vehicle_path, case_path, duration_s=None) -> dict:
    """The case as a TOML document: the vehicle's own inputs (or 1 A on every driven unit), body and per-unit signals."""
    import os

    rel = os.path.relpath(os.path.abspath(vehicle_path), os.path.dirname(os.path.abspath(case_path)))
    if rel.startswith(os.pardir + os.sep + os.pardir):
        rel = os.path.abspath(vehicle_path)  # far away: an absolute path reads better
    doc: dict = {
        "case": {
            "name": f"{spec.name}-start",
            "description": f"{spec.name}: both engines on its inputs (written by agv-mj init-case)",
            "model": rel,
        }
    }
    if spec.inputs is None:
        doc["inputs"] = {
            "duration_s": duration_s or 3.0,
            "current_A": {u.name: {"type": "step", "after": 1.0} for u in spec.units if u.driven},
        }
    elif duration_s:
        doc["case"]["duration_s"] = duration_s
    if spec.dof == 2:
        doc["case"]["dof"] = 3  # MuJoCo's planar base cannot hold v at 0: compare at 3 DOF
    names = ["u_mps", "v_mps", "r_radps", "yaw_rad"]
    for u in spec.units:
        names += (
            [f"{u.name}.slip_rad", f"{u.name}.F_lat_N"]
            + ([f"{u.name}.omega_radps"] if u.driven else [])
            + ([f"{u.name}.steer_rad"] if u.kind != "driving" else [])
        )
    doc["signals"] = [{"name": n} for n in names]
    return doc


def case_text(doc: dict, header: str) -> str:
    """TOML of the case with its signals as ``[[signals]]`` tables, last."""
    from agv_mj.formats.files import toml_text

    rest = {k: v for k, v in doc.items() if k != "signals"}
    return toml_text(rest, header) + "".join(f'\n[[signals]]\nname = "{s["name"]}"\n' for s in doc["signals"])


def run(args) -> int:
    from pathlib import Path

    from agv_mj.errors import Problem
    from agv_mj.formats.files import check_output, require_outputs, write_text
    from agv_mj.vehicle.load import load_spec

    problems = check_output(args.output, flag="--output", suffixes=(".toml",), inputs=[args.file])
    if not problems and Path(args.output).exists():
        problems = [Problem("command line", "--output", args.output, "exists; init-case does not overwrite a case")]
    if args.duration is not None and not args.duration > 0:
        problems.append(Problem("command line", "--duration", args.duration, "must be > 0"))
    require_outputs(problems)
    spec = load_spec(args.file)
    doc = case_document(spec, args.file, args.output, args.duration)
    header = (
        "Written by agv-mj init-case. The tolerances are the error budget (docs/compare.md): add\n"
        "model_difference (with a note) only for a modelling difference you can derive, and record\n"
        "your claims as [[checks]]. Run it: agv-mj compare " + str(args.output)
    )
    write_text(args.output, case_text(doc, header))
    print(f"wrote {args.output}")
    return 0
