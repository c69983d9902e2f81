"""``agv-mj sweep``: variants by grid, list and random sampling on both engines, in tasks, to Parquet as they finish."""

from __future__ import annotations

import argparse

from agv_mj.cli.options import shipped
from agv_mj.formats.options import ENGINE_NAMES


def register(sub) -> None:
    w = sub.add_parser(
        "sweep", help="run a sweep's variants on both engines in tasks (local threads or Ray); rows to Parquet as tasks finish"
    )
    w.add_argument("sweep", type=shipped("sweeps"), help="sweep TOML, or the name of a shipped sweep (agv-mj models)")
    w.add_argument("-o", "--output", required=True, help="results table (.parquet, or .csv)")
    w.add_argument("--engine", default="both", choices=["both", *ENGINE_NAMES], help="which engines (default: both)")
    w.add_argument(
        "--backend", default="local", choices=["local", "ray"], help="local threads (default) or Ray (pip install 'agv-mj[ray]')"
    )
    w.add_argument("--address", help="Ray cluster to join (default: start a local one on the loopback interface)")
    w.add_argument("--workers", type=int, default=2, help="concurrent tasks: local threads, or a local Ray's CPUs (default: 2)")
    w.add_argument("--chunk", type=int, help="variants per task (default: the sweep file's, 32)")
    w.add_argument("--resume", action="store_true", help="continue a stopped sweep from the tasks already written")
    w.add_argument("--threads", type=int, help=argparse.SUPPRESS)  # the old name of --workers
    w.set_defaults(func=run)


def run(args) -> int:
    from dataclasses import replace

    from agv_mj.cli.progress import ProgressBar
    from agv_mj.errors import Problem, SpecError
    from agv_mj.formats.files import check_output, require_outputs
    from agv_mj.studies.run import run_sweep
    from agv_mj.studies.sweep import load_design

    problems = []
    workers = args.threads if args.threads is not None else args.workers
    if workers < 1:
        problems.append(Problem("command line", "--workers", workers, "must be >= 1"))
    if args.chunk is not None and not 1 <= args.chunk <= 100_000:
        problems.append(Problem("command line", "--chunk", args.chunk, "must be >= 1 and <= 100000"))
    if args.address and args.backend != "ray":
        problems.append(Problem("command line", "--address", args.address, "needs --backend ray"))
    if problems:
        raise SpecError(problems)
    require_outputs(check_output(args.output, flag="-o", suffixes=(".parquet", ".csv"), inputs=[args.sweep]))
    design = load_design(args.sweep)
    if args.chunk is not None:
        design = replace(design, file=replace(design.file, sweep=replace(design.file.sweep, chunk=args.chunk)))
    engines = ENGINE_NAMES if args.engine == "both" else (args.engine,)
    runs = f"closed loop on {design.track_path.path.name}" if design.track_path is not None else f"{design.duration_s:g} s each"
    print(f"{design.n} variants x {len(engines)} engine(s), {runs}, {len(design.tasks())} tasks of {design.chunk} on {args.backend}")
    parquet = args.output.endswith(".parquet")
    target = args.output if parquet else args.output + ".parquet"
    res = run_sweep(
        design,
        target,
        backend=args.backend,
        workers=workers,
        address=args.address,
        resume=args.resume,
        engines=engines,
        progress=ProgressBar("sweep", total=design.n, unit="variants"),
    )
    if not parquet:
        from pathlib import Path

        from agv_mj.formats.files import atomic_write

        atomic_write(args.output, lambda tmp: _csv(res.table, tmp))
        Path(target).unlink()
    table = res.table
    ok = [s == "ok" for s in table.column("status").to_pylist()]
    dis = sum(bool(x) for x in table.column("disagrees").to_pylist()) // max(1, len(engines))
    skipped = f", {res.tasks_skipped} tasks already done" if res.tasks_skipped else ""
    print(
        f"wrote {args.output}: {table.num_rows} rows ({sum(ok)} ok){skipped}; {dis} variants where the engines "
        f"disagree beyond {design.file.sweep.tolerance_m:g} m; {res.elapsed_s:.1f} s"
    )
    return 0


def _csv(table, tmp) -> None:
    import csv

    rows = table.to_pylist()
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
