"""Canonical form of the model's matrix entries (rational functions of the parameters).

Every derivation route ends with :func:`canonical_matrix`, so two routes that
agree mathematically give *structurally identical* matrices (``A == B``), and
the printed records are stable.

The canonical form of an entry ``e`` is ``factor_terms(p / q)`` where ``p / q``
is ``e`` written as one fraction of integer-coefficient polynomials with
``gcd(p, q) = 1`` and the leading coefficient of ``q`` positive. The fraction
is built with SymPy's *sparse* polynomial rings (:mod:`sympy.polys.rings`):
``sympy.cancel`` would use dense multivariate polynomials, which is orders of
magnitude slower for the non-uniform models (3N parameters plus N - 1
springs).
"""

from __future__ import annotations

import sympy as sp
from sympy.polys.rings import ring

__all__ = ["canonical_matrix", "canonical_entry"]


def canonical_matrix(matrix: sp.Matrix, parameters) -> sp.Matrix:
    """Return ``matrix`` with every entry in the canonical form described above.

    Parameters
    ----------
    matrix : sympy.Matrix
        Entries must be rational functions of ``parameters`` (sums, products
        and integer powers of the parameter symbols and rational numbers).
    parameters : sequence of sympy.Symbol
        The model's parameter symbols.

    Raises
    ------
    TypeError
        If an entry contains anything else (a function, a float, an unknown
        symbol): the linear model must be a rational function of the
        parameters.
    """
    R, *gens = ring(tuple(parameters), sp.ZZ)
    lookup = dict(zip(R.symbols, gens))
    return matrix.applyfunc(lambda e: _canonical(sp.sympify(e), R, lookup))


def canonical_entry(expr, parameters):
    """Canonical form of one expression (see :func:`canonical_matrix`)."""
    return canonical_matrix(sp.Matrix([[expr]]), parameters)[0, 0]


def _canonical(expr, R, lookup):
    p, q = _fraction(expr, R, lookup)
    if not p:
        return sp.S.Zero
    p, q = p.cancel(q)
    return sp.factor_terms(p.as_expr() / q.as_expr())


def _fraction(expr, R, lookup):
    """``(p, q)`` in the sparse ring ``R`` with ``expr == p / q`` (gcd not removed)."""
    if expr.is_Add:
        by_denominator = {}
        for arg in expr.args:
            p, q = _fraction(arg, R, lookup)
            by_denominator[q] = by_denominator.get(q, R.zero) + p
        common = R.one
        for q in by_denominator:
            if q != common:
                common = common.lcm(q)
        numerator = R.zero
        for q, p in by_denominator.items():
            numerator += p if q == common else p * common.exquo(q)
        return numerator, common
    if expr.is_Mul:
        num, den = R.one, R.one
        for arg in expr.args:
            p, q = _fraction(arg, R, lookup)
            num, den = num * p, den * q
        return num, den
    if expr.is_Pow and expr.exp.is_Integer:
        p, q = _fraction(expr.base, R, lookup)
        e = int(expr.exp)
        if e < 0 and not p:
            raise ZeroDivisionError(f"division by zero in {expr}")
        return (p**e, q**e) if e >= 0 else (q**-e, p**-e)
    if expr.is_Rational:
        return R.ground_new(expr.p), R.ground_new(expr.q)
    if expr in lookup:
        return lookup[expr], R.one
    raise TypeError(f"{expr} is not a rational function of the parameters {R.symbols}")
