"""Generated blocks of ``docs/equations.md``: the errata table and every shipped vehicle's tally and totals."""

from __future__ import annotations

from functools import cache

import sympy as sp

from agv_mj.equations.errata import ERRATA
from agv_mj.formats import shipped


def errata() -> str:
    rows = ["| equations | printed | used | why |", "| --- | --- | --- | --- |"]
    cell = lambda t: t.replace("|", "\\|")  # noqa: E731 - a pipe inside a table cell, code span or not, ends the cell on a code host
    rows += [f"| {e.equations} | `{cell(e.printed)}` | `{cell(e.corrected)}` | {cell(e.why)} |" for e in ERRATA]
    return "\n".join(rows) + "\n"


@cache
def shipped_derivations() -> tuple:
    """``(stem, derivation)`` of every shipped vehicle as shipped, derived once per process (the tables below; the tests read them
    too)."""
    from agv_mj.equations.derive import derive
    from agv_mj.vehicle.load import load_spec

    return tuple((p.stem, derive(load_spec(p))) for p in shipped.files("models"))


def tallies() -> str:
    """Table 4.2's counts for every shipped vehicle (as shipped: its DOF, loads and readings)."""
    rows = [
        "| vehicle | n | n_d, n_s, n_ds, n_c | N_var | DOF | N_R | ODE order | state | free accelerations |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for stem, d in shipped_derivations():
        t = d.tally
        rows.append(
            f"| `{stem}` | {t['n']} | {t['n_d']}, {t['n_s']}, {t['n_ds']}, {t['n_c']} | {t['N_var']} | {t['dof']} | {t['N_R']} | "
            f"{t['ode_order']} | {len(d.states)} | {len(d.free)} |"
        )
    return "\n".join(rows) + "\n"


def totals() -> str:
    """Sum X, Sum Y and Sum N of every shipped vehicle in its units' force components, with its geometry (eqs. 4.23-4.26)."""
    from agv_mj.equations.render import numeric, tex

    out = []
    for stem, d in shipped_derivations():
        out += [f"**`{stem}`** ({d.name})", ""]
        for name in ("Sum_X", "Sum_Y", "Sum_N"):
            s = d.sym.by_name(name)
            keep = {x for x, _ in d.chain() if x.name.split("_")[0] in ("X", "Y")}
            e = numeric(d, d.eliminated(d.defined(name), keep=keep))
            e = sp.collect(sp.expand(e), sorted(keep, key=lambda x: x.name))
            out += ["$$", f"{d.sym.latex[s]} = {tex(d, e)}", "$$", ""]
    return "\n".join(out)
