"""The defects found by trying agv-mj as a new user (issue 25), each refused cleanly or fixed.

Every command runs through the real entry point (``agv_mj.cli.main``, in
process; in a subprocess where a real file descriptor is the point).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

import agv_mj
from agv_mj.cli import main
from agv_mj.formats.files import read_toml, toml_text
from agv_mj.mujoco.simulator import Simulator
from agv_mj.vehicle.load import load_spec, parse_spec

ROOT = Path(__file__).parent.parent
OWN = Path(__file__).parent / "data" / "urdf_own"
INTERNAL = "internal error"


def run(argv, capsys):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert INTERNAL not in err and "Traceback" not in err, err
    return rc, out, err


def test_a_case_with_overrides_saves_its_recording(tmp_path, capsys):
    out = tmp_path / "fc.rrd"
    rc, _, err = run(["compare", ROOT / "compare" / "concic3_free_casters.toml", "--save", out], capsys)
    assert rc == 0, err
    assert out.stat().st_size > 10_000


def _model_names(m: mujoco.MjModel) -> set[str]:
    """Every name of a compiled model, of every object type (MuJoCo's one buffer of names)."""
    return {n.decode() for n in bytes(m.names).split(b"\0") if n}


UNIT_SUFFIXES = ("_fork", "_wheel", "_steer", "_spin", "_A", "_B", "_C", "_collision", "_visual", "_column", "_drive")
SENSOR_SUFFIXES = ("_linvel", "_angvel", "_axis")


def _candidate_unit_names() -> list[str]:
    """Names a user could give a unit that equal a generated name, or make one with a unit suffix (from a real model's names)."""
    spec = load_spec(ROOT / "models" / "concic3.toml")
    m = Simulator(agv_mj.prepare(spec, model=agv_mj.ModelOptions(steering="servo")), options=agv_mj.MujocoOptions(base="free")).model
    names = (_model_names(m) | {"sprung", "sprung_box", "roll"}) - {u.name for u in spec.units}  # + a 4-DOF model's own
    cands = set()
    for n in names:
        if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", n):
            cands.add(n)
        for s in UNIT_SUFFIXES + SENSOR_SUFFIXES:
            if n.endswith(s) and len(n) > len(s):
                cands.add(n[: -len(s)])
    return sorted(c for c in cands if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", c))


def test_generated_names_cannot_collide_with_unit_names(tmp_path, capsys):
    """Units named like the model's own names (chassis, origin, sprung, floor, ...) or another unit's parts (front_wheel, ...)."""
    cands = _candidate_unit_names()
    assert {"chassis", "origin", "sprung", "floor", "front_wheel", "left_caster_fork"} <= set(cands)
    doc = read_toml(ROOT / "models" / "concic3.toml")
    n = len(doc["units"])
    old = [u["name"] for u in doc["units"]]
    for k in range(0, len(cands), n):
        group = (cands[k : k + n] + [f"spare_{j}" for j in range(n)])[:n]
        d = json.loads(json.dumps(doc))
        rename = dict(zip(old, group))
        for u in d["units"]:
            u["name"] = rename[u["name"]]
        for g in ("current_A", "steer_rad", "voltage_V"):
            if g in d.get("inputs", {}):
                d["inputs"][g] = {rename[a]: v for a, v in d["inputs"][g].items()}
        if "shares" in d.get("load", {}):
            d["load"]["shares"] = {rename[a]: v for a, v in d["load"]["shares"].items()}
        f = tmp_path / f"v{k}.toml"
        f.write_text(toml_text(d))
        for base in ("planar", "free"):
            rc, _, err = run(
                ["simulate", f, "--engine", "mujoco", "--base", base, "--duration", "0.05", "-o", tmp_path / f"v{k}_{base}.csv"], capsys
            )
            assert rc == 0, (group, err)
        rc, _, err = run(["mjcf", f, "-o", tmp_path / f"v{k}.xml"], capsys)
        assert rc == 0, (group, err)
        mujoco.MjModel.from_xml_path(str(tmp_path / "scene.xml"))


def test_a_unit_name_that_cannot_be_a_name_is_refused_with_the_rule(tmp_path, capsys):
    doc = read_toml(ROOT / "models" / "concic2.toml")
    doc["units"][0]["name"] = 'l<e>ft "wheel"/1'
    f = tmp_path / "bad.toml"
    f.write_text(toml_text(doc))
    rc, _, err = run(["describe", f], capsys)
    assert rc == 2
    assert "units[0].name" in err and "letters, digits" in err and len(err.strip().splitlines()) == 1


def test_an_integer_too_large_for_a_double_is_a_field_error(tmp_path, capsys):
    text = (ROOT / "models" / "concic2.toml").read_text()
    f = tmp_path / "big.toml"
    f.write_text(
        re.sub(r"^dof = .*$", "dof = " + "9" * 400, text, flags=re.M)
        if re.search(r"^dof = ", text, flags=re.M)
        else "dof = " + "9" * 400 + "\n" + text
    )
    rc, _, err = run(["describe", f], capsys)
    assert rc == 2 and "dof" in err and "(400 characters)" in err
    assert len(err.strip().splitlines()) == 1 and len(err) < 300


@pytest.mark.parametrize("target", ["/proc/agv_mj_x.csv", "/dev/null", "/dev/full"])
def test_an_output_where_no_file_can_be_made_is_refused_first(target, capsys):
    rc, _, err = run(["simulate", "concic2", "-o", target], capsys)
    assert rc == 2
    assert "-o" in err
    assert not Path("/proc/agv_mj_x.csv").exists()


def test_a_special_file_as_output_is_never_replaced(tmp_path, capsys):
    """As root, renaming a temporary file onto /dev/null would replace the device: refused before any work."""
    import os

    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    rc, _, err = run(["simulate", "concic2", "-o", fifo], capsys)
    assert rc == 2 and "special file" in err
    assert fifo.is_fifo()


@pytest.mark.parametrize("argv", [["describe", "concic2"], ["describe", "concic2", "--json"], ["schema"], ["models"]])
def test_a_full_stdout_is_an_output_error(argv):
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "agv_mj", *argv], stdout=full, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip() == "error: the output: No space left on device", r.stderr


def test_a_closed_stdout_is_not_an_internal_error():
    r = subprocess.run(
        [sys.executable, "-m", "agv_mj", "describe", "concic2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        close_fds=True,
    )
    assert r.returncode == 0
    code = "import os, sys; os.close(1); sys.stdout = None; from agv_mj.cli import main; sys.exit(main(['describe', 'concic2']))"
    r = subprocess.run([sys.executable, "-c", code], stderr=subprocess.PIPE, text=True, cwd=ROOT)
    assert r.returncode in (0, 2) and INTERNAL not in r.stderr and "Traceback" not in r.stderr, r.stderr


def _urdf_with_wheel_mass(tmp_path, value: str) -> Path:
    text = (OWN / "car_rpy157.urdf").read_text()
    old = '<link name="rear_left_wheel">\n    <inertial><mass value="20"/>'
    assert old in text
    text = text.replace(old, old.replace('"20"', f'"{value}"'))
    p = tmp_path / "robot.urdf"
    p.write_text(text)
    return p


@pytest.mark.parametrize("value", ["-3", "nan", "heavy"])
def test_a_negative_or_unreadable_link_mass_is_refused_with_its_line(tmp_path, capsys, value):
    src = _urdf_with_wheel_mass(tmp_path, value)
    out = tmp_path / "robot.toml"
    rc, _, err = run(["import-urdf", src, "-o", out], capsys)
    assert rc == 2
    assert "line 21" in err and "'rear_left_wheel'" in err and ">= 0" in err
    assert not out.exists()


def test_a_zero_link_mass_gets_a_stated_placeholder(tmp_path, capsys):
    src = _urdf_with_wheel_mass(tmp_path, "0")
    out = tmp_path / "robot.toml"
    rc, stdout, err = run(["import-urdf", src, "-o", out], capsys)
    assert rc == 0, err
    assert re.search(r"rear_left_wheel_joint: its links have no mass .* placeholder of 0.001 kg", stdout + err)
    spec = load_spec(out)
    wheel = next(u for u in spec.units if u.name == "rear_left_wheel_joint")
    assert wheel.mass_kg == pytest.approx(1e-3)
    # The vehicle weighs what the URDF's other links weigh: chassis 1400, three wheels 3 x 20, knuckles 2 x 5.
    assert spec.body.mass_kg == pytest.approx(1470.0, abs=1e-9)


def _initial_centres_in_mujoco(spec) -> dict[str, np.ndarray]:
    """Each wheel body's centre in the body frame at the pose MuJoCo starts from (the home keyframe)."""
    sim = Simulator(agv_mj.prepare(spec), options=agv_mj.MujocoOptions(base="free"))
    d = sim.initial_data()
    base = sim.model.body("chassis")
    R = d.xmat[base.id].reshape(3, 3)
    return {u.name: R.T @ (d.xpos[sim.model.body(f"{u.name}_wheel").id] - d.xpos[base.id]) for u in spec.units}


@pytest.mark.parametrize("source", [*sorted((ROOT / "models").glob("*.toml")), OWN / "leading_casters.urdf"], ids=lambda p: p.stem)
def test_describe_gives_the_initial_wheel_centres_mujoco_starts_from(tmp_path, capsys, source):
    if source.suffix == ".urdf":
        f = tmp_path / "v.toml"
        assert run(["import-urdf", source, "-o", f], capsys)[0] == 0
        source = f
    rc, out, _ = run(["describe", source, "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    assert "wheel_centre_initial_m" in d["poses"] and "wheel_centre_m" in d["poses"]
    mj = _initial_centres_in_mujoco(load_spec(source))
    for u in d["units"]:
        np.testing.assert_allclose(u["wheel_centre_initial_m"], mj[u["name"]], atol=1e-9, err_msg=u["name"])


def test_unit_names_from_urdf_joints_are_made_valid_and_said(tmp_path, capsys):
    text = (OWN / "car_rpy157.urdf").read_text().replace('"rear_left_wheel_joint"', '"rear.left wheel"')
    src = tmp_path / "robot.urdf"
    src.write_text(text)
    out = tmp_path / "robot.toml"
    rc, stdout, err = run(["import-urdf", src, "-o", out], capsys)
    assert rc == 0, err
    assert "rear.left wheel: named 'rear_left_wheel' as a unit" in stdout + err
    assert "rear_left_wheel" in {u.name for u in parse_spec(read_toml(out)).units}


def test_a_sweep_on_one_engine_runs(tmp_path, capsys):
    """Found by the fuzzer: ``--engine analytic`` looked up the MuJoCo rows it had not run (KeyError)."""
    doc = read_toml(ROOT / "sweeps" / "concic3_current_cornering.toml")
    doc["sweep"]["model"] = str((ROOT / "sweeps" / doc["sweep"]["model"]).resolve())
    doc["sweep"]["duration_s"] = 0.1
    f = tmp_path / "s.toml"
    f.write_text(toml_text(doc))
    rc, _, err = run(["sweep", f, "--engine", "analytic", "-o", tmp_path / "s.parquet"], capsys)
    assert rc == 0, err
    import pyarrow.parquet as pq

    t = pq.read_table(tmp_path / "s.parquet")
    assert set(t.column("engine").to_pylist()) == {"analytic"} and set(t.column("status").to_pylist()) == {"ok"}


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_a_current_for_a_caster_is_refused_through_the_api(engine):
    """MuJoCo dropped it silently; both engines now refuse it with the one input check's line."""
    sched = agv_mj.Schedule(duration_s=0.1, current_A={"rear_caster": agv_mj.Signal.constant(2.0)})
    with pytest.raises(agv_mj.SpecError, match=r"inputs.current_A.rear_caster: names no driven unit; valid choices: left, right"):
        agv_mj.simulate("concic2", sched, engine=engine)


@pytest.mark.parametrize(
    "edit,expect",
    [
        ({"segments": [{"type": "straight", "length_m": 5e-324}]}, "segments[0].length_m = 5e-324: must be >= 0.001"),
        ({"speed": {"cruise_mps": 5e-324}}, "speed.cruise_mps"),
        ({"speed": {"cruise_mps": 0.001, "accel_mps2": 0.001}, "segments": [{"type": "straight", "length_m": 9000.0}]}, "at most 1e+06"),
    ],
)
def test_paths_too_short_or_too_slow_are_refused(tmp_path, capsys, edit, expect):
    """Found by the fuzzer: a 5e-324 m straight divided by zero in the speed plan; a crawl along 9 km would run for days."""
    doc = read_toml(ROOT / "paths" / "straight.toml")
    for k, v in edit.items():
        doc[k] = {**doc[k], **v} if isinstance(v, dict) else v
    f = tmp_path / "p.toml"
    f.write_text(toml_text(doc))
    rc, _, err = run(["track", "concic2", f, "--engine", "analytic", "--json", tmp_path / "o.json"], capsys)
    assert rc == 2 and expect in err, err
    assert not (tmp_path / "o.json").exists()


def test_a_case_at_dof_4_is_checked_at_dof_4(tmp_path, capsys):
    """A case's dof = 4 on a vehicle without a roll inertia: one line naming the field, exit 2 (was: an internal error,
    a singular mass matrix), and nothing written."""
    case = tmp_path / "c.toml"
    case.write_text(
        f'[case]\nname = "x"\nmodel = "{ROOT / "models" / "concic2.toml"}"\ndof = 4\nduration_s = 0.2\n\n[[signals]]\nname = "u_mps"\n'
    )
    out = tmp_path / "r.json"
    assert main(["compare", str(case), "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "body.roll_inertia_kgm2" in err[0] and "dof = 4" in err[0]
    assert not out.exists()
