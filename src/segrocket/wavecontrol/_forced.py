"""Responses of closed loops to any input signal and to an initial state.

:meth:`ClosedLoop.forced_response` drives the loop ``z' = A z + B r + B_d d`` by a
reference ``r(t)`` and disturbances ``d(t)`` from an initial state ``z(t_0)``;
:meth:`ClosedLoop.initial_response` is the free response. The signals are taken as
linear between the points of the time grid (a first-order hold, as
:func:`control.forced_response` does), for which the response at the grid points is
exact: one ``expm`` of an augmented matrix per step length
(:func:`._propagate.forced_outputs`).

Disturbance inputs (:attr:`ClosedLoop.disturbance_names`; on a stacked rocket also by
station, ``"f@20"``, ``"torque@4.5"``):

* ``"u"``: added to the command into the actuator (where :meth:`ClosedLoop.open_loop`
  breaks the loop): through the actuator's lag, if any, and read by the controller
  as part of the applied force ``f0``, as WBC measures it;
* a rocket input (``"delta"``, ``"f2"``, ...; :attr:`MechanicalPlant.inputs`) [its
  units]: the loop's own actuator (a single-input pair) takes it at its command,
  as ``"u"`` in chain units (``u = d / (sign w)``); any other input, and every input of
  a blend, acts on the structure alone, ``M q'' + ... = b f0 + E_k d``;
* ``"torque_<attitude>"`` (``"torque_alpha3"``) [N m]: a torque on the body of an
  attitude ``alpha_j``, the generalised force ``C_j^T tau`` (virtual work
  ``tau d alpha_j``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from .._display import html_table, name_list, text_table
from .._errors import ArgumentTypeError, DataError, ShapeError
from .._io import Tables
from .._threads import blas_threads
from .._validation import (
    FloatArray,
    FrozenDict,
    as_finite_vector,
    check_work,
    freeze,
    lookup_name,
    readonly,
    real_number,
)
from ._propagate import balance, forced_outputs, step_groups

if TYPE_CHECKING:
    from ._closed_loop import ClosedLoop

__all__ = ["ForcedResponse", "forced_response", "initial_response", "disturbance_names",
           "Signal", "SimulatedSignals", "simulated_signals"]

#: A signal: a constant (a step from ``t[0]``), samples on the grid, or a function of t.
Signal = float | npt.ArrayLike | Callable[[Any], Any]

#: Reprs and HTML of responses with more outputs show this many.
_ROWS = 12


@dataclass(frozen=True, eq=False)
class ForcedResponse(Tables):
    """Response of every reported position of a closed loop to input signals and an initial state.

    Made by :meth:`ClosedLoop.forced_response` and :meth:`ClosedLoop.initial_response`.
    Exact at the samples for inputs linear between them. Arrays are read-only.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
        The time grid [s], as given (strictly increasing, any spacing).
    y : mapping of str to ndarray, shape (n_t,)
        Every reported position of the loop (:attr:`ClosedLoop.names`), in the
        units of the reference (rad for rocket attitudes).
    inputs : mapping of str to ndarray, shape (n_t,)
        The input signals on the grid: ``"r"`` (the reference) if given, then
        every disturbance by its name; empty for an initial response.
    x0 : ndarray, shape (n_states,)
        The initial state at ``t[0]``, in the order of :attr:`ClosedLoop.state_names`.
    sensor : str
        The name of the measured output.
    loop : ClosedLoop
        The linear loop this is the exact response of; for a simulated plant
        (:func:`segrocket.simulate` with ``plant=`` or limits), the loop the
        controller was designed on.
    plant : str
        ``"linear"`` (exact), ``"nonlinear"`` or ``"linear, saturated"``
        (integrated numerically by :func:`segrocket.simulate`).
    actuators : mapping of str to ndarray, shape (n_t,)
        Actuator histories of a simulated loop (as :attr:`StepResponse.actuators`);
        empty for the exact linear response.

    See Also
    --------
    ClosedLoop.forced_response, ClosedLoop.initial_response, StepResponse

    Examples
    --------
    >>> import numpy as np
    >>> from segrocket import derive, simulate
    >>> loop = simulate(derive(3).numeric(), "delta", "alpha1").loop
    >>> t = np.linspace(0.0, 20.0, 2001)
    >>> resp = loop.forced_response(t, reference=np.minimum(t, 1.0))
    >>> list(resp.inputs), round(resp.final["alpha3"], 6)
    (['r'], 1.0)
    """

    t: FloatArray
    y: Mapping[str, FloatArray]
    inputs: Mapping[str, FloatArray]
    x0: FloatArray
    sensor: str
    loop: ClosedLoop
    plant: str = "linear"
    actuators: Mapping[str, FloatArray] = field(default_factory=FrozenDict)

    def __post_init__(self) -> None:
        freeze(self, arrays=("t", "x0"))
        for name in ("y", "inputs", "actuators"):
            object.__setattr__(self, name, FrozenDict(
                {k: readonly(v) for k, v in getattr(self, name).items()}))

    @property
    def final(self) -> Mapping[str, float]:
        """Every output at the last sample ``t[-1]``."""
        return FrozenDict({k: float(v[-1]) for k, v in self.y.items()})

    @property
    def peak(self) -> Mapping[str, float]:
        """Every output's largest magnitude over the samples."""
        return FrozenDict({k: float(np.abs(v).max()) for k, v in self.y.items()})

    @property
    def peak_time(self) -> Mapping[str, float]:
        """The sample time [s] of every output's :attr:`peak` (the first, if repeated)."""
        return FrozenDict({k: float(self.t[int(np.argmax(np.abs(v)))])
                           for k, v in self.y.items()})

    def to_pandas(self, inputs: bool = False) -> Any:
        """The histories as a table: one row per sample, indexed by ``t``.

        Parameters
        ----------
        inputs : bool, default False
            Also the input signals, as columns ``input:<name>``.

        Returns
        -------
        pandas.DataFrame
            Columns: the outputs (then the inputs); index ``t`` [s].

        Raises
        ------
        ImportError
            If pandas is not installed (``pip install 'segrocket[tables]'``).

        Examples
        --------
        >>> import numpy as np
        >>> from segrocket import derive, simulate
        >>> loop = simulate(derive(3).numeric(), "delta", "alpha1").loop
        >>> resp = loop.forced_response(np.linspace(0.0, 1.0, 11), reference=1.0)
        >>> frame = resp.to_pandas(inputs=True)
        >>> frame.index.name, list(frame.columns)[-2:], frame.shape
        ('t', ['x3', 'input:r'], (11, 7))
        """
        import pandas as pd  # type: ignore[import-untyped,unused-ignore]
        columns: dict[str, Any] = dict(self.y)
        if inputs:
            columns.update({f"input:{k}": v for k, v in self.inputs.items()})
        return pd.DataFrame(columns, index=pd.Index(self.t, name="t"))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary: ``t``, ``y``, ``inputs``, ``x0`` (by state name), ``sensor``.

        Returns
        -------
        dict

        Examples
        --------
        >>> import numpy as np
        >>> from segrocket import derive, simulate
        >>> loop = simulate(derive(3).numeric(), "delta", "alpha1").loop
        >>> d = loop.initial_response(np.linspace(0.0, 1.0, 5), {"theta": 0.01}).to_dict()
        >>> d["x0"]["theta"], len(d["y"]["alpha1"])
        (0.01, 5)
        """
        return {"t": self.t.tolist(), "y": {k: v.tolist() for k, v in self.y.items()},
                "inputs": {k: v.tolist() for k, v in self.inputs.items()},
                "x0": dict(zip(self.loop.state_names, self.x0.tolist(), strict=True)),
                "sensor": self.sensor}

    def _shown(self) -> list[str]:
        names = list(self.y)
        if len(names) <= _ROWS:
            return names
        largest = sorted(names, key=lambda n: -self.peak[n])[:_ROWS - 1]
        keep = {self.sensor, *largest}
        return [n for n in names if n in keep]

    def _rows(self) -> list[list[str]]:
        peak, when, final = self.peak, self.peak_time, self.final
        rows = [["output", "peak |y|", "at t [s]", "final (at t_end)"]]
        for name in self._shown():
            rows.append([name + (" (sensor)" if name == self.sensor else ""),
                         f"{peak[name]:.4g}", f"{when[name]:.4g}", f"{final[name]:.6g}"])
        return rows

    def _title(self) -> str:
        given = name_list(list(self.inputs), 6, quoted=False) if self.inputs else "none"
        start = "at rest" if not np.any(self.x0) else "from x0"
        shown = len(self._shown())
        more = (f"; {shown} of {len(self.y)} outputs shown: the sensor and the largest"
                if shown < len(self.y) else "")
        return (f"t = {self.t[0]:.4g} .. {self.t[-1]:.4g} s, {self.t.size} samples, "
                f"inputs {given}, {start}{more}")

    def __repr__(self) -> str:
        plant = "" if self.plant == "linear" else f"{self.plant} plant, "
        return (f"ForcedResponse({plant}{self._title()})\n"
                + text_table(self._rows(), "lrrr"))

    def _repr_html_(self) -> str:
        how = ("exact for inputs linear between the samples" if self.plant == "linear"
               else f"{self.plant} plant, simulated")
        return html_table(self._rows(), f"Forced response ({how}): {self._title()}")


def disturbance_names(loop: ClosedLoop) -> tuple[str, ...]:
    """The disturbance inputs of ``loop`` (see :meth:`ClosedLoop.disturbance_names`)."""
    return ("u", *loop.plant.inputs)


def _resolve(loop: ClosedLoop, key: object, seen: Mapping[str, object]) -> str:
    """The disturbance input ``key`` names (a name by station resolved on the plant)."""
    from .._errors import NameLookupError
    from ._plant import input_name
    if key == "u":
        name = "u"
    else:
        try:
            name = input_name(loop.plant, key)
        except NameLookupError:
            if isinstance(key, str) and "@" in key and loop.plant.stations is not None:
                raise
            lookup_name(key, disturbance_names(loop), "disturbance input")
            raise
    if name in seen:
        raise DataError(f"disturbances name the input {name!r} twice (as {seen[name]!r} and "
                        f"{key!r}); give one signal per input")
    return name


def _actuator_column(loop: ClosedLoop) -> FloatArray:
    """The input column of the actuator command ``u`` (the loop broken at the actuator)."""
    _A, B, _C, _D = loop._open_matrices("actuator")
    return np.asarray(B[:, 0], dtype=float)


def _disturbance_column(loop: ClosedLoop, name: str) -> FloatArray:
    """The column of ``z'`` that disturbance ``name`` drives (module notes)."""
    plant = loop.plant
    if name == "u":
        return _actuator_column(loop)
    k = plant.inputs.index(name)
    weights = np.asarray(plant.weights)
    if weights[k] != 0 and np.count_nonzero(weights) == 1:  # the loop's own actuator
        return _actuator_column(loop) / float(weights[k])
    n = plant.n
    assert plant.E is not None
    column = np.zeros(loop.n_states)
    column[n:2 * n] = np.linalg.solve(plant.M, plant.E[:, k])
    return column


