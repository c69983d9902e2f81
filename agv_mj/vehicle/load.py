"""Loading a vehicle file: the declared fields, then the checks that combine fields.

Field by field, the file is checked by its declaration
(:class:`agv_mj.formats.vehicle.VehicleSpec`); only when every field is valid
do the checks that combine several run (unique names and points, masses, roll
stability, inputs against units, load shares, support). A file written in the
thesis's frame (x forward, y right, z down) is converted by a rotation of
180 degrees about x: y, steering and caster angles, steering inputs and I_xz
change sign; x, lengths, masses and the other inertias do not. Units come out
in the thesis's order: driving, steering, driving_steering, caster.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from agv_mj.errors import Problem, SpecError
from agv_mj.formats.files import read_toml
from agv_mj.formats.forces import has_slip
from agv_mj.formats.signals import Schedule
from agv_mj.formats.validate import did_you_mean, parse
from agv_mj.formats.vehicle import GRAVITY_MPS2, Unit, VehicleSpec
from agv_mj.vehicle import loads
from agv_mj.vehicle.mass import LayoutError, mass_layout


def _thesis_to_iso_unit(u: Unit) -> Unit:
    """Rotate a unit written in the thesis frame by 180 deg about x."""
    x, y = u.position_m
    changes = {"position_m": (x, 0.0 - y)}  # 0.0 - y: no negative zero
    if u.steer_limits_rad is not None:
        lo, hi = u.steer_limits_rad
        changes["steer_limits_rad"] = (0.0 - hi, 0.0 - lo)
    if u.caster is not None:
        changes["caster"] = replace(u.caster, initial_angle_rad=0.0 - u.caster.initial_angle_rad)
    return replace(u, **changes)


def _cross_checks(spec: VehicleSpec, file: str) -> list[Problem]:
    """Checks that need more than one field (units in file order)."""
    problems: list[Problem] = []
    names: dict[str, int] = {}
    points: list[tuple[int, tuple[float, float]]] = []
    for i, u in enumerate(spec.units):
        if u.name in names:
            problems.append(
                Problem(file, f"units[{i}].name", u.name, f"duplicates the name of units[{names[u.name]}]; names must be unique")
            )
        else:
            names[u.name] = i
        for j, p in points:
            if math.dist(p, u.position_m) < 1e-6:
                problems.append(
                    Problem(
                        file,
                        f"units[{i}].position_m",
                        list(u.position_m),
                        f"is the same point as units[{j}]; two units cannot share joint A",
                    )
                )
        points.append((i, u.position_m))
        if u.tyre is not None and u.tyre.model != "linear" and u.kind == "caster" and u.side_friction.law != "cornering":
            problems.append(
                Problem(
                    file,
                    f"units[{i}].tyre.model",
                    u.tyre.model,
                    "a caster with Coulomb side friction has no cornering stiffness for a tyre law to shape; give it "
                    "side_friction = { law = 'cornering', ... } or leave the tyre out",
                )
            )
        if u.brake.abs_slip is not None and not has_slip(u.tyre):
            problems.append(
                Problem(
                    file,
                    f"units[{i}].brake.abs_slip",
                    u.brake.abs_slip,
                    "needs a wheel that slips: give the unit tyre = { model = 'brush', mu = ..., slip_stiffness_N = ... }",
                )
            )
        st = u.steering
        if st is not None and st.type == "A" and st.offset_m != 0 and u.position_m[1] == 0.0:
            problems.append(
                Problem(
                    file,
                    f"units[{i}].steering.offset_m",
                    st.offset_m,
                    "a Type A offset points outwards (sign of y), which is undefined for a unit on the centre line y = 0",
                    hint="move the unit off y = 0 or set offset_m = 0",
                )
            )
    body = spec.body
    m_units = sum(u.mass_kg for u in spec.units)
    if body.mass_kg - m_units - body.sprung_mass_kg <= 0:
        problems.append(
            Problem(
                file,
                "body.mass_kg",
                body.mass_kg,
                f"must exceed the unit masses ({m_units:g} kg) plus the sprung mass ({body.sprung_mass_kg:g} kg): it "
                f"is the total vehicle mass",
            )
        )
    if spec.dof == 4 and not body.roll_inertia_kgm2 > 0:
        problems.append(
            Problem(file, "body.roll_inertia_kgm2", body.roll_inertia_kgm2, "must be > 0 at dof = 4: the roll equation needs an inertia")
        )
    if spec.dof == 4 and body.sprung_mass_kg > 0:
        ms, hs = body.sprung_mass_kg, body.sprung_cg_above_roll_axis_m
        if not body.roll_stiffness_Nm_per_rad > ms * GRAVITY_MPS2 * hs:
            problems.append(
                Problem(
                    file,
                    "body.roll_stiffness_Nm_per_rad",
                    body.roll_stiffness_Nm_per_rad,
                    f"must exceed m_s g h_s = {ms * GRAVITY_MPS2 * hs:.4g} N m/rad, or the sprung mass falls over",
                )
            )
        if body.roll_inertia_kgm2 < ms * hs * hs:
            problems.append(
                Problem(
                    file,
                    "body.roll_inertia_kgm2",
                    body.roll_inertia_kgm2,
                    f"must be >= m_s h_s^2 = {ms * hs * hs:.4g} kg m^2 (it is taken about the roll axis)",
                )
            )
    if spec.floor.patches and not any(u.tyre is not None and u.tyre.model != "linear" for u in spec.units):
        problems.append(
            Problem(
                file,
                "floor.patches",
                None,
                "act on friction-limited tyres, and no unit has one; give the units a tyre = { model = 'brush', mu = ... } "
                "or leave the patches out",
            )
        )
    return problems


def check_inputs_for(spec: VehicleSpec, schedule: Schedule, file: str, prefix: str = "inputs") -> list[Problem]:
    """Problems of a validated schedule against the units of ``spec``: names, kinds, voltage data."""
    problems: list[Problem] = []
    by_name = {u.name: u for u in spec.units}
    driven = [u.name for u in spec.units if u.driven]
    steered = [u.name for u in spec.units if u.steered]
    wheels = [u.name for u in spec.units]
    for group, allowed, what in (
        ("current_A", driven, "driven"),
        ("voltage_V", driven, "driven"),
        ("steer_rad", steered, "steered"),
        ("brake_Nm", wheels, "wheel"),
    ):
        for name in getattr(schedule, group):
            path = f"{prefix}.{group}.{name}"
            if name not in allowed:
                problems.append(
                    Problem(
                        file, path, None, f"names no {what} unit", choices=tuple(allowed) or ("(none)",), hint=did_you_mean(name, allowed)
                    )
                )
                continue
            if group == "voltage_V" and not by_name[name].motor.voltage_drive:
                problems.append(
                    Problem(file, path, None, "voltage drive needs motor.back_emf_Vs_per_rad and motor.resistance_ohm of that unit")
                )
    for name in sorted(set(schedule.current_A) & set(schedule.voltage_V)):
        problems.append(
            Problem(
                file,
                f"{prefix}.voltage_V.{name}",
                None,
                "unit is also in inputs.current_A; drive each motor by current or by voltage, not both",
            )
        )
    return problems


def schedule_in_iso(schedule: Schedule | None, frame: str) -> Schedule | None:
    """An inputs table written in ``frame`` (a vehicle file's frame), in ISO 8855."""
    if schedule is None or frame != "thesis":
        return schedule
    return schedule.scaled_steering(-1.0)


def parse_spec(doc: dict, *, file: str = "<memory>") -> VehicleSpec:
    """Validate a parsed TOML document and build the :class:`VehicleSpec`.

    Raises :class:`SpecError` listing every problem found.
    """
    spec = parse(VehicleSpec, doc, file)
    problems = _cross_checks(spec, file)
    if spec.inputs is not None:
        problems += check_inputs_for(spec, spec.inputs, file)
    if problems:
        raise SpecError(problems)
    frame = spec.source_frame
    units = list(spec.units)
    body = spec.body
    if frame == "thesis":
        units = [_thesis_to_iso_unit(u) for u in units]
        body = replace(body, roll_yaw_product_kgm2=0.0 - body.roll_yaw_product_kgm2)
    spec = replace(spec, body=body, inputs=schedule_in_iso(spec.inputs, frame), source=file).with_units(units)
    # The load model depends on the ordered units; checked last.
    problems = loads.check_load_model(spec, file)
    if not problems:
        problems = loads.check_supported(spec, file)
    if not problems:
        for mode in ("distributed", "lumped"):
            try:
                mass_layout(spec, mode)
            except LayoutError as e:
                problems = [Problem(file, e.args[0], e.args[1], e.args[2])]
                break
    if problems:
        raise SpecError(problems)
    return spec


def run_inputs(spec: VehicleSpec, schedule: Schedule | None, duration_s: float | None) -> tuple[Schedule, float]:
    """The schedule and length of a run: the given ones, else the spec's own ``[inputs]`` (all inputs 0 without)."""
    from agv_mj.errors import EngineError

    schedule = schedule or spec.inputs or Schedule()
    duration_s = duration_s if duration_s is not None else schedule.duration_s
    if not duration_s > 0:
        raise EngineError(f"duration_s = {duration_s!r} must be > 0")
    return schedule, duration_s


def load_spec(path: str | Path) -> VehicleSpec:
    """Read and validate a vehicle TOML file. Raises :class:`SpecError`."""
    return parse_spec(read_toml(path), file=str(path))


def load_inputs(path: str | Path, spec: VehicleSpec) -> Schedule:
    """Read an inputs file (an ``[inputs]`` table, in the vehicle file's frame) and check it against ``spec``."""
    from agv_mj.formats.inputs import InputsFile

    file = str(path)
    f = parse(InputsFile, read_toml(path), file)
    problems = check_inputs_for(spec, f.inputs, file)
    if problems:
        raise SpecError(problems)
    return schedule_in_iso(f.inputs, spec.source_frame)


def set_path(doc: dict, key: str, value, file: str, where: str) -> None:
    """Set ``key`` (``a.b.c``; ``units.<name>`` picks the unit of that name) in a vehicle document; a unit it names must exist."""
    parts = key.split(".")
    node = doc
    i = 0
    while i < len(parts) - 1:
        p = parts[i]
        if p == "units" and isinstance(node.get("units"), list):
            name = parts[i + 1]
            match = [u for u in node["units"] if isinstance(u, dict) and u.get("name") == name]
            if not match:
                names = [str(u.get("name")) for u in node["units"] if isinstance(u, dict)]
                raise SpecError(
                    [Problem(file, where, None, f"names no unit {name!r}", choices=tuple(names), hint=did_you_mean(name, names))]
                )
            node = match[0]
            i += 2
            continue
        nxt = node.setdefault(p, {})
        if not isinstance(nxt, dict):
            raise SpecError([Problem(file, where, None, f"{p!r} is a value, not a table: {key!r} cannot be set")])
        node = nxt
        i += 1
    node[parts[-1]] = value


def load_spec_with(path: Path, overrides: dict, file: str, what: str, tables: dict | None = None) -> VehicleSpec:
    """A vehicle file with some of its fields replaced (``overrides``: key path -> value; ``tables``: top-level tables, a case's
    ``floor``), validated as a whole."""
    doc = read_toml(path, what=what)
    doc.update(tables or {})
    for k, v in overrides.items():
        set_path(doc, k, v, file, f"overrides.{k}")
    label = str(path) + (f" with {dict(overrides)} from {file}" if overrides else "")
    return parse_spec(doc, file=label)
