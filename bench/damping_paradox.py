"""The destabilisation paradox of the rocket: the critical thrust as the damping vanishes.

For the paper's rocket with Table 1 values per segment (N = 3, 10, 20) and for the 30 m,
1.5e5 kg vehicle of the guide (``beam_parameters(N, length=30, mass=1.5e5, EI=6e8)``,
N = 10, 20), and each kind of damping (modal ratios ``zeta``, equal in every elastic mode;
joint dashpots ``c``, equal on every joint): ``critical_thrust`` at a few decreasing amounts
of damping, against the undamped critical thrust and against the vanishing-damping limit
predicted independently by first-order perturbation of the undamped modes. With
``D = eps D1`` a simple undamped eigenvalue ``lambda = i omega`` moves by
``-eps y^T D1 x / (2 y^T M x)`` (``x``, ``y`` the right and left modes of
``K(T) x = omega^2 M x``), so as ``eps -> 0`` the boundary is the least T where that rate
changes sign for some mode (O. N. Kirillov, "Nonconservative Stability Problems of Modern
Physics", De Gruyter 2013, ch. 1; H. Ziegler, Ing.-Arch. 20 (1952); V. V. Bolotin,
"Nonconservative Problems of the Theory of Elastic Stability", 1963).

    python bench/damping_paradox.py [--markdown]

The docs build includes its table in ``docs/guide/stability.md`` (``docs/conf.py``).
"""

from __future__ import annotations

import argparse

import numpy as np
import scipy.linalg

import segrocket
from segrocket.model._damping import dashpot_damping, modal_damping
from segrocket.model._matrices import linear_parts

#: (vehicle, N): Table 1 per segment, or the 30 m vehicle split into N segments.
CASES = (("Table 1", 3), ("Table 1", 10), ("Table 1", 20), ("30 m", 10), ("30 m", 20))
#: The damping amounts, largest first: modal ratios and joint dashpots [N m s/rad].
ZETAS = (1e-2, 1e-3, 1e-4, 1e-5)
DASHPOTS = (1e6, 1e5, 1e4, 1e3)


def _params(vehicle: str, n: int) -> dict[str, object] | None:
    """The rocket's parameters (None: Table 1 per segment)."""
    if vehicle == "Table 1":
        return None
    return dict(segrocket.beam_parameters(n, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6))


def _shape(n: int, kind: str, params: dict[str, object] | None) -> np.ndarray:
    """``D1``: the damping of one unit of ``zeta`` or ``c``."""
    parts = linear_parts(n, params)
    if kind == "zeta":
        return modal_damping(parts.M, parts.springs, 1.0)
    return dashpot_damping(n, 1.0)


def _decay_rates(n: int, params: dict[str, object] | None, D1: np.ndarray, thrust: float
                 ) -> np.ndarray | None:
    """``-y^T D1 x / (2 y^T M x)`` of every elastic undamped mode at ``thrust`` (None where
    the undamped spectrum is not real and positive: past the undamped flutter)."""
    parts = linear_parts(n, params)
    M, K = parts.M, parts.springs + thrust * parts.K_thrust
    w2, left, right = scipy.linalg.eig(K, M, left=True, right=True)
    keep = np.abs(w2) > 1e-9 * np.abs(w2).max()             # drop the rigid rotation
    w2, left, right = w2[keep], left[:, keep], right[:, keep]
    if np.any(np.abs(w2.imag) > 1e-9 * np.abs(w2)) or np.any(w2.real <= 0):
        return None
    left, right = left.real, right.real
    return -np.einsum("ij,ik,kj->j", left, D1, right) / (
        2 * np.einsum("ij,ik,kj->j", left, M, right))


def vanishing_limit(n: int, kind: str, params: dict[str, object] | None = None) -> float:
    """The least thrust where a first-order decay rate reaches 0 (bisection on a grid up to
    the undamped critical thrust), or the undamped critical thrust if none does before."""
    D1 = _shape(n, kind, params)
    top = segrocket.critical_thrust(n, params).thrust

    def stable(t: float) -> bool:
        rates = _decay_rates(n, params, D1, t)
        return rates is not None and bool(np.all(rates < 0))

    grid = np.linspace(0.0, top, 401)[1:]
    previous = 0.0
    for t in grid:
        if not stable(t):
            lo, hi = previous, t
            for _ in range(60):
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if stable(mid) else (lo, mid)
            return (lo + hi) / 2
        previous = t
    return top


def rows() -> list[list[str]]:
    """The table: vehicle, N, damping kind and amount, critical thrust [MN], its accuracy,
    kind."""
    out = []
    for vehicle, n in CASES:
        params = _params(vehicle, n)
        bare = segrocket.critical_thrust(n, params)
        head = [vehicle, str(n)]
        out.append([*head, "none", "–", f"{bare.thrust / 1e6:.6f}", f"{bare.accuracy:.0e}",
                    bare.kind])
        for kind, amounts in (("zeta", ZETAS), ("c", DASHPOTS)):
            for amount in amounts:
                crit = segrocket.critical_thrust(n, {**(params or {}), kind: amount})
                out.append([*head, kind, f"{amount:g}", f"{crit.thrust / 1e6:.6f}",
                            f"{crit.accuracy:.0e}", crit.kind])
            limit = vanishing_limit(n, kind, params)
            out.append([*head, kind, "→ 0 (first order)", f"{limit / 1e6:.6f}", "–",
                        "flutter" if limit < bare.thrust else bare.kind])
    return out


HEADER = ["vehicle", "N", "damping", "amount", "critical thrust [MN]", "accuracy", "kind"]


def markdown() -> str:
    """The table as Markdown."""
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "|".join(["---"] * 3 + ["--:"] * 3
                                                              + ["---"]) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows()]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = parser.parse_args()
    if args.markdown:
        print(markdown(), end="")
        return
    widths = [7, 3, 8, 19, 21, 9, 11]
    print("  ".join(h.rjust(w) for h, w in zip(HEADER, widths, strict=True)))
    for r in rows():
        print("  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)))


if __name__ == "__main__":
    main()
