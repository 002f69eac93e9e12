"""Closed loops of a WBC controller around a mechanical plant (chain or rocket).

A plant is ``M q'' + K q = b f0`` with the sensor ``x1 = c q`` and reported
positions ``Y q``. The controller (:mod:`segrocket.controller`) reads ``x1``,
``f0`` and the reference ``r`` and requests ``f_r``. The actuator is ideal
(``f0 = f_r``) by default, or a first-order lag ``tau f0' = f_r - f0``; a
pure sensor delay on ``x1`` is represented by its diagonal Padé approximant
(a cascade of [2/2] sections: an approximation, exact as the sections grow).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import tf2ss

from .chain import EquivalentChain
from .errors import ShapeError, TuningError
from .numeric_rocket import NumericRocket
from .controller import WBCController

__all__ = ["MechanicalPlant", "ClosedLoop", "chain_plant", "rocket_plant", "close_loop"]


@dataclass(frozen=True, eq=False)
class MechanicalPlant:
    """``M q'' + K q = b f0``, sensor ``x1 = c q``, reported positions ``Y q``."""

    M: np.ndarray
    K: np.ndarray
    b: np.ndarray
    c: np.ndarray
    Y: np.ndarray
    names: tuple

    def __post_init__(self):
        n = self.M.shape[0]
        shapes = {"M": (n, n), "K": (n, n), "b": (n,), "c": (n,), "Y": (len(self.names), n)}
        for key, shape in shapes.items():
            if np.shape(getattr(self, key)) != shape:
                raise ShapeError(f"plant {key} must have shape {shape}, got {np.shape(getattr(self, key))}")

    @property
    def n(self):
        return self.M.shape[0]


def chain_plant(chain: EquivalentChain) -> MechanicalPlant:
    """The equivalent chain itself: force and sensor on mass 1, positions x1..xn."""
    if not isinstance(chain, EquivalentChain):
        raise TypeError(f"chain_plant needs an EquivalentChain, got {type(chain).__name__}")
    n = chain.n
    e1 = np.eye(n)[0]
    return MechanicalPlant(chain.mass_matrix(), chain.stiffness_matrix(), e1, e1, np.eye(n),
                           tuple(f"x{i + 1}" for i in range(n)))


def rocket_plant(rocket: NumericRocket, chain: EquivalentChain) -> MechanicalPlant:
    """The full rocket driven by ``sign * f0`` on the chain's input, sensed by its output.

    Reported positions: every segment attitude ``alpha1..alphaN`` and the
    chain positions ``x = P q`` (named ``x1..xN``).
    """
    if not isinstance(rocket, NumericRocket):
        raise TypeError(f"rocket_plant needs a NumericRocket, got {type(rocket).__name__}")
    if not isinstance(chain, EquivalentChain) or not chain.input:
        raise TypeError("rocket_plant needs the EquivalentChain of a rocket pair (see rocket_chain)")
    if chain.P.shape != rocket.M.shape:
        raise ShapeError(f"chain of size {chain.n} for a rocket of {rocket.n_segments} segments")
    j, i = rocket.input_index(chain.input), rocket.output_index(chain.output)
    Y = np.vstack([rocket.C, chain.P])
    names = (*rocket.outputs, *(f"x{k + 1}" for k in range(chain.n)))
    return MechanicalPlant(rocket.M, rocket.K, chain.sign * rocket.B[:, j], rocket.C[i], Y, names)


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """``z' = A z + B r`` with position outputs ``Yz z`` and velocity rows ``Vz z``."""

    A: np.ndarray
    B: np.ndarray
    Yz: np.ndarray
    Vz: np.ndarray
    names: tuple
    sensor_index: int
    plant: MechanicalPlant
    controller: WBCController
    actuator_lag: float
    sensor_delay: float

    @property
    def eigenvalues(self):
        return np.linalg.eigvals(self.A)


def _pade_delay(delay, sections):
    """State space (A, B, C, D) of ``sections`` cascaded [2/2] Padé sections of exp(-s delay).

    Each section approximates ``exp(-s h)``, ``h = delay / sections``, by
    ``(1 - s h/2 + (s h)^2/12) / (1 + s h/2 + (s h)^2/12)``. A cascade keeps the
    realisation well scaled (entries ~ 1/h), unlike one high-order Padé
    approximant, and its phase error at frequency w is that of one section
    at w h.
    """
    h = delay / sections
    num = [h * h / 12.0, -h / 2.0, 1.0]
    den = [h * h / 12.0, h / 2.0, 1.0]
    A1, B1, C1, D1 = tf2ss(num, den)
    A, B, C, D = A1, B1, C1, D1
    for _ in range(sections - 1):
        A = np.block([[A, np.zeros((A.shape[0], A1.shape[1]))], [B1 @ C, A1]])
        B = np.vstack([B, B1 @ D])
        C = np.hstack([D1 @ C, C1])
        D = D1 @ D
    return A, B, C, D


