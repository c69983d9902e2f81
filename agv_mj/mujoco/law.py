"""The thesis's wheel law inside MuJoCo: the Python reference of the native plugin.

Each step, per wheel, from MuJoCo's state: the wheel centre B, the heading
``h`` (spin axis x up, on the ground), lateral ``n = z x h``, and the contact
point P: the rim's lowest point ``B + R e`` with ``e = (a_z a - z) / cos(gamma)``
(``a`` the spin axis, ``sin(gamma) = a_z`` its camber), which is straight below
B for an upright wheel and ``R a_z`` across for a cambered one (a Type B
column, docs/model.md). With ``v_P`` the velocity of the fork's point at P and
``v_C`` that of the wheel's material point there (``v_P`` plus the spin's
``R omega h``):

* lateral force ``-C_alpha alpha`` with the analytic engine's regularised
  ``alpha(h.v_P, n.v_P)`` (casters: Coulomb ``-k_cn F_z sat(n.v_P)``);
* rolling resistance ``F_roll = -f_r F_z sat(h.v_P)``, applied as the couple
  ``R F_roll n`` about the ground's lateral axis (the physical cause: the
  normal force sits ahead of the contact, so the couple is horizontal, also
  on a cambered wheel). A force at the contact would do no work on a rolling
  wheel; the couple makes the ground force ``F_slip`` carry it to the vehicle
  as the analytic engine's ``-f_r F_z``;
* longitudinal pure rolling by a stiff slip law ``-c (h.v_C)``: MuJoCo has
  no nonholonomic constraint, so the wheel's spin is tied to the ground by a
  damper on the slip velocity. ``c = k_spin / tau_slip`` with
  ``k_spin = (I_B + armature) / R^2`` and ``tau_slip`` (default 2 time steps,
  explicit-stable) the time in which a slip velocity decays; ``tau_slip -> 0``
  is pure rolling. The reflected inertia then appears by itself through the
  spinning wheel and the motor armature;
* the spin joint's damping ``D`` (the motor's viscous and back-EMF damping,
  which MuJoCo applies implicitly as ``-D omega``) moved to the rolling spin:
  ``-D (h.v_C) / R`` on the spin dof makes it ``-D v_long / R``, so the slip
  speed the tie needs does not brake the motor;
* a wheel whose tyre has longitudinal slip (``C_kappa > 0``, docs/limits.md)
  has no tie: its ground force is the brush tyre's under combined slip, at
  ``kappa = -(h.v_C) / |h.v_P|`` (:func:`~agv_mj.vehicle.wheel_law.contact_slip_ratio`, ``slipping_forces``),
  its spin damping stays MuJoCo's;
* every wheel's brake (the control of its ``<unit>_brake`` actuator, a
  zero-gear actuator on the spin joint: the torque in N m) acts as
  ``-|T_b| sat(omega)`` on the spin dof.

The force ``F_slip h + F_lat n`` is applied at P on the wheel body, with the
rolling couple: the wrench is projected on the motion subspaces ``cdof`` of
the dofs that move the wheel (its dof chain up to the root) and added to
``qfrc_passive``, as the plugin does. (With contact loads the normal force
acts at the collision sphere's lowest point, straight below B: on a cambered
wheel ``R sin(gamma)`` beside P, a moment about the heading that the planar
model has no place for.)

Normal load ``F_z``: ``prescribed`` (the spec's load model, as the analytic
engine) or ``contact`` (MuJoCo's normal contact force on the wheel, read after
the previous step's solver with ``mj_contactForce`` and cached: in the passive
stage ``efc_force`` is stale or uninitialised).

``mujoco.set_mjcb_passive`` is one global: :func:`installed` sets it in a
context manager that always restores the previous callback, and a registry
keyed by model lets several models run (each with at most one law; a model
not registered gets no wheel forces, never twice).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import mujoco
import numpy as np

from agv_mj.errors import EngineError
from agv_mj.formats.options import MujocoOptions
from agv_mj.mujoco.build import resolved, tau_slip
from agv_mj.vehicle import wheel_law
from agv_mj.vehicle.prepared import PreparedVehicle, prepare

_REGISTRY: dict[int, "WheelLaw"] = {}
_PREVIOUS: list = []


def _passive(m, d):
    law = _REGISTRY.get(id(m))
    if law is not None:
        law.apply(m, d)


@contextlib.contextmanager
def installed(law: "WheelLaw"):
    """Install ``law`` for its model for the duration of the ``with`` block."""
    key = id(law.model)
    if key in _REGISTRY:
        raise EngineError("a wheel law is already installed for this model; one law per model (forces would be counted twice)")
    if not _REGISTRY:
        prev = mujoco.get_mjcb_passive()
        if prev is not None and prev is not _passive:
            raise EngineError("another mjcb_passive callback is installed in this process; agv-mj will not replace it")
        _PREVIOUS.append(prev)
        mujoco.set_mjcb_passive(_passive)
    _REGISTRY[key] = law
    try:
        yield law
    finally:
        del _REGISTRY[key]
        if not _REGISTRY:
            mujoco.set_mjcb_passive(_PREVIOUS.pop())


def law_parameters(vehicle: PreparedVehicle, options: MujocoOptions = MujocoOptions()) -> dict:
    """The constants of the law that the model does not hold: per wheel ``(n,)`` in spec order, and the slip time constant.

    One source (:attr:`PreparedVehicle.law_constants`) for the Python
    reference and the native plugin's attributes; radius and spin inertia come
    from the model.
    """
    vehicle = prepare(vehicle)
    return {**vehicle.law_constants, "tau_slip": tau_slip(resolved(vehicle, options))}


def spin_inertia(m: mujoco.MjModel, body: int) -> float:
    """A wheel body's inertia about its spin axle plus the spin joint's armature (the plugin's arithmetic)."""
    j = m.body_jntadr[body]
    conj, a = np.zeros(4), np.zeros(3)
    mujoco.mju_negQuat(conj, m.body_iquat[body])
    mujoco.mju_rotVecQuat(a, m.jnt_axis[j], conj)
    inertia = m.body_inertia[body]
    return float(inertia[0] * a[0] * a[0] + inertia[1] * a[1] * a[1] + inertia[2] * a[2] * a[2] + m.dof_armature[m.jnt_dofadr[j]])


def dof_chain(m: mujoco.MjModel, body: int) -> np.ndarray:
    """Every dof whose motion moves ``body``, from its own up to the root (the plugin's order)."""
    while body > 0 and m.body_dofnum[body] == 0:
        body = m.body_parentid[body]
    out = []
    j = m.body_dofadr[body] + m.body_dofnum[body] - 1 if body > 0 else -1
    while j >= 0:
        out.append(j)
        j = m.dof_parentid[j]
    return np.array(out, dtype=int)


def brake_actuator(m: mujoco.MjModel, body: int) -> int:
    """A wheel body's brake: the first actuator on its spin joint with gear 0 (it applies nothing itself), -1 for none (the
    plugin's rule)."""
    joint = m.body_jntadr[body]
    for a in range(m.nu):
        if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and m.actuator_trnid[a, 0] == joint and m.actuator_gear[a, 0] == 0:
            return a
    return -1


def _rows(*columns) -> np.ndarray:
    """``(n, 3)`` from three columns (``np.stack(..., axis=1)``, without its checks: the law runs at every step)."""
    out = np.empty((len(columns[0]), 3))
    out[:, 0], out[:, 1], out[:, 2] = columns
    return out


def _cross(a, b):
    """Row-wise cross product, written out as ``mju_cross`` computes it."""
    return _rows(a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2], a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


@dataclass(frozen=True, kw_only=True)
class LawConstants:
    """The law's constants for one compiled model, per unit ``(n,)`` in spec order: what both the Python law and
    the trace's force columns use (the plugin holds the same, from its attributes and the model)."""

    n: int
    R: np.ndarray  # wheel radius [m], the collision sphere's
    C_alpha: np.ndarray
    k_cn: np.ndarray
    mu: np.ndarray  # the friction-limited tyre's coefficient, 0: linear
    mf_C: np.ndarray  # Magic Formula shape, 0: brush
    mf_E: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    F_static: np.ndarray
    c_slip: np.ndarray  # longitudinal slip damping k_spin / tau_slip [N s/m]
    C_kappa: np.ndarray  # longitudinal slip stiffness of a slipping wheel [N], 0: the tie
    mf_x: np.ndarray  # (n, 10): a Magic Formula tyre's longitudinal and combined-slip coefficients (vehicle/arrays.py)
    patches: np.ndarray  # the floor's patches, rows [X_min, X_max, Y_min, Y_max, mu]
    abs_slip: np.ndarray  # anti-lock brakes: the slip they hold, 0 none
    omega_eps: float  # the brakes' regularisation [rad/s]
    tau_slip_s: float
    v_eps: float
    law: str  # the regularisation

    @property
    def slip_tyre(self) -> tuple:
        """A slipping wheel's tyre constants, as :func:`agv_mj.vehicle.wheel_law.slipping_forces` takes them."""
        return (self.C_kappa, self.C_alpha, self.mf_C, self.mf_E, self.F_static, self.mf_x)

    @classmethod
    def of(
        cls, vehicle: PreparedVehicle, model: mujoco.MjModel, options: MujocoOptions, wheel_body: np.ndarray, geom: np.ndarray
    ) -> "LawConstants":
        p = law_parameters(vehicle, options)
        R = model.geom_size[geom, 0].copy()
        c_slip = np.array([spin_inertia(model, int(b)) for b in wheel_body]) / (R * R) / p["tau_slip"]
        return cls(
            n=vehicle.n,
            R=R,
            C_alpha=p["cornering"],
            k_cn=p["k_cn"],
            mu=p["mu"],
            mf_C=p["mf_c"],
            mf_E=p["mf_e"],
            k1=p["k1"],
            k2=p["k2"],
            F_static=p["fz"],
            c_slip=c_slip,
            C_kappa=p["c_kappa"],
            mf_x=p["mf_x"],
            patches=vehicle.arrays.patches,
            abs_slip=vehicle.arrays.abs_slip,
            omega_eps=vehicle.model.omega_eps_radps,
            tau_slip_s=p["tau_slip"],
            v_eps=vehicle.model.v_eps_mps,
            law=vehicle.model.regularisation,
        )


@dataclass(frozen=True, kw_only=True)
class WheelIds:
    """Where the units' wheels are in a compiled model (spec order)."""

    wheel_body: np.ndarray
    geom: np.ndarray
    spin_dof: np.ndarray

    @classmethod
    def of(cls, vehicle: PreparedVehicle, model: mujoco.MjModel) -> "WheelIds":
        name = lambda kind, s: mujoco.mj_name2id(model, kind, s)  # noqa: E731
        us = vehicle.spec.units
        return cls(
            wheel_body=np.array([name(mujoco.mjtObj.mjOBJ_BODY, f"{u.name}_wheel") for u in us]),
            geom=np.array([name(mujoco.mjtObj.mjOBJ_GEOM, f"{u.name}_collision") for u in us]),
            spin_dof=np.array([model.jnt_dofadr[name(mujoco.mjtObj.mjOBJ_JOINT, f"{u.name}_spin")] for u in us]),
        )


class WheelLaw:
    """The wheel force law for one compiled model (arrays over the n units, spec order).

    The Python reference of the native plugin (``agv_mj/native/wheel_law.c``):
    the same constants (:class:`LawConstants`: :func:`law_parameters`, radius
    and spin inertia read from the model), the same velocities (from ``cvel``
    at the tree's mass centre), the same generalised force (``cdof . wrench``
    along the wheel's dof chain), the same order of operations: the twin tests
    hold them bit for bit.
    """

    def __init__(
        self,
        vehicle: PreparedVehicle,
        model: mujoco.MjModel,
        options: MujocoOptions = MujocoOptions(),
        *,
        ids: WheelIds | None = None,
        constants: LawConstants | None = None,
    ):
        vehicle = prepare(vehicle)
        self.model, self.load = model, options.load
        ids = ids or WheelIds.of(vehicle, model)
        c = constants or LawConstants.of(vehicle, model, options, ids.wheel_body, ids.geom)
        self.constants = c
        self.n, self.v_eps, self.law = c.n, c.v_eps, c.law
        self.wheel_body, self.geom, self.spin_dof = ids.wheel_body, ids.geom, ids.spin_dof
        self.root = model.body_rootid[self.wheel_body]
        self.parent = model.body_parentid[self.wheel_body]
        self.unit_of_geom = {int(g): i for i, g in enumerate(self.geom)}
        self.chains = [dof_chain(model, int(b)) for b in self.wheel_body]
        self.spin_damping = np.array([model.dof_damping[ch[0]] for ch in self.chains])
        self.spin_first = np.array([ch[0] for ch in self.chains])  # each chain's first dof: the wheel's spin
        # Every chain's dofs in one row list, wheel by wheel (the plugin's order of additions, :meth:`apply`).
        self.row_wheel = np.array([i for i, ch in enumerate(self.chains) for _ in ch], dtype=int)
        self.row_dof = np.array([dof for ch in self.chains for dof in ch], dtype=int)
        self.C_alpha, self.k_cn, self.k1, self.k2 = c.C_alpha, c.k_cn, c.k1, c.k2
        self.tyre = (c.mu, c.mf_C, c.mf_E, c.F_static)
        self.R, self.tau_slip_s, self.c_slip, self.F_static = c.R, c.tau_slip_s, c.c_slip, c.F_static
        self.F_z = self.F_static.copy()  # cache: loads for the next passive evaluation
        self.slipping = c.C_kappa > 0
        self.some_slip, self.all_slip = bool(self.slipping.any()), bool(self.slipping.all())
        self.patches = c.patches
        brake_act = np.array([brake_actuator(model, int(b)) for b in self.wheel_body])
        self.has_brake, self.brake_ctrl = brake_act >= 0, np.maximum(brake_act, 0)  # (the ctrl index read, 0 where none)

    def kinematics(self, d: mujoco.MjData) -> dict:
        """Contact-point quantities of every wheel, arrays ``(n,)`` / ``(n, 3)``."""
        b = self.wheel_body
        xpos = d.xpos[b]
        axis = d.xmat[b][:, [1, 4, 7]]  # spin axis (local y), world
        hn = np.sqrt(axis[:, 1] * axis[:, 1] + axis[:, 0] * axis[:, 0])
        h = _rows(axis[:, 1] / hn, -axis[:, 0] / hn, 0.0)
        nvec = _rows(-h[:, 1], h[:, 0], 0.0)
        w, vlin = d.cvel[b, :3], d.cvel[b, 3:]
        wf = d.cvel[self.parent, :3]  # the fork's (or chassis's) rotation: no spin
        rB = xpos - d.subtree_com[self.root]
        # Contact point: the rim's lowest point, B + R e with e = (a_z a - z) / cos(gamma): R a_z n across, -R cos(gamma) down.
        cg = np.sqrt(1 - axis[:, 2] * axis[:, 2])
        off = _rows(self.R * axis[:, 2] * nvec[:, 0], self.R * axis[:, 2] * nvec[:, 1], -self.R * cg)
        vB = vlin + _cross(w, rB)
        vP = vB + _cross(wf, off)
        vC = vB + _cross(w, off)
        return dict(
            axis=axis,
            h=h,
            n=nvec,
            rP=rB + off,
            pw=xpos + off,  # the contact point in the world
            cg=cg,
            v_long=h[:, 0] * vP[:, 0] + h[:, 1] * vP[:, 1],
            v_lat=nvec[:, 0] * vP[:, 0] + nvec[:, 1] * vP[:, 1],
            v_slip=h[:, 0] * vC[:, 0] + h[:, 1] * vC[:, 1],
            speed=np.sqrt(vP[:, 0] * vP[:, 0] + vP[:, 1] * vP[:, 1]),
        )

    def forces(self, d: mujoco.MjData) -> dict:
        k = self.kinematics(d)
        eps, law = self.v_eps, self.law
        F_z = self.F_z
        alpha = wheel_law.slip_angle(k["v_long"], k["v_lat"], eps, law)
        mu, mf_C, mf_E, F_static = self.tyre
        if len(self.patches):  # the floor's friction at the contact points
            mu = wheel_law.floor_mu(k["pw"][:, 0], k["pw"][:, 1], mu, self.patches)
        slipping = self.slipping
        if not self.all_slip:  # (a slipping wheel's side force is its tyre's under combined slip, below)
            F_lat = wheel_law.lateral_force(alpha, self.C_alpha, F_z, mu, mf_C, mf_E, F_static) + wheel_law.coulomb_side_force(
                k["v_lat"], F_z, self.k_cn, eps, law
            )
        F_roll = wheel_law.rolling_force(k["v_long"], k["speed"], F_z, self.k1, self.k2, eps, law)
        F_slip = -self.c_slip * k["v_slip"]
        kappa = np.zeros(self.n)
        if self.some_slip:
            kappa = np.where(slipping, wheel_law.contact_slip_ratio(k["v_slip"], k["v_long"], eps, law), 0.0)
            Fx, Fy = wheel_law.slipping_forces(kappa, k["v_lat"], alpha, self.constants.slip_tyre, F_z, mu, self.k_cn, eps, law)
            if self.all_slip:
                F_slip, F_lat = Fx, Fy
            else:
                F_slip, F_lat = np.where(slipping, Fx, F_slip), np.where(slipping, Fy, F_lat)
        k.update(alpha=alpha, F_lat=F_lat, F_long=F_slip, F_roll=F_roll, F_z=F_z.copy(), kappa=kappa)
        return k

    def apply(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """The passive callback body: add the wheel forces to ``qfrc_passive`` (wheel by wheel in body order, as the plugin)."""
        f = self.forces(d)
        F = f["F_long"][:, None] * f["h"] + f["F_lat"][:, None] * f["n"]
        T = (f["F_roll"] * self.R / f["cg"])[:, None] * f["n"]  # the rolling couple about the ground's lateral axis: R F_roll on the axle
        tc = _cross(f["rP"], F) + T
        # The brakes on the spins (a rolling wheel's reaches the ground through the tie), all wheels at once.
        has_brake = self.has_brake
        T_b = np.where(has_brake, d.ctrl[self.brake_ctrl], 0.0) * wheel_law.abs_release(
            f["kappa"], f["v_long"], self.constants.abs_slip, self.v_eps, self.law
        )
        brake = wheel_law.brake_torque(T_b, d.qvel[self.spin_first], self.constants.omega_eps, self.law)
        # Each wheel's wrench along its chain, cdof . (torque, force), the chains' rows wheel by wheel: np.add.at adds them one row
        # after another, so a dof the chains share (the chassis's) sums its wheels in body order, as the plugin's loop.
        qfrc, cd = d.qfrc_passive, d.cdof[self.row_dof]
        tw, Fw = tc[self.row_wheel], F[self.row_wheel]
        np.add.at(
            qfrc,
            self.row_dof,
            (cd[:, 0] * tw[:, 0] + cd[:, 1] * tw[:, 1] + cd[:, 2] * tw[:, 2])
            + (cd[:, 3] * Fw[:, 0] + cd[:, 4] * Fw[:, 1] + cd[:, 5] * Fw[:, 2]),
        )
        # Then on each spin (a dof of its wheel's chain alone: after its wrench, as the plugin): a rolling wheel's spin damping moved
        # from the spin to the rolling spin v_long / R, and the brake.
        rolling = ~self.slipping
        qfrc[self.spin_first[rolling]] -= (self.spin_damping * f["v_slip"] / self.R)[rolling]
        qfrc[self.spin_first[has_brake]] += brake[has_brake]

    def update_loads(self, d: mujoco.MjData) -> None:
        """After a step: cache the normal loads the next step will use."""
        if self.load == "prescribed":
            return
        Fz = np.zeros(self.n)
        f6 = np.zeros(6)
        for ci in range(d.ncon):
            con = d.contact[ci]
            i = self.unit_of_geom.get(int(con.geom1), self.unit_of_geom.get(int(con.geom2)))
            if i is None or con.efc_address < 0:
                continue
            if con.dim == 1:  # a frictionless contact's one row is its normal force (the plugin's arithmetic)
                Fz[i] += d.efc_force[con.efc_address]
            else:
                mujoco.mj_contactForce(self.model, d, ci, f6)
                Fz[i] += f6[0]
        self.F_z = Fz
