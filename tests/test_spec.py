"""The vehicle file format: loading, frame conversion and every class of bad input."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest

from agv_mj.errors import SpecError
from agv_mj.vehicle.load import load_spec, parse_spec
from helpers import caster, diff_drive, driving, steered, vehicle

MODELS = sorted((Path(__file__).parent.parent / "models").glob("*.toml"))


def problems_of(doc) -> list[str]:
    with pytest.raises(SpecError) as e:
        parse_spec(doc, file="v.toml")
    return [str(p) for p in e.value.problems]


def test_models_load():
    assert {"concic3", "concic2", "four_ds", "six_wheel_agv"} <= {p.stem for p in MODELS}
    for path in MODELS:
        spec = load_spec(path)
        assert spec.units, path


def test_units_ordered_as_the_thesis():
    doc = vehicle([caster("c", 0.4, 0.0), steered("s", 0.0, 0.2), driving("d", -0.2, 0.25), driving("e", -0.2, -0.25)])
    spec = parse_spec(doc)
    assert [u.kind for u in spec.units] == ["driving", "driving", "driving_steering", "caster"]
    assert [u.name for u in spec.units] == ["d", "e", "s", "c"]


def test_spec_is_immutable():
    spec = parse_spec(diff_drive())
    with pytest.raises(AttributeError):
        spec.dof = 4
    with pytest.raises(AttributeError):
        spec.units[0].radius_m = 1.0


def test_thesis_frame_is_converted_by_a_rotation_about_x():
    """MODEL.md 6: y, angles and I_xz change sign; x, masses, lengths do not."""
    iso = vehicle(
        [
            driving("left", 0.0, 0.25),
            driving("right", 0.0, -0.25),
            caster("c", 0.4, 0.1, trail=0.03, caster={"trail_m": 0.03, "initial_angle_rad": 0.2}),
        ],
        inputs={"steer_rad": {}, "current_A": {"left": {"type": "step", "after": 1.0}}},
    )
    iso["body"]["roll_yaw_product_kgm2"] = 0.3
    thesis = copy.deepcopy(iso)
    thesis["frame"] = "thesis"
    for u in thesis["units"]:
        u["position_m"][1] = -u["position_m"][1]
    thesis["units"][2]["caster"]["initial_angle_rad"] = -0.2
    thesis["body"]["roll_yaw_product_kgm2"] = -0.3
    a, b = parse_spec(iso), parse_spec(thesis)
    assert a.units == b.units
    assert a.body == b.body
    assert b.source_frame == "thesis"


def test_thesis_frame_negates_steering_inputs_and_limits():
    def doc(frame, limits, steer):
        return vehicle(
            [steered("front", 0.4, 0.0, steer_limits_rad=limits), caster("l", -0.2, 0.2), caster("r", -0.2, -0.2)],
            frame=frame,
            inputs={"steer_rad": {"front": {"type": "step", "time_s": 0.5, "after": steer}}},
        )

    a = parse_spec(doc("iso8855", [-0.5, 0.7], 0.1))
    b = parse_spec(doc("thesis", [-0.7, 0.5], -0.1))
    assert a.unit("front").steer_limits_rad == b.unit("front").steer_limits_rad == (-0.5, 0.7)
    assert a.inputs.steer_rad["front"](1.0) == pytest.approx(b.inputs.steer_rad["front"](1.0)) == pytest.approx(0.1)


def test_type_b_effective_geometry():
    """Thesis eq. 2.17-2.18: Delta = d cos(l) + L sin(l), b = L cos(l) - d sin(l)."""
    lam, d, L = 0.3, 0.02, 0.2
    doc = vehicle(
        [
            steered("front", 0.5, 0.0, steering={"type": "B", "offset_m": d, "column_length_m": L, "inclination_rad": lam}),
            driving("l", -0.2, 0.25),
            driving("r", -0.2, -0.25),
        ]
    )
    u = parse_spec(doc).unit("front")
    assert u.offset_m == pytest.approx(d * math.cos(lam) + L * math.sin(lam))
    assert u.column_m == pytest.approx(L * math.cos(lam) - d * math.sin(lam))
    assert u.wheel_centre_xy(0.0) == pytest.approx((0.5 + u.offset_m, 0.0))


def test_type_a_offset_points_outwards():
    doc = vehicle(
        [
            steered("fl", 0.3, 0.2, steering={"type": "A", "offset_m": 0.05}),
            steered("fr", 0.3, -0.2, steering={"type": "A", "offset_m": 0.05}),
            caster("c", -0.3, 0.0),
        ]
    )
    spec = parse_spec(doc)
    assert spec.unit("fl").wheel_centre_xy(0.0) == pytest.approx((0.3, 0.25))
    assert spec.unit("fr").wheel_centre_xy(0.0) == pytest.approx((0.3, -0.25))


# ---------------------------------------------------------------- bad input


def test_missing_field_named():
    doc = diff_drive()
    del doc["units"][0]["radius_m"]
    del doc["body"]["mass_kg"]
    msgs = problems_of(doc)
    assert any("units[0].radius_m" in m and "required" in m for m in msgs)
    assert any("body.mass_kg" in m and "required" in m for m in msgs)


def test_unknown_key_did_you_mean():
    doc = diff_drive()
    doc["units"][1]["raduis_m"] = 0.1
    msgs = problems_of(doc)
    assert any("units[1].raduis_m" in m and "did you mean 'radius_m'" in m for m in msgs)


def test_field_of_another_kind_is_unknown():
    doc = diff_drive()
    doc["units"][2]["motor"] = {"torque_constant_Nm_per_A": 0.1, "gear_ratio": 1, "rotor_inertia_kgm2": 0}
    msgs = problems_of(doc)
    assert any("units[2].motor" in m and "not a known field" in m for m in msgs)


@pytest.mark.parametrize(
    "path,value,expect",
    [
        (("units", 0, "radius_m"), -0.1, "must be >= 0.001 and <= 10"),
        (("units", 0, "radius_m"), 0.0, "must be >= 0.001 and <= 10"),
        (("units", 1, "mass_kg"), 0, "must be > 0"),
        (("body", "yaw_inertia_kgm2"), -1.0, "must be > 0"),
        (("units", 0, "motor", "gear_ratio"), 0.0, "must be > 0"),
        (("units", 2, "caster", "trail_m"), -0.01, "must be >= 0"),
        (("body", "cg_height_m"), float("nan"), "finite"),
        (("units", 0, "radius_m"), "big", "must be a number"),
    ],
)
def test_bad_values_named(path, value, expect):
    doc = diff_drive()
    node = doc
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    msgs = problems_of(doc)
    dotted = ".".join(str(p) for p in path).replace(".0.", "[0].").replace(".1.", "[1].").replace(".2.", "[2].")
    assert any(dotted in m and expect in m for m in msgs), msgs


def test_all_problems_reported_at_once():
    doc = diff_drive()
    doc["units"][0]["radius_m"] = -1
    doc["units"][1]["mass_kg"] = -1
    doc["units"][2]["kind"] = "wheel"
    assert len(problems_of(doc)) == 3


def test_enum_lists_valid_choices():
    doc = diff_drive()
    doc["units"][2]["kind"] = "castor"
    (msg,) = problems_of(doc)
    assert "units[2].kind = 'castor'" in msg
    assert "driving, steering, driving_steering, caster" in msg


def test_duplicate_names():
    doc = vehicle([driving("w", 0.0, 0.25), driving("w", 0.0, -0.25), caster("c", 0.4, 0.0)])
    (msg,) = problems_of(doc)
    assert "units[1].name = 'w'" in msg and "units[0]" in msg


def test_two_units_at_one_point():
    doc = vehicle([driving("a", 0.0, 0.25), driving("b", 0.0, -0.25), caster("c", 0.0, 0.25)])
    msgs = problems_of(doc)
    assert any("units[2].position_m" in m and "same point as units[0]" in m for m in msgs)


def test_type_b_without_inclination():
    doc = vehicle(
        [steered("f", 0.5, 0.0, steering={"type": "B", "column_length_m": 0.2}), driving("l", -0.2, 0.25), driving("r", -0.2, -0.25)]
    )
    msgs = problems_of(doc)
    assert any("units[0].steering.inclination_rad" in m and "required" in m for m in msgs), msgs


def test_type_b_inclination_of_90_degrees_refused():
    doc = vehicle(
        [
            steered("f", 0.5, 0.0, steering={"type": "B", "column_length_m": 0.2, "inclination_rad": math.pi / 2}),
            driving("l", -0.2, 0.25),
            driving("r", -0.2, -0.25),
        ]
    )
    msgs = problems_of(doc)
    assert any("units[0].steering.inclination_rad" in m and "< 1.5708" in m for m in msgs), msgs


@pytest.mark.parametrize("kind", ["omni", "mecanum", "Mecanum"])
def test_unsupported_wheels(kind):
    doc = diff_drive()
    doc["units"][2]["kind"] = kind
    (msg,) = problems_of(doc)
    assert "units[2].kind" in msg and "not supported" in msg


def test_indeterminate_layout_needs_shares():
    doc = vehicle(
        [driving("l", 0.0, 0.25), driving("r", 0.0, -0.25), caster("f", 0.4, 0.0), caster("b", -0.4, 0.0)], load={"model": "static"}
    )
    (msg,) = problems_of(doc)
    assert "load.shares" in msg and "statically indeterminate" in msg and "equal" in msg


def test_shares_must_cover_units_and_sum_to_one():
    base = [driving("l", 0.0, 0.25), driving("r", 0.0, -0.25), caster("f", 0.4, 0.0), caster("b", -0.4, 0.0)]
    msgs = problems_of(vehicle(base, load={"model": "static", "shares": {"l": 0.5, "r": 0.5, "f": 0.2}}))
    assert any("no share for b" in m for m in msgs)
    msgs = problems_of(vehicle(base, load={"model": "static", "shares": {"l": 0.5, "r": 0.5, "f": 0.2, "b": 0.2}}))
    assert any("sum to 1.4" in m for m in msgs)
    msgs = problems_of(vehicle(base, load={"model": "static", "shares": {"l": 0.5, "r": 0.5, "f": 0.0, "bb": 0.0}}))
    assert any("load.shares.bb" in m and "did you mean 'b'" in m for m in msgs)


def test_collinear_support_refused():
    doc = vehicle([driving("l", 0.0, 0.25), driving("r", 0.0, -0.25)])
    (msg,) = problems_of(doc)
    assert "collinear" in msg


def test_mass_must_cover_units():
    doc = diff_drive(mass=5.0)
    (msg,) = problems_of(doc)
    assert "body.mass_kg" in msg and "unit masses" in msg


def test_inputs_name_existing_units_of_the_right_kind():
    doc = diff_drive(
        inputs={"current_A": {"caster": {"type": "step", "after": 1.0}}, "steer_rad": {"left": {"type": "constant", "value": 0.1}}}
    )
    msgs = problems_of(doc)
    assert any("inputs.current_A.caster" in m and "no driven unit" in m and "left, right" in m for m in msgs)
    assert any("inputs.steer_rad.left" in m and "no steered unit" in m for m in msgs)


def test_bad_signal_tables():
    doc = diff_drive(
        inputs={
            "current_A": {
                "left": {"type": "table", "time_s": [0, 2, 1], "value": [0, 1, 2]},
                "right": {"type": "ramp", "start_s": 2.0, "end_s": 1.0, "to": 1.0},
            }
        }
    )
    msgs = problems_of(doc)
    assert any("inputs.current_A.left" in m and "strictly increasing" in m for m in msgs)
    assert any("inputs.current_A.right" in m and "end_s" in m for m in msgs)


def test_voltage_needs_motor_data():
    doc = diff_drive(inputs={"voltage_V": {"left": {"type": "step", "after": 12.0}}})
    (msg,) = problems_of(doc)
    assert "inputs.voltage_V.left" in msg and "back_emf" in msg


def test_roll_stability_needed_at_4_dof():
    doc = diff_drive(dof=4)
    doc["body"].update(sprung_mass_kg=30.0, sprung_cg_above_roll_axis_m=0.2, roll_inertia_kgm2=2.0, roll_stiffness_Nm_per_rad=10.0)
    (msg,) = problems_of(doc)
    assert "body.roll_stiffness_Nm_per_rad" in msg and "m_s g h_s" in msg


def test_toml_syntax_error(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("name = \n")
    with pytest.raises(SpecError) as e:
        load_spec(p)
    assert "bad.toml" in str(e.value) and "not valid TOML" in str(e.value)


def test_missing_file(tmp_path):
    with pytest.raises(SpecError) as e:
        load_spec(tmp_path / "nope.toml")
    assert "file not found" in str(e.value)
