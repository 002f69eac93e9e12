"""The state-space matrices of a WBC loop: Padé delay sections and the loop assembly.

Private helpers of :mod:`segrocket.wavecontrol._closed_loop` (``close_loop`` and
``ClosedLoop.open_loop``) and of the margin certificates.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .._validation import FloatArray
from ._controller import LinearController

if TYPE_CHECKING:
    from ._plant import MechanicalPlant

__all__ = ["_pade_delay", "_assemble", "sensor_rows"]


def sensor_rows(positions: FloatArray, c: FloatArray) -> np.ndarray:
    """The rows of ``positions`` that read the sensor ``c``: ``numpy.isclose`` (``rtol =
    1e-5``, ``atol = 1e-8``) in every entry, its formula written out."""
    with np.errstate(invalid="ignore"):
        close = ((np.abs(positions - c) <= 1e-8 + 1e-5 * np.abs(c)) & np.isfinite(c)
                 | (positions == c))
    return np.flatnonzero(close.all(axis=1))


def _pade_section(h: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """State space of the [2/2] Padé approximant of ``exp(-s h)``.

    ``(1 - s h/2 + (s h)^2/12) / (1 + s h/2 + (s h)^2/12)`` is
    ``1 - (12/h) s / (s^2 + (6/h) s + 12/h^2)``: the controllable canonical
    form of the strictly proper part, plus ``D = 1``.
    """
    a1, a0 = 6.0 / h, 12.0 / (h * h)
    A = np.array([[-a1, -a0], [1.0, 0.0]])
    B = np.array([[1.0], [0.0]])
    C = np.array([[-12.0 / h, 0.0]])
    D = np.array([[1.0]])
    return A, B, C, D


def _pade_delay(delay: float, sections: int
                ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """State space (A, B, C, D) of ``sections`` cascaded [2/2] Padé sections of exp(-s delay).

    Each section approximates ``exp(-s h)``, ``h = delay / sections``, by
    ``(1 - s h/2 + (s h)^2/12) / (1 + s h/2 + (s h)^2/12)``. A cascade keeps the
    realisation well scaled (entries ~ 1/h), unlike one high-order Padé
    approximant, and its phase error at frequency w is that of one section
    at w h.
    """
    A1, B1, C1, D1 = _pade_section(delay / sections)
    # section j is driven by the output of sections 1..j - 1, C1 z_1 + ... + C1 z_(j-1) plus
    # the input (D1 = 1): diagonal blocks A1, the blocks below them B1 C1, and B, C the
    # sections' B1, C1 side by side
    coupling = B1 @ C1
    A = np.zeros((2 * sections, 2 * sections))
    for j in range(sections):
        rows = slice(2 * j, 2 * j + 2)
        A[rows, 2 * j:2 * j + 2] = A1
        for i in range(j):
            A[rows, 2 * i:2 * i + 2] = coupling
    return A, np.tile(B1, (sections, 1)), np.tile(C1, (1, sections)), D1.copy()


def _assemble(plant: MechanicalPlant, controller: LinearController, actuator_lag: float,
              sensor_delay: float, pade_sections: int, *, open_at_actuator: bool = False,
              open_at_sensor: bool = False, servo: Any = None
              ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, int]:
    """``(F, fr, Yz, Vz, sensor)``: ``F = [A | b_r | b_u]`` and the requested-force row ``fr``.

    Columns ``N`` and ``N + 1`` of ``F`` and ``fr`` belong to the reference ``r``
    and to the actuator input ``u``. Closed (default): the actuator input is
    the requested force (``u = f_r``, column ``N + 1`` is zero). Open at the
    actuator: the actuator input is the external ``u`` (``r = 0`` is then the
    caller's choice), so ``z' = A z + b_u u``, ``f_r = fr z``. Open at the sensor: the
    external ``u`` is the sensor reading fed to the controller (through the sensor delay,
    if any) instead of the plant's ``x1``; the returned ``fr`` is then the plant's ``x1``
    row, so the loop broken there is ``z' = A z + b_u u``, ``x1 = fr z``.
    """
    n = plant.n
    lag = actuator_lag > 0
    # a second-order servo (a Servo with a damping ratio) has the states f0 and f0'
    states = 2 if servo is not None else int(lag)
    if sensor_delay > 0:
        Ad, Bd, Cd, Dd = _pade_delay(sensor_delay, pade_sections)
    else:
        Ad, Bd, Cd, Dd = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1)))
    nd = Ad.shape[0]
    nc = controller.order
    iq, iv, iw = slice(0, n), slice(n, 2 * n), slice(2 * n, 2 * n + nc)
    i_f = 2 * n + nc
    idl = slice(i_f + states, i_f + states + nd)
    N = i_f + states + nd
    R, U = N, N + 1  # columns of the reference and of the actuator input in the row vectors

    def row() -> FloatArray:
        return np.zeros(N + 2)

    x1 = row()
    x1[iq] = plant.c
    reading = x1
    if open_at_sensor:
        reading = row()
        reading[U] = 1.0
    x1m = Dd[0, 0] * reading
    x1m[idl] += Cd[0]
    ctrl = controller
    fr = row()
    fr[iw] = ctrl.C[0]
    fr += ctrl.D[0, 0] * x1m
    fr[R] += ctrl.D[0, 2]
    u = row()
    if open_at_actuator:
        u[U] = 1.0
    if states:
        f0 = row()
        f0[i_f] = 1.0
    else:  # f0 = f_r: no algebraic loop when D has no f0 term
        f0 = u if open_at_actuator else fr
        if not open_at_actuator and ctrl.D[0, 1] != 0:
            f0 = fr / (1.0 - ctrl.D[0, 1])
    fr = fr + ctrl.D[0, 1] * f0

    F = np.zeros((N, N + 2))
    F[iq, iv] = np.eye(n)
    Minv = np.linalg.inv(plant.M)
    F[iv, :] = np.outer(Minv @ plant.b, f0)
    F[iv, iq] -= Minv @ plant.K
    F[iv, iv] -= Minv @ plant.damping
    F[iw, iw] = ctrl.A
    F[iw, :] += np.outer(ctrl.B[:, 0], x1m) + np.outer(ctrl.B[:, 1], f0)
    F[iw, R] += ctrl.B[:, 2]
    if lag:
        F[i_f, :] = ((u if open_at_actuator else fr) - f0) / actuator_lag
    if servo is not None:   # f0'' = w^2 (f_r - f0) - 2 zeta w f0'
        w, zeta = servo.bandwidth, servo.damping
        F[i_f, i_f + 1] = 1.0
        F[i_f + 1, :] = w * w * ((u if open_at_actuator else fr) - f0)
        F[i_f + 1, i_f + 1] -= 2.0 * zeta * w
    if nd:
        F[idl, idl] = Ad
        F[idl, :] += np.outer(Bd[:, 0], reading)

    Yz = np.zeros((plant.Y.shape[0], N))
    Yz[:, iq] = plant.Y
    Vz = np.zeros((n, N))
    Vz[:, iv] = np.eye(n)
    rows = sensor_rows(plant.Y, plant.c)
    sensor = int(rows[0]) if rows.size else 0
    return F, (x1 if open_at_sensor else fr), Yz, Vz, sensor
