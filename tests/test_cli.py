"""The command line: describe, schema, and bad input handling."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import jsonschema
import pytest

from agv_mj.cli import main

MODELS = sorted((Path(__file__).parent.parent / "models").glob("*.toml"))


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.stem)
def test_describe_every_model(path, capsys):
    assert main(["describe", str(path)]) == 0
    out = capsys.readouterr().out
    assert "N_var" in out and "kinematic class" in out
    assert main(["describe", "--json", str(path)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["counts"]["n"] == len(d["units"])


def test_schema_is_valid_and_accepts_every_model(capsys):
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)  # checked once above (jsonschema.validate checks it on every call)
    for path in MODELS:
        validator.validate(tomllib.loads(path.read_text()))


def test_schema_rejects_what_the_validator_rejects(capsys):
    main(["schema"])
    schema = json.loads(capsys.readouterr().out)
    validator = jsonschema.Draft202012Validator(schema)
    doc = tomllib.loads(MODELS[0].read_text())
    doc["units"][0]["radius_m"] = -1.0
    with pytest.raises(jsonschema.ValidationError):
        validator.validate(doc)
    doc["units"][0]["radius_m"] = 0.1
    doc["units"][0]["raduis"] = 0.1
    with pytest.raises(jsonschema.ValidationError):
        validator.validate(doc)


def test_bad_file_one_line_per_problem_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    text = MODELS[0].read_text().replace("radius_m = 0.075", "radius_m = -0.075", 1).replace("mass_kg = 9.5", "mas_kg = 9.5", 1)
    bad.write_text(text)
    before = sorted(os.listdir(tmp_path))
    r = subprocess.run([sys.executable, "-m", "agv_mj", "describe", str(bad)], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2
    assert r.stdout == ""
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert all(line.startswith(f"error: {bad}: ") for line in lines)
    assert any("radius_m = -0.075" in line and "must be >= 0.001" in line for line in lines)
    assert any("mas_kg" in line and "did you mean 'mass_kg'" in line for line in lines)
    # Nothing was written next to the input or in the working directory.
    assert sorted(os.listdir(tmp_path)) == before


def test_missing_file_exit_code(tmp_path, capsys):
    assert main(["describe", str(tmp_path / "none.toml")]) == 2
    assert "file not found" in capsys.readouterr().err


def test_simulate_writes_a_trace_with_the_documented_columns(tmp_path, capsys):
    from agv_mj.formats.trace import BODY_COLUMNS, UNIT_COLUMNS, Trace

    out = tmp_path / "c2.npz"
    inputs = tmp_path / "in.toml"
    inputs.write_text('[inputs]\nduration_s = 0.2\n[inputs.current_A]\nleft = { type = "step", after = 1.0 }\n')
    assert main(["simulate", str(MODELS[0]), "--inputs", str(inputs), "-o", str(out)]) == 0
    tr = Trace.read(out)
    assert set(BODY_COLUMNS) <= set(tr.names)
    for unit in ("left", "right", "rear_caster", "front_caster"):
        for c in UNIT_COLUMNS:
            assert f"{unit}.{c}" in tr.names
    assert tr["time_s"][-1] == pytest.approx(0.2)
    assert tr["left.current_A"][-1] == 1.0 and tr["right.current_A"][-1] == 0.0
    csv = tmp_path / "c2.csv"
    assert main(["simulate", str(MODELS[0]), "--duration", "0.05", "-o", str(csv)]) == 0
    assert Trace.read(csv)["u_mps"].shape == (6,)


@pytest.mark.parametrize(
    "extra,inputs_text,expect",
    [
        (["-o", "out.txt"], None, "valid choices: .csv, .npz"),
        (["-o", "out.csv", "--duration", "-1"], None, "command line: --duration = -1.0: must be > 0"),
        (
            ["-o", "out.csv", "--inputs", "in.toml"],
            '[inputs.current_A]\nlefft = { type = "step", after = 1.0 }\n',
            "inputs.current_A.lefft",
        ),
        (
            ["-o", "out.csv", "--inputs", "in.toml"],
            '[inputs.current_A]\nleft = { type = "stpe", after = 1.0 }\n',
            "valid choices: constant, step, ramp, table, sine",
        ),
    ],
)
def test_simulate_bad_input_writes_nothing(tmp_path, extra, inputs_text, expect, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    if inputs_text is not None:
        (tmp_path / "in.toml").write_text(inputs_text)
    before = sorted(os.listdir(tmp_path))
    assert main(["simulate", str(MODELS[0]), *extra]) == 2
    err = capsys.readouterr().err
    assert expect in err and "Traceback" not in err
    assert sorted(os.listdir(tmp_path)) == before


def test_sweep_command_writes_a_table(tmp_path, capsys):
    sw = tmp_path / "sw.toml"
    model = (Path(__file__).parent.parent / "models" / "concic2.toml").as_posix()
    sw.write_text(f'[sweep]\nmodel = "{model}"\nduration_s = 0.2\n[grid]\n"inputs.current_A.left.after" = [1.0, 2.0]\n')
    out = tmp_path / "r.csv"
    assert main(["sweep", str(sw), "-o", str(out)]) == 0
    assert len(out.read_text().splitlines()) == 1 + 4  # 2 variants x 2 engines
    before = sorted(os.listdir(tmp_path))
    assert main(["sweep", str(sw), "-o", str(tmp_path / "r.txt")]) == 2
    sw.write_text(f'[sweep]\nmodel = "{model}"\n[grid]\n"units.lefft.radius_m" = [0.1]\n')
    assert main(["sweep", str(sw), "-o", str(tmp_path / "r2.csv")]) == 2
    err = capsys.readouterr().err
    assert "names no unit 'lefft'" in err and "left, right" in err
    assert sorted(os.listdir(tmp_path)) == before
