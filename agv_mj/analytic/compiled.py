"""The compiled analytic engine: ``agv_mj/native/analytic.c`` through ctypes.

The C library holds the same model as :mod:`agv_mj.analytic.model` (the readable numpy reference, whose
:class:`~agv_mj.vehicle.arrays.VehicleArrays` fill it: one set of constants) and runs the whole integration
loop, RK4 or Dormand-Prince, without Python per step; ``tests/test_compiled.py`` checks the twins at 1e-12.
ctypes releases the GIL during a call: a batch runs its vehicles on threads. Built with the package
(``CMakeLists.txt``) as ``agv_mj/_native/libagv_mj_analytic.so``; ``$AGV_MJ_ANALYTIC`` points elsewhere.
One state at a time: :mod:`agv_mj.analytic.point`.
"""

from __future__ import annotations

import ctypes as C
import threading
from pathlib import Path

import numpy as np

from agv_mj import libraries
from agv_mj.errors import EngineError
from agv_mj.formats import signals as S
from agv_mj.formats.options import AnalyticOptions
from agv_mj.formats.signals import Schedule
from agv_mj.formats.vehicle import GRAVITY_MPS2, MAX_UNITS  # MAX_UNITS: AGV_MAX_UNITS in analytic.h

LIBRARY = "libagv_mj_analytic.so"
ENV_VAR = "AGV_MJ_ANALYTIC"

NOUT = 7  # AGV_NOUT: slip, F_lat, F_long, F_z, omega, steer, current
OK, NONFINITE, SINGULAR, BAD_MODEL = 0, 1, 2, 3
_SIGNAL_KIND = {S.Constant: 1, S.Step: 2, S.Ramp: 3, S.Table: 4, S.Sine: 5}

# agv_model's scalars after its int header (analytic.h): the vehicle's constants, the roll's, the load rule's.
_SCALARS = ("v_eps", "omega_eps", "m_R", "Sx", "Sy", "ms", "hs", "Cphi", "Lp", "K_roll", "Ixz", "load_mh", "load_sprung", "gravity")

_D = C.POINTER(C.c_double)
_I = C.POINTER(C.c_int)


class _Model(C.Structure):
    _fields_ = [
        *[(f, C.c_int) for f in ("n", "nsw", "k", "nfree", "dynamic", "law")],
        *[(f, C.c_double) for f in _SCALARS],
        *[(f, _I) for f in ("free_idx", "sw_idx", "is_driven", "is_ideal")],
        *[
            (f, _D)
            for f in ("ax", "ay", "d", "c1", "c2", "cos_lam", "R", "C_alpha", "k_cn", "k1", "k2", "K_T", "N", "D", "T_f", "k_e", "R_a")
        ],
        *[(f, _D) for f in ("k_spin", "m_w", "kp", "kv", "tau_max", "F_static", "psi0", "P", "M0")],
        ("exact_b", _I),
        *[(f, _D) for f in ("b_foot", "b_arm", "b_rim", "b_cam", "b_cam2", "mu", "mf_C", "mf_E")],
        ("nspin", C.c_int),
        *[(f, _I) for f in ("spin_idx", "has_spin")],
        *[(f, _D) for f in ("C_kappa", "J_spin", "abs_slip")],
        ("npatch", C.c_int),
        ("patch", _D),
        ("mf_x", _D),
    ]


class _Signal(C.Structure):
    _fields_ = [("kind", C.c_int), ("ntab", C.c_int), ("p", C.c_double * 5), ("tt", _D), ("tv", _D)]


class _Schedule(C.Structure):
    _fields_ = [
        ("steer", C.POINTER(_Signal)),
        ("current", C.POINTER(_Signal)),
        ("voltage", C.POINTER(_Signal)),
        ("use_voltage", _I),
        ("jumps", _D),
        ("njumps", C.c_int),
        ("steer_jumps", _D),
        ("nsteer_jumps", C.c_int),
        ("brake", C.POINTER(_Signal)),
    ]


class _Options(C.Structure):
    _fields_ = [("method", C.c_int), ("dt", C.c_double), ("rtol", C.c_double), ("atol", C.c_double), ("output_dt", C.c_double)]


_lib = None


def library_path(library: str = LIBRARY, env_var: str = ENV_VAR) -> Path | None:
    """A built native library (the compiled analytic engine's by default): :func:`agv_mj.libraries.library_path`."""
    return libraries.library_path(library, env_var)


def available() -> bool:
    """Whether the compiled library is built (else the numpy engine runs)."""
    try:
        lib()
        return True
    except EngineError:
        return False


