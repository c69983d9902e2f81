"""Fixtures shared by several test modules."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import mujoco
import pytest

from agv_mj.equations.cache import enlarge_sympy_cache
from agv_mj.formats.threads import ENV, cores

enlarge_sympy_cache()  # before any test module imports sympy: its derivations about a quarter faster (agv_mj/equations/cache.py)
if "PYTEST_XDIST_WORKER_COUNT" in os.environ:  # a worker among several: its share of the cores for agv-mj's own threads
    os.environ.setdefault(ENV, str(max(1, cores() // int(os.environ["PYTEST_XDIST_WORKER_COUNT"]))))

ROOT = Path(__file__).parent.parent


@pytest.fixture(scope="session")
def driver(tmp_path_factory):
    """The sanitizer host: ``tests/native/driver.c`` with the native plugin, built with AddressSanitizer and UBSan against the
    mujoco wheel (tests/test_sanitizer.py, tests/test_fuzz_plugin.py; their tests share a worker: xdist_group "sanitizers")."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.fail("no C compiler (cc or gcc) on PATH: the package's own build needs one too")
    inc = Path(mujoco.__file__).parent
    lib = inc / f"libmujoco.so.{mujoco.__version__}"
    out = tmp_path_factory.mktemp("asan") / "driver"
    cmd = [
        cc,
        "-g",
        "-O1",
        "-fsanitize=address,undefined",
        "-fno-omit-frame-pointer",
        "-fno-sanitize-recover=undefined",
        "-o",
        str(out),
        str(ROOT / "tests/native/driver.c"),
        str(ROOT / "agv_mj/native/wheel_law.c"),
        f"-I{inc / 'include'}",
        f"-I{ROOT / 'agv_mj/native'}",
        str(lib),
        f"-Wl,-rpath,{inc}",
        "-lm",
    ]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out
