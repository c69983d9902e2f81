"""``agv-mj bench``: benchmarks printing ratios measured in one run."""

from __future__ import annotations


def register(sub) -> None:
    b = sub.add_parser("bench", help="benchmarks, ratios measured in one run")
    b.add_argument(
        "what",
        choices=["analytic", "mujoco", "sweep", "equations", "track"],
        help="what to measure: an engine, sweeps on Ray (needs the ray extra), deriving the equations (agv-mj equations), "
        "or the closed loop against the open loop (agv-mj track)",
    )
    b.add_argument(
        "--file", action="append", help="vehicle file of the analytic benchmark, repeatable (default: CONCIC-3 and the six-wheel AGV)"
    )
    b.add_argument("--batch", type=int, default=1024, help="batch size of the analytic benchmark (default: 1024)")
    b.add_argument("--steps", type=int, default=200, help="steps per measurement (default: 200; MuJoCo: 50 times as many)")
    b.add_argument("--tasks", type=int, default=8, help="(sweep) tasks per measurement (default: 8)")
    b.add_argument("--chunk", type=int, default=32, help="(sweep) variants per task (default: 32, the sweep files' default)")
    b.add_argument("--runs", type=int, default=256, help="(track) closed-loop runs in the batch (default: 256)")
    b.add_argument("--comparer", action="store_true", help="(mujoco) also time the comparer on the thesis cases, Python callback vs plugin")
    b.set_defaults(func=run)


def run(args) -> int:
    from agv_mj.errors import Problem, SpecError

    bad = [
        Problem("command line", flag, v, "must be >= 1")
        for flag, v in (
            ("--batch", args.batch),
            ("--steps", args.steps),
            ("--tasks", args.tasks),
            ("--chunk", args.chunk),
            ("--runs", args.runs),
        )
        if v < 1
    ]
    if bad:
        raise SpecError(bad)
    BENCHES[args.what](args)
    return 0


def _sweep(args) -> None:
    from agv_mj.bench.sweep import sweep_bench

    sweep_bench(tasks=args.tasks, chunk=args.chunk)


def _analytic(args) -> None:
    from agv_mj.bench.analytic import DEFAULT_FILES, analytic

    analytic(tuple(args.file or DEFAULT_FILES), batch=args.batch, steps=args.steps)


def _mujoco(args) -> None:
    from agv_mj.bench import mujoco as bm

    bm.mujoco_models(steps=args.steps * 50)
    bm.runner_costs()
    bm.steered_loops()
    bm.rollout_threads()
    if args.comparer:
        bm.comparer()


def _equations(args) -> None:
    from agv_mj.equations.cache import enlarge_sympy_cache

    enlarge_sympy_cache()  # what agv-mj equations derives with
    from agv_mj.bench.equations import equations_bench

    equations_bench(args.file, batch=args.batch)


def _track(args) -> None:
    from agv_mj.bench.track import batch_throughput, closed_over_open

    closed_over_open()
    from agv_mj import engines

    for engine in engines.NAMES:
        batch_throughput(runs=args.runs, engine=engine)


BENCHES = {
    "analytic": _analytic,
    "mujoco": _mujoco,
    "sweep": _sweep,
    "equations": _equations,
    "track": _track,
}  # what `agv-mj bench WHAT` measures
