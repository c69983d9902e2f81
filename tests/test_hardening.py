"""Bad, extreme and interrupted input: one line per problem, exit 2, nothing created or changed, never a traceback.

Property-based (hypothesis) over the vehicle, case and sweep formats and the
command-line flags, plus the classes of failures found by hand: MuJoCo
instabilities, limits, outputs, interrupts.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from agv_mj.cli import main
from agv_mj.formats.files import read_toml, toml_text

ROOT = Path(__file__).parent.parent
MODEL = ROOT / "models" / "concic2.toml"
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

DELETE = "<delete this key>"

# Values that are wrong somewhere: wrong types, non-finite, absurd magnitudes, empty things.
BAD_VALUES = st.one_of(
    st.sampled_from([DELETE, [], {}, [1, 2], {"a": 1}, "", "x", True, -1, 0, 1e300, -1e300, 1e-300, 10**18]),
    st.text(max_size=8),
    st.floats(allow_nan=False, allow_infinity=False, min_value=-1e12, max_value=1e12),
    st.integers(-10, 10),
)


def leaves(doc, path=()):
    """Every (path, value) of a TOML document."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from leaves(v, path + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from leaves(v, path + (i,))
    else:
        yield path, doc


def set_at(doc, path, value):
    node = doc
    for p in path[:-1]:
        node = node[p]
    if value == DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value


def run_cli(argv, folder):
    """``main(argv)`` in-process: (exit code, stderr lines), with the folder's files compared before and after."""
    import contextlib
    import io

    before = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(argv)
        except SystemExit as e:
            rc = e.code
    after = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
    return rc, err.getvalue().splitlines(), before, after


def assert_clean_refusal(rc, lines, before, after, allow_ok=True):
    assert not any("Traceback" in line for line in lines), "\n".join(lines)
    assert rc in ((0, 2) if allow_ok else (2,)), (rc, lines)
    if rc == 2:
        assert lines and all(line.startswith("error: ") for line in lines), lines
        assert after == before, "a refused run created or changed a file"
    assert not [n for n in after if n.endswith(".part")], "a temporary file was left"


@SETTINGS
@given(data=st.data())
def test_random_bad_field_in_a_vehicle_file(tmp_path, data):
    doc = read_toml(MODEL)
    path, _ = data.draw(st.sampled_from(list(leaves(doc))))
    set_at(doc, path, data.draw(BAD_VALUES))
    f = tmp_path / "v.toml"
    f.write_text(toml_text(doc))
    out = tmp_path / "t.csv"
    rc, lines, before, after = run_cli(["simulate", str(f), "-o", str(out), "--duration", "0.05"], tmp_path)
    assert_clean_refusal(rc, lines, before, after)
    if rc == 0:  # a valid edit: a finite trace
        import numpy as np

        data = np.loadtxt(out, delimiter=",", skiprows=1)
        assert np.all(np.isfinite(data))


@SETTINGS
@given(data=st.data())
def test_random_bad_field_in_a_case_file(tmp_path, data):
    doc = read_toml(ROOT / "compare" / "basic_straight.toml")
    doc["case"]["model"] = str(ROOT / "models" / "concic2.toml")
    doc["case"]["duration_s"] = 0.2
    path, _ = data.draw(st.sampled_from([p for p in leaves(doc) if p[0][0] != "case" or p[0][1] != "model"]))
    set_at(doc, path, data.draw(BAD_VALUES))
    f = tmp_path / "c.toml"
    f.write_text(toml_text(doc))
    rc, lines, before, after = run_cli(["compare", str(f), "--json", str(tmp_path / "r.json")], tmp_path)
    assert not any("Traceback" in line for line in lines)
    assert rc in (0, 1, 2), (rc, lines)
    if rc == 2:
        assert after == before and all(line.startswith("error: ") for line in lines)


@SETTINGS
@given(
    flag=st.sampled_from(["--duration", "--output-dt", "--dt", "--timestep", "--v-eps", "--tau-slip", "--rtol", "--omega-eps"]),
    value=st.sampled_from(["inf", "-inf", "nan", "0", "-1", "1e400", "abc", "", "1e-300", "1e12"]),
    engine=st.sampled_from(["analytic", "mujoco"]),
)
def test_random_bad_flag(tmp_path, flag, value, engine):
    rc, lines, before, after = run_cli(["simulate", str(MODEL), "--engine", engine, "-o", str(tmp_path / "t.npz"), flag, value], tmp_path)
    assert_clean_refusal(rc, lines, before, after, allow_ok=False)


