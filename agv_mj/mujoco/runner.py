"""Running a compiled vehicle: the whole run in MuJoCo's compiled loop, and the per-step reference loop.

Both paths step at the nominal times ``t_k = k dt`` with the controls of those
times and take the trace from the model's sensors at the output times
(:mod:`agv_mj.mujoco.sensors`, ``add_sensors``), so they give the same trace bit
for bit (a test holds them to it):

* :func:`run_compiled` (the native plugin): every control of the run is one
  array computed before it starts (the signals are evaluated on arrays of
  times); a C loop (:mod:`agv_mj.mujoco.native_run`) steps through it, turning
  the ideally steered forks in the model between steps. Its twin, where the
  library is not built: ``mujoco.rollout`` in chunks, each one from a change of
  an ideal steering angle (which turns a fork in the model) to the next, the
  warm start carried over between chunks;
* :func:`run_reference` (any law; the Python law needs it): ``mj_step`` from
  Python, one step at a time.

After each step (C) or chunk (rollout) MuJoCo's warnings are read: an instability or a bad value
stops the run with an error that names the time and the quantity.
"""

from __future__ import annotations

import contextlib
import sys
import threading
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from agv_mj.errors import EngineError
from agv_mj.formats.trace import Trace
from agv_mj.mujoco import native_run
from agv_mj.mujoco.law import WheelLaw, installed
from agv_mj.mujoco.readout import Readout, trace_from_sensors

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


class _Warnings:
    """One process-wide MuJoCo warning handler while any thread is inside :func:`captured_warnings`: MuJoCo calls it on the thread
    whose step warned (the bindings take the GIL first), and it appends to that thread's innermost block's list."""

    lock = threading.Lock()
    depth = 0
    previous = None
    local = threading.local()

    @classmethod
    def handle(cls, msg: str) -> None:
        caught = getattr(cls.local, "caught", None)
        if caught is not None:
            caught.append(msg)
        elif callable(cls.previous):  # a thread outside any block: the handler it would have had
            cls.previous(msg)
        else:
            print(f"MuJoCo warning: {msg}", file=sys.stderr)


@contextlib.contextmanager
def captured_warnings():
    """MuJoCo's warnings of this thread collected into a list while the block runs, instead of printed and appended to
    ``MUJOCO_LOG.TXT`` in the working directory (MuJoCo's default); the previous handler is restored when the last block in the
    process ends (threads running models at once each keep their own list)."""
    w = _Warnings
    with w.lock:
        if w.depth == 0:
            w.previous = mujoco.get_mju_user_warning()
            mujoco.set_mju_user_warning(w.handle)
        w.depth += 1
    outer, caught = getattr(w.local, "caught", None), []
    w.local.caught = caught
    try:
        yield caught
    finally:
        w.local.caught = outer
        with w.lock:
            w.depth -= 1
            if w.depth == 0:
                mujoco.set_mju_user_warning(w.previous)
                w.previous = None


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
    m: mujoco.MjModel,
    d: mujoco.MjData,
    controls: Controls,
    sampling: Sampling,
    readout: Readout,
    forks,
    *,
    progress=None,
    native: bool = True,
) -> Trace:
    """The run over precomputed controls (the plugin law; see module docstring): stepped in C (:mod:`agv_mj.mujoco.native_run`),
    else (or ``native=False``) in ``mujoco.rollout`` chunks, the same trace bit for bit.

    ``d`` is the initial data. The sensor rows of the output steps are the
    trace's samples (the sensors of step ``k`` are those of the state at
    ``t_k`` under its controls), the loads the plugin state before those steps.
    """
    if readout.plugin_state is None:
        raise EngineError("the compiled runner needs the native plugin law; the Python law runs in run_reference")
    dt, per_out, K = sampling.dt, sampling.per_out, sampling.steps
    ideal = controls.ideal
    out = _Samples(m, sampling, len(readout.names))
    L = native_run.library() if native else None
    if L is not None:  # stepped in C (native_run.py), the GIL released
        rows, done = native_run.step_run(L, m, d, controls.ctrl, ideal, forks, per_out, out.sens, WARNINGS, progress)
        if done < K:
            check_warnings(d, done * dt)
            raise EngineError(f"internal: the run stopped at step {done} of {K} without a warning of MuJoCo's that stops a run")
        out.F_z[:-1], out.qpos[:-1] = readout.state_loads(rows), rows[:, 1 : 1 + m.nq]
        full = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.zeros(mujoco.mj_stateSize(m, full))
        mujoco.mj_getState(m, d, state, full)
    else:
        state = _rollout_chunks(m, d, controls, sampling, readout, forks, out, progress)
    # The last sample: the final state with the controls of that time.
    n_out = sampling.n_out
    out.F_z[n_out] = readout.state_loads(state)
    out.qpos[n_out] = state[1 : 1 + m.nq]
    d.ctrl[:] = controls.ctrl[K]
    forks.set(m, ideal[K])
    mujoco.mj_forward(m, d)
    out.sens[n_out] = d.sensordata
    if progress is not None:
        progress(1.0)
    return out.finish(m, controls, sampling, readout)


def _rollout_chunks(m, d, controls: Controls, sampling: Sampling, readout: Readout, forks, out: _Samples, progress) -> np.ndarray:
    """The run's steps in ``mujoco.rollout`` chunks (the twin of the C loop): ``out``'s samples but the last; returns the final state."""
    dt, per_out, K = sampling.dt, sampling.per_out, sampling.steps
    bounds = _chunks(controls, K)
    ideal = controls.ideal
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros(mujoco.mj_stateSize(m, full))
    mujoco.mj_getState(m, d, state, full)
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
    return state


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
