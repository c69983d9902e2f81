"""The analytic engine against answers from outside the code."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from agv_mj.analytic.integrate import InputArrays, integrate
from agv_mj.analytic.model import IR, IU, IV, Model
from agv_mj.formats.options import AnalyticOptions as AO
from agv_mj.formats.signals import Schedule, Signal
from agv_mj.formats.vehicle import GRAVITY_MPS2
from agv_mj.vehicle import wheel_law
from agv_mj.vehicle.kinematics import inverse_kinematics
from agv_mj.vehicle.load import load_spec, parse_spec
from helpers import analytic_run, caster, driving, integrate_compiled, steered, vehicle

MODELS = Path(__file__).parent.parent / "models"


def run(spec, schedule, duration, **kw):
    return analytic_run(spec, schedule, duration, **kw)


# ------------------------------------------------------------------ regularisation


def test_compact_regularisation_is_the_thesis_law_from_eps_on():
    """The thesis's law: alpha = atan(v_lat / |v_long|), sign() for the Coulomb laws (eq. 3.29, 4.11-4.12)."""
    eps = 0.05
    for v in (eps, 0.12, 2.0, -0.3):
        for lat in (0.0, 0.01, -0.2):
            assert wheel_law.slip_angle(v, lat, eps) == math.atan(lat / abs(v))
        assert wheel_law.sat(v, eps) == math.copysign(1.0, v)
    # Well-posed and odd at rest, C1 at |x| = eps (value and slope meet).
    assert wheel_law.slip_angle(0.0, 0.0, eps) == 0.0 and wheel_law.sat(0.0, eps) == 0.0
    h = 1e-7
    for f, exact in ((lambda x: wheel_law.soft_abs(x, eps), abs), (lambda x: wheel_law.sat(x, eps), lambda x: math.copysign(1.0, x))):
        below, above = (f(eps - h) - f(eps - 2 * h)) / h, (exact(eps + 2 * h) - exact(eps + h)) / h
        # The one-sided difference carries half the second derivative (3 / eps^2 for sat) times h.
        assert f(eps - h) == pytest.approx(exact(eps), abs=2 * h) and below == pytest.approx(above, abs=1e-3)
    assert wheel_law.rest_slopes("compact") == (2.0, 1.5)


def test_smooth_regularisation_bias_is_the_stated_one():
    """sqrt smoothing: relative bias (eps / v)^2 / 2 to first order, 8 % of sign() at 0.12 m/s with eps = 0.05 m/s."""
    eps = 0.05
    for v in (0.12, 0.5, 2.0):
        bias = 1.0 - wheel_law.sat(v, eps, "smooth")
        assert bias == pytest.approx(1.0 - v / math.sqrt(v * v + eps * eps))
        assert bias == pytest.approx(0.5 * (eps / v) ** 2, rel=1.5 * (eps / v) ** 2)
    assert 0.075 < 1.0 - wheel_law.sat(0.12, eps, "smooth") < 0.081


def test_nan_input_is_reported():
    spec = load_spec(MODELS / "concic2.toml")
    bad = Schedule(duration_s=0.05, current_A={"left": Signal.constant(float("nan"))})
    with pytest.raises(Exception, match="non-finite"):
        run(spec, bad, 0.05)


# ------------------------------------------------------------------------- rest


@pytest.mark.parametrize("name", ["concic2", "concic3"])
def test_zero_input_at_rest_stays_exactly_at_rest(name):
    spec = load_spec(MODELS / f"{name}.toml")
    model = Model(spec)
    t, Q = integrate(model, InputArrays(model, [Schedule()]), 0.05)  # deterministic: a step that leaves rest unchanged repeats
    assert np.array_equal(Q[-1], Q[0])


# ------------------------------------------------- straight line, closed form


def straight_vehicle():
    """Symmetric differential drive, zero-trail casters front/back, constant f_r, no T_f."""
    units = [
        driving("left", 0.0, 0.25, rolling_resistance={"model": "constant", "f_r": 0.02}),
        driving("right", 0.0, -0.25, rolling_resistance={"model": "constant", "f_r": 0.02}),
        caster("front", 0.4, 0.0, rolling_resistance={"model": "constant", "f_r": 0.02}),
        caster("back", -0.4, 0.0, rolling_resistance={"model": "constant", "f_r": 0.02}),
    ]
    return parse_spec(vehicle(units, mass=60.0))


