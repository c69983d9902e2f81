"""A derivation printed: Markdown (math for a code host), LaTeX (a document that compiles), JSON (expressions for other tools).

JSON grammar: every expression is given twice, ``"expr"`` in sympy's string
form (Python syntax; functions ``sin cos tan atan atan2 sqrt Abs sign Max Min``
and the regularised ``sgn_eps(x, eps)`` and ``abs_eps(x, eps)`` of
:mod:`agv_mj.equations.functions`, ``_smooth`` suffixed under the smooth
law) and ``"srepr"`` (sympy's exact tree, read back by :func:`read_expr`).
"""

from __future__ import annotations

import json

import sympy as sp
from sympy.printing.latex import LatexPrinter

from agv_mj.equations import functions as fn
from agv_mj.equations.derive import Derivation, Step
from agv_mj.formats.options import EQUATION_FORMATS

FORMATS = EQUATION_FORMATS


class _Latex(LatexPrinter):
    """sympy's LaTeX with ``\\arctan`` and ``\\operatorname{atan2}(y, x)`` (sympy prints it ``atan_2``)."""

    def _print_atan2(self, expr):
        y, x = expr.args
        return r"\operatorname{atan2}\left(%s, %s\right)" % (self._print(y), self._print(x))


def tex(d: Derivation, expr) -> str:
    """``expr`` in LaTeX with the derivation's symbol names (the thesis's notation)."""
    return _Latex({"symbol_names": d.sym.latex, "inv_trig_style": "full"}).doprint(expr)


def numeric(d: Derivation, expr, frame: str = "iso"):
    """``expr`` with every parameter replaced by its number (0 and whole numbers exactly), in ``frame``'s sign."""
    from agv_mj.equations.thesis_frame import odd

    sub = {}
    for s, v in d.values.items():
        if s in d.loads and d.load_law:
            continue
        if frame == "thesis" and odd(s):
            v = 0.0 - v
        sub[s] = sp.Integer(int(v)) if float(v).is_integer() and abs(v) < 1e15 else sp.Float(v)
    return sp.sympify(expr).xreplace(sub)


def read_expr(srepr: str):
    """An expression from its JSON ``srepr`` (sympy's tree, with agv-mj's regularised functions)."""
    names = {k: getattr(sp, k) for k in dir(sp) if not k.startswith("_")}
    names.update({k: getattr(fn, k) for k in ("sgn_eps", "sgn_eps_smooth", "abs_eps", "abs_eps_smooth")})
    return eval(srepr, {"__builtins__": {}}, names)  # noqa: S307 - sympy's own srepr grammar, names restricted


def _items(d: Derivation, num: bool, digits: int | None = None, frame: str = "iso"):
    """Each step's equations, then the equations of motion's entries, then the loads and the kinematics.

    ``frame = "thesis"``: every quantity in the thesis's frame (y right, z down), in the same symbols
    (:mod:`agv_mj.equations.thesis_frame`); the numbers of odd parameters change sign with it.
    """
    from agv_mj.equations.thesis_frame import odd, to_thesis

    known: dict = {}  # --numeric: intermediates that came out as numbers are carried into what follows

    def f(e, is_odd=False):
        if frame == "thesis":
            e = to_thesis(d, e, quantity_is_odd=is_odd)
        if not num:
            return e
        e = numeric(d, e, frame).xreplace(known)
        return sp.N(e, digits) if digits else e

    for st in d.steps:
        rows = []
        for e in st.equations:
            rhs = f(e.rhs, odd(e.lhs))
            if num and rhs.is_number and e.code:
                known[e.lhs] = rhs
            rows.append((e.lhs, rhs, e.label, e.note))
        yield st, rows
    names = [w.name for w in d.speeds]
    acc0 = {a: 0 for a in d.accels}
    rows = []
    for r in d.free:
        is_odd = odd(d.speeds[r])
        lhs = f(sp.Add(*[d.A[r, c] * d.accels[c] for c in d.free]), is_odd)
        rows.append((lhs, f((d.B[r] + d.D[r]).xreplace(acc0), is_odd), "4.28", f"equation of {names[r]}"))
    yield Step("7", f"Equations of motion A a_Q = B + D in the {len(d.free)} free accelerations (eq. 4.28-4.29)"), rows
    if d.load_law:
        yield Step("C", "Dynamic normal loads (app. C)"), [(z, f(e), "C.x", "") for z, e in zip(d.loads, d.load_law)]
    yield Step("8", "Kinematics (eq. 4.30)"), [(e.lhs, f(e.rhs, odd(e.lhs)), e.label, "") for e in d.kinematics]


