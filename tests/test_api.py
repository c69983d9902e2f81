"""The Python API, the shipped data, the packaging: what a user outside the source tree relies on."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import agv_mj
from agv_mj.cli import main

ROOT = Path(__file__).parent.parent


def test_the_api_page_example_runs(capsys):
    text = (ROOT / "docs" / "api.md").read_text()
    block = re.search(r"## Example.*?```python\n(.*?)```", text, re.S).group(1)
    exec(compile(block, "docs/api.md", "exec"), {})
    out = capsys.readouterr().out
    assert "u at 2 s: analytic" in out and "passed" in out and "bodies," in out


def test_import_has_no_side_effects():
    code = "import sys, agv_mj; print(sorted(m for m in sys.modules if m.startswith(('agv_mj.', 'mujoco', 'rerun'))))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "['agv_mj.version']"


def test_trace_to_pandas_and_arrow():
    tr = agv_mj.simulate("concic2", duration_s=0.2)
    pd = pytest.importorskip("pandas")
    df = tr.to_pandas()
    assert isinstance(df, pd.DataFrame) and df.index.name == "time_s" and np.array_equal(df["u_mps"].to_numpy(), tr["u_mps"])
    pa = pytest.importorskip("pyarrow")
    t = tr.to_arrow()
    assert isinstance(t, pa.Table) and t.schema.metadata[b"engine"] == b"analytic" and t.num_rows == len(tr["time_s"])
    assert tr.to_dict()["columns"]["u_mps"] == tr["u_mps"].tolist()


def test_shipped_names_work_in_every_command(tmp_path, capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    assert "concic3" in out and "concic3_4A" in out and "vehicles (models/)" in out
    assert main(["describe", "concic3"]) == 0
    assert main(["compare", "basic_start_from_rest", "--json", str(tmp_path / "r.json")]) == 0
    assert (tmp_path / "r.json").exists()


def test_a_missing_model_file_names_the_case_field(tmp_path, capsys):
    case = tmp_path / "c.toml"
    case.write_text('[case]\nname = "x"\nmodel = "nowhere.toml"\n\n[[signals]]\nname = "u_mps"\n')
    assert main(["compare", str(case)]) == 2
    err = capsys.readouterr().err
    assert "case.model" in err and "not found" in err and "Traceback" not in err


def test_init_case_writes_a_case_that_passes(tmp_path, capsys):
    out = tmp_path / "mine.toml"
    assert main(["init-case", "concic2", "-o", str(out)]) == 0
    assert main(["compare", str(out)]) == 0
    before = out.read_text()
    assert main(["init-case", "concic2", "-o", str(out)]) == 2  # never overwrites
    assert out.read_text() == before


def test_plain_import_mujoco_opens_an_exported_model(tmp_path):
    assert main(["mjcf", "concic3", "-o", str(tmp_path / "concic3.xml")]) == 0
    code = f"import mujoco; m = mujoco.MjModel.from_xml_path({str(tmp_path / 'scene.xml')!r}); print(m.nplugin)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "1"
    assert not list(tmp_path.glob("MUJOCO_LOG.TXT"))


def test_plugin_refuses_another_mujoco_version(monkeypatch):
    from agv_mj.errors import EngineError
    from agv_mj.mujoco import plugin

    monkeypatch.setattr(plugin, "_loaded", None)
    monkeypatch.setattr(plugin, "registered", lambda: False)
    monkeypatch.setattr(plugin, "built_for", lambda path: "3.9.9")
    with pytest.raises(EngineError, match="built for mujoco 3.9.9, but mujoco 4.0.0 is installed"):
        plugin.load()


def test_version_flag_and_help_defaults(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and agv_mj.__version__ in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    out = capsys.readouterr().out
    assert "(default: analytic)" in out


def test_repository_hygiene():
    assert (ROOT / "LICENSE").exists()
    tracked = subprocess.run(["git", "ls-files"], capture_output=True, text=True, cwd=ROOT).stdout.split()
    assert not [f for f in tracked if f.endswith("MUJOCO_LOG.TXT")]
