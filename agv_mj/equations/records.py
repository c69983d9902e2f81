"""The records of a derivation: equations, steps, and the whole derivation (see :mod:`agv_mj.equations.derive`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from agv_mj.equations.functions import Symbols


@dataclass
class Equation:
    """``lhs = rhs``; ``label``: the thesis's equation number it reproduces; ``code``: evaluated by generated code."""

    lhs: sp.Expr
    rhs: sp.Expr
    label: str = ""
    note: str = ""
    code: bool = True


@dataclass
class Step:
    key: str
    title: str
    equations: list[Equation] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def add(self, lhs, rhs, label="", note="", code=True) -> sp.Expr:
        self.equations.append(Equation(lhs, rhs, label, note, code))
        return lhs


@dataclass
class Derivation:
    """A vehicle's derivation (see module docstring). ``A @ a = B + D`` over :attr:`free` columns of the speeds."""

    name: str
    options: dict
    dof: int
    steps: list[Step]
    sym: Symbols
    states: list[sp.Symbol]  # q in the analytic engine's layout
    speeds: list[sp.Symbol]  # w = (u, v, p, gamma, psi'_j ...)
    accels: list[sp.Symbol]  # w'
    free: list[int]
    steer: list[sp.Expr]  # per unit: the commanded angle symbol (0 where none)
    current: list[sp.Expr]
    voltage: list[sp.Expr]
    loads: list[sp.Symbol]  # F_z per unit
    load_law: list[sp.Expr]  # dynamic loads in terms of the accelerations (empty: loads are given)
    A: sp.Matrix
    B: sp.Matrix
    D: sp.Matrix
    values: dict[sp.Symbol, float]
    tally: dict
    driven: list[int]
    kinematics: list[Equation]  # the state's rates: eq. 4.30 (T) and the unit angles

    def chain(self) -> list[tuple[sp.Symbol, sp.Expr]]:
        """The intermediate variables in evaluation order (what generated code computes)."""
        return [(e.lhs, e.rhs) for s in self.steps for e in s.equations if e.code]

    def static_loads(self) -> list[float]:
        """F_z per unit at rest: the given loads, or with dynamic loads the static part ``F_s`` of the load law."""
        return [self.values[s] if not self.load_law else self.values[self.sym.by_name(f"F_s_{i + 1}")] for i, s in enumerate(self.loads)]

    def eliminated(self, expr, keep=()):
        """``expr`` with every intermediate variable replaced by its definition, except those in ``keep``."""
        keep = set(keep)
        for lhs, rhs in reversed(self.chain()):
            if lhs not in keep:
                expr = expr.xreplace({lhs: rhs})
        return expr

    def defined(self, name: str) -> sp.Expr:
        """The right-hand side that defines the intermediate variable named ``name``."""
        for st in self.steps:
            for e in st.equations:
                if e.lhs.name == name:
                    return e.rhs
        raise KeyError(name)
