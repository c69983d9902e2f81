"""Engine and run options: one typed declaration each.

Each option is declared once here, with its default, bounds, choices and
meaning; the command-line flags (``agv_mj.cli.options``), the case-file
tables (``[model]``, ``[analytic]``, ``[mujoco]``), the JSON Schema and the
tables in ``docs/`` are derived from these declarations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from agv_mj.formats.declare import decl

V_EPS_MPS = 0.05

# The engines by name (the registry, agv_mj.engines, holds one per name; the option groups below are theirs).
ENGINE_NAMES = ("analytic", "mujoco")
# What `agv-mj equations --format` writes (agv_mj.equations.render).
EQUATION_FORMATS = ("markdown", "latex", "json", "python")


@dataclass(frozen=True, kw_only=True)
class ModelOptions:
    """Physics options shared by both engines (``[model]`` in a case file)."""

    v_eps_mps: float = decl(
        V_EPS_MPS,
        ge=1e-6,
        le=1.0,
        cli="--v-eps",
        doc="Low-speed regularisation of the slip angle and of the Coulomb laws (docs/model.md, Low-speed regularisation).",
    )
    omega_eps_radps: float = decl(
        0.5, ge=1e-6, le=100.0, cli="--omega-eps", doc="Regularisation of motor static friction at the motor shaft (analytic engine)."
    )
    regularisation: Literal["compact", "smooth"] = decl(
        "compact",
        cli="--regularisation",
        doc="compact: the thesis's law exactly wherever |v| >= v_eps, a C1 blend below it (no bias at working speeds); "
        "smooth: sqrt smoothing everywhere (relative bias about (v_eps / v)^2 / 2 at speed v).",
    )
    unit_masses: Literal["distributed", "lumped"] = decl(
        "distributed",
        cli="--unit-masses",
        doc="distributed: each unit's mass at its wheel centre (a caster's mass swings with it); lumped: all mass in "
        "the main body at the mass centre (the thesis's reading).",
    )
    type_b: Literal["planar", "exact"] = decl(
        "planar",
        cli="--type-b",
        doc="Type B columns in the analytic engine: planar: the thesis's reading (the effective offset turned about joint A, eqs. "
        "2.17-2.18); exact: the contact point of the real inclined axis (the offset d swings about the column's foot and the "
        "cambered wheel touches at its rim's lowest point; docs/model.md). MuJoCo always turns the real axis. exact needs "
        "steering = 'ideal'.",
    )
    steering: Literal["ideal", "servo"] = decl(
        "ideal",
        cli="--steering",
        doc="ideal: each steered wheel takes the commanded angle at once (the thesis's reading, quasi-static); servo: "
        "a position loop with the steering motor's stall torque, on the steered inertia.",
    )

    def check(self):
        if self.type_b == "exact" and self.steering != "ideal":
            return [
                (
                    ("type_b",),
                    self.type_b,
                    "needs steering = 'ideal' (a servo's steering rate would move the contact point off a rotation about A)",
                )
            ]
        return []


@dataclass(frozen=True, kw_only=True)
class AnalyticOptions:
    """Options of the analytic engine (``[analytic]`` in a case file)."""

    engine: Literal["compiled", "numpy"] = decl(
        "compiled",
        cli="--analytic-engine",
        doc="compiled: the C implementation, the whole run in compiled code; numpy: the readable reference (the same "
        "model, ~300 times slower).",
    )
    method: Literal["rk4", "rk45"] = decl(
        "rk4", cli="--method", doc="Integrator: classical RK4 at a fixed step, or adaptive Dormand-Prince 5(4)."
    )
    dt_s: float | None = decl(
        None,
        ge=1e-7,
        le=0.1,
        cli="--dt",
        doc="RK4 step (first trial step for rk45); default: the longest of 0.5 ms, 0.25 ms, ... within the step's stability limit.",
    )
    rtol: float = decl(1e-6, ge=1e-14, le=0.1, cli="--rtol", doc="rk45: relative error per step and state component.")
    atol: float = decl(1e-8, ge=1e-16, le=1.0, cli="--atol", doc="rk45: absolute error per step and state component.")
    check_step: bool = decl(True, doc="Refuse an RK4 step beyond the stability limit of the low-speed tyre damping.")


@dataclass(frozen=True, kw_only=True)
class MujocoOptions:
    """Options of the MuJoCo engine (``[mujoco]`` in a case file)."""

    base: Literal["planar", "free"] = decl(
        "planar", cli="--base", doc="Base joints: planar (slide x, slide y, hinge z: the thesis's DOF) or a free joint."
    )
    load: Literal["prescribed", "contact"] = decl(
        "prescribed",
        cli="--load",
        doc="Normal loads: the spec's load model (as the analytic engine) or MuJoCo's contact forces (needs base = free).",
    )
    timestep_s: float | None = decl(
        None,
        ge=1e-7,
        le=0.1,
        cli="--timestep",
        doc="MuJoCo time step; default: the longest of 0.5 ms, 0.25 ms, ... within the step's stability limit.",
    )
    tau_slip_s: float | None = decl(
        None, ge=1e-7, le=1.0, cli="--tau-slip", doc="Slip time constant of the longitudinal law (default 2 time steps)."
    )
    contact_timeconst_s: float = decl(0.004, gt=0, doc="solref time constant of the wheel-floor contact (free base).")
    integrator: Literal["euler", "implicitfast", "rk4"] = decl("implicitfast", cli="--integrator", doc="MuJoCo integrator.")
    force_law: Literal["plugin", "python"] = decl(
        "plugin", cli="--force-law", doc="Wheel law: the native plugin, or the Python reference callback."
    )
    check_step: bool = decl(True, doc="Refuse a time step beyond the stability limit of the low-speed tyre damping.")

    def check(self):
        out = []
        if self.load == "contact" and self.base != "free":
            out.append((("load",), self.load, "needs base = 'free': the planar base has no vertical freedom, so contacts carry no weight"))
        if self.base == "free" and self.timestep_s is not None and self.contact_timeconst_s < 2 * self.timestep_s:
            out.append(
                (
                    ("contact_timeconst_s",),
                    self.contact_timeconst_s,
                    f"must be >= 2 x timestep_s = {2 * self.timestep_s} for a stable contact",
                )
            )
        return out


@dataclass(frozen=True, kw_only=True)
class RunOptions:
    """Length and sampling of a run."""

    duration_s: float | None = decl(None, gt=0, le=1e6, cli="--duration", doc="Run length (default: the schedule's duration_s).")
    output_dt_s: float = decl(0.01, ge=1e-5, le=10.0, cli="--output-dt", doc="Sampling interval of the trace.")


MAX_SAMPLES = 1_000_000  # trace rows of one run: about 60 columns x 8 bytes each
MAX_STEPS = 20_000_000  # integration steps of one run (the controls of a MuJoCo run are one array)


def run_problems(duration_s: float, output_dt_s: float, step_s: float | None = None, *, step_divides: bool = False) -> list[str]:
    """What is wrong with a run of ``duration_s`` sampled every ``output_dt_s`` at ``step_s`` (empty: fine).

    ``step_divides``: the engine samples on its step grid, so the step must divide the output interval (MuJoCo).
    """
    out = []
    if not output_dt_s <= duration_s:
        out.append(
            f"duration_s = {duration_s:g} is shorter than output_dt_s = {output_dt_s:g}: the trace would have one "
            f"row; give a duration of at least one output interval"
        )
        return out
    k = duration_s / output_dt_s
    if abs(k - round(k)) > 1e-6 * max(1.0, k):
        lo, hi = math.floor(k) * output_dt_s, math.ceil(k) * output_dt_s
        out.append(f"duration_s = {duration_s:g} is not a multiple of output_dt_s = {output_dt_s:g}: give {lo:.10g} or {hi:.10g}")
    if k > MAX_SAMPLES:
        out.append(
            f"duration_s = {duration_s:g} at output_dt_s = {output_dt_s:g} gives {k:.3g} samples; at most "
            f"{MAX_SAMPLES:g} fit in memory: lengthen output_dt_s or split the run"
        )
    if step_s is not None and duration_s / step_s > MAX_STEPS:
        out.append(
            f"duration_s = {duration_s:g} at a step of {step_s:g} s is {duration_s / step_s:.3g} steps; at most "
            f"{MAX_STEPS:g}: shorten the run or lengthen the step"
        )
    if step_s is not None and step_divides:
        r = output_dt_s / step_s
        if abs(r - round(r)) > 1e-6 * max(1.0, r) or step_s > output_dt_s:
            out.append(f"the time step {step_s:g} s must divide output_dt_s = {output_dt_s:g} (the trace is sampled on the step grid)")
    return out