@SETTINGS
@given(
    key=st.sampled_from(
        [
            "[sweep]\nbogus = 1",
            '[grid]\n"body.mass_kg" = ["a"]',
            '[grid]\n"body.nope" = [1.0]',
            "[sweep]\nduration_s = -1",
            '[grid]\n"body.mass_kg" = []',
        ]
    )
)
def test_bad_sweep_files(tmp_path, key):
    text = (ROOT / "sweeps" / "concic3_current_cornering.toml").read_text().replace("../models/", str(ROOT / "models") + "/")
    table, _, line = key.partition("\n")
    text = text.replace(table, key, 1) if table in text else text + "\n" + key + "\n"
    f = tmp_path / "s.toml"
    f.write_text(text)
    rc, lines, before, after = run_cli(["sweep", str(f), "-o", str(tmp_path / "r.csv")], tmp_path)
    assert_clean_refusal(rc, lines, before, after, allow_ok=False)


@pytest.mark.parametrize(
    "argv,expect",
    [
        (["simulate", str(MODEL), "-o", "{tmp}/t.csv", "--duration", "1e9"], "must be > 0 and <= 1e+06"),
        (["simulate", str(MODEL), "-o", "{tmp}/t.csv", "--duration", "20000"], "at most 1e+06 fit in memory"),
        (["simulate", str(MODEL), "-o", "{tmp}/t.csv", "--duration", "0.105"], "is not a multiple of output_dt_s"),
        (["simulate", str(MODEL), "-o", "{tmp}/t.csv", "--duration", "0.001"], "is shorter than output_dt_s"),
        (
            ["simulate", str(MODEL), "--engine", "mujoco", "-o", "{tmp}/t.csv", "--duration", "0.1", "--timestep", "3e-4"],
            "must divide output_dt_s",
        ),
        (["simulate", str(MODEL), "-o", "{tmp}/t.csv", "--duration", "100", "--dt", "1e-6"], "steps; at most"),
        (["simulate", str(MODEL), "-o", "{tmp}/no/such/t.csv"], "folder"),
        (["simulate", str(MODEL), "--inputs", "{tmp}/same.csv", "-o", "{tmp}/same.csv"], "input"),
        (["mjcf", str(MODEL), "-o", "{tmp}/m.xml", "--scene", "{tmp}/m.xml"], "the vehicle's own file"),
    ],
)
def test_limits_and_outputs_are_refused_first(tmp_path, argv, expect):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    (tmp_path / "same.csv").write_text("an input file")
    rc, lines, before, after = run_cli(argv, tmp_path)
    assert rc == 2 and any(expect in line for line in lines), lines
    assert after == before


def test_every_shipped_model_runs_on_both_engines_with_defaults(tmp_path):
    for p in sorted((ROOT / "models").glob("*.toml")):
        for engine in ("analytic", "mujoco"):
            rc, lines, _, _ = run_cli(
                ["simulate", str(p), "--engine", engine, "-o", str(tmp_path / f"{p.stem}_{engine}.npz"), "--duration", "0.3"], tmp_path
            )
            assert rc == 0, (p.name, engine, lines)


def test_mujoco_instability_is_an_error_and_no_log_file(tmp_path, monkeypatch):
    """A slip time constant far below the step: MuJoCo's state blows up; agv-mj says so, and writes no MUJOCO_LOG.TXT."""
    monkeypatch.chdir(tmp_path)
    rc, lines, _, _ = run_cli(
        ["simulate", "concic3", "--engine", "mujoco", "-o", str(tmp_path / "t.csv"), "--duration", "0.5", "--tau-slip", "1e-6"], tmp_path
    )
    assert rc == 2 and any("MuJoCo stopped the run" in line or "beyond its range" in line for line in lines), lines
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_stiff_servo_beyond_its_range_is_reported(tmp_path):
    """Servo steering at a step far too long for its gains overshoots past the column's limits: an error, not a trace."""
    rc, lines, _, _ = run_cli(
        [
            "simulate",
            "concic3",
            "--engine",
            "mujoco",
            "--steering",
            "servo",
            "-o",
            str(tmp_path / "t.csv"),
            "--duration",
            "0.5",
            "--timestep",
            "0.01",
            "--output-dt",
            "0.01",
        ],
        tmp_path,
    )
    assert rc == 2, lines
    assert any(re.search(r"beyond its range|MuJoCo stopped the run|too long", line) for line in lines), lines


