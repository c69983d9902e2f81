"""The thesis's bookkeeping for a vehicle (its Table 4.2) plus its kinematic class.

Counting (thesis eq. 2.1, 4.1, ch. 5.1, Table 4.2):

* ``N_var = n_d + n_s + 2 n_ds`` steering and power variables;
* ``N_R = (n_d + n_ds) - DOF`` redundant control variables once the two
  kinematic constraints fix wheel speeds and steering angles. A negative value
  means the currents alone cannot set every DOF (the steering angles supply the
  rest); the thesis reports such vehicles as having "no redundancy", so the
  reported ``N_R`` is ``max(0, .)`` and the signed value is kept too;
* ODE order: body velocities plus pose, ``DOF + 3`` (``+1`` roll angle at
  4 DOF): 6 at 3 DOF and 8 at 4 DOF as the thesis states; 5 at 2 DOF (u, r with
  X, Y, theta), where the thesis states none. agv-mj's own state adds the
  second-order swivel of every caster (docs/model.md, caster angle): ``+ 2 n_c``.

Kinematic class (Campion, Bastin & d'Andrea-Novel, "Structural properties and
classification of kinematic and dynamic models of wheeled mobile robots",
IEEE Trans. Robotics and Automation 12(1), 1996): degree of mobility
``delta_m = 3 - rank C1*(beta_s)`` and steerability ``delta_s = rank C1s(beta_s)``
where C1* stacks the no-side-slip rows of the fixed wheels (C1f) and of the
centred steered wheels (C1s). A steered wheel counts as centred when the
steering rate does not move its contact point across the wheel plane: Type A
(offset perpendicular to the plane) always, Type B only with Delta = 0. Casters
and off-centred steered wheels add no constraint. Steering angles are chosen
so that the vehicle can move (rank C1* <= 2), which gives
``delta_s = min(rank C1s generic, 2 - rank C1f)``.
"""

from __future__ import annotations

import math

import numpy as np

from agv_mj.formats.forces import has_slip
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.vehicle import loads


def _no_slip_row(x: float, y: float, heading: float) -> np.ndarray:
    """Row r with r @ (u, v, yaw rate) = lateral velocity of point (x, y) across a wheel at ``heading``."""
    nx, ny = -math.sin(heading), math.cos(heading)
    return np.array([nx, ny, x * ny - y * nx])


def _centred(u) -> bool:
    return u.steering.type == "A" or u.steering.effective_offset_m == 0.0


def kinematic_class(spec: VehicleSpec, *, seed: int = 0) -> dict:
    """``delta_m``, ``delta_s``, their ranks and where the ICR can lie."""
    fixed = [_no_slip_row(*u.wheel_centre_xy(0.0), 0.0) for u in spec.units if u.kind == "driving"]
    steered_units = [u for u in spec.units if u.steered and _centred(u)]
    rank_f = int(np.linalg.matrix_rank(np.array(fixed), tol=1e-9)) if fixed else 0
    # Generic steering angles give the structural rank of C1s.
    rng = np.random.default_rng(seed)
    rank_s_generic = 0
    if steered_units:
        rows = []
        for u in steered_units:
            a = rng.uniform(-1.0, 1.0)
            rows.append(_no_slip_row(*u.wheel_centre_xy(a), a))
        rank_s_generic = int(np.linalg.matrix_rank(np.array(rows), tol=1e-9))
    if rank_f >= 2:
        # Fixed wheels alone already restrict motion to (at most) one rotation
        # centre; steering cannot add mobility (outside Campion's five types).
        delta_s = 0
        delta_m = 3 - rank_f
    else:
        delta_s = min(rank_s_generic, 2 - rank_f)
        delta_m = 3 - rank_f - delta_s
    if rank_f == 3:
        icr = "none: the fixed wheels' axes do not meet, the vehicle cannot move without slip"
    elif rank_f == 2:
        xs = {round(u.wheel_centre_xy(0.0)[0], 9) for u in spec.units if u.kind == "driving"}
        icr = (
            "at infinity only: parallel fixed axles, it can only translate without slip (skid steer turns by slipping)"
            if len(xs) > 1
            else "one fixed point where the fixed wheels' axes meet"
        )
    elif rank_f == 1:
        icr = "anywhere on the common axis of the fixed wheels" + (" (the steered wheels are aimed at it)" if steered_units else "")
    else:
        icr = "anywhere in the plane"
    return {
        "delta_m": delta_m,
        "delta_s": delta_s,
        "type": f"({delta_m},{delta_s})",
        "rank_C1f": rank_f,
        "rank_C1s_generic": rank_s_generic,
        "icr": icr,
        "campion_type": delta_m + delta_s >= 2 and delta_m >= 1 and delta_s <= 2 and rank_f <= 1,
    }


