"""The compiled analytic engine (agv_mj/native/analytic.c) against its numpy twin (agv_mj/analytic/model.py).

Two implementations of one model: the right-hand side, the per-unit outputs and
the steering re-match at random states (rest, reversing, extreme steering
included) and whole runs must agree to rounding, 1e-12 relative.
"""

from __future__ import annotations

import zlib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from agv_mj.analytic import compiled, point
from agv_mj.analytic.integrate import InputArrays
from agv_mj.analytic.model import Model
from agv_mj.analytic.run import simulate, simulate_batch
from agv_mj.errors import EngineError, SpecError
from agv_mj.formats.options import AnalyticOptions, ModelOptions
from agv_mj.formats.signals import Schedule, Signal
from agv_mj.vehicle.load import load_spec
from agv_mj.vehicle.prepared import prepare

ROOT = Path(__file__).parent.parent
MODELS = sorted((ROOT / "models").glob("*.toml"))
OPTIONS = {
    "default": ModelOptions(),
    "servo-lumped-smooth": ModelOptions(steering="servo", unit_masses="lumped", regularisation="smooth"),
}
REL = 1e-12


def close(a, b, rel=REL, floor=1e-3):
    """|a - b| within ``rel`` of each entry, or of ``floor`` x the vector's largest entry for the small ones."""
    a, b = np.asarray(a), np.asarray(b)
    scale = np.maximum(np.abs(a), floor * np.max(np.abs(a)) + 1e-300)
    return np.all(np.abs(a - b) <= rel * scale)


def random_states(model, rng, n=40):
    """States with speeds up to 3 m/s either way, steering up to +-1.4 rad; the first at rest."""
    for k in range(n):
        q = np.zeros(model.nstate)
        if k:
            q[:] = rng.normal(size=model.nstate) * np.r_[1, 1, 1, 0.05, 3, 0.5, 0.2, 1, np.ones(2 * model.nsw)]
            if k % 5 == 0:
                q[4] = -abs(q[4])  # reversing
        steer = (rng.uniform(-1.4, 1.4, model.n) if k % 3 else rng.normal(size=model.n) * 0.2) * model.is_steered
        current = rng.normal(size=model.n) * 4 * model.is_driven
        yield q, steer, current


@pytest.mark.parametrize("options", OPTIONS.values(), ids=OPTIONS.keys())
@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.stem)
def test_rhs_and_outputs_at_random_states(path, options):
    spec = load_spec(path)
    rng = np.random.default_rng(zlib.crc32(f"{path.stem}-{options.steering}".encode()))
    for dof in sorted({2, 3, spec.dof} | ({4} if spec.body.roll_inertia_kgm2 > 0 else set())):
        model = Model(replace(spec, dof=dof), options=options)
        cm = compiled.CompiledModel(model)
        for q, steer, current in random_states(model, rng):
            ref = model.rhs(q[None], steer[None], current[None])[0]
            assert close(ref, point.rhs(cm, q, steer, current)), (dof, q)
            a, w, fo, Fz = model.evaluate(q[None], steer[None], current[None])
            acc, out = point.outputs(cm, q, steer, current)
            assert close(a[0], acc)
            for k, col in enumerate(("alpha", "F_n", "F_ground_long", None, "omega", None, "current")):
                want = {None: None}.get(col, fo.get(col))
                if col is None:
                    want = Fz if k == 3 else w["psi"]
                # A ground force is a difference of terms as large as the largest unit's (drive less spin-up).
                assert close(np.asarray(want)[0], out[k], floor=1e-2), (dof, col)


def test_four_dof_with_a_sprung_mass_and_dynamic_loads():
    from test_analytic import roll_vehicle

    base = roll_vehicle(30.0)
    for spec in (base, replace(base, load=replace(base.load, model="dynamic"))):
        model = Model(spec)
        cm = compiled.CompiledModel(model)
        rng = np.random.default_rng(11)
        for q, steer, current in random_states(model, rng):
            assert close(model.rhs(q[None], steer[None], current[None])[0], point.rhs(cm, q, steer, current))
        sched = exciting_schedule(spec)
        a = simulate(spec, sched, duration_s=0.13, options=AnalyticOptions(engine="numpy"))  # its last input step by 0.1 s
        b = simulate(spec, sched, duration_s=0.13)
        for col in ("roll_rad", "p_radps", "r_radps", "front.F_z_N", "rl.F_z_N"):
            assert np.max(np.abs(a[col] - b[col])) <= 1e-11 * max(float(np.max(np.abs(a[col]))), 1e-300), col


def test_voltage_drive_and_dynamic_loads():
    spec = load_spec(ROOT / "models" / "concic2.toml")
    spec = replace(spec, load=replace(spec.load, model="dynamic"))
    model = Model(spec)
    cm = compiled.CompiledModel(model)
    rng = np.random.default_rng(3)
    for q, steer, current in random_states(model, rng, 20):
        volt = np.where(model.is_driven, rng.normal(size=model.n) * 12, np.nan)
        volt[0] = np.nan  # unit 0 stays current-driven
        ref = model.rhs(q[None], steer[None], current[None], volt[None])[0]
        assert close(ref, point.rhs(cm, q, steer, current, volt))


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.stem)
def test_steering_jump_rematches_like_the_reference(path):
    spec = load_spec(path)
    model = Model(spec)
    cm = compiled.CompiledModel(model)
    rng = np.random.default_rng(7)
    for q, s0, _ in random_states(model, rng, 10):
        s1 = s0 + rng.normal(size=model.n) * 0.3 * model.is_steered
        ref = model.steering_jump(q[None], s0[None], s1[None])[0]
        assert close(ref, point.steering_jump(cm, q, s0, s1))


