"""Longitudinal slip and brakes in the analytic engine (docs/limits.md): the brush tyre's combined-slip closed form, the twins,
the locked-wheel stop against v0^2 / (2 mu g), rest without creep, and pure rolling as the slip stiffness grows."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from agv_mj import engines
from agv_mj.analytic import point
from agv_mj.analytic.model import Model
from agv_mj.analytic.run import simulate
from agv_mj.errors import EngineError, SpecError
from agv_mj.formats.forces import BrushTyre
from agv_mj.formats.signals import Schedule, Signal
from agv_mj.formats.vehicle import GRAVITY_MPS2, ConstantRolling
from agv_mj.vehicle import wheel_law
from agv_mj.vehicle.load import load_spec

MODELS = Path(__file__).parent.parent / "models"


def _mj(**kw):
    from agv_mj.formats.options import MujocoOptions

    return MujocoOptions(**kw)


def slipping(mu=0.1, C_kappa=5000.0, rolling=True, name="four_ds"):
    """``name`` with a brush tyre with longitudinal slip on every unit (rolling resistance 0 unless ``rolling``)."""
    spec = load_spec(MODELS / f"{name}.toml")
    units = []
    for u in spec.units:
        u = replace(u, tyre=BrushTyre(mu=mu, slip_stiffness_N=C_kappa))
        if not rolling:
            u = replace(u, rolling_resistance=ConstantRolling(f_r=0.0))
        units.append(u)
    return replace(spec, units=tuple(units))


def test_combined_brush_against_the_closed_form():
    """Pacejka sec. 3.2 (isotropic when C_kappa = C_alpha): |F| = mu F_z (3 s - 3 s^2 + s^3) up to s = 1, mu F_z beyond, along the
    normalised slip; here written from the magnitude and angle of the slip vector, not from the code's G factor."""
    mu, Fz, Ck, Ca = 0.6, 400.0, 12000.0, 8000.0
    rng = np.random.default_rng(3)
    kappa = np.r_[0.0, 0.01, -0.02, 0.0, 0.0, rng.uniform(-0.2, 0.2, 200)]
    alpha = np.r_[0.0, 0.0, 0.0, 0.02, -0.5, rng.uniform(-0.3, 0.3, 200)]
    Fx, Fy = wheel_law.combined_brush(kappa, alpha, Ck, Ca, Fz, mu)
    for k, a, fx, fy in zip(kappa, alpha, Fx, Fy):
        sx, sy = Ck * k / (3 * mu * Fz), Ca * a / (3 * mu * Fz)
        s = math.hypot(sx, sy)
        mag = mu * Fz * (3 * s - 3 * s * s + s**3) if s < 1 else mu * Fz
        ang = math.atan2(-sy, sx)
        want = (mag * math.cos(ang), mag * math.sin(ang)) if s > 0 else (0.0, 0.0)
        assert fx == pytest.approx(want[0], rel=1e-9, abs=1e-9 * mu * Fz)
        assert fy == pytest.approx(want[1], rel=1e-9, abs=1e-9 * mu * Fz)
    # Pure side slip is the brush law the lateral-only tyre has; no load, no force.
    lat = wheel_law.lateral_force(alpha, Ca, Fz, mu)
    np.testing.assert_allclose(Fy[kappa == 0], lat[kappa == 0], rtol=1e-12, atol=1e-9)
    assert wheel_law.combined_brush(0.1, 0.1, Ck, Ca, 0.0, mu) == (0.0, -0.0)


