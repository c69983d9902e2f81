"""``agv-mj describe``: the thesis's bookkeeping for a vehicle; ``agv-mj schema``: the file format as JSON Schema."""

from __future__ import annotations

import json

from agv_mj.cli.options import shipped


def register(sub) -> None:
    d = sub.add_parser("describe", help="unit table, DOF, N_var, N_R, ODE order, loads, kinematic class")
    d.add_argument("file", type=shipped("models"), help="vehicle TOML file, or the name of a shipped vehicle (agv-mj models)")
    d.add_argument("--json", action="store_true", help="print JSON instead of text")
    d.set_defaults(func=run)
    s = sub.add_parser("schema", help="print the JSON Schema of the vehicle file format")
    s.set_defaults(func=run_schema)


def run(args) -> int:
    from agv_mj.vehicle.describe import describe, format_text
    from agv_mj.vehicle.load import load_spec

    d = describe(load_spec(args.file))
    print(json.dumps(d, indent=2) if args.json else format_text(d))
    return 0


def run_schema(args) -> int:
    from agv_mj.formats.schema import vehicle_schema

    print(json.dumps(vehicle_schema(), indent=2))
    return 0