def _grid(t: object) -> FloatArray:
    grid = as_finite_vector("t", t)
    if grid.size < 2:
        raise ShapeError(f"t must hold at least 2 times, got {grid.size}")
    bad = np.flatnonzero(np.diff(grid) <= 0)
    if bad.size:
        i = int(bad[0])
        raise DataError(f"t must be strictly increasing; t[{i}] = {grid[i]:g} s is followed "
                        f"by t[{i + 1}] = {grid[i + 1]:g} s")
    return grid


def _signal(name: str, value: object, t: FloatArray) -> FloatArray:
    """``value`` on the grid ``t``: a constant, samples of shape (n_t,), or a function of t
    (called with the grid, or with each time if it does not take an array)."""
    if callable(value):
        try:
            raw = np.asarray(value(t.copy()), dtype=float)
            if raw.shape not in ((), t.shape):
                raise ValueError
        except (TypeError, ValueError):
            try:
                raw = np.array([float(value(float(tk))) for tk in t])
            except Exception as exc:
                raise DataError(f"{name}: the function did not give one real number per "
                                f"time ({type(exc).__name__}: {exc}); give f(t) -> float or "
                                f"samples on t") from exc
        if raw.shape == ():
            raw = np.full(t.shape, float(raw))
        return as_finite_vector(f"{name} (its values on t)", raw, length=t.size)
    if np.ndim(value) == 0 and not isinstance(value, (str, bytes)):  # type: ignore[arg-type]
        return np.full(t.shape, real_number(name, value))
    if isinstance(value, (str, bytes)):
        raise ArgumentTypeError(f"{name} must be a number, samples on t or a function of t, "
                                f"got {value!r}")
    return as_finite_vector(name, value, length=t.size)


