"""critical_thrust on random wide-range rockets against a 50-digit model of the same pencil.

Per case: N = 2..6 and per-segment m, I, h, k drawn log-uniformly from 1e-3..1e5. The
certificate claims that the spectrum is stable at ``T (1 - accuracy)`` and unstable at
``T (1 + accuracy)``; both are decided on the deflated pencil ``(K_s + T G, S)`` formed in
50-digit arithmetic (mpmath) from the model's matrices, the rigid rotation eliminated by
the Schur complement written out here (independent of ``segrocket.core._stability``).
Every failure must be a :class:`segrocket.SegrocketError` that is not an internal one.

The closed formulas of ``tests/rocket_closed_form.py`` in 50 digits give the exact model.
The assembly (``segrocket.model._engine``) rounds each entry by a few eps of its own size
(``tests/test_multibody.py``), but on 5 of the 200 rockets a flutter point moves by 5e-10 to
4e-4 under so small a change (the exact matrices correctly rounded to doubles miss the
certified bracket as well): the comparison with the exact model is the strict expected
failure below until the certificate carries the rounding of the matrices' entries.
"""

import mpmath
import numpy as np
import pytest

import segrocket
from segrocket.model._matrices import linear_parts

DPS = 50


def _cases(count, seed=2024):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(2, 7))
        m, I, h = (10 ** rng.uniform(-3, 5, n) for _ in range(3))
        yield n, {"m": tuple(m), "I": tuple(I), "h": tuple(h),
                  "k": tuple(10 ** rng.uniform(-3, 5, n - 1))}


def _closed_form_mp(n, params):
    """``(M, K_thrust)`` of the closed formulas (tests/rocket_closed_form.py) in mpmath."""
    m, I, h = ([mpmath.mpf(x) for x in params[key]] for key in ("m", "I", "h"))
    z = [mpmath.mpf(0)]
    for x in h:
        z.append(z[-1] + x)
    total = sum(m)
    Q1, Q2 = [mpmath.mpf(0)] * (n + 1), [mpmath.mpf(0)] * (n + 1)
    above = mpmath.mpf(0)
    for b in range(n - 1, -1, -1):
        Q1[b] = m[b] * h[b] / 2 + Q1[b + 1] + h[b] * above
        Q2[b] = m[b] * h[b] ** 2 / 4 + Q2[b + 1] + 2 * h[b] * Q1[b + 1] + h[b] ** 2 * above
        above += m[b]
    r = [Q1[a] / total for a in range(n)]
    inertia = [sum(I[i:]) for i in range(n)]
    M, K1 = mpmath.matrix(n, n), mpmath.matrix(n, n)
    for a in range(n):
        for b in range(a, n):
            M[a, b] = M[b, a] = inertia[b] + Q2[b] + Q1[b] * (z[b] - z[a] - r[a])
        for b in range(1, n):
            K1[a, b] = -r[max(a, b)]
    return M, K1


def _verdict(M, K1, springs, thrust):
    """True if every eigenvalue of the deflated pencil at ``thrust`` is real and positive,
    False if one is negative or complex (beyond 1e-40 of the largest), None otherwise."""
    p = M.rows - 1
    S, K = mpmath.matrix(p, p), mpmath.matrix(p, p)
    T = mpmath.mpf(thrust)
    for i in range(p):
        for j in range(p):
            S[i, j] = M[1 + i, 1 + j] - M[1 + i, 0] * M[0, 1 + j] / M[0, 0]
            K[i, j] = T * (K1[1 + i, 1 + j] - M[1 + i, 0] * K1[0, 1 + j] / M[0, 0])
        K[i, i] += mpmath.mpf(springs[i])
    A = mpmath.inverse(S) * K
    values = [A[0, 0]] if p == 1 else mpmath.eig(A, left=False, right=False)
    top, tol = max(abs(v) for v in values), mpmath.mpf(10) ** -40
    if any(mpmath.re(v) < -tol * top or abs(mpmath.im(v)) > tol * top for v in values):
        return False
    return True if all(mpmath.re(v) > tol * top for v in values) else None


def _check(n, params, exact=False):
    """``None`` if the certificate holds (or a clear error was raised), else a message."""
    try:
        crit = segrocket.critical_thrust(n, params)
    except segrocket.SegrocketError as error:
        clear = (segrocket.IllConditionedError, segrocket.ParameterError,
                 segrocket.DescriptionError, segrocket.SpectrumError)
        if "internal" in str(error) or not isinstance(error, clear):
            return f"N = {n}: {type(error).__name__}: {error}"
        return None
    with mpmath.workdps(DPS):
        if exact:
            M, K1 = _closed_form_mp(n, params)
        else:
            parts = linear_parts(n, params)
            M, K1 = (mpmath.matrix(a.tolist()) for a in (parts.M, parts.K_thrust))
        d = crit.accuracy
        below = _verdict(M, K1, params["k"], crit.thrust * (1 - d))
        above = _verdict(M, K1, params["k"], crit.thrust * (1 + d))
    if below is True and above is False:
        return None
    return (f"N = {n}: {crit.kind} at {crit.thrust!r} +- {d:g}: 50 digits say "
            f"stable below {below}, unstable above {above is False}")


@pytest.mark.parametrize("n, params", list(_cases(10, seed=7)))
def test_certificate_holds_in_50_digits(n, params):
    """Ten random wide-range rockets: the certified bracket holds in 50 digits."""
    assert _check(n, params) is None


@pytest.mark.slow
def test_sweep_of_200_wide_range_rockets():
    """200 random wide-range rockets: no certificate that 50 digits contradict, no error
    other than a clear SegrocketError."""
    bad = [msg for n, params in _cases(200) if (msg := _check(n, params)) is not None]
    assert bad == []


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the certificate omits the rounding of the entries "
                   "of M and K_thrust (a few eps each), which moves 5 of these flutter points "
                   "by 5e-10..4e-4")
def test_sweep_against_the_exact_closed_form_model():
    """The same 200 rockets against the closed formulas in 50 digits (the exact model)."""
    bad = [msg for n, params in _cases(200) if (msg := _check(n, params, exact=True))
           is not None]
    assert bad == []
