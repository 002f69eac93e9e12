"""Closed loops of a controller (WBC or any linear one) around a mechanical plant.

A plant is ``M q'' + K q = b f0`` with the sensor ``x1 = c q`` and reported
positions ``Y q``. The controller (:mod:`segrocket.controller`) reads ``x1``,
``f0`` and the reference ``r`` and requests ``f_r``. The actuator is ideal
(``f0 = f_r``) by default, or a first-order lag ``tau f0' = f_r - f0``; a
pure sensor delay on ``x1`` is represented by its diagonal Padé approximant
(a cascade of [2/2] sections: an approximation, exact as the sections grow).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._display import html_table, name_list, short_array
from .._errors import DataError, TuningError
from .._validation import (
    FloatArray,
    check_scales,
    check_type,
    freeze,
    integer,
    positive_number,
    readonly,
)
from ._controller import LinearController, WBCController, controller_from_dict
from ._loop_matrices import _assemble
from ._plant import MechanicalPlant
from ._servo import Servo, check_servo

if TYPE_CHECKING:
    from ._forced import ForcedResponse

__all__ = ["ClosedLoop", "close_loop", "check_sensor_delay", "MIN_SENSOR_DELAY"]


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """``z' = A z + B r`` with position outputs ``Yz z`` and velocity rows ``Vz z``.

    Made by :func:`close_loop`. States: plant positions and velocities, the
    controller states (four for WBC), the actuator state (with a lag), the delay
    states (with a sensor delay).

    Attributes
    ----------
    A : ndarray, shape (n_z, n_z)
    B : ndarray, shape (n_z,)
        Input column of the reference r.
    Yz : ndarray, shape (n_reported, n_z)
        Rows of the reported positions.
    Vz : ndarray, shape (n, n_z)
        Rows of the plant velocities.
    names : tuple of str
        Names of the reported positions.
    sensor_index : int
        Which reported position is the sensor.
    plant : MechanicalPlant
    controller : LinearController
        A :class:`WBCController` or any other :class:`LinearController`.
    actuator_lag, sensor_delay : float
        [s]; 0 for the ideal actuator and sensor.
    dc_loop : ClosedLoop or None
        The same plant and controller with the ideal actuator and sensor
        (``None`` when this loop is ideal). Padé sections and lags have unit
        DC gain, so this smaller, well-conditioned loop has the same
        equilibria and structural zero eigenvalues (:func:`step_response`
        uses it for the final values).
    fast_pole : float
        Smallest magnitude of the lag pole ``1/tau`` and the Padé poles
        ``sqrt(12)/h`` (``inf`` for the ideal loop): modes at least this fast
        belong to the actuator and sensor models.
    block_poles : tuple of complex
        The poles of the lag (``-1/tau``) and of the Padé sections (``(-3 +-
        i sqrt(3)) / h`` each), empty for the ideal loop.
    Uz : ndarray, shape (2, n_z + 1) or None
        The actuator rows over ``[z, r]``: the commanded chain force ``f_r``
        (the controller's output, with its feedthrough of ``r``) and the
        applied ``f0`` (after the actuator model; ``f_r`` itself without one).
    servo : Servo or None
        The actuator model given to :func:`close_loop` (a first-order one is
        also ``actuator_lag``); ``None`` for the ideal actuator or a plain lag.
    sample_rate : float or None
        [Hz]: the controller runs at this rate (zero-order hold, one sample of
        computation delay: :func:`close_loop`); ``None`` for the continuous
        controller. For a sampled loop :attr:`A` and :attr:`B` are those of the
        continuous loop of the same parts (its limit as the rate grows); the
        sampled loop is the one-period map of :mod:`segrocket.wavecontrol._sampled`.

    See Also
    --------
    close_loop, step_response

    Examples
    --------
    >>> from segrocket import chain_plant, close_loop, derive, rocket_chain, wbc
    >>> chain = rocket_chain(derive(3).numeric(), "delta", "alpha1")
    >>> loop = close_loop(chain_plant(chain), wbc(chain))
    >>> loop.n_states, loop.names[loop.sensor_index]
    (10, 'x1')
    """

    A: FloatArray
    B: FloatArray
    Yz: FloatArray
    Vz: FloatArray
    names: tuple[str, ...]
    sensor_index: int
    plant: MechanicalPlant
    controller: LinearController
    actuator_lag: float
    sensor_delay: float
    dc_loop: ClosedLoop | None = None
    fast_pole: float = float("inf")
    block_poles: tuple[complex, ...] = ()
    Uz: FloatArray | None = None
    servo: Servo | None = None
    sample_rate: float | None = None

    def __post_init__(self) -> None:
        freeze(self, arrays=("A", "B", "Yz", "Vz"))
        if self.Uz is not None:
            object.__setattr__(self, "Uz", readonly(np.asarray(self.Uz, dtype=float)))

    @property
    def n_states(self) -> int:
        """Number of closed-loop states."""
        return int(self.A.shape[0])

    @property
    def n_actuator_states(self) -> int:
        """States of the actuator model: 0 (ideal), 1 (lag), 2 (second-order servo)."""
        if self.servo is not None:
            return self.servo.order
        return int(self.actuator_lag > 0)

    @property
    def _second_order(self) -> Servo | None:
        return self.servo if self.servo is not None and self.servo.order == 2 else None

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the closed-loop states, in order.

        The plant coordinates and their velocities (``theta, ..., theta_dot,
        ...``), the controller states (``b0, b0_dot, a1, a1_dot`` for WBC), the actuator
        force ``f0`` (with a lag; ``f0, f0_dot`` with a second-order servo) and
        the Padé delay states ``delay1, ...`` (with a sensor delay).
        """
        from .._control import velocity_names
        lag = ("f0", "f0_dot")[:self.n_actuator_states]
        n_delay = self.n_states - 2 * self.plant.n - self.controller.order - len(lag)
        return (*velocity_names(self.plant.coordinates), *self.controller.state_names, *lag,
                *(f"delay{i + 1}" for i in range(n_delay)))

    def _open_matrices(self, at: str = "actuator"
                       ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(A, B, C, D)`` of the loop broken at the actuator input (see :meth:`open_loop`)
        or at the sensor (``at="sensor"``: input the reading fed to the controller, output
        minus the plant's sensor ``x1``); for a sampled loop the discrete open loop of
        :func:`segrocket.wavecontrol._sampled.open_matrices`."""
        if self.sample_rate is not None:
            from ._sampled import open_matrices
            return open_matrices(self, at)
        n_delay = (self.n_states - 2 * self.plant.n - self.controller.order
                   - self.n_actuator_states)
        F, out, _Y, _V, _s = _assemble(self.plant, self.controller, self.actuator_lag,
                                       self.sensor_delay, max(n_delay // 2, 1),
                                       open_at_actuator=at == "actuator",
                                       open_at_sensor=at == "sensor",
                                       servo=self._second_order)
        N = self.n_states
        return F[:, :N], F[:, N + 1:N + 2], -out[None, :N], -out[None, N + 1:N + 2]

    def _sampled_names(self) -> tuple[str, ...]:
        """States of a sampled loop at the samples: the continuous part, the controller,
        the held command ``f_held`` (:mod:`segrocket.wavecontrol._sampled`)."""
        names = self.state_names
        n, k = 2 * self.plant.n, 2 * self.plant.n + self.controller.order
        return (*names[:n], *names[k:], *names[n:k], "f_held")

    def _check_continuous(self, what: str) -> None:
        if self.sample_rate is not None:
            raise TuningError(f"{what} is computed for a continuous controller; this loop "
                              f"samples at {self.sample_rate:g} Hz (its step_response, "
                              f"margins, to_control and open_loop are the sampled loop's): "
                              f"close the loop without sample_rate for it")

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON dictionary of what the loop is made of (``kind`` ``"ClosedLoop"``).

        The plant and the controller (their own ``to_dict()``), the
        ``actuator_lag`` and ``sensor_delay`` [s], the number of
        ``pade_sections``, the ``servo`` (:meth:`Servo.to_dict`, or None) and the
        ``sample_rate`` [Hz] (or None): :meth:`from_dict` closes the same loop
        again, with the same matrices bit for bit.

        Returns
        -------
        dict

        See Also
        --------
        from_dict, save_npz

        Examples
        --------
        >>> import json, numpy as np
        >>> from segrocket import ClosedLoop, derive, simulate
        >>> loop = simulate(derive(3).numeric(), "delta", "alpha1", sensor_delay=0.002).loop
        >>> back = ClosedLoop.from_dict(json.loads(json.dumps(loop.to_dict())))
        >>> bool((back.A == loop.A).all()), back.sensor_delay
        (True, 0.002)
        """
        n_delay = (self.n_states - 2 * self.plant.n - self.controller.order
                   - self.n_actuator_states)
        return {"kind": "ClosedLoop", "plant": self.plant.to_dict(),
                "controller": self.controller.to_dict(), "actuator_lag": float(self.actuator_lag),
                "sensor_delay": float(self.sensor_delay),
                "pade_sections": n_delay // 2 if n_delay else 6,
                "servo": None if self.servo is None else self.servo.to_dict(),
                "sample_rate": self.sample_rate}

    @classmethod
    def from_dict(cls, data: Any) -> ClosedLoop:
        """The loop written by :meth:`to_dict`, closed again by :func:`close_loop`.

        Parameters
        ----------
        data : mapping
            A parsed :meth:`to_dict`.

        Returns
        -------
        ClosedLoop

        Raises
        ------
        ArgumentTypeError
            ``data`` not a mapping.
        DataError
            A missing key or another ``kind``.
        ParameterError, TuningError
            What :func:`close_loop` refuses.

        See Also
        --------
        to_dict, close_loop

        Examples
        --------
        >>> from segrocket import ClosedLoop, derive, simulate
        >>> loop = simulate(derive(3).numeric(), "-f3", "alpha3").loop
        >>> ClosedLoop.from_dict(loop.to_dict()).names == loop.names
        True
        """
        from .._io import check_kind, field
        kind = "ClosedLoop"
        data = check_kind(data, kind)
        servo = _servo_from_dict(data.get("servo"))
        return close_loop(MechanicalPlant.from_dict(field(data, "plant", kind)),
                          controller_from_dict(field(data, "controller", kind)),
                          actuator_lag=0.0 if servo is not None
                          else field(data, "actuator_lag", kind),
                          sensor_delay=field(data, "sensor_delay", kind),
                          pade_sections=field(data, "pade_sections", kind),
                          actuator=servo,
                          sample_rate=data.get("sample_rate"))

    def save_npz(self, path: str | Path) -> Path:
        """Write the loop's matrices to an ``.npz`` file (:func:`numpy.savez`).

        ``A, B, Yz, Vz`` of the closed loop and ``A_open, B_open, C_open,
        D_open`` of the loop broken at the actuator (:meth:`open_loop` with
        ``minimal=False``), and ``state_names``, ``names``.

        Parameters
        ----------
        path : str or Path
            ``.npz`` is appended when missing.

        Returns
        -------
        Path
            The file written.

        See Also
        --------
        to_dict

        Examples
        --------
        >>> import numpy as np, tempfile, pathlib
        >>> from segrocket import derive, simulate
        >>> loop = simulate(derive(3).numeric(), "delta", "alpha1").loop
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     with np.load(loop.save_npz(pathlib.Path(tmp) / "loop")) as data:
        ...         print(bool((data["A"] == loop.A).all()), data["state_names"][:2].tolist())
        True ['theta', 'phi1']
        """
        from .._io import save_npz
        A, B, C, D = self._open_matrices("actuator")
        return save_npz(path, {"A": self.A, "B": self.B, "Yz": self.Yz, "Vz": self.Vz,
                               "A_open": A, "B_open": B, "C_open": C, "D_open": D,
                               "state_names": np.array(self.state_names),
                               "names": np.array(self.names)})

    def to_control(self, *, minimal: bool = True) -> Any:
        """The closed loop as a named ``control.StateSpace`` (python-control).

        ``z' = A z + B r``, outputs ``Yz z``: input ``r``, outputs :attr:`names`
        (e.g. ``alpha1..alphaN, x1..xN``); system name ``"closed_loop"``. Its
        step response is :func:`step_response`'s: ``control.step_response(
        loop.to_control(), T=resp.t)`` reproduces ``resp.y`` (tested to 1e-9).

        By default the realisation is minimal where the loop's structure
        makes it not: the rigid drift mode (eigenvalue exactly 0: the plant
        and the wave state ``b0`` shifted together), which ``r`` never
        excites, is removed by eliminating one state through the quantity
        the mode conserves (:mod:`segrocket.wavecontrol._minimal`, no
        slycot). The transfer function is unchanged (tested to 1e-10 on a
        frequency grid) and the other states keep their names, so
        ``control.dcgain``, ``step_info``, ``bode_plot`` and
        ``nyquist_plot`` see a stable system whose DC gains are the final
        values of :func:`step_response`.

        A sampled loop (:attr:`sample_rate`) gives its discrete closed loop at
        the samples, ``dt = 1 / sample_rate``: states the continuous part, the
        controller and the held command ``f_held``, every one kept (``minimal``
        has no effect); between the samples see :func:`step_response`.

        Parameters
        ----------
        minimal : bool, default True
            False: every state of :attr:`state_names`, with ``A`` exactly
            :attr:`A` (the drift mode included).

        Returns
        -------
        control.StateSpace

        Raises
        ------
        ImportError
            If python-control is not installed (``pip install 'segrocket[control]'``).

        See Also
        --------
        open_loop, frequency_response, segrocket.StepResponse.loop

        References
        ----------
        C.-T. Chen, *Linear System Theory and Design*, 3rd ed. (1999), Sec. 6.4
        and Thm. 6.01 (Kalman decomposition, PBH test of an uncontrollable mode).

        Examples
        --------
        >>> import control
        >>> from segrocket import derive, simulate
        >>> resp = simulate(derive(3).numeric(), "delta", "alpha1")
        >>> sys = resp.loop.to_control()
        >>> sys.nstates, resp.loop.n_states
        (9, 10)
        >>> out = control.step_response(sys, T=resp.t)
        >>> y = out.outputs[sys.output_labels.index("alpha3")].ravel()
        >>> bool(abs(y - resp.y["alpha3"]).max() < 1e-9)
        True
        """
        from .._control import statespace
        from ._minimal import loop_realisation
        if self.sample_rate is not None:
            from ._sampled import hybrid
            h = hybrid(self)
            C = np.zeros((len(self.names), h.Phi.shape[0]))
            C[:, h.flow] = h.Yw
            return statespace(h.Phi, h.Gamma[:, None], C, np.zeros((len(self.names), 1)),
                              inputs=("r",), outputs=self.names, states=self._sampled_names(),
                              name="closed_loop", dt=h.T)
        A, B, C, D, states = loop_realisation(self, "closed", bool(minimal))
        return statespace(A, B, C, D, inputs=("r",), outputs=self.names, states=states,
                          name="closed_loop")

    def open_loop(self, *, minimal: bool = True) -> Any:
        """The loop broken at the actuator input, as a ``control.StateSpace`` for margins.

        Input ``u``: the command into the actuator (the chain force ``f0`` for
        the ideal actuator, the input of the lag ``tau f0' = u - f0``
        otherwise). Output ``y = -f_r``: minus the force the controller then
        requests, with ``r = 0``. The controller reads the applied force
        ``f0``, the plant is driven by it, and the sensor delay stays in the
        ``x1`` path.

        **Sign convention**: this is the loop gain for *negative* unity
        feedback, ``L(s) = -f_r(s) / u(s)``; the closed loop is ``u = f_r =
        -y``, i.e. ``control.feedback(L, 1)`` has the poles of this loop (but
        the drift mode, see below), and ``control.margin(L)``,
        ``control.bode_plot(L)`` and ``control.nyquist_plot(L)`` use it as
        they expect. A gain margin ``g`` means the loop stays stable for an
        actuator gain below ``g`` (:meth:`margins`).

        By default the realisation is minimal where the structure makes it
        not: the drift mode, which ``u`` cannot reach, is removed as in
        :meth:`to_control` (the plant's rigid modes, which ``L`` does see,
        stay: ``L`` has a double pole at 0). Its poles on the imaginary axis
        are exactly there: the plant's coordinates are replaced by their
        ordered real Schur coordinates ``plant1..plant{2n}`` (an orthogonal
        change of the plant block only), in which the rigid double pole is an
        exact nilpotent block and each undamped flexible pair (certified from
        ``M^-1 K``) a 2x2 block with zero diagonal, so that
        ``numpy.linalg.eigvals`` (python-control's ``poles``) returns real
        parts exactly 0 and ``control.nyquist_plot`` indents around them and
        counts the encirclements the Nyquist criterion expects, without a
        warning (:mod:`segrocket.wavecontrol._axis`; the entries set are
        backward errors of at most ``1e3 n eps |P|``).

        A sampled loop gives the discrete open loop at the samples, ``dt = 1 /
        sample_rate``: input the held command, output minus the command computed
        from the readings one sample later (the plant's zero-order-hold
        equivalent, the discrete controller and ``z^-1``); every state kept,
        ``control.feedback(L, 1)`` is :meth:`to_control`'s loop.

        Parameters
        ----------
        minimal : bool, default True
            False: every state of :attr:`state_names`; then
            ``control.feedback(L, 1).A`` is :attr:`A`.

        Returns
        -------
        control.StateSpace
            Input ``u``, output ``y``, system name ``"open_loop"``. States:
            every one of :attr:`state_names` (``minimal=False``), or the
            controller and delay states by name (one fewer), the plant's
            Schur coordinates ``plant1..plant{2n}`` and the lag's ``f0``.

        Raises
        ------
        ImportError
            If python-control is not installed (``pip install 'segrocket[control]'``).

        See Also
        --------
        margins, to_control, frequency_response, segrocket.plotting.plot_nyquist

        References
        ----------
        C.-T. Chen, *Linear System Theory and Design*, 3rd ed. (1999), Sec. 6.4
        and Thm. 6.01 (the removed mode); G. H. Golub and C. F. Van Loan,
        *Matrix Computations*, 4th ed. (2013), Sec. 7.4-7.6 (the real Schur
        form, standardised 2x2 blocks, ordering).

        Examples
        --------
        >>> import control, numpy as np
        >>> from segrocket import chain_plant, close_loop, derive, rocket_chain, wbc
        >>> chain = rocket_chain(derive(3).numeric(), "delta", "alpha1")
        >>> loop = close_loop(chain_plant(chain), wbc(chain))
        >>> closed = control.feedback(loop.open_loop(minimal=False), 1)
        >>> bool(np.allclose(closed.A, loop.A))
        True
        >>> L = loop.open_loop()
        >>> L.nstates, L.state_labels[:4]
        (9, ['b0', 'b0_dot', 'a1_dot', 'plant1'])
        >>> poles = L.poles()
        >>> int(sum(poles.real == 0))  # the double pole at 0 and two undamped pairs, exactly
        6
        """
        from .._control import statespace
        from ._axis import open_loop_realisation
        from ._minimal import loop_realisation
        if self.sample_rate is not None:
            A, B, C, D = self._open_matrices("actuator")
            return statespace(A, B, C, D, inputs=("u",), outputs=("y",),
                              states=self._sampled_names(), name="open_loop",
                              dt=1.0 / self.sample_rate)
        A, B, C, D, states = (open_loop_realisation(self) if minimal
                              else loop_realisation(self, "actuator", False))
        return statespace(A, B, C, D, inputs=("u",), outputs=("y",), states=states,
                          name="open_loop")

    def frequency_response(self, omega: Any, *, at: str = "closed") -> Any:
        """``G(j omega)`` of the closed loop (``r`` to each reported position) or of the open loop.

        Computed without python-control on the minimal realisation of
        :meth:`to_control` (``at="closed"``) or :meth:`open_loop`
        (``at="actuator"``: ``L = -f_r / u``), balanced and in complex Schur
        form ``T = U^H A U``, one triangular solve ``(j omega - T) x = U^H B``
        per frequency.

        Parameters
        ----------
        omega : float or array_like of float, shape (n_omega,)
            Frequencies [rad/s], finite (negative ones give the conjugates).
        at : {"closed", "actuator"}, default "closed"

        Returns
        -------
        FrequencyResponse
            ``values`` of shape (n_outputs, n_omega): one row per name of
            :attr:`names` (closed), or the single output ``y`` (open);
            ``magnitude`` and ``phase`` [rad, unwrapped] of the same shape.

        Raises
        ------
        ArgumentTypeError, ShapeError, DataError
            ``omega`` not real numbers, not 1-D or empty, or not finite.
        OptionError
            ``at`` not one of the two.
        ParameterError
            A frequency on a pole of the loop on the imaginary axis (the
            open loop's rigid modes at 0, its undamped flexible modes).

        See Also
        --------
        to_control, open_loop, segrocket.plotting.plot_bode

        References
        ----------
        G. H. Golub and C. F. Van Loan, *Matrix Computations*, 4th ed. (2013),
        Sec. 7.6.3 (transfer functions by the Schur/Hessenberg form).

        Examples
        --------
        >>> from segrocket import derive, simulate
        >>> resp = simulate(derive(3).numeric(), "delta", "alpha1")
        >>> fr = resp.loop.frequency_response([0.0, 2.0])
        >>> round(float(fr.magnitude[fr.outputs.index("x3"), 0]), 9)  # the final value
        1.0
        """
        from ._frequency import frequency_response
        self._check_continuous("frequency_response")
        return frequency_response(self, omega, at)

    @property
    def disturbance_names(self) -> tuple[str, ...]:
        """The disturbance inputs :meth:`forced_response` takes, in order.

        ``"u"``: added to the command into the actuator (through its lag; the
        controller reads it in the applied force ``f0``); then the plant's
        :attr:`~segrocket.MechanicalPlant.inputs`: a rocket's inputs
        (``delta, f1, ...``: the loop's own single actuator at its command,
        as ``"u"``; any other only on the structure) and the torques
        ``torque_<attitude>`` [N m] on the bodies of its attitudes.
        """
        from ._forced import disturbance_names
        return disturbance_names(self)

    def forced_response(self, t: Any, reference: Any = None, *, disturbances: Any = None,
                        x0: Any = None) -> ForcedResponse:
        """The response to a reference signal, disturbances and an initial state.

        ``z' = A z + B r(t) + sum_k B_k d_k(t)``, ``z(t[0]) = x0``, with every
        signal linear between consecutive times of ``t`` (a first-order hold,
        as :func:`control.forced_response`): exact at the samples for
        piecewise-linear signals, one ``expm`` of an augmented matrix per step
        length of the grid (:mod:`segrocket.wavecontrol._propagate`). As in
        :func:`segrocket.step_response`, lag and delay poles more than 1e8
        times faster than every mode of the ideal loop (and starting at rest)
        are negligible, and the ideal loop :attr:`dc_loop` is propagated.

        Parameters
        ----------
        t : array_like of float, shape (n_t,)
            Times [s], strictly increasing (any spacing: steps of one length
            share their propagator), at least 2; ``x0`` is the state at ``t[0]``.
        reference : float, array_like or callable, optional
            The reference ``r`` (the loop's input, in its units: rad for a
            rocket attitude): a constant (a step at ``t[0]``), samples on ``t``,
            or a function of t (called with the array ``t``, or with each time
            if it takes only numbers). Default: no reference.
        disturbances : mapping of str to signal, optional
            Disturbance signals (as ``reference``) by the names of
            :attr:`disturbance_names`: ``"u"`` at the actuator command, a rocket
            input (``"delta"``, ``"f2"``, ... in its units) or a torque
            ``"torque_alpha3"`` [N m] on the body of that attitude; on a stacked
            rocket also by station (``"f@20"``, ``"torque@4.5"``, see
            :attr:`~segrocket.MechanicalPlant.stations`).
        x0 : array_like or mapping of str to float, optional
            Initial state: one value per name of :attr:`state_names`, in that
            order, or a mapping of some names (the others 0). Default: at rest.

        Returns
        -------
        ForcedResponse
            Every reported position at every time, the input signals on
            the grid, and peaks and final values.

        Raises
        ------
        ArgumentTypeError
            A signal that is neither a number, samples nor a function, or
            ``disturbances`` not a mapping.
        NameLookupError
            An unknown disturbance or state name (the message lists the valid ones).
        ShapeError, DataError
            ``t`` not 1-D, shorter than 2, not finite or not strictly increasing;
            samples not of the length of ``t``; a signal or ``x0`` that is not
            finite; a response too large for the work bound.

        See Also
        --------
        initial_response, disturbance_names, segrocket.step_response, to_control

        References
        ----------
        C. F. Van Loan, IEEE Trans. Autom. Control 23 (1978) 395-404 (integrals
        of the matrix exponential by an augmented ``expm``); G. F. Franklin,
        J. D. Powell and M. L. Workman, *Digital Control of Dynamic Systems*,
        3rd ed. (1998), Sec. 6.3.2 (the triangle-hold equivalent).

        Examples
        --------
        A ramp of the reference; then a torque pulse of 10 kN m on the top
        segment, whose rotation the loop stops at an offset [mrad]:

        >>> import numpy as np
        >>> from segrocket import derive, simulate
        >>> loop = simulate(derive(3).numeric(), "delta", "alpha1").loop
        >>> t = np.linspace(0.0, 30.0, 3001)
        >>> resp = loop.forced_response(t, reference=np.clip(t, 0.0, 1.0))
        >>> round(resp.final["alpha3"], 6)
        1.0
        >>> pulse = np.interp(t, [0.0, 0.5, 1.0], [1e4, 1e4, 0.0])
        >>> gust = loop.forced_response(t, disturbances={"torque_alpha3": pulse})
        >>> round(gust.final["alpha1"] * 1e3, 3), round(gust.final["alpha3"] * 1e3, 3)
        (0.404, 0.404)
        """
        from ._forced import forced_response
        self._check_continuous("forced_response")
        return forced_response(self, t, reference, disturbances, x0)

    def initial_response(self, t: Any, x0: Any) -> ForcedResponse:
        """The free response (no input) from an initial state: ``Yz expm(A (t - t[0])) x0``.

        Parameters
        ----------
        t : array_like of float, shape (n_t,)
            Times [s], strictly increasing, at least 2.
        x0 : array_like or mapping of str to float
            The state at ``t[0]``: one value per name of :attr:`state_names`, or a
            mapping of some names (the others 0).

        Returns
        -------
        ForcedResponse
            With no inputs.

        Raises
        ------
        ArgumentTypeError, NameLookupError, ShapeError, DataError
            As for :meth:`forced_response`; ``x0`` missing.

        See Also
        --------
        forced_response, state_names

        Examples
        --------
        The rocket released with the top segment bent by 1 mrad:

        >>> import numpy as np
        >>> from segrocket import derive, simulate
        >>> loop = simulate(derive(3).numeric(), "delta", "alpha1").loop
        >>> resp = loop.initial_response(np.linspace(0.0, 20.0, 2001), {"phi2": 1e-3})
        >>> float(resp.y["alpha3"][0]), bool(abs(resp.final["alpha3"]) < 1e-9)
        (0.001, True)
        """
        from ._forced import initial_response
        self._check_continuous("initial_response")
        return initial_response(self, t, x0)

    def margins(self) -> dict[str, float]:
        """Gain, phase and delay margins of the loop broken at the actuator input.

        Computed without python-control, from the crossovers of the open
        loop ``L = -f_r / u`` (:meth:`open_loop`): a frequency sweep of
        ``L(j w)`` evaluated from the loop's parts (the plant on its Schur
        form, the controller, the lag and the Padé sections in closed form,
        so that lags and delays down to 1e-15 s enter by their effect),
        dense around every pole, with every sign change of ``log |L|`` and
        ``Im L`` refined by regula falsi and verified on ``L`` to 1e-8,
        cross-checked by the imaginary eigenvalues of the Hamiltonian matrix
        and of the Rosenbrock pencil of ``L(s) - L(-s)`` (see
        :mod:`segrocket.wavecontrol._margins`). The cost grows as the number
        of states squared per frequency; the accuracy does not degrade with
        it. A margin is ``inf`` only when neither the sweep nor the
        eigenvalue test finds a crossover.

        A sampled loop's margins are those of its discrete open loop
        ``L(e^(j w T))`` on ``0 < w <= pi / T`` (:meth:`open_loop`), searched
        by the same sweep and Hamiltonian test on its bilinear transform (an
        exact change of variable of the unit circle onto the imaginary axis);
        the frequencies are reported in ``w``, and the delay margin is the
        extra continuous delay ``phase margin / crossover frequency`` (the
        standard sampled definition).

        Returns
        -------
        dict of str to float
            ``gain_margin`` (upper: the loop is stable for actuator gains in
            ``(lower_gain_margin, gain_margin)``), ``gain_margin_db``,
            ``lower_gain_margin`` (0 if none), ``phase_crossover`` [rad/s] of
            ``gain_margin``; ``phase_margin`` [deg] (the smallest in magnitude
            over the gain crossovers) and its ``gain_crossover`` [rad/s];
            ``delay_margin`` [s], the smallest added actuator delay that
            destabilises the loop (over every gain crossover), and the
            ``delay_crossover`` [rad/s] where it does.

        Raises
        ------
        TuningError
            If the closed loop is not stable (margins are not defined).
        IllConditionedError
            If the frequency response does not resolve on the sweep's
            bounded number of frequencies.

        See Also
        --------
        open_loop, delay_margin, segrocket.robustness_study

        References
        ----------
        S. Boyd, V. Balakrishnan and P. Kabamba, Math. Control Signals
        Systems 2 (1989) 207-219 (the Hamiltonian test of ``|L(j w)| = 1``);
        M. Dowell and P. Jarratt, BIT 11 (1971) 168-174 (the Illinois
        regula falsi of the root refinement); G. F. Franklin, J. D. Powell
        and M. L. Workman, *Digital Control of Dynamic Systems*, 3rd ed.
        (1998), Sec. 6.1 (the bilinear transform of a sampled loop).

        Examples
        --------
        >>> from segrocket import chain_plant, close_loop, derive, rocket_chain, rocket_plant, wbc
        >>> vega = derive(3).numeric()
        >>> chain = rocket_chain(vega, "delta", "alpha1")
        >>> m = close_loop(rocket_plant(vega, chain), wbc(chain)).margins()
        >>> round(m["gain_margin"], 3), round(m["phase_margin"], 2), round(m["delay_margin"], 5)
        (1.866, 11.98, 0.0104)
        """
        from ._margins import loop_margins
        return loop_margins(self)

    def delay_margin(self, at: str = "sensor") -> float:
        """The smallest added pure delay at the sensor (or actuator) that destabilises the loop.

        The loop is broken between the plant's sensor ``x1`` and the
        controller's reading of it (``L = -x1 / u``; the controller still
        reads the applied force ``f0`` undelayed), or at the actuator input as
        in :meth:`margins`. The margin is the smallest ``phase margin /
        crossover frequency`` over the gain crossovers ``|L(j w)| = 1``
        (the closed-loop poles can reach the imaginary axis under a delay
        only there), found by the search of :meth:`margins`. For a sampled
        loop the reading is the sampled one and the margin the extra
        continuous delay the sampled loop tolerates (:meth:`margins`).

        Parameters
        ----------
        at : {"sensor", "actuator"}, default "sensor"

        Returns
        -------
        float
            [s]; ``inf`` when no delay destabilises the loop.

        Raises
        ------
        TuningError
            If the closed loop is not stable.
        OptionError
            ``at`` not one of the two.
        IllConditionedError
            If the frequency response does not resolve on the sweep's
            bounded number of frequencies.

        See Also
        --------
        margins, segrocket.robustness_study, segrocket.optimise_blend

        Examples
        --------
        >>> from segrocket import close_loop, derive, rocket_chain, rocket_plant, wbc
        >>> vega = derive(3).numeric()
        >>> chain = rocket_chain(vega, "delta", "alpha1")
        >>> loop = close_loop(rocket_plant(vega, chain), wbc(chain))
        >>> round(loop.delay_margin() * 1e3, 2), round(loop.delay_margin("actuator") * 1e3, 2)
        (9.9, 10.4)
        """
        from .._validation import check_choice
        from ._margins import loop_margins
        where = check_choice("at", at, ("sensor", "actuator"))
        return loop_margins(self, where, gains=False)["delay_margin"]

    def _repr_html_(self) -> str:
        plant = self.plant
        rows: list[list[object]] = [
            ["part", "states", "details"],
            ["plant", 2 * plant.n,
             (f"{plant.n} coordinates ({name_list(plant.coordinates, 4, quoted=False)}) "
             "and velocities")],
            ["controller", self.controller.order, self._controller_text()],
            ["actuator", self.n_actuator_states, self._actuator_text() or "ideal"],
            ["sensor", self.n_states - 2 * plant.n - self.controller.order
             - self.n_actuator_states,
             f"delay {self.sensor_delay:.4g} s (Padé sections)" if self.sensor_delay
             else "ideal"]]
        if self.sample_rate is not None:
            rows.append(["sampling", 1, (f"{self.sample_rate:g} Hz, zero-order hold, one "
                                         f"sample of computation delay (the held command)")])
        return html_table(rows, f"ClosedLoop: {self.n_states} states, input r, sensor "
                                f"{self.names[self.sensor_index]}, reported "
                                f"{name_list(self.names, 8, quoted=False)}")

    def _controller_text(self) -> str:
        ctrl = self.controller
        if isinstance(ctrl, WBCController):
            return f"WBC, ω = {ctrl.omega:.6g} rad/s, k0 = {ctrl.k0:.6g}"
        return ctrl.describe()

    def _actuator_text(self) -> str:
        if self.servo is not None:
            return self.servo.describe()
        return f"first-order lag {self.actuator_lag:.4g} s" if self.actuator_lag else ""

    def __repr__(self) -> str:
        extras = [(self.servo.describe() if self.servo is not None
                   else f"actuator lag {self.actuator_lag:g} s" if self.actuator_lag else ""),
                  f"sensor delay {self.sensor_delay:g} s" if self.sensor_delay else ""]
        extra = "; ".join(e for e in extras if e) or "ideal actuator and sensor"
        if self.sample_rate is not None:
            extra += f"; sampled at {self.sample_rate:g} Hz"
        return (f"ClosedLoop({self.n_states} states, sensor {self.names[self.sensor_index]!r}, "
                f"{extra}; {self._controller_repr()})\n"
                f"  reported: {name_list(self.names, 8, quoted=False)}"
                + (f"\n  plant M diagonal = {short_array(np.diag(self.plant.M), 4)}"
                   if self.plant.n <= 8 else ""))


    def _controller_repr(self) -> str:
        ctrl = self.controller
        if isinstance(ctrl, WBCController):
            return f"omega = {ctrl.omega:.6g}, k0 = {ctrl.k0:.6g}"
        return ctrl.describe()


#: Smallest non-zero sensor delay [s]: the Padé sections' coefficients ~ (sections /
#: delay)^2 exceed the double range below it.
MIN_SENSOR_DELAY = 1e-300


def _servo_from_dict(data: Any) -> Servo | None:
    """The servo of a :meth:`ClosedLoop.to_dict` (None when absent)."""
    if data is None:
        return None
    if not isinstance(data, dict) or set(data) != {"bandwidth", "damping", "position_limit",
                                                   "rate_limit"}:
        raise DataError(f"ClosedLoop servo must be a mapping of bandwidth, damping, "
                        f"position_limit and rate_limit, got {data!r:.200}")
    return Servo(**data)


def check_sensor_delay(sensor_delay: object) -> float:
    """``sensor_delay`` [s]: 0, or a positive number the Padé sections can represent
    (at least :data:`MIN_SENSOR_DELAY`); otherwise a :class:`TuningError`."""
    delay = positive_number("sensor_delay", sensor_delay, error=TuningError,
                            allow_zero=True, unit="s")
    if 0 < delay < MIN_SENSOR_DELAY:
        raise TuningError(f"sensor_delay = {delay:g} s is below {MIN_SENSOR_DELAY:g} s: the "
                          f"Padé sections' coefficients ~ 1/delay^2 leave the double range; "
                          f"give 0 for no delay")
    return delay


def _check_loop_scales(plant: MechanicalPlant, controller: LinearController, lag: float,
                       delay: float, sections: int) -> None:
    """Entry check of :func:`close_loop`: a TuningError (DataError for the plant) if the
    closed-loop matrix could hold inf or NaN, from the magnitudes that multiply in it."""
    arrays = {"M": plant.M, "K": plant.K, "b": plant.b, "c": plant.c}
    for name, value in arrays.items():
        if not np.all(np.isfinite(value)):
            raise DataError(f"plant {name} must be finite; it holds NaN or inf")
    s_min = float(np.linalg.svd(plant.M, compute_uv=False)[-1])
    if not s_min > 0:
        raise DataError("the plant's mass matrix M is singular")
    factors = [("|K| / s_min(M)", float(np.abs(plant.K).max()) / s_min, 1),
               ("|b| / s_min(M)", float(np.abs(plant.b).max()) / s_min, 1),
               ("|c|", float(np.abs(plant.c).max()), 1)]
    if isinstance(controller, WBCController):
        factors += [("omega^2", controller.omega, 2), ("k0", controller.k0, 1),
                    ("1/k0", controller.k0, -1)]
    else:
        factors += [(f"|{key}| of the controller", float(np.abs(m).max(initial=0.0)) or 1.0, 1)
                    for key, m in (("A", controller.A), ("B", controller.B),
                                   ("C", controller.C), ("D", controller.D))]
    if lag > 0:
        factors.append(("1/actuator_lag", lag, -1))
    if delay > 0:
        factors.append(("12 (Padé sections / sensor_delay)^2",
                        delay / (sections * math.sqrt(12)), -2))
    check_scales("the closed loop", factors, error=TuningError)


def close_loop(plant: MechanicalPlant, controller: LinearController, *,
               actuator_lag: float = 0.0, sensor_delay: float = 0.0,
               pade_sections: int = 6, actuator: Servo | None = None,
               sample_rate: float | None = None) -> ClosedLoop:
    """Close the loop of a controller (WBC or any linear one) around a plant.

    Parameters
    ----------
    plant : MechanicalPlant
        From :func:`chain_plant` or :func:`rocket_plant`.
    controller : LinearController
        A :class:`WBCController` (:func:`wbc`), or any :class:`LinearController`
        from ``[x1, f0, r]`` to ``f_r`` (:func:`pd_controller`, :func:`lqg_controller`).
    actuator_lag : float, default 0
        Time constant tau >= 0 of a first-order actuator ``tau f0' = f_r - f0``;
        0 is the ideal actuator ``f0 = f_r`` of the paper.
    sensor_delay : float, default 0
        Pure delay >= 0 on the measured ``x1``, as a cascade of Padé sections
        (phase error below 1e-3 rad up to ``w * delay = 6`` with 6 sections).
    pade_sections : int, default 6
        Number of [2/2] Padé sections, 1..50.
    actuator : Servo, optional
        The actuator model instead of ``actuator_lag``: a second-order gimbal
        servo ``f0'' + 2 zeta w f0' + w^2 f0 = w^2 f_r`` (two states ``f0,
        f0_dot``), or a first-order lag ``Servo(1 / tau, None)`` (the same loop
        as ``actuator_lag=tau``). Linear here: its limits act only in
        :func:`simulate`.
    sample_rate : float, optional
        [Hz] A digital controller: the controller is discretised exactly at ``T
        = 1 / sample_rate`` (the zero-order-hold equivalent of its equations
        driven by the readings sampled at ``t_k = k T``, one augmented matrix
        exponential), the command computed at ``t_k`` is applied from ``t_(k +
        1)`` (one sample of computation delay) and held; the plant, actuator and
        sensor delay stay continuous (:mod:`segrocket.wavecontrol._sampled`).
        The Nyquist frequency ``pi sample_rate`` must exceed the controller's
        fastest pole (the wave filter's bandwidth ``omega``): below it the
        discrete equivalent aliases the filter it stands for. Default: the
        continuous controller.

    Returns
    -------
    ClosedLoop

    Raises
    ------
    ArgumentTypeError
        If the plant, controller or actuator are of the wrong type.
    TuningError
        Negative or non-finite lag or delay, a bad Padé order, both ``actuator``
        and ``actuator_lag``, a ``sample_rate`` that is not a positive finite
        number or whose Nyquist frequency is not above the controller's poles, or
        magnitudes
        (tuning, lag, delay, plant) whose products would overflow the double
        range in the closed-loop matrix (the message names the largest).
    DataError
        A plant with non-finite entries or a singular mass matrix.

    See Also
    --------
    step_response, simulate

    Examples
    --------
    >>> from segrocket import chain_plant, close_loop, derive, rocket_chain, wbc
    >>> chain = rocket_chain(derive(3).numeric(), "delta", "alpha1")
    >>> loop = close_loop(chain_plant(chain), wbc(chain), sensor_delay=0.002)
    >>> loop.n_states  # 3 positions, 3 velocities, 4 controller states, 12 delay states
    22

    A gimbal servo of 30 rad/s and damping 0.7 adds the states ``f0, f0_dot``:

    >>> from segrocket import Servo
    >>> close_loop(chain_plant(chain), wbc(chain), actuator=Servo(30.0, 0.7)).state_names[-2:]
    ('f0', 'f0_dot')

    The same controller run at 100 Hz:

    >>> digital = close_loop(chain_plant(chain), wbc(chain), sample_rate=100.0)
    >>> digital.sample_rate, digital.to_control().dt
    (100.0, 0.01)

    References
    ----------
    G. F. Franklin, J. D. Powell and M. L. Workman, *Digital Control of Dynamic
    Systems*, 3rd ed. (1998), Sec. 4.3 and 6.3 (zero-order-hold equivalents,
    computation delay); C. F. Van Loan, IEEE Trans. Automat. Control 23 (1978)
    395-404 (the augmented exponential).
    """
    check_type("plant", plant, MechanicalPlant, " (see chain_plant, rocket_plant)")
    check_type("controller", controller, LinearController,
               " (see wbc, pd_controller, lqg_controller)")
    actuator_lag = positive_number("actuator_lag", actuator_lag, error=TuningError,
                                   allow_zero=True, unit="s")
    sensor_delay = check_sensor_delay(sensor_delay)
    pade_sections = integer("pade_sections", pade_sections, low=1, high=50, error=TuningError)
    from ._sampled import check_sample_rate
    rate = check_sample_rate(sample_rate, controller)
    servo = check_servo(actuator, actuator_lag)
    if servo is not None and servo.order == 1:
        actuator_lag = servo.lag
    second = servo if servo is not None and servo.order == 2 else None
    _check_loop_scales(plant, controller, actuator_lag, sensor_delay, pade_sections)
    if second is not None:
        check_scales("the closed loop", [("servo bandwidth^2", second.bandwidth, 2)],
                     error=TuningError)
    return _closed(plant, controller, actuator_lag, sensor_delay, pade_sections, servo,
                   second, rate)


def _closed(plant: MechanicalPlant, controller: LinearController, actuator_lag: float,
            sensor_delay: float, pade_sections: int, servo: Servo | None,
            second: Servo | None, rate: float | None) -> ClosedLoop:
    """The :class:`ClosedLoop` of :func:`close_loop`'s checked arguments. Its ideal loop
    (no lag, delay or servo) is built here unchecked: its scales are a subset of the
    loop's, so the loop's checks cover it."""
    F, fr, Yz, Vz, sensor = _assemble(plant, controller, actuator_lag, sensor_delay,
                                      pade_sections, servo=second)
    N = F.shape[0]
    applied = fr[:N + 1]
    if actuator_lag > 0 or second is not None:   # f0 follows the controller states
        applied = np.zeros(N + 1)
        applied[2 * plant.n + controller.order] = 1.0
    Uz = np.vstack([fr[:N + 1], applied])
    dc_loop = None
    fast = float("inf")
    poles: list[complex] = []
    if actuator_lag > 0 or sensor_delay > 0 or second is not None:
        dc_loop = _closed(plant, controller, 0.0, 0.0, 6, None, None, None)
        if actuator_lag > 0:
            fast = 1.0 / actuator_lag
            poles.append(complex(-1.0 / actuator_lag))
        if second is not None:
            fast = min(abs(p) for p in second.poles)
            poles += list(second.poles)
        if sensor_delay > 0:
            h = sensor_delay / pade_sections
            fast = min(fast, float(np.sqrt(12.0)) / h)
            poles += [complex(-3.0, sign * np.sqrt(3.0)) / h
                      for _ in range(pade_sections) for sign in (1.0, -1.0)]
    return ClosedLoop(F[:, :N], F[:, N], Yz, Vz, plant.names, sensor, plant, controller,
                      float(actuator_lag), float(sensor_delay), dc_loop, fast, tuple(poles),
                      Uz, servo, rate)
