"""The symbols of a derivation and the few functions the thesis's laws need beyond sympy's own.

Every symbol is made through :class:`Symbols`, which keeps its LaTeX name
(the thesis's notation: ``x_{a_{1}}``, ``\\gamma``, ``F_{t_{2}}``) apart from
its plain name (``x_a_1``, ``gamma``, ``F_t_2``), so one expression prints
for a code host, a LaTeX document and a JSON reader alike.

The low-speed regularisation (``docs/model.md``) is written with two
functions of their own, so the printed equations read as the thesis's:

* ``sgn_eps(x, eps)``: the regularised ``sign(x)``; compact law: ``sign(x)``
  for ``|x| >= eps``, ``(x/eps)(3 - (x/eps)^2)/2`` below; smooth law:
  ``x / sqrt(x^2 + eps^2)``;
* ``abs_eps(x, eps)``: the regularised ``|x|``; compact: ``|x|`` for
  ``|x| >= eps``, ``(x^2 + eps^2)/(2 eps)`` below; smooth:
  ``sqrt(x^2 + eps^2)``.

:func:`expand_regularised` writes them out (``Piecewise``) for code and
derivatives; :func:`thesis_limit` replaces them by the thesis's unregularised
``sign`` and ``|.|`` (working speeds).
"""

from __future__ import annotations

import sympy as sp


class _Regularised(sp.Function):
    """``f(x, eps)`` of the low-speed laws, printed ``\\operatorname{<operator>}_{eps}(x)``."""

    nargs = 2
    law = "compact"
    operator = ""

    def _latex(self, printer):
        x, eps = self.args
        return r"\operatorname{%s}_{%s}\left(%s\right)" % (self.operator, printer._print(eps), printer._print(x))


class sgn_eps(_Regularised):
    """Regularised sign (compact law); see the module docstring."""

    operator = "sgn"


class sgn_eps_smooth(sgn_eps):
    law = "smooth"


class abs_eps(_Regularised):
    """Regularised absolute value (compact law); see the module docstring."""

    operator = "abs"


class abs_eps_smooth(abs_eps):
    law = "smooth"


def sgn(law: str):
    return sgn_eps if law == "compact" else sgn_eps_smooth


def absf(law: str):
    return abs_eps if law == "compact" else abs_eps_smooth


def _sgn_piecewise(x, eps, smooth: bool):
    if smooth:
        return x / sp.sqrt(x**2 + eps**2)
    z = x / eps
    return sp.Piecewise((sp.sign(x), sp.Abs(x) >= eps), (z * (3 - z**2) / 2, True))


def _abs_piecewise(x, eps, smooth: bool):
    if smooth:
        return sp.sqrt(x**2 + eps**2)
    return sp.Piecewise((sp.Abs(x), sp.Abs(x) >= eps), ((x**2 + eps**2) / (2 * eps), True))


def expand_regularised(expr):
    """``expr`` with every regularised function written out (``Piecewise`` / ``sqrt``)."""
    return expr.replace(
        lambda e: isinstance(e, (sgn_eps, abs_eps)),
        lambda e: (_sgn_piecewise if isinstance(e, sgn_eps) else _abs_piecewise)(*e.args, e.law == "smooth"),
    )


def thesis_limit(expr):
    """``expr`` at working speeds: ``sgn_eps -> sign``, ``abs_eps -> |.|`` (the thesis's laws, no regularisation)."""
    return expr.replace(
        lambda e: isinstance(e, (sgn_eps, abs_eps)),
        lambda e: sp.sign(e.args[0]) if isinstance(e, sgn_eps) else sp.Abs(e.args[0]),
    )


def clip(x, limit):
    """``x`` held within ``[-limit, limit]`` (a servo's torque limit); ``limit = oo`` leaves ``x``."""
    if limit == sp.oo:
        return x
    return sp.Min(sp.Max(x, -limit), limit)


class Symbols:
    """Makes symbols and remembers their LaTeX names (the thesis's notation)."""

    def __init__(self):
        self.latex: dict[sp.Symbol, str] = {}
        self._by_name: dict[str, sp.Symbol] = {}

    def __call__(self, name: str, latex: str | None = None, **assumptions) -> sp.Symbol:
        if name in self._by_name:
            return self._by_name[name]
        s = sp.Symbol(name, real=True, **assumptions)
        self._by_name[name] = s
        self.latex[s] = latex if latex is not None else name
        return s

    def unit(self, base: str, latex_base: str, i: int, **assumptions) -> sp.Symbol:
        """A per-unit symbol: ``x_a_3`` printed ``x_{a_{3}}`` (``latex_base`` holds ``{i}``)."""
        return self(f"{base}_{i}", latex_base.replace("{i}", str(i)), **assumptions)

    def by_name(self, name: str) -> sp.Symbol:
        return self._by_name[name]

    def names(self) -> dict[str, sp.Symbol]:
        return dict(self._by_name)