def close_loop(plant: MechanicalPlant, controller: WBCController, *, actuator_lag=0.0,
               sensor_delay=0.0, pade_sections=6) -> ClosedLoop:
    """Close the WBC loop around a plant.

    Parameters
    ----------
    plant : MechanicalPlant
        From :func:`chain_plant` or :func:`rocket_plant`.
    controller : WBCController
    actuator_lag : float, default 0
        Time constant tau >= 0 of a first-order actuator ``tau f0' = f_r - f0``;
        0 is the ideal actuator ``f0 = f_r`` of the paper.
    sensor_delay : float, default 0
        Pure delay >= 0 on the measured ``x1``, as a cascade of Padé sections
        (phase error below 1e-3 rad up to ``w * delay = 6`` with 6 sections).
    pade_sections : int, default 6

    Returns
    -------
    ClosedLoop

    Raises
    ------
    TypeError
        If the plant or controller are of the wrong type.
    TuningError
        Negative or non-finite lag or delay, or a bad Padé order.
    """
    if not isinstance(plant, MechanicalPlant):
        raise TypeError(f"plant must be a MechanicalPlant (chain_plant, rocket_plant), got "
                        f"{type(plant).__name__}")
    if not isinstance(controller, WBCController):
        raise TypeError(f"controller must be a WBCController (see wbc), got {type(controller).__name__}")
    for name, value in (("actuator_lag", actuator_lag), ("sensor_delay", sensor_delay)):
        if not (np.isfinite(value) and value >= 0):
            raise TuningError(f"{name} must be a finite number >= 0, got {value!r}")
    if not (isinstance(pade_sections, int) and 1 <= pade_sections <= 50):
        raise TuningError(f"pade_sections must be an integer in 1..50, got {pade_sections!r}")

    n = plant.n
    lag = actuator_lag > 0
    if sensor_delay > 0:
        Ad, Bd, Cd, Dd = _pade_delay(sensor_delay, pade_sections)
    else:
        Ad, Bd, Cd, Dd = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1)))
    nd = Ad.shape[0]
    iq, iv, iw = slice(0, n), slice(n, 2 * n), slice(2 * n, 2 * n + 4)
    i_f = 2 * n + 4
    idl = slice(i_f + int(lag), i_f + int(lag) + nd)
    N = i_f + int(lag) + nd
    R = N  # column of the reference in the row vectors

    def row():
        return np.zeros(N + 1)

    x1 = row()
    x1[iq] = plant.c
    x1m = Dd[0, 0] * x1
    x1m[idl] += Cd[0]
    ctrl = controller
    fr = row()
    fr[iw] = ctrl.C[0]
    fr += ctrl.D[0, 0] * x1m
    fr[R] += ctrl.D[0, 2]
    if lag:
        f0 = row()
        f0[i_f] = 1.0
    else:
        f0 = fr  # D_w has no f0 term, so there is no algebraic loop

    F = np.zeros((N, N + 1))
    F[iq, iv] = np.eye(n)
    Minv = np.linalg.inv(plant.M)
    F[iv, :] = np.outer(Minv @ plant.b, f0)
    F[iv, iq] -= Minv @ plant.K
    F[iw, iw] = ctrl.A
    F[iw, :] += np.outer(ctrl.B[:, 0], x1m) + np.outer(ctrl.B[:, 1], f0)
    F[iw, R] += ctrl.B[:, 2]
    if lag:
        F[i_f, :] = (fr - f0) / actuator_lag
    if nd:
        F[idl, idl] = Ad
        F[idl, :] += np.outer(Bd[:, 0], x1)

    Yz = np.zeros((plant.Y.shape[0], N))
    Yz[:, iq] = plant.Y
    Vz = np.zeros((n, N))
    Vz[:, iv] = np.eye(n)
    sensor = int(np.argmax([np.allclose(y, plant.c) for y in plant.Y]))
    return ClosedLoop(F[:, :N], F[:, N], Yz, Vz, plant.names, sensor, plant, controller,
                      float(actuator_lag), float(sensor_delay))