@pytest.mark.parametrize(
    "sig",
    [
        Signal.constant(1.5),
        Signal.step(2.0, time_s=0.3, before=-1.0),
        Signal.ramp(3.0, start_s=0.2, end_s=0.7, frm=-1.0),
        Signal.table([0.0, 0.1, 0.5, 0.9], [0.0, 2.0, -1.0, 4.0]),
        Signal.sine(0.4, 1.3, phase_rad=0.2, offset=0.1, start_s=0.25),
    ],
    ids=lambda s: s.type,
)
def test_signals_evaluate_like_the_reference(sig):
    times = np.r_[np.linspace(-0.1, 1.2, 131), 0.3, 0.2, 0.7, 0.25, np.nextafter(0.3, 0), 0.1, 0.9]
    for t in times:
        assert compiled.signal_value(sig, t) == pytest.approx(float(sig(t)), rel=1e-15, abs=1e-15)
        assert compiled.signal_value(sig, t, rate=True) == pytest.approx(float(sig.rate(t)), rel=1e-15, abs=1e-15)
        h = 1e-7
        kinks = {"ramp": (0.2, 0.7), "table": (0.0, 0.1, 0.5, 0.9), "sine": (0.25,)}.get(sig.type, ())
        if sig.type != "step" and not any(t < k <= t + h for k in kinks):  # the right derivative (a step's jump is no rate)
            assert float(sig.rate(t)) == pytest.approx(float(sig(t + h) - sig(t)) / h, rel=1e-5, abs=1e-5)


def exciting_schedule(spec) -> Schedule:
    """Unequal currents (a turn), steering steps and sines, every one of them by 0.1 s: every state moves."""
    cur, steer = {}, {}
    for k, u in enumerate(spec.units):
        if u.driven:
            cur[u.name] = Signal.step(2.0 + 0.7 * k, time_s=0.01 * k)
        if u.steered:
            steer[u.name] = Signal.sine(0.15, 1.1 + 0.2 * k, start_s=0.03) if k % 2 else Signal.step(0.1, time_s=0.05 + 0.01 * k)
    return Schedule(duration_s=1.0, current_A=cur, steer_rad=steer)


@pytest.mark.parametrize("options", OPTIONS.values(), ids=OPTIONS.keys())
@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.stem)
def test_whole_rk4_runs_agree(path, options):
    spec = load_spec(path)
    sched = exciting_schedule(spec)
    run = lambda engine: simulate(prepare(spec, options), sched, duration_s=0.13, options=AnalyticOptions(engine=engine))  # noqa: E731
    a, b = run("numpy"), run("compiled")
    assert a.names == b.names
    for col in a.names:
        scale = max(float(np.max(np.abs(a[col]))), 1e-300)
        assert np.max(np.abs(a[col] - b[col])) <= 1e-11 * scale, col


def test_adaptive_runs_agree_within_the_tolerance():
    """rk45: step acceptance differs at rounding, so the twins agree to the error control, not to rounding."""
    spec = load_spec(ROOT / "models" / "concic2.toml")
    o = AnalyticOptions(method="rk45", rtol=1e-10, atol=1e-12)
    a = simulate(spec, None, duration_s=1.0, options=replace(o, engine="numpy"))
    b = simulate(spec, None, duration_s=1.0, options=o)
    for col in ("u_mps", "r_radps", "yaw_rad", "rear_caster.steer_rad"):
        scale = float(np.max(np.abs(a[col])))
        assert np.max(np.abs(a[col] - b[col])) <= 1e-7 * scale, col


def test_batch_runs_equal_single_runs():
    spec = load_spec(ROOT / "models" / "concic3.toml")
    scheds = [
        Schedule(
            duration_s=0.5,
            current_A={"front": Signal.constant(c), "rear": Signal.constant(c)},
            steer_rad={"front": Signal.step(0.05 * k, time_s=0.2)},
        )
        for k, c in enumerate((1.0, 2.0, 3.0, 4.0))
    ]
    batch = simulate_batch([spec] * 4, scheds, 0.5, workers=2)
    for s, tr in zip(scheds, batch):
        one = simulate(spec, s, duration_s=0.5)
        for col in one.names:
            assert np.array_equal(one[col], tr[col]), col


def test_non_finite_state_is_reported_with_its_time():
    spec = load_spec(ROOT / "models" / "concic2.toml")
    bad = Schedule(duration_s=0.05, current_A={"left": Signal.constant(float("nan"))})
    for engine in ("compiled", "numpy"):
        with pytest.raises(EngineError, match=r"non-finite at t = 0\.01 s"):
            simulate(spec, bad, options=AnalyticOptions(engine=engine))


def test_too_many_units_for_the_compiled_engine_is_refused():
    spec = load_spec(ROOT / "models" / "concic2.toml")
    model = Model(spec)
    model.arr.n = compiled.MAX_UNITS + 1
    with pytest.raises(EngineError, match="at most 64 wheel units"):
        compiled.CompiledModel(model)


def test_input_names_are_checked_before_the_compiled_run():
    spec = load_spec(ROOT / "models" / "concic2.toml")
    with pytest.raises(SpecError, match="inputs.current_A.nope: names no driven unit"):
        simulate(spec, Schedule(current_A={"nope": Signal.constant(1.0)}))
    with pytest.raises(SpecError, match="inputs.steer_rad.left: names no steered unit"):
        InputArrays(Model(spec), [Schedule(steer_rad={"left": Signal.constant(1.0)})])