def lib():
    """The loaded library (once per process)."""
    global _lib
    if _lib is None:
        path = library_path()
        if path is None or not path.exists():
            raise EngineError(
                f"the compiled analytic engine {LIBRARY} is not built: reinstall agv-mj (pip install -e .) so its "
                f"build backend compiles it, or use --analytic-engine numpy"
            )
        L = C.CDLL(str(path))
        M, Sch, O = C.POINTER(_Model), C.POINTER(_Schedule), C.POINTER(_Options)
        L.agv_rhs.argtypes = [M, _D, _D, _D, _D, _I, _D, _D]
        L.agv_outputs.argtypes = [M, _D, _D, _D, _D, _I, _D, _D, _D]
        L.agv_steering_jump.argtypes = [M, _D, _D, _D]
        L.agv_integrate.argtypes = [M, Sch, O, C.c_int, C.c_int, _D, _D, _D, _D]
        L.agv_trace.argtypes = [M, Sch, _D, _D, C.c_int, _D]
        L.agv_inputs.argtypes = [M, Sch, C.c_double, _D, _D, _D]
        L.agv_signal_value.argtypes = [C.POINTER(_Signal), C.c_double]
        L.agv_signal_value.restype = C.c_double
        L.agv_signal_rate.argtypes = [C.POINTER(_Signal), C.c_double]
        L.agv_signal_rate.restype = C.c_double
        for f in (L.agv_rhs, L.agv_outputs, L.agv_steering_jump, L.agv_integrate, L.agv_trace):
            f.restype = C.c_int
        _lib = L
    return _lib


