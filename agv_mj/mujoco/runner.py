"""Running a compiled vehicle: the whole run in MuJoCo's compiled loop, and the per-step reference loop.

Both paths step at the nominal times ``t_k = k dt`` with the controls of those
times and take the trace from the model's sensors at the output times
(:mod:`agv_mj.mujoco.sensors`, ``add_sensors``), so they give the same trace bit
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
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from agv_mj.errors import EngineError
from agv_mj.formats.trace import Trace
from agv_mj.mujoco.law import LawConstants, WheelLaw, installed
from agv_mj.vehicle import wheel_law

# MuJoCo's warnings that make a run meaningless, and what to do about each.
WARNINGS = {
    mujoco.mjtWarning.mjWARN_BADQACC: (
        "a non-finite acceleration",
        "the model went unstable: shorten timestep_s, or check the vehicle's stiffness, masses and servo gains",
    ),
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


@dataclass(frozen=True, kw_only=True)
class Controls:
    """Every control of a run at the step times: actuator controls ``(K + 1, nu)``, ideal steering angles ``(K + 1, n_ideal)``."""

    ctrl: np.ndarray
    ideal: np.ndarray


@dataclass(frozen=True, kw_only=True)
class Sampling:
    """A run's step ``dt`` and its output samples: ``n_out`` intervals of ``per_out`` steps."""

    dt: float
    n_out: int
    per_out: int

    @property
    def steps(self) -> int:
        return self.n_out * self.per_out

    @property
    def times(self) -> np.ndarray:
        return np.arange(self.n_out + 1) * self.per_out * self.dt


@dataclass(frozen=True, kw_only=True)
class Readout:
    """What the trace of a compiled model is made of: sensor columns, the law's constants, where the loads are, how currents follow from
    controls.
    """

    names: tuple
    sensor_columns: dict  # sensor name -> slice of sensordata
    constants: LawConstants
    plugin_state: np.ndarray | None  # the loads' places in plugin_state (native law), else None
    plugin_offset: int  # where plugin_state starts in a full physics state vector
    drive_column: np.ndarray  # (n,) each unit's drive actuator, -1 for none
    voltage_driven: np.ndarray  # (n,) bool: the control is a voltage
    back_emf: np.ndarray  # (n,) k_e N of the voltage-driven units [V s/rad]
    resistance: np.ndarray  # (n,) R_a of the voltage-driven units [ohm]
    meta: dict

    def currents(self, ctrl: np.ndarray, spin: np.ndarray) -> np.ndarray:
        """Motor currents ``(k, n)`` from controls ``(k, nu)`` and wheel spins ``(k, n)`` (voltage drive: ``(V - k_e N omega) / R_a``)."""
        cur = np.zeros(spin.shape)
        for i, a in enumerate(self.drive_column):
            if a >= 0:
                c = ctrl[:, a]
                if self.voltage_driven[i]:
                    c = (c - self.back_emf[i] * spin[:, i]) / self.resistance[i]
                cur[:, i] = c
        return cur

    def loads(self, d: mujoco.MjData, law: WheelLaw | None) -> np.ndarray:
        """The normal loads [N] the law uses at data ``d``: the Python law's cache, else the plugin's state."""
        return law.F_z.copy() if law is not None else d.plugin_state[self.plugin_state].copy()

    def state_loads(self, state: np.ndarray) -> np.ndarray:
        """The cached normal loads (the plugin's state) inside full physics state vectors."""
        return state[..., self.plugin_offset + self.plugin_state]


def check_joint_ranges(m: mujoco.MjModel, qpos: np.ndarray, t: np.ndarray, tol_rad: float = 0.02) -> None:
    """Refuse a run in which a limited joint (a servo-steered unit's column) went beyond its range by more than ``tol_rad``."""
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
            raise EngineError(
                f"MuJoCo stopped the run before t = {t:.4g} s: {what} (warning {w.name}, {info.number} times, index {info.lastinfo}); {fix}"
            )


