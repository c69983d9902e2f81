"""Running a sweep: the pending tasks on a backend, rows stored as tasks finish, the table at the end."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from agv_mj.studies import backends
from agv_mj.studies.store import ResultStore
from agv_mj.studies.sweep import ENGINES, Design


@dataclass
class SweepRun:
    rows: int = 0
    tasks_run: int = 0
    tasks_skipped: int = 0
    compute_s: list = field(default_factory=list)
    wall_s: list = field(default_factory=list)
    elapsed_s: float = 0.0
    table: object = None


def run_sweep(
    design: Design,
    output,
    *,
    backend: str = "local",
    workers: int = 2,
    address: str | None = None,
    resume: bool = False,
    engines=ENGINES,
    progress=None,
    task_fn=None,
) -> SweepRun:
    manifest = {
        "sweep_sha256": design.sha256,
        "sweep": str(design.path),
        "variants": design.n,
        "chunk": design.chunk,
        "engines": list(engines),
    }
    store = ResultStore(output, manifest, resume)
    all_tasks = dict(enumerate(design.tasks()))
    finished = store.done() if resume else set()
    pending = {t: r for t, r in all_tasks.items() if t not in finished}
    out = SweepRun(tasks_skipped=len(all_tasks) - len(pending))
    t0 = time.perf_counter()

    def done(t, rows, compute_s, wall_s):
        store.write(t, rows)
        out.tasks_run += 1
        out.rows += len(rows)
        out.compute_s.append(compute_s)
        out.wall_s.append(wall_s)
        if progress is not None:
            progress((out.tasks_run + out.tasks_skipped) / len(all_tasks))

    kw = {} if task_fn is None else {"task_fn": task_fn}
    if backend == "ray":
        backends.run_ray(str(design.path), design.sha256, pending, tuple(engines), workers, done, address=address, **kw)
    else:
        backends.run_local(str(design.path), design.sha256, pending, tuple(engines), workers, done, **kw)
    out.elapsed_s = time.perf_counter() - t0
    out.table = store.finish()
    return out
