"""The native wheel-law plugin against the Python reference callback (twin tests)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from agv_mj.analytic.run import simulate_batch as analytic_batch
from agv_mj.formats.options import MujocoOptions
from agv_mj.mujoco import plugin
from agv_mj.mujoco.batch import simulate_batch as mujoco_batch
from agv_mj.mujoco.build import add_wheel_law_plugin, build_spec
from agv_mj.mujoco.law import law_parameters
from agv_mj.mujoco.simulator import Simulator
from agv_mj.studies import sweep as sweeps
from agv_mj.vehicle.load import load_spec
from helpers import analytic_run, mujoco_run

MODELS = Path(__file__).parent.parent / "models"
CASES = [
    ("concic2", MujocoOptions()),  # casters swinging, Coulomb side friction
    ("concic3", MujocoOptions(base="free", load="contact")),  # contact loads cached after the solver
    ("four_ds", MujocoOptions()),  # Type A offsets, steering servos
]


@pytest.mark.parametrize("name,opts", CASES, ids=[c[0] for c in CASES])
def test_plugin_equals_python_reference_at_every_step(name, opts):
    spec = load_spec(MODELS / f"{name}.toml")
    sp = Simulator(spec, options=replace(opts, force_law="plugin"))
    sy = Simulator(spec, options=replace(opts, force_law="python"))
    dp, dy = sp.initial_data(), sy.initial_data()
    with sy.stepping():
        for step in range(3000):
            sp.set_inputs(dp, spec.inputs, dp.time)
            sy.set_inputs(dy, spec.inputs, dy.time)
            sp.step(dp)
            sy.step(dy)
            err = max(np.max(np.abs(dp.qpos - dy.qpos)), np.max(np.abs(dp.qvel - dy.qvel)))
            assert err <= 1e-12, f"step {step}: max |plugin - python| = {err:.3g}"
    if opts.load == "contact":
        np.testing.assert_array_equal(dp.plugin_state, sy.law.F_z)
        assert abs(dp.plugin_state.sum() - spec.weight_N) < 0.05 * spec.weight_N


def _run(sim, spec, steps=1500):
    d = sim.initial_data()
    for _ in range(steps):
        sim.set_inputs(d, spec.inputs, d.time)
        sim.step(d)
    return d


def test_two_fresh_runs_are_bitwise_equal():
    spec = load_spec(MODELS / "concic3.toml")
    opts = MujocoOptions(base="free", load="contact")
    a = _run(Simulator(spec, options=opts), spec)
    b = _run(Simulator(spec, options=opts), spec)
    assert np.array_equal(a.qpos, b.qpos) and np.array_equal(a.qvel, b.qvel) and np.array_equal(a.plugin_state, b.plugin_state)


def test_copy_and_reset_carry_the_plugin_state():
    spec = load_spec(MODELS / "concic3.toml")
    sim = Simulator(spec, options=MujocoOptions(base="free", load="contact"))
    d = _run(sim, spec, 500)
    c = mujoco.MjData(sim.model)
    mujoco.mj_copyData(c, sim.model, d)
    assert np.array_equal(c.plugin_state, d.plugin_state)
    for _ in range(500):
        for x in (d, c):
            sim.set_inputs(x, spec.inputs, x.time)
            sim.step(x)
    assert np.array_equal(c.qpos, d.qpos) and np.array_equal(c.plugin_state, d.plugin_state)
    mujoco.mj_resetData(sim.model, d)
    np.testing.assert_array_equal(d.plugin_state, sim.law.F_static)


def test_rollout_two_threads_equals_sequential_stepping():
    spec = load_spec(MODELS / "concic3.toml")
    sim = Simulator(spec)
    m = sim.model
    d0 = sim.initial_data()
    sk = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.zeros(mujoco.mj_stateSize(m, sk))
    mujoco.mj_getState(m, d0, x0, sk)
    nstep, nbatch = 400, 4
    rng = np.random.default_rng(0)
    ctrl = np.zeros((nbatch, nstep, m.nu))
    ctrl[:, :, :] = rng.uniform(0.5, 4.0, size=(nbatch, 1, m.nu))  # currents and steering per variant
    ctrl[:, :, 1::2] *= 0.02
    states, _ = rollout.rollout(m, [mujoco.MjData(m) for _ in range(2)], np.tile(x0, (nbatch, 1)), ctrl)
    for b in range(nbatch):
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, x0, sk)
        for k in range(nstep):
            d.ctrl[:] = ctrl[b, k]
            mujoco.mj_step(m, d)
            x = np.zeros_like(x0)
            mujoco.mj_getState(m, d, x, sk)
            assert np.array_equal(x, states[b, k]), f"variant {b}, step {k}"


def test_sweep_batch_equals_individual_runs(tmp_path):
    sw_file = tmp_path / "sw.toml"
    sw_file.write_text(
        f"""[sweep]
