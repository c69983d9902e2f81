"""Paths, inverse dynamics, linearisation and closed-loop tracking (agv_mj.control).

Known answers from outside the code: the geometry of arcs and clothoids
(heading = integral of the curvature), the trapezoidal speed profile's
duration, a least-norm split derived by hand (Lagrange multipliers), the
closed-form linear single-track model (Rajamani, Vehicle Dynamics and
Control, 2nd ed. 2012, sec. 2.3, generalised to n axles), and the round trip
inverse -> forward dynamics at integrator accuracy.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from agv_mj.analytic import compiled, point
from agv_mj.analytic.model import IR, IU, IV, Model
from agv_mj.cli import main
from agv_mj.control.inverse import InverseDynamics
from agv_mj.control.linear import closed_loop_eigenvalues, cruise_point, linearise
from agv_mj.control.reference import load_path, reference_of
from agv_mj.control.run import compare_runs, track
from agv_mj.control.tracker import Gains
from agv_mj.errors import EngineError, SpecError
from agv_mj.vehicle.load import load_spec
from helpers import single_track_closed_form

ROOT = Path(__file__).parent.parent
PATHS = ROOT / "paths"
MODELS = ROOT / "models"


def spec_of(name):
    return load_spec(MODELS / f"{name}.toml")


# ---------------------------------------------------------------- paths


def test_circle_closes_on_its_radius():
    tr = reference_of(load_path(PATHS / "circle_2m.toml")).track
    assert tr.length_m == pytest.approx(4 * math.pi, abs=1e-12)
    assert np.max(np.abs(np.hypot(tr.x, tr.y - 2.0) - 2.0)) < 1e-9  # centre (0, 2): a left turn
    assert (tr.x[-1], tr.y[-1]) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert tr.heading[-1] == pytest.approx(2 * math.pi, abs=1e-12)


def test_clothoid_heading_is_the_integral_of_its_curvature():
    tr = reference_of(load_path(PATHS / "lane_change.toml")).track
    # After 1 m straight and a 0.5 m clothoid to 1/3 per m: heading 0.5 * 0.5 * (1/3).
    _, _, h, k, _ = tr.at(1.5)
    assert h == pytest.approx(0.5 * 0.5 / 3, abs=1e-12) and k == pytest.approx(1 / 3, abs=1e-9)
    # Then the arc turns 1/6 rad: heading 1/12 + 1/6 at s = 1.5 + 0.5.
    assert tr.at(2.0)[2] == pytest.approx(1 / 12 + 1 / 6, abs=1e-9)
    assert tr.heading[-1] == pytest.approx(0.0, abs=1e-12)  # the lane change ends parallel
    assert tr.y[-1] > 0.45  # and to the left


def test_speed_profile_trapezoid_and_stops():
    p = load_path(PATHS / "straight.toml")
    plan = reference_of(p).plan
    L, v, a = 2.0, p.speed.cruise_mps, p.speed.accel_mps2
    assert plan.duration_s == pytest.approx(L / v + v / a, abs=1e-12)  # rest to rest
    assert plan.at(plan.duration_s)[0] == pytest.approx(L, abs=1e-12)
    assert plan.at(0.5 * plan.duration_s)[1] == pytest.approx(v)
    s = load_path(PATHS / "stop_and_go.toml")
    sp = reference_of(s).plan
    pieces = [0.5, 2.5707963267948966 - 0.5, s.length_m - 2.5707963267948966]
    assert sp.duration_s == pytest.approx(sum(x / v + v / a for x in pieces) + 2 * 2.0, abs=1e-9)
    t_stop = pieces[0] / v + v / a
    assert sp.at(t_stop + 1.0)[:2] == pytest.approx((0.5, 0.0), abs=1e-12)  # resting at the first stop


def test_scaled_speed():
    ref = reference_of(load_path(PATHS / "circle_2m.toml"), 0.5)
    assert ref.plan.cruise_mps == 0.5 and max(ref.plan.at(t)[1] for t in np.linspace(0, ref.duration_s, 500)) == pytest.approx(0.5)


@pytest.mark.parametrize(
    "text, expect",
    [
        (
            '[path]\nname="x"\n[[segments]]\ntype="arc"\nradius_m=1.0\nangle_rad=0.0\n[speed]\ncruise_mps=0.1\n',
            "segments[0].angle_rad = 0.0: must not be 0",
        ),
        ('[path]\nname="x"\n[[segments]]\ntype="spiral"\nlength_m=1.0\n[speed]\ncruise_mps=0.1\n', "segments[0].type = 'spiral'"),
        (
            '[path]\nname="x"\n[[segments]]\ntype="straight"\nlength_m=1.0\n[speed]\ncruise_mps=0.1\n[[stops]]\nat_m=2.0\n',
            "stops[0].at_m = 2.0: must lie before the path's end at 1 m",
        ),
        ('[path]\nname="x"\nsegments=[]\n[speed]\ncruise_mps=0.1\n', "segments"),
    ],
)
def test_bad_path_files_one_line_each(tmp_path, capsys, text, expect):
    f = tmp_path / "p.toml"
    f.write_text(text)
    with pytest.raises(SpecError) as e:
        load_path(f)
    assert any(expect in str(p) for p in e.value.problems), str(e.value)
    assert main(["track", "concic2", str(f), "--engine", "analytic"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and all(line.startswith("error: ") for line in err) and not any("Traceback" in x for x in err)


# ---------------------------------------------------------------- inverse dynamics


def _roundtrip(name):
    """Desired outputs u(t), r(t) (or u(t) alone) as smooth closed forms; currents from the inverse dynamics at the actual state in every
    stage.
    """
    spec = spec_of(name)
    model = Model(spec)
    inv = InverseDynamics(model)
    cm = compiled.CompiledModel(model)
    T = 1.0

    def desired(t):
        u = 0.05 * (1 - math.cos(math.pi * t / T))
        du = 0.05 * math.pi / T * math.sin(math.pi * t / T)
        r = 0.1 * math.sin(math.pi * t / T) ** 2 if IR in inv.outputs else 0.0
        dr = 0.1 * math.pi / T * math.sin(2 * math.pi * t / T) if IR in inv.outputs else 0.0
        return u, r, {IU: du, IR: dr, IV: -dr * inv.x_P}

    def f(t, q):
        u, r, rates = desired(t)
        steer = inv.steering(u, -r * inv.x_P, r)
        i = inv.currents(q, steer, [rates[o] for o in inv.outputs])
        return point.rhs(cm, q, steer, i)

    q = model.initial_state()
    dt, t, worst = 2e-3, 0.0, 0.0
    while t < T - 1e-12:
        k1 = f(t, q)
        k2 = f(t + dt / 2, q + dt / 2 * k1)
        k3 = f(t + dt / 2, q + dt / 2 * k2)
        k4 = f(t + dt, q + dt * k3)
        q = q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
        u, r, _ = desired(t)
        worst = max(worst, abs(q[IU] - u), abs(q[IR] - r))
    return inv, worst


@pytest.mark.parametrize("name", ["concic2", "concic3", "four_ds", "pr2", "six_wheel_agv", "turtlebot3_burger"])
def test_inverse_then_forward_dynamics_reproduces_the_motion(name):
    inv, worst = _roundtrip(name)
    assert worst < 1e-8, (inv.outputs, worst)  # RK4 at 2 ms on a 1 s motion up to 0.1 m/s


def test_four_ds_least_norm_split_by_hand():
    """At rest, steering straight: only the motors act (no damping, rolling resistance or slip at zero speed).

    With c = K_T N / R per wheel and M_uu = m + sum (J N^2 + I_B) / R^2, the
    requests u' = a, r' = 0 (v' = 0 comes free at zero steer) under weights
    (1, 1, w, w) for front and rear give, by Lagrange, i_front / i_rear = w and
    2 c (i_f + i_r) = M_uu a.
    """
    spec = spec_of("four_ds")
    model = Model(spec)
    u0 = spec.units[0]
    mot = u0.motor
    c = mot.torque_constant_Nm_per_A * mot.gear_ratio / u0.radius_m
    M_uu = spec.body.mass_kg + 4 * (mot.rotor_inertia_kgm2 * mot.gear_ratio**2 + u0.spin_inertia_kgm2) / u0.radius_m**2
    a = 0.1
    q, steer = model.initial_state(), np.zeros(4)
    for w in (1.0, 4.0):
        weights = {"front_right": 1.0, "front_left": 1.0, "rear_right": w, "rear_left": w}
        inv = InverseDynamics(model, weights=weights, outputs=(IU, IV, IR))
        assert inv.redundancy == 1
        i = inv.currents(q, steer, [a, 0.0, 0.0])
        i_r = M_uu * a / (2 * c * (1 + w))
        assert i == pytest.approx([w * i_r, w * i_r, i_r, i_r], rel=1e-9)
        acc = inv.accelerations(q, steer, i)
        assert acc[[0, 1, 3]] == pytest.approx([a, 0.0, 0.0], abs=1e-12)


def test_unrealisable_motions_are_refused_naming_the_part():
    inv = InverseDynamics(Model(spec_of("concic2")))
    with pytest.raises(EngineError, match="'left', 'right' cannot move sideways"):
        inv.body_velocity(0.1, 0.0, lateral=0.05)
    with pytest.raises(EngineError, match="makes the fixed wheels slip sideways"):
        inv.check_realisable(0.1, 0.05, 0.0)
    strict = InverseDynamics(Model(spec_of("concic2")), outputs=(IU, IV, IR))
    q = strict.model.initial_state()
    with pytest.raises(EngineError, match=r"v' \(lateral acceleration\) cannot be produced"):
        strict.currents(q, np.zeros(4), [0.0, 0.5, 0.0])


# ---------------------------------------------------------------- linearisation


def test_linearisation_against_the_single_track_model():
    """Straight running at U: lateral forces -C (v + r x_i) / U at each contact (x_i), Coriolis -U r.

    And the yaw damping of the longitudinal forces: a yaw rate changes each
    wheel's rolling speed by -r y_i, against the motor's viscous damping
    D N^2 / R^2 and the speed-dependent rolling resistance k1 k2 F_z.
    """
    spec = spec_of("four_ds")
    model = Model(spec)
    U = 0.5
    q, steer, current = cruise_point(model, U)
    A, B = linearise(model, q, steer, current)
    expect, cA, M, px, py = single_track_closed_form(spec, model.arr, U)
    Mrr = M[3, 3]
    assert abs(M[1, 3]) < 1e-9 * Mrr and abs(M[0, 3]) < 1e-9 * Mrr  # symmetric vehicle, origin below the mass centre
    got = A[np.ix_([IV, IR], [IV, IR])]
    assert got == pytest.approx(expect, rel=1e-6, abs=1e-6 * np.abs(expect).max())
    # Currents: u' per ampere c / M_uu, r' per ampere -y_k c / M_rr (exact: the model is affine in them).
    assert B[IU] == pytest.approx(np.full(4, cA / M[0, 0]), rel=1e-12)
    assert B[IR] == pytest.approx(-py * cA / Mrr, rel=1e-9)


def test_linear_model_predicts_a_small_perturbation():
    """exp(A t) dq against the nonlinear response to a 1e-4 perturbation of v and r: agreement O(perturbation^2)."""
    model = Model(spec_of("four_ds"))
    q0, steer, current = cruise_point(model, 0.5)
    A, _ = linearise(model, q0, steer, current)
    cm = compiled.CompiledModel(model)
    dq = np.zeros(model.nstate)
    dq[IV], dq[IR] = 1e-4, -1e-4

    def run(q):
        h = 1e-4
        for _ in range(200):  # 20 ms: the lateral modes are fast
            k1 = point.rhs(cm, q, steer, current)
            k2 = point.rhs(cm, q + h / 2 * k1, steer, current)
            k3 = point.rhs(cm, q + h / 2 * k2, steer, current)
            k4 = point.rhs(cm, q + h * k3, steer, current)
            q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return q

    nonlinear = run(q0 + dq) - run(q0)
    w, V = np.linalg.eig(A)
    linear = (V @ np.diag(np.exp(w * 0.02)) @ np.linalg.solve(V, dq)).real
    assert np.abs(nonlinear - linear)[[IV, IR]].max() < 1e-2 * np.abs(dq).max()


def test_closed_loop_eigenvalues_stable_and_a_wrong_sign_is_not():
    for name, v in (("concic2", 0.5), ("four_ds", 0.1), ("concic3", 0.1), ("pr2", 0.1), ("turtlebot3_burger", 0.1), ("six_wheel_agv", 0.1)):
        model = Model(spec_of(name))
        assert closed_loop_eigenvalues(model, v).real.max() < 1e-6, name
        assert closed_loop_eigenvalues(model, v, Gains(sign=-1.0)).real.max() > 0.5, name


def test_wrong_gain_sign_diverges_in_simulation():
    ref = reference_of(load_path(PATHS / "circle_2m.toml"), 0.5)
    good = track(spec_of("concic2"), ref, "analytic")
    bad = track(spec_of("concic2"), ref, "analytic", gains=Gains(sign=-1.0), diverged_m=0.3)
    assert good.metrics()["cross_track_max_m"] < 0.005
    # The linearised loop has a pole at +2 1/s (test above): the error grows from the first curvature until
    # the nonlinear law (sin e_theta) catches it on another circle, far off the path.
    assert bad.metrics()["cross_track_max_m"] > 0.1
    assert bad.metrics()["cross_track_rms_m"] > 100 * good.metrics()["cross_track_rms_m"]


# ---------------------------------------------------------------- the acceptance runs


@pytest.mark.parametrize("path", ["circle_2m", "lane_change"])
@pytest.mark.parametrize("name, speed", [("concic3", 0.1), ("four_ds", 0.1), ("concic2", 0.5)])
def test_tracking_on_both_engines(path, name, speed):
    ref = reference_of(load_path(PATHS / f"{path}.toml"), speed)
    runs = {e: track(spec_of(name), ref, e) for e in ("analytic", "mujoco")}
    for e, r in runs.items():
        assert r.time_s[-1] >= ref.duration_s, e
        assert r.metrics()["cross_track_rms_m"] <= 5e-3, (e, r.metrics())
    assert compare_runs(runs)["cross_track_rms_difference_m"] <= 1e-3


def test_the_heavy_six_wheel_agv_tracks_on_both_engines():
    """The 2268 kg AGV under the same acceptance as above (its wheel-speed loop on MuJoCo's wheel spin went unstable in 0.2 s)."""
    ref = reference_of(load_path(PATHS / "lane_change.toml"), 0.5)
    runs = {e: track(spec_of("six_wheel_agv"), ref, e) for e in ("analytic", "mujoco")}
    for e, r in runs.items():
        assert r.time_s[-1] >= ref.duration_s, e
        assert r.metrics()["cross_track_rms_m"] <= 5e-3, (e, r.metrics())
        # Currents of the order the vehicle file's own manoeuvre drives (13.8 A peak), not an unstable loop's (10^6 A).
        assert r.metrics()["peak_current_A"] < 1.5 * 13.8, (e, r.metrics())
    assert compare_runs(runs)["cross_track_rms_difference_m"] <= 1e-3


def test_track_cli_json(tmp_path, capsys):
    out = tmp_path / "t.json"
    assert main(["track", "concic2", "straight", "--speed", "0.5", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    for e in ("analytic", "mujoco"):
        assert set(doc["engines"][e]) >= {"cross_track_rms_m", "cross_track_max_m", "heading_rms_rad", "peak_current_A"}
    printed = capsys.readouterr().out
    assert "closed-loop eigenvalues" in printed and "engines differ" in printed
    assert main(["track", "concic2", "straight", "--speed", "-1"]) == 2


# ---------------------------------------------------------------- wheels that slip, a patched floor


def _slipping(C_kappa):
    """The limits cases' four_ds (brush tyres, mu 0.5) with the given slip stiffness (None: its wheels roll)."""
    from dataclasses import replace

    spec = load_spec(MODELS / "limits" / "four_ds_slip.toml")
    return replace(spec, units=tuple(replace(u, tyre=replace(u.tyre, slip_stiffness_N=C_kappa)) for u in spec.units))


def test_tracking_with_slipping_wheels_tends_to_the_rolling_run_and_the_engines_agree():
    """The tracker runs on the plant's rolling twin; as the slip stiffness grows the slipping plant's tracked run tends to the rolling
    vehicle's (pure rolling is the limit C_kappa -> infinity of the brush law: kappa = F_x / C_kappa), a decade of C_kappa a decade
    of gap in the path, the currents and the spins; both engines run it alike."""
    ref = reference_of(load_path(PATHS / "lane_change.toml"), 0.5)
    rolling = track(_slipping(None), ref, "analytic")
    slipping = {C_kappa: track(_slipping(C_kappa), ref, "analytic") for C_kappa in (5e3, 5e4)}
    gaps = []
    for r in slipping.values():
        assert len(r.time_s) == len(rolling.time_s) and r.states.shape[1] == rolling.states.shape[1] + 4  # the spins follow
        gaps.append([np.max(np.abs(getattr(r, f) - getattr(rolling, f))) for f in ("cross_track_m", "current", "omega")])
    assert all(g1 < g0 / 5 for g0, g1 in zip(*gaps)), gaps
    assert gaps[0][0] < 1e-4  # 5000 N per unit slip: the path within 0.1 mm of the rolling vehicle's
    runs = {"analytic": slipping[5e3], "mujoco": track(_slipping(5e3), ref, "mujoco")}
    for e, r in runs.items():
        assert r.time_s[-1] >= ref.duration_s and r.metrics()["cross_track_max_m"] < 2e-3, e
    assert compare_runs(runs)["point_distance_max_m"] < 1e-3


def test_friction_use_on_a_patched_floor_is_over_the_patchs_mu():
    """A patch of mu 0.2 under the whole lane change (the tyres' own mu 0.5): the floor's mu under every wheel is the patch's, and
    each wheel's friction use is its force over 0.2 F_z."""
    from dataclasses import replace

    from agv_mj.control.mission import mission_figures
    from agv_mj.formats.forces import Floor, FloorPatch

    spec = _slipping(5e3)
    spec = replace(spec, floor=Floor(patches=(FloorPatch(x_m=(-2.0, 12.0), y_m=(-3.0, 3.0), mu=0.2),)))
    r = track(spec, reference_of(load_path(PATHS / "lane_change.toml"), 0.5), "analytic")
    assert np.all(r.floor_mu == 0.2)
    use = mission_figures(r, spec)["friction_use"]
    for i, u in enumerate(spec.units):
        want = np.max(np.hypot(r.ground_forces[:, 0, i], r.ground_forces[:, 1, i]) / (0.2 * r.F_z[:, i]))
        assert use[u.name]["max_friction_use"] == pytest.approx(want, rel=1e-12)
        assert 0.0 < want < 1.0
