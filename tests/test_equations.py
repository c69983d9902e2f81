"""The symbolic derivation (agv_mj.equations): a third right-hand side, exact Jacobians, and its printed forms.

Known answers from outside the derivation: the numpy reference and the
compiled engine (independent implementations of the same model: the
generated code is printed from expressions Kane's method builds from the
bodies' positions, not from ``mass_matrix``), the closed-form linear
single-track model (Rajamani, Vehicle Dynamics and Control, 2nd ed. 2012,
sec. 2.3, generalised to n axles, as tests/test_control.py), central
differences, a LaTeX parser (pylatexenc) and sympy's own tree (srepr).
"""

from __future__ import annotations

import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sp = pytest.importorskip("sympy")

from agv_mj.analytic import point  # noqa: E402
from agv_mj.analytic.model import IR, IU, IV, Model  # noqa: E402
from agv_mj.cli import main  # noqa: E402
from agv_mj.compare.case import load_case  # noqa: E402
from agv_mj.control.linear import cruise_point, linearise  # noqa: E402
from agv_mj.equations.generate import GeneratedModel  # noqa: E402
from agv_mj.equations.linear import Linearisation  # noqa: E402
from agv_mj.equations.render import as_json, latex, markdown, read_expr  # noqa: E402
from agv_mj.formats.options import AnalyticOptions, ModelOptions  # noqa: E402
from agv_mj.vehicle.load import load_spec, parse_spec  # noqa: E402
from agv_mj.vehicle.prepared import prepare  # noqa: E402
from helpers import caster, derived, driving, shipped_vehicle, single_track_closed_form, steered, vehicle  # noqa: E402

ROOT = Path(__file__).parent.parent
MODELS = ROOT / "models"
SHIPPED = sorted(p.stem for p in MODELS.glob("*.toml"))
pytestmark = pytest.mark.xdist_group("equations")  # one worker: the derivations (helpers.derived) once per process


def _spec(name):
    return load_spec(MODELS / f"{name}.toml")


def _free_casters(spec):
    return spec.with_units([replace(u, caster=replace(u.caster, swivel="free")) if u.kind == "caster" else u for u in spec.units])


def _type_b(**steering):
    b = {"type": "B", "offset_m": 0.02, "column_length_m": 0.1, "inclination_rad": 0.15}
    units = [steered("f", 0.5, 0.0, steering=b), driving("l", -0.2, 0.25), driving("r", -0.2, -0.25)]
    return parse_spec(vehicle(units))


def _scenarios():
    """(id, prepared vehicle): every shipped model as shipped, then every reading agv-mj offers."""
    out = [(name, shipped_vehicle(name)) for name in SHIPPED]
    c3 = _spec("concic3")
    shares = {"rear": 0.4507, "front": 0.5493, "left_caster": 0.0, "right_caster": 0.0}
    c3_dyn = replace(c3, load=replace(c3.load, model="dynamic", shares=shares))
    out += [
        ("concic3-lumped-servo-smooth", prepare(c3, ModelOptions(unit_masses="lumped", steering="servo", regularisation="smooth"))),
        ("concic3-free-casters-dynamic-loads", prepare(_free_casters(c3_dyn))),
        ("concic2-lumped", prepare(_spec("concic2"), ModelOptions(unit_masses="lumped"))),
        ("four_ds-servo", prepare(_spec("four_ds"), ModelOptions(steering="servo"))),
        ("six-wheel-roll-4dof", load_case(ROOT / "compare" / "six_wheel_roll.toml").vehicle),
        ("type-b-planar-servo", prepare(_type_b(), ModelOptions(steering="servo"))),
        ("type-b-exact", prepare(_type_b(), ModelOptions(type_b="exact"))),
        (
            "caster-trail-coulomb",
            prepare(parse_spec(vehicle([driving("l", 0, 0.25), driving("r", 0, -0.25), caster("c", 0.4, 0, trail=0.04)]))),
        ),
    ]
    return out