def _initial_state(loop: ClosedLoop, x0: object) -> FloatArray:
    names = loop.state_names
    if x0 is None:
        return np.zeros(len(names))
    if isinstance(x0, Mapping):
        z = np.zeros(len(names))
        for key, value in x0.items():
            z[lookup_name(key, names, "state")] = real_number(f"x0[{key!r}]", value)
        return z
    return as_finite_vector(f"x0 (a state per name of loop.state_names: "
                            f"{name_list(names, 6, quoted=False)})", x0, length=len(names))


#: Lag and delay poles this many times faster than every mode of the ideal loop are
#: negligible (the rule of :func:`segrocket.step_response`): the ideal loop is propagated.
_NEGLIGIBLE = 1e8


def _propagated_loop(loop: ClosedLoop, z0: FloatArray) -> ClosedLoop:
    """``loop``, or its ideal :attr:`ClosedLoop.dc_loop` when the lag and delay poles are
    more than ``_NEGLIGIBLE`` times faster than every mode of it and start at rest: they
    then move the responses by ``O(|lambda| / fast pole) <= 1e-8``, less than the rounding
    they cause in the full matrix (entries ~1e24 for a 1e-12 s delay)."""
    ideal = loop.dc_loop
    if ideal is None or np.any(z0[ideal.n_states:]):
        return loop
    slowest = float(np.abs(np.linalg.eigvals(balance(ideal.A)[0])).max())
    return ideal if loop.fast_pole > _NEGLIGIBLE * slowest else loop


