"""``agv-mj simulate`` and ``agv-mj bench``: registered here so cli.py stays small."""

from __future__ import annotations

import sys
from pathlib import Path

from agv_mj.errors import EngineError, Problem, SpecError

TRACE_SUFFIXES = (".csv", ".npz")


def load_inputs(path: str, spec):
    """Read an inputs TOML file (an ``[inputs]`` table) and check it against ``spec``."""
    from agv_mj import schema
    from agv_mj.spec import _schedule, check_inputs_for

    from agv_mj.spec import read_toml

    file = str(path)
    doc = read_toml(path)
    problems: list[Problem] = []
    top = schema.Table("inputs file", {"inputs": schema.INPUTS})
    clean = schema.validate(top, doc, (), file, problems)
    if "inputs" not in doc and not problems:
        problems.append(Problem(file, "inputs", None, "is required but missing"))
    if problems:
        raise SpecError(problems)
    problems += check_inputs_for(spec, clean["inputs"], file)
    if problems:
        raise SpecError(problems)
    # Inputs files are written in the vehicle file's frame.
    return _schedule(clean["inputs"], spec.source_frame)


class ProgressBar:
    """A one-line progress bar on stderr, shown only on a terminal."""

    def __init__(self, label: str, stream=None):
        self.label, self.stream = label, stream or sys.stderr
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())

    def __call__(self, frac: float) -> None:
        if self.enabled:
            n = int(30 * frac)
            self.stream.write(f"\r{self.label} [{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}%")
            if frac >= 1:
                self.stream.write("\n")
            self.stream.flush()


def _cmd_simulate(args) -> int:
    from agv_mj.analytic import simulate
    from agv_mj.spec import load_spec

    out = Path(args.output)
    if out.suffix not in TRACE_SUFFIXES:
        raise SpecError([Problem(str(out), "-o", str(out), "trace suffix is not supported", choices=TRACE_SUFFIXES)])
    spec = load_spec(args.file)
    schedule = load_inputs(args.inputs, spec) if args.inputs else None
    if args.duration is not None and not args.duration > 0:
        raise EngineError(f"--duration {args.duration}: must be > 0")
    bar = ProgressBar(f"{spec.name} ({args.engine})")
    if args.engine == "analytic":
        trace = simulate(spec, schedule, duration_s=args.duration, dt_s=args.dt, method=args.method, progress=bar)
    else:
        from agv_mj import mujoco_engine
        from agv_mj.mujoco_model import BuildOptions

        build = BuildOptions(base=args.base, timestep_s=args.timestep)
        law = mujoco_engine.LawOptions(load=args.load)
        law.validate(build.base)
        build.validate()
        trace = mujoco_engine.simulate(spec, schedule, duration_s=args.duration, build=build, law=law, progress=bar, force_law=args.force_law)
    trace.write(out)
    print(f"wrote {out}: {len(trace['time_s'])} rows, {len(trace.names)} columns")
    return 0


def _cmd_bench(args) -> int:
    from agv_mj import bench

    if args.engine == "analytic":
        bench.analytic(args.file, batch=args.batch, steps=args.steps)
    else:
        bench.mujoco_models(steps=args.steps * 50)
        bench.rollout_threads()
        if args.comparer:
            bench.comparer()
    return 0


def _cmd_sweep(args) -> int:
    from agv_mj import batch

    out = Path(args.output)
    if out.suffix != ".csv":
        raise SpecError([Problem(str(out), "-o", str(out), "the results table must end in .csv", choices=(".csv",))])
    if args.threads < 1:
        raise EngineError(f"--threads {args.threads}: must be >= 1")
    sw = batch.load_sweep(args.sweep)
    engines = ("analytic", "mujoco") if args.engine == "both" else (args.engine,)
    print(f"{len(sw.variants)} variants x {len(engines)} engine(s), {sw.duration_s:g} s each")
    rows = batch.run_sweep(sw, engines=engines, threads=args.threads, progress=ProgressBar("sweep"))
    batch.write_table(rows, out)
    keys = list(rows[0])
    print("  ".join(f"{k:>14.14}" for k in keys))
    for r in rows:
        print("  ".join(f"{r[k]:>14.5g}" if isinstance(r[k], float) else f"{str(r[k]):>14.14}" for k in keys))
    print(f"wrote {out}: {len(rows)} rows")
    return 0


