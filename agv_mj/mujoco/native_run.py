"""An open-loop MuJoCo run stepped in C: ``agv_run_mujoco`` (``agv_mj/native/run_mujoco.c``) in ``libagv_mj_track.so``.

:func:`agv_mj.mujoco.runner.run_compiled` hands it the controls and ideal
steering angles of every step (computed before the run); it steps stretches
of them with the GIL released (batches run on threads), turning the ideally
steered forks in the model between steps. Without it a steered run was one
``mujoco.rollout`` call per step (each change of a steering angle ends a
chunk: about 75 us of Python per 5 us step). The rollout path stays as its
twin where the library is not built; ``tests/test_plugin.py`` holds the two to
the same trace bit for bit.
"""

from __future__ import annotations

import contextlib
import ctypes as C

import mujoco
import numpy as np

from agv_mj import libraries

TRACK_LIBRARY = "libagv_mj_track.so"  # the C loops on MuJoCo's data: this open loop and the closed loop (control/native.py)
ENV_VAR = "AGV_MJ_TRACK"
STRETCH_OUTPUTS = 50  # output samples per C call: progress (and an interrupt) is seen between calls

_D, _I = C.POINTER(C.c_double), C.POINTER(C.c_int)


class _OpenLoop(C.Structure):
    _fields_ = [
        *[(f, C.c_int) for f in ("nu", "nforks", "per_out")],
        ("ctrl", _D),
        ("ideal", _D),
        ("fork_body", _I),
        ("fork_axis", _D),
        ("nwarn", C.c_int),
        ("warn", _I),
        ("state", _D),
        ("sens", _D),
    ]


_lib = None


def library():
    """The library with ``agv_run_mujoco`` (GIL released), loaded once, or None where it is not built."""
    global _lib
    if _lib is None:
        path = libraries.library_path(TRACK_LIBRARY, ENV_VAR)
        if path is None or not path.exists():
            return None
        L = C.CDLL(str(path))
        L.agv_run_mujoco.argtypes = [C.c_void_p, C.c_void_p, C.POINTER(_OpenLoop), C.c_int, C.c_int]
        L.agv_run_mujoco.restype = C.c_int
        L.agv_timers_off.argtypes = L.agv_timers_on.argtypes = []
        L.agv_timers_off.restype = L.agv_timers_on.restype = None
        _lib = L
    return _lib


@contextlib.contextmanager
def quiet_timers():
    """MuJoCo's profiler timers off for the steps inside (``native/quiet_timers.c``: the bindings' clock read at every stage of
    every step, a fifth of a small vehicle's step; nothing agv-mj computes reads ``MjData.timer``); nothing where the library is
    not built."""
    L = library()
    if L is None:
        yield
        return
    L.agv_timers_off()
    try:
        yield
    finally:
        L.agv_timers_on()


def step_run(L, m: mujoco.MjModel, d: mujoco.MjData, ctrl, ideal, forks, per_out: int, sens: np.ndarray, warnings, progress=None):
    """Steps ``0 .. n_out per_out - 1`` from ``d``'s state, ``n_out = len(sens) - 1``: the output steps' sensors into the rows of
    ``sens`` but the last (C-contiguous ``(n_out + 1, nsensordata)``); returns the full physics states before those steps,
    ``(n_out, nstate)``, and the step count done (less than all where a warning of ``warnings`` stopped the run: ``d`` holds its
    counters).
    """
    n_out = len(sens) - 1
    K = n_out * per_out
    ctrl, ideal = np.ascontiguousarray(ctrl, dtype=np.float64), np.ascontiguousarray(ideal, dtype=np.float64)
    if (
        ctrl.shape != (K + 1, m.nu)
        or ideal.shape != (K + 1, len(forks))
        or sens.shape[1:] != (m.nsensordata,)
        or not sens.flags.c_contiguous
    ):
        raise ValueError(f"internal: controls {ctrl.shape}, steering {ideal.shape} and sensor rows {sens.shape} for {K} steps")
    body = np.array(forks.bodies or [0], dtype=np.intc)
    axis = np.ascontiguousarray(np.reshape(forks.axes, (-1,)) if len(forks) else [0.0], dtype=np.float64)
    warn = np.array([int(w) for w in warnings] or [0], dtype=np.intc)
    states = np.zeros((n_out, mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    ptr = lambda a, kind=_D: a.ctypes.data_as(kind)  # noqa: E731
    io = _OpenLoop(
        nu=m.nu,
        nforks=len(forks),
        per_out=per_out,
        ctrl=ptr(ctrl),
        ideal=ptr(ideal),
        fork_body=ptr(body, _I),
        fork_axis=ptr(axis),
        nwarn=len(warnings),
        warn=ptr(warn, _I),
        state=ptr(states),
        sens=ptr(sens),
    )
    stretch = STRETCH_OUTPUTS * per_out
    for k0 in range(0, K, stretch):
        k1 = min(K, k0 + stretch)
        done = L.agv_run_mujoco(m._address, d._address, C.byref(io), k0, k1)
        if done != k1:
            return states, done
        if progress is not None:
            progress(k1 / K)
    return states, K