def _unwrapped(a: np.ndarray) -> np.ndarray:
    return np.unwrap(a, axis=0)


def trace_from_sensors(
    readout: Readout, sens: np.ndarray, ctrl: np.ndarray, F_z: np.ndarray, t: np.ndarray, states: dict | None = None
) -> Trace:
    """The trace from the sensor rows ``sens`` (``(k, nsensordata)``), controls ``(k, nu)`` and loads ``(k, n)`` at the output times ``t``.

    The force columns are the law's (:mod:`agv_mj.vehicle.wheel_law`) at the
    sensed wheel velocities and the given loads: ``tests/test_mujoco.py``
    holds them to the Python law's forces at the same states.
    """
    col = readout.sensor_columns
    g = lambda name: sens[:, col[name]]  # noqa: E731
    pos, quat, lin, ang = g("origin_pos"), g("chassis_quat"), g("origin_velocity"), g("origin_rate")
    w, x, y, z = quat.T
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    p = np.zeros(len(t))
    if "roll_angle" in col:
        roll = roll + g("roll_angle")[:, 0]
        p = g("roll_rate")[:, 0]
    cy, sy = np.cos(yaw), np.sin(yaw)
    body = {
        "X_m": pos[:, 0],
        "Y_m": pos[:, 1],
        "yaw_rad": yaw,
        "roll_rad": roll,
        "u_mps": cy * lin[:, 0] + sy * lin[:, 1],
        "v_mps": -sy * lin[:, 0] + cy * lin[:, 1],
        "p_radps": p,
        "r_radps": ang[:, 2],
    }
    names = list(readout.names)
    axis = np.stack([g(f"{u}_axis") for u in names], axis=1)  # (k, n, 3)
    vB = np.stack([g(f"{u}_linvel") for u in names], axis=1)
    om = np.stack([g(f"{u}_angvel") for u in names], axis=1)
    spin = np.stack([g(f"{u}_spin")[:, 0] for u in names], axis=1)
    hn = np.hypot(axis[..., 0], axis[..., 1])
    hx, hy = axis[..., 1] / hn, -axis[..., 0] / hn
    c = readout.constants
    R = c.R
    # Contact point (the law's): the rim's lowest point, B + (R a_z n, -R cos(gamma)); the fork's point there
    # moves with the wheel's rotation less its spin, the wheel's material point with all of it.
    az = axis[..., 2]
    offx, offy, offz = R * az * -hy, R * az * hx, -R * np.sqrt(1 - az * az)
    wf = om - spin[..., None] * axis
    vPx, vPy = vB[..., 0] + (wf[..., 1] * offz - wf[..., 2] * offy), vB[..., 1] + (wf[..., 2] * offx - wf[..., 0] * offz)
    vCx, vCy = vB[..., 0] + (om[..., 1] * offz - om[..., 2] * offy), vB[..., 1] + (om[..., 2] * offx - om[..., 0] * offz)
    v_long, v_lat = hx * vPx + hy * vPy, -hy * vPx + hx * vPy
    law, eps = c.law, c.v_eps
    alpha = wheel_law.slip_angle(v_long, v_lat, eps, law)
    mu = c.mu
    if len(c.patches):  # the floor's friction at the contact points (the wheel centres' positions plus the law's offset)
        pos = np.stack([g(f"{u}_pos") for u in names], axis=1)
        mu = wheel_law.floor_mu(pos[..., 0] + offx, pos[..., 1] + offy, c.mu, c.patches)
    F_lat = wheel_law.lateral_force(alpha, c.C_alpha, F_z, mu, c.mf_C, c.mf_E, c.F_static) + wheel_law.coulomb_side_force(
        v_lat, F_z, c.k_cn, eps, law
    )
    heading = np.arctan2(hy, hx) - yaw[:, None]
    v_slip = hx * vCx + hy * vCy
    F_long = -c.c_slip * v_slip
    if np.any(c.C_kappa > 0):  # a slipping wheel's force is its tyre's (the law's)
        kappa = wheel_law.contact_slip_ratio(v_slip, v_long, eps, law)
        Fx, Fy = wheel_law.slipping_forces(kappa, v_lat, alpha, c.slip_tyre, F_z, mu, c.k_cn, eps, law)
        F_long, F_lat = np.where(c.C_kappa > 0, Fx, F_long), np.where(c.C_kappa > 0, Fy, F_lat)
    per = {
        "slip_rad": alpha,
        "F_lat_N": F_lat,
        "F_long_N": F_long,
        "F_z_N": F_z,
        "omega_radps": spin,
        "steer_rad": _unwrapped(np.arctan2(np.sin(heading), np.cos(heading))),
        "current_A": readout.currents(ctrl, spin),
    }
    body["yaw_rad"] = _unwrapped(body["yaw_rad"])
    return Trace.from_arrays(t, body, per, names, "mujoco", readout.meta, states)


