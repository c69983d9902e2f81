"""The native plugin under AddressSanitizer and UndefinedBehaviorSanitizer, in a C host without Python.

``tests/native/driver.c`` and ``agv_mj/native/wheel_law.c`` are compiled
together with ``-fsanitize=address,undefined`` against the mujoco wheel's
headers and library. The driver loads every shipped model (planar with
prescribed loads, free with contact loads), steps it, copies and resets its
data; and every bad configuration below, which must be refused at init with
MuJoCo's warning, never ``mju_error``. Any sanitizer report fails the test.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

from agv_mj.formats.options import MujocoOptions
from agv_mj.mujoco.export import mjcf
from agv_mj.vehicle.load import load_spec

ROOT = Path(__file__).parent.parent
MODELS = sorted((ROOT / "models").glob("*.toml"))

BAD = {
    "non_number": (lambda c: c.update(cornering="abc"), "value 1 is not a finite number"),
    "negative": (lambda c: c.update(cornering="4000 4000 -4000 0"), "must be >= 0"),
    "too_few": (lambda c: c.update(fz="300 300 300"), "attribute 'fz' has 3 numbers"),
    "sixty_values": (lambda c: c.update(k1=" ".join(["0.007"] * 60)), "has 60 numbers but the instance is on 4 wheel bodies"),
    "sixty_v_eps": (lambda c: c.update(v_eps=" ".join(["0.05"] * 60)), "attribute 'v_eps'"),
    "tiny_v_eps": (lambda c: c.update(v_eps="1e-300"), "must be >= 1e-09"),
    "nan_v_eps": (lambda c: c.update(v_eps="nan"), "is not a finite number"),
    "zero_tau": (lambda c: c.update(tau_slip="0"), "must be > 0"),
    "bad_choice": (lambda c: c.update(load="contactt"), "valid choices: prescribed, contact"),
    "missing": (lambda c: c.pop("tau_slip"), "attribute 'tau_slip' is missing"),
    "empty_fz": (lambda c: c.update(fz=""), "attribute 'fz' is missing or empty"),
}


def _bad_xml(good: str, edit) -> str:
    """``good`` MJCF with the instance's config edited (a bad config cannot be compiled to XML: compiling runs init)."""
    cfg = dict(re.findall(r'<config key="([^"]+)" value="([^"]*)"/>', good))
    edit(cfg)
    block = "".join(f'\n        <config key="{k}" value="{v}"/>' for k, v in cfg.items())
    return re.sub(r'(<instance name="wheel_law">)(\s*<config [^>]*/>)+', lambda m: m.group(1) + block, good)


@pytest.mark.xdist_group("sanitizers")  # with the plugin fuzzer's sanitizer run: one build of the driver (tests/conftest.py)
def test_models_and_bad_configurations_run_clean_under_the_sanitizers(driver, tmp_path):
    files = {}
    for p in MODELS:
        spec = load_spec(p)
        for base, load in (("planar", "prescribed"), ("free", "contact")):
            f = tmp_path / f"{p.stem}_{base}.xml"
            f.write_text(mjcf(spec, MujocoOptions(base=base, load=load)))
            files[f.name] = None
    good = (tmp_path / "concic2_planar.xml").read_text()
    for name, (edit, expect) in BAD.items():
        f = tmp_path / f"bad_{name}.xml"
        f.write_text(_bad_xml(good, edit))
        files[f.name] = expect
    env = dict(
        os.environ, ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0", UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
    )
    r = subprocess.run([str(driver), "500", *[str(tmp_path / n) for n in files]], capture_output=True, text=True, env=env, timeout=600)
    assert "Sanitizer" not in r.stderr and "runtime error" not in r.stderr, r.stderr[-4000:]
    assert "mju_error" not in r.stderr, r.stderr
    assert r.returncode == 0, r.stderr[-2000:]
    lines = {Path(line.split(" ", 1)[0]).name: line.split(" ", 2)[1:] for line in r.stdout.splitlines()}
    for name, expect in files.items():
        status, rest = lines[name][0], lines[name][1] if len(lines[name]) > 1 else ""
        if expect is None:
            assert status == "ok", (name, rest)
            assert rest.strip() != "nan"
        else:
            assert status == "refused" and expect in rest, (name, status, rest)
