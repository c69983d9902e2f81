"""Comparison cases: one TOML file in ``compare/`` per experiment.

A case names a vehicle file, the inputs and duration, the step sizes and
options of each engine, the signals compared with their tolerances, and the
thesis's qualitative claims as checks (``docs/compare.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from agv_mj import schema
from agv_mj.errors import Problem, SpecError
from agv_mj.spec import VehicleSpec, _schedule, check_inputs_for, load_spec, read_toml

_num = schema._num

SIGNAL_TOL = schema.Table(
    "A compared signal (a trace column) and its tolerances.",
    {
        "name": schema.Field("string", "Trace column, e.g. u_mps or front.slip_rad.", required=True),
        "max_abs": _num("Largest allowed |analytic - mujoco| over the run.", gt=0),
        "normalised": _num("Largest allowed max error / range of the analytic signal.", gt=0),
        "rms": _num("Largest allowed RMS of the error (for signals whose max error sits in a known transient).", gt=0),
        "note": schema.Field("string", "Why this tolerance / what remains different.", default=""),
    },
)

CHECK_KINDS = ("near_zero", "settles", "decays", "grows", "larger")

CHECK = schema.Table(
    "A qualitative claim of the thesis, checked on a trace.",
    {
        "claim": schema.Field("string", "The claim in words, with its place in the thesis.", required=True),
        "kind": schema.Field("enum", "The test applied.", required=True, choices=CHECK_KINDS),
        "signals": schema.Field("strings", "Trace columns the check reads.", required=True),
        "t_start_s": _num("Start of the window.", default=0.0, ge=0),
        "t_end_s": _num("End of the window (default: end of run).", gt=0),
        "tol": _num("Tolerance of the test.", default=0.0, ge=0),
        "holds": schema.Field("enum", "Whether the claim holds in agv-mj's model.", default="yes", choices=("yes", "no")),
        "reason": schema.Field("string", "Why a claim does not hold (required with holds = no).", default=""),
        "engines": schema.Field("enum", "Which traces the check runs on.", default="both", choices=("both", "analytic", "mujoco")),
    },
)

CASE = schema.Table(
    "A comparison case.",
    {
        "case": schema.Table(
            "What to run.",
            {
                "name": schema.Field("string", "Case name.", required=True),
                "description": schema.Field("string", "What the case reproduces.", default=""),
                "model": schema.Field("string", "Vehicle file, relative to the case file.", required=True),
                "duration_s": _num("Run length.", gt=0),
                "dof": schema.Field("integer", "Override of the analytic DOF.", ge=2, le=4),
                "output_dt_s": _num("Sampling of both traces.", default=0.01, gt=0),
            },
            required=True,
        ),
        "inputs": schema.INPUTS,
        "analytic": schema.Table(
            "Analytic engine options.",
            {
                "dt_s": _num("RK4 step (first trial step for rk45).", default=5e-4, gt=0),
                "method": schema.Field("enum", "Integrator.", default="rk4", choices=("rk4", "rk45")),
            },
        ),
        "mujoco": schema.Table(
            "MuJoCo engine options.",
            {
                "base": schema.Field("enum", "Base joints.", default="planar", choices=("planar", "free")),
                "load": schema.Field("enum", "Normal loads.", default="prescribed", choices=("prescribed", "contact")),
                "timestep_s": _num("MuJoCo time step.", default=5e-4, gt=0),
                "tau_slip_s": _num("Slip time constant of the longitudinal law (default 2 steps).", gt=0),
            },
        ),
        "signals": schema.ArrayOf("Compared signals (`[[signals]]`).", SIGNAL_TOL, min_items=1),
        "final_pose": schema.Table(
            "Tolerances on the final pose.",
            {
                "position_m": _num("Largest distance between the final positions.", gt=0),
                "yaw_rad": _num("Largest difference of the final yaw.", gt=0),
            },
        ),
        "checks": schema.ArrayOf("Qualitative claims (`[[checks]]`).", CHECK),
    },
)


@dataclass(frozen=True)
class Case:
    """A loaded comparison case (paths resolved, inputs checked against the vehicle)."""

    name: str
    path: Path
    spec: VehicleSpec
    schedule: object
    duration_s: float
    output_dt_s: float
    analytic: dict
    mujoco: dict
    signals: tuple
    final_pose: dict
    checks: tuple
    description: str = ""


def load_case(path: str | Path) -> Case:
    """Read and validate a case file. Raises :class:`SpecError` with every problem."""
    path = Path(path)
    file = str(path)
    doc = read_toml(path)
    problems: list[Problem] = []
    clean = schema.validate(CASE, doc, (), file, problems)
    if problems:
        raise SpecError(problems)
    for i, c in enumerate(clean["checks"]):
        if c["holds"] == "no" and not c["reason"]:
            problems.append(Problem(file, f"checks[{i}].reason", None, "is required when holds = \"no\": say why the claim does not hold"))
    model_path = (path.parent / clean["case"]["model"]).resolve()
    spec = load_spec(model_path)
    if clean["case"].get("dof") is not None:
        spec = replace(spec, dof=clean["case"]["dof"])
    schedule = spec.inputs
    if "inputs" in doc:
        problems += check_inputs_for(spec, clean["inputs"], file)
        schedule = _schedule(clean["inputs"], spec.source_frame)
    if schedule is None:
        problems.append(Problem(file, "inputs", None, f"is required: the vehicle file {model_path.name} has no [inputs] either"))
    columns = _trace_columns(spec)
    for i, s in enumerate(clean["signals"]):
        if s["name"] not in columns:
            import difflib

            close = difflib.get_close_matches(s["name"], columns, n=1)
            problems.append(Problem(file, f"signals[{i}].name", s["name"], "is not a trace column", hint=f"did you mean '{close[0]}'?" if close else None))
        if not {"max_abs", "normalised", "rms"} & set(s):
            problems.append(Problem(file, f"signals[{i}]", None, "needs at least one tolerance: max_abs, normalised or rms"))
    for i, c in enumerate(clean["checks"]):
        for sname in c["signals"]:
            if sname not in columns:
                problems.append(Problem(file, f"checks[{i}].signals", sname, "is not a trace column"))
        need = 2 if c["kind"] == "larger" else 1
        if len(c["signals"]) < need:
            problems.append(Problem(file, f"checks[{i}].signals", list(c["signals"]), f"kind {c['kind']} needs at least {need} signals"))
    if problems:
        raise SpecError(problems)
    duration = clean["case"].get("duration_s") or schedule.duration_s
    return Case(
        name=clean["case"]["name"],
        path=path,
        spec=spec,
        schedule=schedule,
        duration_s=duration,
        output_dt_s=clean["case"]["output_dt_s"],
        analytic=clean.get("analytic") or {"dt_s": 5e-4, "method": "rk4"},
        mujoco=clean.get("mujoco") or {"base": "planar", "load": "prescribed", "timestep_s": 5e-4},
        signals=tuple(clean["signals"]),
        final_pose=clean.get("final_pose") or {},
        checks=tuple(clean["checks"]),
        description=clean["case"]["description"],
    )


def _trace_columns(spec: VehicleSpec) -> list[str]:
    from agv_mj.trace import BODY_COLUMNS, UNIT_COLUMNS

    return list(BODY_COLUMNS) + [f"{u.name}.{c}" for u in spec.units for c in UNIT_COLUMNS]
