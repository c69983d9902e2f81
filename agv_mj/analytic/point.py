"""One state through the compiled engine: ``dq/dt``, the outputs, a steering jump (a controller asks for thousands a second).

The buffers and their C pointers are made once per calling thread and reused (:class:`_Point`); ``compiled`` re-exports these.
"""

from __future__ import annotations

import numpy as np

from agv_mj.analytic.compiled import _D, _I, NOUT, CompiledModel, _check, _d, _ptr, lib


class _Point:
    """Reused buffers (and their C pointers) for evaluating one state: a controller asks for thousands a second.

    Made per calling thread (a buffer is never shared between two calls in flight).
    """

    def __init__(self, cm: CompiledModel):
        n, k = cm.model.n, cm.model.arr.k
        self.q, self.steer, self.current = np.empty(cm.nstate), np.empty(n), np.empty(n)
        self.volt, self.use, self.brake = np.zeros(n), np.zeros(n, dtype=np.intc), np.zeros(n)
        self.acc, self.out, self.dq = np.empty(k), np.empty((NOUT, n)), np.empty(cm.nstate)
        self.ptr = {
            name: _ptr(getattr(self, name), _I if name == "use" else _D)
            for name in ("q", "steer", "current", "volt", "use", "acc", "out", "dq", "brake")
        }

    def load(self, cm, q, steer, current, voltage, brake=None) -> dict:
        """Copy one state and its inputs in (voltage: NaN where current drives); returns the pointers (``"b"``: the brakes')."""
        n = cm.model.n
        if brake is not None:
            self.brake[:] = np.reshape(brake, n)
        self.ptr["b"] = self.ptr["brake"] if brake is not None else None
        self.q[:] = np.reshape(q, cm.nstate)
        self.steer[:] = np.reshape(steer, n)
        self.current[:] = np.reshape(current, n)
        if voltage is None:
            self.volt[:] = 0.0
            self.use[:] = 0
        else:
            v = np.reshape(np.asarray(voltage, dtype=float), n)
            self.use[:] = ~np.isnan(v)
            self.volt[:] = np.where(np.isnan(v), 0.0, v)
        return self.ptr


def _point(cm: CompiledModel) -> _Point:
    local = cm.points
    if not hasattr(local, "point"):
        local.point = _Point(cm)
    return local.point


def rhs(cm: CompiledModel, q, steer, current, voltage=None, brake=None) -> np.ndarray:
    """``dq/dt`` of one state (the reference's conventions: voltage NaN where current drives; brake torques or None)."""
    pt = _point(cm)
    p = pt.load(cm, q, steer, current, voltage, brake)
    _check(lib().agv_rhs(cm.ref(), p["q"], p["steer"], p["current"], p["volt"], p["use"], p["b"], p["dq"]), "rhs")
    return pt.dq.copy()


def outputs(cm: CompiledModel, q, steer, current, voltage=None, brake=None) -> tuple[np.ndarray, np.ndarray]:
    """``(a, out)``: generalised accelerations ``(k,)`` and per-unit outputs ``(NOUT, n)`` of one state."""
    pt = _point(cm)
    p = pt.load(cm, q, steer, current, voltage, brake)
    _check(lib().agv_outputs(cm.ref(), p["q"], p["steer"], p["current"], p["volt"], p["use"], p["b"], p["acc"], p["out"]), "outputs")
    return pt.acc.copy(), pt.out.copy()


def accelerations_for_currents(cm: CompiledModel, q, steer, currents) -> np.ndarray:
    """Generalised accelerations ``(m, k)`` of one state and steering (loaded once) under each of ``m`` current vectors ``(m, n)``."""
    pt = _point(cm)
    p = pt.load(cm, q, steer, currents[0], None)
    out = np.empty((len(currents), cm.model.arr.k))
    for j, c in enumerate(currents):
        pt.current[:] = c
        _check(lib().agv_outputs(cm.ref(), p["q"], p["steer"], p["current"], p["volt"], p["use"], None, p["acc"], p["out"]), "outputs")
        out[j] = pt.acc
    return out


def steering_jump(cm: CompiledModel, q, steer_before, steer_after) -> np.ndarray:
    q = _d(q).reshape(cm.nstate).copy()
    sb, sa = _d(steer_before).reshape(cm.model.n), _d(steer_after).reshape(cm.model.n)
    _check(lib().agv_steering_jump(cm.ref(), _ptr(q), _ptr(sb), _ptr(sa)), "steering jump")
    return q
