"""Frequency responses of closed and open WBC loops, without python-control."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._display import html_table, name_list, text_table
from .._errors import ParameterError
from .._io import Tables
from .._validation import FloatArray, as_finite_vector, check_choice, freeze
from ._margins import StateSpaceResponse
from ._minimal import loop_realisation

if TYPE_CHECKING:
    from ._closed_loop import ClosedLoop

__all__ = ["FrequencyResponse", "frequency_response"]

#: Reprs and HTML show at most this many frequencies.
_ROWS = 8


@dataclass(frozen=True, eq=False)
class FrequencyResponse(Tables):
    """``G(j omega)`` of a loop at real frequencies, one row per output.

    Made by :meth:`ClosedLoop.frequency_response`.

    Attributes
    ----------
    omega : ndarray, shape (n_omega,)
        Frequencies [rad/s], as given.
    values : ndarray of complex, shape (n_outputs, n_omega)
        ``G(j omega)``: row ``i`` is output :attr:`outputs` ``[i]`` per unit of
        :attr:`input` (rad per unit of ``r`` for a rocket attitude; the open
        loop ``L = -f_r / u`` is dimensionless).
    outputs : tuple of str
    input : str
        ``"r"`` (closed loop) or ``"u"`` (loop broken at the actuator).

    See Also
    --------
    ClosedLoop.frequency_response, segrocket.plotting.plot_bode

    Examples
    --------
    >>> from segrocket import derive, simulate
    >>> resp = simulate(derive(3).numeric(), "delta", "alpha1")
    >>> fr = resp.loop.frequency_response([0.0, 1.0])
    >>> fr.values.shape, round(float(fr.magnitude[0, 0]), 9)
    ((6, 2), 1.0)
    """

    omega: FloatArray
    values: np.ndarray
    outputs: tuple[str, ...]
    input: str

    def __post_init__(self) -> None:
        freeze(self, arrays=("omega",))
        values = np.array(self.values, dtype=complex)
        values.flags.writeable = False
        object.__setattr__(self, "values", values)

    @property
    def magnitude(self) -> FloatArray:
        """``|G(j omega)|``, shape (n_outputs, n_omega)."""
        return np.asarray(np.abs(self.values), dtype=float)

    @property
    def phase(self) -> FloatArray:
        """Phase of ``G(j omega)`` [rad], unwrapped along the frequencies as given,
        shape (n_outputs, n_omega)."""
        return np.unwrap(np.angle(self.values), axis=1)

    def __getitem__(self, output: str) -> np.ndarray:
        """The complex response of one output, shape (n_omega,)."""
        from .._validation import lookup_name
        return np.asarray(self.values[lookup_name(output, self.outputs, "output")])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: frequencies, and per output the real and imaginary parts."""
        return {"omega": self.omega.tolist(), "input": self.input,
                "real": {k: self.values[i].real.tolist() for i, k in enumerate(self.outputs)},
                "imag": {k: self.values[i].imag.tolist() for i, k in enumerate(self.outputs)}}

    def to_pandas(self) -> Any:
        """One row per frequency (index ``omega`` [rad/s]), one complex column per output.

        Returns
        -------
        pandas.DataFrame
            ``attrs["input"]`` names the input.

        Raises
        ------
        ImportError
            If pandas is not installed (``pip install 'segrocket[tables]'``).

        See Also
        --------
        to_dict

        Examples
        --------
        >>> from segrocket import derive, simulate
        >>> fr = simulate(derive(3).numeric(), "delta", "alpha1").loop.frequency_response([1.0])
        >>> list(fr.to_pandas().columns)[:3]
        ['alpha1', 'alpha2', 'alpha3']
        """
        from .._io import frequency_frame
        return frequency_frame(self)

    def _rows(self) -> list[list[str]]:
        k = np.unique(np.linspace(0, len(self.omega) - 1, min(_ROWS, len(self.omega)))
                      .round().astype(int))
        mag, ph = self.magnitude, np.degrees(self.phase)
        rows = [["omega [rad/s]", *(f"|{o}|, phase [deg]" for o in self.outputs[:4])]]
        for j in k:
            rows.append([f"{self.omega[j]:.4g}",
                         *(f"{mag[i, j]:.4g}, {ph[i, j]:.1f}" for i in range(min(4, len(
                             self.outputs))))])
        return rows

    def _title(self) -> str:
        return (f"{len(self.omega)} frequencies from {self.omega.min():.3g} to "
                f"{self.omega.max():.3g} rad/s, input {self.input}, outputs "
                f"{name_list(self.outputs, 8, quoted=False)}")

    def __repr__(self) -> str:
        return f"FrequencyResponse({self._title()})\n" + text_table(self._rows(), "l" + "r" * 4)

    def _repr_html_(self) -> str:
        return html_table(self._rows(), f"Frequency response: {self._title()}")


def frequency_response(loop: ClosedLoop, omega: object, at: str = "closed"
                       ) -> FrequencyResponse:
    """``G(j omega)`` of the minimal realisation, by its complex Schur form (see
    :meth:`ClosedLoop.frequency_response`)."""
    where = check_choice("at", at, ("closed", "actuator"))
    w = as_finite_vector("omega", [omega] if np.isscalar(omega) else omega)
    A, B, C, D, _names = loop_realisation(loop, where, minimal=True)
    response = StateSpaceResponse(A, B, C, D)
    poles, n = response.poles, A.shape[0]
    tol = 1e3 * max(n, 1) * float(np.finfo(float).eps) * max(response.norm, 1.0)
    for wk in w:
        gap = np.abs(1j * wk - poles)
        if n and gap.min() <= tol * max(1.0, abs(wk)):
            pole = poles[int(np.argmin(gap))]
            raise ParameterError(f"omega = {wk:g} rad/s is a pole of the loop on the "
                                 f"imaginary axis ({pole.real:.3g}{pole.imag:+.6g}j): the "
                                 f"response is infinite there; leave it out")
    values = response.responses(w)
    outputs = loop.names if where == "closed" else ("y",)
    return FrequencyResponse(w, values, tuple(outputs), "r" if where == "closed" else "u")
