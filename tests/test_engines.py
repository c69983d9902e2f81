"""One vehicle, built once; one engine interface; one input check; the trace's force columns against the law."""

from __future__ import annotations

import json
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

import agv_mj
from agv_mj import engines
from agv_mj.errors import EngineError, SpecError
from agv_mj.formats.signals import Schedule, Signal
from agv_mj.vehicle import stability
from agv_mj.vehicle.arrays import VehicleArrays
from agv_mj.vehicle.load import load_spec
from agv_mj.vehicle.prepared import PreparedVehicle, prepare
from helpers import digest

ROOT = Path(__file__).parent.parent
PKG = ROOT / "agv_mj"


@pytest.fixture
def counts(monkeypatch):
    """How often the per-unit arrays are built and the stiffest rate (an eigenvalue problem) is solved."""
    seen = {"arrays": 0, "rate": 0}
    init, rate = VehicleArrays.__init__, stability.stiffest_rate

    def counted_init(self, *a, **k):
        seen["arrays"] += 1
        init(self, *a, **k)

    def counted_rate(*a, **k):
        seen["rate"] += 1
        return rate(*a, **k)

    monkeypatch.setattr(VehicleArrays, "__init__", counted_init)
    monkeypatch.setattr(stability, "stiffest_rate", counted_rate)
    return seen


@pytest.mark.parametrize("engine", engines.NAMES)
def test_one_simulate_builds_the_arrays_once(counts, engine):
    agv_mj.simulate("concic3", engine=engine, duration_s=0.1)
    assert counts == {"arrays": 1, "rate": 1}


def test_one_compare_builds_the_arrays_once(counts):
    result = agv_mj.compare(ROOT / "compare" / "concic3_4A.toml")  # analytic once, MuJoCo at h, h/2, h/4, the claims
    assert len(result.refined) == 2
    assert counts == {"arrays": 1, "rate": 1}


def test_a_prepared_vehicle_is_handed_down_not_rebuilt(counts):
    v = agv_mj.prepare("concic2")
    for e in engines.NAMES:
        engines.simulate(v, engine=e, duration_s=0.05)
        engines.plant(v, engine=e).advance(np.zeros(v.n), np.ones(v.n), 0.01)
    assert counts == {"arrays": 1, "rate": 1}


def test_prepare_keeps_a_prepared_vehicle_and_its_options():
    spec = load_spec(ROOT / "models" / "concic3.toml")
    v = prepare(spec)
    assert prepare(v) is v
    assert prepare(v, v.model) is v
    other = prepare(v, agv_mj.ModelOptions(unit_masses="lumped"))
    assert other is not v and other.model.unit_masses == "lumped" and other.spec is spec
    with pytest.raises(TypeError):
        prepare("concic3")  # a name is the API's to load (agv_mj.prepare)


DISPATCH = re.compile(r"""(==|!=)\s*['"](analytic|mujoco)['"]|['"](analytic|mujoco)['"]\s*(==|!=)|\bin\s*\(\s*['"](analytic|mujoco)['"]""")


def _dispatch_sites() -> list[str]:
    """Places outside the registry that choose an engine by comparing its name."""
    pattern = DISPATCH
    out = []
    for p in PKG.rglob("*.py"):
        if p == PKG / "engines" / "__init__.py":
            continue
        for k, line in enumerate(p.read_text().splitlines(), 1):
            if pattern.search(line.split("#")[0]):
                out.append(f"{p.relative_to(ROOT)}:{k}: {line.strip()}")
    return out


def test_one_place_selects_an_engine_by_name():
    assert _dispatch_sites() == []
    with pytest.raises(EngineError, match="valid choices: analytic, mujoco"):
        engines.get("bullet")


def test_the_dispatch_check_can_fail():
    """The pattern above finds the kind of dispatch it forbids (a test of the test)."""
    assert DISPATCH.search('    if engine == "mujoco":')
    assert DISPATCH.search("    elif name != 'analytic':")
    assert DISPATCH.search('    if e in ("analytic", "mujoco"):')
    assert not DISPATCH.search('    e = engines.get("mujoco")')


def _caster_current(engine: str) -> str:
    sched = Schedule(duration_s=0.1, current_A={"left_caster": Signal.constant(1.0)})
    with pytest.raises(SpecError) as e:
        agv_mj.simulate("concic3", sched, engine=engine)
    return str(e.value)


def test_a_current_for_a_caster_is_refused_alike_by_both_engines():
    a, m = _caster_current("analytic"), _caster_current("mujoco")
    assert a == m
    assert len(a.splitlines()) == 1
    assert "inputs.current_A.left_caster" in a and "names no driven unit" in a and "valid choices: rear, front" in a


@pytest.mark.parametrize("engine", engines.NAMES)
def test_inputs_for_units_that_cannot_take_them_are_refused(engine):
    bad = {
        "steer_rad": {"left_caster": Signal.constant(0.1)},  # a caster is not steered
        "current_A": {"nobody": Signal.constant(1.0)},  # no such unit
    }
    for group, sigs in bad.items():
        with pytest.raises(SpecError, match=f"inputs.{group}.{next(iter(sigs))}"):
            agv_mj.simulate("concic3", Schedule(duration_s=0.1, **{group: sigs}), engine=engine)
    # Batches check every schedule before any run.
    with pytest.raises(SpecError, match="left_caster"):
        spec = load_spec(ROOT / "models" / "concic3.toml")
        engines.simulate_batch([spec, spec], [Schedule(), Schedule(current_A={"left_caster": Signal.constant(1.0)})], 0.1, engine=engine)


