"""Running a compiled vehicle: the whole run in MuJoCo's compiled loop, and the per-step reference loop.

Both paths step at the nominal times ``t_k = k dt`` with the controls of those
times and take the trace from the model's sensors at the output times
(:mod:`agv_mj.mujoco.build`, ``add_sensors``), so they give the same trace bit
for bit (a test holds them to it):

* :func:`run_compiled` (the native plugin): every control of the run is one
  array computed before it starts (the signals are evaluated on arrays of
  times), and ``mujoco.rollout`` steps through it in chunks, each one from a
  change of an ideal steering angle (which turns a fork in the model) to the
  next; the warm start carries over between chunks;
* :func:`run_reference` (any law; the Python law needs it): ``mj_step`` from
  Python, one step at a time.

After each chunk MuJoCo's warnings are read: an instability or a bad value
stops the run with an error that names the time and the quantity.
"""

from __future__ import annotations

import contextlib

import mujoco
import numpy as np
from mujoco import rollout

from agv_mj.errors import EngineError
from agv_mj.formats.trace import Trace
from agv_mj.vehicle import wheel_law

# MuJoCo's warnings that make a run meaningless, and what to do about each.
WARNINGS = {
    mujoco.mjtWarning.mjWARN_BADQACC: ("a non-finite acceleration", "the model went unstable: shorten timestep_s, or check the vehicle's stiffness, masses and servo gains"),
    mujoco.mjtWarning.mjWARN_BADQVEL: ("a non-finite or huge velocity", "shorten timestep_s, or check the vehicle's stiffness and masses"),
    mujoco.mjtWarning.mjWARN_BADQPOS: ("a non-finite or huge position", "shorten timestep_s, or check the inputs"),
    mujoco.mjtWarning.mjWARN_BADCTRL: ("a non-finite control", "check the inputs (a signal gives NaN or inf)"),
    mujoco.mjtWarning.mjWARN_CONTACTFULL: ("the contact buffer overflowed", "a model error: report it"),
    mujoco.mjtWarning.mjWARN_CNSTRFULL: ("the constraint buffer overflowed", "a model error: report it"),
}


@contextlib.contextmanager
def captured_warnings():
    """MuJoCo's warnings collected into a list while the block runs, instead of printed and appended to
    ``MUJOCO_LOG.TXT`` in the working directory (MuJoCo's default); the previous handler is restored."""
    caught: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(caught.append)
    try:
        yield caught
    finally:
        mujoco.set_mju_user_warning(previous)


def check_joint_ranges(sim, qpos: np.ndarray, t: np.ndarray, tol_rad: float = 0.02) -> None:
    """Refuse a run in which a limited joint (a servo-steered unit's column) went beyond its range by more than ``tol_rad``."""
    m = sim.model
    for j in range(m.njnt):
        if not m.jnt_limited[j] or m.jnt_type[j] not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            continue
        lo, hi = m.jnt_range[j]
        q = qpos[:, m.jnt_qposadr[j]]
        over = np.maximum(lo - q, q - hi)
        k = int(np.argmax(over))
        if over[k] > tol_rad:
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
            raise EngineError(
                f"MuJoCo's joint {name} reached {q[k]:.4g} at t = {t[k]:.4g} s, beyond its range [{lo:.4g}, {hi:.4g}]: "
                "the steering servo is too stiff for this step (shorten timestep_s) or the command leaves the range"
            )


def check_warnings(d: mujoco.MjData, t: float) -> None:
    """Raise :class:`EngineError` for any of :data:`WARNINGS` that MuJoCo raised (then clear the counters)."""
    for w, (what, fix) in WARNINGS.items():
        info = d.warning[int(w)]
        if info.number:
            raise EngineError(f"MuJoCo stopped the run before t = {t:.4g} s: {what} (warning {w.name}, {info.number} times, index {info.lastinfo}); {fix}")


def _unwrapped(a: np.ndarray) -> np.ndarray:
    return np.unwrap(a, axis=0)


