"""The closed loop at engine speed: the tracker in C (``agv_mj/native/control.c``) on both engines, no Python per tick.

:class:`~agv_mj.control.tracker.Tracker` is the controller's one definition:
its constants (gains, the tracked point, which outputs the currents produce)
are computed there and handed to C once; ``control.c`` is its tick, line for
line, and ``tests/test_native_track.py`` holds the two loops equal on both
engines. The reference does not depend on the state: its samples at every
tick are computed here, vectorised, before the run.

* analytic engine: ``agv_track_analytic`` in the compiled analytic library,
  the plant's RK4 over each period (GIL released: runs go on threads);
* MuJoCo: ``agv_track_mujoco`` in ``libagv_mj_track.so`` (the same model and
  controller sources, linked with ``libmujoco``) steps MuJoCo's own
  ``mjData`` with the native wheel-law plugin; it measures the state from the
  sensors as :class:`~agv_mj.engines.mujoco.MujocoPlant` does. The GIL is
  released: MuJoCo's warning handler is Python's while a run lasts, and the
  bindings' trampoline acquires the GIL before it calls it.
"""

from __future__ import annotations

import ctypes as C

import mujoco
import numpy as np

from agv_mj.analytic import compiled
from agv_mj.analytic.compiled import _D, _I, _d, _ptr
from agv_mj.control.inverse import RCOND
from agv_mj.control.tracker import HOLD_MPS, Tracker
from agv_mj.engines.analytic import AnalyticPlant
from agv_mj.engines.mujoco import MujocoPlant
from agv_mj.errors import EngineError
from agv_mj.mujoco import native_run

RCOND_RIGID = 1e-6  # Tracker.rigid_part's pinv
WARNING = 11  # AGV_TRACK_WARNING (control.h): MuJoCo raised one of the warnings that stop a run
_IK = {"none": 0, "fixed": 1, "heading": 2, "offset": 3}
_WC = {"at": 0, "caster": 1, "A": 2, "B": 3}


class _Tracker(C.Structure):
    _fields_ = [
        *[(f, C.c_int) for f in ("n", "n_out", "ndrv")],
        *[(f, C.c_double) for f in ("k_x", "k_y", "k_th", "w_i", "dt", "x_P", "hold_mps", "rcond_ff", "rcond_rigid")],
        ("out_rows", _I),
        ("driven", _I),
        *[(f, _D) for f in ("w_sqrt_inv", "K_p", "K_i")],
        *[(f, _I) for f in ("is_steered", "ik_kind", "wc_kind")],
        *[(f, _D) for f in ("x_A", "y_A", "ik_D", "ik_cos_lam", "wc_d", "radius")],
    ]


class _Ref(C.Structure):
    _fields_ = [
        ("nk", C.c_int),
        *[(f, _D) for f in ("x", "y", "heading", "speed", "accel", "yaw_rate", "yaw_accel")],
        ("ns", C.c_int),
        *[(f, _D) for f in ("s", "tx", "ty", "th")],
        ("window_m", C.c_double),
        ("diverged_m", C.c_double),
    ]


class _Out(C.Structure):
    _fields_ = [
        *[(f, _D) for f in ("Q", "S", "I", "W", "Z", "P", "RP", "E", "H", "QP")],
        *[(f, C.c_int) for f in ("last", "reason", "warning", "warning_number", "warning_info")],
    ]


class _MjIO(C.Structure):
    _fields_ = [
        *[(f, C.c_int) for f in ("nstep", "pos", "quat", "lin", "ang", "roll_angle", "roll_rate")],
        *[(f, _I) for f in ("spin", "sw_qpos", "sw_dof", "drive_act", "steer_act")],
        ("nforks", C.c_int),
        ("fork_unit", _I),
        ("fork_body", _I),
        ("fork_axis", _D),
        ("load", _I),
        ("nwarn", C.c_int),
        ("warn", _I),
    ]


class _Keep:
    """Arrays handed to C, kept alive with the structure that points at them."""

    def __init__(self):
        self.arrays = []

    def d(self, x):
        a = _d(x)
        self.arrays.append(a)
        return _ptr(a)

    def i(self, x):
        a = np.ascontiguousarray(x, dtype=np.intc)
        self.arrays.append(a)
        return _ptr(a, _I)


def _unit_kinematics(unit) -> tuple[int, int, float, float, float]:
    """``(ik kind, wheel-centre kind, D, cos(lambda), d)`` of a unit, as :func:`agv_mj.vehicle.kinematics.inverse_kinematics` reads it."""
    if unit.kind == "caster":
        return _IK["none"], _WC["caster"], 0.0, 1.0, unit.offset_m
    if not unit.steered:
        return _IK["fixed"], _WC["at"], 0.0, 1.0, unit.offset_m
    st = unit.steering
    lam = st.inclination_rad if st.type == "B" else 0.0
    kind = "heading" if st.type == "A" or st.effective_offset_m == 0.0 else "offset"
    return _IK[kind], _WC[st.type], float(st.effective_offset_m), float(np.cos(lam)), unit.offset_m


