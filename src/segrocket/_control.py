"""python-control interop (the optional extra ``segrocket[control]``), private.

python-control is imported only inside :func:`import_control`, i.e. when a
``to_control()`` or ``open_loop()`` method is called: ``import segrocket``
and the numeric pipeline never need it.

Signal names follow one convention so that :func:`control.interconnect`
connects the exported parts by name: a rocket's inputs are ``delta, f1..fN``
and its outputs ``alpha1..alphaN``; a chain's input is the chain force ``f0``
and its outputs the positions ``x1..xn`` (``x1`` is the sensor); the WBC
controller reads ``x1, f0, r`` and requests ``f_r``. States are named after
the coordinates, velocities with a ``_dot`` suffix.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["import_control", "statespace", "second_order", "velocity_names"]

#: What to install when python-control is missing.
INSTALL = "pip install 'segrocket[control]'  (or: pip install control)"


def import_control() -> Any:
    """The ``control`` module, or an ImportError that says how to install it."""
    try:
        import control
    except ImportError as exc:
        raise ImportError(f"python-control is needed for to_control() and open_loop(): "
                          f"{INSTALL}") from exc
    return control


def statespace(A: npt.ArrayLike, B: npt.ArrayLike, C: npt.ArrayLike, D: npt.ArrayLike, *,
               inputs: Sequence[str], outputs: Sequence[str], states: Sequence[str],
               name: str, dt: float = 0.0) -> Any:
    """A named ``control.StateSpace`` (continuous time, or discrete of step ``dt`` > 0)."""
    control = import_control()
    return control.ss(np.asarray(A, dtype=float), np.asarray(B, dtype=float),
                      np.asarray(C, dtype=float), np.asarray(D, dtype=float), dt,
                      inputs=list(inputs), outputs=list(outputs), states=list(states),
                      name=name)


def second_order(stiffness: npt.ArrayLike, inputs: npt.ArrayLike, outputs: npt.ArrayLike,
                 damping: npt.ArrayLike | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of ``q'' + R q' + S q = G u``, ``y = H q`` with states ``[q, q']``.

    ``stiffness`` is ``S`` (n, n) (``M^-1 K`` for a mechanical system),
    ``damping`` ``R`` (``M^-1 D``; zero if None), ``inputs`` is ``G`` (n, p) and
    ``outputs`` ``H`` (r, n).
    """
    S = np.asarray(stiffness, dtype=float)
    G = np.asarray(inputs, dtype=float)
    H = np.asarray(outputs, dtype=float)
    n = S.shape[0]
    R = np.zeros((n, n)) if damping is None else np.asarray(damping, dtype=float)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-S, -R]])
    B = np.vstack([np.zeros_like(G), G])
    C = np.hstack([H, np.zeros_like(H)])
    return A, B, C, np.zeros((H.shape[0], G.shape[1]))


def velocity_names(coordinates: Sequence[str]) -> tuple[str, ...]:
    """``("theta", "phi1")`` -> ``("theta", "phi1", "theta_dot", "phi1_dot")``."""
    return (*coordinates, *(f"{q}_dot" for q in coordinates))
