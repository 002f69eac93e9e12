"""The wave-based controller (WBC) of Section 4.1 (Eqs. 37-40).

The printed controller matrices are partly garbled (Eq. 39) and D_w (Eq. 38)
is missing. The reconstruction used here is the one consistent with every
legible entry of Eq. 39 and with the WBC literature (O'Connor 2007, 2011).
With ``G(s) = omega^2 / (s^2 + omega s + omega^2)``:

* virtual actuator position ``x0 = x1 + f0 / k0`` (a virtual spring k0
  between the actuator and mass 1);
* the launched wave, one cell in: ``a1 = G (x0 - b0)``;
* the returning wave: ``b0 = G (x1 - a1)``;
* the requested force ``f_r = k0 (r / 2 + b0 - x1)``: launch half the
  reference and absorb the returning wave.

States ``[b0, b0', a1, a1']``, inputs ``[x1, f0, r]`` (Eq. 40), output ``f_r``:
``A_w`` is exactly the printed one; ``B_w = [[0,0,0],[w^2,0,0],[0,0,0],
[w^2, w^2/k0, 0]]`` (the printed B_w has its first two columns swapped
relative to Eq. 40); ``C_w = [k0, 0, 0, 0]``; ``D_w = [-k0, 0, k0/2]``.
The standard tuning is ``omega = sqrt(k1 / m1)`` and ``k0 = k1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .chain import EquivalentChain
from .errors import TuningError

__all__ = ["WBCController", "wbc"]


def _positive(name, value):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TuningError(f"{name} must be a positive finite number, got {value!r}") from None
    if not math.isfinite(x) or x <= 0:
        raise TuningError(f"{name} must be a positive finite number, got {value!r}")
    return x


@dataclass(frozen=True)
class WBCController:
    """4th-order WBC controller ``x_w' = A x_w + B u_w``, ``f_r = C x_w + D u_w``.

    Attributes
    ----------
    omega : float
        Bandwidth of the wave filter G [rad/s].
    k0 : float
        Virtual spring stiffness (force per unit of x1).
    A, B, C, D : ndarray
        Shapes (4, 4), (4, 3), (1, 4), (1, 3); inputs ``[x1, f0, r]``.
    """

    omega: float
    k0: float

    @property
    def A(self):
        w = self.omega
        return np.array([[0.0, 1.0, 0.0, 0.0], [-w * w, -w, -w * w, 0.0],
                         [0.0, 0.0, 0.0, 1.0], [-w * w, 0.0, -w * w, -w]])

    @property
    def B(self):
        w2 = self.omega**2
        return np.array([[0.0, 0.0, 0.0], [w2, 0.0, 0.0], [0.0, 0.0, 0.0],
                         [w2, w2 / self.k0, 0.0]])

    @property
    def C(self):
        return np.array([[self.k0, 0.0, 0.0, 0.0]])

    @property
    def D(self):
        return np.array([[-self.k0, 0.0, self.k0 / 2.0]])

    def to_statespace(self):
        """``scipy.signal.StateSpace`` of the controller (3 inputs, 1 output)."""
        from scipy.signal import StateSpace
        return StateSpace(self.A, self.B, self.C, self.D)

    def transfer_functions(self):
        """``{"x1": (num, den), "f0": ..., "r": ...}``: f_r per input, as polynomials in s."""
        from scipy.signal import ss2tf
        out = {}
        for j, name in enumerate(("x1", "f0", "r")):
            num, den = ss2tf(self.A, self.B, self.C, self.D, input=j)
            out[name] = (np.atleast_1d(np.squeeze(num)), den)
        return out

    def frequency_response(self, s):
        """``(n_s, 3)`` complex array: f_r per unit of x1, f0, r at frequencies s."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        return np.array([(self.C @ np.linalg.solve(si * np.eye(4) - self.A, self.B) + self.D)[0]
                         for si in s])


def wbc(chain: EquivalentChain, *, omega=None, k0=None) -> WBCController:
    """Design the WBC controller for an equivalent chain.

    Parameters
    ----------
    chain : EquivalentChain
    omega : float, optional
        Default ``sqrt(k1 / m1)`` (the paper's tuning).
    k0 : float, optional
        Default ``k1``.

    Returns
    -------
    WBCController

    Raises
    ------
    TuningError
        ``omega`` or ``k0`` not positive and finite, or a chain with no
        spring (n = 1) and no explicit tuning.
    TypeError
        If ``chain`` is not an :class:`EquivalentChain`.

    Examples
    --------
    >>> from segrocket import derive, rocket_chain, wbc
    >>> chain = rocket_chain(derive(3).numeric(), "delta", "alpha1")
    >>> ctrl = wbc(chain)
    >>> round(ctrl.omega, 4), round(ctrl.k0, 4)
    (11.865, 7.8937)
    """
    if not isinstance(chain, EquivalentChain):
        raise TypeError(f"wbc() needs an EquivalentChain (see equivalent_chain, rocket_chain), "
                        f"got {type(chain).__name__}")
    if chain.springs.size == 0 and (omega is None or k0 is None):
        raise TuningError("a one-mass chain has no k1: give omega and k0 explicitly")
    k1, m1 = (chain.springs[0] if chain.springs.size else 0.0), chain.masses[0]
    omega = _positive("omega", math.sqrt(k1 / m1) if omega is None else omega)
    k0 = _positive("k0", k1 if k0 is None else k0)
    return WBCController(omega, k0)
