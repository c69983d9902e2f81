"""A Type B column (inclined steering axis, thesis Fig. 2.8, eqs. 2.17-2.18) steered at rest: closed form against MuJoCo.

The column of length L is inclined by lambda in the wheel plane (its lower end
ahead), the wheel centre offset by d along the wheel plane, perpendicular to
the column. Steering by delta turns the wheel about the column's axis
``k = (-sin l, 0, cos l)``; with ``e = (cos l, 0, sin l)`` and ``k x e = y``
(Rodrigues' rotation, written out here, not taken from agv-mj):

    B - A = -L k + d (cos(delta) e + sin(delta) y)
          = (L sin l + d cos l cos delta,  d sin delta,  -L cos l + d sin l cos delta)
    spin axis = cos(delta) y + sin(delta) (k x y) = (-sin delta cos l, cos delta, -sin delta sin l)
    camber: sin(gamma) = -sin(delta) sin(l);  ground heading: tan(psi) = cos(l) tan(delta)

A thin wheel of radius R so cambered touches the floor at its rim's lowest
point: with u, w orthonormal in the wheel plane, the rim point B + R (cos t u +
sin t w) is lowest at t = atan2(-w_z, -u_z), which lies inwards of B by
``R sin(l) sin(delta)`` across the heading (:func:`rim_point` finds it so).

The analytic engine's planar reading keeps the ground heading and puts the
contact point at ``A + d_eff (cos psi, sin psi)`` with ``d_eff = d cos l + L sin l``:
the two differ off zero steering by the amount ``docs/model.md`` tabulates.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from agv_mj.mujoco.law import WheelLaw
from agv_mj.mujoco.simulator import Simulator
from agv_mj.vehicle.load import parse_spec
from agv_mj.vehicle.prepared import prepare
from helpers import driving, steered, vehicle

LAM, D, L = 0.15, 0.02, 0.10
R_WHEEL = 0.075  # tests/helpers.py's steered unit


def closed_form(delta: float):
    s, c, sl, cl = math.sin(delta), math.cos(delta), math.sin(LAM), math.cos(LAM)
    centre = np.array([L * sl + D * cl * c, D * s, -L * cl + D * sl * c])
    axis = np.array([-s * cl, c, -s * sl])
    return centre, axis, math.asin(-s * sl), math.atan2(cl * s, c)


def rim_point(centre: np.ndarray, axis: np.ndarray, R: float) -> np.ndarray:
    """The lowest point of the circle of radius ``R`` about ``centre`` perpendicular to ``axis`` (any basis of the plane)."""
    u = np.cross(axis, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(axis, u)
    t = math.atan2(-w[2], -u[2])
    return centre + R * (math.cos(t) * u + math.sin(t) * w)


def planar_contact(delta: float) -> np.ndarray:
    """The planar reading's contact point from A: the effective offset along the effective heading."""
    d_eff = D * math.cos(LAM) + L * math.sin(LAM)
    psi = math.atan2(math.cos(LAM) * math.sin(delta), math.cos(delta))
    return d_eff * np.array([math.cos(psi), math.sin(psi)])


def _sim():
    units = [
        steered("f", 0.5, 0.0, steering={"type": "B", "offset_m": D, "column_length_m": L, "inclination_rad": LAM}),
        driving("l", -0.2, 0.25),
        driving("r", -0.2, -0.25),
    ]
    return Simulator(prepare(parse_spec(vehicle(units))))


@pytest.mark.parametrize("delta", [0.0, 0.1, 0.3, -0.6, 1.2, -1.5])
def test_mujoco_turns_the_wheel_about_the_inclined_axis(delta):
    sim = _sim()
    m = sim.model
    d = sim.initial_data()
    sim.forks.set(m, np.array([delta]))
    mujoco.mj_kinematics(m, d)
    A = d.site_xpos[m.site("f_A").id]
    wheel = m.body("f_wheel").id
    B, axis = d.xpos[wheel] - A, d.xmat[wheel].reshape(3, 3)[:, 1]
    centre, spin, camber, heading = closed_form(delta)
    np.testing.assert_allclose(B, centre, atol=1e-12)
    np.testing.assert_allclose(axis, spin, atol=1e-12)
    assert math.asin(axis[2]) == pytest.approx(camber, abs=1e-12)
    assert math.atan2(-axis[0], axis[1]) == pytest.approx(heading, abs=1e-12)


