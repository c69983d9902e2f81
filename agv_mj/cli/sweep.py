"""``agv-mj sweep``: a grid of variants on both engines, one result row per variant and engine."""

from __future__ import annotations


from agv_mj.cli.options import shipped


def register(sub) -> None:
    w = sub.add_parser("sweep", help="run a grid of variants on both engines (mujoco.rollout, analytic batch)")
    w.add_argument("sweep", type=shipped("sweeps"), help="sweep TOML, or the name of a shipped sweep (agv-mj models)")
    w.add_argument("-o", "--output", required=True, help="results table (.csv)")
    w.add_argument("--engine", default="both", choices=["both", "analytic", "mujoco"], help="which engines (default: both)")
    w.add_argument("--threads", type=int, default=2, help="mujoco.rollout threads (default: 2)")
    w.set_defaults(func=run)


def run(args) -> int:
    from agv_mj.cli.progress import ProgressBar
    from agv_mj.errors import Problem, SpecError
    from agv_mj.formats.files import check_output, require_outputs
    from agv_mj.studies import sweep as sweeps

    require_outputs(check_output(args.output, flag="-o", suffixes=(".csv",), inputs=[args.sweep]))
    if args.threads < 1:
        raise SpecError([Problem("command line", "--threads", args.threads, "must be >= 1")])
    sw = sweeps.load_sweep(args.sweep)
    engines = ("analytic", "mujoco") if args.engine == "both" else (args.engine,)
    print(f"{len(sw.variants)} variants x {len(engines)} engine(s), {sw.duration_s:g} s each")
    rows = sweeps.run_sweep(sw, engines=engines, threads=args.threads, progress=ProgressBar("sweep"))
    sweeps.write_table(rows, args.output)
    keys = list(rows[0])
    print("  ".join(f"{k:>14.14}" for k in keys))
    for r in rows:
        print("  ".join(f"{r[k]:>14.5g}" if isinstance(r[k], float) else f"{str(r[k]):>14.14}" for k in keys))
    print(f"wrote {args.output}: {len(rows)} rows")
    return 0
