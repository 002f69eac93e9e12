"""Benchmark of the equivalent chain: this checkout against a baseline revision, same process.

``segrocket.rocket_chain(rocket, "delta", "alpha1", modal=modal)`` (the modal form
computed once, outside the timing) for N = 3 (Table 1), and for N = 24 and 40 the Table 1
vehicle split into N segments (``split`` of bench/simulate.py, derived with
``method="closed-form"``). The baseline is the package as it was at ``--baseline`` (a git
revision, default the commit before the batched kernels), extracted by ``git archive``
into a temporary directory under the name ``segrocket_baseline`` and imported next to
the checked-out one, so both run in the same process under the same load. Best of
``--repeat`` calls each, interleaved. Also compares the chains: ``same`` when every
array and number is ``==`` (the batched kernels alone change nothing); since the chain is
assembled in the platform's long double (``segrocket.core._jacobi.WIDE``) the masses and
springs differ from a double assembly by that assembly's error: the column gives the
largest relative difference and whether it is within the baseline chain's own
``error_bound``.

    python bench/chain_speed.py [--repeat 7] [--baseline cc075d1]
"""

from __future__ import annotations

import argparse
import importlib
import io
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

import segrocket
from segrocket.core._modal import modal_form

sys.path.insert(0, str(Path(__file__).parent))
from simulate import split


def baseline_package(revision: str, target: Path) -> Any:
    """Import ``src/segrocket`` at ``revision`` as the package ``segrocket_baseline``."""
    root = Path(__file__).resolve().parents[1]
    data = subprocess.run(["git", "-C", str(root), "archive", revision, "src/segrocket"],
                          check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(target, filter="data")
    package = target / "segrocket_baseline"
    (target / "src" / "segrocket").rename(package)
    init = package / "__init__.py"  # its lazy names are absolute module paths
    init.write_text(init.read_text().replace('"segrocket.', '"segrocket_baseline.'))
    sys.path.insert(0, str(target))
    return importlib.import_module("segrocket_baseline")


def same_chain(a: Any, b: Any) -> bool:
    """Every array and number of two chains equal (``==``; NaN equal to NaN)."""
    arrays = ("eigenvalues", "masses", "springs", "d", "e", "U", "a", "P")
    numbers = ("ground_spring", "sign", "condition", "error_bound")
    return (all(np.array_equal(getattr(a, k), getattr(b, k)) for k in arrays)
            and all(getattr(a, k) == getattr(b, k) for k in numbers)
            and dict(a.residuals) == dict(b.residuals))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--baseline", default="cc075d1")
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 24, 40])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = baseline_package(args.baseline, Path(tmp))
        print(f"{'N':>3} | {'baseline ms':>11} | {'now ms':>8} | {'speed-up':>8} | "
              f"chains: same, or max relative difference (within the baseline's bound)")
        for N in args.sizes:
            if N == 3:
                rocket = segrocket.derive(3).numeric()
                old_rocket = old.derive(3).numeric()
            else:
                rocket = segrocket.derive(N, method="closed-form", cache=False).numeric(split(N))
                old_rocket = old.derive(N, method="closed-form", cache=False).numeric(split(N))
            modal = modal_form(rocket)
            old_modal = old.modal_form(old_rocket)
            calls = {"old": (old.rocket_chain, old_rocket, old_modal),
                     "new": (segrocket.rocket_chain, rocket, modal)}
            best = dict.fromkeys(calls, np.inf)
            out = {k: f(r, "delta", "alpha1", modal=m) for k, (f, r, m) in calls.items()}
            for _ in range(args.repeat):
                for k, (f, r, m) in calls.items():
                    t = time.perf_counter()
                    f(r, "delta", "alpha1", modal=m)
                    best[k] = min(best[k], time.perf_counter() - t)
            same = (np.array_equal(modal.eigenvalues, old_modal.eigenvalues)
                    and same_chain(out["old"], out["new"]))
            a, b = out["new"], out["old"]
            diff = max(float(np.max(np.abs(a.masses - b.masses) / b.masses)),
                       float(np.max(np.abs(a.springs - b.springs) / b.springs)))
            verdict = ("same" if same else
                       f"{diff:.1e} ({'within' if diff <= b.error_bound else 'BEYOND'} "
                       f"{b.error_bound:.1e})")
            print(f"{N:>3} | {best['old'] * 1e3:>11.2f} | {best['new'] * 1e3:>8.2f} | "
                  f"{best['old'] / best['new']:>8.2f} | {verdict}")


if __name__ == "__main__":
    main()
