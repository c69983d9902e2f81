"""A fuzzer that treats "internal error" as a failure: every file format, every command, outputs in odd places.

Files are the shipped ones, mutated by hypothesis with values drawn from each
field's typed declaration (``agv_mj.formats``): valid values (the field's own
bounds), its edges and just beyond, wrong types, huge integers, NaN and inf
(as TOML floats and as strings), unicode and XML-special text, names equal to
the MuJoCo model's generated names, duplicate units, empty tables, deep
nesting, unknown keys. Each file goes to the commands that read it through
the real entry point (``agv_mj.cli.main``, in process), with its output
somewhere ordinary or somewhere odd (a folder, a missing folder, /proc,
/dev/full, a closed stdout).

A run fails the test if it exits other than 0, 1 or 2, prints a traceback or
"internal error", or leaves a file behind when it refuses (exit 2), or leaves
a temporary file at all. Valid draws are kept near the file's own values, so
every run stays short.

The suite runs a few examples per format; ``AGV_MJ_FUZZ_EXAMPLES=500 pytest
-m fuzz`` runs more (``docs/hardening.md``).
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from agv_mj.cli import main
from agv_mj.formats.case import CaseFile
from agv_mj.formats.declare import file_fields, inner_type, kind_of, optional_of, tagged_members
from agv_mj.formats.files import read_toml, toml_text
from agv_mj.formats.inputs import InputsFile
from agv_mj.formats.overlay import Overlay
from agv_mj.formats.path import PathFile
from agv_mj.formats.sweep import SweepFile
from agv_mj.formats.vehicle import VehicleSpec

ROOT = Path(__file__).parent.parent
EXAMPLES = int(os.environ.get("AGV_MJ_FUZZ_EXAMPLES", "6"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize="AGV_MJ_FUZZ_EXAMPLES" not in os.environ,  # the suite: the same examples on every run
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow, HealthCheck.data_too_large],
)
pytestmark = pytest.mark.fuzz

DELETE = object()
INTERNAL = ("internal error", "Traceback")


# ------------------------------------------------------------------ declarations


def declarations(cls, out=None, seen=None) -> dict:
    """Field key -> ``(kind, Decl, choices)`` over every table reachable from ``cls``."""
    from typing import get_args

    out = {} if out is None else out
    seen = set() if seen is None else seen

    def into(tp) -> None:  # the tables a type holds: a table, a tagged union's members, an array's or a map's items
        tp = optional_of(tp)[0]
        members = tagged_members(tp)
        if members:
            for m in members[0].values():
                declarations(m, out, seen)
            return
        kind, inner = kind_of(tp), inner_type(tp)
        if kind in ("table", "variants"):
            declarations(inner, out, seen)
        elif kind == "tables":
            into(get_args(inner)[0])
        elif kind == "map":
            into(get_args(inner)[1])

    if cls in seen:
        return out
    seen.add(cls)
    for key, _, d, tp in file_fields(cls):
        kind = kind_of(tp)
        out.setdefault(key, (kind, d, tuple(get_args(inner_type(tp))) if kind == "choice" else ()))
        into(tp)
    return out


DECLS = {}
for _cls in (VehicleSpec, CaseFile, InputsFile, PathFile, SweepFile, Overlay):
    declarations(_cls, DECLS)

# Names the MuJoCo model generates (tests/test_new_user_defects.py checks a unit can be called any of them).
GENERATED = ["chassis", "origin", "sprung", "floor", "base", "roll", "home", "wheel_law", "front_wheel", "left_caster_fork", "agv_sun"]
NASTY_TEXT = ['<wheel & "x">', "ünïcödé", "a/b\\c", "x" * 300, " ", "", "\n", "名字", "']]>", "${x}", "NaN", "inf", "-1e400"]
NON_FINITE = [math.nan, math.inf, -math.inf, "nan", "inf", "-inf", "1e400", 10**400, -(10**400), 1e308, -1e308, 5e-324]


def finite(x) -> bool:
    """A finite number (a huge integer, which no double holds, is not)."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return False
    try:
        return math.isfinite(float(x))
    except OverflowError:
        return False


def _bounds(d):
    lo = d.ge if d.ge is not None else d.gt
    hi = d.le if d.le is not None else d.lt
    return lo, hi


def number_values(d, current) -> st.SearchStrategy:
    """A declared number: valid near its value (within bounds), its edges and just beyond, non-finite and huge."""
    lo, hi = _bounds(d)
    edges = [x for b in (lo, hi) if b is not None for x in (b, math.nextafter(b, -math.inf), math.nextafter(b, math.inf), -b)]
    base = abs(float(current)) if finite(current) else 1.0
    near = st.floats(0.5 * base, 2.0 * base, allow_nan=False) if base > 0 else st.just(0.0)
    if lo is not None or hi is not None:
        near = near.map(lambda x: min(max(x, lo if lo is not None else -math.inf), hi if hi is not None else math.inf))
    return st.one_of(near, st.sampled_from(edges or [0.0]), st.sampled_from(NON_FINITE), st.integers(-(10**20), 10**20))