MAX_CHUNK_STEPS = 2000  # one rollout call's rows of state and sensors: a buffer reused for every chunk


class _Samples:
    """The output rows of a run as it goes: sensors, loads and configuration at each output step."""

    def __init__(self, m: mujoco.MjModel, sampling: Sampling, n: int):
        k = sampling.n_out + 1
        self.sens, self.F_z, self.qpos = np.zeros((k, m.nsensordata)), np.zeros((k, n)), np.zeros((k, m.nq))

    def finish(self, m: mujoco.MjModel, controls: Controls, sampling: Sampling, readout: Readout) -> Trace:
        per_out = sampling.per_out
        states = {"qpos": self.qpos, "ideal": controls.ideal[::per_out].copy()}
        t_out = sampling.times
        check_joint_ranges(m, self.qpos, t_out)
        return trace_from_sensors(readout, self.sens, controls.ctrl[::per_out], self.F_z, t_out, states)


def _chunks(controls: Controls, K: int) -> list[tuple[int, int]]:
    """Step ranges ``[k0, k1)``: from one change of an ideal steering angle to the next, at most :data:`MAX_CHUNK_STEPS` long."""
    ideal = controls.ideal
    starts = {0}
    if ideal.shape[1]:
        starts |= set((np.flatnonzero(np.any(ideal[1:K] != ideal[: K - 1], axis=1)) + 1).tolist())
    starts = sorted(starts)
    bounds = []
    for c, k0 in enumerate(starts):
        k1 = starts[c + 1] if c + 1 < len(starts) else K
        bounds += [(k, min(k + MAX_CHUNK_STEPS, k1)) for k in range(k0, k1, MAX_CHUNK_STEPS)]
    return bounds


