"""Loading a comparison case: the file's declaration, then the vehicle and the columns it names."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from agv_mj.errors import Problem, SpecError
from agv_mj.formats.case import CaseFile
from agv_mj.formats.files import read_toml
from agv_mj.formats.signals import Schedule
from agv_mj.formats.trace import BODY_COLUMNS, UNIT_COLUMNS
from agv_mj.formats.validate import did_you_mean, parse
from agv_mj.formats.vehicle import VehicleSpec
from agv_mj.vehicle.load import check_inputs_for, load_spec_with, schedule_in_iso
from agv_mj.vehicle.prepared import PreparedVehicle


@dataclass(frozen=True)
class Case:
    """A loaded comparison case (paths resolved, inputs checked against the vehicle)."""

    file: CaseFile
    path: Path
    spec: VehicleSpec
    schedule: Schedule
    duration_s: float

    name = property(lambda self: self.file.case.name)
    description = property(lambda self: self.file.case.description)
    output_dt_s = property(lambda self: self.file.case.output_dt_s)
    model = property(lambda self: self.file.model)
    model_path = property(lambda self: (self.path.parent / self.file.case.model).resolve())  # the vehicle file (before overrides)
    overrides = property(lambda self: dict(self.file.overrides))
    analytic = property(lambda self: self.file.analytic)
    mujoco = property(lambda self: self.file.mujoco)
    signals = property(lambda self: self.file.signals)
    final_pose = property(lambda self: self.file.final_pose)
    checks = property(lambda self: self.file.checks)

    @cached_property
    def vehicle(self) -> PreparedVehicle:
        """The case's vehicle prepared under its ``[model]`` options, once for every run of the case."""
        return PreparedVehicle(self.spec, self.file.model)

    def variant_schedules(self) -> dict:
        """The variants' schedules in ISO 8855 (written in the vehicle file's frame, like ``[inputs]``)."""
        return {name: schedule_in_iso(s, self.spec.source_frame) for name, s in self.file.variants.items()}


def trace_columns(spec: VehicleSpec) -> list[str]:
    return list(BODY_COLUMNS) + [f"{u.name}.{c}" for u in spec.units for c in UNIT_COLUMNS]


def load_case(path: str | Path) -> Case:
    """Read and validate a case file. Raises :class:`SpecError` with every problem."""
    path = Path(path)
    file = str(path)
    raw = read_toml(path)
    cf = parse(CaseFile, raw, file)
    model_path = (path.parent / cf.case.model).resolve()
    # The case's DOF is one more field of the vehicle file, so the vehicle is checked at the DOF it runs at.
    overrides = dict(cf.overrides) | ({"dof": cf.case.dof} if cf.case.dof is not None else {})
    tables = {"floor": raw["floor"]} if cf.floor is not None else None  # the case's floor replaces the vehicle file's
    spec = load_spec_with(model_path, overrides, file, f"{file}: case.model", tables)
    problems: list[Problem] = []
    schedule = spec.inputs
    if cf.inputs is not None:
        problems += check_inputs_for(spec, cf.inputs, file)
        schedule = schedule_in_iso(cf.inputs, spec.source_frame)
    if schedule is None:
        problems.append(Problem(file, "inputs", None, f"is required: the vehicle file {model_path.name} has no [inputs] either"))
    columns = trace_columns(spec)
    for i, s in enumerate(cf.signals):
        if s.name not in columns:
            problems.append(Problem(file, f"signals[{i}].name", s.name, "is not a trace column", hint=did_you_mean(s.name, columns)))
    for name, sched in cf.variants.items():
        problems += check_inputs_for(spec, sched, file, prefix=f"variants.{name}")
    for i, c in enumerate(cf.checks):
        for sname in c.signals:
            variant, _, column = sname.rpartition(":")
            if variant and variant not in cf.variants:
                problems.append(
                    Problem(
                        file,
                        f"checks[{i}].signals",
                        sname,
                        "names no variant",
                        choices=tuple(cf.variants) or ("(none)",),
                        hint=did_you_mean(variant, cf.variants),
                    )
                )
            elif column not in columns:
                problems.append(Problem(file, f"checks[{i}].signals", sname, "is not a trace column", hint=did_you_mean(column, columns)))
    duration = cf.case.duration_s or (schedule.duration_s if schedule is not None else None)
    for i, c in enumerate(cf.checks):
        if duration is not None and c.t_start_s >= duration:
            problems.append(
                Problem(
                    file,
                    f"checks[{i}].t_start_s",
                    c.t_start_s,
                    f"must be below the run's duration_s = {duration:g}: the window would be empty",
                )
            )
        if duration is not None and c.t_end_s is not None and c.t_end_s > duration + 1e-9:
            problems.append(Problem(file, f"checks[{i}].t_end_s", c.t_end_s, f"must be at most the run's duration_s = {duration:g}"))
    if problems:
        raise SpecError(problems)
    return Case(file=cf, path=path, spec=spec, schedule=schedule, duration_s=duration)
