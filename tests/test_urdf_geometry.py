"""URDF import of robots written for these tests (tests/data/urdf_own/SOURCE.md).

Expected numbers are the files' own values (their <origin> and <inertial>
entries and the geometry stated in each file's comment), worked out by hand
here, not taken from the importer's forward kinematics.
"""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path

import numpy as np
import pytest

from agv_mj.cli import main
from agv_mj.errors import SpecError
from agv_mj.urdf.build import import_urdf
from agv_mj.vehicle.describe import kinematic_class
from agv_mj.vehicle.load import parse_spec
from agv_mj.vehicle.loads import is_statically_indeterminate, static_loads

OWN = Path(__file__).parent / "data" / "urdf_own"
PARTS = {"car_parts": str(OWN / "car_parts")}


def by_name(doc):
    return {u["name"]: u for u in doc["units"]}


# ---------------------------------------------------------------- the car turned by 1.57 instead of pi/2

# car_rpy157.urdf: chassis 1400 kg at the chassis origin; four 20 kg wheels at x = +-1.3;
# two 5 kg knuckles at the front (x = +1.3). Mass centre x = 2 * 5 * 1.3 / 1490 ahead of the axle midpoint.
CAR_MASS = 1400 + 4 * 20 + 2 * 5
CAR_CG_X = 2 * 5 * 1.3 / CAR_MASS


def test_car_frame_from_the_wheels_not_the_root_link():
    r = import_urdf(OWN / "car_rpy157.urdf")
    u = by_name(r.doc)
    rl, rr = u["rear_left_wheel_joint"], u["rear_right_wheel_joint"]
    fl, fr = u["front_left_steer_joint"], u["front_right_steer_joint"]
    # The rear axle is one line across the car: equal x, though the root link is 0.796 mrad off.
    assert rl["position_m"][0] == rr["position_m"][0]
    assert fl["position_m"][0] == fr["position_m"][0]
    assert rl["position_m"][0] == pytest.approx(-1.3 - CAR_CG_X, abs=2e-6)
    assert fl["position_m"][0] - rl["position_m"][0] == pytest.approx(2.6, abs=2e-6)
    assert rl["position_m"][1] - rr["position_m"][1] == pytest.approx(1.6, abs=2e-6)
    assert rl["position_m"][1] > 0  # left is +y (ISO 8855)
    assert fl["kind"] == "steering" and rl["kind"] == "driving"  # transmissions: rear wheels, steering hinges
    assert r.doc["body"]["mass_kg"] == pytest.approx(CAR_MASS)
    yaw = (math.pi / 2 - 1.57) * 1e3  # mrad
    assert any(f"{-yaw:.4g} mrad" in a and "rounding" in a for a in r.assumptions)


def test_car_is_a_car_with_determinate_statics():
    doc = import_urdf(OWN / "car_rpy157.urdf").doc
    doc["load"] = {"model": "static"}
    spec = parse_spec(doc)
    k = kinematic_class(spec)
    assert k["type"] == "(1,1)" and k["delta_s"] == 1  # one steering degree of freedom
    assert not is_statically_indeterminate(spec)
    F = static_loads(spec)
    W = CAR_MASS * 9.81
    # Two axles 2.6 m apart: the front axle carries W (1.3 + x_cg) / 2.6, shared by its two wheels.
    names = [x.name for x in spec.units]
    front = F[names.index("front_left_steer_joint")] + F[names.index("front_right_steer_joint")]
    assert front == pytest.approx(W * (1.3 + CAR_CG_X) / 2.6, rel=1e-5)


def test_car_without_the_frame_fix_would_not_be_a_car():
    """The 0.796 mrad turn puts the rear wheels 2 * 0.8 * sin(0.796e-3) = 1.27 mm apart in the root frame: the test above can fail."""
    d = 2 * 0.8 * math.sin(math.pi / 2 - 1.57)
    assert d == pytest.approx(1.27e-3, abs=1e-5)


# ---------------------------------------------------------------- signed geometry


def test_swerve_inboard_offsets_keep_their_sign():
    r = import_urdf(OWN / "swerve_inboard.urdf")
    u = by_name(r.doc)
    for name, (x, y) in {
        "fl_steer": (0.30, 0.25),
        "fr_steer": (0.30, -0.25),
        "rl_steer": (-0.30, 0.25),
        "rr_steer": (-0.30, -0.25),
    }.items():
        m = u[name]
        assert m["kind"] == "driving_steering"
        assert m["position_m"] == pytest.approx([x, y], abs=1e-6)  # symmetric masses: cg at the origin
        assert m["steering"]["type"] == "A"
        assert m["steering"]["offset_m"] == pytest.approx(-0.09)  # inboard
        assert m["steering"]["column_length_m"] == pytest.approx(0.04)
        assert m["radius_m"] == pytest.approx(0.05)
        # The wheel centre at zero steer: y = +-0.16 (the file's comment).
        unit = next(v for v in parse_spec(r.doc).units if v.name == name)
        assert unit.wheel_centre_xy(0.0) == pytest.approx((x, math.copysign(0.16, y)), abs=1e-6)
    assert sum("inboard" in a for a in r.assumptions) == 4