def _propagate(loop: ClosedLoop, t: FloatArray, keys: list[str],
               signals: list[FloatArray], z0: FloatArray) -> FloatArray:
    """The outputs of ``loop`` driven by the inputs ``keys`` (``"r"`` or a disturbance)."""
    run = _propagated_loop(loop, z0)
    N, n_out, p = run.n_states, run.Yz.shape[0], len(keys)
    groups = step_groups(t)[0].size
    check_work(f"a forced response of {t.size} samples of {n_out} outputs ({N} states, "
               f"{groups} step lengths)",
               8.0 * (t.size * (2 * N + 2 * n_out + p + 1) + groups * N * (N + 2 * p)),
               error=DataError, hint="use fewer samples")
    columns = [np.asarray(run.B, dtype=float) if key == "r" else _disturbance_column(run, key)
               for key in keys]
    Bu = np.column_stack(columns) if columns else np.zeros((N, 0))
    U = np.vstack(signals) if signals else np.zeros((0, t.size))
    with blas_threads(N):
        return forced_outputs(run.A, Bu, run.Yz, t, U, z0[:N])


def forced_response(loop: ClosedLoop, t: object, reference: object = None,
                    disturbances: object = None, x0: object = None) -> ForcedResponse:
    """The loop's response to a reference, disturbances and an initial state (see
    :meth:`ClosedLoop.forced_response`)."""
    grid = _grid(t)
    inputs: dict[str, FloatArray] = {}
    if reference is not None:
        inputs["r"] = _signal("reference", reference, grid)
    if disturbances is not None:
        if not isinstance(disturbances, Mapping):
            raise ArgumentTypeError(f"disturbances must map input names to signals, e.g. "
                                    f"{{'torque_alpha3': 1e4}}, got "
                                    f"{type(disturbances).__name__}")
        given: dict[str, object] = {}
        for key, value in disturbances.items():
            name = _resolve(loop, key, given)
            given[name] = key
            inputs[name] = _signal(f"disturbances[{key!r}]", value, grid)
    z0 = _initial_state(loop, x0)
    Y = _propagate(loop, grid, list(inputs), list(inputs.values()), z0)
    return ForcedResponse(grid, {name: Y[i] for i, name in enumerate(loop.names)}, inputs, z0,
                          loop.names[loop.sensor_index], loop)


def initial_response(loop: ClosedLoop, t: object, x0: object) -> ForcedResponse:
    """The free response from ``x0`` (see :meth:`ClosedLoop.initial_response`)."""
    grid = _grid(t)
    if x0 is None:
        raise ArgumentTypeError("initial_response needs x0: a state per name of "
                                "loop.state_names, or a mapping of some of them")
    z0 = _initial_state(loop, x0)
    Y = _propagate(loop, grid, [], [], z0)
    return ForcedResponse(grid, {name: Y[i] for i, name in enumerate(loop.names)}, {}, z0,
                          loop.names[loop.sensor_index], loop)