def valid_values(key, current) -> st.SearchStrategy:
    """A value the declaration allows, near the file's own (runs stay short and mostly valid: the engines get to run)."""
    kind, d, choices = DECLS.get(key, ("?", None, ()))
    if kind in ("number", "integer") and finite(current):
        lo, hi = _bounds(d)
        lo = -math.inf if lo is None else lo
        hi = math.inf if hi is None else hi
        if kind == "integer":
            return st.sampled_from(sorted({min(max(current + k, lo), hi) for k in (-1, 0, 1)}))
        scale = abs(current) if current else 1e-3
        return st.floats(current - 0.5 * scale, current + 0.5 * scale, allow_nan=False).map(lambda x: min(max(x, lo), hi))
    if kind == "choice":
        return st.sampled_from(list(choices))
    return st.just(current)


def values_for(key, current) -> st.SearchStrategy:
    kind, d, choices = DECLS.get(key, ("?", None, ()))
    wrong = st.sampled_from([DELETE, [], {}, {"a": {"b": {"c": {"d": {}}}}}, [[[[]]]], True, "x", 0, -1])
    if kind in ("number", "integer"):
        return st.one_of(number_values(d, current), wrong)
    if kind == "string":
        return st.one_of(st.sampled_from(GENERATED + NASTY_TEXT), st.text(max_size=20), wrong)
    if kind == "choice":
        return st.one_of(
            st.sampled_from(list(choices)), st.sampled_from([c.upper() for c in choices if isinstance(c, str)] or ["?"]), wrong
        )
    if kind in ("pair", "numbers"):
        return st.one_of(st.lists(st.one_of(st.floats(-10, 10), st.sampled_from(NON_FINITE)), max_size=4), wrong)
    if kind == "boolean":
        return st.one_of(st.booleans(), wrong)
    return st.one_of(wrong, st.sampled_from(NON_FINITE + GENERATED))


# ------------------------------------------------------------------ mutations


def leaves(doc, path=()):
    if isinstance(doc, dict):
        if not doc:
            yield path, doc
        for k, v in doc.items():
            yield from leaves(v, path + (k,))
    elif isinstance(doc, list) and doc and all(isinstance(x, dict) for x in doc):
        for i, v in enumerate(doc):
            yield from leaves(v, path + (i,))
    else:
        yield path, doc


def _node(doc, path):
    for p in path:
        doc = doc[p]
    return doc


@st.composite
def mutated(draw, doc: dict) -> dict:
    """``doc`` with one to three mutations: a leaf replaced by a value of its declaration, a key deleted or added, a table
    emptied or nested deep, a unit duplicated (the same name twice) or renamed to a generated name."""
    doc = copy.deepcopy(doc)
    if draw(st.booleans()):  # valid edits only, so that the run goes on into the engines
        paths = [p for p, v in leaves(doc) if p and not isinstance(v, (dict, list))]
        for _ in range(draw(st.integers(1, 4))):
            p = draw(st.sampled_from(paths))
            parent = _node(doc, p[:-1])
            parent[p[-1]] = draw(valid_values(p[-1] if isinstance(p[-1], str) else "", parent[p[-1]]))
        return doc
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p, _ in leaves(doc) if p]
        op = draw(st.sampled_from(["leaf", "leaf", "leaf", "add", "empty", "dup_unit", "unit_name"]))
        if op == "dup_unit" and isinstance(doc.get("units"), list) and doc["units"]:
            doc["units"].append(copy.deepcopy(draw(st.sampled_from(doc["units"]))))
        elif op == "unit_name" and isinstance(doc.get("units"), list) and doc["units"]:
            u = draw(st.sampled_from(doc["units"]))
            if isinstance(u, dict):
                u["name"] = draw(st.sampled_from(GENERATED + NASTY_TEXT))
        elif op == "add" and paths:
            parent = _node(doc, draw(st.sampled_from(paths))[:-1])
            if isinstance(parent, dict):
                parent[draw(st.sampled_from(["extra", "unitz", "nan", "名"]))] = draw(st.sampled_from([1, "x", {}, {"deep": {"er": {}}}]))
        elif op == "empty" and paths:
            p = draw(st.sampled_from(paths))
            parent = _node(doc, p[:-1])
            parent[p[-1]] = draw(st.sampled_from([{}, [], [{}], {"a": {"b": {"c": {}}}}]))
        elif paths:
            p = draw(st.sampled_from(paths))
            parent = _node(doc, p[:-1])
            key = p[-1] if isinstance(p[-1], str) else (p[-2] if len(p) > 1 and isinstance(p[-2], str) else "")
            v = draw(values_for(key, parent[p[-1]]))
            if v is DELETE:
                if isinstance(parent, dict):
                    del parent[p[-1]]
            else:
                parent[p[-1]] = v
    return doc


