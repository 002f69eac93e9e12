"""Round-trip accuracy of the inverse problems against the best the double data allow.

For each case a true object is built, its spectral data are computed in high precision
(mpmath, segrocket.core._highprec) and rounded to doubles; then

* ``ours``: segrocket reconstructs from those doubles (``equivalent_chain`` for chains,
  ``jacobi_from_spectrum`` for Gauss data) with the default check (the full certificate
  with ``--certify``), or refuses with an error;
* ``data``: an exact (60-digit) reconstruction from the *same* doubles: its error against
  the true object is the "data limit", what rounding the data to doubles already costs.

Both are relative errors against the true masses and springs (max over the chain), for
Gauss data the error of (d, e) relative to ||J||. ``ratio`` = ours / max(data, eps).
Chains: random free-free chains, masses and springs uniform in [0.5, 2] or log-uniform over
3, 5, 8 decades, and two uniform sub-chains of n/2 masses coupled by a weak spring
(1e-3 .. 1e-10). Gauss data: Legendre, Jacobi (a = 0.5, b = -0.5), Laguerre and Hermite
weights, nodes and weights correctly rounded (Newton and the Christoffel function at 60
digits).

    python bench/roundtrip.py [--seeds 4] [--quick] [--markdown] [--certify]

Prints one row per family and size range: cases, refusals by reason, the worst data limit,
the worst error of ours (accepted results only), the worst ratio, and how many accepted
results are off by more than their own documented bound (``error_bound``; must be 0).
"""

from __future__ import annotations

import argparse
import time
from collections import Counter, defaultdict

import numpy as np

import segrocket
from segrocket.core import _highprec as hp

EPS = 2.0**-53


