"""Tracking a path on an engine: the closed loop at the controller's rate, and what it achieved.

The tracked point's cross-track error is its signed distance from the path
(left positive) at the nearest point; the heading error the body's yaw less
the path's direction there. Metrics are over the whole run, rest included.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from agv_mj import engines
from agv_mj.analytic import point
from agv_mj.analytic.model import ITH
from agv_mj.analytic.run import model_of
from agv_mj.control import native
from agv_mj.control.reference import SETTLE_S, Reference, check_length
from agv_mj.control.tracker import Gains, Tracker, wrap
from agv_mj.engines.analytic import AnalyticPlant
from agv_mj.errors import EngineError
from agv_mj.formats.forces import Brake, has_slip
from agv_mj.formats.options import AnalyticOptions, ModelOptions, MujocoOptions
from agv_mj.vehicle.prepared import prepare

WINDOW_M = 0.5  # the nearest point of the path is looked for this far along it from the last one
LOOPS = ("compiled", "python")


@dataclass(kw_only=True)
class TrackRun:
    engine: str
    time_s: np.ndarray
    point_xy: np.ndarray  # (k, 2) tracked point
    states: np.ndarray  # (k, nstate) the plant's states (analytic: a slipping wheel's spin after the rest; MuJoCo: measured)
    steer: np.ndarray  # (k, n)
    current: np.ndarray  # (k, n)
    cross_track_m: np.ndarray
    heading_err_rad: np.ndarray
    ref_xy: np.ndarray  # (k, 2) the reference point at each time
    omega: np.ndarray  # (k, n) measured wheel spins
    qpos: np.ndarray | None = None  # (k, nq) MuJoCo's configuration (its runs only)
    F_z: np.ndarray | None = None  # (k, n) the normal loads the engine's law used
    ground_forces: np.ndarray | None = None  # (k, 2, n) the law's F_lat, F_long [N]: analytic runs with friction-limited tyres
    floor_mu: np.ndarray | None = None  # (k, n) the friction coefficient under each wheel, with ground_forces

    def metrics(self) -> dict:
        e = self.cross_track_m
        return {
            "cross_track_rms_m": float(np.sqrt(np.mean(e**2))),
            "cross_track_max_m": float(np.max(np.abs(e))),
            "heading_rms_rad": float(np.sqrt(np.mean(self.heading_err_rad**2))),
            "peak_current_A": float(np.max(np.abs(self.current))),
            "final_along_error_m": float(np.hypot(*(self.point_xy[-1] - self.ref_xy[-1]))),
        }


def compare_runs(runs: dict) -> dict:
    """How far apart the engines' runs are: RMS difference of their cross-track errors and the largest distance between their tracked
    points.
    """
    a, m = runs["analytic"], runs["mujoco"]
    k = min(len(a.time_s), len(m.time_s))
    return {
        "cross_track_rms_difference_m": abs(a.metrics()["cross_track_rms_m"] - m.metrics()["cross_track_rms_m"]),
        "point_distance_max_m": float(np.max(np.hypot(*(a.point_xy[:k] - m.point_xy[:k]).T))),
    }


def controller_vehicle(vehicle):
    """The vehicle the tracker's model is built on: ``vehicle`` itself, or where its wheels slip (or its floor has patches) its rolling
    twin, the same vehicle with every wheel rolling (``tyre.slip_stiffness_N`` and the brakes' anti-lock taken out) on a uniform floor.

    The tracker's inverse dynamics asks for accelerations of rolling wheels (a = a0 + B i); a slipping wheel's spin is the plant's
    own state, which the tracker does not feed back (its wheel-speed loop regulates each wheel's rolling speed over the ground,
    docs/control.md). The controller does not know the floor's patches: its side forces are the tyres' own mu's.
    """
    spec = vehicle.spec
    if not vehicle.arrays.nspin and not spec.floor.patches:
        return vehicle
    units = tuple(
        replace(u, tyre=replace(u.tyre, slip_stiffness_N=None) if has_slip(u.tyre) else u.tyre, brake=Brake()) for u in spec.units
    )
    return prepare(replace(spec, units=units, floor=replace(spec.floor, patches=())), vehicle.model)


def track(
    vehicle,
    reference: Reference,
    engine: str = "analytic",
    *,
    gains: Gains = Gains(),
    model: ModelOptions | None = None,
    analytic: AnalyticOptions | None = None,
    mujoco: MujocoOptions | None = None,
    diverged_m: float = 1.0,
    loop: str = "compiled",
) -> TrackRun:
    """Run the closed loop from rest at the path's start until the reference has rested :data:`SETTLE_S`.

    ``vehicle``: a spec or a prepared vehicle (prepared under ``model``). A
    cross-track error beyond ``diverged_m`` ends the run early (the metrics show it).
    ``loop``: ``compiled`` runs the controller in C with the engine
    (:mod:`agv_mj.control.native`; the Python loop where the engine has no
    compiled twin: the numpy engine, MuJoCo's Python wheel law); ``python``
    runs :class:`~agv_mj.control.tracker.Tracker` at every tick (its readable twin).
    """
    if loop not in LOOPS:
        raise EngineError(f"loop = {loop!r}: choose one of {', '.join(LOOPS)}")
    check_length(reference, 1.0 / gains.rate_hz)
    vehicle = prepare(vehicle, model)
    plant = engines.plant(vehicle, engine=engine, analytic=analytic, mujoco=mujoco)
    ctl = Tracker(model_of(controller_vehicle(vehicle)), reference, gains)
    T = ctl.dt
    k_end = int(round((reference.duration_s + SETTLE_S) / T))
    t = np.arange(k_end + 1) * T
    run = native.loop_for(plant) if loop == "compiled" else None
    if run is None:
        out = _python_loop(plant, ctl, reference, engine, t, diverged_m)
    else:
        rec = run(plant, ctl, reference, t, window_m=WINDOW_M, diverged_m=diverged_m)
        sl = slice(0, rec.struct.last + 1)
        out = TrackRun(
            engine=engine,
            time_s=t[sl],
            point_xy=rec.P[sl],
            states=rec.Q[sl],
            steer=rec.S[sl],
            current=rec.I[sl],
            cross_track_m=rec.E[sl],
            heading_err_rad=rec.H[sl],
            ref_xy=rec.RP[sl],
            omega=rec.W[sl],
            qpos=None if rec.QP is None else rec.QP[sl],
            F_z=rec.Z[sl],
        )
    if isinstance(plant, AnalyticPlant) and np.any(plant.model.arr.mu > 0):
        out.ground_forces, out.floor_mu = ground_forces(plant.model, out)
    return out


def ground_forces(model, run: TrackRun) -> tuple[np.ndarray, np.ndarray]:
    """The law's side and longitudinal ground forces ``(k, 2, n)`` at each sample of an analytic run, under the inputs held into it
    (sample k's are those commanded at k - 1; none at the start), and the floor's mu under each wheel ``(k, n)``."""
    out = np.zeros((len(run.time_s), 2, model.n))
    zero = np.zeros((1, model.n))
    steer, current = np.vstack([zero, run.steer[:-1]]), np.vstack([zero, run.current[:-1]])
    for k, q in enumerate(run.states):
        _, o = point.outputs(model.compiled, q, steer[k], current[k])
        out[k] = o[1], o[2]
    mu = np.broadcast_to(model.arr.mu, (len(run.time_s), model.n))
    if len(model.arr.patches):
        mu = model.wheels(run.states, steer)["mu"]
    return out, np.array(mu)


def _python_loop(plant, ctl: Tracker, reference: Reference, engine: str, t: np.ndarray, diverged_m: float) -> TrackRun:
    """The closed loop with the Python tracker at every tick."""
    n, T = ctl.model.n, ctl.dt
    k_end = len(t) - 1
    Q = None  # the plant's states (the controller's, then a slipping wheel's spin), sized at the first measurement
    P, RP = np.zeros((k_end + 1, 2)), np.zeros((k_end + 1, 2))
    S, I, W, Z = np.zeros((k_end + 1, n)), np.zeros((k_end + 1, n)), np.zeros((k_end + 1, n)), np.full((k_end + 1, n), np.nan)
    E, H = np.zeros(k_end + 1), np.zeros(k_end + 1)
    config = plant.configuration()
    QP = None if config is None else np.zeros((k_end + 1, len(config)))
    s_guess = 0.0
    last = k_end
    for k in range(k_end + 1):
        meas = plant.measure()
        if Q is None:
            Q = np.zeros((k_end + 1, len(meas.q)))
        steer, current = ctl(t[k], meas)
        Q[k], S[k], I[k], W[k] = meas.q, steer, current, meas.omega
        if meas.F_z is not None:
            Z[k] = meas.F_z
        if QP is not None:
            QP[k] = plant.configuration()
        P[k] = ctl.point(meas.q)
        RP[k] = ctl.last_ref["x"], ctl.last_ref["y"]
        s_guess, E[k], h = reference.track.nearest(P[k, 0], P[k, 1], s_guess, WINDOW_M)
        H[k] = wrap(meas.q[ITH] - h)
        if abs(E[k]) > diverged_m or not np.all(np.isfinite(meas.q)):
            last = k
            break
        if k < k_end:
            plant.advance(steer, current, T)
    sl = slice(0, last + 1)
    return TrackRun(
        engine=engine,
        time_s=t[sl],
        point_xy=P[sl],
        states=Q[sl],
        steer=S[sl],
        current=I[sl],
        cross_track_m=E[sl],
        heading_err_rad=H[sl],
        ref_xy=RP[sl],
        omega=W[sl],
        qpos=None if QP is None else QP[sl],
        F_z=Z[sl],
    )