SCENARIOS = _scenarios()


def _states(model: Model, rng, B=40):
    """Random states: rest, forward and reversing, fast yaw, caster angles and rates all round, large steering."""
    q = model.initial_state(B)
    q[:, 2] = rng.uniform(-np.pi, np.pi, B)
    q[:, IU] = rng.uniform(-2.0, 2.0, B)
    q[:, IR] = rng.uniform(-1.5, 1.5, B)
    if model.spec.dof >= 3:
        q[:, IV] = rng.uniform(-0.4, 0.4, B)
    if model.spec.dof == 4:
        q[:, 3] = rng.uniform(-0.05, 0.05, B)
        q[:, 6] = rng.uniform(-0.3, 0.3, B)
    k = model.nsw
    q[:, 8 : 8 + k] = rng.uniform(-np.pi, np.pi, (B, k))
    q[:, 8 + k :] = rng.uniform(-3, 3, (B, k))
    q[:2] = model.initial_state(2)  # at rest, ...
    q[2, IU] = 0.01  # ... creeping below v_eps (the regularised laws' blends)
    steer = rng.uniform(-1.4, 1.4, (B, model.n)) * model.is_steered
    steer[:2] = 0.0
    current = rng.uniform(-6, 6, (B, model.n)) * model.is_driven
    return q, steer, current


def _rel(a, b):
    """Largest error of each component of dq/dt relative to that component's magnitude over the batch (norm-wise relative)."""
    scale = np.maximum(np.abs(b).max(axis=0), 1e-300)
    return float(np.max(np.abs(a - b).max(axis=0) / scale))


@pytest.mark.parametrize("name,vehicle_", SCENARIOS, ids=[s[0] for s in SCENARIOS])
def test_generated_rhs_equals_the_numpy_reference_and_the_compiled_engine(name, vehicle_):
    model = Model(vehicle_)
    gen = GeneratedModel(derived(name if name in SHIPPED else vehicle_))  # (a shipped one: as docs/equations.md derives it)
    q, steer, current = _states(model, np.random.default_rng(7))
    ref = model.rhs(q, steer, current)
    got = gen.rhs(q, steer, current)
    assert _rel(got, ref) < 1e-12
    cm = model.compiled
    c = np.array([point.rhs(cm, q[b], steer[b], current[b]) for b in range(q.shape[0])])
    assert _rel(got, c) < 1e-12


def test_the_inertia_forces_factor_terms_is_sympys():
    """agv_mj.equations.kane.factor_terms (sympy's own skipped where it has nothing to pull out) gives sympy.factor_terms's
    expression, the same tree: on every entry of A and D of a derivation, expanded again, and on sums it must hand to sympy."""
    from agv_mj.equations.kane import factor_terms

    x, y, z, w = sp.symbols("x y z w", real=True)
    d = derived("concic3")
    entries = [sp.expand(e) for e in [*d.A, *d.D]]
    crafted = [
        x * y + x * z,  # a common factor
        -x - y,  # a common sign
        2 * x + 4 * y,  # a common integer
        x / 2 + 3 * y / 2,  # rational coefficients
        x * sp.sqrt(2 * y**2 + 2 * z**2) + w,  # a sum inside a power, with its own common factor
        sp.sin(x * y + x * z) * w + z,  # a sum inside a function
        sp.sqrt(x) * y + z,  # a power that is not an integer, nothing common
        x / y + z,  # a power below 0, nothing common
        x**2 * y + x * z,  # a base common at different powers
        x / y + z / y,  # a common denominator
        x * y - z + 3,  # nothing to pull out
    ]
    changed = 0
    for e in entries + crafted:
        want = sp.factor_terms(e)
        assert sp.srepr(factor_terms(e)) == sp.srepr(want), e
        changed += want != e
    assert changed >= 8  # (the entries and cases where sympy's changes the expression are among them)


