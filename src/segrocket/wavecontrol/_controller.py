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
from typing import Any

import numpy as np
import numpy.typing as npt

from .._errors import TuningError
from .._validation import FloatArray, check_scales, check_type, positive_number
from ..core._chain import EquivalentChain

__all__ = ["WBCController", "wbc"]


@dataclass(frozen=True)
class WBCController:
    """4th-order WBC controller ``x_w' = A x_w + B u_w``, ``f_r = C x_w + D u_w``.

    Made by :func:`wbc`; the tuning values are checked on construction.

    Attributes
    ----------
    omega : float
        Bandwidth of the wave filter G [rad/s].
    k0 : float
        Virtual spring stiffness (force per unit of x1).
    A, B, C, D : ndarray
        Shapes (4, 4), (4, 3), (1, 4), (1, 3); inputs ``[x1, f0, r]``.

    See Also
    --------
    wbc, close_loop

    Examples
    --------
    >>> from segrocket import WBCController
    >>> ctrl = WBCController(omega=2.0, k0=3.0)
    >>> ctrl.D.tolist()  # f_r = k0 (r/2 - x1) + k0 b0
    [[-3.0, 0.0, 1.5]]
    """

    omega: float
    k0: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "omega", positive_number("omega", self.omega, error=TuningError))
        object.__setattr__(self, "k0", positive_number("k0", self.k0, error=TuningError))
        check_scales(f"the controller (omega = {self.omega:.3g}, k0 = {self.k0:.3g})",
                     [("omega^2", self.omega, 2), ("k0", self.k0, 1), ("1/k0", self.k0, -1)],
                     error=TuningError)

    @property
    def A(self) -> FloatArray:
        """State matrix (4, 4), as printed in Eq. 39."""
        w = self.omega
        return np.array([[0.0, 1.0, 0.0, 0.0], [-w * w, -w, -w * w, 0.0],
                         [0.0, 0.0, 0.0, 1.0], [-w * w, 0.0, -w * w, -w]])

    @property
    def B(self) -> FloatArray:
        """Input matrix (4, 3) for ``[x1, f0, r]``."""
        w2 = self.omega**2
        return np.array([[0.0, 0.0, 0.0], [w2, 0.0, 0.0], [0.0, 0.0, 0.0],
                         [w2, w2 / self.k0, 0.0]])

    @property
    def C(self) -> FloatArray:
        """Output matrix (1, 4)."""
        return np.array([[self.k0, 0.0, 0.0, 0.0]])

    @property
    def D(self) -> FloatArray:
        """Feedthrough (1, 3)."""
        return np.array([[-self.k0, 0.0, self.k0 / 2.0]])

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": "WBCController", "omega": ..., "k0": ...}`` (strict JSON).

        Returns
        -------
        dict

        See Also
        --------
        from_dict

        Examples
        --------
        >>> from segrocket import WBCController
        >>> WBCController(omega=2.0, k0=3.0).to_dict()
        {'kind': 'WBCController', 'omega': 2.0, 'k0': 3.0}
        """
        return {"kind": "WBCController", "omega": float(self.omega), "k0": float(self.k0)}

    @classmethod
    def from_dict(cls, data: Any) -> WBCController:
        """The controller written by :meth:`to_dict` (the tuning is checked again).

        Parameters
        ----------
        data : mapping
            A parsed :meth:`to_dict`.

        Returns
        -------
        WBCController

        Raises
        ------
        ArgumentTypeError
            ``data`` not a mapping.
        DataError
            A missing key or another ``kind``.
        TuningError
            ``omega`` or ``k0`` not positive finite numbers.

        See Also
        --------
        to_dict

        Examples
        --------
        >>> from segrocket import WBCController
        >>> WBCController.from_dict({"kind": "WBCController", "omega": 2.0, "k0": 3.0}).k0
        3.0
        """
        from .._io import check_kind, field
        data = check_kind(data, "WBCController")
        return cls(omega=field(data, "omega", "WBCController"),
                   k0=field(data, "k0", "WBCController"))

    def to_statespace(self) -> Any:
        """``scipy.signal.StateSpace`` of the controller (3 inputs, 1 output)."""
        from scipy.signal import StateSpace
        return StateSpace(self.A, self.B, self.C, self.D)

    def to_control(self) -> Any:
        """The controller as a named ``control.StateSpace`` (python-control).

        States ``b0, b0_dot, a1, a1_dot``; inputs ``x1`` (the measured
        position of mass 1), ``f0`` (the applied actuator force) and ``r``
        (the reference); output ``f_r`` (the requested force); system name
        ``"wbc"``. With an ideal actuator ``f0 = f_r``: connect the output to
        the plant's ``f0`` and to the controller's own ``f0`` input (the WBC
        feedthrough from ``f0`` is zero, so there is no algebraic loop).

        Returns
        -------
        control.StateSpace

        Raises
        ------
        ImportError
            If python-control is not installed (``pip install 'segrocket[control]'``).

        See Also
        --------
        segrocket.EquivalentChain.to_control, segrocket.ClosedLoop.to_control,
        segrocket.ClosedLoop.open_loop

        Examples
        --------
        >>> import control, numpy as np
        >>> from segrocket import chain_plant, close_loop, equivalent_chain, wbc
        >>> chain = equivalent_chain([0.0, 2.0], [0.5, 0.5], [1.0, 1.0])
        >>> ideal = control.ss([], [], [], [[1.0]], inputs="f_r", outputs="f0", name="actuator")
        >>> loop = control.interconnect([chain.to_control(), wbc(chain).to_control(), ideal],
        ...                             inputs="r", outputs=["x1", "x2"])  # connected by name
        >>> bool(np.allclose(loop.A, close_loop(chain_plant(chain), wbc(chain)).A, atol=1e-12))
        True
        """
        from .._control import statespace
        return statespace(self.A, self.B, self.C, self.D, inputs=("x1", "f0", "r"),
                          outputs=("f_r",), states=("b0", "b0_dot", "a1", "a1_dot"), name="wbc")

    def _repr_html_(self) -> str:
        from .._display import html_matrix, html_table
        rows: list[list[object]] = [
            ["quantity", "value"],
            ["ω, bandwidth of G(s) = ω²/(s² + ωs + ω²) [rad/s]", f"{self.omega:.6g}"],
            ["k0, virtual spring [force per unit of x1]", f"{self.k0:.6g}"],
            ["f_r", "k0 (r/2 + b0 − x1), a1 = G (x1 + f0/k0 − b0), b0 = G (x1 − a1)"]]
        states, inputs = ("b0", "b0'", "a1", "a1'"), ("x1", "f0", "r")
        return (html_table(rows, "WBCController (Eqs. 37-40): x_w' = A x_w + B [x1, f0, r], "
                                 "f_r = C x_w + D [x1, f0, r]")
                + "<p>A, B</p>" + html_matrix(np.hstack([self.A, self.B]), states,
                                              (*states, *inputs))
                + "<p>C, D</p>" + html_matrix(np.hstack([self.C, self.D]), ("f_r",),
                                              (*states, *inputs)))

    def transfer_functions(self) -> dict[str, tuple[FloatArray, FloatArray]]:
        """``{"x1": (num, den), "f0": ..., "r": ...}``: f_r per input, as polynomials in s."""
        from scipy.signal import ss2tf
        out: dict[str, tuple[FloatArray, FloatArray]] = {}
        for j, name in enumerate(("x1", "f0", "r")):
            num, den = ss2tf(self.A, self.B, self.C, self.D, input=j)
            out[name] = (np.atleast_1d(np.squeeze(num)), den)
        return out

    def frequency_response(self, s: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """``(n_s, 3)`` complex array: f_r per unit of x1, f0, r at frequencies s."""
        s_arr = np.atleast_1d(np.asarray(s, dtype=complex))
        return np.array([(self.C @ np.linalg.solve(si * np.eye(4) - self.A, self.B) + self.D)[0]
                         for si in s_arr])


def wbc(chain: EquivalentChain, *, omega: float | None = None,
        k0: float | None = None) -> WBCController:
    r"""Design the WBC controller for an equivalent chain.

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
        ``omega`` or ``k0`` not positive finite real numbers (or so extreme
        that ``omega^2``, ``k0`` and ``omega^2 / k0`` leave the double range),
        or a chain with no spring (n = 1) and no explicit tuning.
    ArgumentTypeError
        If ``chain`` is not an :class:`EquivalentChain`.

    See Also
    --------
    close_loop, simulate

    Notes
    -----
    The actuator is modelled as the virtual position :math:`x_0 = x_1 + f_0/k_0`
    of a spring :math:`k_0` on mass 1 of the chain. The controller launches the
    wave :math:`a_1 = G(x_0 - b_0)`, measures the returning wave
    :math:`b_0 = G(x_1 - a_1)` and requests the force

    .. math::

        f_r = k_0 \left(\frac{r}{2} + b_0 - x_1\right), \qquad
        G(s) = \frac{\omega^2}{s^2 + \omega s + \omega^2},

    with the paper's tuning :math:`\omega = \sqrt{k_1/m_1}`, :math:`k_0 = k_1`
    unless ``omega`` or ``k0`` are given.

    References
    ----------
    Section 4.1, Eqs. 37-40 of the paper; W. J. O'Connor, "Wave-like
    modelling of cascaded, lumped, flexible systems with an arbitrarily
    moving boundary", J. Sound Vib. 330 (2011) 3070-3083.

    Examples
    --------
    >>> from segrocket import derive, rocket_chain, wbc
    >>> chain = rocket_chain(derive(3).numeric(), "delta", "alpha1")
    >>> ctrl = wbc(chain)
    >>> round(ctrl.omega, 4), round(ctrl.k0, 4)
    (11.865, 7.8937)
    """
    check_type("chain", chain, EquivalentChain, " (see equivalent_chain, rocket_chain)")
    if chain.springs.size == 0 and (omega is None or k0 is None):
        raise TuningError("a one-mass chain has no k1: give omega and k0 explicitly")
    k1 = float(chain.springs[0]) if chain.springs.size else 0.0
    m1 = float(chain.masses[0])
    return WBCController(math.sqrt(k1 / m1) if omega is None else omega,
                         k1 if k0 is None else k0)