def counts(spec: VehicleSpec) -> dict:
    """Table 4.2 bookkeeping: numbers of units, variables, redundancy, ODE order."""
    n_d, n_s, n_ds, n_c = (spec.count(k) for k in ("driving", "steering", "driving_steering", "caster"))
    dof = spec.dof
    nr_signed = n_d + n_ds - dof
    return {
        "n": len(spec.units),
        "n_d": n_d,
        "n_s": n_s,
        "n_ds": n_ds,
        "n_c": n_c,
        "dof": dof,
        "N_var": n_d + n_s + 2 * n_ds,
        "N_R": max(0, nr_signed),
        "N_R_signed": nr_signed,
        "control_variables": n_d + n_ds,
        "ode_order": dof + 3 + (dof == 4),
        "state_dimension": dof + 3 + (dof == 4) + 2 * n_c + sum(has_slip(u.tyre) for u in spec.units),
    }


def describe(spec: VehicleSpec) -> dict:
    """Everything ``agv-mj describe`` prints, as plain JSON-ready data."""
    b = spec.body
    F = loads.static_loads(spec)
    pts = loads.contact_points(spec)
    units = []
    for i, (u, f, p) in enumerate(zip(spec.units, F, pts), start=1):
        psi0 = u.caster.initial_angle_rad if u.kind == "caster" else 0.0
        units.append(
            {
                "index": i,
                "name": u.name,
                "kind": u.kind,
                "steering_type": u.steering.type if u.steering else None,
                "joint_A_m": list(u.position_m),
                "joint_A_height_m": u.joint_a_height_m,
                "wheel_centre_m": [float(p[0]), float(p[1]), u.radius_m],
                "initial_angle_rad": psi0,
                "wheel_centre_initial_m": [*(float(x) for x in u.wheel_centre_xy(psi0)), u.radius_m],
                "offset_m": u.offset_m,
                "radius_m": u.radius_m,
                "mass_kg": u.mass_kg,
                "load_N": float(f),
                "load_share": float(f / spec.weight_N),
            }
        )
    m_units = sum(u.mass_kg for u in spec.units)
    residual = loads.moment_residual(spec)
    return {
        "name": spec.name,
        "source": spec.source,
        "source_frame": spec.source_frame,
        "counts": counts(spec),
        "poses": {
            "wheel_centre_m": "every steering and swivel angle 0: the reference pose, in which the loads are computed",
            "wheel_centre_initial_m": "each caster at its initial_angle_rad, steered units at 0: the pose every run starts from",
        },
        "units": units,
        "load": {
            "model": spec.load.model,
            "statically_indeterminate": loads.is_statically_indeterminate(spec),
            "wheel_axes": len(loads.axles(spec)),
            "explicit_shares": spec.load.shares is not None,
            "weight_N": spec.weight_N,
            "residual_pitch_moment_Nm": float(residual[1]),
            "residual_roll_moment_Nm": float(residual[2]),
        },
        "mass": {
            "total_kg": b.mass_kg,
            "sprung_kg": b.sprung_mass_kg,
            "unsprung_kg": b.mass_kg - b.sprung_mass_kg,
            "units_kg": m_units,
            "main_body_kg": b.mass_kg - m_units - b.sprung_mass_kg,
            "cg_height_m": b.cg_height_m,
            "I_z_kgm2": b.yaw_inertia_kgm2,
            "I_x_kgm2": b.roll_inertia_kgm2,
            "I_xz_kgm2": b.roll_yaw_product_kgm2,
        },
        "kinematics": kinematic_class(spec),
    }


