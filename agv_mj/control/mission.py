"""The figures a designer signs off for a tracking run: energy, motor duty, steering rate, wheel loads.

From a :class:`~agv_mj.control.run.TrackRun` (currents held over each control
period ``T``, the wheel spins, steering angles and normal loads measured at
its start) and the vehicle's motor data. Per driven motor:

* mechanical power at the motor ``P = K_T I N omega`` [W]: ``drawn_J`` is its
  positive part integrated over the run, ``regenerated_J`` its negative part
  (the motor braking, as a generator); the integral is the sum over periods
  of ``P(t_k) T`` (a period's spin change is not followed: an O(T) error);
* electrical power ``I (R_a I + k_e N omega)`` where the file gives
  ``resistance_ohm`` and ``back_emf_Vs_per_rad`` (else ``null``), with the
  copper loss ``R_a I^2``;
* current and wheel torque ``K_T N I``: peak and RMS, against
  ``rated_current_A`` (RMS) and ``peak_current_A`` (peak) where given.

Per steered unit the peak steering rate (the commanded angle's change per
period) against the steering motor's no-load speed; per wheel the smallest and
largest normal load; per wheel with a friction-limited tyre (``tyre.mu``, or a
floor patch's under it) the largest friction use ``sqrt(F_lat^2 + F_long^2) / (mu F_z)`` of an analytic run
(``null`` without such a tyre, and on MuJoCo, whose closed loop does not record
its law's forces). Every figure's name carries its unit.
"""

from __future__ import annotations

import numpy as np


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x))) if len(x) else 0.0


def _ratio(x: float, limit: float | None) -> float | None:
    return None if limit is None else float(x / limit)


def mission_figures(run, spec) -> dict:
    """The figures of ``run`` (a ``TrackRun`` of ``spec``'s vehicle) as JSON-ready data (see module docstring)."""
    t = run.time_s
    T = float(t[1] - t[0]) if len(t) > 1 else 0.0
    k = max(len(t) - 1, 0)  # periods: the inputs of sample j are held until sample j + 1
    motors, drawn, regen = {}, 0.0, 0.0
    for i, u in enumerate(spec.units):
        if not u.driven:
            continue
        m = u.motor
        I, w = run.current[:k, i], run.omega[:k, i]
        P = m.torque_constant_Nm_per_A * I * m.gear_ratio * w
        e_in, e_out = float(np.sum(np.maximum(P, 0.0)) * T), float(np.sum(np.maximum(-P, 0.0)) * T)
        drawn, regen = drawn + e_in, regen + e_out
        torque = m.torque_constant_Nm_per_A * m.gear_ratio * I
        fig = {
            "mechanical_drawn_J": e_in,
            "mechanical_regenerated_J": e_out,
            "peak_current_A": float(np.max(np.abs(I))) if k else 0.0,
            "rms_current_A": _rms(I),
            "peak_wheel_torque_Nm": float(np.max(np.abs(torque))) if k else 0.0,
            "rms_wheel_torque_Nm": _rms(torque),
        }
        fig["rms_current_over_rated"] = _ratio(fig["rms_current_A"], m.rated_current_A)
        fig["peak_current_over_peak"] = _ratio(fig["peak_current_A"], m.peak_current_A)
        if m.resistance_ohm is not None and m.back_emf_Vs_per_rad is not None:
            Pe = I * (m.resistance_ohm * I + m.back_emf_Vs_per_rad * m.gear_ratio * w)
            fig["electrical_drawn_J"] = float(np.sum(np.maximum(Pe, 0.0)) * T)
            fig["electrical_regenerated_J"] = float(np.sum(np.maximum(-Pe, 0.0)) * T)
            fig["copper_loss_J"] = float(np.sum(m.resistance_ohm * I * I) * T)
        else:
            fig["electrical_drawn_J"] = fig["electrical_regenerated_J"] = fig["copper_loss_J"] = None
        motors[u.name] = fig
    steering = {}
    for i, u in enumerate(spec.units):
        if u.steered:
            rate = float(np.max(np.abs(np.diff(run.steer[:, i])))) / T if k else 0.0
            limit = u.steer_motor.no_load_speed_rad_per_s if u.steer_motor is not None else None
            steering[u.name] = {"peak_steering_rate_radps": rate, "over_no_load_speed": _ratio(rate, limit)}
    loads = {}
    if run.F_z is not None and np.all(np.isfinite(run.F_z)):
        for i, u in enumerate(spec.units):
            loads[u.name] = {"min_normal_load_N": float(np.min(run.F_z[:, i])), "max_normal_load_N": float(np.max(run.F_z[:, i]))}
    distance = float(np.sum(np.hypot(*np.diff(run.point_xy, axis=0).T))) if len(t) > 1 else 0.0
    return {
        "duration_s": float(t[-1]) if len(t) else 0.0,
        "distance_m": distance,
        "mechanical_drawn_J": drawn,
        "mechanical_regenerated_J": regen,
        "mechanical_drawn_per_metre_J_per_m": drawn / distance if distance > 0 else None,
        "motors": motors,
        "steering": steering,
        "wheel_loads": loads,
        "friction_use": _friction_use(run, spec),
    }


def _friction_use(run, spec) -> dict | None:
    """Per wheel with a friction-limited tyre, ``max sqrt(F_lat^2 + F_long^2) / (mu F_z)`` over the run (a lifted wheel: its force over 0
    load is not counted)."""
    if run.ground_forces is None:
        return None
    out = {}
    for i, u in enumerate(spec.units):
        if u.tyre is None or u.tyre.mu == 0:
            continue
        F = np.hypot(run.ground_forces[:, 0, i], run.ground_forces[:, 1, i])
        mu = u.tyre.mu if run.floor_mu is None else run.floor_mu[:, i]  # a patched floor's under the wheel
        cap = mu * run.F_z[:, i]
        use = np.where(cap > 0, F / np.where(cap > 0, cap, 1.0), 0.0)
        out[u.name] = {"max_friction_use": float(np.max(use)) if len(use) else 0.0}
    return out