def _function(name: str, value: object, t: FloatArray) -> Callable[[float], float]:
    """A signal of the simulated loop as a function of one time (checked finite on ``t``)."""
    if callable(value):
        def f(s: float) -> float:
            return float(value(s))
        try:
            on_grid = np.array([f(float(tk)) for tk in t])
        except Exception as exc:
            raise DataError(f"{name}: the function did not give one real number per time "
                            f"({type(exc).__name__}: {exc}); give f(t) -> float") from exc
        as_finite_vector(f"{name} (its values on the output grid)", on_grid)
        return f
    if np.ndim(value) == 0 and not isinstance(value, (str, bytes)):  # type: ignore[arg-type]
        constant = real_number(name, value)
        return lambda s: constant
    raise ArgumentTypeError(f"{name}: a simulated loop takes a number (a step) or a function "
                            f"of t, got {type(value).__name__}; for samples on a grid give "
                            f"lambda t: numpy.interp(t, grid, samples)")


@dataclass(frozen=True, eq=False)
class SimulatedSignals:
    """The reference and disturbances of a simulated loop (:func:`segrocket.simulate`), as
    functions of time, split by where they act: the reference, the actuator command
    (``(f, factor)``), a rocket input (``(f, k)``) and a generalised force (``(f, column)``)."""

    loop: ClosedLoop
    names: tuple[str, ...]
    functions: tuple[Callable[[float], float], ...]
    reference: Callable[[float], float] | None
    command: tuple[tuple[Callable[[float], float], float], ...]
    inputs: tuple[tuple[Callable[[float], float], int], ...]
    forces: tuple[tuple[Callable[[float], float], FloatArray], ...]
    n_inputs: int

    def reference_at(self, t: float) -> float:
        return 0.0 if self.reference is None else self.reference(t)

    def command_at(self, t: float) -> float:
        return sum((factor * f(t) for f, factor in self.command), 0.0)

    def inputs_at(self, t: float) -> FloatArray:
        u = np.zeros(self.n_inputs)
        for f, k in self.inputs:
            u[k] += f(t)
        return u

    def force_at(self, t: float) -> FloatArray:
        return np.asarray(sum((column * f(t) for f, column in self.forces),
                              np.zeros(self.loop.plant.n)))

    def on_grid(self, t: FloatArray) -> dict[str, FloatArray]:
        return {name: np.array([f(float(tk)) for tk in t])
                for name, f in zip(self.names, self.functions, strict=True)}


def simulated_signals(loop: ClosedLoop, reference: object, disturbances: object,
                      n_inputs: int, t: FloatArray) -> SimulatedSignals:
    """The signals of :func:`segrocket.simulate` (numbers or functions of t), checked on the
    output grid ``t``; ``n_inputs`` rocket inputs come first in the plant's inputs."""
    names: list[str] = []
    functions: list[Callable[[float], float]] = []
    ref = None
    if reference is not None:
        ref = _function("reference", reference, t)
        names.append("r")
        functions.append(ref)
    command: list[tuple[Callable[[float], float], float]] = []
    inputs: list[tuple[Callable[[float], float], int]] = []
    forces: list[tuple[Callable[[float], float], FloatArray]] = []
    if disturbances is not None:
        if not isinstance(disturbances, Mapping):
            raise ArgumentTypeError(f"disturbances must map input names to signals, e.g. "
                                    f"{{'torque_alpha3': 1e4}}, got "
                                    f"{type(disturbances).__name__}")
        plant = loop.plant
        weights = np.asarray(plant.weights)
        given: dict[str, object] = {}
        for key, value in disturbances.items():
            name = _resolve(loop, key, given)
            given[name] = key
            f = _function(f"disturbances[{key!r}]", value, t)
            names.append(name)
            functions.append(f)
            if name == "u":
                command.append((f, 1.0))
                continue
            k = plant.inputs.index(name)
            if weights[k] != 0 and np.count_nonzero(weights) == 1:
                command.append((f, 1.0 / float(weights[k])))
            elif k < n_inputs:
                inputs.append((f, k))
            else:
                assert plant.E is not None
                forces.append((f, np.array(plant.E[:, k])))
    return SimulatedSignals(loop, tuple(names), tuple(functions), ref, tuple(command),
                            tuple(inputs), tuple(forces), n_inputs)
