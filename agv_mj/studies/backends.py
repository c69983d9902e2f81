"""Where a sweep's tasks run: local threads (default, no Ray) or a Ray cluster (the ``ray`` extra).

Both take the pending tasks, run :func:`agv_mj.studies.sweep.timed_task` on
each, and hand every finished task's rows to ``done(task, rows, compute_s, wall_s)``
as they come (``seconds``: the task's compute time and its wall time seen
by the driver). Ray: with no address a local Ray starts on the loopback
interface with ``workers`` CPUs (no dashboard); with an address it joins
that cluster. A task whose worker dies is retried (``max_retries``); the
rows of a retried task are the same rows.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ThreadPoolExecutor, as_completed

from agv_mj.errors import EngineError
from agv_mj.studies.sweep import timed_task

RAY_RETRIES = 3


def run_local(path: str, sha: str, tasks: dict, engines, workers: int, done, task_fn=timed_task) -> None:
    """Tasks on ``workers`` threads (MuJoCo's rollout and the compiled engine release the GIL)."""
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        futures = {pool.submit(task_fn, path, sha, a, b, engines): (t, time.perf_counter()) for t, (a, b) in tasks.items()}
        for f in as_completed(futures):
            rows, secs = f.result()
            t, _ = futures[f]
            done(t, rows, secs, secs)


# Ray resolves "127.0.0.1" to the machine's outward address unless its local-only mode is on
# (ray._private.services.get_node_ip_address): this switch, inherited by its processes, keeps a
# local cluster on the loopback interface.
LOCAL_ONLY_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def ray_init(address: str | None, workers: int, temp_dir: str | None = None):
    if not address:
        os.environ[LOCAL_ONLY_ENV] = "0"
    try:
        import ray
        from ray._private import ray_constants
    except ImportError:
        raise EngineError("--backend ray needs Ray: pip install 'agv-mj[ray]'") from None
    if ray.is_initialized():
        return ray
    kw = dict(include_dashboard=False, log_to_driver=False, configure_logging=False)
    if address:
        ray.init(address=address, **kw)
    else:
        ray_constants.ENABLE_RAY_CLUSTER = False  # where ray was imported before the switch was set
        ray.init(num_cpus=workers, _node_ip_address="127.0.0.1", _temp_dir=temp_dir, **kw)
    return ray


def run_ray(
    path: str,
    sha: str,
    tasks: dict,
    engines,
    workers: int,
    done,
    address: str | None = None,
    task_fn=timed_task,
    max_in_flight: int | None = None,
) -> None:
    """Tasks as Ray remote calls, at most ``max_in_flight`` at once (default: all); rows handed over as they finish."""
    ray = ray_init(address, workers)
    remote = ray.remote(num_cpus=1, max_retries=RAY_RETRIES, retry_exceptions=False)(task_fn)
    pending = list(tasks.items())
    in_flight: dict = {}
    limit = max_in_flight or len(pending) or 1
    while pending or in_flight:
        while pending and len(in_flight) < limit:
            t, (a, b) = pending.pop(0)
            in_flight[remote.remote(path, sha, a, b, engines)] = (t, time.perf_counter())
        ready, _ = ray.wait(list(in_flight), num_returns=1)
        for ref in ready:
            t, t0 = in_flight.pop(ref)
            rows, secs = ray.get(ref)
            done(t, rows, secs, time.perf_counter() - t0)
