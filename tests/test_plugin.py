"""The native wheel-law plugin against the Python reference callback (twin tests)."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from agv_mj.analytic.run import simulate_batch as analytic_batch
from agv_mj.compare.case import load_case
from agv_mj.errors import EngineError
from agv_mj.formats.forces import BrushTyre, MagicFormulaTyre
from agv_mj.formats.options import ModelOptions, MujocoOptions
from agv_mj.formats.signals import Signal, Step
from agv_mj.mujoco import plugin
from agv_mj.mujoco.batch import simulate_batch as mujoco_batch
from agv_mj.mujoco.build import add_wheel_law_plugin, build_spec
from agv_mj.mujoco.runner import Sampling, captured_warnings, run_compiled
from agv_mj.mujoco.simulator import Simulator
from agv_mj.studies import sweep as sweeps
from agv_mj.vehicle.load import load_spec
from agv_mj.vehicle.prepared import prepare
from helpers import analytic_run, mujoco_run

MODELS = Path(__file__).parent.parent / "models"
CASES = [
    ("concic2", MujocoOptions(), ModelOptions()),  # casters swinging, Coulomb side friction
    ("concic3", MujocoOptions(base="free", load="contact"), ModelOptions()),  # contact loads cached after the solver, ideal steering
    ("four_ds", MujocoOptions(), ModelOptions(steering="servo", regularisation="smooth")),  # Type A offsets, steering servos
    # Type B columns steered from 0.1 s: cambered wheels (rim contact, the couple about n), contact loads
    ("four_ds_type_b", MujocoOptions(base="free", load="contact"), ModelOptions(type_b="exact")),
    ("four_ds_brush", MujocoOptions(), ModelOptions()),  # brush tyres on a low-mu floor: the side forces partly saturated
    ("concic3_magic", MujocoOptions(), ModelOptions()),  # Magic Formula tyres, steered
    # brush tyres with longitudinal slip, driven and then braked at 0.1 s until the wheels lock; contact loads
    ("four_ds_slip", MujocoOptions(base="free", load="contact", timestep_s=1e-4), ModelOptions()),  # a step for the brakes
    # the same with Magic Formula tyres under combined slip on a patched floor: the left wheels on a wet strip (mu 0.02), the
    # right rear on a patch of 0.3, the right front on its own 0.1
    ("four_ds_split_mu", MujocoOptions(timestep_s=1e-4), ModelOptions()),
    ("four_ds_abs", MujocoOptions(timestep_s=6.25e-5), ModelOptions()),  # four_ds_slip with anti-lock brakes (abs_slip 0.05)
]


EARLY_S = 0.1  # every case's input steps at or before 0.1 s: the runs below step well past them in a fraction of a second


def _early(inputs):
    """The inputs with every later step moved to EARLY_S (the shipped models steer at 0.5 or 1 s)."""

    def moved(signals):
        return {k: replace(s, time_s=EARLY_S) if isinstance(s, Step) and s.time_s > EARLY_S else s for k, s in signals.items()}

    return replace(inputs, current_A=moved(inputs.current_A), steer_rad=moved(inputs.steer_rad), brake_Nm=moved(inputs.brake_Nm))


def _spec(name):
    """The case's vehicle with its input steps by EARLY_S (:func:`_early`)."""
    spec = _case_spec(name)
    return replace(spec, inputs=_early(spec.inputs))


