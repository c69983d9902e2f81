"""``agv-mj figures``: the thesis's ch. 5 result figures from the shipped cases, both engines."""

from __future__ import annotations


def register(sub) -> None:
    f = sub.add_parser("figures", help="draw the thesis's ch. 5 result figures (both engines) and the low-speed law's bias")
    f.add_argument("--out", default="docs/figures", help="folder for the PNG files (default: docs/figures)")
    f.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from agv_mj.errors import Problem, SpecError

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise SpecError([Problem("command line", "--out", args.out, "is a file; give a folder for the figures")])
    from agv_mj.compare.figures import write_all

    for p in write_all(out):
        print(f"wrote {p}")
    return 0