def toml_of(doc: dict) -> str:
    try:
        return toml_text(doc)
    except Exception:  # noqa: BLE001 - a value TOML cannot hold: written as broken TOML text instead
        return "this is = = not TOML ]]\n"


# ------------------------------------------------------------------ running


def snapshot(folder: Path) -> dict:
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None) for p in sorted(folder.rglob("*"))}


OUT_PLACES = st.sampled_from(["file", "file", "file", "folder", "missing_folder", "proc", "dev_full", "closed_stdout"])


def output(tmp: Path, place: str, suffix: str) -> str:
    return {
        "folder": str(tmp),
        "missing_folder": str(tmp / "missing" / f"out{suffix}"),
        "proc": f"/proc/agv_mj_fuzz{suffix}",
        "dev_full": "/dev/full",
    }.get(place, str(tmp / f"out{suffix}"))


def run_clean(argv: list[str], tmp: Path, *, closed_stdout: bool = False) -> int:
    """``main(argv)`` in process; fails the test on an internal error, a traceback, a bad exit, a file left by a refusal."""
    before = snapshot(tmp)
    err = io.StringIO()
    out = None if closed_stdout else io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            rc = main(argv)
        except SystemExit as e:
            rc = e.code
    text = err.getvalue()
    assert not any(s in text for s in INTERNAL), f"{argv}:\n{text}"
    assert rc in (0, 1, 2), (argv, rc, text)
    after = snapshot(tmp)
    assert not [n for n in after if n.endswith((".part", ".probe"))], f"{argv}: a temporary file was left"
    if rc == 2:
        assert after == before, f"{argv}: a refused run created or changed a file"
        assert text.strip() and all(line.startswith("error: ") for line in text.strip().splitlines()), (argv, text)
    assert not Path("/proc/agv_mj_fuzz.csv").exists()
    OUTCOMES[rc] = OUTCOMES.get(rc, 0) + 1
    return rc


OUTCOMES: dict[int, int] = {}  # exit status -> runs (printed at the end of a long run: how many got past validation)


@pytest.fixture(scope="module", autouse=True)
def _report_outcomes():
    yield
    if "AGV_MJ_FUZZ_EXAMPLES" in os.environ:
        print(f"\nfuzz outcomes (exit status: runs): {dict(sorted(OUTCOMES.items()))}")


def _write(tmp: Path, name: str, doc: dict) -> Path:
    f = tmp / name
    f.write_text(toml_of(doc), encoding="utf-8")
    return f


VEHICLES = sorted((ROOT / "models").glob("*.toml"))
VEHICLE_COMMANDS = ["describe", "describe_json", "simulate_analytic", "simulate_mujoco", "mjcf", "init_case", "view", "equations"]


@FUZZ
@given(data=st.data(), base=st.sampled_from(VEHICLES), command=st.sampled_from(VEHICLE_COMMANDS), place=OUT_PLACES)
def test_vehicle_files(tmp_path_factory, data, base, command, place):
    tmp = tmp_path_factory.mktemp("v")
    f = _write(tmp, "v.toml", data.draw(mutated(read_toml(base))))
    argv = {
        "describe": ["describe", str(f)],
        "describe_json": ["describe", str(f), "--json"],
        "simulate_analytic": ["simulate", str(f), "--duration", "0.05", "-o", output(tmp, place, ".csv")],
        "simulate_mujoco": ["simulate", str(f), "--engine", "mujoco", "--duration", "0.05", "-o", output(tmp, place, ".npz")],
        "mjcf": ["mjcf", str(f), "-o", output(tmp, place, ".xml")],
        "init_case": ["init-case", str(f), "-o", output(tmp, place, ".toml"), "--duration", "0.1"],
        "view": ["view", str(f), "--save", output(tmp, place, ".rrd")],
        "equations": ["equations", str(f), "--format", "json", "--numeric", "-o", output(tmp, place, ".json")],
    }[command]
    run_clean(argv, tmp, closed_stdout=place == "closed_stdout")


CASES = ["basic_straight", "concic3_free_casters", "concic2_thesis", "four_ds_split"]


@FUZZ
@given(data=st.data(), name=st.sampled_from(CASES), place=OUT_PLACES)
def test_case_files(tmp_path_factory, data, name, place):
    tmp = tmp_path_factory.mktemp("c")
    doc = read_toml(ROOT / "compare" / f"{name}.toml")
    doc["case"]["model"] = str((ROOT / "compare" / doc["case"]["model"]).resolve())
    doc = data.draw(mutated(doc))
    case = doc.get("case")
    if isinstance(case, dict) and finite(case.get("duration_s")):
        if case["duration_s"] > 0.2:
            case["duration_s"] = 0.2  # short runs: the fuzzer looks for crashes, not results
    f = _write(tmp, "c.toml", doc)
    run_clean(["compare", str(f), "--json", output(tmp, place, ".json")], tmp, closed_stdout=place == "closed_stdout")


