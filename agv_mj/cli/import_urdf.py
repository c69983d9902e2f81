"""``agv-mj import-urdf``: a vehicle file from a URDF, every assumption printed."""

from __future__ import annotations


def register(sub) -> None:
    i = sub.add_parser("import-urdf", help="build a vehicle file from a URDF (yourdfpy, no meshes)")
    i.add_argument("urdf", help="robot URDF")
    i.add_argument("-o", "--output", required=True, help="vehicle TOML to write")
    i.add_argument("--overlay", help="TOML with what URDF lacks: [defaults], [units.<joint>], [vehicle], [load], [inputs]")
    i.set_defaults(func=run)


def run(args) -> int:
    from agv_mj.formats.files import check_output, require_outputs, write_text
    from agv_mj.urdf.build import import_urdf, to_toml
    from agv_mj.vehicle.load import parse_spec

    require_outputs(check_output(args.output, flag="-o", suffixes=(".toml",), inputs=[args.urdf, args.overlay]))
    imp = import_urdf(args.urdf, args.overlay)
    # The result must itself be a valid vehicle file before anything is written.
    parse_spec(imp.doc, file=f"{args.output} (imported from {args.urdf})")
    header = f"Imported from {args.urdf} by agv-mj import-urdf" + (f" with overlay {args.overlay}" if args.overlay else "") + ".\nAssumptions:\n" + "\n".join(f"- {a}" for a in imp.assumptions)
    write_text(args.output, to_toml(imp.doc, header))
    print("assumptions:")
    for a in imp.assumptions:
        print(f"  - {a}")
    print(f"wrote {args.output}: {len(imp.doc['units'])} units")
    return 0