def test_sympys_cache_is_enlarged_before_its_import_unless_given(monkeypatch):
    """agv_mj.equations.cache: the variable sympy sizes its caches by, set only while sympy is not imported and not given."""
    import os
    import sys

    import sympy.core.cache

    from agv_mj.equations.cache import CACHE_SIZE, enlarge_sympy_cache

    # This process: tests/conftest.py set it before any test module imported sympy, and sympy read it.
    assert sympy.core.cache.SYMPY_CACHE_SIZE == int(os.environ["SYMPY_CACHE_SIZE"])
    assert enlarge_sympy_cache() is False  # sympy is imported: too late, nothing is changed
    monkeypatch.delitem(sys.modules, "sympy")  # (as before sympy's import; restored after the test)
    monkeypatch.setenv("SYMPY_CACHE_SIZE", "500")
    assert enlarge_sympy_cache() is False and os.environ["SYMPY_CACHE_SIZE"] == "500"  # the user's value is kept
    monkeypatch.delenv("SYMPY_CACHE_SIZE")
    assert enlarge_sympy_cache() is True and os.environ["SYMPY_CACHE_SIZE"] == str(CACHE_SIZE)


def test_generated_rhs_with_voltage_driven_motors():
    """CONCIC-2 (k_e given): one motor on a voltage, the other on its current (NaN voltage), as the engines take them."""
    model, gen = Model(shipped_vehicle("concic2")), GeneratedModel(derived("concic2"))
    q, steer, current = _states(model, np.random.default_rng(3))
    volt = np.full(current.shape, np.nan)
    volt[:, 0] = np.random.default_rng(4).uniform(-24, 24, q.shape[0])
    ref = model.rhs(q, steer, current, volt)
    assert _rel(gen.rhs(q, steer, current, volt), ref) < 1e-12
    assert _rel(gen.rhs(q, steer, current), ref) > 1e-6  # the voltage is not ignored


def test_a_wrong_parameter_is_seen():
    """The twin test can fail: one unit's cornering stiffness off by 1 % is far beyond 1e-12."""
    model, gen = Model(shipped_vehicle("concic3")), GeneratedModel(derived("concic3"))
    q, steer, current = _states(model, np.random.default_rng(1))
    gen.params["C_alpha_1"] *= 1.01
    assert _rel(gen.rhs(q, steer, current), model.rhs(q, steer, current)) > 1e-6


def _rk4(f, q, dt, steps):
    for _ in range(steps):
        k1 = f(q)
        k2 = f(q + 0.5 * dt * k1)
        k3 = f(q + 0.5 * dt * k2)
        k4 = f(q + dt * k3)
        q = q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return q


@pytest.mark.parametrize("name", ["concic3", "concic2"])
def test_a_whole_run_of_the_generated_model_equals_the_engine(name):
    """0.15 s from rest at constant inputs (RK4 at the engine's fixed step): the generated model integrated here, the engine's run."""
    import agv_mj
    from agv_mj.formats.signals import Schedule, Signal

    v = shipped_vehicle(name)
    model, gen = Model(v), GeneratedModel(derived(name))
    cur = {u.name: Signal.constant(3.0 if i % 2 else 2.0) for i, u in enumerate(v.spec.units) if u.driven}
    st = {u.name: Signal.constant(0.05 * (1 if i else -1)) for i, u in enumerate(v.spec.units) if u.steered}
    sched = Schedule(current_A=cur, steer_rad=st)
    dt = 5e-4
    trace = agv_mj.simulate(
        v, sched, engine="analytic", analytic=AnalyticOptions(method="rk4", dt_s=dt), duration_s=0.15, output_dt_s=0.075
    )
    steer = np.array([[0.05 * (1 if i else -1) if u.steered else 0.0 for i, u in enumerate(v.spec.units)]])
    current = np.array([[(3.0 if i % 2 else 2.0) if u.driven else 0.0 for i, u in enumerate(v.spec.units)]])
    q = _rk4(lambda x: gen.rhs(x, steer, current), model.initial_state(1), dt, 300)[0]
    final = {"X_m": q[0], "Y_m": q[1], "u_mps": q[IU], "r_radps": q[IR]}
    for col, val in final.items():
        want = float(trace[col][-1])
        assert abs(val - want) <= 1e-10 * max(abs(want), 1e-3), (col, val, want)


