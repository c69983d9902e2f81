"""``agv-mj mjcf``: the generated MuJoCo model as MJCF."""

from __future__ import annotations

from agv_mj.cli.options import add_options, read_options
from agv_mj.formats.options import ModelOptions, MujocoOptions

# An exported model steers with position actuators: ideal steering needs agv-mj's runner.
EXPORT_MODEL = ModelOptions(steering="servo")


def register(sub) -> None:
    x = sub.add_parser("mjcf", help="write the generated MuJoCo model as MJCF")
    x.add_argument("file", help="vehicle TOML file")
    x.add_argument("-o", "--output", required=True, help="MJCF file (.xml)")
    x.add_argument(
        "--law", dest="law", default="plugin", choices=["plugin", "none"],
        help="declare the native wheel-law plugin instance (default), or write the bare model for stock MuJoCo",
    )
    add_options(x, MujocoOptions, skip=("force_law",))
    add_options(x, ModelOptions, defaults=EXPORT_MODEL)
    x.set_defaults(func=run)


def run(args) -> int:
    from agv_mj.formats.files import check_output, require_outputs, write_text
    from agv_mj.mujoco.export import mjcf
    from agv_mj.vehicle.load import load_spec

    require_outputs(check_output(args.output, flag="-o", suffixes=(".xml",), inputs=[args.file]))
    text = mjcf(load_spec(args.file), read_options(MujocoOptions, args), force_law=args.law, model_options=read_options(ModelOptions, args, base=EXPORT_MODEL))
    write_text(args.output, text)
    print(f"wrote {args.output}")
    return 0