def test_straight_line_start_matches_first_order_closed_form():
    """m_eff u' = 2 (N/R) (K_T I - D N u / R) - f_r W  =>  u = u_inf (1 - exp(-t / tau)).

    m_eff = m + 2 (I_B + J N^2) / R^2 + 2 I_Bc / R_c^2 (reflected rotor and
    wheel inertia, docs/model.md); rolling resistance f_r m g while moving.
    """
    spec = straight_vehicle()
    I = 3.0
    K_T, N, J, D, R, I_B = 0.114, 9.9, 0.0025, 0.0228, 0.075, 0.002  # helpers.MOTOR, driving()
    R_c, I_Bc = 0.05, 0.001  # helpers.caster()
    m_eff = 60.0 + 2 * (I_B + J * N**2) / R**2 + 2 * I_Bc / R_c**2
    c = 2 * D * N**2 / R**2
    F0 = 2 * N * K_T * I / R - 0.02 * 60.0 * GRAVITY_MPS2
    tau, u_inf = m_eff / c, F0 / c
    sched = Schedule(current_A={"left": Signal.constant(I), "right": Signal.constant(I)})
    # Tiny regularisation so sat() is the sign function the closed form assumes.
    # (A symmetric straight start has no lateral dynamics: the step check is waived.)
    tr = run(spec, sched, 1.0, dt_s=1e-3, v_eps_mps=1e-7, omega_eps_radps=1e-7, check_step=False)
    t = tr["time_s"]
    expected = u_inf * (1 - np.exp(-t / tau))
    # The only deviation: during the first RK4 stage u = 0, where sat() (and so
    # rolling resistance) is 0; that half-step offset decays with tau.
    assert np.max(np.abs(tr["u_mps"] - expected)) < 5e-4 * u_inf
    assert np.max(np.abs(tr["v_mps"])) == 0.0 and np.max(np.abs(tr["r_radps"])) == 0.0


# ------------------------------------------------------- linear bicycle model


def test_steady_cornering_matches_linear_bicycle_model():
    """Steady-state yaw-rate gain of the linear single-track model.

    Gillespie, *Fundamentals of Vehicle Dynamics* (SAE 1992), eq. 6-15/6-17:
    delta = L / R + K a_y / g with understeer gradient K = W_f / C_f - W_r / C_r
    (axle loads and axle cornering stiffnesses), so r / delta = u / (L + K u^2 / g).
    """
    a, b, tw = 0.4, 0.6, 0.25
    Cf, Cr = 3000.0, 5000.0
    units = [
        steered("fl", a, tw, kind="steering", cornering_stiffness_N_per_rad=Cf, rolling_resistance={"model": "constant", "f_r": 0.0}),
        steered("fr", a, -tw, kind="steering", cornering_stiffness_N_per_rad=Cf, rolling_resistance={"model": "constant", "f_r": 0.0}),
        driving("rl", -b, tw, cornering_stiffness_N_per_rad=Cr, rolling_resistance={"model": "constant", "f_r": 0.0}),
        driving("rr", -b, -tw, cornering_stiffness_N_per_rad=Cr, rolling_resistance={"model": "constant", "f_r": 0.0}),
    ]
    for un in units:
        if "motor" in un:
            un["motor"] = dict(un["motor"], viscous_damping_Nms_per_rad=0.002)
    doc = vehicle(units, mass=60.0, load={"model": "static"})
    doc["body"]["yaw_inertia_kgm2"] = 10.0
    spec = parse_spec(doc)
    # It starts at speed, where the tyre damper is C/u, far from the standstill
    # stability limit that check_step guards.
    model = Model(spec)
    delta, I = 0.01, 4.0
    sched = Schedule(
        current_A={"rl": Signal.constant(I), "rr": Signal.constant(I)},
        steer_rad={"fl": Signal.constant(delta), "fr": Signal.constant(delta)},
    )
    q0 = model.initial_state(1)
    q0[0, IU] = 1.7  # start near the speed where drive balances motor damping
    t, Q = integrate_compiled(model, sched, 2.0, options=AO(dt_s=4e-4, check_step=False), q0=q0)
    u, r = Q[-1, 0, IU], Q[-1, 0, IR]
    assert abs(Q[-1, 0, IU] - Q[-11, 0, IU]) < 1e-3  # quasi-steady: u drifts slowly, r follows fast
    L = a + b
    W = 60.0 * GRAVITY_MPS2
    Wf, Wr = W * b / L, W * a / L
    K = Wf / (2 * Cf) - Wr / (2 * Cr)
    gain = u / (L + K * u**2 / GRAVITY_MPS2)
    assert K > 0  # understeer for this layout
    assert r / delta == pytest.approx(gain, rel=0.01)


