"""``agv-mj compare``: a case on both engines; errors, claims, Rerun recording, figure, convergence."""

from __future__ import annotations

import sys
from pathlib import Path

from agv_mj.cli.options import shipped

EXIT_TOLERANCE = 1


def register(sub) -> None:
    c = sub.add_parser("compare", help="run a case on both engines; errors, checks, Rerun recording, plot")
    c.add_argument("case", type=shipped("compare"), help="comparison case TOML, or the name of a shipped case (agv-mj models)")
    c.add_argument("--save", metavar="OUT.rrd", help="write a Rerun recording (no viewer needed)")
    c.add_argument("--spawn", action="store_true", help="open a Rerun viewer and stream to it")
    c.add_argument("--connect", nargs="?", const="", metavar="URL", help="stream to a running Rerun viewer (default URL if none)")
    c.add_argument("--plot", metavar="OUT.png", help="write a static figure of the key signals")
    c.add_argument(
        "--converge", action="store_true", help="also print the errors at MuJoCo's steps dt, dt/2, dt/4 (the runs of the error budget)"
    )
    c.add_argument("--json", metavar="OUT.json", help="write every signal's budget and verdict, the claims and the timings as JSON")
    c.set_defaults(func=run)


def run(args) -> int:
    from agv_mj.compare.case import load_case
    from agv_mj.compare.report import format_convergence, format_report
    from agv_mj.compare.run import compare, convergence_rows
    from agv_mj.formats.files import atomic_write, check_output, require_outputs

    plot_suffixes = (".png", ".svg", ".pdf")
    require_outputs(
        check_output(args.save, flag="--save", suffixes=(".rrd",), inputs=[args.case]),
        check_output(args.plot, flag="--plot", suffixes=plot_suffixes, inputs=[args.case]),
        check_output(args.json, flag="--json", suffixes=(".json",), inputs=[args.case]),
    )
    case = load_case(args.case)
    from agv_mj.formats.forces import tyre_note

    note = tyre_note(case.spec.units)
    if note:
        print(note, file=sys.stderr)
    result = compare(case)
    print(format_report(result))
    if args.save:
        from agv_mj.view import comparison as rerun_log

        atomic_write(args.save, lambda tmp: rerun_log.write_recording(result, tmp))
        print(f"wrote {args.save}")
    if args.spawn or args.connect is not None:
        from agv_mj.view import comparison as rerun_log

        rerun_log.stream_recording(result, spawn=args.spawn, connect=args.connect)
    if args.plot:
        from agv_mj.compare.plot import plot_comparison

        print(f"wrote {plot_comparison(result, args.plot)}")
    if args.json:
        import json

        from agv_mj.compare.report import to_dict
        from agv_mj.formats.files import write_text

        write_text(args.json, json.dumps(to_dict(result), indent=2))
        print(f"wrote {args.json}")
    if args.converge:
        rows = convergence_rows(result)
        print()
        print("convergence: analytic at its case step against MuJoCo as the step (and the slip time constant) is refined")
        print(format_convergence(rows))
        if args.plot:
            from agv_mj.compare.plot import plot_convergence

            p = Path(args.plot)
            print(f"wrote {plot_convergence(rows, p.with_name(p.stem + '_convergence' + p.suffix))}")
    return 0 if result.ok else EXIT_TOLERANCE
