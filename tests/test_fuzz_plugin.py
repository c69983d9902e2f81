"""The native plugin's configuration fuzzed: refused by ``init`` with a message, or a run that stays finite.

hypothesis edits the ``agv_mj.wheel_law`` instance of exported models (every
attribute: numbers of every kind and count, non-numbers, empty, missing) and
the bodies that reference it (wheels left out, the chassis added, a second
instance). Each model is loaded through plain ``import mujoco`` (the plugin
registered by the package's entry point) and stepped; the same models go
once through the C host under AddressSanitizer and UBSan
(the sanitizer driver of ``tests/conftest.py``).
"""

from __future__ import annotations

import math
import os
import re
import subprocess
from pathlib import Path

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from agv_mj.formats.options import MujocoOptions
from agv_mj.mujoco.export import mjcf
from agv_mj.mujoco.runner import captured_warnings
from agv_mj.vehicle.load import load_spec

ROOT = Path(__file__).parent.parent
EXAMPLES = int(os.environ.get("AGV_MJ_FUZZ_EXAMPLES", "25"))
pytestmark = pytest.mark.fuzz

PER_WHEEL = ("cornering", "k_cn", "k1", "k2", "fz")
SCALAR = ("tau_slip", "v_eps")
CHOICE = {"load": ("prescribed", "contact"), "regularisation": ("compact", "smooth")}


def _base_models() -> dict[str, str]:
    out = {}
    for name, base, load in (("concic2", "planar", "prescribed"), ("concic3", "free", "contact")):
        out[f"{name}_{base}"] = mjcf(load_spec(ROOT / "models" / f"{name}.toml"), MujocoOptions(base=base, load=load))
    return out


BASES = _base_models()

number = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.floats(-1e4, 1e4).map(repr),
    st.sampled_from(["nan", "inf", "-inf", "1e400", "-0", "0", "5e-324", "1e-300", "abc", "1,5", "0x10", "+", "--1", "1e"]),
    st.integers(-(10**30), 10**30).map(str),
)
MISSING = object()


def attribute_values(name: str):
    if name in PER_WHEEL:
        return st.one_of(st.lists(number, min_size=0, max_size=7).map(" ".join), st.just(MISSING))
    if name in SCALAR:
        return st.one_of(number, st.lists(number, min_size=2, max_size=3).map(" ".join), st.just(""), st.just(MISSING))
    return st.one_of(st.sampled_from(CHOICE[name]), st.text(max_size=12), st.just(MISSING))


EDITS = st.fixed_dictionaries({}, optional={k: attribute_values(k) for k in (*PER_WHEEL, *SCALAR, *CHOICE)})
LAYOUTS = st.fixed_dictionaries(
    {
        "drop": st.lists(st.integers(0, 3), max_size=4, unique=True),  # wheel bodies that lose their plugin reference
        "chassis": st.booleans(),  # the chassis references the instance too
        "second": st.booleans(),  # a second instance, referenced by the last wheel
    }
)


def edited(xml: str, edit: dict, layout: dict) -> str:
    cfg = dict(re.findall(r'<config key="([^"]+)" value="([^"]*)"/>', xml))
    for k, v in edit.items():
        if v is MISSING:
            cfg.pop(k, None)
        else:
            cfg[k] = v.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;")
    block = "".join(f'\n        <config key="{k}" value="{v}"/>' for k, v in cfg.items())
    instance = re.search(r'<instance name="wheel_law">.*?</instance>', xml, flags=re.S).group(0)
    xml = xml.replace(instance, re.sub(r'(<instance name="wheel_law">)(\s*<config [^>]*/>)*', lambda m: m.group(1) + block, instance))
    refs = [m.start() for m in re.finditer(r'<plugin instance="wheel_law"/>', xml)]
    for i in sorted(set(layout["drop"]) & set(range(len(refs))), reverse=True):
        xml = xml[: refs[i]] + xml[refs[i] + len('<plugin instance="wheel_law"/>') :]
    if layout["second"]:
        second = instance.replace('name="wheel_law"', 'name="wheel_law_2"')
        xml = xml.replace("</instance>", "</instance>\n      " + second, 1)
        last = xml.rfind('<plugin instance="wheel_law"/>')
        if last >= 0:
            xml = xml[:last] + '<plugin instance="wheel_law_2"/>' + xml[last + len('<plugin instance="wheel_law"/>') :]
    if layout["chassis"]:
        xml = re.sub(r'(<body name="chassis"[^>]*>)', r'\1\n      <plugin instance="wheel_law"/>', xml, count=1)
    return xml