def _case_spec(name):
    """A shipped model, or the Type B case's vehicle with its front pair steered 0.3 rad from 0.1 s."""
    if name == "concic3_magic":
        spec = load_spec(MODELS / "concic3.toml")
        return replace(spec, units=tuple(replace(u, tyre=MagicFormulaTyre(mu=0.05)) for u in spec.units))
    if name == "four_ds_brush":
        spec = load_spec(MODELS / "four_ds.toml")
        return replace(spec, units=tuple(replace(u, tyre=BrushTyre(mu=0.05)) for u in spec.units))
    if name == "four_ds_abs":
        from agv_mj.formats.forces import Brake

        spec = _case_spec("four_ds_slip")
        return replace(spec, units=tuple(replace(u, brake=Brake(abs_slip=0.05)) for u in spec.units))
    if name == "four_ds_split_mu":
        from agv_mj.formats.forces import Floor, FloorPatch

        spec = _case_spec("four_ds_slip")
        tyres = {
            "front": MagicFormulaTyre(mu=0.1, slip_stiffness_N=5000.0, curvature_Ex=0.3),
            "rear": MagicFormulaTyre(mu=0.1, slip_stiffness_N=5000.0),
        }
        spec = replace(spec, units=tuple(replace(u, tyre=tyres[u.name.split("_")[0]]) for u in spec.units))  # (rear: E_x 0)
        patches = (FloorPatch(x_m=(-1.0, 9.0), y_m=(0.0, 2.0), mu=0.02), FloorPatch(x_m=(-1.0, 0.1), y_m=(-2.0, 0.0), mu=0.3))
        return replace(spec, floor=Floor(patches=patches))
    if name == "four_ds_slip":
        spec = load_spec(MODELS / "four_ds.toml")
        units = tuple(replace(u, tyre=BrushTyre(mu=0.1, slip_stiffness_N=5000.0)) for u in spec.units)
        names = [u.name for u in units]
        inputs = replace(
            spec.inputs,
            current_A={n: Signal.step(0.0, time_s=0.1, before=12.0) for n in names},
            brake_Nm={n: Signal.step(100.0, time_s=0.1) for n in names},
            steer_rad={"front_left": Signal.step(0.05, time_s=0.05), "front_right": Signal.step(0.05, time_s=0.05)},
        )
        return replace(spec, units=units, inputs=inputs)
    if name != "four_ds_type_b":
        return load_spec(MODELS / f"{name}.toml")
    spec = load_case(MODELS.parent / "compare" / "four_ds_type_b.toml").spec
    steer = {u: Signal.step(0.3, time_s=0.1) for u in ("front_left", "front_right")}
    return replace(spec, inputs=replace(spec.inputs, current_A={u.name: Signal.constant(2.0) for u in spec.units}, steer_rad=steer))


def _inputs(sim, spec, steps):
    c = sim.controls(spec.inputs, np.arange(steps + 1) * sim.model.opt.timestep)
    return c.ctrl, c.ideal


# Past every case's input steps and the regularisation's blend (v_eps); the braked cases stop by 0.21 s and then stand braked.
PER_STEP_S = {"four_ds_slip": 0.25, "four_ds_split_mu": 0.25, "four_ds_abs": 0.25}


@pytest.mark.parametrize("name,opts,model", CASES, ids=[c[0] for c in CASES])
def test_plugin_equals_python_reference_at_every_step(name, opts, model):
    spec = _spec(name)
    sp = Simulator(prepare(spec, model), options=replace(opts, force_law="plugin"))
    sy = Simulator(prepare(spec, model), options=replace(opts, force_law="python"))
    dp, dy = sp.initial_data(), sy.initial_data()
    steps = int(round(PER_STEP_S.get(name, 0.4) / sp.model.opt.timestep))
    ctrl, ideal = _inputs(sp, spec, steps)
    speed = 0.0
    with sy.stepping():
        for step in range(steps):
            for sim, d in ((sp, dp), (sy, dy)):
                d.ctrl[:] = ctrl[step]
                sim.forks.set(sim.model, ideal[step])
                sim.step(d)
            assert np.array_equal(dp.qpos, dy.qpos) and np.array_equal(dp.qvel, dy.qvel), (
                f"step {step}: max |plugin - python| = {np.max(np.abs(dp.qvel - dy.qvel)):.3g}"
            )
            speed = max(speed, float(np.hypot(dp.qvel[0], dp.qvel[1])))
    assert speed > model.v_eps_mps  # past the regularisation's blend: the law's working-speed branches ran too
    if opts.load == "contact":
        np.testing.assert_array_equal(dp.plugin_state, sy.law.F_z)
        assert abs(dp.plugin_state.sum() - spec.weight_N) < 0.05 * spec.weight_N


