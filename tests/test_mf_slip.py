"""The Magic Formula tyre with longitudinal slip (docs/limits.md): combined slip against CommonRoad's Pacejka functions (a
test-only twin, vehiclemodels 3.0.2), the slope at zero slip, the twins, and the locked-wheel slide at the formula's own
sliding friction (both engines); anti-lock brakes near the force peak stop shorter than locked wheels."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from agv_mj import engines
from agv_mj.analytic import point
from agv_mj.analytic.model import Model
from agv_mj.formats.forces import Brake, MagicFormulaCombined, MagicFormulaTyre
from agv_mj.formats.signals import Schedule, Signal
from agv_mj.formats.vehicle import GRAVITY_MPS2, ConstantRolling
from agv_mj.vehicle import wheel_law
from agv_mj.vehicle.load import load_spec

MODELS = Path(__file__).parent.parent / "models"
TYRE = dict(mu=0.1, slip_stiffness_N=5000.0, shape_C=1.3, curvature_E=-0.5, shape_Cx=1.65, curvature_Ex=0.3)


def mf_slipping(rolling=True, abs_slip=None, drag=True, **tyre):
    """four_ds with a Magic Formula tyre with longitudinal slip on every unit (rolling resistance 0 unless ``rolling``; the
    motors' viscous drag 0 unless ``drag``)."""
    spec = load_spec(MODELS / "four_ds.toml")
    units = []
    for u in spec.units:
        u = replace(u, tyre=MagicFormulaTyre(**{**TYRE, **tyre}))
        if not rolling:
            u = replace(u, rolling_resistance=ConstantRolling(f_r=0.0))
        if not drag:
            u = replace(u, motor=replace(u.motor, viscous_damping_Nms_per_rad=0.0))
        if abs_slip is not None:
            u = replace(u, brake=Brake(abs_slip=abs_slip))
        units.append(u)
    return replace(spec, units=tuple(units))


def _commonroad(C_kappa, C_alpha, F_z0, t: MagicFormulaTyre):
    """CommonRoad's tyre parameters for this tyre: shifts, camber terms and the combined side force's own shift S_vyk zeroed;
    its stiffness factors per unit load (p_kx1 = C_kappa / F_z0; p_ky1 = -C_alpha / F_z0, its F_y < 0 for alpha > 0)."""
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2

    p = parameters_vehicle2().tire
    p.p_dx1, p.p_dx3, p.p_cx1, p.p_ex1, p.p_kx1, p.p_hx1, p.p_vx1 = t.mu, 0.0, t.shape_Cx, t.curvature_Ex, C_kappa / F_z0, 0.0, 0.0
    p.p_dy1, p.p_dy3, p.p_cy1, p.p_ey1, p.p_ky1 = t.mu, 0.0, t.shape_C, t.curvature_E, -C_alpha / F_z0
    c = t.combined
    p.r_bx1, p.r_bx2, p.r_cx1, p.r_ex1, p.r_hx1 = c.r_Bx1, c.r_Bx2, c.r_Cx1, c.r_Ex1, 0.0
    p.r_by1, p.r_by2, p.r_by3, p.r_cy1, p.r_ey1, p.r_hy1 = c.r_By1, c.r_By2, 0.0, c.r_Cy1, c.r_Ey1, 0.0
    p.r_vy1 = p.r_vy3 = 0.0
    return p


def _ours(kappa, alpha, t: MagicFormulaTyre, C_kappa, C_alpha, F_z, F_z0):
    mf_x = np.array([t.shape_Cx, t.curvature_Ex, *t.combined.row()])
    return wheel_law.combined_force(kappa, alpha, C_kappa, C_alpha, F_z, t.mu, t.shape_C, t.curvature_E, F_z0, mf_x)


def test_combined_slip_against_commonroad():
    """Pure and combined slip at 400 random slips (|kappa|, |alpha| <= 0.3, loads 0.5 to 1.5 of the static one) and on the axes:
    CommonRoad's formula_longitudinal (it flips kappa: called with -kappa), formula_lateral and their _comb weightings, 1e-9."""
    tm = pytest.importorskip("vehiclemodels.utils.tire_model")
    t = MagicFormulaTyre(**{**TYRE, "mu": 0.8}, combined=MagicFormulaCombined())  # the MF 5.2 example tyre's weighting
    C_kappa, C_alpha, F_z0 = t.slip_stiffness_N, 6000.0, 400.0
    p = _commonroad(C_kappa, C_alpha, F_z0, t)
    rng = np.random.default_rng(11)
    kappa = np.r_[0.0, 0.02, -0.05, 0.0, 0.0, 0.25, rng.uniform(-0.3, 0.3, 400)]
    alpha = np.r_[0.0, 0.0, 0.0, 0.03, -0.2, -0.25, rng.uniform(-0.3, 0.3, 400)]
    F_z = F_z0 * np.r_[np.ones(6), rng.uniform(0.5, 1.5, 400)]
    Fx, Fy = _ours(kappa, alpha, t, C_kappa, C_alpha, F_z, F_z0)
    for k, a, fz, fx, fy in zip(kappa, alpha, F_z, Fx, Fy):
        F0x = tm.formula_longitudinal(-k, 0.0, fz, p)
        F0y, mu_y = tm.formula_lateral(a, 0.0, fz, p)
        wx = tm.formula_longitudinal_comb(k, a, F0x, p)
        wy = tm.formula_lateral_comb(k, a, 0.0, mu_y, fz, F0y, p)
        assert wx * F0x >= 0 and wy * F0y >= 0  # inside the range where the weightings are positive (no clip)
        assert fx == pytest.approx(wx, rel=1e-9, abs=1e-9 * fz), (k, a)
        assert fy == pytest.approx(wy, rel=1e-9, abs=1e-9 * fz), (k, a)
    # Pure side slip is the side-force-only Magic Formula; pure longitudinal slip has no side force.
    lat = wheel_law.lateral_force(alpha, C_alpha, F_z, t.mu, t.shape_C, t.curvature_E, F_z0)
    np.testing.assert_allclose(Fy[kappa == 0], lat[kappa == 0], rtol=1e-12, atol=1e-9)
    assert np.all(Fy[alpha == 0] == 0.0) and np.all(np.abs(Fx[alpha == 0]) <= t.mu * F_z[alpha == 0])


def test_slopes_at_zero_slip_are_the_stiffnesses_at_the_load():
    """d F_x / d kappa = B_x C_x D_x = C_kappa F_z / F_z0 and d F_y / d alpha = -C_alpha F_z / F_z0 at zero slip (Pacejka: BCD is
    the slip stiffness)."""
    t = MagicFormulaTyre(**TYRE)
    C_alpha, F_z0, h = 6000.0, 400.0, 1e-7
    for F_z in (F_z0, 1.3 * F_z0):
        Fx, _ = _ours(np.array([h, -h]), 0.0, t, t.slip_stiffness_N, C_alpha, F_z, F_z0)
        _, Fy = _ours(0.0, np.array([h, -h]), t, t.slip_stiffness_N, C_alpha, F_z, F_z0)
        assert (Fx[0] - Fx[1]) / (2 * h) == pytest.approx(t.slip_stiffness_N * F_z / F_z0, rel=1e-6)
        assert (Fy[0] - Fy[1]) / (2 * h) == pytest.approx(-C_alpha * F_z / F_z0, rel=1e-6)


def test_a_weighting_past_its_fit_is_clipped_at_zero():
    """With r_Cx1 > 1 Pacejka's cosine turns negative at large slip angles (CommonRoad's does): here the weighting stops at 0, so
    the traction never reverses against the wheel's slip."""
    tm = pytest.importorskip("vehiclemodels.utils.tire_model")
    t = MagicFormulaTyre(**TYRE)
    p = _commonroad(t.slip_stiffness_N, 6000.0, 400.0, t)
    F0x = tm.formula_longitudinal(-0.05, 0.0, 400.0, p)
    assert tm.formula_longitudinal_comb(0.05, 1.2, F0x, p) < 0 < F0x  # the twin reverses
    Fx, Fy = _ours(0.05, 1.2, t, t.slip_stiffness_N, 6000.0, 400.0, 400.0)
    assert Fx == 0.0 and Fy < 0


def test_numpy_and_compiled_agree_at_random_states():
    model = Model(mf_slipping(abs_slip=0.03))
    cm = model.compiled
    assert model.nspin == 4
    rng = np.random.default_rng(13)
    for k in range(40):
        q = rng.normal(size=model.nstate) * np.r_[1, 1, 1, 0, 1.5, 0.3, 0, 0.5, 20 * np.ones(4)]
        steer, cur, brake = rng.uniform(-0.5, 0.5, 4), rng.normal(size=4) * 4, np.abs(rng.normal(size=4)) * 20 * (k % 2)
        ref = model.rhs(q[None], steer[None], cur[None], None, None, brake[None])[0]
        got = point.rhs(cm, q, steer, cur, None, brake)
        scale = np.maximum(np.abs(ref), 1e-3 * np.max(np.abs(ref)) + 1e-300)
        assert np.all(np.abs(ref - got) <= 1e-12 * scale), k


def _estop(engine, abs_slip=None, drag=True):
    """Drive at 12 A for 1.5 s, then currents off and 100 N m brakes on every wheel (they lock; or anti-lock ones)."""
    spec = mf_slipping(rolling=False, abs_slip=abs_slip, drag=drag)
    names = [u.name for u in spec.units]
    sched = Schedule(
        current_A={n: Signal.step(0.0, time_s=1.5, before=12.0) for n in names},
        brake_Nm={n: Signal.step(100.0, time_s=1.5) for n in names},
    )
    return spec, names, engines.simulate(spec, sched, engine=engine, duration_s=3.0, output_dt_s=0.005)


def _sliding_mu(spec, kappa=-1.0):
    """The locked wheels' friction: at kappa = -1 and no side slip, mu |sin(C_x atan(B_x kappa - E_x (B_x kappa - atan B_x
    kappa)))| with B_x = C_kappa / (C_x mu F_z0) (the pure-slip formula; its weighting is 1), averaged over the static loads
    (which stay: the load model is static)."""
    a = Model(spec).arr
    t = spec.units[0].tyre
    Bk = t.slip_stiffness_N / (t.shape_Cx * t.mu * a.F_static) * kappa
    s = np.abs(np.sin(t.shape_Cx * np.arctan(Bk - t.curvature_Ex * (Bk - np.arctan(Bk)))))
    return t.mu * float(np.sum(a.F_static * s) / np.sum(a.F_static))


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_locked_wheels_slide_at_the_formulas_sliding_friction(engine):
    """Locked wheels of a Magic Formula tyre slide at its kappa = -1 friction (below the peak mu): d = v0^2 / (2 mu_s g) from the
    lock, within 0.5 % (as the brush tyre's v0^2 / (2 mu g))."""
    spec, names, tr = _estop(engine)
    assert spec.load.model == "static"
    mu_s = _sliding_mu(spec)
    assert 0.3 < mu_s / 0.1 < 0.8  # well below the peak
    t, u, X = tr["time_s"], tr["u_mps"], tr["X_m"]
    locked = np.all([np.abs(0.075 * tr[f"{n}.omega_radps"]) < 0.01 * np.abs(u) for n in names], axis=0) & (t > 1.5) & (u > 0.05)
    k0 = int(np.flatnonzero(locked)[0])
    stop = int(np.flatnonzero((t > t[k0]) & (u < 1e-6))[0])
    k1 = k0 + max(1, (stop - k0) // 2)
    # A braked wheel is not quite still: it turns where the brake's regularised torque balances the tyre's, kappa = -1 + R omega /
    # u. The brush tyre is flat there; this one's slope d ln F / d kappa bounds what that creep moves the deceleration.
    creep = max(float(np.max(np.abs(0.075 * tr[f"{n}.omega_radps"][k0:k1] / u[k0:k1]))) for n in names)
    slope = abs(math.log(_sliding_mu(spec, -1.0 + 1e-4) / mu_s)) / 1e-4
    assert creep < 1e-2 and slope < 0.2
    assert (u[k0] - u[k1]) / (t[k1] - t[k0]) == pytest.approx(mu_s * GRAVITY_MPS2, rel=1e-6 + slope * creep)
    assert X[-1] - X[k0] == pytest.approx(u[k0] ** 2 / (2 * mu_s * GRAVITY_MPS2), rel=0.005)


def test_anti_lock_near_the_peak_stops_shorter_than_locked_wheels():
    """A tyre whose force peaks (the Magic Formula's at kappa ~ 0.02 here) brakes harder held near the peak: the anti-lock stop
    is shorter than the locked one and not shorter than the peak friction allows, v0^2 / (2 mu g) from the brakes. Without the
    motors' drag: four_ds's geared motors (D N^2 = 2.2 N m s/rad) brake a released wheel past the peak by themselves at mu 0.1."""
    _, _, locked = _estop("analytic", drag=False)
    _, names, held = _estop("analytic", abs_slip=0.015, drag=False)
    brake = np.searchsorted(locked["time_s"], 1.5)

    def mu_effective(tr):  # from the brakes to the stop: v0^2 / (2 g d)
        return tr["u_mps"][brake] ** 2 / (2 * GRAVITY_MPS2 * (tr["X_m"][-1] - tr["X_m"][brake]))

    mu_locked, mu_held = mu_effective(locked), mu_effective(held)
    print(f"effective mu from the brakes: locked {mu_locked:.4f}, anti-lock {mu_held:.4f}, peak 0.1")
    assert 1.25 * mu_locked < mu_held <= 0.1
    assert math.isclose(held["u_mps"][-1], 0.0, abs_tol=1e-6)