def tracker_struct(ctl: Tracker, keep: _Keep) -> _Tracker:
    """The controller's constants for C, from the Python tracker (one definition)."""
    a, spec, inv = ctl.model.arr, ctl.model.spec, ctl.inv
    kin = [_unit_kinematics(u) for u in spec.units]
    if inv.w_sqrt_inv.size and np.any(inv.w_sqrt_inv != 1.0):
        raise EngineError("internal: the compiled tracker takes the tracker's own (unit) current weights")
    return _Tracker(
        n=ctl.model.n,
        n_out=len(inv.outputs),
        ndrv=len(inv.driven),
        k_x=ctl.g.k_x_per_s,
        k_y=ctl.k_y,
        k_th=ctl.k_th,
        w_i=ctl.w_i,
        dt=ctl.dt,
        x_P=inv.x_P,
        hold_mps=HOLD_MPS,
        rcond_ff=RCOND,
        rcond_rigid=RCOND_RIGID,
        out_rows=keep.i([o - 4 for o in inv.outputs]),  # accelerations start at u' (state index IU = 4)
        driven=keep.i(inv.driven),
        w_sqrt_inv=keep.d(inv.w_sqrt_inv),
        K_p=keep.d(ctl.K_p),
        K_i=keep.d(ctl.K_i),
        is_steered=keep.i(a.is_steered),
        ik_kind=keep.i([k[0] for k in kin]),
        wc_kind=keep.i([k[1] for k in kin]),
        x_A=keep.d([u.position_m[0] for u in spec.units]),
        y_A=keep.d([u.position_m[1] for u in spec.units]),
        ik_D=keep.d([k[2] for k in kin]),
        ik_cos_lam=keep.d([k[3] for k in kin]),
        wc_d=keep.d([k[4] for k in kin]),
        radius=keep.d([u.radius_m for u in spec.units]),
    )


def reference_struct(reference, t: np.ndarray, keep: _Keep, *, window_m: float, diverged_m: float) -> _Ref:
    r, tr = reference.samples(t), reference.track
    return _Ref(
        nk=len(t),
        **{f: keep.d(r[f]) for f in ("x", "y", "heading", "speed", "accel", "yaw_rate", "yaw_accel")},
        ns=len(tr.s),
        s=keep.d(tr.s),
        tx=keep.d(tr.x),
        ty=keep.d(tr.y),
        th=keep.d(tr.heading),
        window_m=window_m,
        diverged_m=diverged_m,
    )


class Records:
    """The run's arrays, filled by C (one row per tick)."""

    def __init__(self, nk: int, nstate: int, n: int, nq: int | None):
        self.Q, self.S, self.I, self.W, self.Z = (
            np.zeros((nk, nstate)),
            np.zeros((nk, n)),
            np.zeros((nk, n)),
            np.zeros((nk, n)),
            np.zeros((nk, n)),
        )
        self.P, self.RP, self.E, self.H = np.zeros((nk, 2)), np.zeros((nk, 2)), np.zeros(nk), np.zeros(nk)
        self.QP = None if nq is None else np.zeros((nk, nq))
        self.struct = _Out(
            **{f: _ptr(getattr(self, f)) for f in ("Q", "S", "I", "W", "Z", "P", "RP", "E", "H")},
            QP=None if self.QP is None else _ptr(self.QP),
        )


_analytic_bound = False


def _analytic_lib():
    global _analytic_bound
    L = compiled.lib()
    if not _analytic_bound:
        L.agv_track_analytic.argtypes = [
            C.POINTER(compiled._Model),
            C.POINTER(compiled._Model),
            C.POINTER(_Tracker),
            C.POINTER(_Ref),
            C.POINTER(compiled._Options),
            _D,
            C.POINTER(_Out),
        ]
        L.agv_track_analytic.restype = C.c_int
        _analytic_bound = True
    return L


def run_analytic(plant, ctl: Tracker, reference, t: np.ndarray, *, window_m: float, diverged_m: float) -> Records:
    """The closed loop on the analytic plant's compiled model (from rest), in one C call."""
    keep = _Keep()
    tk, rf = tracker_struct(ctl, keep), reference_struct(reference, t, keep, window_m=window_m, diverged_m=diverged_m)
    o = plant.options
    opts = compiled._Options(method=0 if o.method == "rk4" else 1, dt=o.dt_s, rtol=o.rtol, atol=o.atol, output_dt=ctl.dt)
    rec = Records(len(t), plant.model.nstate, ctl.model.n, None)  # the plant's states (a slipping wheel's spin after the controller's)
    q0 = _d(plant.model.initial_state())
    # The plant and the controller's model: the same structure, or the plant's rolling twin's (control/run.py's controller_vehicle).
    L = _analytic_lib()
    rc = L.agv_track_analytic(plant.cm.ref(), ctl.inv.cm.ref(), C.byref(tk), C.byref(rf), C.byref(opts), _ptr(q0), C.byref(rec.struct))
    _raise(rc, rec, ctl.dt)
    return rec


