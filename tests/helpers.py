"""Small vehicles built in code for tests (ISO 8855 frame unless stated)."""

from __future__ import annotations

import copy
import functools
import hashlib
from pathlib import Path

import numpy as np

MOTOR = {
    "torque_constant_Nm_per_A": 0.114,
    "gear_ratio": 9.9,
    "rotor_inertia_kgm2": 0.0025,
    "viscous_damping_Nms_per_rad": 0.0228,
}
RR = {"model": "constant", "f_r": 0.02}
MODELS = Path(__file__).parent.parent / "models"


def driving(name, x, y, **kw):
    u = {
        "name": name,
        "kind": "driving",
        "position_m": [x, y],
        "radius_m": 0.075,
        "mass_kg": 5.0,
        "spin_inertia_kgm2": 0.002,
        "cornering_stiffness_N_per_rad": 4000.0,
        "rolling_resistance": dict(RR),
        "motor": dict(MOTOR),
    }
    u.update(kw)
    return u


def steered(name, x, y, *, kind="driving_steering", steering=None, **kw):
    u = {
        "name": name,
        "kind": kind,
        "position_m": [x, y],
        "radius_m": 0.075,
        "mass_kg": 5.0,
        "spin_inertia_kgm2": 0.002,
        "steer_inertia_kgm2": 0.05,
        "cornering_stiffness_N_per_rad": 4000.0,
        "rolling_resistance": dict(RR),
        "steering": steering or {"type": "A", "offset_m": 0.0, "column_length_m": 0.1},
    }
    if kind == "driving_steering":
        u["motor"] = dict(MOTOR)
    u.update(kw)
    return u


def caster(name, x, y, *, trail=0.0, **kw):
    u = {
        "name": name,
        "kind": "caster",
        "position_m": [x, y],
        "radius_m": 0.05,
        "mass_kg": 1.0,
        "spin_inertia_kgm2": 0.001,
        "steer_inertia_kgm2": 0.001,
        "caster": {"trail_m": trail, "column_length_m": 0.05},
        "side_friction": {"law": "coulomb", "k_cn": 0.01},
        "rolling_resistance": dict(RR),
    }
    u.update(kw)
    return u


def vehicle(units, *, mass=60.0, load=None, **kw):
    d = {
        "name": "test",
        "body": {"mass_kg": mass, "cg_height_m": 0.3, "yaw_inertia_kgm2": 10.0},
        "units": copy.deepcopy(units),
    }
    if load is not None:
        d["load"] = load
    d.update(kw)
    return d


def diff_drive(**kw):
    """Two driving wheels at y = +-0.25 and a front caster: determinate, (2,0)."""
    return vehicle([driving("left", 0.0, 0.25), driving("right", 0.0, -0.25), caster("caster", 0.4, 0.0)], **kw)


def _options(kw: dict, cls):
    """The keywords ``cls`` declares, as an instance, taken out of ``kw``."""
    import dataclasses

    names = {f.name for f in dataclasses.fields(cls)}
    return cls(**{k: kw.pop(k) for k in list(kw) if k in names})


def _run(engine, spec, schedule, duration, output_dt_s, kw):
    from agv_mj import engines
    from agv_mj.formats.options import AnalyticOptions, ModelOptions, MujocoOptions

    kw = dict(kw)
    model = _options(kw, ModelOptions)
    own = {"analytic": _options(kw, AnalyticOptions)} if engine == "analytic" else {"mujoco": _options(kw, MujocoOptions)}
    if kw:
        raise TypeError(f"no option {sorted(kw)} of the {engine} engine or the model")
    return engines.simulate(spec, schedule, engine=engine, model=model, **own, duration_s=duration, output_dt_s=output_dt_s)


def analytic_run(spec, schedule=None, duration=None, *, output_dt_s=0.01, **kw):
    """The analytic engine with options given as keywords (``dt_s=``, ``v_eps_mps=`` ...)."""
    return _run("analytic", spec, schedule, duration, output_dt_s, kw)


def mujoco_run(spec, schedule=None, duration=None, *, output_dt_s=0.01, **kw):
    """The MuJoCo engine with options given as keywords (``base=``, ``timestep_s=`` ...)."""
    return _run("mujoco", spec, schedule, duration, output_dt_s, kw)


