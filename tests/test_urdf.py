"""URDF import on the real robots of tests/data/urdf (expectations from its MANIFEST.md)."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import numpy as np
import pytest

from agv_mj.cli import main
from agv_mj.errors import SpecError
from agv_mj.urdf.build import import_urdf, to_toml
from agv_mj.vehicle.describe import kinematic_class
from agv_mj.vehicle.load import load_spec, parse_spec

DATA = Path(__file__).parent / "data" / "urdf"
ROOT = Path(__file__).parent.parent


def units(doc, kind=None):
    return [u for u in doc["units"] if kind is None or u["kind"] == kind]


def track(us):
    ys = sorted(u["position_m"][1] for u in us)
    return ys[-1] - ys[0]


def imp(rel, overlay=None):
    r = import_urdf(DATA / rel, overlay)
    parse_spec(r.doc)  # every import is a valid vehicle file
    return r


def test_turtlebot3_burger():
    r = imp("turtlebot3_burger/turtlebot3_burger.urdf")
    d = units(r.doc, "driving")
    assert len(d) == 2 and all(u["radius_m"] == pytest.approx(0.033) for u in d)
    assert track(d) == pytest.approx(0.160, abs=1e-3)
    (c,) = units(r.doc, "caster")  # the box skid, as a zero-trail support
    assert c["position_m"][0] - d[0]["position_m"][0] == pytest.approx(-0.081, abs=1e-3)
    assert c["caster"]["trail_m"] == 0.0
    assert any("box support" in a for a in r.assumptions)
    assert kinematic_class(parse_spec(r.doc))["type"] == "(2,0)"


def test_turtlebot3_waffle():
    r = imp("turtlebot3_waffle/turtlebot3_waffle.urdf")
    d = units(r.doc, "driving")
    assert len(d) == 2 and track(d) == pytest.approx(0.288, abs=1e-3)
    assert len(units(r.doc, "caster")) == 2


def test_kobuki_fixed_cylinders_are_supports_not_wheels():
    r = imp("kobuki/kobuki_standalone.urdf")
    d = units(r.doc, "driving")
    assert len(d) == 2 and all(u["radius_m"] == pytest.approx(0.035) for u in d)
    assert track(d) == pytest.approx(0.230, abs=1e-3)
    assert {u["name"] for u in units(r.doc, "caster")} == {"caster_front_joint", "caster_back_joint"}


def test_stretch_mesh_wheels_ask_for_a_radius(tmp_path):
    with pytest.raises(SpecError) as e:
        imp("stretch/stretch_description_SE3_eoa_wrist_dw3_tool_nil.urdf")
    msgs = [str(p) for p in e.value.problems]
    assert len(msgs) == 2 and all("mesh only" in m and "radius_m" in m for m in msgs)
    ov = tmp_path / "ov.toml"
    ov.write_text("[units.joint_left_wheel]\nradius_m = 0.0508\n[units.joint_right_wheel]\nradius_m = 0.0508\n")
    r = imp("stretch/stretch_description_SE3_eoa_wrist_dw3_tool_nil.urdf", ov)
    d = units(r.doc, "driving")
    assert track(d) == pytest.approx(0.3407, abs=1e-3)
    (c,) = units(r.doc, "caster")
    assert c["radius_m"] == pytest.approx(0.032)


def test_pr2_powered_caster_modules():
    r = imp("pr2/pr2.urdf")
    ds = units(r.doc, "driving_steering")
    assert len(ds) == 4 and len(r.doc["units"]) == 4
    xs = sorted({round(u["position_m"][0], 4) for u in ds})
    ys = sorted({round(u["position_m"][1], 4) for u in ds})
    assert xs[-1] - xs[0] == pytest.approx(0.4492, abs=1e-3) and ys[-1] - ys[0] == pytest.approx(0.4492, abs=1e-3)
    assert all(u["radius_m"] == pytest.approx(0.074792) for u in ds)
    assert all(u["steering"]["offset_m"] == 0.0 for u in ds)  # no trail, lumped pair
    assert sum("powered caster module" in a for a in r.assumptions) == 4


def test_husky_skid_steer():
    r = imp("husky/husky.urdf")
    d = units(r.doc, "driving")
    assert len(d) == 4 and all(u["radius_m"] == pytest.approx(0.1651) for u in d)
    xs = [u["position_m"][0] for u in d]
    assert max(xs) - min(xs) == pytest.approx(0.512, abs=1e-3)
    left = [u for u in d if "left" in u["name"]]
    right = [u for u in d if "right" in u["name"]]
    assert left[0]["position_m"][1] - right[0]["position_m"][1] == pytest.approx(0.5708, abs=1e-3)
    k = kinematic_class(parse_spec(r.doc))
    assert not k["campion_type"] and "slip" in k["icr"]


def test_husky_pybullet_optenv_is_expanded_with_its_defaults():
    # MANIFEST.md: line 97 holds $(optenv HUSKY_IMU_RPY 0 -1.5708 3.1416), never expanded upstream.
    r = imp("husky_pybullet/husky.urdf")
    assert any("expanded with xacro" in a for a in r.assumptions)
    assert len(units(r.doc, "driving")) == 4


def test_turtlebot3_namespaced_xacro_expands_to_plain_names():
    r = imp("turtlebot3_burger/turtlebot3_burger_main_namespaced.urdf")
    assert {u["name"] for u in units(r.doc, "driving")} == {"wheel_left_joint", "wheel_right_joint"}
    assert track(units(r.doc, "driving")) == pytest.approx(0.160, abs=1e-3)


def test_racecar_front_steering():
    r = imp("pybullet_racecar/racecar.urdf")
    front = units(r.doc, "driving_steering")
    rear = units(r.doc, "driving")
    assert len(front) == 2 and len(rear) == 2
    assert front[0]["position_m"][0] - rear[0]["position_m"][0] == pytest.approx(0.325, abs=1e-3)
    assert track(front) == pytest.approx(0.20, abs=1e-3)  # the hinges
    assert all(u["steer_limits_rad"] == [-1.0, 1.0] for u in front)  # also the continuous right hinge
    assert all(u["radius_m"] == pytest.approx(0.05) for u in front + rear)


def test_ridgeback_mecanum_is_refused_by_its_plugin(tmp_path):
    with pytest.raises(SpecError) as e:
        imp("ridgeback/ridgeback.urdf")
    assert "force_based_move" in str(e.value) and "mecanum" in str(e.value)
    # The documented limit: the joints alone look like skid steer.
    ov = tmp_path / "ov.toml"
    ov.write_text("accept_holonomic_plugin = true\n")
    d = units(imp("ridgeback/ridgeback.urdf", ov).doc, "driving")
    assert len(d) == 4 and all(u["radius_m"] == pytest.approx(0.0759) for u in d)
    assert track(d[:2] if d[0]["position_m"][0] == d[1]["position_m"][0] else [d[0], d[2]]) == pytest.approx(0.551, abs=1e-3)


def test_open_base_omni_is_refused():
    with pytest.raises(SpecError) as e:
        imp("open_base/description.urdf")
    assert "roller joints" in str(e.value) and "omni" in str(e.value)


def test_every_corpus_file_imports_or_is_refused_clearly():
    for path in sorted(DATA.glob("*/*.urdf")):
        try:
            import_urdf(path)
        except SpecError as e:
            assert all(str(path) in str(p) for p in e.problems), path
        # Stretch needs an overlay; any other exception type fails the test.


def test_overlay_errors_name_the_key(tmp_path):
    ov = tmp_path / "ov.toml"
    ov.write_text("[defaults]\nmotr = 1\n[units.wheel_left_jiont]\nradius_m = 0.03\n[units.wheel_right_joint]\nradius = 0.03\n")
    with pytest.raises(SpecError) as e:
        import_urdf(DATA / "turtlebot3_burger/turtlebot3_burger.urdf", ov)
    text = str(e.value)
    assert "defaults.motr" in text and "did you mean 'motor'" in text
    assert "units.wheel_right_joint.radius" in text and "did you mean 'radius_m'" in text


def test_to_toml_round_trips():
    doc = imp("pr2/pr2.urdf").doc
    assert tomllib.loads(to_toml(doc, "a\nheader")) == doc


def test_cli_import_writes_a_valid_file_and_nothing_on_error(tmp_path, capsys):
    out = tmp_path / "tb3.toml"
    assert main(["import-urdf", str(DATA / "turtlebot3_burger/turtlebot3_burger.urdf"), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "assumptions:" in printed and "cornering stiffness" in printed
    spec = load_spec(out)
    assert len(spec.units) == 3
    bad = tmp_path / "bad.toml"
    before = sorted(os.listdir(tmp_path))
    assert main(["import-urdf", str(DATA / "stretch/stretch_description_SE3_eoa_wrist_dw3_tool_nil.urdf"), "-o", str(bad)]) == 2
    assert "mesh only" in capsys.readouterr().err
    assert sorted(os.listdir(tmp_path)) == before


def test_shipped_imported_models_are_what_the_importer_makes(tmp_path):
    """models/turtlebot3_burger.toml and models/pr2.toml come from the fixtures and overlays."""
    for robot, urdf in (("turtlebot3_burger", "turtlebot3_burger/turtlebot3_burger.urdf"), ("pr2", "pr2/pr2.urdf")):
        r = import_urdf(DATA / urdf, ROOT / "models" / "overlays" / f"{robot}.toml")
        shipped = tomllib.loads((ROOT / "models" / f"{robot}.toml").read_text())
        assert shipped == r.doc, robot


def test_imported_turtlebot_runs_in_both_engines():
    from helpers import analytic_run, mujoco_run

    spec = load_spec(ROOT / "models" / "turtlebot3_burger.toml")
    a = analytic_run(spec, None, 1.0)
    m = mujoco_run(spec, None, 1.0)
    assert a["u_mps"][-1] > 0.05
    assert np.max(np.abs(a["u_mps"] - m["u_mps"])) < 0.01 * a["u_mps"][-1] + 2e-3