# ------------------------------------------------------------------ MuJoCo

_track_lib = None


def track_library():
    """``libagv_mj_track.so`` (loaded by :func:`agv_mj.mujoco.native_run.library`, GIL released) with ``agv_track_mujoco`` bound,
    or None where it is not built (the Python loop runs)."""
    global _track_lib
    if _track_lib is None:
        L = native_run.library()
        if L is None:
            return None
        L.agv_track_mujoco.argtypes = [
            C.c_void_p,
            C.c_void_p,
            C.POINTER(compiled._Model),
            C.POINTER(_Tracker),
            C.POINTER(_Ref),
            C.POINTER(_MjIO),
            C.POINTER(_Out),
        ]
        L.agv_track_mujoco.restype = C.c_int
        _track_lib = L
    return _track_lib


def mujoco_io(plant, keep: _Keep, warnings, T: float) -> _MjIO:
    """Where the loop reads and writes in the plant's model and data, named once."""
    sim, m = plant.sim, plant.m
    col = sim.sensor_columns
    start = lambda name: col[name].start if name in col else -1  # noqa: E731
    names = list(sim.vehicle.names)
    forks = sim.forks
    n = len(names)
    if sim.readout.plugin_state is None:
        raise EngineError("internal: the compiled MuJoCo loop needs the native wheel law (force_law = plugin)")
    drive = np.full(n, -1)
    steer = np.full(n, -1)
    for name, a in sim.drive_act.items():
        drive[names.index(name)] = a
    for name, a in sim.steer_act.items():
        steer[names.index(name)] = a
    return _MjIO(
        nstep=max(1, int(round(T / m.opt.timestep))),  # as MujocoPlant.advance
        pos=start("origin_pos"),
        quat=start("chassis_quat"),
        lin=start("origin_velocity"),
        ang=start("origin_rate"),
        roll_angle=start("roll_angle"),
        roll_rate=start("roll_rate"),
        spin=keep.i([start(f"{u}_spin") for u in names]),
        sw_qpos=keep.i([qa for qa, _ in plant.sw] or [0]),
        sw_dof=keep.i([da for _, da in plant.sw] or [0]),
        drive_act=keep.i(drive),
        steer_act=keep.i(steer),
        nforks=len(forks),
        fork_unit=keep.i([names.index(nm) for nm in forks.names] or [0]),
        fork_body=keep.i(forks.bodies or [0]),
        fork_axis=keep.d(np.reshape(forks.axes, (-1,)) if len(forks) else [0.0]),
        load=keep.i(sim.readout.plugin_state),
        nwarn=len(warnings),
        warn=keep.i([int(w) for w in warnings]),
    )


def run_mujoco(plant, ctl: Tracker, reference, t: np.ndarray, *, window_m: float, diverged_m: float) -> Records:
    """The closed loop on the MuJoCo plant's model and data (from its current state, rest), in one C call."""
    from agv_mj.mujoco.runner import WARNINGS, captured_warnings

    L = track_library()
    keep = _Keep()
    io = mujoco_io(plant, keep, list(WARNINGS), ctl.dt)
    tk, rf = tracker_struct(ctl, keep), reference_struct(reference, t, keep, window_m=window_m, diverged_m=diverged_m)
    rec = Records(len(t), ctl.model.nstate, ctl.model.n, plant.m.nq)
    with captured_warnings():
        rc = L.agv_track_mujoco(
            plant.m._address, plant.d._address, ctl.inv.cm.ref(), C.byref(tk), C.byref(rf), C.byref(io), C.byref(rec.struct)
        )
    if rec.struct.reason == WARNING:
        w = mujoco.mjtWarning(rec.struct.warning)
        what, fix = WARNINGS[w]
        t_end = (rec.struct.last + 1) * ctl.dt
        raise EngineError(
            f"MuJoCo stopped the run before t = {t_end:.4g} s: {what} (warning {w.name}, {rec.struct.warning_number} times, "
            f"index {rec.struct.warning_info}); {fix}"
        )
    _raise(rc, rec, ctl.dt)
    return rec


def _raise(rc: int, rec: Records, T: float) -> None:
    if rc == compiled.NONFINITE:
        raise EngineError(f"the state became non-finite at t = {(rec.struct.last + 1) * T:.4g} s")
    if rc == compiled.SINGULAR:
        raise EngineError("the closed loop: the mass matrix is singular")
    if rc != compiled.OK:
        raise EngineError(f"the closed loop: the compiled engine refused the model (code {rc})")


def loop_for(plant):
    """The compiled loop that runs this plant, or None (the Python loop runs): the analytic plant's compiled model, MuJoCo's with the
    native wheel law and the track library built."""
    if not compiled.available():
        return None
    if isinstance(plant, AnalyticPlant):
        return run_analytic
    if isinstance(plant, MujocoPlant) and plant.sim.readout.plugin_state is not None and track_library() is not None:
        return run_mujoco
    return None