def trace_from_sensors(sim, sens: np.ndarray, ctrl: np.ndarray, F_z: np.ndarray, t: np.ndarray, states: dict | None = None) -> Trace:
    """The trace from the sensor rows ``sens`` (``(k, nsensordata)``), controls ``(k, nu)`` and loads ``(k, n)`` at the output times ``t``."""
    col = sim.sensor_columns
    g = lambda name: sens[:, col[name]]  # noqa: E731
    pos, quat, lin, ang = g("origin_pos"), g("chassis_quat"), g("origin_linvel"), g("origin_angvel")
    w, x, y, z = quat.T
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    p = np.zeros(len(t))
    if "roll_angle" in col:
        roll = roll + g("roll_angle")[:, 0]
        p = g("roll_rate")[:, 0]
    cy, sy = np.cos(yaw), np.sin(yaw)
    body = {
        "X_m": pos[:, 0], "Y_m": pos[:, 1], "yaw_rad": yaw, "roll_rad": roll,
        "u_mps": cy * lin[:, 0] + sy * lin[:, 1], "v_mps": -sy * lin[:, 0] + cy * lin[:, 1], "p_radps": p, "r_radps": ang[:, 2],
    }
    names = [u.name for u in sim.spec.units]
    axis = np.stack([g(f"{u}_axis") for u in names], axis=1)  # (k, n, 3)
    vB = np.stack([g(f"{u}_linvel") for u in names], axis=1)
    om = np.stack([g(f"{u}_angvel") for u in names], axis=1)
    spin = np.stack([g(f"{u}_spin")[:, 0] for u in names], axis=1)
    hn = np.hypot(axis[..., 0], axis[..., 1])
    hx, hy = axis[..., 1] / hn, -axis[..., 0] / hn
    R = sim.law.R
    # Contact material point: v_C = v_B + omega x (0, 0, -R).
    vCx, vCy = vB[..., 0] - om[..., 1] * R, vB[..., 1] + om[..., 0] * R
    v_long, v_lat = hx * vB[..., 0] + hy * vB[..., 1], -hy * vB[..., 0] + hx * vB[..., 1]
    law, eps = sim.law.law, sim.law.v_eps
    alpha = wheel_law.slip_angle(v_long, v_lat, eps, law)
    F_lat = wheel_law.lateral_force(alpha, sim.law.C_alpha) + wheel_law.coulomb_side_force(v_lat, F_z, sim.law.k_cn, eps, law)
    heading = np.arctan2(hy, hx) - yaw[:, None]
    per = {
        "slip_rad": alpha, "F_lat_N": F_lat, "F_long_N": -sim.law.c_slip * (hx * vCx + hy * vCy), "F_z_N": F_z, "omega_radps": spin,
        "steer_rad": _unwrapped(np.arctan2(np.sin(heading), np.cos(heading))), "current_A": sim.currents(ctrl, spin),
    }
    body["yaw_rad"] = _unwrapped(body["yaw_rad"])
    return Trace.from_arrays(t, body, per, names, "mujoco", sim.meta, states)


def _samples(sim, duration_s: float, output_dt_s: float):
    dt = sim.model.opt.timestep
    n_out = int(round(duration_s / output_dt_s))
    per_out = max(1, int(round(output_dt_s / dt)))
    return dt, n_out, per_out


MAX_CHUNK_STEPS = 2000  # one rollout call's rows of state and sensors: a buffer reused for every chunk


def run_compiled(sim, schedule, duration_s: float, *, output_dt_s: float = 0.01, progress=None) -> Trace:
    """The run in ``mujoco.rollout`` chunks over precomputed controls (the plugin law; see module docstring).

    A chunk runs from one change of an ideal steering angle (which turns a fork
    in the model) to the next, at most :data:`MAX_CHUNK_STEPS` steps; the
    rollout's sensor rows at the output steps are the trace's samples (the
    sensors of step ``k`` are those of the state at ``t_k`` under its controls),
    the loads the plugin state before those steps.
    """
    if sim.force_law != "plugin":
        raise EngineError("the compiled runner needs the native plugin law; the Python law runs in run_reference")
    m = sim.model
    dt, n_out, per_out = _samples(sim, duration_s, output_dt_s)
    K = n_out * per_out
    ctrl, ideal = sim.controls(schedule, np.arange(K + 1) * dt)
    starts = {0}
    if ideal.shape[1]:
        starts |= set((np.flatnonzero(np.any(ideal[1:K] != ideal[: K - 1], axis=1)) + 1).tolist())
    starts = sorted(starts)
    bounds = []
    for c, k0 in enumerate(starts):
        k1 = starts[c + 1] if c + 1 < len(starts) else K
        bounds += [(k, min(k + MAX_CHUNK_STEPS, k1)) for k in range(k0, k1, MAX_CHUNK_STEPS)]
    d = sim.initial_data()
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros(mujoco.mj_stateSize(m, full))
    mujoco.mj_getState(m, d, state, full)
    sens = np.zeros((n_out + 1, m.nsensordata))
    F_z = np.zeros((n_out + 1, sim.law.n))
    qpos = np.zeros((n_out + 1, m.nq))
    done = 0
    ctrl = np.ascontiguousarray(ctrl)
    spec_ctrl = int(mujoco.mjtState.mjSTATE_CTRL)
    longest = max((k1 - k0 for k0, k1 in bounds), default=0)
    st_buf, sd_buf = np.empty((1, longest, state.size)), np.empty((1, longest, m.nsensordata))
    with rollout.Rollout(nthread=0) as pool:
        for k0, k1 in bounds:
            sim.set_ideal(m, ideal[k0])
            st, sd = st_buf[:, : k1 - k0], sd_buf[:, : k1 - k0]
            # Shapes are exact here, so the wrapper's checks are skipped: they cost more than a short chunk.
            pool.rollout([m], [d], state[None].copy(), ctrl[None, k0:k1], skip_checks=True, nstep=k1 - k0, control_spec=spec_ctrl,
                         initial_warmstart=d.qacc_warmstart[None].copy(), state=st, sensordata=sd)
            state = _chunk_samples(sim, d, st, sd, state, k0, k1, per_out, dt, sens, F_z, qpos)
            if progress is not None and k1 // (50 * per_out) > done:
                done = k1 // (50 * per_out)
                progress(k1 / K)
    # The last sample: the final state with the controls of that time.
    F_z[n_out] = state_plugin(sim, state)
    qpos[n_out] = state[1 : 1 + m.nq]
    d.ctrl[:] = ctrl[K]
    sim.set_ideal(m, ideal[K])
    mujoco.mj_forward(m, d)
    sens[n_out] = d.sensordata
    if progress is not None:
        progress(1.0)
    states = {"qpos": qpos, "ideal": ideal[::per_out].copy()}
    t_out = np.arange(n_out + 1) * per_out * dt
    check_joint_ranges(sim, qpos, t_out)
    return trace_from_sensors(sim, sens, ctrl[:: per_out], F_z, t_out, states)


