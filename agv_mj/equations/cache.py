"""sympy's cache, sized for a derivation before sympy is imported.

sympy sizes each cached function's LRU cache once, when it is first imported
(``SYMPY_CACHE_SIZE``, 1000 entries by default). A derivation expands the
same products many times over (``A`` and ``D`` of Kane's equations,
:mod:`agv_mj.equations.kane`): with 1000 entries they fall out before they
are asked for again, and about half of the products and sums are built anew
(deriving the shipped vehicles: 15 395 constructions, 8 135 with
:data:`CACHE_SIZE`). With it those derivations take about a quarter less
time and print the same expressions; the process holds a few MB more (1.4 MB
deriving the six-wheel AGV, 9 MB over tests/test_equations*.py and
tests/test_docs.py). ``agv-mj equations``, ``agv-mj bench equations`` and the
test suite call :func:`enlarge_sympy_cache` first; a library user sets
``SYMPY_CACHE_SIZE`` before importing sympy.
"""

from __future__ import annotations

import os
import sys

CACHE_SIZE = 20_000  # entries per cached function


def enlarge_sympy_cache() -> bool:
    """Set ``SYMPY_CACHE_SIZE`` to :data:`CACHE_SIZE` where sympy is not imported yet and the variable is not set.

    Returns whether it was set (a value already given, or sympy already imported, is left as it is)."""
    if "sympy" in sys.modules or "SYMPY_CACHE_SIZE" in os.environ:
        return False
    os.environ["SYMPY_CACHE_SIZE"] = str(CACHE_SIZE)
    return True
