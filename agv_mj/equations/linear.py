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


def _lamb(args, expr):
    # sign'(x) is 0 away from x = 0, where the law itself has its kink.
    expr = expr.replace(sp.DiracDelta, lambda *a: sp.Integer(0))
    return sp.lambdify(args, expr, modules="numpy", cse=True)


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
        self._inputs, self._cur = inputs, cur
        acc0 = {a: 0 for a in d.accels}
        Am = sp.Matrix(k, k, lambda r, c: expand_regularised(d.eliminated(d.A[r, c])))
        bm = sp.Matrix([expand_regularised(d.eliminated((d.B[r] + d.D[r]).xreplace(acc0))) for r in range(k)])
        self._A = _lamb(self.args, Am)
        self._b = _lamb(self.args, bm)
        self._dA = [_lamb(self.args, Am.diff(z)) for z in self.z]
        self._db = _lamb(self.args, bm.jacobian(self.z))
        self._dbF = _lamb(self.args, bm.jacobian(fz))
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
        F0 = [d.values[s] if s in d.values else d.values[d.sym.by_name(f"F_s_{i + 1}")] for i, s in enumerate(d.loads)]

        def pieces(F):
            args = [*q, *ins, *cur, *F, *self._pvals]
            with np.errstate(divide="ignore", invalid="ignore"):
                A = np.array(self._A(*args), dtype=float)
                b = np.array(self._b(*args), dtype=float).reshape(k)
                dA = [np.array(f(*args), dtype=float) for f in self._dA]
                db = np.array(self._db(*args), dtype=float).reshape(k, len(self.z))
                dbF = np.array(self._dbF(*args), dtype=float).reshape(k, n)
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