def _cmd_mjcf(args) -> int:
    from agv_mj.mujoco_model import BuildOptions, mjcf
    from agv_mj.spec import load_spec

    out = Path(args.output)
    if out.suffix != ".xml":
        raise SpecError([Problem(str(out), "-o", str(out), "MJCF output must end in .xml", choices=(".xml",))])
    build = BuildOptions(base=args.base, timestep_s=args.timestep)
    build.validate()
    text = mjcf(load_spec(args.file), build, force_law=args.force_law)
    tmp = out.with_name(out.name + ".part")
    tmp.write_text(text)
    tmp.replace(out)
    print(f"wrote {out}")
    return 0


def _cmd_compare(args) -> int:
    from agv_mj.case import load_case
    from agv_mj.compare import compare, convergence, format_convergence, format_report

    for opt, suffixes in ((args.save, (".rrd",)), (args.plot, (".png", ".svg", ".pdf"))):
        if opt and Path(opt).suffix not in suffixes:
            raise SpecError([Problem(str(opt), "", str(opt), "output suffix is not supported", choices=suffixes)])
    case = load_case(args.case)
    result = compare(case)
    print(format_report(result))
    if args.save or args.spawn or args.connect is not None:
        from agv_mj import rerun_log

        bp = rerun_log.blueprint(case.spec, rerun_log.signal_names(case.spec))
        rerun_log.open_recording(case.name, save=args.save, spawn=args.spawn, connect=args.connect, blueprint=bp)
        rerun_log.log_comparison(result)
        rerun_log.close_recording()
        if args.save:
            print(f"wrote {args.save}")
    if args.plot:
        from agv_mj.plot import plot_comparison

        print(f"wrote {plot_comparison(result, args.plot)}")
    if args.converge:
        rows = convergence(case)
        print()
        print("convergence: analytic at its case step against MuJoCo as the step (and the slip time constant) is refined")
        print(format_convergence(rows))
        if args.plot:
            from agv_mj.plot import plot_convergence

            p = Path(args.plot)
            print(f"wrote {plot_convergence(rows, p.with_name(p.stem + '_convergence' + p.suffix))}")
    return 0 if result.ok else EXIT_TOLERANCE


EXIT_TOLERANCE = 1


def _mujoco_args(p) -> None:
    p.add_argument("--base", default="planar", choices=["planar", "free"], help="MuJoCo base joints: planar (x, y, yaw) or free")
    p.add_argument("--timestep", type=float, default=5e-4, help="MuJoCo time step in s")