model = "{(MODELS / 'concic3.toml').as_posix()}"
duration_s = 0.3
[grid]
"inputs.current_A.front.after" = [2.0, 4.0]
"units.front.cornering_stiffness_N_per_rad" = [3000.0, 5000.0]
"""
    )
    sw = sweeps.load_sweep(sw_file)
    assert len(sw.variants) == 4
    mb = mujoco_batch(sw.specs, [s.inputs for s in sw.specs], 0.3, threads=2)
    ab = analytic_batch(sw.specs, [s.inputs for s in sw.specs], 0.3)
    for spec, m_tr, a_tr in zip(sw.specs, mb, ab):
        ref = mujoco_run(spec, None, 0.3)
        for col in ref.names:
            assert np.array_equal(ref[col], m_tr[col]), col
        aref = analytic_run(spec, None, 0.3)
        np.testing.assert_allclose(a_tr["u_mps"], aref["u_mps"], rtol=0, atol=1e-12)
    rows = sweeps.run_sweep(sw, threads=2)
    out = sweeps.write_table(rows, tmp_path / "r.csv")
    lines = out.read_text().splitlines()
    assert len(lines) == 1 + 8 and "final_X_m" in lines[0]


def test_analytic_batch_of_inputs_matches_single_runs():
    from agv_mj.formats.signals import Schedule, Signal

    spec = load_spec(MODELS / "concic2.toml")
    scheds = [Schedule(current_A={"left": Signal.constant(i), "right": Signal.constant(1.0)}) for i in (0.8, 1.2, 1.6)]
    trs = analytic_batch([spec] * 3, scheds, 0.3)
    for s, tr in zip(scheds, trs):
        ref = analytic_run(spec, s, 0.3)
        np.testing.assert_allclose(tr["yaw_rad"], ref["yaw_rad"], rtol=0, atol=1e-12)


def _spec_with(config_edit):
    spec = load_spec(MODELS / "concic2.toml")
    ms = build_spec(spec)
    add_wheel_law_plugin(ms, spec, law_parameters(spec, 5e-4), load="prescribed", v_eps_mps=0.05)
    cfg = dict(ms.plugins[0].config)
    config_edit(cfg)
    ms.plugins[0].config = cfg
    return ms


@pytest.mark.parametrize(
    "edit,expect",
    [
        (lambda c: c.update(radius="0.075 abc 0.06 0.06"), "attribute 'radius'"),
        (lambda c: c.update(radius="0.075 -0.075 0.06 0.06"), "values must be > 0"),
        (lambda c: c.update(cornering="1 2 3"), "'cornering' has 3 values but 'wheels' names 4"),
        (lambda c: c.update(wheels="left_wheel nope_wheel rear_caster_wheel front_caster_wheel"), "no body named 'nope_wheel'"),
        (lambda c: c.update(load="contactt"), "valid choices: prescribed, contact"),
        (lambda c: c.pop("c_slip"), "attribute 'c_slip' is missing"),
        (lambda c: c.update(bogus="1"), "unrecognized attribute 'plugin:bogus'"),
        (lambda c: c.update(v_eps="nan"), "attribute 'v_eps'"),
    ],
)
def test_bad_attribute_fails_the_load_naming_it(edit, expect):
    ms = _spec_with(edit)
    with pytest.raises(ValueError, match=expect.replace("(", r"\(").replace(")", r"\)")):
        m = ms.compile()
        mujoco.MjData(m)


def test_plugin_is_loaded_once():
    first = plugin.load()
    assert plugin.registered()
    assert plugin.load() == first  # a second call loads nothing (re-registering is fatal in MuJoCo)


def test_mjcf_with_plugin_loads_and_steps_like_the_simulator(tmp_path):
    from agv_mj.cli import main

    out = tmp_path / "m.xml"
    assert main(["mjcf", str(MODELS / "concic2.toml"), "-o", str(out)]) == 0
    text = out.read_text()
    assert "agv_mj.wheel_law" in text and "mj_loadPluginLibrary" in text
    m = mujoco.MjModel.from_xml_path(str(out))  # the plugin is registered in this process
    spec = load_spec(MODELS / "concic2.toml")
    sim = Simulator(spec)
    d1, d2 = mujoco.MjData(m), mujoco.MjData(sim.model)
    for _ in range(200):
        d1.ctrl[:] = d2.ctrl[:] = [1.6, 1.36]
        mujoco.mj_step(m, d1)
        mujoco.mj_step(sim.model, d2)
    # MJCF rounds numbers to 6 significant digits, so the runs agree closely, not bitwise.
    np.testing.assert_allclose(d1.qpos, d2.qpos, rtol=0, atol=1e-5)
