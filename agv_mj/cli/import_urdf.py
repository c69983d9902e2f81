"""``agv-mj import-urdf``: a vehicle file from a URDF or xacro source, every assumption printed, self-checked."""

from __future__ import annotations


def register(sub) -> None:
    i = sub.add_parser("import-urdf", help="build a vehicle file from a URDF or xacro source (yourdfpy, no meshes)")
    i.add_argument("urdf", help="robot URDF, or a xacro source (expanded with the xacro package)")
    i.add_argument("-o", "--output", required=True, help="vehicle TOML to write")
    i.add_argument("--overlay", help="TOML with what URDF lacks: [defaults], [units.<joint>], [vehicle], [load], [inputs]")
    i.add_argument("--xacro-arg", action="append", default=[], metavar="NAME:=VALUE", help="a xacro argument (repeatable)")
    i.add_argument(
        "--package-path", action="append", default=[], metavar="PKG=FOLDER", help="the folder that $(find PKG) names (repeatable)"
    )
    i.set_defaults(func=run)


def _pairs(values, sep: str, flag: str, problems: list) -> dict:
    from agv_mj.errors import Problem

    out = {}
    for v in values:
        name, found, value = v.partition(sep)
        if not found or not name.strip():
            problems.append(Problem("command line", flag, v, f"must be NAME{sep}VALUE"))
        else:
            out[name.strip()] = value
    return out


def run(args) -> int:
    from pathlib import Path

    from agv_mj.errors import Problem, SpecError
    from agv_mj.formats.files import check_output, require_outputs, write_text
    from agv_mj.urdf.build import import_urdf, to_toml
    from agv_mj.vehicle.load import parse_spec

    problems = []
    xacro_args = _pairs(args.xacro_arg, ":=", "--xacro-arg", problems)
    packages = _pairs(args.package_path, "=", "--package-path", problems)
    for pkg, folder in packages.items():
        if not Path(folder).is_dir():
            problems.append(Problem("command line", "--package-path", f"{pkg}={folder}", "the folder does not exist"))
    if problems:
        raise SpecError(problems)
    require_outputs(check_output(args.output, flag="-o", suffixes=(".toml",), inputs=[args.urdf, args.overlay]))
    imp = import_urdf(args.urdf, args.overlay, xacro_args=xacro_args, package_paths=packages)
    # The result must itself be a valid vehicle file before anything is written.
    parse_spec(imp.doc, file=f"{args.output} (imported from {args.urdf})")
    header = (
        f"Imported from {args.urdf} by agv-mj import-urdf"
        + (f" with overlay {args.overlay}" if args.overlay else "")
        + ".\n"
        + imp.check
        + "\nAssumptions:\n"
        + "\n".join(f"- {a}" for a in imp.assumptions)
    )
    write_text(args.output, to_toml(imp.doc, header))
    print("assumptions:")
    for a in imp.assumptions:
        print(f"  - {a}")
    print(imp.check)
    print(f"wrote {args.output}: {len(imp.doc['units'])} units")
    return 0