# ---------------------------------------------------------------- Jacobians


def test_symbolic_jacobian_against_the_single_track_closed_form():
    """Straight running at U on the four driving-steering vehicle: the v and r rows (see tests/test_control.py)."""
    spec = _spec("four_ds")
    model = Model(spec)
    U = 0.5
    q, steer, current = cruise_point(model, U)
    A, B = Linearisation(derived("four_ds")).at(q, steer, current)
    expect, cA, Am, _, _ = single_track_closed_form(spec, model.arr, U)  # the reference's mass matrix (as tests/test_control.py)
    got = A[np.ix_([IV, IR], [IV, IR])]
    np.testing.assert_allclose(got, expect, rtol=1e-12, atol=1e-12 * np.abs(expect).max())
    np.testing.assert_allclose(B[IU], np.full(4, cA / Am[0, 0]), rtol=1e-12)


JACOBIAN_CASES = {
    "turtlebot3_burger": lambda: shipped_vehicle("turtlebot3_burger"),
    "concic3-free-casters-dynamic-loads": lambda: dict(SCENARIOS)["concic3-free-casters-dynamic-loads"],
}


@pytest.mark.parametrize("name", sorted(JACOBIAN_CASES))
def test_symbolic_jacobian_against_central_differences(name):
    """At a turning, slipping state: agreement to the differences' own error (O(h^2), h = 1e-6); the input Jacobian exactly.

    The CONCIC-3 variant has free casters (A depends on their angles) and dynamic loads (the fixed-point pass is differentiated).
    """
    v = JACOBIAN_CASES[name]()
    spec = v.spec
    model = Model(v)
    q, steer, current = cruise_point(model, 0.6)
    q = q.copy()
    q[2], q[IR] = 0.4, 0.3
    if spec.dof >= 3:
        q[IV] = 0.02
    q[8 : 8 + model.nsw] += 0.2
    steer = steer + 0.1 * model.is_steered
    A, B = Linearisation(derived(v)).at(q, steer, current)
    A_fd, B_fd = linearise(model, q, steer, current)
    reach = [j for j in range(len(q)) if not (spec.dof < 3 and j == IV) and not (spec.dof < 4 and j in (3, 6))]
    sc = np.abs(A_fd).max()
    assert np.abs(A - A_fd)[np.ix_(reach, reach)].max() < 1e-8 * sc
    np.testing.assert_allclose(B, B_fd, rtol=1e-10, atol=1e-12 * np.abs(B_fd).max())


# ------------------------------------------------------------ printed forms

ALLOWED_MACROS = set(
    "documentclass usepackage title date begin end maketitle section tag notag allowdisplaybreaks frac left right sqrt cos sin tan "
    "operatorname qquad text textbackslash arctan alpha beta gamma delta zeta varphi theta lambda omega varepsilon tau Delta "
    "Sigma dot ddot sum cdot infty pi min max".split()
)


def _check_latex(text: str):
    from pylatexenc.latexwalker import LatexEnvironmentNode, LatexMacroNode, LatexWalker

    nodes, _, _ = LatexWalker(text, tolerant_parsing=False).get_latex_nodes()
    macros = set()

    def walk(ns):
        for nd in ns or []:
            if isinstance(nd, LatexMacroNode):
                macros.add(nd.macroname)
            for attr in ("nodelist",):
                walk(getattr(nd, attr, None))
            if getattr(nd, "nodeargd", None) is not None:
                walk([a for a in nd.nodeargd.argnlist if a is not None])
            if isinstance(nd, LatexEnvironmentNode):
                walk(nd.nodelist)

    walk(nodes)
    macros -= {"\\", ",", "_", "&", "%", "#", "{", "}"}
    assert macros <= ALLOWED_MACROS, sorted(macros - ALLOWED_MACROS)
    assert text.count(r"\left") == text.count(r"\right")
    assert text.count(r"\begin{") == text.count(r"\end{")