@pytest.mark.parametrize("base", ["planar", "free"])
def test_trace_force_columns_equal_the_python_law(base):
    """The trace's slip angle, lateral and longitudinal forces (from the sensors) against :class:`WheelLaw`'s own at the same states."""
    from agv_mj.mujoco.law import installed
    from agv_mj.mujoco.readout import trace_from_sensors
    from agv_mj.mujoco.simulator import Simulator

    v = agv_mj.prepare("concic3")
    sim = Simulator(v, options=agv_mj.MujocoOptions(force_law="python", base=base, load="contact" if base == "free" else "prescribed"))
    m, law = sim.model, sim.law
    d = sim.initial_data()
    # A turning, accelerating run: every wheel rolls, slips sideways, the casters swivel.
    sched = Schedule(
        current_A={"front": Signal.constant(3.0), "rear": Signal.constant(2.0)},
        steer_rad={"front": Signal.constant(0.3), "rear": Signal.constant(-0.2)},
    )
    compared = 0
    with installed(law):
        for _ in range(5):
            c = sim.controls(sched, np.array([0.0]))
            d.ctrl[:] = c.ctrl[0]
            sim.forks.set(m, c.ideal[0])
            for _ in range(400):
                mujoco.mj_step(m, d)
                law.update_loads(d)
            mujoco.mj_forward(m, d)
            f = law.forces(d)
            tr = trace_from_sensors(sim.readout, d.sensordata[None].copy(), d.ctrl[None].copy(), law.F_z[None].copy(), np.array([d.time]))
            for col, ref in (("slip_rad", f["alpha"]), ("F_lat_N", f["F_lat"]), ("F_long_N", f["F_long"])):
                got = np.array([tr[f"{u}.{col}"][0] for u in v.names])
                scale = np.max(np.abs(ref)) + 1e-300
                assert np.max(np.abs(got - ref)) <= 1e-9 * scale, (col, got, ref)
            assert np.max(np.abs(f["F_lat"])) > 0.1 and np.max(np.abs(f["F_long"])) > 0.01  # the forces are not trivially 0
            compared += 1
    assert compared == 5


DIGESTS = Path(__file__).parent / "data" / "trace_digests.json"


@pytest.mark.parametrize("name", sorted(p.stem for p in (ROOT / "models").glob("*.toml")))  # main's six models
def test_default_runs_are_bitwise_those_of_main_be9b802(name):
    """Every shipped model's 1 s default run on both engines, bit for bit as main be9b802 gave them (before the prepared vehicle).

    The digests in tests/data/trace_digests.json are SHA-256 of each trace's
    columns from that commit's code on this project's machine kind; a change
    that means to alter the traces says so and records new ones. The MuJoCo
    ones were recorded again when the wheel law moved the spin joint's damping
    to the rolling spin and its rolling couple to the ground's lateral axis
    (issue 29; every analytic digest is still main be9b802's).
    """
    ref = json.loads(DIGESTS.read_text())
    for e in engines.NAMES:
        tr = agv_mj.simulate(name, engine=e, duration_s=1.0)
        assert digest(tr) == ref[f"model_{name}/{e}"], f"{name} on {e}: the trace changed"


def test_a_prepared_vehicle_caches_what_it_derives():
    v = PreparedVehicle(load_spec(ROOT / "models" / "six_wheel_agv.toml"))
    assert v.arrays is v.arrays and v.law_constants is v.law_constants
    assert v.stiffest_rate == stability.stiffest_rate(v.arrays, v.model)
    assert v.stable_step(stability.EULER_LIMIT) * v.stiffest_rate <= stability.EULER_LIMIT
    built = []
    assert v.memo("x", lambda: built.append(1) or "X") == "X" and v.memo("x", lambda: built.append(1) or "Y") == "X" and built == [1]


def test_schema_emits_the_entry_limits_the_validator_enforces():
    """A table signal of 100 001 sample times: refused by the validator and by the JSON Schema (maxItems), alike (its values are
    one: the schema does not compare the two lengths, and jsonschema checks each of 100 001 items in Python)."""
    import jsonschema

    from agv_mj.formats.schema import vehicle_schema
    from agv_mj.formats.validate import parse
    from agv_mj.formats.vehicle import VehicleSpec

    doc = {"name": "x", "body": {"mass_kg": 10.0, "cg_height_m": 0.1, "yaw_inertia_kgm2": 1.0}}
    n = 100_001
    doc["inputs"] = {"current_A": {"left": {"type": "table", "time_s": list(range(n)), "value": [0.0]}}}
    schema = vehicle_schema()

    def limits(errors):
        for e in errors:
            yield from ([e.validator] if e.validator == "maxItems" else [])
            yield from limits(e.context or [])

    assert "maxItems" in set(limits(jsonschema.Draft202012Validator(schema).iter_errors(doc))), (
        "the schema does not limit the table's length"
    )
    with pytest.raises(SpecError, match="100000 entries"):
        parse(VehicleSpec, doc, "x.toml")