def _tally_lines(d: Derivation) -> list[str]:
    t = d.tally
    out = [
        "| quantity | value |",
        "| --- | --- |",
        f"| units n = n_d + n_s + n_ds + n_c | {t['n']} = {t['n_d']} + {t['n_s']} + {t['n_ds']} + {t['n_c']} |",
        f"| N_var = n_d + n_s + 2 n_ds | {t['N_var']} |",
        f"| DOF | {t['dof']} |",
        f"| N_R = (n_d + n_ds) - DOF | {t['N_R']} (signed {t['N_R_signed']}) |",
        f"| ODE order (body) | {t['ode_order']} |",
        f"| state dimension | {len(d.states)} |",
        "",
        "| step | variables created | equations | eliminated |",
        "| --- | --- | --- | --- |",
    ]
    out += [f"| {s['step']} | {s['created']} | {s['equations']} | {s.get('eliminated', '')} |" for s in t["steps"]]
    return out


def _counts_line(d: Derivation) -> str:
    t = d.tally
    return (
        f"n = {t['n']} units (n_d {t['n_d']}, n_s {t['n_s']}, n_ds {t['n_ds']}, n_c {t['n_c']}); N_var = {t['N_var']}; DOF {t['dof']}; "
        f"N_R = {t['N_R']}; ODE order {t['ode_order']}; state dimension {len(d.states)}."
    )


def _readings(d: Derivation) -> str:
    o = d.options
    return (
        f"dof = {d.dof}; unit masses {o['unit_masses']}; steering {o['steering']}; Type B {o['type_b']}; "
        f"regularisation {o['regularisation']} (v_eps = {o['v_eps_mps']} m/s, omega_eps = {o['omega_eps_radps']} rad/s)"
    )


FRAMES = {
    "iso": "ISO 8855 (x forward, y left, z up)",
    "thesis": "the thesis's (x forward, y right, z down; angles clockwise seen from above)",
}


def markdown(d: Derivation, *, num: bool = False, frame: str = "iso") -> str:
    """Markdown with ``$$`` math blocks (GitHub, GitLab and most renderers)."""
    L = lambda e: tex(d, e)  # noqa: E731
    out = [f"# Equations of motion: {d.name}", "", f"Frame {FRAMES[frame]}. Readings: {_readings(d)}.", ""]
    out += ["## Table 4.2 for this vehicle", "", *_tally_lines(d), ""]
    for st, eqs in _items(d, num, 6, frame):
        out += [f"## Step {st.key}: {st.title}", ""]
        out += [f"- {n}" for n in st.notes]
        if st.notes:
            out.append("")
        for lhs, rhs, label, note in eqs:
            tag = f" \\qquad \\text{{({label})}}" if label else ""
            out += ["$$", f"{L(lhs)} = {L(rhs)}{tag}", "$$", ""]
            if note:
                out += [f"*{note}*", ""]
    return "\n".join(out)


_TEXT_ESCAPES = {
    "\\": r"\textbackslash{}",
    "_": r"\_",
    "&": r"\&",
    "%": r"\%",
    "#": r"\#",
    "$": r"\$",
    "^": r"\^{}",
    "~": r"\~{}",
    "{": r"\{",
    "}": r"\}",
}


def esc(text: str) -> str:
    """Plain text safe in LaTeX's text mode."""
    return "".join(_TEXT_ESCAPES.get(c, c) for c in text)