def _rollout_run(sim, schedule, duration_s, output_dt_s=0.01):
    """``sim.run`` in ``mujoco.rollout`` chunks (the C loop's twin)."""
    dt = sim.model.opt.timestep
    sampling = Sampling(dt=dt, n_out=int(round(duration_s / output_dt_s)), per_out=max(1, int(round(output_dt_s / dt))))
    controls = sim.controls(schedule, np.arange(sampling.steps + 1) * dt)
    with captured_warnings():
        return run_compiled(sim.model, sim.initial_data(), controls, sampling, sim.readout, sim.forks, native=False)


# The whole-run Python law beside them: the cases with contact loads (the trace's loads from its cache, not the plugin state);
# every case's law is held to the plugin's at each step above.
WHOLE_RUN_PYTHON_LAW = ("concic3", "four_ds_slip")


@pytest.mark.parametrize("name,opts,model", CASES, ids=[c[0] for c in CASES])
def test_compiled_run_equals_the_per_step_reference(name, opts, model):
    """The whole run in the C loop gives the trace of the per-step Python loop and of mujoco.rollout chunks bit for bit (and so does
    the Python law)."""
    spec = _spec(name)
    sim = Simulator(prepare(spec, model), options=opts)
    # Past every case's input steps (by EARLY_S): chunks end there and every 2000 steps; the braked cases (steps of 0.1 ms and
    # less) over 0.5 s: 5000 steps or more, three chunks and more.
    duration = 0.5 if name in ("four_ds_slip", "four_ds_split_mu", "four_ds_abs") else 0.3
    fast = sim.run(spec.inputs, duration)
    ref = sim.run(spec.inputs, duration, reference=True)
    chunks = _rollout_run(sim, spec.inputs, duration)
    for col in ref.names:
        for twin in (ref, chunks):
            assert np.array_equal(fast[col], twin[col]), col
    if name in WHOLE_RUN_PYTHON_LAW:  # a braked case to its stop (0.21 s), not over the whole 0.5 s
        short = PER_STEP_S.get(name, duration)
        fast = fast if short == duration else sim.run(spec.inputs, short)
        law = Simulator(prepare(spec, model), options=replace(opts, force_law="python")).run(spec.inputs, short)
        for col in ref.names:
            assert np.array_equal(fast[col], law[col]), col


def test_the_c_loop_is_the_rollout_chunks_when_the_steering_moves_every_step():
    """A steering ramp turns the forks at every step (a rollout chunk per step): the C loop's trace is the chunks' bit for bit; an
    instability stops both with MuJoCo's warning, the C loop at the step it happened (not later than the chunk's end)."""
    spec = load_spec(MODELS / "four_ds.toml")
    ramp = Signal.ramp(0.3, start_s=0.05, end_s=0.25)
    spec = replace(spec, inputs=replace(spec.inputs, steer_rad={"front_left": ramp, "front_right": ramp}))
    sim = Simulator(prepare(spec), options=MujocoOptions())
    fast, chunks = sim.run(spec.inputs, 0.3), _rollout_run(sim, spec.inputs, 0.3)
    assert np.ptp(fast["front_left.steer_rad"]) > 0.29
    for col in fast.names:
        assert np.array_equal(fast[col], chunks[col]), col
    unstable = Simulator(prepare(spec), options=MujocoOptions(tau_slip_s=1e-6, check_step=False))
    times = []
    for run in (lambda: unstable.run(spec.inputs, 0.3), lambda: _rollout_run(unstable, spec.inputs, 0.3)):
        with pytest.raises(EngineError, match="MuJoCo stopped the run before t = ") as err:
            run()
        times.append(float(re.search(r"before t = ([0-9.e+-]+) s", str(err.value)).group(1)))
    assert 0 < times[0] <= times[1]


