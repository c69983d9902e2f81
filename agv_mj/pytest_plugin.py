"""pytest plugin: ``pytest DIR`` collects comparison cases (``*.toml`` with ``[case]``).

Registered through the ``pytest11`` entry point, so it is active wherever
agv-mj is installed; files without a ``[case]`` table are ignored.
"""

from __future__ import annotations

import tomllib

import pytest


def pytest_collect_file(parent, file_path):
    if file_path.suffix != ".toml":
        return None
    try:
        doc = tomllib.loads(file_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None
    if not isinstance(doc.get("case"), dict):
        return None
    return CaseFile.from_parent(parent, path=file_path)


class CaseFile(pytest.File):
    def collect(self):
        yield CaseItem.from_parent(self, name="parity")


class CaseItem(pytest.Item):
    def runtest(self):
        from agv_mj.testing import assert_parity

        assert_parity(self.path)

    def repr_failure(self, excinfo):
        from agv_mj.errors import SpecError
        from agv_mj.testing import ParityError

        if isinstance(excinfo.value, (ParityError, SpecError)):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self):
        return self.path, 0, f"agv-mj parity: {self.path.name}"