def test_numpy_and_compiled_agree_with_brakes_at_random_states():
    model = Model(slipping())
    cm = model.compiled
    assert model.nspin == 4 and model.nstate == 8 + 4
    rng = np.random.default_rng(7)
    for k in range(40):
        q = rng.normal(size=model.nstate) * np.r_[1, 1, 1, 0, 1.5, 0.3, 0, 0.5, 20 * np.ones(4)]
        if k == 0:
            q[:] = 0.0  # at rest
        steer, cur, brake = rng.uniform(-0.5, 0.5, 4), rng.normal(size=4) * 4, np.abs(rng.normal(size=4)) * 20 * (k % 2)
        ref = model.rhs(q[None], steer[None], cur[None], None, None, brake[None])[0]
        got = point.rhs(cm, q, steer, cur, None, brake)
        scale = np.maximum(np.abs(ref), 1e-3 * np.max(np.abs(ref)) + 1e-300)
        assert np.all(np.abs(ref - got) <= 1e-12 * scale), k


def test_a_numpy_and_a_compiled_braked_run_agree():
    spec = slipping()
    names = [u.name for u in spec.units]
    sched = Schedule(current_A={n: Signal.constant(12.0) for n in names}, brake_Nm={n: Signal.step(60.0, time_s=0.05) for n in names})
    from agv_mj.formats.options import AnalyticOptions

    a = simulate(spec, sched, duration_s=0.1, options=AnalyticOptions(engine="numpy"))
    b = simulate(spec, sched, duration_s=0.1)
    for col in a.names:
        scale = max(float(np.max(np.abs(a[col]))), 1e-3)  # a straight run: the lateral columns are rounding noise (1e-16 N, 1e-22 m)
        assert np.max(np.abs(a[col] - b[col])) <= 1e-11 * scale, col