def _d(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def _ptr(a: np.ndarray, kind=_D):
    return a.ctypes.data_as(kind)


class CompiledModel:
    """The C structure of a :class:`~agv_mj.analytic.model.Model` (its arrays kept alive here)."""

    def __init__(self, model):
        a = model.arr
        if a.n > MAX_UNITS:
            raise EngineError(
                f"the compiled analytic engine takes at most {MAX_UNITS} wheel units; this vehicle has {a.n} (use --analytic-engine numpy)"
            )
        self.model = model
        b = model.spec.body
        keep = {}

        def d(name, x):
            keep[name] = _d(x)
            return _ptr(keep[name])

        def i(name, x):
            keep[name] = np.ascontiguousarray(x, dtype=np.intc)
            return _ptr(keep[name], _I)

        P = model.P_transfer if model.dynamic else np.zeros((a.n, 2))
        self.struct = _Model(
            n=a.n,
            nsw=a.nsw,
            k=a.k,
            nfree=len(a.free),
            dynamic=int(model.dynamic),
            law=0 if model.opt.regularisation == "compact" else 1,
            v_eps=model.opt.v_eps_mps,
            omega_eps=model.opt.omega_eps_radps,
            m_R=a.m_R,
            Sx=float(a.S_R[0]),
            Sy=float(a.S_R[1]),
            **{f: getattr(a, f) for f in ("ms", "hs", "Cphi", "K_roll", "Ixz", "Lp")},
            load_mh=b.mass_kg * b.cg_height_m,
            load_sprung=b.sprung_mass_kg * GRAVITY_MPS2 * b.sprung_cg_above_roll_axis_m,
            gravity=GRAVITY_MPS2,
            free_idx=i("free", a.free),
            sw_idx=i("sw", a.sw_idx),
            is_driven=i("drv", a.is_driven),
            is_ideal=i("ideal", a.is_ideal),
            **{
                f: d(f, getattr(a, f))
                for f in ("ax", "ay", "d", "c1", "c2", "cos_lam", "R", "C_alpha", "k_cn", "k1", "k2", "K_T", "N", "D", "T_f", "k_e", "R_a")
            },
            **{f: d(f, getattr(a, f)) for f in ("k_spin", "m_w", "kp", "kv", "tau_max", "F_static", "psi0")},
            P=d("P", P),
            M0=d("M0", a.M0),
            exact_b=i("exact_b", a.exact_b),
            **{f: d(f, getattr(a, f)) for f in ("b_foot", "b_arm", "b_rim", "b_cam", "b_cam2", "mu", "mf_C", "mf_E")},
            nspin=a.nspin,
            spin_idx=i("spin", a.spin_idx),
            has_spin=i("has_spin", a.has_spin),
            C_kappa=d("C_kappa", a.C_kappa),
            J_spin=d("J_spin", a.J_spin),
            abs_slip=d("abs_slip", a.abs_slip),
            npatch=len(a.patches),
            patch=d("patch", a.patches if len(a.patches) else np.zeros((1, 5))),
            mf_x=d("mf_x", a.mf_x),
        )
        self._keep = keep
        self.nstate = model.nstate
        self.points = threading.local()  # per thread: the reused buffers of one-state evaluations (_Point)

    def ref(self):
        return C.byref(self.struct)


def _signal(sig, keep: list) -> _Signal:
    if sig is None:
        return _Signal(kind=0)
    kind = _SIGNAL_KIND[type(sig)]
    out = _Signal(kind=kind)
    if isinstance(sig, S.Constant):
        out.p[0] = sig.value
    elif isinstance(sig, S.Step):
        out.p[0], out.p[1], out.p[2] = sig.time_s, sig.before, sig.after
    elif isinstance(sig, S.Ramp):
        out.p[0], out.p[1], out.p[2], out.p[3] = sig.start_s, sig.end_s, sig.from_, sig.to
    elif isinstance(sig, S.Sine):
        out.p[0], out.p[1], out.p[2], out.p[3], out.p[4] = sig.amplitude, sig.frequency_hz, sig.phase_rad, sig.offset, sig.start_s
    else:
        tt, tv = _d(sig.time_s), _d(sig.value)
        keep += [tt, tv]
        out.ntab, out.tt, out.tv = len(tt), _ptr(tt), _ptr(tv)
    return out


class CompiledSchedule:
    """The C structure of one run's :class:`~agv_mj.formats.signals.Schedule` for a model."""

    def __init__(self, model, schedule: Schedule):
        names, n = model.names, model.n
        self._keep: list = []
        arrays = {}
        for group in ("steer_rad", "current_A", "voltage_V", "brake_Nm"):
            sigs = getattr(schedule, group)
            arr = (_Signal * n)(*[_signal(sigs.get(nm), self._keep) for nm in names])
            arrays[group] = arr
        self._arrays = arrays
        self.use_voltage = np.array([nm in schedule.voltage_V for nm in names], dtype=np.intc)
        self.jumps = _d(schedule.jumps())
        self.steer_jumps = _d(schedule.jumps(("steer_rad",)))
        self.struct = _Schedule(
            steer=arrays["steer_rad"],
            current=arrays["current_A"],
            voltage=arrays["voltage_V"],
            use_voltage=_ptr(self.use_voltage, _I),
            jumps=_ptr(self.jumps),
            njumps=len(self.jumps),
            steer_jumps=_ptr(self.steer_jumps),
            nsteer_jumps=len(self.steer_jumps),
            brake=arrays["brake_Nm"] if schedule.brake_Nm else None,
        )

    def ref(self):
        return C.byref(self.struct)


def _check(rc: int, what: str, t: float | None = None) -> None:
    if rc == OK:
        return
    if rc == NONFINITE:
        raise EngineError(f"the state became non-finite at t = {t:.4g} s")
    if rc == SINGULAR:
        raise EngineError(f"{what}: the mass matrix is singular")
    raise EngineError(f"{what}: the compiled engine refused the model (code {rc})")


def integrate(
    cm: CompiledModel,
    cs: CompiledSchedule,
    duration_s: float,
    options: AnalyticOptions,
    output_dt_s: float,
    q0=None,
    progress=None,
    chunk: int = 100,
):
    """One vehicle from ``q0`` (default: at rest): ``(t, Q)`` with ``Q`` of shape ``(k, nstate)``."""
    L = lib()
    n_out = int(round(duration_s / output_dt_s))
    t_out = np.arange(n_out + 1) * output_dt_s
    Q = np.empty((n_out + 1, cm.nstate))
    q = _d(cm.model.initial_state() if q0 is None else np.array(q0, dtype=float).reshape(cm.nstate)).copy()
    Q[0] = q
    opts = _Options(
        method=0 if options.method == "rk4" else 1, dt=options.dt_s, rtol=options.rtol, atol=options.atol, output_dt=output_dt_s
    )
    clock = np.array([0.0, options.dt_s])
    fail = np.zeros(1)
    j = 0
    while j < n_out:
        j1 = min(n_out, j + chunk) if progress is not None else n_out
        out = Q[j + 1 : j1 + 1]
        rc = L.agv_integrate(cm.ref(), cs.ref(), C.byref(opts), j, j1, _ptr(clock), _ptr(q), _ptr(out), _ptr(fail))
        _check(rc, "integrate", float(fail[0]))
        j = j1
        if progress is not None:
            progress(j / n_out)
    return t_out, Q


def trace_outputs(cm: CompiledModel, cs: CompiledSchedule, t: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Per-unit outputs at the sampled states: ``(k, NOUT, n)``."""
    t, Q = _d(t), _d(Q)
    out = np.empty((len(t), NOUT, cm.model.n))
    _check(lib().agv_trace(cm.ref(), cs.ref(), _ptr(t), _ptr(Q), len(t), _ptr(out)), "trace")
    return out


def signal_value(sig, t: float, *, rate: bool = False) -> float:
    """One signal (or its right derivative) at ``t``, as the compiled engine evaluates it."""
    keep: list = []
    s = _signal(sig, keep)
    return (lib().agv_signal_rate if rate else lib().agv_signal_value)(C.byref(s), float(t))


class HeldSchedule(CompiledSchedule):
    """Constant inputs changed in place between calls (a plant's control period): one C structure for a whole run.

    Each steered unit's angle and each driven unit's current is a constant
    signal whose value :meth:`hold` sets; the other units have none.
    """

    def __init__(self, model):
        arr = model.arr
        held = Schedule(
            steer_rad={nm: S.Signal.constant(0.0) for nm, st in zip(model.names, arr.is_steered) if st},
            current_A={nm: S.Signal.constant(0.0) for nm, dr in zip(model.names, arr.is_driven) if dr},
        )
        super().__init__(model, held)
        self._steered, self._driven = np.flatnonzero(arr.is_steered), np.flatnonzero(arr.is_driven)

    def hold(self, steer: np.ndarray, current: np.ndarray) -> None:
        """Hold steering angles and currents ``(n,)`` (spec order) until the next call."""
        for i in self._steered:
            self._arrays["steer_rad"][i].p[0] = float(steer[i])
        for i in self._driven:
            self._arrays["current_A"][i].p[0] = float(current[i])
