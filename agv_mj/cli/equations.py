"""``agv-mj equations``: a vehicle's equations of motion, derived symbolically in the thesis's chapter-4 steps."""

from __future__ import annotations

from agv_mj.cli.options import add_options, read_options, shipped
from agv_mj.formats.options import EQUATION_FORMATS, ModelOptions

SUFFIXES = {"markdown": (".md", ".markdown"), "latex": (".tex",), "json": (".json",), "python": (".py",)}


def register(sub) -> None:
    e = sub.add_parser("equations", help="the vehicle's equations of motion, derived symbolically (thesis ch. 4 steps)")
    e.add_argument("file", type=shipped("models"), help="vehicle TOML file, or the name of a shipped vehicle (agv-mj models)")
    e.add_argument(
        "--format", default="markdown", choices=EQUATION_FORMATS, help="markdown (default), latex, json, or python (generated code)"
    )
    e.add_argument("--numeric", action="store_true", help="substitute the vehicle's parameter values (default: parameters stay symbols)")
    e.add_argument(
        "--frame",
        default="iso",
        choices=["iso", "thesis"],
        help="iso: ISO 8855, the project's frame (default); thesis: the thesis's (y right, z down), as its printed equations",
    )
    e.add_argument("-o", "--output", help="write to this file (default: standard output)")
    add_options(e, ModelOptions)
    e.set_defaults(func=run)


def run(args) -> int:
    from agv_mj.errors import Problem, SpecError
    from agv_mj.formats.files import check_output, require_outputs, write_text

    if args.format == "python" and args.frame != "iso":
        raise SpecError(
            [Problem("command line", "--frame", args.frame, "the generated code is in ISO 8855, as the engines", choices=("iso",))]
        )
    require_outputs(check_output(args.output, flag="-o", suffixes=SUFFIXES[args.format], inputs=[args.file]))
    opts = read_options(ModelOptions, args)
    from agv_mj.equations.cache import enlarge_sympy_cache

    enlarge_sympy_cache()  # before sympy's import, below
    from agv_mj.api import prepare
    from agv_mj.equations.derive import derive
    from agv_mj.equations.render import render
    from agv_mj.vehicle.load import load_spec

    text = render(derive(prepare(load_spec(args.file), model=opts)), args.format, num=args.numeric, frame=args.frame)
    if args.output:
        write_text(args.output, text)
        print(f"wrote {args.output}")
    else:
        print(text, end="")
    return 0