def chain_case(family: str, n: int, rng: np.random.Generator):
    if family == "uniform":
        return rng.uniform(0.5, 2.0, n), rng.uniform(0.5, 2.0, n - 1)
    if family.startswith("log"):
        decades = int(family[3:])
        return 10.0 ** rng.uniform(0, decades, n), 10.0 ** rng.uniform(0, decades, n - 1)
    coupling = float(family.split("=")[1])
    m, k = rng.uniform(0.5, 2.0, n), rng.uniform(0.5, 2.0, n - 1)
    k[n // 2 - 1] = coupling
    return m, k


def relerr(x, ref):
    return float(np.max(np.abs(x - ref) / np.abs(ref))) if ref.size else 0.0


def run_chain(family: str, n: int, rng: np.random.Generator, certify: bool) -> dict:
    m, k = chain_case(family, n, rng)
    try:
        lam, phi = hp.chain_modal_data(m, k)
    except RuntimeError:  # the 80/120-digit modal data disagree: no trustworthy data at all
        return {"data_m": np.nan, "data_k": np.nan, "no_reference": "modal data"}
    try:
        mr, kr, _ = hp.chain_from_modal(lam, phi, phi)
        out = {"data_m": relerr(mr, m), "data_k": relerr(kr, k)}
    except RuntimeError:  # the 60/120-digit reconstructions disagree: no data limit
        out = {"data_m": np.nan, "data_k": np.nan, "no_reference": "data limit"}
    try:
        chain = segrocket.equivalent_chain(lam, phi, phi, certify=certify)
    except segrocket.IllConditionedError as exc:
        out["refused"] = "ill-conditioned" if "ill-conditioned" in str(exc) else "residual"
        return out
    except segrocket.SegrocketError as exc:  # sign or spectrum on exact data: should not be
        out["refused"] = type(exc).__name__
        return out
    out["ours_m"], out["ours_k"] = relerr(chain.masses, m), relerr(chain.springs, k)
    if "no_reference" in out:  # accepted without a data limit: judged by its own bound only
        out["violation"] = max(out["ours_m"], out["ours_k"]) > chain.error_bound
        return out
    out["violation"] = max(out["ours_m"], out["ours_k"]) > chain.error_bound
    out["condition"] = chain.condition
    return out


def run_gauss(family: str, n: int, certify: bool) -> dict:
    lam, w, d0, e0 = hp.gauss_rule(family, n)
    norm = np.abs(d0).max() + 2 * np.abs(e0).max()
    dr, er = hp.rkpw(lam, w)
    out = {"data_m": max(np.abs(dr - d0).max(), np.abs(er - e0).max()) / norm,
           "minw": float(w.min())}
    out["data_k"] = out["data_m"]
    try:
        d, e = segrocket.jacobi_from_spectrum(lam, w, certify=certify)
    except segrocket.IllConditionedError:
        out["refused"] = "residual"
        return out
    out["ours_m"] = out["ours_k"] = max(np.abs(d - d0).max(), np.abs(e - e0).max()) / norm
    out["violation"] = out["ours_m"] > 1e-12
    return out


def summarise(rows: list[dict]) -> dict:
    refused = Counter(r["refused"] for r in rows if "refused" in r)
    ok = [r for r in rows if "refused" not in r and "no_reference" not in r]

    def worst(key, src):
        vals = [r[key] for r in src]
        return max(vals) if vals else float("nan")

    ratio_m = [r["ours_m"] / max(r["data_m"], EPS) for r in ok]
    ratio_k = [r["ours_k"] / max(r["data_k"], EPS) for r in ok]
    return {"cases": len(rows), "refused": refused, "data_m": worst("data_m", ok),
            "data_k": worst("data_k", ok), "ours_m": worst("ours_m", ok),
            "ours_k": worst("ours_k", ok), "ratio_m": max(ratio_m, default=float("nan")),
            "ratio_k": max(ratio_k, default=float("nan")),
            "violations": sum(bool(r.get("violation")) for r in rows),
            "no_reference": sum("no_reference" in r for r in rows),
            "data_refused": worst("data_m", [r for r in rows if "refused" in r])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4, help="random chains per (family, n)")
    parser.add_argument("--quick", action="store_true", help="small sizes only")
    parser.add_argument("--markdown", action="store_true", help="print a markdown table")
    parser.add_argument("--certify", action="store_true", help="the full certificate")
    args = parser.parse_args()
    sizes = {"uniform": [2, 5, 10, 20, 30, 40, 50, 60], "log3": [2, 5, 10, 15, 20, 25, 40, 60],
             "log5": [5, 10, 20, 40], "log8": [5, 10, 20, 40]}
    weak = [f"weak={c:g}" for c in (1e-3, 1e-5, 1e-8, 1e-10)]
    for fam in weak:
        sizes[fam] = [10, 20, 40]
    gauss = {"legendre": [10, 50, 100, 300], "jacobi": [10, 50, 100, 300],
             "laguerre": [10, 50, 100, 180], "hermite": [10, 50, 100, 200, 300]}
    if args.quick:
        sizes = {f: [n for n in ns if n <= 20] for f, ns in sizes.items()}
        gauss = {f: [n for n in ns if n <= 100] for f, ns in gauss.items()}
    groups: dict[tuple[str, str], list[dict]] = defaultdict(list)
    t0 = time.perf_counter()
    for fam, ns in sizes.items():
        rng = np.random.default_rng(len(fam) * 1009)
        for n in ns:
            # the acceptance ranges get their own rows
            key = (fam, _range_label(fam, n))
            for _ in range(args.seeds):
                groups[key].append(run_chain(fam, n, rng, args.certify))
    for fam, ns in gauss.items():
        for n in ns:
            groups[(f"gauss-{fam}", f"{n}")].append(run_gauss(fam, n, args.certify))
    elapsed = time.perf_counter() - t0
    header = ["family", "n", "cases", "refused by ours (why)", "data limit m / k",
              "ours m / k", "ours / data m / k", "off by more than bound"]
    lines = []
    for (fam, nr), rows in groups.items():
        s = summarise(rows)
        why = ", ".join(f"{c} {r}" for r, c in s["refused"].items()) or "0"
        if s["refused"] and np.isfinite(s["data_refused"]):
            why += f" (data limit up to {s['data_refused']:.1e})"
        if s["no_reference"]:
            why += f"; {s['no_reference']} without a converged reference"
        lines.append([fam, nr, str(s["cases"]), why, f"{s['data_m']:.1e} / {s['data_k']:.1e}",
                      f"{s['ours_m']:.1e} / {s['ours_k']:.1e}",
                      f"{s['ratio_m']:.1f} / {s['ratio_k']:.1f}", str(s["violations"])])
    if args.markdown:
        print("| " + " | ".join(header) + " |")
        print("|" + "|".join(":---" if i < 2 else "---:" for i in range(len(header))) + "|")
        for row in lines:
            print("| " + " | ".join(row) + " |")
    else:
        widths = [max(len(r[i]) for r in [header, *lines]) for i in range(len(header))]
        for row in [header, *lines]:
            print("  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)))
    print(f"\n{sum(len(r) for r in groups.values())} cases in {elapsed:.0f} s; for Gauss data "
          f"'m / k' both mean the error of (d, e) relative to ||J||, and 'off by more than "
          f"bound' counts errors above 1e-12 ||J||.")


def _range_label(fam: str, n: int) -> str:
    if fam == "uniform":
        return "2-60"
    if fam == "log3":
        return "2-25" if n <= 25 else "40-60"
    return "5-40" if fam.startswith("log") else "10-40"


if __name__ == "__main__":
    main()
