"""``agv-mj simulate``: integrate one vehicle on either engine and write its trace."""

from __future__ import annotations

import sys

from agv_mj.cli.options import add_options, read_options, shipped
from agv_mj.cli.progress import ProgressBar
from agv_mj.formats.forces import tyre_note
from agv_mj.formats.options import ENGINE_NAMES, AnalyticOptions, ModelOptions, MujocoOptions, RunOptions


def register(sub) -> None:
    s = sub.add_parser("simulate", help="integrate a vehicle and write a trace")
    s.add_argument("file", type=shipped("models"), help="vehicle TOML file, or the name of a shipped vehicle (agv-mj models)")
    s.add_argument("--engine", default="analytic", choices=list(ENGINE_NAMES), help="which engine (default: analytic)")
    s.add_argument("--inputs", help="inputs TOML file with an [inputs] table (default: the vehicle file's own)")
    s.add_argument("-o", "--output", required=True, help="trace file (.csv or .npz)")
    add_options(s, RunOptions)
    add_options(s, ModelOptions)
    add_options(s, AnalyticOptions)
    add_options(s, MujocoOptions)
    s.set_defaults(func=run)


def run(args) -> int:
    from agv_mj.errors import SpecError
    from agv_mj.formats.files import check_output, require_outputs
    from agv_mj.formats.trace import SUFFIXES
    from agv_mj.vehicle.load import load_inputs, load_spec

    require_outputs(check_output(args.output, flag="-o", suffixes=SUFFIXES, inputs=[args.file, args.inputs]))
    # Every flag is checked, also the other engine's: a bad value is an error, not ignored.
    problems = []
    opts = {}
    for cls in (RunOptions, ModelOptions, AnalyticOptions, MujocoOptions):
        try:
            opts[cls] = read_options(cls, args)
        except SpecError as e:
            problems += e.problems
    if problems:
        raise SpecError(problems)
    from agv_mj import engines
    from agv_mj.api import prepare, simulate

    run_opts = opts[RunOptions]
    vehicle = prepare(load_spec(args.file), model=opts[ModelOptions])
    schedule = load_inputs(args.inputs, vehicle.spec) if args.inputs else None
    bar = ProgressBar(f"{vehicle.spec.name} ({args.engine})")
    trace = simulate(
        vehicle,
        schedule,
        engine=args.engine,
        analytic=opts[AnalyticOptions],
        mujoco=opts[MujocoOptions],
        duration_s=run_opts.duration_s,
        output_dt_s=run_opts.output_dt_s,
        progress=bar,
    )
    trace.write(args.output)
    engine = engines.get(args.engine)
    note = engine.step_note(engines.options_of(engine, analytic=opts[AnalyticOptions], mujoco=opts[MujocoOptions]), trace)
    for line in (note, tyre_note(vehicle.spec.units)):
        if line:
            print(line, file=sys.stderr)
    print(f"wrote {args.output}: {len(trace['time_s'])} rows, {len(trace.names)} columns")
    from agv_mj.vehicle.support import support_report

    for line in support_report(vehicle, trace).lines():  # wheel lift and tip-over (the support polygon)
        print(line)
    return 0
