"""``agv-mj simulate``: integrate one vehicle on either engine and write its trace."""

from __future__ import annotations

import sys

from agv_mj.cli.options import add_options, read_options, shipped
from agv_mj.cli.progress import ProgressBar
from agv_mj.formats.options import AnalyticOptions, ModelOptions, MujocoOptions, RunOptions


def register(sub) -> None:
    s = sub.add_parser("simulate", help="integrate a vehicle and write a trace")
    s.add_argument("file", type=shipped("models"), help="vehicle TOML file, or the name of a shipped vehicle (agv-mj models)")
    s.add_argument("--engine", default="analytic", choices=["analytic", "mujoco"], help="which engine (default: analytic)")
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
    run_opts, model_opts = opts[RunOptions], opts[ModelOptions]
    spec = load_spec(args.file)
    schedule = load_inputs(args.inputs, spec) if args.inputs else None
    note = None
    bar = ProgressBar(f"{spec.name} ({args.engine})")
    if args.engine == "analytic":
        from agv_mj.analytic.run import simulate

        trace = simulate(spec, schedule, duration_s=run_opts.duration_s, options=opts[AnalyticOptions], model_options=model_opts, output_dt_s=run_opts.output_dt_s, progress=bar)
    else:
        from agv_mj.mujoco.build import resolved
        from agv_mj.mujoco.simulator import simulate

        mj_opts = opts[MujocoOptions]
        if mj_opts.timestep_s is None:
            step = resolved(spec, mj_opts, model_opts).timestep_s
            note = f"note: MuJoCo time step {step * 1e3:g} ms, the longest of 0.5 ms, 0.25 ms, ... within the model's stability limit (--timestep to set it)"
        trace = simulate(spec, schedule, duration_s=run_opts.duration_s, options=mj_opts, model_options=model_opts, output_dt_s=run_opts.output_dt_s, progress=bar)
    trace.write(args.output)
    if note:
        print(note, file=sys.stderr)
    print(f"wrote {args.output}: {len(trace['time_s'])} rows, {len(trace.names)} columns")
    return 0
