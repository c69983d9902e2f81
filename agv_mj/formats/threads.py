"""How many threads agv-mj's own pools use: ``AGV_MJ_THREADS``, else the cores this process may run on.

compare's MuJoCo runs (``agv_mj/compare/run.py``) and the compiled engine's
batches (``agv_mj/analytic/run.py``) go on threads, one per core by default.
Where several such processes share the cores (pytest-xdist's workers, a
batch scheduler's jobs, a sweep's local workers each running compare), one
process's threads only crowd the others': ``AGV_MJ_THREADS=1`` runs each
process's work one after another. The results are the same either way (each
run is independent and deterministic).
"""

from __future__ import annotations

import os

from agv_mj.errors import Problem, SpecError

ENV = "AGV_MJ_THREADS"


def cores() -> int:
    """The cores this process may run on (its CPU affinity; all the machine's where the platform cannot tell)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not on Linux
        return os.cpu_count() or 1


def threads() -> int:
    """``AGV_MJ_THREADS`` (a whole number >= 1) where it is set, else :func:`cores`; a bad value is one line (exit 2)."""
    text = os.environ.get(ENV)
    if text is None or text.strip() == "":
        return cores()
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise SpecError(
            [Problem("environment", ENV, text, "a whole number of threads, at least 1", hint=f"unset it for {cores()}, the cores here")]
        )
    return n