def register(sub) -> None:
    s = sub.add_parser("simulate", help="integrate a vehicle and write a trace")
    s.add_argument("file", help="vehicle TOML file")
    s.add_argument("--engine", default="analytic", choices=["analytic", "mujoco"], help="which engine (default analytic)")
    s.add_argument("--inputs", help="inputs TOML file with an [inputs] table (default: the vehicle file's own)")
    s.add_argument("--duration", type=float, help="seconds (default: the schedule's duration_s)")
    s.add_argument("--dt", type=float, default=5e-4, help="step size in s (rk4) or first trial step (rk45)")
    s.add_argument("--method", default="rk4", choices=["rk4", "rk45"], help="integrator")
    s.add_argument("-o", "--output", required=True, help="trace file (.csv or .npz)")
    _mujoco_args(s)
    s.add_argument("--load", default="prescribed", choices=["prescribed", "contact"], help="MuJoCo normal loads: the spec's load model, or contact forces (needs --base free)")
    s.add_argument("--force-law", default="plugin", choices=["plugin", "python"], help="MuJoCo wheel law: the native plugin (default) or the Python reference callback")
    s.set_defaults(func=_cmd_simulate)

    x = sub.add_parser("mjcf", help="write the generated MuJoCo model as MJCF")
    x.add_argument("file", help="vehicle TOML file")
    x.add_argument("-o", "--output", required=True, help="MJCF file (.xml)")
    x.add_argument("--force-law", default="plugin", choices=["plugin", "none"], help="declare the native wheel-law plugin instance (default) or write the bare model for stock MuJoCo")
    _mujoco_args(x)
    x.set_defaults(func=_cmd_mjcf)

    c = sub.add_parser("compare", help="run a case on both engines; errors, checks, Rerun recording, plot")
    c.add_argument("case", help="comparison case TOML (compare/*.toml)")
    c.add_argument("--save", metavar="OUT.rrd", help="write a Rerun recording (no viewer needed)")
    c.add_argument("--spawn", action="store_true", help="open a Rerun viewer and stream to it")
    c.add_argument("--connect", nargs="?", const="", metavar="URL", help="stream to a running Rerun viewer (default URL if none)")
    c.add_argument("--plot", metavar="OUT.png", help="write a static figure of the key signals")
    c.add_argument("--converge", action="store_true", help="also refine MuJoCo's time step and print the error table")
    c.set_defaults(func=_cmd_compare)

    b = sub.add_parser("bench", help="benchmarks, ratios measured in one run")
    b.add_argument("engine", choices=["analytic", "mujoco"])
    b.add_argument("--file", default=str(Path(__file__).resolve().parent.parent / "models" / "concic3.toml"))
    b.add_argument("--batch", type=int, default=1024)
    b.add_argument("--steps", type=int, default=200)
    b.add_argument("--comparer", action="store_true", help="(mujoco) also time the comparer on the thesis cases, Python callback vs plugin")
    b.set_defaults(func=_cmd_bench)

    w = sub.add_parser("sweep", help="run a grid of variants on both engines (mujoco.rollout, analytic batch)")
    w.add_argument("sweep", help="sweep TOML ([sweep] model, duration_s; [grid] key = [values])")
    w.add_argument("-o", "--output", required=True, help="results table (.csv)")
    w.add_argument("--engine", default="both", choices=["both", "analytic", "mujoco"])
    w.add_argument("--threads", type=int, default=2, help="mujoco.rollout threads")
    w.set_defaults(func=_cmd_sweep)


def _cmd_import_urdf(args) -> int:
    from agv_mj.spec import parse_spec
    from agv_mj.urdf_import import import_urdf, to_toml

    out = Path(args.output)
    if out.suffix != ".toml":
        raise SpecError([Problem(str(out), "-o", str(out), "the vehicle file must end in .toml", choices=(".toml",))])
    imp = import_urdf(args.urdf, args.overlay)
    # The result must itself be a valid vehicle file before anything is written.
    parse_spec(imp.doc, file=f"{out} (imported from {args.urdf})")
    header = f"Imported from {args.urdf} by agv-mj import-urdf" + (f" with overlay {args.overlay}" if args.overlay else "") + ".\nAssumptions:\n" + "\n".join(f"- {a}" for a in imp.assumptions)
    text = to_toml(imp.doc, header)
    tmp = out.with_name(out.name + ".part")
    tmp.write_text(text)
    tmp.replace(out)
    print("assumptions:")
    for a in imp.assumptions:
        print(f"  - {a}")
    print(f"wrote {out}: {len(imp.doc['units'])} units")
    return 0


def register_import(sub) -> None:
    i = sub.add_parser("import-urdf", help="build a vehicle file from a URDF (yourdfpy, no meshes)")
    i.add_argument("urdf", help="robot URDF")
    i.add_argument("-o", "--output", required=True, help="vehicle TOML to write")
    i.add_argument("--overlay", help="TOML with what URDF lacks: [defaults], [units.<joint>], [vehicle], [load], [inputs]")
    i.set_defaults(func=_cmd_import_urdf)