@pytest.mark.parametrize("delta", [0.0, 0.3, -0.6, 1.2])
def test_the_planar_reading_keeps_the_heading_and_moves_the_contact_point(delta):
    """Both engines head the wheel alike; the analytic contact point is the planar reading's, MuJoCo's the exact one."""
    sim = _sim()
    arr = sim.vehicle.arrays
    i = sim.vehicle.names.index("f")
    psi = float(arr.effective_steer(np.full(arr.n, delta))[i])
    assert psi == pytest.approx(closed_form(delta)[3], abs=1e-12)
    c, s = np.cos(np.full((1, 3), psi)), np.sin(np.full((1, 3), psi))
    ox, oy, _, _ = arr.contact_points(c, s)
    np.testing.assert_allclose([ox[0, i], oy[0, i]], planar_contact(delta), atol=1e-12)
    gap = closed_form(delta)[0][:2] - planar_contact(delta)
    if delta == 0.0:
        assert np.linalg.norm(gap) < 1e-15
    else:
        assert np.linalg.norm(gap) > 1e-4


def _vehicle_b(model_options):
    units = [
        steered("f", 0.5, 0.0, steering={"type": "B", "offset_m": D, "column_length_m": L, "inclination_rad": LAM}),
        driving("l", -0.2, 0.25),
        driving("r", -0.2, -0.25),
    ]
    return prepare(parse_spec(vehicle(units)), model_options)


@pytest.mark.parametrize("delta", [0.0, 0.3, -0.6, 1.2])
def test_the_exact_reading_puts_the_contact_point_where_mujoco_does(delta):
    """``type_b = "exact"``: the analytic engine's contact point is the real axis's rim point (the closed form above), and
    MuJoCo's wheel law applies its forces there; the heading is unchanged."""
    from agv_mj.formats.options import ModelOptions

    v = _vehicle_b(ModelOptions(type_b="exact"))
    arr, i = v.arrays, v.names.index("f")
    psi = arr.effective_steer(np.full(arr.n, delta))
    ox, oy, _, _ = arr.contact_points(np.cos(psi)[None], np.sin(psi)[None])
    centre, axis, _, _ = closed_form(delta)
    rim = rim_point(centre, axis, R_WHEEL)
    np.testing.assert_allclose([ox[0, i], oy[0, i]], rim[:2], atol=1e-15)
    assert abs(rim[2] - (centre[2] - R_WHEEL * math.cos(math.asin(math.sin(delta) * math.sin(LAM))))) < 1e-15
    gap = rim[:2] - centre[:2]  # inwards of B, across the heading, by R sin(lambda) sin(delta)
    assert np.linalg.norm(gap) == pytest.approx(R_WHEEL * math.sin(LAM) * abs(math.sin(delta)), abs=1e-15)

    sim = _sim()
    m, d = sim.model, sim.initial_data()
    sim.forks.set(m, np.array([delta]))
    mujoco.mj_forward(m, d)
    law = WheelLaw(sim.vehicle, m)
    k = law.kinematics(d)
    j = list(law.wheel_body).index(m.body("f_wheel").id)
    contact = k["rP"][j] + d.subtree_com[law.root[j]] - d.site_xpos[m.site("f_A").id]
    np.testing.assert_allclose(contact, rim, atol=1e-12)


def test_exact_reading_numpy_and_compiled_agree():
    """The twin engines with the exact reading, over a steered run (1e-12 relative, as tests/test_compiled.py)."""
    from agv_mj.analytic.run import simulate
    from agv_mj.formats.options import AnalyticOptions, ModelOptions
    from agv_mj.formats.signals import Schedule, Signal

    v = _vehicle_b(ModelOptions(type_b="exact"))
    sched = Schedule(current_A={"l": Signal.constant(2.0), "r": Signal.constant(1.5)}, steer_rad={"f": Signal.step(0.4, time_s=0.05)})
    a = simulate(v, sched, duration_s=0.15, options=AnalyticOptions(engine="numpy"))  # 0.1 s past the step
    b = simulate(v, sched, duration_s=0.15)
    planar = simulate(_vehicle_b(ModelOptions()), sched, duration_s=0.15)
    for col in a.names:
        scale = max(float(np.max(np.abs(a[col]))), 1e-300)
        assert np.max(np.abs(a[col] - b[col])) <= 1e-11 * scale, col
    assert np.max(np.abs(b["r_radps"] - planar["r_radps"])) > 1e-6  # the reading changes the motion


