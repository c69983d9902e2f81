"""``agv-mj bench sweep``: Ray's scaling from 1 to 2 workers and its overhead per task, measured in one run.

One local Ray (2 CPUs, loopback). Each worker first runs one task (the
design loaded, the engines' libraries warm). Then the same tasks run with one
in flight (1 worker's throughput, and each task's overhead: the driver's wall
time from submission to its rows, less the task's own compute time), and
with two in flight (2 workers). Printed: throughput ratio and overhead per
task as a share of the task's time.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from agv_mj.formats.options import ENGINE_NAMES

SWEEP = """[sweep]
model = "{model}"
duration_s = {duration}
samples = {samples}
seed = 3
chunk = {chunk}
[grid]
"units.front.cornering_stiffness_N_per_rad" = [1000.0, 4000.0]
[random]
"inputs.current_A.front.after" = {{ dist = "lhs", low = 1.5, high = 4.0 }}
"""


def sweep_bench(tasks: int = 8, chunk: int = 32, duration_s: float = 2.0) -> dict:
    from agv_mj.formats.shipped import resolve
    from agv_mj.studies import backends
    from agv_mj.studies.sweep import load_design

    model = resolve("concic3", "models")
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "bench.toml"
        f.write_text(SWEEP.format(model=Path(model).as_posix(), duration=duration_s, samples=max(1, tasks * chunk // 2), chunk=chunk))
        design = load_design(f)
        all_tasks = dict(enumerate(design.tasks()))
        ray = backends.ray_init(None, 2, temp_dir=None)
        try:
            warm = {k: all_tasks[k] for k in list(all_tasks)[:2]}
            backends.run_ray(str(f), design.sha256, warm, ENGINE_NAMES, 2, lambda *a: None)
            runs = {}
            for inflight in (1, 2):
                walls, computes = [], []
                t0 = time.perf_counter()
                backends.run_ray(
                    str(f),
                    design.sha256,
                    all_tasks,
                    ENGINE_NAMES,
                    2,
                    lambda t, rows, c, w: (computes.append(c), walls.append(w)),
                    max_in_flight=inflight,
                )
                runs[inflight] = (time.perf_counter() - t0, np.array(walls), np.array(computes))
        finally:
            ray.shutdown()
    t1, w1, c1 = runs[1]
    t2, _, _ = runs[2]
    overhead = (w1 - c1) / c1
    out = {
        "tasks": len(all_tasks),
        "variants_per_task": chunk,
        "task_s": float(np.median(c1)),
        "one_worker_s": t1,
        "two_workers_s": t2,
        "throughput_ratio": t1 / t2,
        "overhead_median": float(np.median(overhead)),
        "overhead_max": float(np.max(overhead)),
    }
    print(f"sweep on Ray: {out['tasks']} tasks of {chunk} variants x 2 engines, a task takes {out['task_s']:.2f} s")
    print(f"  1 worker {t1:.2f} s, 2 workers {t2:.2f} s: throughput x {out['throughput_ratio']:.2f} (target >= 1.8)")
    print(
        f"  Ray's overhead per task: median {100 * out['overhead_median']:.2f} %, max {100 * out['overhead_max']:.2f} "
        f"% of the task's time (target < 5 %)"
    )
    return out