def _mujoco_clock():
    """MuJoCo's global ``mjcb_time`` (the profiler timers' clock) as a pointer value, read from libmujoco."""
    import ctypes
    import os

    lib = ctypes.CDLL(os.path.join(os.path.dirname(mujoco.__file__), f"libmujoco.so.{mujoco.__version__}"))
    return ctypes.c_void_p.in_dll(lib, "mjcb_time")


def test_the_c_loops_step_without_mujocos_timers_and_put_its_clock_back():
    """The bindings' clock makes every timed stage of a step read the time; the C loops (and Simulator.advance) clear it while they
    step (the timers count the steps and add no duration) and put it back after, also when runs on several threads overlap
    (native/quiet_timers.c)."""
    from concurrent.futures import ThreadPoolExecutor

    from agv_mj.control.reference import load_path, reference_of
    from agv_mj.control.run import track

    clock = _mujoco_clock()
    before = clock.value
    assert before  # the Python bindings' clock: what there is to turn off
    spec = load_spec(MODELS / "four_ds.toml")
    sim = Simulator(prepare(spec), options=MujocoOptions())
    d = sim.initial_data()
    dt = sim.model.opt.timestep
    sampling = Sampling(dt=dt, n_out=10, per_out=20)
    with captured_warnings():
        run_compiled(sim.model, d, sim.controls(spec.inputs, np.arange(sampling.steps + 1) * dt), sampling, sim.readout, sim.forks)
    timer = d.timer[int(mujoco.mjtTimer.mjTIMER_STEP)]
    assert timer.number == sampling.steps and timer.duration == 0.0
    assert clock.value == before
    mujoco.mj_step(sim.model, d)
    timed = d.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].duration
    assert timed > 0.0  # timed again outside the loop
    sim.advance(d, 50, 1.0)  # the Python loops' stretch of steps (the tracker's twin, the Gymnasium environment)
    assert d.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].number == sampling.steps + 51
    assert d.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].duration == timed and clock.value == before
    sims = [Simulator(prepare(spec), options=MujocoOptions()) for _ in range(4)]
    with ThreadPoolExecutor(max_workers=4) as pool:
        list(pool.map(lambda s: s.run(spec.inputs, 0.5), sims))
    assert clock.value == before
    track(spec, reference_of(load_path(MODELS.parent / "paths" / "straight.toml"), 0.5), "mujoco", loop="compiled")
    assert clock.value == before


def _run(sim, spec, steps=1500):
    d = sim.initial_data()
    ctrl, ideal = _inputs(sim, spec, steps)
    for k in range(steps):
        d.ctrl[:] = ctrl[k]
        sim.forks.set(sim.model, ideal[k])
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
    ctrl, ideal = _inputs(sim, spec, 1000)
    for k in range(500, 1000):
        for x in (d, c):
            x.ctrl[:] = ctrl[k]
            sim.forks.set(sim.model, ideal[k])
            sim.step(x)
    assert np.array_equal(c.qpos, d.qpos) and np.array_equal(c.plugin_state, d.plugin_state)
    mujoco.mj_resetData(sim.model, d)
    np.testing.assert_array_equal(d.plugin_state, sim.constants.F_static)