def test_exact_reading_needs_ideal_steering():
    import agv_mj
    from agv_mj.errors import SpecError
    from agv_mj.formats.options import ModelOptions

    with pytest.raises(SpecError, match="type_b = 'exact': needs steering = 'ideal'"):
        agv_mj.prepare(_vehicle_b(ModelOptions()).spec, model=ModelOptions(type_b="exact", steering="servo"))


@pytest.mark.xdist_group("case:four_ds_type_b")  # the case's cached runs (agv_mj.compare.docs), on the worker that has them
def test_the_shipped_case_tells_the_readings_apart():
    """compare/four_ds_type_b.toml passes its budget with the exact reading (tests/test_parity.py); with the thesis's
    planar reading the same comparison fails it: the budget sees the millimetres the contact point moves."""
    from dataclasses import replace

    from agv_mj.compare.case import load_case
    from agv_mj.compare.docs import case_result
    from agv_mj.compare.run import compare

    path = Path(__file__).parent.parent / "compare" / "four_ds_type_b.toml"
    exact = case_result(path)
    assert exact.ok, exact.failures()
    case = load_case(path)
    planar = compare(replace(case, file=replace(case.file, model=replace(case.file.model, type_b="planar"))))
    assert not planar.ok
    failing = {b.name for b in planar.budgets if not b.ok}
    assert {"r_radps", "front_left.slip_rad"} <= failing


@pytest.mark.parametrize("type_b", ["planar", "exact"])
def test_the_contact_points_rates_are_their_derivatives(type_b):
    """``steering_rates`` against central differences of ``contact_points`` along the column angle (ideal steering)."""
    from agv_mj.formats.options import ModelOptions

    v = _vehicle_b(ModelOptions(type_b=type_b))
    arr, i = v.arrays, v.names.index("f")
    rate, h = 0.7, 1e-6
    for delta in (0.05, 0.4, -0.9, 1.3):

        def at(d):
            psi = arr.effective_steer(np.full((1, arr.n), d))
            c, s = np.cos(psi), np.sin(psi)
            ox, oy, _, _ = arr.contact_points(c, s)
            return psi[0, i], ox[0, i], oy[0, i], c, s

        p1, x1, y1, _, _ = at(delta + h)
        p0, x0, y0, _, _ = at(delta - h)
        _, _, _, c, s = at(delta)
        psid, oxd, oyd = arr.steering_rates(c, s, np.full((1, arr.n), rate))
        expect = rate * np.array([p1 - p0, x1 - x0, y1 - y0]) / (2 * h)
        np.testing.assert_allclose([psid[0, i], oxd[0, i], oyd[0, i]], expect, rtol=1e-7, atol=1e-12)


def test_a_ramped_column_numpy_and_compiled_agree():
    """The twin engines with the exact reading under a steering ramp and a sine (the spin follows the turning heading)."""
    from agv_mj.analytic.run import simulate
    from agv_mj.formats.options import AnalyticOptions, ModelOptions
    from agv_mj.formats.signals import Schedule, Signal

    v = _vehicle_b(ModelOptions(type_b="exact"))
    for steer in (Signal.ramp(0.5, start_s=0.02, end_s=0.09), Signal.sine(0.4, 2.0, start_s=0.02)):
        sched = Schedule(current_A={"l": Signal.constant(2.0), "r": Signal.constant(1.5)}, steer_rad={"f": steer})
        a = simulate(v, sched, duration_s=0.12, options=AnalyticOptions(engine="numpy"))
        b = simulate(v, sched, duration_s=0.12)
        for col in a.names:
            scale = max(float(np.max(np.abs(a[col]))), 1e-300)
            assert np.max(np.abs(a[col] - b[col])) <= 1e-11 * scale, col
