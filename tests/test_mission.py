"""Mission figures of a tracking run: energy closes (conservation), duty and loads from the run's own arrays."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agv_mj.cli import main
from agv_mj.control.mission import mission_figures
from agv_mj.control.reference import load_path, reference_of
from agv_mj.control.run import track
from agv_mj.formats.shipped import resolve
from agv_mj.vehicle.load import load_spec
from agv_mj.vehicle.prepared import prepare


def dissipated_J(run, spec) -> float:
    """What rolling resistance and the motors' viscous and static friction took over the run (pure rolling: v = omega R).

    Lateral slip's work is left out: at the slip angles of these runs (< 1e-4 rad) it is below 1e-4 of the total.
    """
    a = prepare(spec).arrays
    T, k = run.time_s[1] - run.time_s[0], len(run.time_s) - 1
    out = 0.0
    for i, u in enumerate(spec.units):
        w, Fz = run.omega[:k, i], run.F_z[:k, i]
        v = np.abs(w) * u.radius_m
        out += np.sum(a.k1[i] * (1 + a.k2[i] * v) * Fz * v) * T
        if u.driven:
            m = u.motor
            out += np.sum(m.viscous_damping_Nms_per_rad * m.gear_ratio**2 * w * w + m.static_friction_Nm * m.gear_ratio * np.abs(w)) * T
    return float(out)


@pytest.mark.parametrize("vehicle,path,speed", [("concic2", "straight", 0.5), ("concic3", "circle_2m", 0.5), ("concic2", "circle_2m", 0.5)])
def test_energy_closes_from_rest_to_rest(vehicle, path, speed):
    """Rest to rest the kinetic energy does not change: what the motors drew, less what they regenerated, is what the losses took (1 %)."""
    spec = load_spec(resolve(vehicle, "models"))
    run = track(spec, reference_of(load_path(resolve(path, "paths")), speed), "analytic")
    assert np.max(np.abs(run.states[-1, 4:8])) < 1e-4  # at rest at the end
    f = mission_figures(run, spec)
    net = f["mechanical_drawn_J"] - f["mechanical_regenerated_J"]
    assert net > 1.0
    assert abs(net - dissipated_J(run, spec)) <= 0.01 * net


def test_figures_follow_the_run_and_the_ratings():
    spec = load_spec(resolve("concic3", "models"))
    run = track(spec, reference_of(load_path(resolve("straight", "paths")), 0.5), "analytic")
    f = mission_figures(run, spec)
    rear = f["motors"]["rear"]
    assert rear["peak_current_A"] == pytest.approx(np.max(np.abs(run.current[:-1, 0])), rel=1e-15)
    assert rear["peak_wheel_torque_Nm"] == pytest.approx(0.114 * 9.9 * rear["peak_current_A"], rel=1e-12)  # K_T N I (Table D.1)
    assert rear["rms_current_over_rated"] is None and rear["electrical_drawn_J"] is None  # the thesis gives no rating, no R_a
    assert f["distance_m"] == pytest.approx(2.0, abs=1e-3)
    assert f["mechanical_drawn_per_metre_J_per_m"] == pytest.approx(f["mechanical_drawn_J"] / f["distance_m"])
    # Equal loads on a straight run with static loads: each wheel carries W/4 throughout.
    w4 = spec.weight_N / 4
    for load in f["wheel_loads"].values():
        assert load["min_normal_load_N"] == pytest.approx(w4) and load["max_normal_load_N"] == pytest.approx(w4)


def test_electrical_energy_with_motor_data(tmp_path):
    """With R_a and k_e the electrical input is the mechanical power plus the copper loss (k_e = K_T in SI)."""
    from dataclasses import replace

    spec = load_spec(resolve("concic2", "models"))
    units = [
        u
        if not u.driven
        else replace(
            u, motor=replace(u.motor, resistance_ohm=0.5, back_emf_Vs_per_rad=u.motor.torque_constant_Nm_per_A, rated_current_A=2.0)
        )
        for u in spec.units
    ]
    spec = spec.with_units(units)
    run = track(spec, reference_of(load_path(resolve("straight", "paths")), 0.5), "analytic")
    f = mission_figures(run, spec)
    for m in f["motors"].values():
        assert m["electrical_drawn_J"] - m["electrical_regenerated_J"] == pytest.approx(
            m["mechanical_drawn_J"] - m["mechanical_regenerated_J"] + m["copper_loss_J"], rel=1e-9
        )
        assert m["rms_current_over_rated"] == pytest.approx(m["rms_current_A"] / 2.0)


def test_track_json_reports_the_mission(tmp_path, capsys):
    out = tmp_path / "t.json"
    assert main(["track", "concic2", "straight", "--speed", "0.5", "--engine", "both", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    for e in ("analytic", "mujoco"):
        m = d["engines"][e]["mission"]
        assert m["mechanical_drawn_J"] > 0 and set(m["motors"]) == {"left", "right"} and m["friction_use"] is None


def test_friction_use_of_a_brush_tyred_run_is_the_numpy_laws():
    """The largest friction use per wheel, recomputed here with the numpy reference's law at the run's states and held inputs."""
    from dataclasses import replace

    from agv_mj.analytic.model import Model
    from agv_mj.control.mission import mission_figures
    from agv_mj.formats.forces import BrushTyre

    spec = load_spec(resolve("concic3", "models"))
    spec = replace(spec, units=tuple(replace(u, tyre=BrushTyre(mu=0.3)) for u in spec.units))
    run = track(spec, reference_of(load_path(resolve("lane_change", "paths")), 0.5), "analytic")
    fig = mission_figures(run, spec)["friction_use"]
    model = Model(spec)
    zero = np.zeros((1, model.n))  # every sample at once, under the inputs held into it (none at the start)
    steer, current = np.vstack([zero, run.steer[:-1]]), np.vstack([zero, run.current[:-1]])
    _, _, fo, F_z = model.evaluate(run.states, steer, current)
    for i, u in enumerate(spec.units):
        use = float(np.max(np.hypot(fo["F_n"][:, i], fo["F_ground_long"][:, i]) / (0.3 * F_z[:, i])))
        assert fig[u.name]["max_friction_use"] == pytest.approx(use, rel=1e-9), u.name
    assert 0 < max(f["max_friction_use"] for f in fig.values()) < 1  # a lane change at 0.5 m/s asks a fraction of mu = 0.3
    linear = track(load_spec(resolve("concic3", "models")), reference_of(load_path(resolve("straight", "paths")), 0.5), "analytic")
    assert mission_figures(linear, load_spec(resolve("concic3", "models")))["friction_use"] is None
