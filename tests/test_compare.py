"""The comparer: metrics, checks, Rerun recording, plot, parity helper and plugin, bad cases."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from agv_mj.cli import main
from agv_mj.compare.case import load_case
from agv_mj.compare.claims import run_check
from agv_mj.errors import SpecError
from agv_mj.formats.case import Check
from agv_mj.formats.trace import Trace
from agv_mj.testing import ParityError, assert_parity

ROOT = Path(__file__).parent.parent
MODEL = (ROOT / "models" / "concic2.toml").as_posix()


def small_case(tmp_path, *, tol="max_abs = 1.0", extra=""):
    p = tmp_path / "small.toml"
    p.write_text(
        f"""
[case]
name = "small"
model = "{MODEL}"
duration_s = 0.3
dof = 3

[[signals]]
name = "u_mps"
{tol}

[[signals]]
name = "left.omega_radps"
max_abs = 1.0
{extra}
"""
    )
    return p


def test_tolerance_failure_names_signal_time_and_error(tmp_path):
    case = small_case(tmp_path, tol="max_abs = 1e-12")
    with pytest.raises(ParityError) as e:
        assert_parity(case)
    msg = str(e.value)
    assert "u_mps: max error" in msg and "at t = " in msg and "exceeds abs 1e-12" in msg


def test_agv_mj_threads_sizes_the_pool_and_a_bad_value_is_one_line(tmp_path, capsys, monkeypatch):
    """AGV_MJ_THREADS (agv_mj/formats/threads.py): compare's MuJoCo runs go on that many threads; unset, on the cores this
    process may use; a value that is no whole number >= 1 is one line naming it, exit 2, before any run, nothing written."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    import agv_mj.compare.run as run
    from agv_mj.formats.threads import threads

    sizes = []

    class Recording(ThreadPoolExecutor):
        def __init__(self, max_workers=None, **kw):
            sizes.append(max_workers)
            super().__init__(max_workers=max_workers, **kw)

    monkeypatch.setattr(run, "ThreadPoolExecutor", Recording)
    ok = small_case(tmp_path)
    monkeypatch.setenv("AGV_MJ_THREADS", "3")
    assert main(["compare", str(ok)]) == 0
    assert sizes == [3]
    monkeypatch.delenv("AGV_MJ_THREADS")
    assert 1 <= threads() <= os.cpu_count()
    out = tmp_path / "r.json"
    for bad in ("0", "-2", "two", "1.5"):
        monkeypatch.setenv("AGV_MJ_THREADS", bad)
        capsys.readouterr()
        assert main(["compare", str(ok), "--json", str(out)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"AGV_MJ_THREADS = {bad!r}: a whole number of threads, at least 1" in err[0], err
        assert not out.exists()
    assert sizes == [3]  # (no MuJoCo run started)


def test_compare_cli_exit_codes_and_outputs(tmp_path, capsys):
    ok = small_case(tmp_path)
    rrd, png = tmp_path / "out.rrd", tmp_path / "out.png"
    assert main(["compare", str(ok), "--save", str(rrd), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "u_mps" in out and "PASS" in out
    assert png.stat().st_size > 10_000
    # The recording reads back: the vehicles drawn from the model per engine, one row per sample, the report, the provenance.
    rows, archetypes, text = recording_contents(rrd)
    n = 31  # 0.3 s at 0.01 s
    for engine in ("analytic", "mujoco"):
        for unit in ("left", "right"):
            assert "rerun.archetypes.Cylinders3D" in archetypes[f"/world/{engine}/{unit}_wheel/{unit}_visual"]
            assert rows[f"/world/{engine}/{unit}_wheel"] == n  # the wheel's pose at every sample
        assert "rerun.archetypes.Boxes3D" in archetypes[f"/world/{engine}/chassis/chassis_box"]
        for kind in ("longitudinal", "lateral", "normal"):
            assert rows[f"/world/{engine}/forces/{kind}"] == n
        assert rows[f"/signals/u_mps/{engine}"] == n
    assert "rerun.archetypes.ViewCoordinates" in archetypes["/world"]
    assert rows["/errors/u_mps/error"] == n and rows["/errors/u_mps/budget"] == n
    assert "small: **PASS**" in text["/report"] and "u_mps" in text["/report"]
    assert "rerun.archetypes.RecordingInfo" in archetypes["/__properties"]
    assert {"name", "vehicle", "vehicle_sha256", "agv_mj", "mujoco", "rerun", "options", "passed"} <= archetypes["/__properties/case"]
    import rerun as rr

    assert rr.chunk.RrdReader(rrd).blueprints(), "a default blueprint is stored"
    bad = small_case(tmp_path, tol="max_abs = 1e-12")
    assert main(["compare", str(bad)]) == 1


def recording_contents(rrd):
    """``(rows per entity, archetypes per entity, text documents)`` of a recording, read back with Rerun itself."""
    import rerun as rr

    rows: dict[str, int] = {}
    archetypes: dict[str, set] = {}
    text: dict[str, str] = {}
    for chunk in rr.chunk.RrdReader(rrd).store().stream():
        batch = chunk.to_record_batch()
        for field in batch.schema:
            md = field.metadata or {}
            a = md.get(b"rerun:archetype")
            if a:
                archetypes.setdefault(chunk.entity_path, set()).add(a.decode())
            elif md.get(b"rerun:kind") == b"data":  # untyped values (properties): by component name
                archetypes.setdefault(chunk.entity_path, set()).add(field.name)
            if field.name.endswith("TextDocument:text"):
                text[chunk.entity_path] = str(batch.column(field.name)[0][0])
        if not chunk.is_static:
            rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return rows, archetypes, text


def test_view_draws_a_vehicle_with_its_centre_of_rotation(tmp_path):
    rrd = tmp_path / "v.rrd"
    assert main(["view", "concic3", "--steer", "front=0.1", "--steer", "rear=-0.1", "--save", str(rrd)]) == 0
    rows, archetypes, text = recording_contents(rrd)
    assert "rerun.archetypes.ViewCoordinates" in archetypes["/world"]
    assert "rerun.archetypes.Cylinders3D" in archetypes["/world/mujoco/front_wheel/front_visual"]
    assert "rerun.archetypes.Points3D" in archetypes["/world/centre_of_rotation"]
    # Front and rear steered oppositely by 0.1 rad, 0.39 m and 0.32 m from the centre, held casters at 0:
    # the casters' common axle is the y axis and the front axle meets it at y = 0.32 / tan(0.1).
    assert "The axle lines meet at" in text["/report"] or "do **not** meet" in text["/report"]
    assert main(["view", "concic2", "--save", str(tmp_path / "w.rrd")]) == 0
    assert "meet at x = 0.000 m" not in recording_contents(tmp_path / "w.rrd")[2]["/report"]  # parallel axles: no centre
    assert main(["view", "concic3", "--steer", "nope=1"]) == 2


def test_rrd_verifies_with_the_rerun_cli(tmp_path):
    rrd = tmp_path / "v.rrd"
    assert main(["compare", str(small_case(tmp_path)), "--save", str(rrd)]) == 0
    rerun = Path(sys.executable).parent / "rerun"
    r = subprocess.run([str(rerun), "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize(
    "edit,expect",
    [
        (lambda s: s.replace('name = "u_mps"', 'name = "u_mpss"'), "did you mean 'u_mps'"),
        (lambda s: s + '\n[[checks]]\nclaim = "x"\nkind = "settles"\nsignals = ["u_mps"]\ntol = 0.01\n', "checks[0].threshold"),
        (lambda s: s + '\n[[checks]]\nclaim = "x"\nkind = "grows"\nsignals = ["u_mps"]\nholds = "no"\n', "checks[0].reason"),
        (lambda s: s.replace("duration_s = 0.3", "duration_s = 0.3\ndurration = 1"), "did you mean 'duration_s'"),
        (
            lambda s: s + '\n[[checks]]\nclaim = "x"\nkind = "bigger"\nsignals = ["u_mps"]\n',
            "valid choices: near_zero, settles, decays, grows, larger",
        ),
    ],
)
def test_bad_case_one_line_per_problem_nothing_written(tmp_path, capsys, edit, expect):
    p = small_case(tmp_path)
    p.write_text(edit(p.read_text()))
    rrd, png = tmp_path / "o.rrd", tmp_path / "o.png"
    before = sorted(os.listdir(tmp_path))
    assert main(["compare", str(p), "--save", str(rrd), "--plot", str(png)]) == 2
    err = capsys.readouterr().err
    assert expect in err and "Traceback" not in err
    assert sorted(os.listdir(tmp_path)) == before


def test_load_case_reports_every_problem(tmp_path):
    p = small_case(tmp_path)
    p.write_text(p.read_text().replace('name = "u_mps"', 'name = "nope"').replace('name = "left.omega_radps"', 'name = "nope2"'))
    with pytest.raises(SpecError) as e:
        load_case(p)
    assert len(e.value.problems) == 2


def _trace(t, **cols):
    return Trace({"time_s": t, **cols}, ())


@pytest.mark.parametrize(
    "kind,y,tol,expected",
    [
        ("near_zero", lambda t: 1e-4 * np.sin(t), 1e-3, True),
        ("near_zero", lambda t: 1e-2 * np.sin(t), 1e-3, False),
        ("settles", lambda t: 1 - np.exp(-5 * t), 1e-3, True),
        ("settles", lambda t: t, 1e-3, False),
        ("decays", lambda t: np.exp(-3 * t), 0.01, True),
        ("decays", lambda t: 0.5 + 0 * t, 0.01, False),
        ("grows", lambda t: 0.1 + t, 1.0, True),
        ("grows", lambda t: np.exp(-t), 1.0, False),
    ],
)
def test_check_kinds_on_known_signals(kind, y, tol, expected):
    t = np.linspace(0, 5, 501)
    tr = _trace(t, s=y(t))
    c = Check(claim="c", kind=kind, signals=("s",), tol=tol)
    assert run_check(c, tr, "analytic").passed is expected


def test_check_larger():
    t = np.linspace(0, 1, 11)
    tr = _trace(t, a=2 * t, b=t, c=-1.5 * t)
    c = Check(claim="c", kind="larger", signals=("a", "b", "c"))
    assert run_check(c, tr, "analytic").passed
    assert not run_check(replace(c, signals=("b", "a")), tr, "analytic").passed


def test_pytest_plugin_collects_user_cases(tmp_path):
    """One pytest run (a subprocess) over a passing case, a failing one and a TOML file that is no case."""
    good, bad = tmp_path / "good", tmp_path / "bad"
    good.mkdir(), bad.mkdir()
    small_case(good)
    small_case(bad, tol="max_abs = 1e-12")
    (good / "not_a_case.toml").write_text('name = "x"\n')
    r = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)], capture_output=True, text=True, cwd=tmp_path
    )
    assert r.returncode == 1, r.stdout + r.stderr
    assert "1 failed, 1 passed" in r.stdout and "u_mps: max error" in r.stdout
    assert "bad/small.toml" in r.stdout and "good/small.toml" not in r.stdout.split("short test summary")[-1]


def test_convergence_error_shrinks_with_the_step(tmp_path):
    """MuJoCo's longitudinal error (slip law tau = 2 dt, semi-implicit Euler) falls ~linearly with dt."""
    from agv_mj.compare.run import compare, convergence_rows

    p = small_case(tmp_path)
    p.write_text(p.read_text().replace("duration_s = 0.3", "duration_s = 1.0").replace("dof = 3", "dof = 3\n\n[mujoco]\ntimestep_s = 5e-4"))
    rows = convergence_rows(compare(load_case(p)), signals=("u_mps",))
    assert [r["timestep_s"] for r in rows] == [5e-4, 2.5e-4, 1.25e-4]
    e = [r["u_mps_rms"] for r in rows]
    assert e[0] > e[1] > e[2]
    assert e[0] / e[2] > 2.5