def test_interrupted_write_leaves_the_old_output_and_no_temporary_file(tmp_path):
    out = tmp_path / "t.npz"
    out.write_bytes(b"old output")
    code = (
        "import os, signal, threading, time\n"
        "from agv_mj.cli import main\n"
        "threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()\n"
        f"raise SystemExit(main(['simulate', 'concic2', '--engine', 'analytic', '--analytic-engine', 'numpy', '-o', "
        f"{str(out)!r}, '--duration', '60']))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 130, r.stderr
    assert "Traceback" not in r.stderr and r.stderr.strip().startswith("interrupted")
    assert out.read_bytes() == b"old output"
    assert not [p for p in tmp_path.iterdir() if p.name != "t.npz"]


def test_an_interrupt_at_any_moment_of_the_start_is_one_line(tmp_path):
    """Ctrl-C while the commands load, while mujoco imports (its C init turns the KeyboardInterrupt into an ImportError) or
    while the run starts: exit 130 and one line, never a traceback, an internal error or a run that goes on (a 60 s run)."""
    code = (
        "import os, signal, sys, threading\n"
        "from agv_mj.cli import main\n"
        "threading.Timer(float(sys.argv[1]), lambda: os.kill(os.getpid(), signal.SIGINT)).start()\n"
        f"raise SystemExit(main(['simulate', 'concic2', '--analytic-engine', 'numpy', '-o', {str(tmp_path / 't.npz')!r}, "
        "'--duration', '60']))\n"
    )
    procs = [subprocess.Popen([sys.executable, "-c", code, str(d)], stderr=subprocess.PIPE, text=True) for d in (0.05, 0.1, 0.2, 0.3, 0.5)]
    for p in procs:
        _, err = p.communicate(timeout=60)
        assert p.returncode == 130 and err.strip() == "interrupted: nothing was written", (p.args[-1], p.returncode, err)
    assert not list(tmp_path.iterdir())


def _status_field(status: Path, name: str) -> str:
    """A field of /proc/<pid>/status ("0" while the process is not there yet)."""
    try:
        lines = status.read_text().splitlines()
    except OSError:
        return "0"
    return next((ln.split()[1] for ln in lines if ln.startswith(name + ":")), "0")


def test_sigterm_is_handled_like_an_interrupt(tmp_path):
    out = tmp_path / "t.npz"
    p = subprocess.Popen(
        [sys.executable, "-m", "agv_mj", "simulate", "concic2", "--analytic-engine", "numpy", "-o", str(out), "--duration", "60"],
        stderr=subprocess.PIPE,
        text=True,
    )
    status = Path(f"/proc/{p.pid}/status")
    deadline = time.monotonic() + 30.0  # until the CLI catches SIGTERM (its handler is in), then into the run
    while time.monotonic() < deadline and not int(_status_field(status, "SigCgt"), 16) & (1 << (signal.SIGTERM - 1)):
        time.sleep(0.02)
    time.sleep(0.5)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130 and "Traceback" not in err
    assert not list(tmp_path.iterdir())


def test_closed_pipe_is_quiet():
    r = subprocess.run(f"{sys.executable} -m agv_mj describe concic3 | head -1", shell=True, capture_output=True, text=True)
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr


def test_runs_on_threads_keep_their_own_warnings_and_write_no_log_file(tmp_path, monkeypatch):
    """Closed-loop MuJoCo runs on two threads (the compiled loop releases the GIL), every other one unstable: each unstable run
    stops with MuJoCo's warning in one line, the stable ones finish, and no thread's warning reaches MUJOCO_LOG.TXT (one thread
    leaving its block must not take the handler from another's)."""
    from concurrent.futures import ThreadPoolExecutor

    from agv_mj.control.reference import load_path, reference_of
    from agv_mj.control.run import track
    from agv_mj.control.tracker import Gains
    from agv_mj.errors import EngineError
    from agv_mj.formats.shipped import resolve
    from agv_mj.vehicle.load import load_spec

    monkeypatch.chdir(tmp_path)
    spec = load_spec(resolve("concic2", "models"))
    ref = reference_of(load_path(resolve("straight", "paths")), 0.5)

    def one(k):
        try:
            track(spec, ref, "mujoco", gains=Gains(wheel_bandwidth_radps=1e7 if k % 2 else 40.0))
            return "finished"
        except EngineError as e:
            return str(e)

    with ThreadPoolExecutor(2) as pool:
        out = list(pool.map(one, range(4)))
    assert out[0::2] == ["finished"] * 2
    assert all(m.startswith("MuJoCo stopped the run") and "\n" not in m for m in out[1::2]), out
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_a_thread_leaving_its_block_leaves_anothers_handler(tmp_path, monkeypatch):
    """captured_warnings on two threads, in the order that lost warnings: S enters, U enters, S leaves, then U's step warns (a NaN
    control). U's list has it, S's has nothing, and nothing went to MuJoCo's default handler (MUJOCO_LOG.TXT)."""
    import threading

    import mujoco

    from agv_mj.mujoco.runner import captured_warnings

    monkeypatch.chdir(tmp_path)
    m = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint name="j"/><geom size="0.1"/></body></worldbody><actuator><motor joint="j"/></actuator></mujoco>'
    )
    s_in, u_in, s_out = threading.Event(), threading.Event(), threading.Event()
    lists = {}

    def s_thread():
        with captured_warnings() as caught:
            s_in.set()
            u_in.wait(5)
        lists["S"] = caught
        s_out.set()

    def u_thread():
        s_in.wait(5)
        with captured_warnings() as caught:
            u_in.set()
            s_out.wait(5)
            d = mujoco.MjData(m)
            d.ctrl[0] = float("nan")
            mujoco.mj_step(m, d)
        lists["U"] = caught

    threads = [threading.Thread(target=f) for f in (s_thread, u_thread)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
    assert lists["S"] == [] and len(lists["U"]) == 1 and "ctrl" in lists["U"][0].lower(), lists
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
