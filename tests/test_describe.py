"""Bookkeeping (thesis Table 4.2, ch. 5) and kinematic class (Campion et al. 1996)."""

from __future__ import annotations

from pathlib import Path

import pytest

from agv_mj.vehicle.describe import counts, describe, format_text, kinematic_class
from agv_mj.vehicle.load import load_spec, parse_spec
from helpers import caster, driving, steered, vehicle

MODELS = Path(__file__).parent.parent / "models"


@pytest.mark.parametrize(
    "file,n_var,n_r,order",
    [
        ("concic3.toml", 4, 0, 6),  # eq. 5.1.3; "no redundancy"; "sixth order" (ch. 5.2.1 step 6)
        ("concic2.toml", 2, 0, None),  # eq. 5.2.3; N_R = n_d - DOF = 0 (ch. 5.3.1); order not stated
        ("four_ds.toml", 8, 1, 6),  # eq. 5.3.3; N_R = 4 - 3 = 1 (ch. 5.4); "six order"
        ("six_wheel_agv.toml", 4, 0, 6),  # eq. 5.4.3; "no redundancy"; "sixth order" (ch. 5.5)
    ],
)
def test_thesis_counts(file, n_var, n_r, order):
    c = counts(load_spec(MODELS / file))
    assert c["N_var"] == n_var
    assert c["N_R"] == n_r
    if order is not None:
        assert c["ode_order"] == order


def test_four_dof_order_is_eight():
    # Thesis eq. 3.x / 4.28: "an eighth-order system" for 4 DOF.
    doc = vehicle([caster("front", 0.5, 0.0), driving("rl", -0.3, 0.25), driving("rr", -0.3, -0.25)], dof=4)
    doc["body"].update(sprung_mass_kg=20.0, sprung_cg_above_roll_axis_m=0.1, roll_inertia_kgm2=1.0, roll_stiffness_Nm_per_rad=500.0)
    assert counts(parse_spec(doc))["ode_order"] == 8


# The five non-degenerate types of Campion, Bastin & d'Andrea-Novel (1996), Table I.
TYPES = {
    "differential drive (2,0)": (
        [driving("l", 0.0, 0.25), driving("r", 0.0, -0.25), caster("c", 0.4, 0.0, trail=0.03)],
        (2, 0),
    ),
    "car-like (1,1)": (
        [
            driving("rl", -0.5, 0.3),
            driving("rr", -0.5, -0.3),
            steered("fl", 0.5, 0.3, kind="steering"),
            steered("fr", 0.5, -0.3, kind="steering"),
        ],
        (1, 1),
    ),
    "one steered wheel plus casters (2,1)": (
        [steered("f", 0.5, 0.0), caster("l", -0.3, 0.25, trail=0.03), caster("r", -0.3, -0.25, trail=0.03)],
        (2, 1),
    ),
    "two steered wheels plus casters (1,2)": (
        [steered("f", 0.5, 0.0), steered("b", -0.5, 0.0), caster("l", 0.0, 0.25, trail=0.03), caster("r", 0.0, -0.25, trail=0.03)],
        (1, 2),
    ),
    "casters only (3,0)": (
        [caster("a", 0.4, 0.0, trail=0.03), caster("b", -0.2, 0.3, trail=0.03), caster("c", -0.2, -0.3, trail=0.03)],
        (3, 0),
    ),
    "powered casters (3,0)": (
        [
            steered(n, x, y, steering={"type": "B", "offset_m": 0.04, "column_length_m": 0.1, "inclination_rad": 0.0})
            for n, x, y in (("a", 0.4, 0.0), ("b", -0.2, 0.3), ("c", -0.2, -0.3))
        ],
        (3, 0),
    ),
}


@pytest.mark.parametrize("label", list(TYPES))
def test_campion_types(label):
    units, (dm, ds) = TYPES[label]
    k = kinematic_class(parse_spec(vehicle(units)))
    assert (k["delta_m"], k["delta_s"]) == (dm, ds)
    assert k["campion_type"]


def test_skid_steer_is_outside_the_five_types():
    units = [driving(n, x, y) for n, x, y in (("fl", 0.3, 0.25), ("fr", 0.3, -0.25), ("rl", -0.3, 0.25), ("rr", -0.3, -0.25))]
    k = kinematic_class(parse_spec(vehicle(units)))
    assert (k["delta_m"], k["delta_s"]) == (1, 0)
    assert not k["campion_type"]
    assert "slip" in k["icr"]


def test_thesis_vehicles_classes():
    assert kinematic_class(load_spec(MODELS / "concic2.toml"))["type"] == "(2,0)"
    assert kinematic_class(load_spec(MODELS / "concic3.toml"))["type"] == "(1,2)"


def test_describe_report_has_every_unit():
    for path in MODELS.glob("*.toml"):
        spec = load_spec(path)
        d = describe(spec)
        assert [u["name"] for u in d["units"]] == [u.name for u in spec.units]
        assert sum(u["load_N"] for u in d["units"]) == pytest.approx(spec.weight_N)
        text = format_text(d)
        for u in spec.units:
            assert u.name in text