def test_leading_casters_import_as_turned_trailing_casters():
    r = import_urdf(OWN / "leading_casters.urdf")
    u = by_name(r.doc)
    # base 25 kg at x = 0.1; hubs 2 x 0.5 and wheels 2 x 1 kg at x = 0; forks 2 x 0.2 at 0.35; caster wheels 2 x 0.1 at 0.38
    cg_x = (25 * 0.1 + 2 * 0.2 * 0.35 + 2 * 0.1 * 0.38) / (25 + 1 + 2 + 0.4 + 0.2)
    for side in ("left", "right"):
        c = u[f"{side}_caster_swivel"]
        assert c["kind"] == "caster"
        assert c["caster"]["trail_m"] == pytest.approx(0.03)
        assert c["caster"]["initial_angle_rad"] == pytest.approx(math.pi, abs=1e-6)  # leading
        assert c["caster"]["column_length_m"] == pytest.approx(0.05)
        assert c["position_m"][0] == pytest.approx(0.35 - cg_x, abs=1e-6)
        unit = next(v for v in parse_spec(r.doc).units if v.name == c["name"])
        wx, _ = unit.wheel_centre_xy(unit.caster.initial_angle_rad)
        assert wx == pytest.approx(0.38 - cg_x, abs=1e-6)  # the wheel ahead of its swivel
    assert any("leading" in a for a in r.assumptions)
    assert sum("prismatic" in a and "rigid" in a for a in r.assumptions) == 2


# ---------------------------------------------------------------- self-check


def test_self_check_fails_naming_the_wheel(tmp_path):
    """A module wheel both ahead of and beside its steering axis cannot be held by one offset."""
    text = (
        (OWN / "swerve_inboard.urdf")
        .read_text()
        .replace(
            '<origin xyz="0 -0.09 -0.04" rpy="-1.5707963267948966 0 0"/>',
            '<origin xyz="0.02 -0.09 -0.04" rpy="-1.5707963267948966 0 0"/>',
            1,
        )
    )
    bad = tmp_path / "skewed.urdf"
    bad.write_text(text)
    with pytest.raises(SpecError) as e:
        import_urdf(bad)
    (p,) = e.value.problems
    assert "fl_steer" in p.path and "self-check" in p.message and "20 mm" in p.message


def test_every_import_reports_its_self_check():
    for f in ("car_rpy157.urdf", "swerve_inboard.urdf", "leading_casters.urdf"):
        r = import_urdf(OWN / f)
        assert r.check.startswith("self-check: 4 units rebuilt")


# ---------------------------------------------------------------- fixed-joint wheels, overlays


def test_fixed_joint_wheels_are_named_and_can_be_declared(tmp_path):
    with pytest.raises(SpecError) as e:
        import_urdf(OWN / "fixed_wheels.urdf")
    assert "'left_wheel_joint' (fixed)" in str(e.value) and "wheel = true" in str(e.value)
    ov = tmp_path / "ov.toml"
    ov.write_text("[units.left_wheel_joint]\nwheel = true\n[units.right_wheel_joint]\nwheel = true\n")
    r = import_urdf(OWN / "fixed_wheels.urdf", ov)
    u = by_name(r.doc)
    assert u["left_wheel_joint"]["kind"] == "driving" and u["left_wheel_joint"]["radius_m"] == pytest.approx(0.06)
    assert u["left_wheel_joint"]["position_m"][1] - u["right_wheel_joint"]["position_m"][1] == pytest.approx(0.30)
    ball = u["caster_joint"]
    assert ball["kind"] == "caster" and ball["radius_m"] == pytest.approx(0.02)
    assert ball["position_m"][0] - u["left_wheel_joint"]["position_m"][0] == pytest.approx(-0.2)


@pytest.mark.parametrize(
    "entry, expect",
    [
        (
            "[units.fr_drive]\ncornering_stiffness_N_per_rad = 100.0\n",
            "units.fr_drive.cornering_stiffness_N_per_rad = 100.0: does not apply to 'fr_drive', a wheel under a "
            "steering joint (the unit is made from the steering joint 'fr_steer': set it there)",
        ),
        ("[units.fl_steer]\nradius_m = 0.05\n", "units.fl_steer.radius_m = 0.05: does not apply to 'fl_steer', a steering joint"),
        ("[units.fl_stear]\npowered = false\n", "units.fl_stear: names no joint of this URDF (did you mean 'fl_steer'?)"),
        ("[units.fl_steer]\nwheel = true\n", "units.fl_steer.wheel = True: does not apply"),
    ],
)
def test_every_overlay_entry_must_apply(tmp_path, entry, expect):
    ov = tmp_path / "ov.toml"
    ov.write_text(entry)
    with pytest.raises(SpecError) as e:
        import_urdf(OWN / "swerve_inboard.urdf", ov)
    assert any(expect in str(p) for p in e.value.problems), str(e.value)


