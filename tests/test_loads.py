"""Normal loads against hand calculations of rigid-body statics (thesis app. C)."""

from __future__ import annotations

import numpy as np
import pytest

from agv_mj.formats.vehicle import GRAVITY_MPS2
from agv_mj.vehicle import loads
from agv_mj.vehicle.load import parse_spec
from helpers import caster, driving, steered, vehicle

M, H = 60.0, 0.3  # helpers.vehicle: mass 60 kg, CG height 0.3 m
W = M * GRAVITY_MPS2


def three_wheel():
    """Front caster at x = 0.5 (no trail), rear driving pair at x = -0.3, y = +-0.25."""
    return parse_spec(
        vehicle([caster("front", 0.5, 0.0), driving("rl", -0.3, 0.25), driving("rr", -0.3, -0.25)], load={"model": "dynamic"})
    )


def four_wheel(l1=0.4, l2=0.6, track=0.5):
    """Two axles of two (thesis app. C case 1): front at +l1, rear at -l2."""
    units = [
        steered("fl", l1, track / 2, kind="steering"),
        steered("fr", l1, -track / 2, kind="steering"),
        driving("rl", -l2, track / 2),
        driving("rr", -l2, -track / 2),
    ]
    return parse_spec(vehicle(units, load={"model": "dynamic"}))


def test_three_wheel_static_by_hand():
    # Lever rule about the rear axle: F_front * (L1 + L2) = W * L2 (eq. C.2).
    F = loads.static_loads(three_wheel())
    assert not loads.is_statically_indeterminate(three_wheel())
    assert F[2] == pytest.approx(W * 0.3 / 0.8)  # units ordered driving first: rl, rr, front
    assert F[0] == pytest.approx(W * 0.5 / 0.8 / 2) == pytest.approx(F[1])


def test_three_wheel_longitudinal_transfer_by_hand():
    # Accelerating forward moves m a_x h from the front to the rear axle.
    a_x = 1.5
    F = loads.dynamic_loads(three_wheel(), a_x, 0.0)
    assert F[2] == pytest.approx((W * 0.3 - M * a_x * H) / 0.8)
    assert F[0] + F[1] == pytest.approx((W * 0.5 + M * a_x * H) / 0.8)
    assert F.sum() == pytest.approx(W)


def test_three_wheel_lateral_transfer_by_hand():
    # A single centre-line front wheel carries no roll moment: the rear pair
    # takes all of m a_y h over its track 0.5 m (left turn, a_y > 0, loads the
    # right wheel rr). The thesis's eq. C.15 counts only the rear axle's share
    # of the lateral force here; rigid-body statics needs the whole moment.
    a_y = 2.0
    F = loads.dynamic_loads(three_wheel(), 0.0, a_y)
    F0 = loads.static_loads(three_wheel())
    assert F[1] - F0[1] == pytest.approx(M * a_y * H / 0.5)
    assert F[0] - F0[0] == pytest.approx(-M * a_y * H / 0.5)
    assert F[2] == pytest.approx(F0[2])


def test_four_wheel_two_axles_by_hand():
    # Eq. C.1 with the physical sign: each front wheel (W L2 - m a_x h) / (2 (L1 + L2)).
    spec = four_wheel()
    assert not loads.is_statically_indeterminate(spec)
    a_x = 1.0
    F = loads.dynamic_loads(spec, a_x, 0.0)
    names = [u.name for u in spec.units]
    fl, rl = F[names.index("fl")], F[names.index("rl")]
    assert fl == pytest.approx((W * 0.6 - M * a_x * H) / (2 * 1.0))
    assert rl == pytest.approx((W * 0.4 + M * a_x * H) / (2 * 1.0))


def test_four_wheel_lateral_transfer_by_hand():
    # Equal axle distances: each axle takes half of m a_y h over its track
    # (eq. C.9 with F_l12 = m a_y / 2, no roll, no unsprung term).
    spec = four_wheel(l1=0.5, l2=0.5)
    a_y = 1.0
    F = loads.dynamic_loads(spec, 0.0, a_y) - loads.static_loads(spec)
    names = [u.name for u in spec.units]
    dz = M * a_y * H / 2 / 0.5
    assert F[names.index("fr")] == pytest.approx(dz)
    assert F[names.index("fl")] == pytest.approx(-dz)
    assert F[names.index("rr")] == pytest.approx(dz)


def test_roll_moment_of_sprung_mass():
    # Roll phi moves the sprung CG sideways by h_s sin(phi): moment m_s g h_s sin(phi).
    doc = vehicle([caster("front", 0.5, 0.0), driving("rl", -0.3, 0.25), driving("rr", -0.3, -0.25)], load={"model": "dynamic"}, dof=4)
    doc["body"].update(sprung_mass_kg=30.0, sprung_cg_above_roll_axis_m=0.2, roll_inertia_kgm2=2.0, roll_stiffness_Nm_per_rad=2000.0)
    spec = parse_spec(doc)
    phi = 0.05
    dF = loads.dynamic_loads(spec, 0.0, 0.0, phi) - loads.static_loads(spec)
    assert dF[1] == pytest.approx(30.0 * GRAVITY_MPS2 * 0.2 * np.sin(phi) / 0.5)


def test_batch_shape_and_clamp():
    spec = three_wheel()
    F = loads.dynamic_loads(spec, np.zeros((5, 2)), np.full((5, 2), 100.0))
    assert F.shape == (5, 2, 3)
    assert (F >= 0).all() and (F[..., 0] == 0).all()


def test_equal_and_shares():
    units = [driving("l", 0.0, 0.25), driving("r", 0.0, -0.25), caster("f", 0.4, 0.0), caster("b", -0.4, 0.0)]
    assert loads.static_loads(parse_spec(vehicle(units))) == pytest.approx(np.full(4, W / 4))
    shares = {"l": 0.3, "r": 0.3, "f": 0.2, "b": 0.2}
    spec = parse_spec(vehicle(units, load={"model": "static", "shares": shares}))
    assert loads.static_loads(spec) == pytest.approx(W * np.array([0.3, 0.3, 0.2, 0.2]))
    assert loads.moment_residual(spec) == pytest.approx(np.zeros(3), abs=1e-9)


def test_unloaded_wheel_is_exactly_zero_not_a_rounding_negative():
    """Mass centre on the driving axle: statics give the caster 0 N, exactly (rounding gave -3.5e-13 N, which the plugin refuses)."""
    from agv_mj.mujoco.simulator import Simulator

    for x_c in (0.5, 0.37, 0.41):
        spec = parse_spec(vehicle([driving("l", 0.0, 0.25), driving("r", 0.0, -0.25), caster("c", x_c, 0.0)], load={"model": "static"}))
        F = loads.static_loads(spec)
        assert F[2] == 0.0 and F.sum() == pytest.approx(W)
        Simulator(spec).initial_data()  # the plugin takes fz = 0