def format_text(d: dict) -> str:
    """Human-readable report of :func:`describe`."""
    c, ld, m, k = d["counts"], d["load"], d["mass"], d["kinematics"]
    lines = [f"{d['name']}  ({d['source']}, written in the {d['source_frame']} frame; shown in ISO 8855: x fwd, y left)", ""]
    hdr = (
        f"{'#':>2}  {'name':<20} {'kind':<17} {'type':<4} {'A x[m]':>7} {'A y[m]':>7} {'A z[m]':>6} "
        f"{'d[m]':>6} {'R[m]':>6} {'mass':>7} {'Fz[N]':>9} {'share':>6}"
    )
    lines += [hdr, "-" * len(hdr)]
    for u in d["units"]:
        lines.append(
            f"{u['index']:>2}  {u['name']:<20} {u['kind']:<17} {u['steering_type'] or '-':<4} "
            f"{u['joint_A_m'][0]:>7.3f} {u['joint_A_m'][1]:>7.3f} {u['joint_A_height_m']:>6.3f} {u['offset_m']:>6.3f} "
            f"{u['radius_m']:>6.3f} {u['mass_kg']:>7.2f} {u['load_N']:>9.2f} {u['load_share']:>6.3f}"
        )
    nr_note = "" if c["N_R_signed"] >= 0 else f" (currents alone are {-c['N_R_signed']} short of the DOF; steering supplies the rest)"
    lines += [
        "",
        f"units            n = {c['n']}: n_d = {c['n_d']}, n_s = {c['n_s']}, n_ds = {c['n_ds']}, n_c = {c['n_c']}",
        f"DOF              {c['dof']}",
        f"N_var            {c['N_var']}  (n_d + n_s + 2 n_ds, thesis eq. 2.1)",
        f"N_R              {c['N_R']}  ((n_d + n_ds) - DOF = {c['N_R_signed']}){nr_note}",
        f"ODE order        {c['ode_order']}  (body velocities + pose); agv-mj state dimension {c['state_dimension']} "
        f"(+2 per caster swivel, +1 per wheel that slips: its spin)",
        f"load model       {ld['model']}; layout on {ld['wheel_axes']} wheel axes is "
        + ("statically INDETERMINATE" if ld["statically_indeterminate"] else "statically determinate")
        + (" (explicit shares)" if ld["explicit_shares"] else ""),
        f"load residual    pitch {ld['residual_pitch_moment_Nm']:.3f} N m, roll {ld['residual_roll_moment_Nm']:.3f} N m"
        + (
            "  (the assumed loads do not balance the weight about the mass centre)"
            if max(abs(ld["residual_pitch_moment_Nm"]), abs(ld["residual_roll_moment_Nm"])) > 1e-6
            else ""
        ),
        f"mass             total {m['total_kg']:.2f} kg = main body {m['main_body_kg']:.2f} + units "
        f"{m['units_kg']:.2f} + sprung {m['sprung_kg']:.2f}; "
        f"CG height {m['cg_height_m']:.3f} m",
        f"inertia          I_z {m['I_z_kgm2']:.4g}, I_x {m['I_x_kgm2']:.4g}, I_xz {m['I_xz_kgm2']:.4g} kg m^2",
        f"kinematic class  (delta_m, delta_s) = {k['type']}  (Campion, Bastin & d'Andrea-Novel 1996)"
        + ("" if k["campion_type"] else "  -- outside the five non-degenerate types"),
        f"ICR              {k['icr']}",
    ]
    return "\n".join(lines)