def integrate_compiled(model, schedule, duration_s, *, options, output_dt_s=0.01, q0=None):
    """The compiled engine's ``(t, Q)`` in the numpy integrator's shape ``(k, 1, nstate)``."""
    from agv_mj.analytic import compiled
    from agv_mj.analytic.integrate import resolved

    cm, cs = model.compiled, compiled.CompiledSchedule(model, schedule)
    q0 = None if q0 is None else np.asarray(q0).reshape(-1)
    t, Q = compiled.integrate(cm, cs, duration_s, resolved(model, options), output_dt_s, q0=q0)
    return t, Q[:, None, :]


def single_track_closed_form(spec, arr, U: float):
    """The closed-form linear single-track model (Rajamani, Vehicle Dynamics and Control, 2nd ed. 2012, sec. 2.3, generalised to
    n axles) of straight running at U: the (v, r) block of the state Jacobian and u' per ampere of the first unit's motor.

    Lateral forces -C (v + r x_i) / U at each contact (x_i), Coriolis -U r; the yaw damping of the longitudinal forces: a yaw rate
    changes each wheel's rolling speed by -r y_i, against the motor's viscous damping D N^2 / R^2 and the speed-dependent rolling
    resistance k1 k2 F_z. Masses from the numpy reference's mass matrix at zero steering (``M``, returned with the contact points).
    """
    from agv_mj.vehicle.mass import mass_matrix, partials

    c, s = np.ones((1, arr.n)), np.zeros((1, arr.n))
    ox, oy, px, py = arr.contact_points(c, s)
    M = mass_matrix(arr, c, s, partials(arr, px, py, ox, oy))[0]
    Mvv, Mrr = M[1, 1], M[3, 3]
    C = np.array([u.cornering_stiffness_N_per_rad for u in spec.units])
    x, y = px[0], py[0]
    m = spec.body.mass_kg
    damp = np.array(
        [
            u.motor.viscous_damping_Nms_per_rad * u.motor.gear_ratio**2 / u.radius_m**2
            + u.rolling_resistance.k1 * u.rolling_resistance.k2_s_per_m * F
            for u, F in zip(spec.units, arr.F_static)
        ]
    )
    vr_block = np.array(
        [
            [-C.sum() / (Mvv * U), -(C * x).sum() / (Mvv * U) - m * U / Mvv],
            [-(C * x).sum() / (Mrr * U), (-(C * x * x).sum() / U - (damp * y * y).sum()) / Mrr],
        ]
    )
    u0 = spec.units[0]
    per_ampere = u0.motor.torque_constant_Nm_per_A * u0.motor.gear_ratio / u0.radius_m
    return vr_block, per_ampere, M, px[0], py[0]


def digest(trace) -> str:
    """SHA-256 of a trace's column names and values (bit for bit): tests/data/trace_digests.json holds main be9b802's."""
    h = hashlib.sha256()
    for c in trace.names:
        h.update(c.encode())
        h.update(np.ascontiguousarray(trace[c], dtype=float).tobytes())
    return h.hexdigest()


@functools.cache
def shipped_vehicle(name: str, model=None):
    """A shipped model (``models/<name>.toml``) prepared under ``model`` options, one object per process."""
    from agv_mj.formats.options import ModelOptions
    from agv_mj.vehicle.load import load_spec
    from agv_mj.vehicle.prepared import prepare

    return prepare(load_spec(MODELS / f"{name}.toml"), model or ModelOptions())


@functools.cache
def derived(vehicle):
    """``derive(vehicle)`` once per process (a shipped model's name, or a prepared vehicle by identity): sympy's derivations are
    the suite's slowest pure-Python work, and several tests read the same one (these tests share a worker: xdist_group
    "equations")."""
    from agv_mj.equations.derive import derive
    from agv_mj.equations.docs import shipped_derivations

    if isinstance(vehicle, str):  # the shipped vehicles' derivations of docs/equations.md's tables (tests/test_docs.py)
        return dict(shipped_derivations())[vehicle]
    return derive(vehicle)


def path_file(folder: Path, text: str):
    """A path file written into ``folder`` from its TOML ``text`` (its ``[path] name``), read back with ``load_path``."""
    import tomllib

    from agv_mj.control.reference import load_path

    p = folder / f"{tomllib.loads(text)['path']['name']}.toml"
    p.write_text(text)
    return load_path(p)