def latex(d: Derivation, *, num: bool = False, frame: str = "iso") -> str:
    """A LaTeX document (amsmath only)."""
    L = lambda e: tex(d, e)  # noqa: E731
    out = [
        r"\documentclass[a4paper]{article}",
        r"\usepackage{amsmath}",
        r"\usepackage[margin=1.5cm,landscape]{geometry}",
        r"\allowdisplaybreaks",
        rf"\title{{Equations of motion: {esc(d.name)}}}",
        r"\date{}",
        r"\begin{document}",
        r"\maketitle",
        esc(f"Frame {FRAMES[frame]}. Readings: {_readings(d)}."),
        "",
        r"\section*{Table 4.2 for this vehicle}",
        esc(_counts_line(d)),
        "",
        r"\begin{tabular}{llll}",
        r"step & variables created & equations & eliminated \\",
    ]
    for s in d.tally["steps"]:
        out.append(" & ".join(esc(str(x)) for x in (s["step"], s["created"], s["equations"], s.get("eliminated", ""))) + r" \\")
    out.append(r"\end{tabular}")
    for st, eqs in _items(d, num, 6, frame):
        out.append(rf"\section*{{Step {esc(st.key)}: {esc(st.title)}}}")
        out += [esc(n) + "\n" for n in st.notes]
        for lhs, rhs, label, _note in eqs:
            tag = rf"\tag{{{label}}}" if label else r"\notag"
            out += [
                r"\begin{equation*}" if not label else r"\begin{equation}",
                f"{L(lhs)} = {L(rhs)} {tag}",
                r"\end{equation*}" if not label else r"\end{equation}",
            ]
    out.append(r"\end{document}")
    return "\n".join(out) + "\n"


def as_json(d: Derivation, *, num: bool = False, frame: str = "iso") -> str:
    """The derivation as JSON (see the module docstring for the expression grammar)."""

    def ex(e):
        return {"expr": str(e), "srepr": sp.srepr(e), "latex": tex(d, e)}

    steps = []
    for st, eqs in _items(d, num, None, frame):
        steps.append(
            {
                "step": st.key,
                "title": st.title,
                "notes": st.notes,
                "equations": [{"label": lab, "note": note, "lhs": ex(lhs), "rhs": ex(rhs)} for lhs, rhs, lab, note in eqs],
            }
        )
    from agv_mj.equations.thesis_frame import odd, to_thesis

    k = len(d.speeds)
    sign = [-1 if frame == "thesis" and odd(w) else 1 for w in d.speeds]

    def f(e, s=1):
        e = s * to_thesis(d, e) if frame == "thesis" else e
        return numeric(d, e, frame) if num else e

    acc0 = {a: 0 for a in d.accels}
    doc = {
        "vehicle": d.name,
        "frame": FRAMES[frame],
        "options": d.options,
        "dof": d.dof,
        "tally": d.tally,
        "states": [s.name for s in d.states],
        "speeds": [s.name for s in d.speeds],
        "accelerations": [s.name for s in d.accels],
        "free": d.free,
        "symbols": {s.name: {"latex": tex, "value": d.values.get(s)} for s, tex in d.sym.latex.items()},
        "steps": steps,
        "A": [[ex(f(d.A[r, c], sign[r] * sign[c])) for c in range(k)] for r in range(k)],
        "B_plus_D": [ex(f((d.B[r] + d.D[r]).xreplace(acc0), sign[r])) for r in range(k)],
    }
    return json.dumps(doc, indent=1, allow_nan=False, default=lambda x: None) + "\n"


def render(d: Derivation, fmt: str, *, num: bool = False, frame: str = "iso") -> str:
    """``d`` in one of :data:`FORMATS` (``python``: the generated module, parameters as numbers in its ``PARAMS``)."""
    if fmt == "python":
        from agv_mj.equations.generate import python_source

        return python_source(d)
    return {"markdown": markdown, "latex": latex, "json": as_json}[fmt](d, num=num, frame=frame)
