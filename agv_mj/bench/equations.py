"""``agv-mj bench equations``: the cost of deriving and printing each shipped vehicle's equations, and of a 40-unit vehicle.

Targets (issue: automated modelling): every shipped model under 5 s, a
40-unit vehicle under 60 s, for derivation plus Markdown. Also the generated
right-hand side's cost per state against the numpy reference's at one batch
(a ratio measured in the same run).
"""

from __future__ import annotations

import time

import numpy as np

from agv_mj.formats import shipped

BIG_UNITS = 40


def big_vehicle(n: int = BIG_UNITS):
    """A ``n``-unit vehicle (a long carrier): driving wheels in pairs along both sides, free trailing casters between them."""
    from agv_mj.vehicle.load import parse_spec

    motor = {"torque_constant_Nm_per_A": 0.114, "gear_ratio": 9.9, "rotor_inertia_kgm2": 0.0025, "viscous_damping_Nms_per_rad": 0.0228}
    units = []
    rows = n // 4
    for k in range(rows):
        x = -1.0 + 2.0 * k / max(rows - 1, 1)
        for side, y in (("l", 0.4), ("r", -0.4)):
            units.append(
                {
                    "name": f"drive_{side}{k}",
                    "kind": "driving",
                    "position_m": [x, y],
                    "radius_m": 0.075,
                    "mass_kg": 5.0,
                    "spin_inertia_kgm2": 0.002,
                    "cornering_stiffness_N_per_rad": 4000.0,
                    "rolling_resistance": {"model": "speed", "k1": 0.007, "k2_s_per_m": 0.01},
                    "motor": dict(motor),
                }
            )
            units.append(
                {
                    "name": f"caster_{side}{k}",
                    "kind": "caster",
                    "position_m": [x + 0.05, 0.5 * y],
                    "radius_m": 0.05,
                    "mass_kg": 1.0,
                    "spin_inertia_kgm2": 0.001,
                    "steer_inertia_kgm2": 0.001,
                    "caster": {"trail_m": 0.03, "column_length_m": 0.05},
                    "side_friction": {"law": "coulomb", "k_cn": 0.01},
                    "rolling_resistance": {"model": "constant", "f_r": 0.02},
                }
            )
    doc = {
        "name": f"carrier-{len(units)}",
        "body": {"mass_kg": 600.0, "cg_height_m": 0.3, "yaw_inertia_kgm2": 300.0},
        "load": {"model": "equal"},
        "units": units,
    }
    return parse_spec(doc)


def _derive_print(spec) -> tuple[float, float]:
    from agv_mj.equations.derive import derive
    from agv_mj.equations.render import markdown

    t0 = time.perf_counter()
    d = derive(spec)
    t1 = time.perf_counter()
    markdown(d)
    return t1 - t0, time.perf_counter() - t1


def _per_state(f, q, steer, current, rounds: int = 5) -> float:
    best = np.inf
    for _ in range(rounds):
        t = time.perf_counter()
        f(q, steer, current)
        best = min(best, time.perf_counter() - t)
    return best / q.shape[0]


def equations_bench(files=None, *, batch: int = 1024) -> dict:
    """Print and return the costs (seconds)."""
    from agv_mj.analytic.model import Model
    from agv_mj.equations.derive import derive
    from agv_mj.equations.generate import GeneratedModel
    from agv_mj.vehicle.load import load_spec

    files = files or [str(p) for p in shipped.files("models")]
    out = {}
    print(f"{'vehicle':28s} {'units':>5s} {'derive s':>9s} {'print s':>8s}  (targets: shipped < 5 s, {BIG_UNITS} units < 60 s)")
    specs = [load_spec(f) for f in files] + [big_vehicle()]
    for spec in specs:
        td, tp = _derive_print(spec)
        out[spec.name] = td + tp
        print(f"{spec.name:28s} {len(spec.units):5d} {td:9.2f} {tp:8.2f}")
    spec = load_spec(files[0])
    model, gen = Model(spec), GeneratedModel(derive(spec))
    q = model.initial_state(batch)
    q[:, 4] = 0.5
    steer, cur = np.zeros((batch, model.n)), np.full((batch, model.n), 2.0) * model.is_driven
    t_ref, t_gen = _per_state(model.rhs, q, steer, cur), _per_state(gen.rhs, q, steer, cur)
    print(
        f"right-hand side of {spec.name} at batch {batch}: generated {t_gen * 1e6:.2f} us/state, numpy reference {t_ref * 1e6:.2f} us/state"
    )
    print(f"  ratio generated / reference: {t_gen / t_ref:.2f}")
    out["rhs_ratio"] = t_gen / t_ref
    return out
