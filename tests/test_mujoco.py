"""The MuJoCo side: generated geometry, loads, motor, steering, casters, the callback."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from agv_mj.errors import EngineError, SpecError
from agv_mj.formats.options import MujocoOptions
from agv_mj.formats.signals import Schedule, Signal
from agv_mj.formats.vehicle import GRAVITY_MPS2
from agv_mj.mujoco.build import build_spec, check_wheels_touch, compile_model
from agv_mj.mujoco.law import installed
from agv_mj.mujoco.simulator import Simulator, planar_shortcuts
from agv_mj.vehicle import loads
from agv_mj.vehicle.load import load_spec, parse_spec
from helpers import caster, driving, mujoco_run, steered, vehicle

MODELS = sorted((Path(__file__).parent.parent / "models").glob("*.toml"))
FREE = dict(base="free", load="contact")
PY = MujocoOptions(force_law="python")


def site(m, d, name):
    return d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)]


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.stem)
def test_sites_sit_at_the_spec_points(path):
    spec = load_spec(path)
    for base in ("planar", "free"):
        m = compile_model(spec, MujocoOptions(base=base))
        d = mujoco.MjData(m)
        for u in spec.units:
            if u.kind == "caster":
                d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{u.name}_steer")]] = 0.0
        mujoco.mj_forward(m, d)
        for u in spec.units:
            x, y = u.position_m
            np.testing.assert_allclose(site(m, d, f"{u.name}_A"), [x, y, u.joint_a_height_m], atol=1e-9, err_msg=u.name)
            bx, by = u.wheel_centre_xy(0.0)
            np.testing.assert_allclose(site(m, d, f"{u.name}_B"), [bx, by, u.radius_m], atol=1e-9, err_msg=u.name)
            np.testing.assert_allclose(site(m, d, f"{u.name}_C"), [bx, by, 0.0], atol=1e-9, err_msg=u.name)
        assert m.body_subtreemass[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "chassis")] == pytest.approx(spec.body.mass_kg)


def three_wheel():
    return parse_spec(vehicle([caster("front", 0.5, 0.0), driving("rl", -0.3, 0.25), driving("rr", -0.3, -0.25)], load={"model": "static"}))


@pytest.mark.parametrize("make", [three_wheel, lambda: load_spec(MODELS[2])], ids=["three_wheel", "four_ds"])
def test_contact_loads_at_rest_sum_to_weight_and_match_statics(make):
    spec = make()
    assert not loads.is_statically_indeterminate(spec)
    # the 60 kg test vehicle is stiff (see check_step)
    tr = mujoco_run(spec, Schedule(), 0.5, **FREE)
    Fz = np.array([tr[f"{u.name}.F_z_N"][-1] for u in spec.units])
    assert Fz.sum() == pytest.approx(spec.weight_N, rel=1e-3)
    np.testing.assert_allclose(Fz, loads.static_loads(spec), rtol=0.01)


def test_straight_line_matches_closed_form():
    """Same first-order solution as the analytic test (tests/test_analytic.py).

    Tolerance 1 % of u_inf: MuJoCo realises pure rolling by the slip law
    (slip time constant 2 steps) and steps semi-implicitly.
    """
    from test_analytic import straight_vehicle

    spec = straight_vehicle()
    I = 3.0
    K_T, N, J, D, R, I_B = 0.114, 9.9, 0.0025, 0.0228, 0.075, 0.002
    m_eff = 60.0 + 2 * (I_B + J * N**2) / R**2 + 2 * 0.001 / 0.05**2
    c = 2 * D * N**2 / R**2
    F0 = 2 * N * K_T * I / R - 0.02 * 60.0 * GRAVITY_MPS2
    tau, u_inf = m_eff / c, F0 / c
    sched = Schedule(current_A={"left": Signal.constant(I), "right": Signal.constant(I)})
    # Small eps so sat() is the sign of the closed form; a symmetric straight
    # start has no lateral dynamics, so the step-size check is waived.
    tr = mujoco_run(spec, sched, 1.0, v_eps_mps=1e-4, check_step=False, timestep_s=5e-4)
    expected = u_inf * (1 - np.exp(-tr["time_s"] / tau))
    assert np.max(np.abs(tr["u_mps"] - expected)) < 0.01 * u_inf
    # Pure rolling: wheel spin = u / R.
    np.testing.assert_allclose(tr["left.omega_radps"][-1], tr["u_mps"][-1] / R, rtol=1e-3)


def test_commanded_steering_is_tracked():
    spec = load_spec(MODELS[1])  # concic3
    sched = Schedule(steer_rad={"front": Signal.step(0.2, time_s=0.1), "rear": Signal.constant(-0.1)})
    tr = mujoco_run(spec, sched, 0.6)
    assert tr["front.steer_rad"][-1] == pytest.approx(0.2, abs=2e-3)
    assert tr["rear.steer_rad"][-1] == pytest.approx(-0.1, abs=2e-3)


def test_trailing_caster_swings_round_to_the_direction_of_travel():
    units = [
        driving("l", 0.0, 0.25),
        driving("r", 0.0, -0.25),
        caster("c", -0.4, 0.0, trail=0.04, caster={"trail_m": 0.04, "initial_angle_rad": 1.5}),
    ]
    spec = parse_spec(vehicle(units))
    sched = Schedule(current_A={"l": Signal.constant(3.0), "r": Signal.constant(3.0)})
    tr = mujoco_run(spec, sched, 3.0)
    assert tr["c.steer_rad"][0] == pytest.approx(1.5)
    # Travel is straight ahead at the end: the caster trails along the body's x axis.
    assert abs(tr["c.steer_rad"][-1] - np.arctan2(tr["v_mps"][-1], tr["u_mps"][-1])) < 0.02
    assert abs(tr["c.F_lat_N"][-1]) < 0.05 * abs(tr["c.F_lat_N"]).max()


def test_prescribed_loads_are_the_spec_loads():
    spec = load_spec(MODELS[0])  # concic2
    tr = mujoco_run(spec, None, 0.2)
    for u, f in zip(spec.units, loads.static_loads(spec)):
        assert np.all(tr[f"{u.name}.F_z_N"] == f)


def test_contact_loads_follow_the_motion_and_sum_to_weight():
    spec = load_spec(MODELS[1])
    tr = mujoco_run(spec, None, 1.0, **FREE)
    total = sum(tr[f"{u.name}.F_z_N"][1:] for u in spec.units)
    np.testing.assert_allclose(total, spec.weight_N, rtol=0.02)


def test_two_fresh_runs_are_identical():
    spec = load_spec(MODELS[1])
    a = mujoco_run(spec, None, 0.5, **FREE)
    b = mujoco_run(spec, None, 0.5, **FREE)
    for col in a.names:
        assert np.array_equal(a[col], b[col]), col


SHORTCUTS = int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.stem)
def test_the_planar_scenes_skipped_stages_change_no_step(path):
    """The planar scene runs without collision detection, and without constraint assembly where no row can arise
    (:func:`planar_shortcuts`); the same run with both stages back in MuJoCo's step gives the same trace bit for bit. A free
    base keeps both (its wheels touch the floor)."""
    spec = load_spec(path)
    sim = Simulator(spec)
    assert sim.model.opt.disableflags & SHORTCUTS == planar_shortcuts(sim.model)  # both, but for motors with friction loss
    inputs = spec.inputs or Schedule(current_A={u.name: Signal.constant(1.0) for u in spec.units if u.driven})
    fast = sim.run(inputs, 0.3)
    sim.model.opt.disableflags &= ~SHORTCUTS
    full = sim.run(inputs, 0.3)
    assert all(np.array_equal(fast[c], full[c]) for c in fast.names)
    assert not Simulator(spec, options=MujocoOptions(**FREE)).model.opt.disableflags & SHORTCUTS


def test_a_model_with_a_joint_limit_keeps_its_constraint_stage():
    """A limited joint (or friction loss) can produce a constraint row: the planar shortcut then skips collisions only."""
    m = Simulator(load_spec(MODELS[1])).model
    contact = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    assert planar_shortcuts(m) == SHORTCUTS
    m.jnt_limited[-1] = 1
    assert planar_shortcuts(m) == contact
    m.jnt_limited[-1] = 0
    m.dof_frictionloss[-1] = 0.1
    assert planar_shortcuts(m) == contact


def test_callback_is_restored_and_never_double_counted():
    spec = load_spec(MODELS[0])
    sim = Simulator(spec, options=PY)
    other = Simulator(spec, options=PY)
    assert mujoco.get_mjcb_passive() is None
    with installed(sim.law):
        with pytest.raises(EngineError, match="already installed"):
            with installed(sim.law):
                pass
        # A second, unregistered model stepped meanwhile gets no wheel forces.
        d = other.initial_data()
        d.qvel[0] = 1.0
        mujoco.mj_forward(other.model, d)
        assert np.all(d.qfrc_passive[:3] == 0.0)
    assert mujoco.get_mjcb_passive() is None
    # Restored even when the block raises.
    with pytest.raises(RuntimeError):
        with installed(sim.law):
            raise RuntimeError("boom")
    assert mujoco.get_mjcb_passive() is None


def test_foreign_callback_is_not_replaced():
    spec = load_spec(MODELS[0])
    sim = Simulator(spec, options=PY)

    def foreign(m, d):
        pass

    mujoco.set_mjcb_passive(foreign)
    try:
        with pytest.raises(EngineError, match="another mjcb_passive"):
            with installed(sim.law):
                pass
        assert mujoco.get_mjcb_passive() is foreign
    finally:
        mujoco.set_mjcb_passive(None)


def test_contact_load_needs_free_base():
    with pytest.raises(SpecError, match="needs base = 'free'"):
        mujoco_run(load_spec(MODELS[0]), None, 0.1, load="contact")


def test_wheel_that_does_not_reach_the_floor_is_reported():
    spec = load_spec(MODELS[0])
    ms = build_spec(spec)
    ms.body("left_wheel").pos = [0.0, 0.26, 0.09]  # lifted 15 mm
    with pytest.raises(EngineError, match="'left'.*not on the floor"):
        check_wheels_touch(ms.compile(), spec)


def test_inclination_of_90_degrees_is_refused_before_mujoco():
    doc = vehicle(
        [
            steered("f", 0.5, 0.0, steering={"type": "B", "column_length_m": 0.2, "inclination_rad": 1.6}),
            driving("l", -0.2, 0.25),
            driving("r", -0.2, -0.25),
        ]
    )
    with pytest.raises(SpecError, match="inclination_rad"):
        parse_spec(doc)


def test_type_b_column_keeps_true_geometry():
    """The MuJoCo Type B wheel turns about the inclined column; its ground heading is atan(cos(l) tan(delta))."""
    lam = 0.3
    units = [
        steered("f", 0.5, 0.0, steering={"type": "B", "offset_m": 0.02, "column_length_m": 0.2, "inclination_rad": lam}),
        driving("l", -0.2, 0.25),
        driving("r", -0.2, -0.25),
    ]
    spec = parse_spec(vehicle(units))
    tr = mujoco_run(spec, Schedule(steer_rad={"f": Signal.constant(0.4)}), 0.5)
    assert tr["f.steer_rad"][-1] == pytest.approx(np.arctan(np.cos(lam) * np.tan(0.4)), abs=3e-3)


def test_mjcf_loads_in_stock_mujoco(tmp_path):
    from agv_mj.cli import main

    out = tmp_path / "m.xml"
    assert main(["mjcf", str(MODELS[1]), "-o", str(out), "--law", "none"]) == 0
    text = out.read_text()
    assert "agv-mj wheel force law" in text and "plugin" not in text.split("-->")[1]
    m = mujoco.MjModel.from_xml_path(str(out))
    units = [u.name for u in load_spec(MODELS[1]).units]
    brakes = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in range(m.nu) if m.actuator_gear[a, 0] == 0}
    assert brakes == {f"{u}_brake" for u in units} and m.nu == 4 + len(units)  # the drives and steering, and a brake per wheel
    # Steering limits survive the XML round trip in radians.
    j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "front_steer")
    np.testing.assert_allclose(m.jnt_range[j], [-1.5708, 1.5708])


def test_simulate_engine_mujoco_writes_the_same_schema(tmp_path):
    from agv_mj.cli import main
    from agv_mj.formats.trace import Trace

    a, b = tmp_path / "a.csv", tmp_path / "m.csv"
    assert main(["simulate", str(MODELS[0]), "--duration", "0.1", "-o", str(a)]) == 0
    assert main(["simulate", str(MODELS[0]), "--engine", "mujoco", "--duration", "0.1", "-o", str(b)]) == 0
    assert Trace.read(a).names == Trace.read(b).names


def test_too_long_step_for_the_tyre_damping_is_refused():
    from test_analytic import straight_vehicle

    with pytest.raises(EngineError, match="timestep_s = 0.002 s is too long"):
        Simulator(straight_vehicle(), options=MujocoOptions(timestep_s=2e-3))
