"""Mechanical plants of the WBC loop: ``M q'' + K q = b f0``, sensor ``x1 = c q``.

:func:`chain_plant` is the equivalent chain itself, :func:`rocket_plant` the full rocket
driven on the chain's input (a single input or a blend) and sensed by its output.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._display import html_table, name_list
from .._errors import DataError, NameLookupError, ShapeError
from .._validation import FloatArray, check_type, freeze
from ..core._chain import EquivalentChain
from ..core._weights import blend_label
from ..model._numeric import NumericRocket
from ..model._stations import Stations, stations_of
from ._loop_matrices import sensor_rows

__all__ = ["MechanicalPlant", "chain_plant", "rocket_plant", "blend_vectors", "chain_vectors",
           "input_name", "reported_positions"]

#: Relative tolerance of "the same vehicle": the lengths of a design and a truth model.
_SAME_LENGTH = 1e-9


@dataclass(frozen=True, eq=False)
class MechanicalPlant:
    """``M q'' + D q' + K q = b f0``, sensor ``x1 = c q``, reported positions ``Y q``.

    Made by :func:`chain_plant` or :func:`rocket_plant`.

    Attributes
    ----------
    M, K : ndarray, shape (n, n)
    b, c : ndarray, shape (n,)
        Actuator direction and sensor row.
    Y : ndarray, shape (n_reported, n)
        Rows of the reported positions.
    names : tuple of str
        Names of the reported positions (one of them is the sensor).
    coordinates : tuple of str
        Names of the coordinates q (default ``q1..qn``; ``x1..xn`` for a chain,
        ``theta, phi1, ...`` for a rocket).
    D : ndarray, shape (n, n)
        Damping (the rocket model's dashpots; zero by default and for a chain).
    inputs : tuple of str
        Names of the plant's external inputs, the disturbances a loop's
        :meth:`~segrocket.ClosedLoop.forced_response` takes besides its
        actuator: for a rocket its inputs (``delta, f1, ...``) and a torque
        ``torque_<attitude>`` [N m] on the body of every attitude output; empty
        for a chain.
    E : ndarray, shape (n, len(inputs))
        Their generalised forces: ``M q'' + D q' + K q = b f0 + E d``. A torque
        on the body of attitude ``alpha_j = C_j q`` does the virtual work
        ``tau C_j dq``: its column is ``C_j^T``.
    weights : ndarray, shape (len(inputs),)
        The actuator in these inputs, ``b = E @ weights`` (the chain's input
        weights times its sign; zero on the torques).
    stations : object or None
        Where a stacked rocket's signals sit along it (from its description),
        so that inputs can be named by station (``"f@20"``: the thruster
        nearest 20 m; ``"torque@4.5"``: the torque on the body holding 4.5 m);
        ``None`` for other plants.

    Examples
    --------
    >>> from segrocket import chain_plant, equivalent_chain
    >>> plant = chain_plant(equivalent_chain([0.0, 2.0], [0.5, 0.5], [1.0, 1.0]))
    >>> plant.n, plant.names
    (2, ('x1', 'x2'))
    """

    M: FloatArray
    K: FloatArray
    b: FloatArray
    c: FloatArray
    Y: FloatArray
    names: tuple[str, ...]
    coordinates: tuple[str, ...] = ()
    D: FloatArray | None = None
    inputs: tuple[str, ...] = ()
    E: FloatArray | None = None
    weights: FloatArray | None = None
    stations: Stations | None = None

    def __post_init__(self) -> None:
        n = np.shape(self.M)[0]
        if self.D is None:
            object.__setattr__(self, "D", np.zeros((n, n)))
        p = len(self.inputs)
        if self.E is None:
            object.__setattr__(self, "E", np.zeros((n, p)))
        if self.weights is None:
            object.__setattr__(self, "weights", np.zeros(p))
        shapes = {"M": (n, n), "K": (n, n), "b": (n,), "c": (n,), "Y": (len(self.names), n),
                  "D": (n, n), "E": (n, p), "weights": (p,)}
        for key, shape in shapes.items():
            if np.shape(getattr(self, key)) != shape:
                raise ShapeError(f"plant {key} must have shape {shape}, "
                                 f"got {np.shape(getattr(self, key))}")
        if not self.coordinates:
            object.__setattr__(self, "coordinates", tuple(f"q{i + 1}" for i in range(n)))
        if len(self.coordinates) != n:
            raise ShapeError(f"plant coordinates must name {n} coordinates, got "
                             f"{len(self.coordinates)}")
        freeze(self, arrays=tuple(shapes), names=("names", "coordinates", "inputs"))

    def __repr__(self) -> str:
        return (f"MechanicalPlant(n={self.n}, M q'' + D q' + K q = b f0; "
                f"q = {name_list(self.coordinates)}, "
                f"reported {name_list(self.names, 8, quoted=False)})")

    def _repr_html_(self) -> str:
        rows: list[list[object]] = [["coordinate", "b (force direction)", "c (sensor row)",
                                     "M diagonal"]]
        for i, q in enumerate(self.coordinates[:12]):
            rows.append([q, f"{self.b[i]:.4g}", f"{self.c[i]:.4g}", f"{self.M[i, i]:.4g}"])
        more = f" (first 12 of {self.n} shown)" if self.n > 12 else ""
        return html_table(rows, f"MechanicalPlant: {self.n} coordinates, "
                                f"M q'' + D q' + K q = b f0, "
                                f"sensor x1 = c q; reported {', '.join(self.names[:8])}"
                                f"{', ...' if len(self.names) > 8 else ''}{more}")

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON dictionary of the plant (``kind`` ``"MechanicalPlant"``).

        Returns
        -------
        dict
            ``M, K, D, b, c, Y`` as (nested) lists, ``names``, ``coordinates``.

        See Also
        --------
        from_dict

        Examples
        --------
        >>> from segrocket import MechanicalPlant, chain_plant, equivalent_chain
        >>> plant = chain_plant(equivalent_chain([0.0, 2.0], [0.5, 0.5], [1.0, 1.0]))
        >>> MechanicalPlant.from_dict(plant.to_dict()).names
        ('x1', 'x2')
        """
        from .._io import encode
        optional: dict[str, Any] = {}
        if self.inputs:
            optional.update({"inputs": list(self.inputs), "E": encode(self.E),
                             "weights": encode(self.weights)})
        if self.stations is not None:
            optional["stations"] = {"length": encode(self.stations.length),
                                    "spans": encode(dict(self.stations.spans)),
                                    "points": encode(dict(self.stations.points))}
        return {"kind": "MechanicalPlant",
                **{key: encode(getattr(self, key)) for key in ("M", "K", "D", "b", "c", "Y")},
                "names": list(self.names), "coordinates": list(self.coordinates), **optional}

    @classmethod
    def from_dict(cls, data: Any) -> MechanicalPlant:
        """The plant written by :meth:`to_dict`.

        Parameters
        ----------
        data : mapping
            A parsed :meth:`to_dict`.

        Returns
        -------
        MechanicalPlant

        Raises
        ------
        ArgumentTypeError
            ``data`` not a mapping.
        DataError, ShapeError
            A missing key, arrays that are not rectangular lists of numbers or of
            inconsistent shapes, or another ``kind``.

        See Also
        --------
        to_dict

        Examples
        --------
        >>> from segrocket import MechanicalPlant, chain_plant, equivalent_chain
        >>> plant = chain_plant(equivalent_chain([0.0, 2.0], [0.5, 0.5], [1.0, 1.0]))
        >>> bool((MechanicalPlant.from_dict(plant.to_dict()).K == plant.K).all())
        True
        """
        from .._io import check_kind, decode_array, decode_float, field, names
        kind = "MechanicalPlant"
        data = check_kind(data, kind)
        arrays = {key: decode_array(key, field(data, key, kind), ndim)
                  for key, ndim in (("M", 2), ("K", 2), ("D", 2), ("b", 1), ("c", 1), ("Y", 2))}
        inputs: tuple[str, ...] = ()
        E = weights = None
        if "inputs" in data:
            inputs = names(data, "inputs", kind)
            E = decode_array("E", field(data, "E", kind), 2)
            weights = decode_array("weights", field(data, "weights", kind), 1)
        stations = None
        if "stations" in data:
            raw = field(data, "stations", kind)
            if not isinstance(raw, Mapping):
                raise DataError(f"{kind} stations must be a mapping, got {raw!r}")
            stations = Stations(
                decode_float("stations length", field(raw, "length", kind)),
                {str(k): tuple(decode_array(f"stations span {k!r}", v, 1).tolist())
                 for k, v in field(raw, "spans", kind).items()},
                {str(k): decode_float(f"stations point {k!r}", v)
                 for k, v in field(raw, "points", kind).items()})
        return cls(arrays["M"], arrays["K"], arrays["b"], arrays["c"], arrays["Y"],
                   names(data, "names", kind), names(data, "coordinates", kind), arrays["D"],
                   inputs, E, weights, stations)

    def to_control(self) -> Any:
        """The plant as a named ``control.StateSpace`` (python-control).

        States ``[q, q']`` named after :attr:`coordinates` (velocities with
        ``_dot``); input ``f0`` (the chain force: the rocket input times the
        pair's sign); outputs :attr:`names` (``x1`` is the sensor); system
        name ``"plant"``.

        Returns
        -------
        control.StateSpace

        Raises
        ------
        ImportError
            If python-control is not installed (``pip install 'segrocket[control]'``).

        See Also
        --------
        segrocket.WBCController.to_control, segrocket.ClosedLoop.to_control

        Examples
        --------
        >>> from segrocket import derive, rocket_chain, rocket_plant
        >>> vega = derive(3).numeric()
        >>> sys = rocket_plant(vega, rocket_chain(vega, "-f2", "alpha2")).to_control()
        >>> sys.input_labels, sys.output_labels[:3], sys.state_labels[:3]
        (['f0'], ['alpha1', 'alpha2', 'alpha3'], ['theta', 'phi1', 'phi2'])
        """
        from .._control import second_order, statespace, velocity_names
        MK = np.linalg.solve(self.M, np.column_stack([self.K, self.b, self.damping]))
        n = self.n
        A, B, C, D = second_order(MK[:, :n], MK[:, n:n + 1], self.Y, MK[:, n + 1:])
        return statespace(A, B, C, D, inputs=("f0",), outputs=self.names,
                          states=velocity_names(self.coordinates), name="plant")

    @property
    def n(self) -> int:
        """Number of plant coordinates."""
        return int(self.M.shape[0])

    @property
    def damping(self) -> FloatArray:
        """``D`` as an array (never None)."""
        assert self.D is not None
        return self.D


def chain_plant(chain: EquivalentChain) -> MechanicalPlant:
    """The equivalent chain itself: force and sensor on mass 1, positions x1..xn.

    Parameters
    ----------
    chain : EquivalentChain

    Returns
    -------
    MechanicalPlant

    Raises
    ------
    ArgumentTypeError
        If ``chain`` is not an :class:`EquivalentChain`.

    See Also
    --------
    rocket_plant, close_loop

    Examples
    --------
    >>> from segrocket import chain_plant, derive, rocket_chain
    >>> plant = chain_plant(rocket_chain(derive(3).numeric(), "delta", "alpha1"))
    >>> plant.names
    ('x1', 'x2', 'x3')
    """
    check_type("chain", chain, EquivalentChain)
    n = chain.n
    e1 = np.eye(n)[0]
    names = tuple(f"x{i + 1}" for i in range(n))
    return MechanicalPlant(chain.mass_matrix(), chain.stiffness_matrix(), e1, e1, np.eye(n),
                           names, names)


def rocket_plant(rocket: NumericRocket, chain: EquivalentChain) -> MechanicalPlant:
    """The full rocket driven by ``sign * f0`` on the chain's input, sensed by its output.

    Parameters
    ----------
    rocket : NumericRocket
        The model the loop is closed around: the chain's own model, or any other
        model of the same vehicle (another number of segments, another distribution,
        with damping) when both are segmented rockets (models with stations, see
        :mod:`segrocket.model._stations`).
    chain : EquivalentChain
        The chain of one of a rocket's pairs or blends (from :func:`rocket_chain`, on
        every mode or a reduced model): the plant input is ``sign * sum_k w_k B[:, k]``,
        the sensor ``sum_i v_i C[i]``. On a model with the chain's coordinates (its own
        model, or the same model with other numbers: a dispersed vehicle, other segment
        lengths) the signals are the chain's, by name. On another model each of the
        chain's inputs and outputs is moved to its station there (``chain.stations``):
        an attitude sensor to the segment that holds its station, a thruster to the
        thruster nearest its station, the engine's gimbal to the gimbal.

    Returns
    -------
    MechanicalPlant
        Reported positions: every segment attitude ``alpha1..alphaN`` and, on the
        chain's own model, the chain positions ``x = P q`` (named ``x1..xn``).

    Raises
    ------
    ArgumentTypeError
        Arguments of the wrong kind, or a chain not built from a rocket pair.
    ShapeError
        A chain of a model with other coordinates than ``rocket`` without stations to
        move it by, or moved by station to a vehicle of another length (beyond 1e-9
        relative).
    NameLookupError
        A signal of the chain that ``rocket`` has no counterpart of.

    See Also
    --------
    chain_plant, close_loop, simulate

    Examples
    --------
    >>> from segrocket import derive, rocket_chain, rocket_plant
    >>> vega = derive(3).numeric()
    >>> plant = rocket_plant(vega, rocket_chain(vega, "-f3", "alpha3"))
    >>> plant.names
    ('alpha1', 'alpha2', 'alpha3', 'x1', 'x2', 'x3')

    The 3-segment design flown on a 6-segment model of the same vehicle:

    >>> from segrocket import rocket_matrices
    >>> fine = rocket_matrices(6, {"m": 2.5e4, "I": 6.25e4, "h": 5.0, "k": 1.2e8, "T": 2.3e6})
    >>> plant = rocket_plant(fine, rocket_chain(vega, "-f3", "alpha3"))
    >>> plant.names  # alpha3 (20..30 m) reads segment 5 of 6 (20..25 m), f3 moves to f6
    ('alpha1', 'alpha2', 'alpha3', 'alpha4', 'alpha5', 'alpha6')
    >>> plant.c.tolist() == fine.C[4].tolist(), plant.b.tolist() == (-fine.B[:, 6]).tolist()
    (True, True)
    """
    check_type("rocket", rocket, NumericRocket)
    check_type("chain", chain, EquivalentChain, " (see rocket_chain)")
    if not chain.input:
        raise ShapeError("rocket_plant needs the chain of a rocket pair (see rocket_chain); "
                         "this chain was built from raw modal data")
    w, v, own = chain_vectors(rocket, chain)
    Y, names, _ = reported_positions(rocket, chain, v, own)
    attitudes = _attitudes(rocket)
    inputs = (*rocket.inputs, *(f"torque_{rocket.outputs[i]}" for i in attitudes))
    E = np.hstack([rocket.B, rocket.C[attitudes].T])
    weights = np.r_[chain.sign * w, np.zeros(len(attitudes))]
    return MechanicalPlant(rocket.M, rocket.K, chain.sign * (rocket.B @ w), v @ rocket.C, Y,
                           names, rocket.coordinates, rocket.D, inputs, E, weights,
                           stations_of(rocket.description))


def input_name(plant: MechanicalPlant, name: object) -> str:
    """The plant input ``name`` names: itself, or for a name by station (``"f@20"``,
    ``"torque@4.5"``) the input there; a NameLookupError listing the inputs otherwise."""
    from .._validation import lookup_name
    from ..model._stations import is_station_name
    if isinstance(name, str) and name in plant.inputs:
        return name
    if plant.stations is not None and is_station_name(name):
        assert isinstance(name, str)
        stem, _, where = name.partition("@")
        if stem.strip() == "torque":
            try:
                float(where)
            except ValueError:
                raise NameLookupError(f"input {name!r}: a torque by station reads "
                                      f"torque@<station in m>, e.g. 'torque@4.5'") from None
            bodies = tuple(k[len("torque_"):] for k in plant.inputs if k.startswith("torque_"))
            stems = {_stem(b) for b in bodies if plant.stations.station(b) is not None}
            if len(stems) == 1:
                body, _s = plant.stations.resolve(f"{stems.pop()}@{where}", bodies, "output")
                return f"torque_{body}"
        else:
            rocket_inputs = tuple(k for k in plant.inputs if not k.startswith("torque_"))
            return plant.stations.resolve(name, rocket_inputs, "input")[0]
    lookup_name(name, plant.inputs, "input")
    raise AssertionError  # (lookup_name raised)


def _stem(name: str) -> str:
    """``name`` without its trailing digits (``alpha`` of ``alpha3``)."""
    return name.rstrip("0123456789")


def _attitudes(rocket: NumericRocket) -> list[int]:
    """Indices of the outputs that are a body's absolute attitude (not a slosh sensor)."""
    sensors = getattr(rocket.description, "sensors", None)
    if not sensors:
        return list(range(len(rocket.outputs)))
    slosh = {sensor.name for sensor in sensors if sensor.slosh is not None}
    return [i for i, name in enumerate(rocket.outputs) if name not in slosh]


def reported_positions(rocket: NumericRocket, chain: EquivalentChain, v: FloatArray,
                       own: bool) -> tuple[FloatArray, tuple[str, ...], str]:
    """``(Y, names, sensor)``: the rows a loop around ``rocket`` reports (every output and,
    on the chain's own model, the chain positions ``x = P q``) and the name of the row
    that reads the loop's sensor ``v @ C``.

    A blended sensor that no row reads (on another model, or on a reduced chain's own
    model, where ``x1`` sees the kept modes only) is appended, named by its blend over
    ``rocket``'s outputs (``"alpha1=0.5,alpha5=0.5"``).
    """
    C = np.array(rocket.C, dtype=float)
    Y = np.vstack([C, chain.P]) if own else C
    names = (*rocket.outputs, *(f"x{k + 1}" for k in range(chain.n) if own))
    c = v @ C
    # the closed loop finds its sensor by the same test (close_loop)
    same = sensor_rows(Y, c)
    if same.size:
        return Y, names, names[int(same[0])]
    label = blend_label({name: float(x) for name, x in zip(rocket.outputs, v, strict=True)
                         if x})
    return np.vstack([Y, c]), (*names, label), label


def chain_vectors(rocket: NumericRocket, chain: EquivalentChain
                  ) -> tuple[FloatArray, FloatArray, bool]:
    """``(w, v, own)``: the chain's input and output weights over ``rocket``'s inputs and
    outputs, moved by station when ``rocket`` is another model of the vehicle, and whether
    ``rocket`` is the chain's own model (its coordinates, so that ``x = P q`` applies).

    Raises
    ------
    ShapeError, NameLookupError
        As for :func:`rocket_plant`.
    """
    own = chain.P.shape[1] == rocket.n_segments and chain.coordinates == rocket.coordinates
    if own:
        # the design's own model, or the same model with other numbers (a dispersed or
        # perturbed vehicle, other segment lengths): the same signals, by name
        return (*blend_vectors(rocket, chain), own)
    stations = stations_of(rocket.description) if chain.stations else None
    if stations is not None:
        if not math.isclose(stations.length, chain.length, rel_tol=_SAME_LENGTH):
            raise ShapeError(f"the chain is of a {chain.length:.12g} m vehicle and the rocket "
                             f"is {stations.length:.12g} m long: a design moves by station "
                             f"only to a model of the same vehicle (lengths equal to "
                             f"{_SAME_LENGTH:g} relative)")
        return (*_moved(rocket, chain, stations), own)
    why = ("the rocket has no stations (it is not a stack of bodies along one axis)"
           if chain.stations else
           "the chain has no stations (it was built from modal data without them; "
           "rocket_chain of a segmented NumericRocket has them)")
    raise ShapeError(f"chain of a model with {chain.P.shape[1]} coordinates "
                     f"({name_list(chain.coordinates)}) for a model with "
                     f"{rocket.n_segments} ({name_list(rocket.coordinates)}): a design "
                     f"moves to another model by the stations of its signals, and {why}")


def _moved(rocket: NumericRocket, chain: EquivalentChain, stations: Stations
           ) -> tuple[FloatArray, FloatArray]:
    """The chain's input and output weights moved by station onto ``rocket``."""
    w, v = np.zeros(len(rocket.inputs)), np.zeros(len(rocket.outputs))
    for name, value in chain.input_weights.items():
        here = stations.move(name, chain.stations.get(name), rocket.inputs, "input")
        w[rocket.input_index(here)] += value
    for name, value in chain.output_weights.items():
        here = stations.move(name, chain.stations.get(name), rocket.outputs, "output")
        v[rocket.output_index(here)] += value
    return w, v


def blend_vectors(rocket: NumericRocket, chain: EquivalentChain) -> tuple[FloatArray, FloatArray]:
    """The chain's input and output weights over the rocket's inputs and outputs."""
    w, v = np.zeros(len(rocket.inputs)), np.zeros(len(rocket.outputs))
    for name, value in chain.input_weights.items():
        w[rocket.input_index(name)] = value
    for name, value in chain.output_weights.items():
        v[rocket.output_index(name)] = value
    return w, v
