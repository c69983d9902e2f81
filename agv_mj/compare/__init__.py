"""Comparing the engines: cases, per-signal errors, the thesis's claims, reports, Rerun recordings and figures.

The package is also the top-level API's ``agv_mj.compare(case)``: calling it
runs a case (a path, a shipped case's name or a loaded case) on both engines
and returns the ``Result``. (A package and a function cannot share the name
``agv_mj.compare`` otherwise: importing the package would replace the
function.)
"""

import sys as _sys
import types as _types


class _CallablePackage(_types.ModuleType):
    def __call__(self, case):
        """Run ``case`` on both engines: a :class:`agv_mj.compare.run.Result`."""
        from pathlib import Path

        from agv_mj.compare.case import load_case
        from agv_mj.compare.run import compare
        from agv_mj.formats.shipped import resolve

        if isinstance(case, (str, Path)):
            case = load_case(resolve(str(case), "compare"))
        return compare(case)


_sys.modules[__name__].__class__ = _CallablePackage
