"""critical_thrust on random wide-range rockets against a 50-digit model of the same pencil.

Per case: N = 2..6 and per-segment m, I, h, k drawn log-uniformly from 1e-3..1e5. The
certificate claims that the spectrum is stable at ``T (1 - accuracy)`` and unstable at
``T (1 + accuracy)``; both are decided on the deflated pencil ``(K_s + T G, S)`` formed in
50-digit arithmetic (mpmath) from the model's matrices, the rigid rotation eliminated by
the Schur complement written out here (independent of ``segrocket.core._stability``).
Every failure must be a :class:`segrocket.SegrocketError` that is not an internal one.

The closed formulas of ``tests/rocket_closed_form.py`` in 50 digits give the exact model.
The assembly (``segrocket.model._engine``) rounds each entry by a few eps of its own size
(``tests/test_multibody.py``), and on some of these rockets a flutter point moves by 5e-10
to 4e-4 under so small a change: the certificate holds for every model within
``DATA_ROUNDING`` eps of each entry, so against the exact model as well, or the critical
thrust is refused as ill-conditioned with respect to the model's own data.
"""

import itertools
import re

import mpmath
import numpy as np
import pytest

import segrocket
from segrocket.core._stability import DATA_ROUNDING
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


def _perturbed(M, K1, signs):
    """``M``, ``K1`` (floats) in mpmath with each entry ``x`` moved to ``x (1 + DATA_ROUNDING
    eps s)``, ``s`` from ``signs(shape)`` in [-1, 1] (mirrored for the symmetric M)."""
    size = mpmath.mpf(DATA_ROUNDING) * mpmath.mpf(float(np.finfo(float).eps))
    s_m = np.triu(signs(M.shape))
    s_m = s_m + np.triu(s_m, 1).T
    return tuple(mpmath.matrix([[mpmath.mpf(x) * (1 + size * mpmath.mpf(f))
                                 for x, f in zip(row, row_s, strict=True)]
                                for row, row_s in zip(A, S, strict=True)])
                 for A, S in ((M, s_m), (K1, signs(K1.shape))))


def _check(n, params, exact=False, perturbations=()):
    """``None`` if the certificate holds (or a clear error was raised), else a message.

    The certified bracket is decided on the model as assembled, and on the exact model
    (``exact``) and on the assembled one perturbed by each of ``perturbations`` (sign
    patterns, :func:`_perturbed`)."""
    try:
        crit = segrocket.critical_thrust(n, params)
    except segrocket.SegrocketError as error:
        clear = (segrocket.IllConditionedError, segrocket.ParameterError,
                 segrocket.DescriptionError, segrocket.SpectrumError)
        if "internal" in str(error) or not isinstance(error, clear):
            return f"N = {n}: {type(error).__name__}: {error}"
        return None
    parts = linear_parts(n, params)
    d = crit.accuracy
    with mpmath.workdps(DPS):
        models = {"assembled": tuple(mpmath.matrix(a.tolist())
                                     for a in (parts.M, parts.K_thrust))}
        if exact:
            models["exact"] = _closed_form_mp(n, params)
        for i, signs in enumerate(perturbations):
            models[f"perturbation {i}"] = _perturbed(parts.M, parts.K_thrust, signs)
        for name, (M, K1) in models.items():
            below = _verdict(M, K1, params["k"], crit.thrust * (1 - d))
            above = _verdict(M, K1, params["k"], crit.thrust * (1 + d))
            if not (below is True and above is False):
                return (f"N = {n}: {crit.kind} at {crit.thrust!r} +- {d:g}: 50 digits of "
                        f"the {name} model say stable below {below}, unstable above "
                        f"{above is False}")
    return None


@pytest.mark.parametrize("n, params", list(_cases(10, seed=7)))
def test_certificate_holds_in_50_digits(n, params):
    """Ten random wide-range rockets: the certified bracket holds in 50 digits, for the
    model as assembled and for the exact one."""
    assert _check(n, params, exact=True) is None


def _sign_patterns(seed=0):
    """Sign patterns of a perturbation: all +1, all -1, a checkerboard, uniform in [-1, 1]."""
    rng = np.random.default_rng(seed)
    return (np.ones, lambda shape: -np.ones(shape),
            lambda shape: (-1.0) ** np.add.outer(*map(np.arange, shape)),
            lambda shape: rng.uniform(-1, 1, shape))


# flutter points of the 200-rocket sweep certified in double precision (96, 169) and
# in the 50-digit refinement (21, 52)
@pytest.mark.parametrize("case", [96, 169, 21, 52])
def test_certificate_holds_for_every_rounding_of_the_data(case):
    """The certified bracket of a flutter holds in 50 digits on the model with every entry
    of M and K_thrust moved by up to DATA_ROUNDING eps of itself, in four sign patterns."""
    n, params = next(itertools.islice(_cases(200), case, None))
    assert segrocket.critical_thrust(n, params).kind == "flutter"
    assert _check(n, params, perturbations=_sign_patterns()) is None


def test_flutter_moved_by_the_rounding_of_its_data_is_refused():
    """A wide-range rocket whose exact model (closed formulas, 50 digits) is still stable
    1e-6 above the flutter point of the model as assembled (which flutters there): the
    critical thrust is refused, naming the model's own data as the cause."""
    n, params = next(itertools.islice(_cases(200), 61, None))
    with pytest.raises(segrocket.IllConditionedError,
                       match="ill-conditioned with respect to the model's own data") as info:
        segrocket.critical_thrust(n, params)
    thrust = float(re.search(r"at T = (\S+) N of the model as assembled", str(info.value))[1])
    parts = linear_parts(n, params)
    with mpmath.workdps(DPS):
        exact = _closed_form_mp(n, params)
        assembled = tuple(mpmath.matrix(a.tolist()) for a in (parts.M, parts.K_thrust))
        above = thrust * (1 + 1e-6)
        assert _verdict(*assembled, params["k"], above) is False
        assert _verdict(*exact, params["k"], above) is True


@pytest.mark.slow
def test_sweep_of_200_wide_range_rockets():
    """200 random wide-range rockets: no certificate that 50 digits contradict, no error
    other than a clear SegrocketError."""
    bad = [msg for n, params in _cases(200) if (msg := _check(n, params)) is not None]
    assert bad == []


@pytest.mark.slow
def test_sweep_against_the_exact_closed_form_model():
    """The same 200 rockets against the closed formulas in 50 digits (the exact model):
    no certificate that they contradict."""
    bad = [msg for n, params in _cases(200) if (msg := _check(n, params, exact=True))
           is not None]
    assert bad == []
