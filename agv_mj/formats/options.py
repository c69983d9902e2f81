"""Engine and run options: one typed declaration each.

Each option is declared once here, with its default, bounds, choices and
meaning; the command-line flags (``agv_mj.cli.options``), the case-file
tables (``[model]``, ``[analytic]``, ``[mujoco]``), the JSON Schema and the
tables in ``docs/`` are derived from these declarations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from agv_mj.formats.declare import decl

V_EPS_MPS = 0.05


@dataclass(frozen=True, kw_only=True)
class ModelOptions:
    """Physics options shared by both engines (``[model]`` in a case file)."""

    v_eps_mps: float = decl(
        V_EPS_MPS, gt=0, cli="--v-eps",
        doc="Low-speed regularisation of the slip angle and of the Coulomb laws (docs/model.md, Low-speed regularisation).",
    )
    omega_eps_radps: float = decl(0.5, gt=0, cli="--omega-eps", doc="Regularisation of motor static friction at the motor shaft (analytic engine).")
    regularisation: Literal["compact", "smooth"] = decl(
        "compact", cli="--regularisation",
        doc="compact: the thesis's law exactly wherever |v| >= v_eps, a C1 blend below it (no bias at working speeds); "
        "smooth: sqrt smoothing everywhere (relative bias about (v_eps / v)^2 / 2 at speed v).",
    )
    unit_masses: Literal["distributed", "lumped"] = decl(
        "distributed", cli="--unit-masses",
        doc="distributed: each unit's mass at its wheel centre (a caster's mass swings with it); lumped: all mass in the main body at the mass centre (the thesis's reading).",
    )
    steering: Literal["ideal", "servo"] = decl(
        "ideal", cli="--steering",
        doc="ideal: each steered wheel takes the commanded angle at once (the thesis's reading, quasi-static); servo: a position loop with the steering motor's stall torque, on the steered inertia.",
    )


@dataclass(frozen=True, kw_only=True)
class AnalyticOptions:
    """Options of the analytic engine (``[analytic]`` in a case file)."""

    engine: Literal["compiled", "numpy"] = decl(
        "compiled", cli="--analytic-engine", doc="compiled: the C implementation, the whole run in compiled code; numpy: the readable reference (the same model, ~300 times slower)."
    )
    method: Literal["rk4", "rk45"] = decl("rk4", cli="--method", doc="Integrator: classical RK4 at a fixed step, or adaptive Dormand-Prince 5(4).")
    dt_s: float | None = decl(
        None, gt=0, cli="--dt", doc="RK4 step (first trial step for rk45); default: the longest of 0.5 ms, 0.25 ms, ... within the step's stability limit."
    )
    rtol: float = decl(1e-6, gt=0, cli="--rtol", doc="rk45: relative error per step and state component.")
    atol: float = decl(1e-8, gt=0, cli="--atol", doc="rk45: absolute error per step and state component.")
    check_step: bool = decl(True, doc="Refuse an RK4 step beyond the stability limit of the low-speed tyre damping.")


@dataclass(frozen=True, kw_only=True)
class MujocoOptions:
    """Options of the MuJoCo engine (``[mujoco]`` in a case file)."""

    base: Literal["planar", "free"] = decl("planar", cli="--base", doc="Base joints: planar (slide x, slide y, hinge z: the thesis's DOF) or a free joint.")
    load: Literal["prescribed", "contact"] = decl(
        "prescribed", cli="--load", doc="Normal loads: the spec's load model (as the analytic engine) or MuJoCo's contact forces (needs base = free)."
    )
    timestep_s: float | None = decl(
        None, gt=0, cli="--timestep", doc="MuJoCo time step; default: the longest of 0.5 ms, 0.25 ms, ... within the step's stability limit."
    )
    tau_slip_s: float | None = decl(None, gt=0, cli="--tau-slip", doc="Slip time constant of the longitudinal law (default 2 time steps).")
    contact_timeconst_s: float = decl(0.004, gt=0, doc="solref time constant of the wheel-floor contact (free base).")
    integrator: Literal["euler", "implicitfast", "rk4"] = decl("implicitfast", cli="--integrator", doc="MuJoCo integrator.")
    force_law: Literal["plugin", "python"] = decl("plugin", cli="--force-law", doc="Wheel law: the native plugin, or the Python reference callback.")
    check_step: bool = decl(True, doc="Refuse a time step beyond the stability limit of the low-speed tyre damping.")

    def check(self):
        out = []
        if self.load == "contact" and self.base != "free":
            out.append((("load",), self.load, "needs base = 'free': the planar base has no vertical freedom, so contacts carry no weight"))
        if self.base == "free" and self.timestep_s is not None and self.contact_timeconst_s < 2 * self.timestep_s:
            out.append((("contact_timeconst_s",), self.contact_timeconst_s, f"must be >= 2 x timestep_s = {2 * self.timestep_s} for a stable contact"))
        return out


@dataclass(frozen=True, kw_only=True)
class RunOptions:
    """Length and sampling of a run."""

    duration_s: float | None = decl(None, gt=0, cli="--duration", doc="Run length (default: the schedule's duration_s).")
    output_dt_s: float = decl(0.01, gt=0, cli="--output-dt", doc="Sampling interval of the trace.")