def run_compiled(
    m: mujoco.MjModel, d: mujoco.MjData, controls: Controls, sampling: Sampling, readout: Readout, forks, *, progress=None
) -> Trace:
    """The run in ``mujoco.rollout`` chunks over precomputed controls (the plugin law; see module docstring).

    ``d`` is the initial data. A chunk runs from one change of an ideal
    steering angle (``forks.set`` turns a fork in the model) to the next, at
    most :data:`MAX_CHUNK_STEPS` steps; the rollout's sensor rows at the
    output steps are the trace's samples (the sensors of step ``k`` are those
    of the state at ``t_k`` under its controls), the loads the plugin state
    before those steps.
    """
    if readout.plugin_state is None:
        raise EngineError("the compiled runner needs the native plugin law; the Python law runs in run_reference")
    dt, per_out, K = sampling.dt, sampling.per_out, sampling.steps
    bounds = _chunks(controls, K)
    ideal = controls.ideal
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros(mujoco.mj_stateSize(m, full))
    mujoco.mj_getState(m, d, state, full)
    out = _Samples(m, sampling, len(readout.names))
    done = 0
    ctrl = np.ascontiguousarray(controls.ctrl)
    spec_ctrl = int(mujoco.mjtState.mjSTATE_CTRL)
    longest = max((k1 - k0 for k0, k1 in bounds), default=0)
    st_buf, sd_buf = np.empty((1, longest, state.size)), np.empty((1, longest, m.nsensordata))
    with rollout.Rollout(nthread=0) as pool:
        for k0, k1 in bounds:
            forks.set(m, ideal[k0])
            st, sd = st_buf[:, : k1 - k0], sd_buf[:, : k1 - k0]
            # Shapes are exact here, so the wrapper's checks are skipped: they cost more than a short chunk.
            pool.rollout(
                [m],
                [d],
                state[None].copy(),
                ctrl[None, k0:k1],
                skip_checks=True,
                nstep=k1 - k0,
                control_spec=spec_ctrl,
                initial_warmstart=d.qacc_warmstart[None].copy(),
                state=st,
                sensordata=sd,
            )
            check_warnings(d, k1 * dt)
            _keep_chunk(out, readout, st[0], sd[0], state, k0, k1, per_out, m.nq)
            state = st[0, -1].copy()  # the buffer is reused by the next chunk
            if progress is not None and k1 // (50 * per_out) > done:
                done = k1 // (50 * per_out)
                progress(k1 / K)
    # The last sample: the final state with the controls of that time.
    n_out = sampling.n_out
    out.F_z[n_out] = readout.state_loads(state)
    out.qpos[n_out] = state[1 : 1 + m.nq]
    d.ctrl[:] = ctrl[K]
    forks.set(m, ideal[K])
    mujoco.mj_forward(m, d)
    out.sens[n_out] = d.sensordata
    if progress is not None:
        progress(1.0)
    return out.finish(m, controls, sampling, readout)


def _keep_chunk(
    out: _Samples, readout: Readout, st: np.ndarray, sd: np.ndarray, state: np.ndarray, k0: int, k1: int, per_out: int, nq: int
) -> None:
    """Keep a chunk's output steps: their sensors, and the loads and configuration of the states before them (``state``: the chunk's
    start).
    """
    first = -(-k0 // per_out) * per_out
    ks = np.arange(first, k1, per_out)
    if len(ks):
        out.sens[ks // per_out] = sd[ks - k0]
        before = np.where(ks > k0, ks - k0 - 1, -1)
        rows = np.where((before >= 0)[:, None], st[np.maximum(before, 0)], state[None])  # the states at the output steps
        out.F_z[ks // per_out] = readout.state_loads(rows)
        out.qpos[ks // per_out] = rows[:, 1 : 1 + nq]


def run_reference(
    m: mujoco.MjModel,
    d: mujoco.MjData,
    controls: Controls,
    sampling: Sampling,
    readout: Readout,
    forks,
    *,
    law: WheelLaw | None = None,
    progress=None,
) -> Trace:
    """One ``mj_step`` at a time from Python (the reference path; the Python ``law`` runs only here, else the plugin)."""
    dt, per_out, n_out = sampling.dt, sampling.per_out, sampling.n_out
    ctrl, ideal = controls.ctrl, controls.ideal
    out = _Samples(m, sampling, len(readout.names))

    def sample(j: int) -> None:
        d.ctrl[:] = ctrl[j * per_out]
        forks.set(m, ideal[j * per_out])
        mujoco.mj_forward(m, d)
        out.sens[j] = d.sensordata
        out.F_z[j] = readout.loads(d, law)
        out.qpos[j] = d.qpos

    with installed(law) if law is not None else contextlib.nullcontext():
        if law is not None:
            law.F_z = law.F_static.copy()
        sample(0)
        for j in range(1, n_out + 1):
            for k in range((j - 1) * per_out, j * per_out):
                d.ctrl[:] = ctrl[k]
                forks.set(m, ideal[k])
                mujoco.mj_step(m, d)
                if law is not None:
                    law.update_loads(d)
            check_warnings(d, j * per_out * dt)
            sample(j)
            if progress is not None and (j % 50 == 0 or j == n_out):
                progress(j / n_out)
    return out.finish(m, controls, sampling, readout)
