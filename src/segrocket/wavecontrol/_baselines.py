"""Baseline controllers for comparison with WBC: a filtered PD and an LQG, on the same chain.

Both are :class:`~segrocket.LinearController` s from ``[x1, f0, r]`` to the requested chain
force ``f_r``, so :func:`close_loop`, the margins and the step responses treat them exactly
as they treat the WBC controller (one loop assembly, one margin search, one step response).

* :func:`pd_controller`: ``f_r = kp (r - x1) - kd s / (tau s + 1) x1`` (the derivative on
  the reading only, filtered; no derivative kick from a reference step). On a plant with a
  rigid mode the only equilibrium has ``f0 = 0``, so ``x1 = r``: the step settles where the
  WBC step settles.
* :func:`lqg_controller`: LQR state feedback ``f_r = -K x_hat + N r`` with a Kalman
  estimator ``x_hat' = A x_hat + B f0 + L (x1 - C x_hat)`` from the single sensor ``x1``
  and the applied force ``f0``, on the design model: the equivalent chain of the pair (the
  rigid mode and, with ``modes``, the first elastic modes of the reduced model
  :func:`rocket_chain` is built on). The chain is a realisation of that model's ``x1 /
  f0`` transfer function, and the weights below depend only on that transfer function
  (output weight ``q x1^2``, input noise on ``f0``), so the controller's transfer function
  is that of the LQG designed on the reduced model itself in any coordinates.
  ``N = -1 / (C (A - B K)^-1 B)`` makes the design loop's DC gain 1.

References
----------
G. F. Franklin, J. D. Powell and A. Emami-Naeini, *Feedback Control of Dynamic Systems*,
8th ed., Pearson 2019, Sec. 4.3 (PD control, the filtered derivative) and Secs. 7.6-7.9
(LQR, estimator design, reference input by a feedforward gain ``N``);
K. J. Astrom and T. Hagglund, *Advanced PID Control*, ISA 2006, Sec. 3.3 (derivative
filter ``Td / N``, N = 2..20);
B. D. O. Anderson and J. B. Moore, *Optimal Control: Linear Quadratic Methods*,
Prentice Hall 1990, Chs. 3 and 8 (LQR and LQG);
S. Skogestad and I. Postlethwaite, *Multivariable Feedback Control*, 2nd ed., Wiley 2005,
Sec. 9.2 (the LQG controller ``A - B K - L C``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._errors import TuningError
from .._validation import check_type, positive_number
from ..core._chain import EquivalentChain
from ..core._rocket_chain import rocket_chain
from ..core._weights import BlendSpec
from ..model._numeric import NumericRocket
from ._controller import LinearController
from ._plant import chain_plant

__all__ = ["pd_controller", "lqg_controller", "design_model", "DERIVATIVE_FILTER"]

#: The derivative filter's default ``N``: ``tau = (kd / kp) / N``.
DERIVATIVE_FILTER = 10.0


def _chain(model: Any, input: BlendSpec | None, output: BlendSpec | None,
           modes: int | None) -> EquivalentChain:
    """The design chain of a chain or of a rocket's pair."""
    if isinstance(model, EquivalentChain):
        if input is not None or output is not None or modes is not None:
            raise TuningError("give input, output and modes with a rocket model only; an "
                              "EquivalentChain is already the design model of its pair")
        return model
    check_type("model", model, (NumericRocket, EquivalentChain),
               " (a design rocket with its pair, or its chain)")
    if input is None or output is None:
        raise TuningError("a rocket model needs its input and output (the pair of the chain)")
    return rocket_chain(model, input, output, modes=modes)


