"""The brush tyre (agv_mj.formats.forces.BrushTyre): the side force against its closed form in every implementation, its linear limit.

Closed form (Pacejka, *Tire and Vehicle Dynamics*, 3rd ed. 2012, sec. 3.2.2, pure side slip, parabolic pressure), written here
in the textbook's cubic: with ``lam = C_alpha |alpha| / (3 mu F_z)`` (the slip angle where Pacejka has tan(alpha): agv-mj's
reading, so that a growing mu gives the thesis's law; docs/limits.md), the side force's magnitude is
``mu F_z (3 lam - 3 lam^2 + lam^3)`` for ``lam <= 1`` and ``mu F_z`` beyond (full sliding), opposing the slip. The engines' own
slip angles and loads at a state are fed to it (their outputs), so the test holds the force law, not the kinematics.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from agv_mj.analytic import point
from agv_mj.analytic.model import IU, IV, Model
from agv_mj.errors import EngineError
from agv_mj.formats.forces import BrushTyre
from agv_mj.vehicle.load import load_spec
from helpers import analytic_run

MODELS = Path(__file__).parent.parent / "models"


def closed_form(alpha, C, F_z, mu):
    lam = C * abs(alpha) / (3 * mu * F_z)
    mag = mu * F_z * (3 * lam - 3 * lam**2 + lam**3) if lam <= 1 else mu * F_z
    return -math.copysign(mag, alpha)


def brushed(name, mu):
    spec = load_spec(MODELS / f"{name}.toml")
    return replace(spec, units=tuple(replace(u, tyre=BrushTyre(mu=mu)) for u in spec.units))


# Side slips from 0 through the slide (alpha_sat = atan(3 mu F_z / C) is about 0.05 rad here), both signs.
SLIPS = [0.0, 1e-6, 0.004, -0.02, 0.045, 0.08, -0.3]


def side_forces(spec, engine: str) -> list[tuple[int, float, float, float]]:
    """``(unit, slip angle, side force, load)`` samples of an engine: at fixed states of pure translation through :data:`SLIPS`
    (numpy, compiled), or at every sample of a 1 s MuJoCo run (the spec's inputs)."""
    model = Model(spec)
    if engine == "mujoco":
        from helpers import mujoco_run

        tr = mujoco_run(spec, None, 1.0)
        cols = [(tr[f"{u.name}.slip_rad"], tr[f"{u.name}.F_lat_N"], tr[f"{u.name}.F_z_N"]) for u in spec.units]
        return [(i, float(al), float(F), float(z)) for i, c in enumerate(cols) for al, F, z in zip(*c)]
    steer, current = np.zeros(model.n), np.zeros(model.n)
    out = []
    for s in SLIPS:
        q = model.initial_state()
        q[IU], q[IV] = 1.0, math.tan(s)  # pure translation: every wheel slips by about s
        if engine == "compiled":
            _, o = point.outputs(model.compiled, q, steer, current)
            alpha, F_lat, F_z = o[0], o[1], o[3]
        else:
            w = model.wheels(q[None, :], steer[None, :])
            F_z = np.broadcast_to(model.arr.F_static, (1, model.n))
            fo = model.forces(w, F_z, current[None, :], None, steer[None, :])
            alpha, F_lat, F_z = fo["alpha"][0], fo["F_n"][0], F_z[0]
        out += [(i, float(alpha[i]), float(F_lat[i]), float(F_z[i])) for i in range(model.n)]
    return out


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
def test_side_force_is_the_closed_form(engine):
    spec = brushed("four_ds", 0.6)
    a = Model(spec).arr
    checked = 0
    for i, alpha, F, F_z in side_forces(spec, engine):
        want = closed_form(alpha, a.C_alpha[i], F_z, 0.6)
        assert F == pytest.approx(want, rel=1e-9, abs=1e-12), (alpha, i)
        checked += abs(want) == pytest.approx(0.6 * F_z)  # some in full sliding
    assert checked >= len(spec.units)  # the slide was reached


def test_a_high_friction_brush_tyre_is_the_linear_tyre():
    """As mu grows the brush force tends to -C alpha: a whole run approaches the thesis's linear law, its gap falling as 1/mu."""
    lin = analytic_run(load_spec(MODELS / "concic3.toml"), None, 1.5)  # its steering steps at 0.5 s
    gaps = []
    for mu in (1.0, 10.0, 100.0, 1000.0):
        tr = analytic_run(brushed("concic3", mu), None, 1.5)
        gaps.append(
            max(
                float(np.max(np.abs(tr[c] - lin[c]))) / (1e-9 + float(np.max(np.abs(lin[c]))))
                for c in ("v_mps", "r_radps", "front.F_lat_N")
            )
        )
    assert all(b < 0.2 * a for a, b in zip(gaps, gaps[1:])), gaps  # x = C |alpha| / (3 mu F_z) falls as 1/mu
    assert gaps[-1] < 1e-3, gaps


def test_a_linear_tyre_file_is_the_thesis_law_bit_for_bit():
    spec = load_spec(MODELS / "four_ds.toml")
    assert all(u.tyre is None for u in spec.units)
    assert np.all(Model(spec).arr.mu == 0.0)


def test_the_derivation_refuses_a_brush_tyre_in_one_line():
    from agv_mj.equations.derive import derive

    with pytest.raises(EngineError, match="friction-limited tyre") as e:
        derive(brushed("concic3", 0.5))
    assert "\n" not in str(e.value)


def test_mujoco_side_forces_are_the_closed_form():
    """MuJoCo's trace (the plugin's law, held bit for bit to the Python law by tests/test_plugin.py) on a floor slippery enough to slide."""
    from helpers import mujoco_run

    spec = brushed("concic3", 0.05)
    tr = mujoco_run(spec, None, 1.0)
    C = {u.name: u.cornering_stiffness_N_per_rad for u in spec.units if u.kind != "caster"}
    slid = 0
    for name, c in C.items():
        for alpha, F, F_z in zip(tr[f"{name}.slip_rad"], tr[f"{name}.F_lat_N"], tr[f"{name}.F_z_N"]):
            assert F == pytest.approx(closed_form(float(alpha), c, float(F_z), 0.05), rel=1e-9, abs=1e-12)
            slid += abs(F) == pytest.approx(0.05 * F_z)
    assert slid > 0


def test_a_tyre_on_a_coulomb_caster_is_refused_naming_it(tmp_path, capsys):
    import tomllib

    import tomli_w

    from agv_mj.cli import main

    doc = tomllib.loads((MODELS / "concic2.toml").read_text())
    for u in doc["units"]:
        u["tyre"] = {"model": "brush", "mu": 0.3}
    f = tmp_path / "v.toml"
    f.write_text(tomli_w.dumps(doc))
    assert main(["simulate", str(f), "-o", str(tmp_path / "t.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all("tyre.model = 'brush': a caster with Coulomb side friction" in line for line in err)
    assert not (tmp_path / "t.csv").exists()


# ------------------------------------------------------------------ Magic Formula


def magic(name, mu=0.8, C=1.35, E=-0.5):
    from agv_mj.formats.forces import MagicFormulaTyre

    spec = load_spec(MODELS / f"{name}.toml")
    return replace(spec, units=tuple(replace(u, tyre=MagicFormulaTyre(mu=mu, shape_C=C, curvature_E=E)) for u in spec.units))


@pytest.mark.parametrize("engine", ["numpy", "compiled", "mujoco"])
def test_magic_formula_against_commonroad(engine):
    """The CommonRoad vehicle models' Pacejka lateral formula (a test-only twin, vehiclemodels 3.0.2) with this tyre's numbers:
    p_dy1 = mu, p_cy1 = C, p_ey1 = E, p_ky1 = -C_alpha / F_z0 (its sign convention: F_y < 0 for alpha > 0), camber 0 (no shifts)."""
    tm = pytest.importorskip("vehiclemodels.utils.tire_model")
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2

    spec = magic("concic3" if engine == "mujoco" else "four_ds")  # concic3's steering steps at 0.5 s
    a = Model(spec).arr
    p = parameters_vehicle2().tire
    p.p_dy1, p.p_cy1, p.p_ey1, p.p_dy3 = 0.8, 1.35, -0.5, 0.0
    samples = side_forces(spec, engine)
    big = 0
    for i, alpha, F, F_z in samples:
        p.p_ky1 = -a.C_alpha[i] / a.F_static[i]
        want = tm.formula_lateral(alpha, 0.0, F_z, p)[0]
        assert F == pytest.approx(want, rel=1e-9, abs=1e-9 * F_z), (engine, i, alpha)
        big += abs(alpha) > 0.05
    assert engine == "mujoco" or big  # past the peak too


def test_magic_formula_slope_is_the_cornering_stiffness():
    """d F_y / d alpha at 0 is -B C D = -C_alpha F_z / F_z0: the thesis's tyre at the static load."""
    spec = magic("four_ds")
    from agv_mj.vehicle.wheel_law import lateral_force

    a = Model(spec).arr
    h = 1e-7
    F = lateral_force(np.array([h, -h]), a.C_alpha[0], a.F_static[0], a.mu[0], a.mf_C[0], a.mf_E[0], a.F_static[0])
    assert (F[0] - F[1]) / (2 * h) == pytest.approx(-a.C_alpha[0], rel=1e-6)
