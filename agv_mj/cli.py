"""The ``agv-mj`` command line.

Every command validates its inputs first; a bad file prints one line per
problem on stderr and exits with status 2, writing nothing.
"""

from __future__ import annotations

import argparse
import json
import sys

from agv_mj.errors import EngineError, SpecError

EXIT_BAD_INPUT = 2


def _cmd_describe(args) -> int:
    from agv_mj.describe import describe, format_text
    from agv_mj.spec import load_spec

    d = describe(load_spec(args.file))
    print(json.dumps(d, indent=2) if args.json else format_text(d))
    return 0


def _cmd_schema(args) -> int:
    from agv_mj.schema import json_schema

    print(json.dumps(json_schema(), indent=2))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="agv-mj", description="Thesis AGV dynamics, analytic and in MuJoCo.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    d = sub.add_parser("describe", help="unit table, DOF, N_var, N_R, ODE order, loads, kinematic class")
    d.add_argument("file", help="vehicle TOML file")
    d.add_argument("--json", action="store_true", help="print JSON instead of text")
    d.set_defaults(func=_cmd_describe)

    s = sub.add_parser("schema", help="print the JSON Schema of the vehicle file format")
    s.set_defaults(func=_cmd_schema)

    _add_later_commands(sub)
    return p


def _add_later_commands(sub) -> None:
    """Commands defined in their own modules (kept out of import time)."""
    from agv_mj import simulate_cli

    simulate_cli.register(sub)
    simulate_cli.register_import(sub)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except SpecError as e:
        for p in e.problems:
            print(f"error: {p}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except EngineError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
