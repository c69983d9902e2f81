"""``agv-mj mjcf``: the generated MuJoCo model as MJCF."""

from __future__ import annotations

from agv_mj.cli.options import add_options, read_options, shipped
from agv_mj.formats.options import ModelOptions, MujocoOptions

# An exported model steers with position actuators: ideal steering needs agv-mj's runner.
EXPORT_MODEL = ModelOptions(steering="servo")


def register(sub) -> None:
    x = sub.add_parser("mjcf", help="write the generated MuJoCo model as MJCF")
    x.add_argument("file", type=shipped("models"), help="vehicle TOML file, or the name of a shipped vehicle (agv-mj models)")
    x.add_argument("-o", "--output", required=True, help="the vehicle's MJCF file (.xml)")
    x.add_argument(
        "--scene", default=None, help="the scene file that includes it, with floor and light (default: scene.xml beside the vehicle file)"
    )
    x.add_argument(
        "--law",
        dest="law",
        default="plugin",
        choices=["plugin", "none"],
        help="declare the native wheel-law plugin instance (default), or write the bare model for stock MuJoCo",
    )
    add_options(x, MujocoOptions, skip=("force_law",))
    add_options(x, ModelOptions, defaults=EXPORT_MODEL)
    x.set_defaults(func=run)


def run(args) -> int:
    import os
    from pathlib import Path

    from agv_mj.api import mjcf
    from agv_mj.errors import Problem
    from agv_mj.formats.files import check_output, require_outputs, write_text
    from agv_mj.mujoco.export import SCENE
    from agv_mj.vehicle.load import load_spec

    out = Path(args.output)
    scene = Path(args.scene) if args.scene else out.parent / SCENE
    same = (
        [Problem("command line", "--scene", str(scene), "is the vehicle's own file (-o); give the scene another name")]
        if scene.resolve() == out.resolve()
        else []
    )
    require_outputs(
        check_output(args.output, flag="-o", suffixes=(".xml",), inputs=[args.file]),
        check_output(scene, flag="--scene", suffixes=(".xml",), inputs=[args.file, args.output]),
        same,
    )
    files = mjcf(
        load_spec(args.file),
        mujoco=read_options(MujocoOptions, args),
        model=read_options(ModelOptions, args, base=EXPORT_MODEL),
        force_law=args.law,
    )
    (robot_name, robot), scene_text = next((k, v) for k, v in files.items() if k != SCENE), files[SCENE]
    include = os.path.relpath(out.resolve(), scene.resolve().parent)
    write_text(out, robot)
    write_text(scene, scene_text.replace(f'<include file="{robot_name}"/>', f'<include file="{include}"/>'))
    print(f"wrote {out} (the vehicle) and {scene} (the scene that includes it)")
    return 0