def _estop(mu, engine="analytic", abs_slip=None):
    """Drive at 12 A for 1.5 s, then currents off and 100 N m brakes on every wheel (enough to lock them; or anti-lock ones)."""
    spec = slipping(mu=mu, rolling=False)
    if abs_slip is not None:
        spec = _abs(spec, abs_slip)
    names = [u.name for u in spec.units]
    sched = Schedule(
        current_A={n: Signal.step(0.0, time_s=1.5, before=12.0) for n in names},
        brake_Nm={n: Signal.step(100.0, time_s=1.5) for n in names},
    )
    return engines.simulate(spec, sched, engine=engine, duration_s=3.0, output_dt_s=0.005), names


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
@pytest.mark.parametrize("mu", [0.05, 0.1])
def test_locked_wheels_stop_in_v0_squared_over_2_mu_g(mu, engine):
    """Locked wheels on a flat floor slide at mu g: d = v0^2 / (2 mu g) from the moment they lock (LIMITS.md's known answer;
    the lock-up itself, a few ms while the brake stops the spin, is before it)."""
    tr, names = _estop(mu, engine)
    t, u, X = tr["time_s"], tr["u_mps"], tr["X_m"]
    R = 0.075
    locked = np.all([np.abs(R * tr[f"{n}.omega_radps"]) < 0.01 * np.abs(u) for n in names], axis=0) & (t > 1.5) & (u > 0.05)
    k0 = int(np.flatnonzero(locked)[0])
    stop = int(np.flatnonzero((t > t[k0]) & (u < 1e-6))[0])
    # Sliding: the deceleration is mu g between samples (all the ground force is mu F_z, the loads sum to the weight).
    k1 = k0 + max(1, (stop - k0) // 2)
    decel = (u[k0] - u[k1]) / (t[k1] - t[k0])
    assert decel == pytest.approx(mu * GRAVITY_MPS2, rel=1e-6)
    d = X[-1] - X[k0]
    assert d == pytest.approx(u[k0] ** 2 / (2 * mu * GRAVITY_MPS2), rel=0.005)
    # Stopped, the brakes hold it: no creep from 0.1 s after the stop to the end (0.5 s or more).
    rest = t >= t[stop] + 0.1
    assert t[-1] - t[stop] > 0.5 and np.ptp(X[rest]) < 1e-9 and np.max(np.abs(u[rest])) < 1e-9


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_braked_at_rest_nothing_moves(engine):
    spec = slipping()
    names = [u.name for u in spec.units]
    tr = engines.simulate(spec, Schedule(brake_Nm={n: Signal.constant(100.0) for n in names}), engine=engine, duration_s=0.5)
    for col in ("X_m", "Y_m", "u_mps", "yaw_rad") + tuple(f"{n}.omega_radps" for n in names):
        assert np.all(tr[col] == 0.0), col


def test_pure_rolling_is_the_limit_of_a_stiff_slip():
    """As C_kappa grows (mu large: no saturation), the speed approaches the rolling wheels' run: the gap falls as 1 / C_kappa."""
    base = load_spec(MODELS / "four_ds.toml")
    names = [u.name for u in base.units]
    sched = Schedule(current_A={n: Signal.constant(6.0) for n in names})
    rolling = simulate(replace(base, units=tuple(replace(u, tyre=BrushTyre(mu=5.0)) for u in base.units)), sched, duration_s=0.3)
    gaps = []
    for Ck in (2e3, 2e4, 2e5):
        tr = simulate(slipping(mu=5.0, C_kappa=Ck), sched, duration_s=0.3)
        gaps.append(float(np.max(np.abs(tr["u_mps"] - rolling["u_mps"]))))
    assert gaps[0] > gaps[1] > gaps[2]
    for a, b in zip(gaps, gaps[1:]):
        assert 5.0 < a / b < 20.0, gaps  # 1 / C_kappa: 10x per step


def test_refusals_are_one_line():
    from agv_mj.vehicle.prepared import prepare

    spec = load_spec(MODELS / "four_ds.toml")
    with pytest.raises(SpecError, match=r"inputs.brake_Nm.front_lft: names no wheel unit.*did you mean 'front_left'"):
        prepare(spec).check_schedule(Schedule(brake_Nm={"front_lft": Signal.constant(10.0)}))
    with pytest.raises(EngineError, match="timestep_s = 0.001 s is too long"):
        engines.simulate(
            slipping(), Schedule(brake_Nm={"front_left": Signal.constant(500.0)}), engine="mujoco", mujoco=_mj(timestep_s=1e-3)
        )


# ------------------------------------------------------------------ floor patches


def _on_floor(spec, *patches):
    from agv_mj.formats.forces import Floor, FloorPatch

    return replace(spec, floor=Floor(patches=tuple(FloorPatch(x_m=x, y_m=y, mu=m) for x, y, m in patches)))


def test_numpy_and_compiled_agree_on_a_patched_floor():
    """Random poses put the contact points on and off two patches (split-mu): the twins agree to 1e-12."""
    model = Model(_on_floor(slipping(mu=0.5), ((-1.0, 1.0), (0.0, 1.0), 0.1), ((-1.0, 0.2), (-1.0, 0.0), 0.02)))
    cm = model.compiled
    rng = np.random.default_rng(5)
    hits = set()
    for k in range(60):
        q = rng.normal(size=model.nstate) * np.r_[0.6, 0.6, 1.5, 0, 1.0, 0.3, 0, 0.5, 15 * np.ones(4)]
        steer, cur, brake = rng.uniform(-0.5, 0.5, 4), rng.normal(size=4) * 4, np.abs(rng.normal(size=4)) * 20
        ref = model.rhs(q[None], steer[None], cur[None], None, None, brake[None])[0]
        got = point.rhs(cm, q, steer, cur, None, brake)
        scale = np.maximum(np.abs(ref), 1e-3 * np.max(np.abs(ref)) + 1e-300)
        assert np.all(np.abs(ref - got) <= 1e-12 * scale), k
        hits.update(np.round(model.wheels(q[None], steer[None])["mu"][0], 3).tolist())
    assert hits == {0.5, 0.1, 0.02}  # every floor was under some wheel


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_locked_wheels_on_a_patch_stop_in_its_mu(engine):
    """The e-stop of a dry-floor tyre (mu 0.5) on a wet patch (mu 0.1) that covers the braking zone: v0^2 / (2 mu_patch g)."""
    spec = _on_floor(slipping(mu=0.5, rolling=False), ((0.1, 50.0), (-5.0, 5.0), 0.1))
    names = [u.name for u in spec.units]
    sched = Schedule(
        current_A={n: Signal.step(0.0, time_s=1.5, before=12.0) for n in names}, brake_Nm={n: Signal.step(100.0, time_s=1.5) for n in names}
    )
    tr = engines.simulate(spec, sched, engine=engine, duration_s=3.0, output_dt_s=0.005)
    t, u, X = tr["time_s"], tr["u_mps"], tr["X_m"]
    assert X[t <= 1.5][-1] - 0.39 > 0.1  # the rear wheels too are on the patch when the brakes go on
    locked = np.all([np.abs(0.075 * tr[f"{n}.omega_radps"]) < 0.01 * np.abs(u) for n in names], axis=0) & (t > 1.5) & (u > 0.05)
    k0 = int(np.flatnonzero(locked)[0])
    assert X[-1] - X[k0] == pytest.approx(u[k0] ** 2 / (2 * 0.1 * GRAVITY_MPS2), rel=0.005)


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_split_mu_braking_yaws_to_the_grippy_side_and_mirrors(engine):
    """Braking with the left wheels on a wet strip yaws the vehicle to the right (the dry side brakes harder); the strip on the
    right mirrors the motion (the vehicle is symmetric)."""
    base = load_spec(MODELS / "limits" / "four_ds_slip.toml")
    left = engines.simulate(_on_floor(base, ((0.5, 10.0), (0.0, 5.0), 0.1)), engine=engine)
    right = engines.simulate(_on_floor(base, ((0.5, 10.0), (-5.0, 0.0), 0.1)), engine=engine)
    straight = engines.simulate(base, engine=engine)
    assert left["yaw_rad"][-1] < -0.005 and np.max(np.abs(straight["yaw_rad"])) < 1e-12
    for col in ("yaw_rad", "Y_m", "r_radps", "v_mps"):
        np.testing.assert_allclose(left[col], -right[col], rtol=1e-9, atol=1e-15, err_msg=col)
    np.testing.assert_allclose(left["X_m"], right["X_m"], rtol=1e-12)


def test_floor_problems_are_one_line_each(tmp_path):
    from agv_mj.cli import main

    text = (MODELS / "four_ds.toml").read_text()
    bad = tmp_path / "v.toml"
    bad.write_text(text + "\n[[floor.patches]]\nx_m = [1.0, 0.0]\ny_m = [0.0, 1.0]\nmu = 0.1\n")
    assert main(["simulate", str(bad), "-o", str(tmp_path / "r.csv")]) == 2
    bad.write_text(text + "\n[[floor.patches]]\nx_m = [0.0, 1.0]\ny_m = [0.0, 1.0]\nmu = 0.1\n")
    assert main(["simulate", str(bad), "-o", str(tmp_path / "r.csv")]) == 2
    assert not (tmp_path / "r.csv").exists()


def test_the_sweeps_stop_distance_is_the_travel_after_the_brakes():
    """On a straight e-stop the path from the brake onset equals the straight travel X_end - X(t_brake); no brakes: NaN."""
    from agv_mj.studies.sweep import stop_distance

    tr, names = _estop(0.1)
    sched = Schedule(brake_Nm={n: Signal.step(100.0, time_s=1.5) for n in names})
    k = int(np.flatnonzero(tr["time_s"] >= 1.5)[0])
    assert stop_distance(tr, sched) == pytest.approx(tr["X_m"][-1] - tr["X_m"][k], rel=1e-9)
    assert math.isnan(stop_distance(tr, Schedule())) and math.isnan(stop_distance(tr, None))
    weak = Schedule(current_A={n: Signal.constant(12.0) for n in names}, brake_Nm={n: Signal.step(1.0, time_s=0.5) for n in names})
    still_moving = engines.simulate(slipping(), weak, duration_s=1.0)  # a weak brake against the motors: not a stop
    assert still_moving["u_mps"][-1] > 0.1 and math.isnan(stop_distance(still_moving, weak))


# ------------------------------------------------------------------ anti-lock brakes


def _abs(spec, slip=0.05):
    from agv_mj.formats.forces import Brake

    return replace(spec, units=tuple(replace(u, brake=Brake(abs_slip=slip)) for u in spec.units))


def test_numpy_and_compiled_agree_with_anti_lock_brakes():
    model = Model(_abs(slipping(mu=0.3)))
    cm = model.compiled
    rng = np.random.default_rng(9)
    for k in range(40):
        q = rng.normal(size=model.nstate) * np.r_[1, 1, 1, 0, 1.0, 0.2, 0, 0.3, 13 * np.ones(4)]
        steer, cur, brake = rng.uniform(-0.3, 0.3, 4), np.zeros(4), np.abs(rng.normal(size=4)) * 50
        ref = model.rhs(q[None], steer[None], cur[None], None, None, brake[None])[0]
        got = point.rhs(cm, q, steer, cur, None, brake)
        scale = np.maximum(np.abs(ref), 1e-3 * np.max(np.abs(ref)) + 1e-300)
        assert np.all(np.abs(ref - got) <= 1e-12 * scale), k


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_anti_lock_brakes_hold_the_slip_in_their_band(engine):
    """A straight e-stop with 100 N m demanded (more than the tyres hold) and abs_slip = 0.05: by the law's definition the brake
    releases as |kappa| passes 0.05 and is off at 0.1, so once it has settled the slip stays in [0.05, 0.1] and no wheel locks."""
    tr, names = _estop(0.2, engine, abs_slip=0.05)
    t, u = tr["time_s"], tr["u_mps"]
    braking = (t > 1.6) & (u > 0.1)
    assert braking.sum() > 10
    for n in names:
        kappa = (0.075 * tr[f"{n}.omega_radps"][braking] - u[braking]) / u[braking]  # straight: v_long = u at every wheel
        assert np.all((kappa <= -0.05 + 1e-3) & (kappa >= -0.1 - 1e-3)), (n, kappa.min(), kappa.max())
        assert np.all(tr[f"{n}.omega_radps"][braking] > 0)  # rolling, not locked


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_anti_lock_brakes_keep_the_vehicle_steering(engine):
    """Steering the front pair while braking: locked wheels slide and lose their side force; anti-lock ones keep it, so the
    vehicle turns more (yaw at the stop at least 1.5 times the locked one's)."""
    spec = slipping(mu=0.2, rolling=False)
    names = [u.name for u in spec.units]
    steer = {n: Signal.ramp(-0.3, start_s=1.45, end_s=1.55) for n in ("front_left", "front_right")}
    sched = Schedule(
        current_A={n: Signal.step(0.0, time_s=1.5, before=12.0) for n in names},
        brake_Nm={n: Signal.step(100.0, time_s=1.5) for n in names},
        steer_rad=steer,
    )
    locked = engines.simulate(spec, sched, engine=engine, duration_s=2.5)
    anti = engines.simulate(_abs(spec), sched, engine=engine, duration_s=2.5)
    assert locked["yaw_rad"][-1] < 0 and anti["yaw_rad"][-1] < 1.5 * locked["yaw_rad"][-1]


def test_anti_lock_needs_a_slipping_wheel(tmp_path):
    from agv_mj.cli import main

    text = (
        (MODELS / "four_ds.toml")
        .read_text()
        .replace("cornering_stiffness_N_per_rad = 4000.0\n", "cornering_stiffness_N_per_rad = 4000.0\nbrake = { abs_slip = 0.1 }\n", 1)
    )
    bad = tmp_path / "v.toml"
    bad.write_text(text)
    assert main(["simulate", str(bad), "-o", str(tmp_path / "r.csv")]) == 2
    assert not (tmp_path / "r.csv").exists()
