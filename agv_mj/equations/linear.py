"""Exact linearisation of a derived model: ``dq' = A dq + B dI`` from symbolic derivatives.

With ``A_m a = b`` (the derivation's ``A`` and ``B + D``) over the free
accelerations, ``da/dz = A_m^-1 (db/dz - (dA_m/dz) a)`` for every state or
current ``z``; with dynamic loads the one fixed-point pass is differentiated
as it is computed (first accelerations at the static loads, loads from them,
accelerations again). Derivatives of ``max(F, 0)``, ``sign`` and the
regularised laws are taken branch by branch (their kinks are where the model
itself is not differentiable). The state rows of the kinematics are exact too.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from agv_mj.equations.derive import Derivation
from agv_mj.equations.functions import expand_regularised


def _no_delta(e):
    # sign'(x) is 0 away from x = 0, where the law itself has its kink.
    return e.replace(sp.DiracDelta, lambda *a: sp.Integer(0)) if isinstance(e, sp.Basic) else e


def _lamb(args, expr, assignments=None):
    """``lambdify`` with numpy; ``assignments``: ``(symbol, expression)`` lines computed first, in order."""
    if isinstance(expr, list):
        expr = [_no_delta(e) for e in expr]
    else:
        expr = _no_delta(expr)
    if assignments is None:
        return sp.lambdify(args, expr, modules="numpy", cse=True)
    lines = [(s_, _no_delta(e)) for s_, e in assignments]
    return sp.lambdify(args, expr, modules="numpy", cse=lambda exprs: (lines, exprs))


def _total(e, z, grad):
    """``de/dz`` with ``e`` in the intermediate variables: ``de/dz + sum de/dt dt/dz``."""
    out = sp.diff(e, z)
    for t in e.free_symbols & grad.keys():
        g = grad[t].get(z, 0)
        if g != 0:
            out += sp.diff(e, t) * g
    return out


def _chain_gradients(d: Derivation, Z):
    """The intermediate variables' definitions and, after each, its nonzero derivatives by every ``z`` in ``Z`` as new symbols."""
    repl, grad = [], {}
    for s_, rhs in d.chain():
        rhs = _no_delta(expand_regularised(rhs))
        repl.append((s_, rhs))
        grad[s_] = {}
        for z in Z:
            g = _no_delta(_total(rhs, z, grad))
            if g != 0:
                gs = sp.Symbol(f"d_{s_.name}__{z.name}", real=True)
                repl.append((gs, g))
                grad[s_][z] = gs
    return repl, grad


class Linearisation:
    """Compiled derivatives of a derivation (built once; :meth:`at` evaluates them at a point)."""

    def __init__(self, d: Derivation):
        self.d = d
        n, k = len(d.loads), len(d.speeds)
        self.n, self.k = n, k
        params = [s for s in d.values if s not in set(d.loads)]
        inputs = [s for s in d.steer if isinstance(s, sp.Symbol) and s not in d.states]
        cur = [d.current[i] for i in d.driven]
        fz = list(d.loads)
        self.z = list(d.states) + cur  # what is differentiated for
        self.args = [*d.states, *inputs, *cur, *fz, *params]
        acc0 = {a: 0 for a in d.accels}
        # Forward-mode chain rule through the intermediate variables (each one's gradient in its own symbols:
        # the expressions stay the size of one step's equation, not of the whole model written out).
        Z = self.z + fz
        repl, grad = _chain_gradients(d, Z)
        Am = d.A.applyfunc(expand_regularised)
        bm = sp.Matrix([expand_regularised((d.B[r] + d.D[r]).xreplace(acc0)) for r in range(k)])

        def jac(M, zs):
            return sp.Matrix(len(M), len(zs), lambda r, c: _total(M[r], zs[c], grad))

        outs = [Am, bm, *[jac(Am.reshape(k * k, 1), [z]).reshape(k, k) for z in self.z], jac(bm, self.z), jac(bm, fz)]
        f = _lamb(self.args, outs, repl)
        nz = len(self.z)

        def evaluate(*args):
            res = f(*args)
            return res[0], res[1], res[2 : 2 + nz], res[2 + nz], res[3 + nz]

        self._all = evaluate
        if d.load_law:
            L = sp.Matrix([expand_regularised(e) for e in d.load_law])
            largs = [*d.states, *d.accels, *params]
            self._L = _lamb(largs, L)
            self._dLz = _lamb(largs, L.jacobian(list(d.states)))
            self._dLa = _lamb(largs, L.jacobian(list(d.accels)))
        kin = sp.Matrix([e.rhs for e in d.kinematics])
        self._dkin = _lamb(list(d.states), kin.jacobian(list(d.states)))
        self._pvals = [d.values[p] for p in params]

    def _solve(self, A, y):
        fr = self.d.free
        out = np.zeros(y.shape)
        out[fr] = np.linalg.solve(A[np.ix_(fr, fr)], y[fr])
        return out

    def at(self, q, steer, current) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` of ``dq/dt`` at one state: ``(nstate, nstate)`` and ``(nstate, n)`` (undriven columns 0)."""
        d = self.d
        q = np.asarray(q, dtype=float)
        steer, current = np.asarray(steer, dtype=float), np.asarray(current, dtype=float)
        nst, k, n = len(d.states), self.k, self.n
        ins = [steer[i] for i, s in enumerate(d.steer) if isinstance(s, sp.Symbol) and s not in d.states]
        cur = [current[i] for i in d.driven]
        F0 = d.static_loads()

        def pieces(F):
            args = [*q, *ins, *cur, *F, *self._pvals]
            with np.errstate(divide="ignore", invalid="ignore"):
                A, b, dA, db, dbF = self._all(*args)
                A = np.array(A, dtype=float)
                b = np.array(b, dtype=float).reshape(k)
                dA = [np.array(x, dtype=float) for x in dA]
                db = np.array(db, dtype=float).reshape(k, len(self.z))
                dbF = np.array(dbF, dtype=float).reshape(k, n)
            a = self._solve(A, b)
            da = np.stack([self._solve(A, db[:, j] - dA[j] @ a) for j in range(len(self.z))], axis=1)
            return a, da, dbF, A, dA

        a, da, dbF, A, dA = pieces(F0)
        if d.load_law:
            largs = [*q, *a, *self._pvals]
            F = np.array(self._L(*largs), dtype=float).reshape(n)
            dLz = np.array(self._dLz(*largs), dtype=float).reshape(n, nst)
            dLa = np.array(self._dLa(*largs), dtype=float).reshape(n, k)
            dF = dLa @ da  # loads through the first pass's accelerations ...
            dF[:, :nst] += dLz  # ... and directly through the state
            a, da, dbF, A, dA = pieces(list(F))
            da = da + np.stack([self._solve(A, dbF @ dF[:, j]) for j in range(len(self.z))], axis=1)
        J = np.zeros((nst, nst))
        J_in = np.zeros((nst, n))
        nsw = k - 4
        J[[0, 1, 2, 3, *range(8, 8 + nsw)]] = np.array(self._dkin(*q), dtype=float).reshape(-1, nst)
        acc_rows = [4, 5, 6, 7, *range(8 + nsw, 8 + 2 * nsw)]
        J[acc_rows] = da[:, :nst]
        J_in[np.ix_(acc_rows, d.driven)] = da[:, nst:]
        return J, J_in
