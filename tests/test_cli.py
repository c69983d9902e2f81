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
    for path in MODELS:
        jsonschema.validate(tomllib.loads(path.read_text()), schema)


def test_schema_rejects_what_the_validator_rejects(capsys):
    main(["schema"])
    schema = json.loads(capsys.readouterr().out)
    doc = tomllib.loads(MODELS[0].read_text())
    doc["units"][0]["radius_m"] = -1.0
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, schema)
    doc["units"][0]["radius_m"] = 0.1
    doc["units"][0]["raduis"] = 0.1
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, schema)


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
    assert any("radius_m = -0.075" in line and "must be > 0" in line for line in lines)
    assert any("mas_kg" in line and "did you mean 'mass_kg'" in line for line in lines)
    # Nothing was written next to the input or in the working directory.
    assert sorted(os.listdir(tmp_path)) == before


def test_missing_file_exit_code(tmp_path, capsys):
    assert main(["describe", str(tmp_path / "none.toml")]) == 2
    assert "file not found" in capsys.readouterr().err