def test_rollout_two_threads_equals_sequential_stepping():
    spec = load_spec(MODELS / "concic3.toml")
    sim = Simulator(prepare(spec, ModelOptions(steering="servo")))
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
model = "{(MODELS / "concic3.toml").as_posix()}"
duration_s = 0.3
[grid]
"inputs.current_A.front.after" = [2.0, 4.0]
"units.front.cornering_stiffness_N_per_rad" = [3000.0, 5000.0]
"""
    )
    design = sweeps.load_design(sw_file)
    assert design.n == 4
    specs = [design.build(design.variant(i))[0] for i in range(design.n)]
    mb = mujoco_batch(specs, [s.inputs for s in specs], 0.3, workers=2)
    ab = analytic_batch(specs, [s.inputs for s in specs], 0.3)
    for spec, m_tr, a_tr in zip(specs, mb, ab):
        ref = mujoco_run(spec, None, 0.3)
        for col in ref.names:
            assert np.array_equal(ref[col], m_tr[col]), col
        aref = analytic_run(spec, None, 0.3)
        np.testing.assert_allclose(a_tr["u_mps"], aref["u_mps"], rtol=0, atol=1e-12)
    # A task's rows are those runs' summaries, engine by engine.
    rows = sweeps.run_task(design, 0, design.n, threads=2)
    assert len(rows) == 8
    for r in rows:
        tr = (mb if r["engine"] == "mujoco" else ab)[r["variant"]]
        assert r["final_X_m"] == float(tr["X_m"][-1]) and r["status"] == "ok"


def test_analytic_batch_of_inputs_matches_single_runs():
    from agv_mj.formats.signals import Schedule, Signal

    spec = load_spec(MODELS / "concic2.toml")
    scheds = [Schedule(current_A={"left": Signal.constant(i), "right": Signal.constant(1.0)}) for i in (0.8, 1.2, 1.6)]
    trs = analytic_batch([spec] * 3, scheds, 0.3)
    for s, tr in zip(scheds, trs):
        ref = analytic_run(spec, s, 0.3)
        np.testing.assert_allclose(tr["yaw_rad"], ref["yaw_rad"], rtol=0, atol=1e-12)


def _spec_with(config_edit, instance=0):
    spec = load_spec(MODELS / "concic2.toml")
    ms = build_spec(spec)
    add_wheel_law_plugin(ms, spec, MujocoOptions(timestep_s=5e-4))
    cfg = dict(ms.plugins[instance].config)
    config_edit(cfg)
    ms.plugins[instance].config = cfg  # (reading body.plugin.config segfaults: spec.plugins[i])
    return ms


@pytest.mark.parametrize(
    "edit,expect",
    [
        (lambda c: c.update(cornering="abc"), "attribute 'cornering' = \"abc\": value 1 is not a finite number"),
        (lambda c: c.update(cornering="4000 4000 -4000 0"), "attribute 'cornering' = -4000 must be >= 0"),
        (lambda c: c.update(cornering="4000 4000 0"), "attribute 'cornering' has 3 numbers but the instance is on 4 wheel bodies"),
        (
            lambda c: c.update(k1=" ".join(["0.007"] * 60)),
            "attribute 'k1' has 60 numbers but the instance is on 4 wheel bodies",
        ),  # never written past the wheels
        (lambda c: c.update(tau_slip="0"), "attribute 'tau_slip' = 0 must be > 0"),
        (lambda c: c.update(mu="0 0 -0.5 0"), "attribute 'mu' = -0.5 must be >= 0"),
        (lambda c: c.update(v_eps="1e-300"), "attribute 'v_eps' = 1e-300 must be >= 1e-09"),
        (lambda c: c.update(v_eps="nan"), "attribute 'v_eps' = \"nan\" is not a finite number"),
        (lambda c: c.update(v_eps=" ".join(["0.05"] * 60)), "attribute 'v_eps' = \"0.05 0.05"),  # once a stack overflow
        (lambda c: c.update(load="contactt"), "valid choices: prescribed, contact"),
        (lambda c: c.update(regularisation="sqrt"), "valid choices: compact, smooth"),
        (lambda c: c.pop("tau_slip"), "attribute 'tau_slip' is missing"),
        (lambda c: c.update(fz=""), "attribute 'fz' is missing or empty"),
        (lambda c: c.update(bogus="1"), "unrecognized attribute 'plugin:bogus'"),
        (lambda c: c.update(mf_x="1.65 0"), "attribute 'mf_x' has 2 numbers; give 10 per wheel body (4 bodies)"),
        (lambda c: c.update(mf_x=" ".join(["1"] * 39) + " inf"), "attribute 'mf_x': value 40 is not a finite number"),
        (  # a Magic Formula tyre with slip needs its longitudinal coefficients
            lambda c: c.update(mu="0.1 0.1 0.1 0.1", mf_c="1.3 1.3 1.3 1.3", c_kappa="5000 5000 5000 5000", mf_x=""),
            "wheel body 1 has a Magic Formula tyre with slip (mf_c, c_kappa > 0) but attribute 'mf_x' gives it C_x = 0",
        ),
    ],
)
def test_bad_attribute_fails_the_load_naming_it(edit, expect):
    ms = _spec_with(edit)
    with pytest.raises(ValueError, match=re.escape(expect)):
        m = ms.compile()
        mujoco.MjData(m)


def test_instance_on_the_world_or_on_a_body_that_is_no_wheel_is_refused():
    ms = _spec_with(lambda c: None)
    ms.worldbody.plugin.name = "wheel_law"
    ms.worldbody.plugin.active = True
    with pytest.raises(ValueError, match="instance 0 is on the world body"):
        mujoco.MjData(ms.compile())
    ms = _spec_with(lambda c: None)
    ms.body("chassis").plugin.name = "wheel_law"  # not a wheel: no spin hinge
    ms.body("chassis").plugin.active = True
    with pytest.raises(ValueError, match="needs exactly one hinge joint, its spin axle"):
        mujoco.MjData(ms.compile())
    ms = _spec_with(lambda c: None)
    ms.body("left_wheel").plugin.active = False  # three wheel bodies, four loads
    ms.body("left_wheel").plugin.name = ""
    with pytest.raises(ValueError, match="instance 0 is on 3 wheel bodies but attribute 'fz' has 4 numbers"):
        mujoco.MjData(ms.compile())


def test_radius_and_spin_inertia_are_read_from_the_model():
    spec = load_spec(MODELS / "concic2.toml")
    ms = build_spec(spec)
    add_wheel_law_plugin(ms, spec, MujocoOptions(timestep_s=5e-4))
    ms.geom("left_collision").size = [0.1, 0, 0]  # a wheel made larger in the model: the law follows it
    m = ms.compile()
    from agv_mj.mujoco.law import WheelLaw

    law = WheelLaw(spec, m)
    assert law.R[0] == 0.1 and law.R[1] == spec.units[1].radius_m
    arm = spec.units[0].motor.rotor_inertia_kgm2 * spec.units[0].motor.gear_ratio ** 2
    assert law.c_slip[0] == pytest.approx((spec.units[0].spin_inertia_kgm2 + arm) / 0.1**2 / 1e-3)


def test_plugin_is_loaded_once():
    first = plugin.load()
    assert plugin.registered()
    assert plugin.load() == first  # a second call loads nothing (re-registering is fatal in MuJoCo)


@pytest.mark.parametrize("name,opts", [("concic2", {}), ("six_wheel_agv", {}), ("four_ds", {"base": "free", "load": "contact"})])
def test_exported_scene_is_the_engine_model_bit_for_bit(tmp_path, name, opts):
    """agv-mj mjcf writes the vehicle and scene.xml; loaded by plain MuJoCo they step exactly as the engine's in-memory model."""
    from agv_mj.cli import main
    from agv_mj.formats.options import ModelOptions, MujocoOptions

    out = tmp_path / f"{name}.xml"
    flags = [f"--{k}={v}" for k, v in opts.items()]
    assert main(["mjcf", name, "-o", str(out), *flags]) == 0
    text = out.read_text()
    assert "agv_mj.wheel_law" in text and 'class="agv_visual"' in text and 'class="agv_collision"' in text and '<key name="home"' in text
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "scene.xml"))  # the plugin is registered in this process
    sim = Simulator(prepare(load_spec(MODELS / f"{name}.toml"), ModelOptions(steering="servo")), options=MujocoOptions(**opts))
    d1, d2 = mujoco.MjData(m), sim.initial_data()
    mujoco.mj_resetDataKeyframe(m, d1, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home"))
    mujoco.mj_forward(m, d1)
    for _ in range(1000):
        d1.ctrl[:] = d2.ctrl[:] = np.linspace(0.5, 1.5, m.nu)
        mujoco.mj_step(m, d1)
        mujoco.mj_step(sim.model, d2)
    assert np.array_equal(d1.qpos, d2.qpos) and np.array_equal(d1.qvel, d2.qvel)