def design_model(chain: EquivalentChain) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` of the chain from the force ``f0`` to the reading ``x1``, states
    ``[x, x']``."""
    plant = chain_plant(chain)
    n = plant.n
    MK = np.linalg.solve(plant.M, np.column_stack([plant.K, plant.b]))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-MK[:, :n], np.zeros((n, n))]])
    B = np.concatenate([np.zeros(n), MK[:, n]])[:, None]
    C = np.concatenate([plant.c, np.zeros(n)])[None, :]
    return A, B, C


def pd_controller(chain: EquivalentChain, kp: float | None = None, kd: float | None = None,
                  *, bandwidth: float | None = None, damping: float = 0.7,
                  tau: float | None = None) -> LinearController:
    r"""A PD controller on the chain's reading, with a filtered derivative.

    .. math::

        f_r = k_p (r - x_1) - k_d \frac{s}{\tau s + 1} x_1

    Parameters
    ----------
    chain : EquivalentChain
        The design chain (:func:`rocket_chain`); its total mass sets the gains given by
        ``bandwidth``.
    kp, kd : float, optional
        Proportional [force per unit of x1] and derivative [force s per unit of x1] gains,
        both > 0; give both, or ``bandwidth`` instead.
    bandwidth : float, optional
        [rad/s]: the rigid-body design ``kp = m w^2``, ``kd = 2 damping m w`` (``m`` the
        chain's total mass): the rigid chain's closed loop then has the natural frequency
        ``w`` and the damping ratio ``damping``.
    damping : float, default 0.7
        Damping ratio of the rigid-body design (with ``bandwidth`` only), > 0.
    tau : float, optional
        Derivative filter time constant [s] > 0; default ``(kd / kp) / 10``.

    Returns
    -------
    LinearController
        One state (the filter); name ``"pd"``; parameters ``kp, kd, tau``.

    Raises
    ------
    TuningError
        Gains or time constants not positive finite numbers, or both or neither of
        ``(kp, kd)`` and ``bandwidth``.
    ArgumentTypeError
        ``chain`` not an EquivalentChain.

    See Also
    --------
    lqg_controller, wbc, close_loop, tuning_frontier

    Notes
    -----
    With the filter state ``z' = (x1 - z) / tau`` the derivative term is ``(x1 - z) /
    tau``, so ``A = -1/tau``, ``B = [1/tau, 0, 0]``, ``C = kd / tau`` and ``D = [-kp -
    kd/tau, 0, kp]``. The controller does not read the applied force.

    References
    ----------
    Franklin, Powell and Emami-Naeini, *Feedback Control of Dynamic Systems*, 8th ed.
    (2019), Sec. 4.3; Astrom and Hagglund, *Advanced PID Control* (2006), Sec. 3.3.

    Examples
    --------
    >>> from segrocket import close_loop, derive, pd_controller, rocket_chain, rocket_plant
    >>> from segrocket import step_response
    >>> vega = derive(3).numeric()
    >>> chain = rocket_chain(vega, "delta", "alpha1")
    >>> ctrl = pd_controller(chain, bandwidth=2.0)
    >>> ctrl.order, round(ctrl.parameters["kp"] / float(chain.masses.sum()), 6)
    (1, 4.0)
    >>> resp = step_response(close_loop(rocket_plant(vega, chain), ctrl))
    >>> resp.stable, round(float(resp.final["x1"]), 9)
    (True, 1.0)
    """
    check_type("chain", chain, EquivalentChain, " (see rocket_chain)")
    if bandwidth is not None:
        if kp is not None or kd is not None:
            raise TuningError("give either kp and kd or bandwidth, not both")
        w = positive_number("bandwidth", bandwidth, error=TuningError, unit="rad/s")
        zeta = positive_number("damping", damping, error=TuningError)
        m = float(np.sum(chain.masses))
        kp, kd = m * w * w, 2.0 * zeta * m * w
    elif kp is None or kd is None:
        raise TuningError("give kp and kd (both), or bandwidth")
    kp = positive_number("kp", kp, error=TuningError)
    kd = positive_number("kd", kd, error=TuningError)
    tau = (kd / kp / DERIVATIVE_FILTER if tau is None
           else positive_number("tau", tau, error=TuningError, unit="s"))
    if not math.isfinite(kd / tau) or not math.isfinite(1.0 / tau):
        raise TuningError(f"kd / tau = {kd:g} / {tau:g} leaves the double range")
    return LinearController([[-1.0 / tau]], [[1.0 / tau, 0.0, 0.0]], [[kd / tau]],
                            [[-kp - kd / tau, 0.0, kp]], name="pd", states=("x1_filtered",),
                            parameters={"kp": kp, "kd": kd, "tau": tau})


def lqg_controller(model: NumericRocket | EquivalentChain, input: BlendSpec | None = None,
                   output: BlendSpec | None = None, *, r: float, v: float, q: float = 1.0,
                   w: float = 1.0, modes: int | None = None) -> LinearController:
    r"""An LQG controller (LQR and a Kalman estimator) on the pair's design model.

    The regulator minimises :math:`\int (q x_1^2 + r f_0^2)\,dt` on the design model
    ``x' = A x + B f0``, ``x1 = C x``; the estimator is the Kalman filter for a white
    force noise of intensity ``w`` on ``f0`` and a white sensor noise of intensity ``v``
    on ``x1``. The controller is

    .. math::

        \hat x' = A \hat x + B f_0 + L (x_1 - C \hat x), \qquad
        f_r = -K \hat x + N r, \quad N = \frac{-1}{C (A - B K)^{-1} B},

    with ``K = control.lqr(A, B, q C^T C, r)`` and ``L = control.lqe(A, B, C, w, v)``.

    Parameters
    ----------
    model : NumericRocket or EquivalentChain
        The design rocket (with ``input``, ``output`` and ``modes``: its chain is built by
        :func:`rocket_chain`), or the design chain itself.
    input, output : str or mapping of str to float, optional
        The pair, with a rocket model.
    r : float
        Control weight > 0 [1 / force^2 in the chain's units, with ``q``]. For the rigid
        chain of total mass ``m`` the regulator's bandwidth is about ``(q / (r m^2))^(1/4)``.
    v : float
        Sensor noise intensity > 0; the estimator's bandwidth is about ``(w / (v
        m^2))^(1/4)``.
    q : float, default 1
        Weight > 0 of ``x1^2``.
    w : float, default 1
        Force noise intensity > 0.
    modes : int, optional
        Design on the rigid mode and the first ``modes`` elastic modes (with a rocket).

    Returns
    -------
    LinearController
        ``2 n`` states ``x_hat1..`` (``n`` the chain's masses); name ``"lqg"``; its ``C``
        is ``-K``; parameters ``q, r, w, v, N``.

    Raises
    ------
    ImportError
        If python-control is not installed (``pip install 'segrocket[control]'``).
    TuningError
        Weights not positive finite numbers, a pair without a rocket, or a design the
        Riccati solvers refuse.
    ArgumentTypeError
        ``model`` of the wrong type.

    See Also
    --------
    pd_controller, wbc, close_loop, tuning_frontier

    References
    ----------
    Franklin, Powell and Emami-Naeini, *Feedback Control of Dynamic Systems*, 8th ed.
    (2019), Secs. 7.6-7.9; Anderson and Moore, *Optimal Control: Linear Quadratic
    Methods* (1990), Chs. 3 and 8; Skogestad and Postlethwaite, *Multivariable Feedback
    Control*, 2nd ed. (2005), Sec. 9.2.

    Examples
    --------
    >>> from segrocket import close_loop, derive, lqg_controller, rocket_chain, rocket_plant
    >>> from segrocket import step_response
    >>> vega = derive(3).numeric()
    >>> ctrl = lqg_controller(vega, "delta", "alpha1", r=1e-4, v=1e-4)
    >>> ctrl.order, ctrl.name
    (6, 'lqg')
    >>> chain = rocket_chain(vega, "delta", "alpha1")
    >>> resp = step_response(close_loop(rocket_plant(vega, chain), ctrl))
    >>> resp.stable, round(float(resp.final["x1"]), 9)
    (True, 1.0)
    """
    from .._control import import_control
    chain = _chain(model, input, output, modes)
    weights = {key: positive_number(key, value, error=TuningError)
               for key, value in (("q", q), ("r", r), ("w", w), ("v", v))}
    control = import_control()
    A, B, C = design_model(chain)
    try:
        K, _S, _E = control.lqr(A, B, weights["q"] * C.T @ C, [[weights["r"]]])
        L, _P, _F = control.lqe(A, B, C, [[weights["w"]]], [[weights["v"]]])
    except (ValueError, np.linalg.LinAlgError, ArithmeticError) as exc:
        raise TuningError(f"the Riccati equations of the LQG design (q = {q:g}, r = {r:g}, "
                          f"w = {w:g}, v = {v:g}) have no stabilising solution: {exc}") from exc
    K, L = np.asarray(K, dtype=float), np.asarray(L, dtype=float)
    closed = A - B @ K
    N = -1.0 / float((C @ np.linalg.solve(closed, B))[0, 0])
    if not (np.all(np.isfinite(K)) and np.all(np.isfinite(L)) and math.isfinite(N)):
        raise TuningError(f"the LQG design (q = {q:g}, r = {r:g}, w = {w:g}, v = {v:g}) "
                          f"leaves the double range")
    Ac = A - L @ C      # the estimator reads the applied f0: A - B K - L C when f0 = f_r
    Bc = np.column_stack([L[:, 0], B[:, 0], np.zeros(A.shape[0])])
    return LinearController(Ac, Bc, -K, [[0.0, 0.0, N]], name="lqg",
                            states=tuple(f"x_hat{i + 1}" for i in range(A.shape[0])),
                            parameters={**weights, "N": N})