@FUZZ
@given(data=st.data(), engine=st.sampled_from(["analytic", "mujoco"]), place=OUT_PLACES)
def test_input_files(tmp_path_factory, data, engine, place):
    tmp = tmp_path_factory.mktemp("i")
    inputs = {"inputs": read_toml(ROOT / "models" / "concic3.toml")["inputs"]}
    inputs["inputs"]["duration_s"] = 0.05
    f = _write(tmp, "in.toml", data.draw(mutated(inputs)))
    argv = ["simulate", str(ROOT / "models" / "concic3.toml"), "--inputs", str(f), "--engine", engine, "--duration", "0.05"]
    run_clean([*argv, "-o", output(tmp, place, ".csv")], tmp, closed_stdout=place == "closed_stdout")


@FUZZ
@given(data=st.data(), name=st.sampled_from(["straight", "lane_change", "stop_and_go"]), place=OUT_PLACES)
def test_path_files(tmp_path_factory, data, name, place):
    tmp = tmp_path_factory.mktemp("p")
    doc = data.draw(mutated(read_toml(ROOT / "paths" / f"{name}.toml")))
    for seg in doc.get("segments", []) if isinstance(doc.get("segments"), list) else []:
        for k in ("length_m", "radius_m"):
            if isinstance(seg, dict) and finite(seg.get(k)) and seg[k] > 3.0:
                seg[k] = 3.0  # short runs: the closed loop runs in Python
    f = _write(tmp, "path.toml", doc)
    argv = ["track", str(ROOT / "models" / "concic2.toml"), str(f), "--engine", "analytic", "--speed", "0.5"]
    run_clean([*argv, "--json", output(tmp, place, ".json")], tmp, closed_stdout=place == "closed_stdout")


@FUZZ
@given(data=st.data(), place=OUT_PLACES)
def test_sweep_files(tmp_path_factory, data, place):
    tmp = tmp_path_factory.mktemp("s")
    doc = read_toml(ROOT / "sweeps" / "concic3_current_cornering.toml")
    doc["sweep"]["model"] = str((ROOT / "sweeps" / doc["sweep"]["model"]).resolve())
    doc["sweep"]["duration_s"] = 0.1
    doc = data.draw(mutated(doc))
    sw = doc.get("sweep")
    if isinstance(sw, dict):
        for k, cap in (("samples", 3), ("duration_s", 0.1)):
            if finite(sw.get(k)) and sw[k] > cap:
                sw[k] = cap
    grid = doc.get("grid")
    if isinstance(grid, dict):  # at most a few variants
        for k, v in list(grid.items()):
            if isinstance(v, list):
                grid[k] = v[:2]
    f = _write(tmp, "sweep.toml", doc)
    argv = ["sweep", str(f), "--engine", "analytic", "-o", output(tmp, place, ".parquet")]
    run_clean(argv, tmp, closed_stdout=place == "closed_stdout")


@FUZZ
@given(data=st.data(), place=OUT_PLACES)
def test_overlay_files(tmp_path_factory, data, place):
    tmp = tmp_path_factory.mktemp("o")
    f = _write(tmp, "overlay.toml", data.draw(mutated(read_toml(ROOT / "models" / "overlays" / "turtlebot3_burger.toml"))))
    urdf = ROOT / "tests" / "data" / "urdf" / "turtlebot3_burger" / "turtlebot3_burger.urdf"
    run_clean(
        ["import-urdf", str(urdf), "--overlay", str(f), "-o", output(tmp, place, ".toml")], tmp, closed_stdout=place == "closed_stdout"
    )


def test_the_fuzzer_sees_an_internal_error(tmp_path, monkeypatch):
    """A test of the test: a command that fails inside agv-mj is caught as the failure it is."""
    import agv_mj.vehicle.describe as describe

    monkeypatch.setattr(describe, "describe", lambda spec: 1 / 0)
    with pytest.raises(AssertionError, match="internal error"):
        run_clean(["describe", str(VEHICLES[0]), "--json"], tmp_path)


def test_the_fuzzer_sees_a_file_left_by_a_refusal(tmp_path):
    def leaves_a_file(argv):
        (tmp_path / "half.csv").write_text("x")
        raise SystemExit(2)

    import agv_mj.cli as cli

    real = cli.main
    try:
        globals()["main"] = leaves_a_file
        with pytest.raises(AssertionError, match="created or changed a file"):
            run_clean(["simulate"], tmp_path)
    finally:
        globals()["main"] = real