def load_and_step(xml: str, steps: int = 300) -> str:
    """'refused: <message>' or 'ok' (finite after ``steps`` steps at 1 A); anything else fails."""
    try:
        m = mujoco.MjModel.from_xml_string(xml)
        d = mujoco.MjData(m)
    except ValueError as e:
        msg = str(e).strip()
        assert msg, "refused without a message"
        return "refused: " + msg
    d.ctrl[:] = 1.0
    with captured_warnings():
        mujoco.mj_step(m, d, nstep=steps)
    for name in ("qpos", "qvel", "plugin_state"):
        assert np.all(np.isfinite(getattr(d, name))), f"{name} not finite"
    return "ok"


@settings(max_examples=EXAMPLES, deadline=None, derandomize="AGV_MJ_FUZZ_EXAMPLES" not in os.environ)
@given(base=st.sampled_from(sorted(BASES)), edit=EDITS, layout=LAYOUTS)
def test_plugin_configurations_are_refused_or_run_finite(base, edit, layout):
    out = load_and_step(edited(BASES[base], edit, layout))
    if out.startswith("refused"):
        assert "wheel_law" in out or "agv_mj" in out or "plugin" in out or "attribute" in out, out


def test_the_plugin_fuzzer_refuses_a_known_bad_configuration():
    """A test of the test: a negative load on a wheel is refused (with the attribute named), the shipped configuration runs."""
    assert load_and_step(edited(BASES["concic2_planar"], {}, {"drop": [], "chassis": False, "second": False})) == "ok"
    out = load_and_step(edited(BASES["concic2_planar"], {"fz": "300 300 -3 300"}, {"drop": [], "chassis": False, "second": False}))
    assert out.startswith("refused") and "fz" in out, out


@pytest.mark.xdist_group("sanitizers")  # with tests/test_sanitizer.py: one build of the driver (tests/conftest.py)
@settings(max_examples=1, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture], derandomize=True)
@given(cases=st.lists(st.tuples(st.sampled_from(sorted(BASES)), EDITS, LAYOUTS), min_size=12, max_size=12))
def test_fuzzed_configurations_under_the_sanitizers(driver, tmp_path_factory, cases):
    tmp = tmp_path_factory.mktemp("asan_fuzz")
    files = []
    for k, (base, edit, layout) in enumerate(cases):
        f = tmp / f"fuzz_{k}.xml"
        f.write_text(edited(BASES[base], edit, layout))
        files.append(f)
    env = dict(
        os.environ, ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0", UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
    )
    r = subprocess.run([str(driver), "200", *map(str, files)], capture_output=True, text=True, env=env, timeout=600)
    assert "Sanitizer" not in r.stderr and "runtime error" not in r.stderr, r.stderr[-4000:]
    assert "mju_error" not in r.stderr, r.stderr
    assert r.returncode == 0, r.stderr[-2000:]
    seen = 0
    for line in r.stdout.splitlines():
        name, status, *rest = line.split(" ", 2)
        assert status in ("ok", "refused"), line
        if status == "ok":
            assert math.isfinite(float(rest[0])), line
        else:
            assert rest and rest[0].strip(" |"), f"refused without a message: {line}"
        seen += 1
    assert seen == len(files)
