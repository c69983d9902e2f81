"""Wheel lift and tip-over (agv_mj.vehicle.support) against the rigid vehicle's closed form.

The demanded centre of pressure of a rigid vehicle is ``-(h / g) a`` from the
mass centre (the zero moment point; LIMITS, rigid-vehicle tip-over: sideways
at ``a_y = g (t / 2) / h``). In a steady turn the body-frame velocity is
constant, so the mass centre's acceleration is ``(-r v, r u)`` from the
kinematics alone, while the report takes it from the wheels' ground forces:
two independent routes. The support polygon of the test vehicle is the
rectangle of its wheels (offset 0), whose signed distance is written out here.
"""

from __future__ import annotations

import numpy as np
import pytest

from agv_mj.formats.signals import Schedule, Signal
from agv_mj.formats.vehicle import GRAVITY_MPS2
from agv_mj.vehicle.load import parse_spec
from agv_mj.vehicle.prepared import prepare
from agv_mj.vehicle.support import hull, signed_distance, support_report
from helpers import analytic_run, driving, steered, vehicle

HALF_TRACK, HALF_BASE = 0.15, 0.4


def tall_agv(h: float):
    units = [
        steered("fl", HALF_BASE, HALF_TRACK, kind="steering"),
        steered("fr", HALF_BASE, -HALF_TRACK, kind="steering"),
        driving("rl", -HALF_BASE, HALF_TRACK),
        driving("rr", -HALF_BASE, -HALF_TRACK),
    ]
    d = vehicle(units, load={"model": "dynamic"})
    d["body"]["cg_height_m"] = h
    return parse_spec(d)


# A left turn: the currents ramped up (a step would lift the front at once), then held.
TURN = Schedule(
    current_A={u: Signal.ramp(40.0, end_s=3.0) for u in ("rl", "rr")},
    steer_rad={u: Signal.constant(0.5) for u in ("fl", "fr")},
)


def rectangle_margin(x: float, y: float) -> float:
    """Signed distance of (x, y) to the edge of the rectangle |x| <= HALF_BASE, |y| <= HALF_TRACK (positive inside)."""
    dx, dy = abs(x) - HALF_BASE, abs(y) - HALF_TRACK
    if dx <= 0 and dy <= 0:
        return -max(dx, dy)
    return -float(np.hypot(max(dx, 0.0), max(dy, 0.0)))


@pytest.fixture(scope="module")
def turns():
    out = {}
    for h in (0.3, 1.0, 3.0):
        spec = tall_agv(h)
        out[h] = (spec, analytic_run(spec, TURN, 8.0))
    return out


@pytest.mark.parametrize("h", [0.3, 1.0, 3.0])
def test_steady_turn_centre_of_pressure_is_the_closed_form(turns, h):
    spec, tr = turns[h]
    rep = support_report(prepare(spec), tr)
    u, v, r = tr["u_mps"][-1], tr["v_mps"][-1], tr["r_radps"][-1]
    assert abs(tr["u_mps"][-1] - tr["u_mps"][-2]) < 1e-9 * abs(u)  # steady
    want = -h / GRAVITY_MPS2 * np.array([-r * v, r * u])
    np.testing.assert_allclose(rep.centre_of_pressure_m[-1], want, rtol=1e-8, atol=1e-12)
    assert rep.margin_m[-1] == pytest.approx(rectangle_margin(*want), abs=1e-9)


def test_tip_over_where_the_closed_form_leaves_the_polygon(turns):
    """The same turn on a low, a middle and a tall vehicle: a_y is about 1.4 m/s^2, the sideways limit g t / (2 h) is 4.9, 1.5 and 0.49."""
    reports = {h: support_report(prepare(spec), tr) for h, (spec, tr) in turns.items()}
    for h, (_, tr) in turns.items():
        a_y = tr["r_radps"][-1] * tr["u_mps"][-1]
        limit = GRAVITY_MPS2 * HALF_TRACK / h
        tipped = reports[h].tip_over_s is not None
        assert tipped == (a_y > limit), (h, a_y, limit)
    assert reports[3.0].tip_side == "right"  # a left turn tips it outwards
    assert reports[0.3].lifted == {}


def test_a_lifted_wheel_carries_nothing_and_is_reported(turns):
    """At h = 1 m the inner rear wheel's load transfer (appendix C) passes 0 before the vehicle tips (three wheels still hold it)."""
    spec, tr = turns[1.0]
    rep = support_report(prepare(spec), tr)
    assert rep.tip_over_s is None and rep.margin_m[-1] > 0
    assert list(rep.lifted) == ["rl"]
    ((t0, t1),) = rep.lifted["rl"]
    k = (tr["time_s"] >= t0) & (tr["time_s"] <= t1)
    assert np.all(tr["rl.F_z_N"][k] == 0.0) and np.all(tr["rl.F_z_N"][~k] > 0.0)
    assert t1 == tr["time_s"][-1]
    assert any(line.startswith("wheel lift: rl") for line in rep.lines())


def test_a_mirrored_turn_mirrors_the_centre_of_pressure(turns):
    spec, tr = turns[1.0]
    right = Schedule(current_A=TURN.current_A, steer_rad={u: Signal.constant(-0.5) for u in ("fl", "fr")})
    mirrored = support_report(prepare(spec), analytic_run(spec, right, 8.0))
    left = support_report(prepare(spec), tr)
    np.testing.assert_allclose(mirrored.centre_of_pressure_m * [1, -1], left.centre_of_pressure_m, rtol=1e-9, atol=1e-12)
    assert list(mirrored.lifted) == ["rr"]


def test_hull_and_distances_by_hand():
    square = hull(np.array([[1.0, 1.0], [-1.0, 1.0], [0.0, 0.0], [-1.0, -1.0], [1.0, -1.0], [0.5, 0.9]]))
    assert len(square) == 4
    d, n = signed_distance(np.array([[0.0, 0.0], [0.0, -1.5], [2.0, 2.0], [0.9, 0.0]]), square)
    assert d == pytest.approx([1.0, -0.5, -np.sqrt(2.0), 0.1])
    assert n[1] == pytest.approx([0.0, -1.0]) and n[3] == pytest.approx([1.0, 0.0])
    line = hull(np.array([[0.0, 0.0], [1.0, 0.0]]))
    assert signed_distance(np.array([0.5, 0.2]), line)[0] == pytest.approx([-0.2])  # two wheels have no inside