def test_latex_document_parses_with_known_macros_only(tmp_path):
    pytest.importorskip("pylatexenc")
    out = tmp_path / "c3.tex"
    assert main(["equations", "concic3", "--format", "latex", "-o", str(out)]) == 0
    text = out.read_text()
    _check_latex(text)
    assert r"\begin{document}" in text and text.rstrip().endswith(r"\end{document}")
    _check_latex(latex(derived("six_wheel_agv"), num=True))


def test_markdown_math_blocks_parse():
    pytest.importorskip("pylatexenc")
    md = markdown(derived("concic2"))
    blocks = re.findall(r"\$\$\n(.*?)\n\$\$", md, flags=re.S)
    assert len(blocks) > 50
    for b in blocks:
        _check_latex(b)


def test_json_expressions_read_back_to_the_derivation(tmp_path):
    d = derived("concic3")
    doc = json.loads(as_json(d))
    eqs = [e for st in doc["steps"] for e in st["equations"]]
    rhs = [e.rhs for st in d.steps for e in st.equations]
    assert [read_expr(e["rhs"]["srepr"]) for e in eqs[: len(rhs)]] == rhs
    A = sp.Matrix([[read_expr(c["srepr"]) for c in row] for row in doc["A"]])
    assert A == d.A
    assert doc["tally"]["N_var"] == 4 and doc["tally"]["ode_order"] == 6  # "a sixth order system" (ch. 5.2)


def test_numeric_form_has_the_vehicles_numbers(capsys):
    assert main(["equations", "concic3", "--numeric"]) == 0
    out = capsys.readouterr().out
    assert "x_{b_{1}} = -0.39" in out and "C_{\\alpha_{1}}" not in out.split("## Step 3")[1].split("## Step 4")[0]


def test_python_format_is_the_generated_model(tmp_path):
    out = tmp_path / "c2.py"
    assert main(["equations", "concic2", "--format", "python", "-o", str(out)]) == 0
    ns: dict = {}
    exec(compile(out.read_text(), str(out), "exec"), ns)
    gen = GeneratedModel(derived("concic2"))
    assert ns["PARAMS"] == gen.params


def test_bad_output_suffix_is_one_line_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "x.pdf"
    assert main(["equations", "concic3", "--format", "latex", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ".tex" in err[0]
    assert not out.exists()


def test_the_api_derives_a_shipped_vehicle_by_name():
    import agv_mj

    d = agv_mj.derive_equations("concic2", model=ModelOptions(unit_masses="lumped"))
    assert d.name == "CONCIC-2" and d.options["unit_masses"] == "lumped" and d.free == [0, 3, 4, 5]


def test_the_thesis_frame_prints_the_thesis_geometry_and_its_yaw_moment(capsys):
    """CONCIC-3 in the thesis's frame: Table D.1's y_a3 = -0.26 (the left caster, y to the right), and Sum N as eq. 5.1.18 sums it,
    -X_i y_i + Y_i x_i with x_1 = -0.39, x_2 = 0.32, y_3 = -0.26, y_4 = 0.26."""
    assert main(["equations", "concic3", "--frame", "thesis", "--numeric"]) == 0
    out = capsys.readouterr().out
    assert "y_{b_{3}} = -0.26" in out and "y_{b_{4}} = 0.26" in out
    line = next(ln for ln in out.splitlines() if ln.startswith(r"\Sigma_{N} ="))
    assert line.startswith(r"\Sigma_{N} = 0.26 X_{3} - 0.26 X_{4} - 0.39 Y_{1} + 0.32 Y_{2}")
    assert main(["equations", "concic3", "--frame", "thesis", "--format", "python"]) == 2
    assert "--frame" in capsys.readouterr().err