# ---------------------------------------------------- differential drive turn


def test_diff_drive_turn_radius_from_wheel_speeds():
    """Kinematics of a differential drive: R = (w / 2) (w_L + w_R) / (w_R - w_L) for the mid-axle point.

    The radius is measured from the trajectory (circle through three points),
    independent of the formula's inputs.
    """
    spec = load_spec(MODELS / "concic2.toml")
    sched = Schedule(current_A={"left": Signal.constant(1.0), "right": Signal.constant(1.2)})
    tr = run(spec, sched, 6.0)
    wl, wr = tr["left.omega_radps"][-1], tr["right.omega_radps"][-1]
    R_kin = 0.26 * (wl + wr) / (wr - wl)
    X, Y = tr["X_m"][-100:], tr["Y_m"][-100:]
    p = np.array([[X[0], Y[0]], [X[50], Y[50]], [X[-1], Y[-1]]])
    # Circumradius of the triangle.
    a_, b_, c_ = (np.linalg.norm(p[i] - p[j]) for i, j in ((0, 1), (1, 2), (0, 2)))
    d1, d2 = p[1] - p[0], p[2] - p[0]
    area = abs(d1[0] * d2[1] - d1[1] * d2[0]) / 2
    R_path = a_ * b_ * c_ / (4 * area)
    assert R_path == pytest.approx(R_kin, rel=0.02)


# ------------------------------------------------------------ mirror symmetry


def test_mirror_symmetry():
    """Mirrored vehicle and inputs give the mirrored trajectory (Y, yaw, v, r negated)."""
    spec = load_spec(MODELS / "concic2.toml")
    sched = spec.inputs
    mirrored_units = []
    for u in spec.units:
        x, y = u.position_m
        u2 = replace(u, position_m=(x, -y))
        if u.caster:
            u2 = replace(u2, caster=replace(u.caster, initial_angle_rad=-u.caster.initial_angle_rad))
        mirrored_units.append(u2)
    # Mirroring swaps the wheel roles: "left" now sits at y < 0, so it gets the right's current.
    mspec = spec.with_units(mirrored_units)
    msched = Schedule(current_A={"left": sched.current_A["left"], "right": sched.current_A["right"]})
    a = run(spec, sched, 1.0)
    b = run(mspec, msched, 1.0)
    for col, sign in (("X_m", 1), ("Y_m", -1), ("yaw_rad", -1), ("u_mps", 1), ("v_mps", -1), ("r_radps", -1)):
        np.testing.assert_allclose(b[col], sign * a[col], atol=1e-12, err_msg=col)
    np.testing.assert_allclose(b["front_caster.steer_rad"], -a["front_caster.steer_rad"], atol=1e-12)


# ----------------------------------------------------------------- integrators


def test_rk4_error_falls_16x_when_dt_halves():
    """Fourth order on a smooth stretch: CONCIC-3 (tyres only, no Coulomb law) moving above v_eps, before its steering steps."""
    spec = load_spec(MODELS / "concic3.toml")
    model = Model(spec)
    q0 = model.initial_state(1)
    q0[0, IU] = 0.5
    run_ = lambda dt: integrate_compiled(model, spec.inputs, 0.4, options=AO(dt_s=dt, check_step=False), output_dt_s=0.4, q0=q0)[1][-1]  # noqa: E731
    ref = run_(1.25e-4)
    errs = [np.max(np.abs(run_(dt) - ref)) for dt in (4e-3, 2e-3, 1e-3)]
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert all(12 < k < 20 for k in ratios), (errs, ratios)


def test_rk4_converges_from_rest_through_the_blend():
    """From rest the wheels cross |v| = v_eps, where the compact law is only C1: still at least third order."""
    spec = load_spec(MODELS / "concic2.toml")
    model = Model(spec)
    inp = spec.inputs
    ref = integrate_compiled(model, inp, 0.4, options=AO(dt_s=1.25e-4), output_dt_s=0.4)[1][-1]
    errs = [
        np.max(np.abs(integrate_compiled(model, inp, 0.4, options=AO(dt_s=dt, check_step=False), output_dt_s=0.4)[1][-1] - ref))
        for dt in (4e-3, 2e-3, 1e-3)
    ]
    assert all(errs[i] / errs[i + 1] > 6 for i in range(2)), errs