def _chunk_samples(sim, d, st, sd, state, k0, k1, per_out, dt, sens, F_z, qpos) -> np.ndarray:
    """Check a chunk's warnings, keep its output steps' sensors and loads; returns the state at its end."""
    check_warnings(d, k1 * dt)
        # Output steps inside the chunk: their sensors, and the loads the plugin held before them.
    first = -(-k0 // per_out) * per_out
    ks = np.arange(first, k1, per_out)
    if len(ks):
        sens[ks // per_out] = sd[0, ks - k0]
        before = np.where(ks > k0, ks - k0 - 1, -1)
        rows = np.where((before >= 0)[:, None], st[0, np.maximum(before, 0)], state[None])  # the states at the output steps
        F_z[ks // per_out] = rows[:, sim.plugin_offset + sim.plugin_state]
        qpos[ks // per_out] = rows[:, 1 : 1 + sim.model.nq]
    return st[0, -1].copy()  # the buffer is reused by the next chunk


def state_plugin(sim, state: np.ndarray) -> np.ndarray:
    """The cached normal loads (the plugin's state) inside a full physics state vector."""
    return state[sim.plugin_offset + sim.plugin_state]


def run_reference(sim, schedule, duration_s: float, *, output_dt_s: float = 0.01, progress=None) -> Trace:
    """One ``mj_step`` at a time from Python (the reference path; the Python law runs only here)."""
    m = sim.model
    dt, n_out, per_out = _samples(sim, duration_s, output_dt_s)
    K = n_out * per_out
    ctrl, ideal = sim.controls(schedule, np.arange(K + 1) * dt)
    d = sim.initial_data()
    sens = np.zeros((n_out + 1, m.nsensordata))
    F_z = np.zeros((n_out + 1, sim.law.n))
    qpos = np.zeros((n_out + 1, m.nq))

    def sample(j: int) -> None:
        d.ctrl[:] = ctrl[j * per_out]
        sim.set_ideal(m, ideal[j * per_out])
        mujoco.mj_forward(m, d)
        sens[j] = d.sensordata
        F_z[j] = sim.loads(d)
        qpos[j] = d.qpos

    with sim.stepping():
        sim.law.F_z = sim.law.F_static.copy()
        sample(0)
        for j in range(1, n_out + 1):
            for k in range((j - 1) * per_out, j * per_out):
                d.ctrl[:] = ctrl[k]
                sim.set_ideal(m, ideal[k])
                sim.step(d)
            check_warnings(d, j * per_out * dt)
            sample(j)
            if progress is not None and (j % 50 == 0 or j == n_out):
                progress(j / n_out)
    states = {"qpos": qpos, "ideal": ideal[::per_out].copy()}
    t_out = np.arange(n_out + 1) * per_out * dt
    check_joint_ranges(sim, qpos, t_out)
    return trace_from_sensors(sim, sens, ctrl[:: per_out], F_z, t_out, states)
