"""The batched solver and checks against the kernels they replaced (issue: chain speed).

The chain is solved in batches: one RKPW wavefront for the data and both condition
probes (primal and dual problems, shorter ones padded by weight-0 nodes), one pass of
the twisted factorisation for every certified matrix (smaller ones padded by rows
``d = inf``, ``e = 0``). Each result must be the one of a solve one problem at a time, to
the bit. The reference is the pre-batching code of commit cc075d1, frozen below verbatim
(``frozen_*``, docstrings shortened): the one-problem RKPW, twisted factorisation and
check. The chain is compared with the one-by-one sequence of the pre-batching
``equivalent_chain`` run on the frozen kernels: ``==`` (every array and number
identical) where long double is double, within that double chain's error bound where
the chain is assembled in a wider type (``segrocket.core._jacobi.WIDE``).
"""

import numpy as np
import pytest
import scipy.linalg

import segrocket
from segrocket import IllConditionedError, equivalent_chain, modal_form
from segrocket.core import _certify, _jacobi, _qd
from segrocket.core._certify import EPS, jacobi_norm
from segrocket.core._jacobi import _TINY, power_of_two

_BLOCK = 1 << 23


# ---- frozen pre-batching kernels (cc075d1), verbatim ------------------------------------

def frozen_rkpw(x, w):
    """Verbatim."""
    n = x.shape[0]
    alpha = np.zeros(n + 1)
    beta = np.zeros(n + 1)
    alpha[0], beta[0] = x[0], w[0]
    if n == 1:
        return alpha[:1], beta[:1]
    m = n - 1  # nodes still to add: k = 0..m-1 adds node k + 1
    pk = w[1:].copy()
    gam = np.ones(m)
    sig = np.zeros(m)
    t = np.zeros(m)
    xlam = x[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        for tau in range(2 * m):
            klo, khi = tau // 2, min(tau, m - 1)
            if klo > khi:
                continue
            ks = slice(klo, khi + 1)
            # positions l = tau - k, as reversed views so that index order follows k
            a = alpha[tau - khi:tau - klo + 1][::-1]
            b = beta[tau - khi:tau - klo + 1][::-1]
            g, s, tt, p = gam[ks], sig[ks], t[ks], pk[ks]
            rho = b + p
            tmp = g * rho
            ok = rho > _TINY
            g_new = np.where(ok, b / rho, 1.0)
            s_new = np.where(ok, p / rho, 0.0)
            tk = s_new * (a - xlam[ks]) - g_new * tt
            a -= tk - tt
            # t^2 / sigma as t (t / sigma): t ~ sigma ~ a weight can be 1e-300, t^2 not
            pk[ks] = np.where(s_new <= _TINY, s * b, tk * (tk / s_new))
            b[:] = tmp
            gam[ks], sig[ks], t[ks] = g_new, s_new, tk
    return alpha[:n], beta[:n]


def frozen_twisted(d, e, lam):
    """Verbatim."""
    n = d.shape[0]
    m = lam.shape[0]
    logw = np.zeros(m)
    res = np.zeros(m)
    if n == 1:
        res[:] = np.abs(d[0] - lam)
        return logw, res
    pivmin = EPS * EPS * jacobi_norm(d, e)
    e2 = e * e
    with np.errstate(divide="ignore"):
        loge = np.log(e)
    block = max(1, _BLOCK // n)
    for start in range(0, m, block):
        x = lam[start:start + block]
        B = x.shape[0]
        Dm = np.empty((n, B))
        lY = np.full((n + 1, B), -np.inf)  # log sum_{k>=j} prod_{i=j}^{k} (e_(i-1)/D-_i)^2
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            piv = d[n - 1] - x
            for j in range(n - 1, -1, -1):
                if j < n - 1:
                    piv = d[j] - x - e2[j] / piv
                piv = np.where(np.abs(piv) < pivmin, -pivmin, piv)
                Dm[j] = piv
                if j:
                    lY[j] = 2.0 * (loge[j - 1] - np.log(np.abs(piv))) + np.logaddexp(0.0,
                                                                                   lY[j + 1])
            best = np.full(B, np.inf)
            bL = np.zeros(B)
            bX = np.full(B, -np.inf)
            bY = np.full(B, -np.inf)
            L = np.zeros(B)
            lX = np.full(B, -np.inf)
            piv = d[0] - x
            for j in range(n):
                if j:
                    piv = d[j] - x - e2[j - 1] / piv
                piv = np.where(np.abs(piv) < pivmin, -pivmin, piv)
                gamma = np.abs(piv + Dm[j] - (d[j] - x))
                take = gamma < best
                best = np.where(take, gamma, best)
                bL = np.where(take, L, bL)
                bX = np.where(take, lX, bX)
                bY = np.where(take, lY[j + 1], bY)
                if j < n - 1:
                    ls = loge[j] - np.log(np.abs(piv))
                    L = L + ls
                    lX = 2.0 * ls + np.logaddexp(0.0, lX)
            lognorm2 = np.logaddexp(0.0, np.logaddexp(bX, bY))
            logw[start:start + B] = 2.0 * bL - lognorm2
            res[start:start + B] = best * np.exp(-0.5 * lognorm2)
    return logw, res


def frozen_jacobi_check(lam, w, d, e, entry_error=0.0):
    """Verbatim."""
    import scipy.linalg

    n = lam.shape[0]
    norm = jacobi_norm(d, e)
    tol_lam = (8.0 * n * EPS + 2.0 * entry_error) * norm
    if n > 1 and not (np.all(np.isfinite(d)) and np.all(np.isfinite(e)) and np.all(e > 0)):
        return {"eigenvalues": (np.inf, tol_lam, 0), "weights": (np.inf, 8.0 * n * EPS, 0)}
    vals = (scipy.linalg.eigvalsh_tridiagonal(d, -e) if n > 1 else d.copy())
    lam_err = np.abs(vals - lam)
    i_lam = int(np.argmax(lam_err))
    # the weights at lambda and at lambda -+ tol_lambda (how much they can change within
    # the eigenvalue bound), in one call
    all_logw = frozen_twisted(d, e, np.concatenate([lam, lam + tol_lam, lam - tol_lam]))[0]
    logw, up, down = all_logw[:n], all_logw[n:2 * n], all_logw[2 * n:]
    spread = np.maximum(np.abs(up - logw), np.abs(down - logw))
    # and within a backward error of J itself: two probes with every entry moved by
    # 8 n eps (||J|| for d, relative for e) with random signs (seeded)
    rng = np.random.default_rng(8)
    for _ in range(2):
        dp = d + tol_lam * rng.choice([-1.0, 1.0], n)
        ep = e * (1.0 + 8.0 * n * EPS * rng.choice([-1.0, 1.0], n - 1))
        spread = np.maximum(spread, np.abs(frozen_twisted(dp, ep, lam)[0] - logw))
    tol_w = 8.0 * n * EPS + n * n * EPS + 2.0 * n * entry_error + spread
    with np.errstate(divide="ignore"):  # a weight that underflowed to 0: an infinite error
        w_err = np.abs(logw - np.log(w))
    w_err[~np.isfinite(w_err)] = np.inf
    i_w = int(np.argmax(w_err / tol_w))
    return {"eigenvalues": (float(lam_err[i_lam]), tol_lam, i_lam),
            "weights": (float(w_err[i_w]), float(tol_w[i_w]), i_w)}


# ---- helpers ----------------------------------------------------------------------------

def bits(a):
    """The bit patterns of a float array (NaN payloads and signed zeros included)."""
    return np.ascontiguousarray(a, dtype=float).view(np.uint64)


def frozen_twisted_batch(d, e, pivmin, lam, owner):
    """``_certify._twisted`` done by the frozen kernel, matrix by matrix (padding removed)."""
    logw, res = np.zeros(lam.shape[0]), np.zeros(lam.shape[0])
    for j in np.unique(owner):
        size = int(np.sum(np.isfinite(d[:, j])))
        dj, ej = d[:size, j].copy(), e[:size - 1, j].copy()
        assert pivmin[j] == EPS * EPS * jacobi_norm(dj, ej)
        at = owner == j
        logw[at], res[at] = frozen_twisted(dj, ej, lam[at])
    return logw, res


def frozen_rkpw_batch(x, w):
    """``_jacobi._rkpw`` done by the frozen kernel, column by column."""
    if x.ndim == 1:
        return frozen_rkpw(x, w)
    out = [frozen_rkpw(x[:, k].copy(), w[:, k].copy()) for k in range(x.shape[1])]
    return np.stack([o[0] for o in out], axis=1), np.stack([o[1] for o in out], axis=1)


def frozen_kernels(patch):
    """Route every solve and weight evaluation through the frozen kernels."""
    patch.setattr(_jacobi, "_rkpw", frozen_rkpw_batch)
    patch.setattr(_certify, "_twisted", frozen_twisted_batch)


def _weights(rng, shape, tiny):
    w = rng.uniform(0.0, 1.0, shape)
    if tiny == "some":
        w[rng.uniform(size=shape) < 0.3] = 1e-300
    elif tiny == "log":
        w = 10.0 ** rng.uniform(-300, 0, shape)
    return w / w.sum(axis=0)


# ---- the kernels ------------------------------------------------------------------------

@pytest.mark.parametrize("n", [1, 2, 3, 5, 17, 40])
@pytest.mark.parametrize("tiny", ["none", "some", "log"])
def test_batched_rkpw_is_the_frozen_one_per_column(n, tiny):
    """K problems in one wavefront: each column bit for bit the frozen one-problem RKPW,
    weights down to 1e-300 (and a single problem of shape (n,) too)."""
    rng = np.random.default_rng(100 * n + len(tiny))
    x = np.sort(rng.uniform(-1.0, 1.0, (n, 6)), axis=0)
    x[:, 5] = np.sort(np.round(x[:, 5], 1) + 1e-3 * np.arange(n))  # clustered nodes
    w = _weights(rng, (n, 6), tiny)
    alpha, beta = _jacobi._rkpw(x, w)
    for k in range(6):
        a0, b0 = frozen_rkpw(x[:, k].copy(), w[:, k].copy())
        assert np.array_equal(bits(alpha[:, k]), bits(a0))
        assert np.array_equal(bits(beta[:, k]), bits(b0))
    a1, b1 = _jacobi._rkpw(x[:, 0].copy(), w[:, 0].copy())
    assert np.array_equal(bits(a1), bits(frozen_rkpw(x[:, 0].copy(), w[:, 0].copy())[0]))
    assert np.array_equal(bits(b1), bits(frozen_rkpw(x[:, 0].copy(), w[:, 0].copy())[1]))


@pytest.mark.parametrize("method", ["rkpw", "lanczos", "dense"])
def test_reconstruct_many_pads_without_changing_anything(method):
    """Data sets of lengths 1..12 in one call (the shorter padded by weight-0 nodes for
    rkpw): each the frozen one-problem solve of its own scaled data, to the bit."""
    rng = np.random.default_rng(7)
    lams = [np.sort(rng.uniform(0.0, 3.0, n)) for n in (12, 1, 2, 7, 12, 11)]
    ws = [_weights(rng, lam.shape, "some" if k % 2 else "none") for k, lam in enumerate(lams)]
    results = _jacobi.reconstruct_many(lams, ws, method)
    for lam, w, result in zip(lams, ws, results, strict=True):
        scale = power_of_two(float(np.abs(lam).max()))
        p = w / power_of_two(float(w.max()))
        x, p = lam / scale, p / p.sum()
        if method == "rkpw":
            d, beta = frozen_rkpw(x, p)
            e = np.sqrt(beta[1:])
        else:
            d, e = _jacobi.paper_lanczos(x, p)[:2] if method == "lanczos" else _jacobi._dense(x, p)
        assert result.scale == scale
        for got, want in ((result.x, x), (result.p, p), (result.d, d), (result.e, e)):
            assert np.array_equal(bits(got), bits(want))


def _matrix(rng, n, kind):
    d = rng.normal(size=n)
    e = np.abs(rng.normal(size=n - 1))
    if kind == "tiny" and n > 1:
        e[rng.integers(n - 1)] = 1e-300
    elif kind == "weak" and n > 1:
        e[:] = 1e-200
    elif kind == "broken" and n > 2:
        e[0] = 0.0
    return d, e


@pytest.mark.parametrize("kind", ["plain", "tiny", "weak", "broken"])
def test_batched_twisted_is_the_frozen_one_per_matrix(kind):
    """Matrices of 2..30 rows padded to one size, points at and off their eigenvalues, at a
    diagonal entry (a zero pivot), all in one pass: bit for bit the frozen kernel on each
    matrix alone (tiny and zero co-diagonals included)."""
    rng = np.random.default_rng(len(kind))
    sizes = [30, 2, 3, 17, 30, 9]
    mats = [_matrix(rng, n, kind) for n in sizes]
    d = np.full((30, len(sizes)), np.inf)
    e = np.zeros((29, len(sizes)))
    points, owner = [], []
    for j, (dj, ej) in enumerate(mats):
        d[:dj.size, j], e[:ej.size, j] = dj, ej
        lam = (scipy.linalg.eigvalsh_tridiagonal(dj, -ej) if np.all(ej > 0)
               else np.sort(rng.normal(size=dj.size)))
        pts = np.concatenate([lam, lam + 1e-12, rng.normal(size=5), dj[:1]])
        points.append(pts)
        owner.append(np.full(pts.size, j))
    pivmin = np.array([EPS * EPS * jacobi_norm(dj, ej) for dj, ej in mats])
    lam, own = np.concatenate(points), np.concatenate(owner)
    order = rng.permutation(lam.size)  # points of the matrices interleaved
    got = _certify._twisted(d, e, pivmin, lam[order], own[order])
    want = frozen_twisted_batch(d, e, pivmin, lam[order], own[order])
    assert np.array_equal(bits(got[0]), bits(want[0]))
    assert np.array_equal(bits(got[1]), bits(want[1]))
    for dj, ej in mats[:2]:  # one matrix, the public function
        pts = rng.normal(size=9)
        for a, b in zip(_certify.twisted_log_weights(dj, ej, pts), frozen_twisted(dj, ej, pts),
                        strict=True):
            assert np.array_equal(bits(a), bits(b))


def test_batched_twisted_blocks_and_chunks(monkeypatch):
    """Small blocks of points and chunks of rows (as for n in the thousands): the same bits."""
    monkeypatch.setattr(_certify, "_POINTS", 7)
    monkeypatch.setattr(_certify, "_CHUNK", 40)
    rng = np.random.default_rng(11)
    d, e = _matrix(rng, 25, "tiny")
    lam = np.concatenate([scipy.linalg.eigvalsh_tridiagonal(d, -e), rng.normal(size=20)])
    for a, b in zip(_certify.twisted_log_weights(d, e, lam), frozen_twisted(d, e, lam),
                    strict=True):
        assert np.array_equal(bits(a), bits(b))


def test_jacobi_checks_is_the_frozen_check_of_each():
    """Several matrices of sizes 1..20 in one call, with entry errors, a non-Jacobi matrix
    (e <= 0) and one given twice: each result the frozen check of that matrix alone."""
    rng = np.random.default_rng(5)
    items = []
    for n, kind, entry_error in [(20, "plain", 0.0), (1, "plain", 0.0), (2, "tiny", 1e-9),
                                 (20, "weak", 1e-12), (7, "broken", 0.0), (13, "tiny", 0.0)]:
        d, e = _matrix(rng, n, kind)
        lam = (scipy.linalg.eigvalsh_tridiagonal(d, -e) if n > 1 and np.all(e > 0)
               else np.sort(d + 1e-3))
        w = _weights(rng, (n,), "some")
        items.append((lam + 1e-14, w, d, e, entry_error))
    items.append(items[0][:4] + (1e-8,))  # the same arrays again, another entry error
    got = _certify.jacobi_checks(items)
    assert got == [frozen_jacobi_check(*item) for item in items]
    assert got == [_certify.jacobi_check(*item) for item in items]


# ---- the chain --------------------------------------------------------------------------

def one_by_one(lam, w, m1, method="rkpw"):
    """The pre-batching ``equivalent_chain`` after sorting, one problem per solve (cc075d1):
    the certified primal and dual reconstructions, the chain, its two unchecked probes,
    the check of its own J and the residual check. Run under ``frozen_kernels``."""
    def chain(lam, w, check):
        scale = power_of_two(float(lam[-1]))
        x = lam / scale
        d, e = _jacobi.reconstruct(x, w, method, check=check, caller="equivalent_chain")
        nodes = x[1:] if x[0] == 0.0 else x
        with np.errstate(over="ignore", under="ignore"):
            dual_w = (x[1:] * w[1:] if x[0] == 0.0 else w / x) if x.size > 1 else np.zeros(0)
        dual = None
        if nodes.size > 1:
            dt, et = _jacobi.reconstruct(nodes, dual_w, method, check=check,
                                         caller="equivalent_chain")
            dual = _jacobi.Scaled(nodes, dual_w, 1.0, dt, et)
        spectra = _qd.Spectra(x, w, scale, _jacobi.Scaled(x, w, 1.0, d, e), dual, dual_w)
        return _qd.chain_masses(spectra, m1)

    n = lam.size
    masses, springs, ground, d, e = chain(lam, w, True)
    scale = power_of_two(float(lam[-1]))
    d2, e2 = _qd._chain_jacobi(masses, springs, ground, scale)
    assert np.all(np.isfinite(d2)) and np.all(masses > 0) and np.all(springs > 0)
    delta, rng = 2.0**-30, np.random.default_rng(20240611)  # the old _condition
    ref, worst = np.concatenate([masses, springs]), 0.0
    for _ in range(2):
        lp = lam * (1.0 + delta * rng.standard_normal(lam.shape))
        wp = w * (1.0 + delta * rng.standard_normal(w.shape))
        srt = np.argsort(lp)
        assert np.all(np.diff(lp[srt]) > 0)
        mp, kp, _g, _d, _e = chain(lp[srt], wp[srt] / wp.sum(), False)
        with np.errstate(invalid="ignore", over="ignore"):
            change = np.abs(np.concatenate([mp, kp]) - ref) / ref
        worst = max(worst, float(np.max(change)) if change.size else 0.0)
    condition = worst / delta
    error_bound = 8.0 * n * EPS * condition
    _jacobi.certify_jacobi(lam / scale, w, d2, e2, method, "own", scale, entry_error=error_bound)
    check = _certify.jacobi_check(lam / scale, w, d2, e2)
    return masses, springs, ground, d, e, condition, error_bound, check


def _split(N):
    """The Table 1 vehicle split into N segments (bench/simulate.py ``split``)."""
    m, h = 1.5e5 / N, 30.0 / N
    return {"m": m, "h": h, "k": 6e8 / h, "I": m * h * h / 12}


@pytest.fixture(scope="module")
def split24():
    return segrocket.derive(24, method="closed-form", cache=False).numeric(_split(24))


def _assert_same_chain(chain, lam, b, c, monkeypatch):
    """``chain`` (batched) against the one-by-one solve on the frozen kernels.

    Where long double is double (``WIDE is float64``) every number is identical. Where it
    is wider, the chain is assembled from the unrounded WIDE solves (the accuracy fix of
    the round trips, tests/test_chain_roundtrip.py): it may then differ from the double
    one-by-one chain by that chain's own error, which its error bound ``8 n eps
    condition`` covers, and J of the data by the rounding of a double solve (``8 n eps
    ||J||``); the condition estimate agrees to 1e-4 (its probes move the chain by ~1e-8
    relative, of which the double solve's rounding is ~1e-13)."""
    order = np.argsort(lam, kind="stable")
    products = (b * c)[order] * chain.sign
    w = products / float(products.sum())
    with monkeypatch.context() as patch:
        frozen_kernels(patch)
        masses, springs, ground, d, e, condition, error_bound, check = one_by_one(
            lam[order], w, 1.0 / float(products.sum()))
    x = lam[order] / power_of_two(float(lam[order][-1]))
    if _jacobi.WIDE is np.float64:
        for got, want in ((chain.masses, masses), (chain.springs, springs), (chain.d, d),
                          (chain.e, e)):
            assert np.array_equal(bits(got), bits(want))
        assert (chain.ground_spring, chain.condition, chain.error_bound) == (
            ground, condition, error_bound)
        assert chain.residuals["weights"] == check["weights"][0]
        assert chain.residuals["spectrum"] == check["eigenvalues"][0] / float(np.abs(x).max())
        return
    n = lam.size
    for got, want in ((chain.masses, masses), (chain.springs, springs)):
        assert np.max(np.abs(got - want) / want) <= error_bound
    norm = jacobi_norm(d, e)
    for got, want in ((chain.d, d), (chain.e, e)):
        assert np.max(np.abs(got - want), initial=0.0) <= 8 * n * EPS * norm
    assert chain.ground_spring == pytest.approx(ground, rel=error_bound, abs=0.0)
    assert chain.condition == pytest.approx(condition, rel=1e-4)
    # the residuals are the check of the chain's own J (recomputed from its masses)
    scale = power_of_two(float(lam[order][-1]))
    d2, e2 = _qd._chain_jacobi(chain.masses, chain.springs, chain.ground_spring, scale)
    wide = (b.astype(_jacobi.WIDE) * c.astype(_jacobi.WIDE))[order] * chain.sign
    own = _certify.jacobi_check(lam[order] / scale, (wide / wide.sum()).astype(float), d2, e2)
    assert chain.residuals["weights"] == own["weights"][0]
    assert chain.residuals["spectrum"] == own["eigenvalues"][0] / float(np.abs(x).max())


def test_vega_chain_as_the_one_by_one_solve(monkeypatch):
    """The Vega 3-segment rocket (Table 1), delta -> alpha1: the batched chain is the
    one-by-one chain of the frozen kernels, every number identical."""
    rocket = segrocket.derive(3).numeric()
    modal = modal_form(rocket)
    chain = segrocket.rocket_chain(rocket, "delta", "alpha1", modal=modal)
    _assert_same_chain(chain, modal.eigenvalues, modal.b[:, 0], modal.c[0], monkeypatch)


def test_split_rocket_chain_as_the_one_by_one_solve(split24, monkeypatch):
    """The Table 1 vehicle split into 24 segments (the bench rocket): the same, and the
    chain of the frozen kernels through the batched code is the same too."""
    modal = modal_form(split24)
    chain = segrocket.rocket_chain(split24, "delta", "alpha1", modal=modal)
    _assert_same_chain(chain, modal.eigenvalues, modal.b[:, 0], modal.c[0], monkeypatch)
    if _jacobi.WIDE is np.float64:  # (the frozen kernels compute in doubles)
        with monkeypatch.context() as patch:
            frozen_kernels(patch)
            again = segrocket.rocket_chain(split24, "delta", "alpha1", modal=modal)
        for name in ("masses", "springs", "d", "e", "U", "P"):
            assert np.array_equal(bits(getattr(chain, name)), bits(getattr(again, name)))
        assert dict(chain.residuals) == dict(again.residuals)


def test_grounded_chain_as_the_one_by_one_solve(monkeypatch):
    """A grounded chain (smallest eigenvalue > 0: primal and dual of the same size)."""
    rng = np.random.default_rng(3)
    lam = np.sort(rng.uniform(0.5, 40.0, 12))
    b, c = rng.uniform(0.5, 2.0, 12), rng.uniform(0.5, 2.0, 12)
    chain = equivalent_chain(lam, b, c)
    assert chain.grounded
    _assert_same_chain(chain, lam, b, c, monkeypatch)


@pytest.mark.parametrize("method, w, max_error", [
    ("dense", 10.0 ** -np.linspace(0, 300, 30), 1e-6),  # loses the tiny weights
    ("lanczos", np.ones(60), 1e-6),  # loses orthogonality: the eigenvalues are off
    ("rkpw", np.ones(30), 1e-14),  # passes every check but the condition
])
def test_refusals_are_those_of_the_one_by_one_solve(method, w, max_error, monkeypatch):
    """Solved all at once, judged in the old order: the same refusal (type and message) as
    the one-by-one solve on the frozen kernels, whose first failing check is the one raised."""
    n = w.size
    lam = np.linspace(0.0, 1.0, n)
    with pytest.raises(IllConditionedError) as batched:
        equivalent_chain(lam, w, np.ones(n), method=method, max_error=max_error)
    if max_error < 1e-6:  # the one-by-one solve passes every check: only the bound refuses
        assert "ill-conditioned" in str(batched.value)
        return
    with monkeypatch.context() as patch:
        frozen_kernels(patch)
        with pytest.raises(IllConditionedError) as alone:
            one_by_one(lam, w / w.sum(), 1.0 / w.sum(), method)
    assert str(batched.value) == str(alone.value)


def _doubles_only(patch):
    """Make WIDE double (as on platforms whose long double is double) in every module."""
    from segrocket.core import _chain
    for module in (_jacobi, _qd, _chain):
        patch.setattr(module, "WIDE", np.float64)


@pytest.mark.parametrize("case", ["vega", "grounded"])
def test_without_a_wider_type_the_chain_is_the_double_one_by_one_solve(case, monkeypatch):
    """Where long double is double (WIDE is float64) the chain is the one-by-one double
    solve of the frozen kernels bit for bit (the path of Windows and ARM macOS, run here by
    setting WIDE to float64); and the wide assembly differs from it (it does on x86)."""
    if case == "vega":
        modal = modal_form(segrocket.derive(3).numeric())
        lam, b, c = modal.eigenvalues, modal.b[:, 0], modal.c[0]
    else:
        rng = np.random.default_rng(3)
        lam = np.sort(rng.uniform(0.5, 40.0, 12))
        b, c = rng.uniform(0.5, 2.0, 12), rng.uniform(0.5, 2.0, 12)
    wide = equivalent_chain(lam, b, c, allow_sign_flip=True)
    with monkeypatch.context() as patch:
        _doubles_only(patch)
        narrow = equivalent_chain(lam, b, c, allow_sign_flip=True)
        _assert_same_chain(narrow, lam, b, c, monkeypatch)
    if _jacobi.WIDE is not np.float64:
        assert not np.array_equal(bits(wide.springs), bits(narrow.springs))
