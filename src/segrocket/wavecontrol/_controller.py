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

:class:`LinearController` is the interface every controller of a loop has (the
WBC and the baselines of :mod:`segrocket.wavecontrol._baselines`): a linear
system from ``[x1, f0, r]`` to ``f_r``, which :func:`close_loop`, the margins
and the step responses read only through ``A, B, C, D``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import FrozenInstanceError, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .._errors import DataError, TuningError
from .._validation import (
    FloatArray,
    FrozenDict,
    as_finite_matrix,
    check_scales,
    check_type,
    positive_number,
    readonly,
)
from ..core._chain import EquivalentChain

__all__ = ["LinearController", "WBCController", "wbc", "controller_from_dict"]

#: The controller's inputs, in order: the reading of mass 1, the applied force, the reference.
INPUTS = ("x1", "f0", "r")


class LinearController:
    """A linear controller ``x_c' = A x_c + B [x1, f0, r]``, ``f_r = C x_c + D [x1, f0, r]``.

    The interface of every controller :func:`close_loop` accepts: it reads the
    chain's first-mass position ``x1``, the applied chain force ``f0`` and the
    reference ``r`` and requests the chain force ``f_r``. Immutable; the
    matrices are read-only arrays. :class:`WBCController` is one;
    :func:`pd_controller` and :func:`lqg_controller` make others.

    Parameters
    ----------
    A : array_like, shape (n_c, n_c)
        State matrix (``n_c >= 0`` states).
    B : array_like, shape (n_c, 3)
        Input matrix for ``[x1, f0, r]``.
    C : array_like, shape (1, n_c)
        Output matrix.
    D : array_like, shape (1, 3)
        Feedthrough from ``[x1, f0, r]``.
    name : str, default "controller"
        System name (also of :meth:`to_control`).
    states : sequence of str, optional
        State names (default ``x_c1, x_c2, ...``).
    parameters : mapping of str to float, optional
        The design values (gains, weights) the controller was made from.

    Raises
    ------
    ShapeError
        Matrices of inconsistent shapes.
    DataError
        Non-finite entries, or ``states`` of the wrong length.
    ArgumentTypeError
        Non-numeric matrices.

    See Also
    --------
    WBCController, pd_controller, lqg_controller, close_loop

    Examples
    --------
    A static proportional controller ``f_r = 2 (r - x1)`` (no states):

    >>> import numpy as np
    >>> from segrocket import LinearController
    >>> ctrl = LinearController(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((1, 0)),
    ...                         [[-2.0, 0.0, 2.0]], name="p")
    >>> ctrl.order, ctrl.D.tolist()
    (0, [[-2.0, 0.0, 2.0]])
    """

    kind = "LinearController"
    _A: FloatArray
    _B: FloatArray
    _C: FloatArray
    _D: FloatArray
    _name: str
    _states: tuple[str, ...]
    _parameters: Mapping[str, float]

    def __init__(self, A: Any, B: Any, C: Any, D: Any, *, name: str = "controller",
                 states: Any = None, parameters: Mapping[str, float] | None = None) -> None:
        Am = as_finite_matrix("A", np.zeros((0, 0)) if np.size(A) == 0 else A, (None, None))
        n = Am.shape[0]
        Am = as_finite_matrix("A", Am, (n, n))
        Bm = as_finite_matrix("B", np.zeros((n, 3)) if n == 0 else B, (n, 3))
        Cm = as_finite_matrix("C", np.zeros((1, 0)) if n == 0 else C, (1, n))
        Dm = as_finite_matrix("D", D, (1, 3))
        names = tuple(f"x_c{i + 1}" for i in range(n)) if states is None else tuple(
            str(x) for x in states)
        if len(names) != n:
            raise DataError(f"states must name the {n} controller states, got {len(names)}")
        for key, value in (("_A", Am), ("_B", Bm), ("_C", Cm), ("_D", Dm)):
            object.__setattr__(self, key, readonly(value))
        object.__setattr__(self, "_name", str(name))
        object.__setattr__(self, "_states", names)
        object.__setattr__(self, "_parameters", FrozenDict(
            {str(k): float(v) for k, v in (parameters or {}).items()}))

    def __setattr__(self, key: str, value: Any) -> None:
        raise FrozenInstanceError(f"cannot assign to field {key!r}")

    def __delattr__(self, key: str) -> None:
        raise FrozenInstanceError(f"cannot delete field {key!r}")

    @property
    def A(self) -> FloatArray:
        """State matrix (n_c, n_c)."""
        return self._A

    @property
    def B(self) -> FloatArray:
        """Input matrix (n_c, 3) for ``[x1, f0, r]``."""
        return self._B

    @property
    def C(self) -> FloatArray:
        """Output matrix (1, n_c)."""
        return self._C

    @property
    def D(self) -> FloatArray:
        """Feedthrough (1, 3) from ``[x1, f0, r]``."""
        return self._D

    @property
    def name(self) -> str:
        """System name of :meth:`to_control`."""
        return self._name

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the controller states."""
        return self._states

    @property
    def parameters(self) -> Mapping[str, float]:
        """The design values the controller was made from."""
        return self._parameters

    @property
    def order(self) -> int:
        """Number of controller states ``n_c``."""
        return int(self.A.shape[0])

    def describe(self) -> str:
        """One line: the kind of controller and its design values."""
        values = ", ".join(f"{k} = {v:.6g}" for k, v in self.parameters.items())
        return f"{self.name} ({self.order} states{', ' + values if values else ''})"

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": "LinearController", "name", "A", "B", "C", "D", "states",
        "parameters"}`` (strict JSON).

        Returns
        -------
        dict

        See Also
        --------
        from_dict

        Examples
        --------
        >>> from segrocket import LinearController
        >>> ctrl = LinearController([[-1.0]], [[1.0, 0.0, 0.0]], [[2.0]], [[0.0, 0.0, 1.0]])
        >>> LinearController.from_dict(ctrl.to_dict()).A.tolist()
        [[-1.0]]
        """
        from .._io import encode
        return {"kind": self.kind, "name": self.name,
                **{k: encode(getattr(self, k)) for k in ("A", "B", "C", "D")},
                "states": list(self.state_names),
                "parameters": {k: float(v) for k, v in self.parameters.items()}}

    @classmethod
    def from_dict(cls, data: Any) -> LinearController:
        """The controller written by :meth:`to_dict` (checked again).

        Parameters
        ----------
        data : mapping
            A parsed :meth:`to_dict`.

        Returns
        -------
        LinearController

        Raises
        ------
        ArgumentTypeError
            ``data`` not a mapping.
        DataError
            A missing key, another ``kind`` or bad matrices.

        See Also
        --------
        to_dict

        Examples
        --------
        >>> from segrocket import LinearController
        >>> ctrl = LinearController([[-1.0]], [[1.0, 0.0, 0.0]], [[2.0]], [[0.0, 0.0, 1.0]],
        ...                         name="lag")
        >>> LinearController.from_dict(ctrl.to_dict()).name
        'lag'
        """
        from .._io import check_kind, decode_array, field, names
        kind = "LinearController"
        data = check_kind(data, kind)
        mats = [np.zeros((0, 0)) if field(data, k, kind) == [] else   # no states
                decode_array(k, field(data, k, kind), 2) for k in ("A", "B", "C", "D")]
        params = field(data, "parameters", kind)
        if not isinstance(params, Mapping):
            raise DataError(f"{kind}: parameters must be a mapping, got {params!r}")
        return LinearController(*mats, name=str(field(data, "name", kind)),
                                states=names(data, "states", kind), parameters=params)

    def to_statespace(self) -> Any:
        """``scipy.signal.StateSpace`` of the controller (3 inputs, 1 output)."""
        from scipy.signal import StateSpace
        return StateSpace(self.A, self.B, self.C, self.D)

    def to_control(self) -> Any:
        """The controller as a named ``control.StateSpace`` (python-control).

        Inputs ``x1, f0, r``, output ``f_r``, the states :attr:`state_names`,
        system name :attr:`name`.

        Returns
        -------
        control.StateSpace

        Raises
        ------
        ImportError
            If python-control is not installed (``pip install 'segrocket[control]'``).

        See Also
        --------
        segrocket.ClosedLoop.to_control

        Examples
        --------
        >>> from segrocket import LinearController
        >>> ctrl = LinearController([[-1.0]], [[1.0, 0.0, 0.0]], [[2.0]], [[0.0, 0.0, 1.0]])
        >>> ctrl.to_control().input_labels
        ['x1', 'f0', 'r']
        """
        from .._control import statespace
        return statespace(self.A, self.B, self.C, self.D, inputs=INPUTS, outputs=("f_r",),
                          states=self.state_names, name=self.name)

    def transfer_functions(self) -> dict[str, tuple[FloatArray, FloatArray]]:
        """``{"x1": (num, den), "f0": ..., "r": ...}``: f_r per input, as polynomials in s."""
        from scipy.signal import ss2tf
        out: dict[str, tuple[FloatArray, FloatArray]] = {}
        for j, name in enumerate(INPUTS):
            if self.order == 0:
                out[name] = (np.array([float(self.D[0, j])]), np.array([1.0]))
                continue
            num, den = ss2tf(self.A, self.B, self.C, self.D, input=j)
            out[name] = (np.atleast_1d(np.squeeze(num)), den)
        return out

    def frequency_response(self, s: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """``(n_s, 3)`` complex array: f_r per unit of x1, f0, r at frequencies s."""
        s_arr = np.atleast_1d(np.asarray(s, dtype=complex))
        eye = np.eye(self.order)
        return np.array([(self.C @ np.linalg.solve(si * eye - self.A, self.B) + self.D)[0]
                         if self.order else self.D[0].astype(complex) for si in s_arr])

    def __repr__(self) -> str:
        return f"LinearController({self.describe()}; inputs x1, f0, r; output f_r)"

    def _repr_html_(self) -> str:
        from .._display import html_matrix, html_table
        rows: list[list[object]] = [["quantity", "value"]]
        rows += [[k, f"{v:.6g}"] for k, v in self.parameters.items()]
        states = self.state_names
        return (html_table(rows, f"{self.name}: x_c' = A x_c + B [x1, f0, r], "
                                 f"f_r = C x_c + D [x1, f0, r] ({self.order} states)")
                + "<p>A, B</p>" + html_matrix(np.hstack([self.A, self.B]), states,
                                              (*states, *INPUTS))
                + "<p>C, D</p>" + html_matrix(np.hstack([self.C, self.D]), ("f_r",),
                                              (*states, *INPUTS)))


def controller_from_dict(data: Any) -> LinearController:
    """The controller of a parsed ``to_dict()``, by its ``kind`` (WBC or linear)."""
    if isinstance(data, Mapping) and data.get("kind") == "WBCController":
        return WBCController.from_dict(data)
    return LinearController.from_dict(data)


@dataclass(frozen=True)
class WBCController(LinearController):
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
    wbc, close_loop, LinearController

    Examples
    --------
    >>> from segrocket import WBCController
    >>> ctrl = WBCController(omega=2.0, k0=3.0)
    >>> ctrl.D.tolist()  # f_r = k0 (r/2 - x1) + k0 b0
    [[-3.0, 0.0, 1.5]]
    """

    omega: float
    k0: float
    kind = "WBCController"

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
        return super().to_control()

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

    @property
    def name(self) -> str:
        """System name ``"wbc"``."""
        return "wbc"

    @property
    def state_names(self) -> tuple[str, ...]:
        """``("b0", "b0_dot", "a1", "a1_dot")``."""
        return ("b0", "b0_dot", "a1", "a1_dot")

    @property
    def parameters(self) -> Mapping[str, float]:
        """``{"omega": ..., "k0": ...}``."""
        return FrozenDict({"omega": float(self.omega), "k0": float(self.k0)})

    @property
    def order(self) -> int:
        """4."""
        return 4

    def __repr__(self) -> str:
        return f"WBCController(omega={self.omega!r}, k0={self.k0!r})"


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