# ---------------------------------------------------------------- xacro


def test_xacro_source_expands_with_args_and_package_paths():
    r = import_urdf(OWN / "car.urdf.xacro", xacro_args={"track": "1.5"}, package_paths=PARTS)
    u = by_name(r.doc)
    assert u["rear_left_wheel_joint"]["position_m"][1] - u["rear_right_wheel_joint"]["position_m"][1] == pytest.approx(1.5)
    assert u["front_left_steer_joint"]["position_m"][0] - u["rear_left_wheel_joint"]["position_m"][0] == pytest.approx(2.6)
    assert any("expanded with xacro (track:=1.5)" in a for a in r.assumptions)
    default = import_urdf(OWN / "car.urdf.xacro", package_paths=PARTS)
    assert by_name(default.doc)["rear_left_wheel_joint"]["position_m"][1] == pytest.approx(0.8)


def test_xacro_refusal_is_one_line_naming_the_package(tmp_path, capsys):
    out = tmp_path / "car.toml"
    assert main(["import-urdf", str(OWN / "car.urdf.xacro"), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "$(find car_parts)" in err[0] and "--package-path car_parts=FOLDER" in err[0]
    assert not out.exists() and os.listdir(tmp_path) == []


def test_cli_xacro_import_writes_and_prints_the_check(tmp_path, capsys):
    out = tmp_path / "car.toml"
    rc = main(
        [
            "import-urdf",
            str(OWN / "car.urdf.xacro"),
            "--xacro-arg",
            "track:=1.4",
            "--package-path",
            f"car_parts={OWN / 'car_parts'}",
            "-o",
            str(out),
        ]
    )
    assert rc == 0
    printed = capsys.readouterr().out
    assert "self-check: 4 units" in printed
    doc = tomllib.loads(out.read_text())
    ys = sorted(x["position_m"][1] for x in doc["units"] if x["kind"] == "driving")
    assert ys[1] - ys[0] == pytest.approx(1.4)
    assert main(["import-urdf", str(OWN / "car.urdf.xacro"), "--xacro-arg", "track=1.4", "-o", str(tmp_path / "x.toml")]) == 2
    assert "--xacro-arg = 'track=1.4': must be NAME:=VALUE" in capsys.readouterr().err


def test_imported_swerve_runs_in_both_engines():
    """Inboard offsets are physics, not bookkeeping: both engines run the imported base, straight ahead at equal currents."""
    from helpers import analytic_run, mujoco_run

    doc = import_urdf(OWN / "swerve_inboard.urdf").doc
    doc["inputs"] = {
        "duration_s": 1.0,
        "current_A": {n: {"type": "step", "after": 1.0} for n in ("fl_steer", "fr_steer", "rl_steer", "rr_steer")},
    }
    spec = parse_spec(doc)
    a = analytic_run(spec, None, 1.0)
    m = mujoco_run(spec, None, 1.0)
    assert a["u_mps"][-1] > 0.01
    assert np.max(np.abs(a["v_mps"])) < 1e-9  # symmetric: no side speed
    assert np.max(np.abs(a["u_mps"] - m["u_mps"])) < 0.02 * a["u_mps"][-1]


@pytest.mark.parametrize(
    "make, expect",
    [
        (
            lambda t: t.replace(
                "</robot>", '<joint name="loop" type="fixed"><parent link="fl_wheel"/><child link="base_link"/></joint></robot>'
            ),
            "form a loop",
        ),
        (
            lambda t: t.replace(
                "</robot>", '<joint name="twice" type="fixed"><parent link="base_link"/><child link="fl_wheel"/></joint></robot>'
            ),
            "the child of a second joint",
        ),
        (lambda t: t.replace("</robot>", '<link name="stray"/></robot>'), "2 links have no parent joint"),
        (lambda t: t.encode("utf-16"), "is not UTF-8 text"),
        (lambda t: t[: len(t) // 2], "is not well-formed XML"),
    ],
)
def test_broken_files_are_one_line_each(tmp_path, capsys, make, expect):
    bad = tmp_path / "bad.urdf"
    text = make((OWN / "swerve_inboard.urdf").read_text())
    bad.write_bytes(text if isinstance(text, bytes) else text.encode())
    out = tmp_path / "out.toml"
    assert main(["import-urdf", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expect in err[0] and "Traceback" not in err[0], err
    assert not out.exists()
