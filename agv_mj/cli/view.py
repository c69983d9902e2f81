"""``agv-mj view``: one vehicle in Rerun before any simulation: units, axes, columns, mass centre, axle lines."""

from __future__ import annotations

from agv_mj.cli.options import shipped


def register(sub) -> None:
    v = sub.add_parser(
        "view", help="draw a vehicle in Rerun: units labelled, axes, steering columns, mass centre, where the axle lines meet"
    )
    v.add_argument("file", type=shipped("models"), help="vehicle TOML file, or the name of a shipped vehicle")
    v.add_argument(
        "--steer",
        action="append",
        default=[],
        metavar="UNIT=RAD",
        help="a steered unit's angle [rad] (ISO 8855), or a caster's; repeatable (default: 0, casters at their initial angle)",
    )
    v.add_argument("--save", metavar="OUT.rrd", help="write the recording (no viewer needed)")
    v.add_argument("--spawn", action="store_true", help="open a Rerun viewer and stream to it")
    v.set_defaults(func=run)


def run(args) -> int:
    from agv_mj.errors import Problem, SpecError
    from agv_mj.formats.files import atomic_write, check_output, require_outputs
    from agv_mj.vehicle.load import load_spec

    problems = check_output(args.save, flag="--save", suffixes=(".rrd",), inputs=[args.file])
    if not args.save and not args.spawn:
        problems.append(Problem("command line", "--save/--spawn", None, "give one: where the view goes"))
    require_outputs(problems)
    spec = load_spec(args.file)
    steer, bad = {}, []
    names = {u.name: u for u in spec.units}
    for item in args.steer:
        name, _, value = item.partition("=")
        try:
            angle = float(value)
        except ValueError:
            bad.append(Problem("command line", "--steer", item, "must be UNIT=ANGLE with the angle in rad"))
            continue
        if name not in names or not (names[name].steered or names[name].kind == "caster"):
            bad.append(
                Problem(
                    "command line",
                    "--steer",
                    item,
                    "names no steered unit or caster",
                    choices=tuple(n for n, u in names.items() if u.steered or u.kind == "caster"),
                )
            )
            continue
        steer[name] = angle
    if bad:
        raise SpecError(bad)
    import rerun as rr

    from agv_mj.view.static import record

    if args.save:
        atomic_write(args.save, lambda tmp: record(spec, steer, rr.FileSink(str(tmp))))
        print(f"wrote {args.save}")
    if args.spawn:
        rr.spawn(connect=False)
        record(spec, steer, rr.GrpcSink())
    return 0