def test_adaptive_integrator_meets_its_tolerance():
    spec = load_spec(MODELS / "concic2.toml")
    model = Model(spec)
    inp = spec.inputs
    ref = integrate_compiled(model, inp, 0.5, options=AO(dt_s=1.25e-4), output_dt_s=0.5)[1][-1]
    for rtol in (1e-4, 1e-6):
        q = integrate_compiled(model, inp, 0.5, options=AO(method="rk45", rtol=rtol, atol=rtol * 1e-2), output_dt_s=0.5)[1][-1]
        # Global error stays within a small multiple of the local tolerance.
        assert np.max(np.abs(q - ref) / (np.abs(ref) + 1e-2)) < 20 * rtol


# ------------------------------------------------------------------- 4 DOF


def roll_vehicle(ms):
    doc = vehicle([steered("front", 0.5, 0.0, kind="steering"), driving("rl", -0.3, 0.25), driving("rr", -0.3, -0.25)], dof=4, mass=80.0)
    doc["body"].update(
        sprung_mass_kg=ms,
        sprung_cg_above_roll_axis_m=0.25,
        roll_inertia_kgm2=3.0,
        roll_stiffness_Nm_per_rad=1500.0,
        roll_damping_Nms_per_rad=60.0,
        roll_axis_height_m=0.2,
    )
    return parse_spec(doc)


def test_four_dof_without_sprung_mass_equals_three_dof():
    s4 = roll_vehicle(0.0)
    s3 = replace(s4, dof=3)
    sched = Schedule(current_A={"rl": Signal.constant(3.0), "rr": Signal.constant(3.0)}, steer_rad={"front": Signal.step(0.1, time_s=0.2)})
    a, b = run(s4, sched, 0.8), run(s3, sched, 0.8)
    for col in ("X_m", "Y_m", "yaw_rad", "u_mps", "v_mps", "r_radps"):
        np.testing.assert_allclose(a[col], b[col], atol=1e-12, err_msg=col)
    assert np.all(a["roll_rad"] == 0.0)


def test_steady_roll_angle_leans_out_of_the_turn():
    """phi = m_s h_s a_y / (C_phi - m_s g h_s), positive (to the right) in a left turn."""
    ms, hs, Cphi = 30.0, 0.25, 1500.0
    spec = roll_vehicle(ms)
    sched = Schedule(current_A={"rl": Signal.constant(3.0), "rr": Signal.constant(3.0)}, steer_rad={"front": Signal.constant(0.2)})
    tr = run(spec, sched, 5.0)
    u, r = tr["u_mps"][-1], tr["r_radps"][-1]
    assert r > 0  # left turn
    a_y = r * u  # steady: v' = 0
    phi = tr["roll_rad"][-1]
    assert abs(tr["u_mps"][-1] - tr["u_mps"][-2]) < 1e-5
    assert phi > 0
    assert phi == pytest.approx(ms * hs * a_y / (Cphi - ms * GRAVITY_MPS2 * hs), rel=0.01)


# -------------------------------------------------------- inverse kinematics


def test_inverse_kinematics_gives_zero_side_slip():
    """IK angles put every steered wheel's velocity in its plane (kinematic constraint 2)."""
    for name in ("concic3", "four_ds", "six_wheel_agv"):
        spec = load_spec(MODELS / f"{name}.toml")
        model = Model(spec)
        u, v, r = 0.6, 0.1, 0.3
        ik = inverse_kinematics(spec, u, v, r)
        steer = np.array([[ik["steer_rad"].get(n, 0.0) for n in model.names]])
        q = model.initial_state(1)
        q[0, IU], q[0, IV], q[0, IR] = u, v, r
        w = model.wheels(q, steer)
        lat = w["v_lat"][0][model.is_steered]
        assert np.max(np.abs(lat)) < 1e-12, name
        omega = np.array([ik["omega_radps"][n] for n in np.array(model.names)[model.is_steered]])
        np.testing.assert_allclose(omega, w["v_long"][0][model.is_steered] / model.arr.R[model.is_steered])


def test_inverse_kinematics_type_b_zero_side_slip():
    units = [
        steered("f", 0.5, 0.0, steering={"type": "B", "offset_m": 0.02, "column_length_m": 0.2, "inclination_rad": 0.3}),
        driving("l", -0.2, 0.25),
        driving("r", -0.2, -0.25),
    ]
    spec = parse_spec(vehicle(units))
    model = Model(spec)
    ik = inverse_kinematics(spec, 0.8, 0.0, 0.4)
    q = model.initial_state(1)
    q[0, IU], q[0, IR] = 0.8, 0.4
    w = model.wheels(q, np.array([[0, 0, ik["steer_rad"]["f"]]]))
    assert abs(w["v_lat"][0][2]) < 1e-12


