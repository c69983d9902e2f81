"""Results written as tasks finish: one Parquet file per task in ``OUT.parts/``, joined into ``OUT`` at the end.

Each task's rows land atomically (a unique temporary file renamed into
place), so a sweep stopped at any moment keeps every finished task and no
half of one; a task written twice (a retry) replaces itself with the same
rows. ``manifest.json`` records what the parts belong to (the sweep's
SHA-256, its chunk and engines): ``--resume`` continues only the same sweep.
The final file holds the rows sorted by variant and engine.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from agv_mj.errors import Problem, SpecError
from agv_mj.formats.files import atomic_write


def _pa():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:  # pragma: no cover - pyarrow is a core dependency
        raise SpecError([Problem("command line", "-o", None, "Parquet output needs pyarrow", hint="pip install pyarrow")]) from None
    return pa, pq


class ResultStore:
    def __init__(self, output: str | Path, manifest: dict, resume: bool):
        self.output = Path(output)
        self.parts = self.output.with_name(self.output.name + ".parts")
        self.manifest = manifest
        mf = self.parts / "manifest.json"
        if self.parts.exists():
            if not resume:
                raise SpecError(
                    [
                        Problem(
                            "command line",
                            "-o",
                            str(self.output),
                            f"{self.parts} holds a stopped sweep's results",
                            hint="continue it with --resume, or remove that folder",
                        )
                    ]
                )
            old = json.loads(mf.read_text()) if mf.exists() else {}
            if old != manifest:
                diff = sorted(k for k in set(old) | set(manifest) if old.get(k) != manifest.get(k))
                raise SpecError(
                    [
                        Problem(
                            "command line",
                            "--resume",
                            str(self.parts),
                            f"the stopped sweep differs from this one in {', '.join(diff)}: it cannot be continued",
                            hint="remove that folder to start again",
                        )
                    ]
                )
        else:
            self.parts.mkdir()
            atomic_write(mf, lambda tmp: tmp.write_text(json.dumps(manifest, indent=1, sort_keys=True)))

    def part(self, task: int) -> Path:
        return self.parts / f"task_{task:07d}.parquet"

    def done(self) -> set[int]:
        return {int(p.stem.split("_")[1]) for p in self.parts.glob("task_*.parquet")}

    def write(self, task: int, rows: list[dict]) -> None:
        pa, pq = _pa()
        table = pa.Table.from_pylist(rows)
        atomic_write(self.part(task), lambda tmp: pq.write_table(table, tmp))

    def finish(self):
        """Join the parts into the output (sorted), then remove the parts folder. Returns the table."""
        pa, pq = _pa()
        files = sorted(self.parts.glob("task_*.parquet"))
        table = pa.concat_tables([pq.read_table(p) for p in files], promote_options="default")
        table = table.sort_by([("variant", "ascending"), ("engine", "ascending")])
        atomic_write(self.output, lambda tmp: pq.write_table(table, tmp))
        shutil.rmtree(self.parts)
        return table