def test_inverse_kinematics_then_forward_keeps_slip_small():
    """Steer by IK for a constant turn ratio r/u; forward simulation follows it with slip ~ 0."""
    units = [
        steered("front", 0.4, 0.0),
        steered("rear", -0.4, 0.0),
        caster("l", 0.0, 0.25, trail=0.03),
        caster("r", 0.0, -0.25, trail=0.03),
    ]
    spec = parse_spec(vehicle(units))
    ratio = 0.5  # desired r / u [1/m]
    ik = inverse_kinematics(spec, 1.0, 0.0, ratio)
    sched = Schedule(
        current_A={"front": Signal.constant(3.0), "rear": Signal.constant(3.0)},
        steer_rad={k: Signal.constant(float(v)) for k, v in ik["steer_rad"].items()},
    )
    tr = run(spec, sched, 3.0)
    u, r = tr["u_mps"][-1], tr["r_radps"][-1]
    assert u > 0.05
    assert r / u == pytest.approx(ratio, rel=0.03)
    assert np.max(np.abs(tr["front.slip_rad"][-50:])) < math.radians(0.5)
    assert np.max(np.abs(tr["rear.slip_rad"][-50:])) < math.radians(0.5)


# -------------------------------------------------------- the shipped models


@pytest.mark.parametrize("name", ["concic3", "concic2", "four_ds", "six_wheel_agv"])
def test_every_model_runs_its_thesis_inputs_without_nan(name):
    spec = load_spec(MODELS / f"{name}.toml")
    tr = run(spec, None, None)
    for col in tr.names:
        assert np.all(np.isfinite(tr[col])), col
    assert tr["time_s"][-1] == pytest.approx(spec.inputs.duration_s)
    assert np.max(np.abs(tr["u_mps"])) > 0.01  # it moved


def test_path_motion_of_a_circle():
    """A circle of radius 2 m at 0.5 m/s: yaw rate 0.25 rad/s, and the IK angles of that turn."""
    from agv_mj.vehicle.kinematics import path_schedule

    th = np.linspace(0.0, np.pi, 400)
    xy = np.column_stack([2.0 * np.sin(th), 2.0 * (1 - np.cos(th))])
    spec = load_spec(MODELS / "concic3.toml")
    sched, m = path_schedule(spec, xy, 0.5, samples=200)
    inner = slice(5, -5)  # one-sided differences at the ends
    np.testing.assert_allclose(m["r_radps"][inner], 0.25, rtol=1e-3)
    ik = inverse_kinematics(spec, 0.5, 0.0, 0.25)
    assert sched.steer_rad["front"](m["time_s"][100]) == pytest.approx(ik["steer_rad"]["front"], rel=1e-3)
    assert sched.duration_s == pytest.approx(2.0 * np.pi / 0.5, rel=1e-3)


def test_too_long_rk4_step_is_refused_with_the_fix():
    from agv_mj.errors import EngineError

    spec = load_spec(MODELS / "concic3.toml")
    with pytest.raises(EngineError, match="dt_s = 0.005 s is too long.*rk45"):
        run(spec, None, 0.1, dt_s=5e-3)


def test_dynamic_load_model_shifts_load_rearwards_when_accelerating():
    """load.model = dynamic: the weight stays W and moves to the rear axle under forward acceleration."""
    units = [caster("front", 0.5, 0.0), driving("rl", -0.3, 0.25), driving("rr", -0.3, -0.25)]
    spec = parse_spec(vehicle(units, load={"model": "dynamic"}))
    sched = Schedule(current_A={"rl": Signal.constant(3.0), "rr": Signal.constant(3.0)})
    tr = run(spec, sched, 0.2)
    Fz = np.array([tr[f"{n}.F_z_N"][1] for n in ("rl", "rr", "front")])
    from agv_mj.vehicle import loads

    static = loads.static_loads(spec)[[0, 1, 2]]  # spec order: rl, rr, front
    assert Fz.sum() == pytest.approx(spec.weight_N)
    assert Fz[0] > static[0] and Fz[2] < static[2]
    # The front loses m a_x h / L: a_x from the speed change over the first sample.
    a_x = (tr["u_mps"][2] - tr["u_mps"][0]) / (tr["time_s"][2] - tr["time_s"][0])
    assert static[2] - Fz[2] == pytest.approx(60.0 * a_x * 0.3 / 0.8, rel=0.05)
