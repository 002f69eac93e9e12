"""Blended actuators and sensors: one command over several inputs, one reading of several outputs.

A *blend* keeps the system SISO (the paper's future work, Section 6): the command ``u``
drives every input with a fixed weight, ``u_k = w_k u``, so the modal input is
``b = b_modal w``; the sensor reads ``y = sum_i v_i y_i``, so ``c = v c_modal``.
A single name is the blend with one weight 1, so every pair is a blend.

How blends are written (everywhere a pair is accepted: :func:`rocket_chain`,
:func:`simulate`, :func:`screen`, :func:`feasible_blend`, the CLI):

* a name, ``"-name"`` (inputs only), a mapping ``{"delta": 1.0, "f3": -0.2}``, or the same
  as text, ``"delta=1,f3=-0.2"`` (the CLI's ``--input``);
* names are the model's; weights are finite real numbers, not all zero;
* on a model with stations (a stack, see :mod:`segrocket.model._stations`) a name may
  also be written ``"<stem>@<station>"`` (``"alpha@4.5"``: the attitude sensor of the body
  that holds 4.5 m from the base): it names the model's signal there, and the blend keeps
  the station (:attr:`Blend.stations`), so that its chain can be flown on another model
  of the vehicle.

How blends are normalised (so that one blend has one spelling, and its chain one label):

* **inputs**: divided by the weight of largest magnitude (the first such in the model's
  input order; exact, so normalising twice changes nothing), so that weight is ``+1`` and
  every ``|w_k| <= 1``: the largest actuator follows the command at its own scale. The
  overall sign needed by Eq. 30/31 is the chain's ``sign`` (applied on top, as for single
  inputs); so ``{"f2": -1}`` is ``"-f2"`` is ``"f2"``.
* **outputs**: divided by their sum (the largest weight then corrected by the rounding
  residual, so that normalising twice changes nothing), so the blended sensor is a weighted
  mean: a rigid
  rotation of every segment by ``a`` reads ``a``, and a step ``r`` of the reference turns
  the rocket by ``r``, as for a single sensor. Weights that sum to zero (within rounding)
  are rejected: such a sensor does not see the rigid rotation.

Zero and sign decisions on blended products ``b_i c_i`` use the first-order bounds of the
modal form (:attr:`ModalSystem.b_bound`, ``c_bound``) carried through the weights, plus the
rounding of the weighted sums (``p eps sum_k |w_k| |b_ik|`` for ``p`` weights).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._errors import DataError, NameLookupError
from .._validation import FloatArray, FrozenDict, lookup_name, parse_signed_name, readonly
from ..model._stations import Stations, is_station_name

__all__ = ["Blend", "BlendSpec", "input_blend", "output_blend", "blend_label", "blend_spec",
           "blended_pair"]

#: What a pair's input or output may be.
BlendSpec = str | Mapping[str, float]

_EPS = float(np.finfo(float).eps) / 2


@dataclass(frozen=True, eq=False)
class Blend:
    """A normalised blend of a model's inputs or outputs (private; see the module notes).

    Attributes
    ----------
    weights : FrozenDict of str to float
        The non-zero normalised weights, in the model's order.
    vector : ndarray, shape (n_names,)
        The same weights over every name of the model (zeros elsewhere).
    label : str
        The name for a single signal, else ``"delta=1,f3=-0.2"`` (12 significant digits).
    stations : FrozenDict of str to float or None
        Station [m] of each weighted signal when the model has stations: the one written
        (``"alpha@4.5"``; the weighted mean when several written stations name one
        signal), else the signal's own; None for a signal without one (the engine,
        a slosh sensor). Empty on a model without stations.
    """

    weights: FrozenDict[float]
    vector: FloatArray
    label: str
    stations: FrozenDict[float | None] = field(default_factory=FrozenDict)

    @property
    def single(self) -> str:
        """The name when the blend is one signal with weight 1, else ``""``."""
        return next(iter(self.weights)) if len(self.weights) == 1 else ""


def blend_label(weights: Mapping[str, float]) -> str:
    """``"delta"`` for ``{"delta": 1.0}``, else ``"delta=1,f3=-0.2"``."""
    if len(weights) == 1 and next(iter(weights.values())) == 1.0:
        return next(iter(weights))
    return ",".join(f"{name}={value:.12g}" for name, value in weights.items())


def blend_spec(weights: Mapping[str, float], sign: int = 1) -> str:
    """The signed text form (``"-f2"``, ``"delta=-1,f3=0.2"``) of ``sign`` times a blend."""
    if len(weights) == 1 and next(iter(weights.values())) == 1.0:
        return f"{'-' if sign < 0 else ''}{next(iter(weights))}"
    return blend_label({name: sign * value for name, value in weights.items()})


def _parse(spec: object, names: Sequence[str], kind: str, stations: Stations | None = None
           ) -> tuple[int, FloatArray, dict[str, float]]:
    """``(explicit sign, raw weight vector, stations written)`` of a name, ``"-name"``,
    mapping or text; the stations are the weighted means of the written ones per name."""
    items: list[tuple[Any, Any]]
    written: dict[str, list[tuple[float, float]]] = {}

    def index(name: object) -> int:
        if is_station_name(name) and not (isinstance(name, str) and name in names):
            if stations is None:
                raise NameLookupError(f"{kind} {name!r}: station names (<stem>@<station>) "
                                      f"need a model with stations (a stack of bodies along "
                                      f"one axis, such as a segmented rocket)")
            assert isinstance(name, str)
            resolved, s = stations.resolve(name, tuple(names), kind)
            written.setdefault(resolved, []).append((s, float("nan")))
            return lookup_name(resolved, names, kind)
        return lookup_name(name, names, kind)

    if isinstance(spec, Mapping):
        items = list(spec.items())
    elif isinstance(spec, str) and "=" in spec:
        items = []
        for part in spec.split(","):
            name, eq, value = part.partition("=")
            if not eq or not name.strip():
                raise DataError(f"{kind} {spec!r}: each part of a blend must read name=weight, "
                                f"got {part!r}")
            try:
                items.append((name.strip(), float(value)))
            except ValueError:
                raise DataError(f"{kind} {spec!r}: the weight of {name.strip()!r} must be a "
                                f"number, got {value.strip()!r}") from None
    else:
        sign, name = parse_signed_name(spec)
        if sign < 0 and kind == "output":
            raise NameLookupError(f"an output cannot be negated, got {spec!r}; write a blend "
                                  f"such as {{{name!r}: -1, ...}} (its weights are normalised "
                                  f"to sum 1)")
        vector = np.zeros(len(names))
        vector[index(name)] = 1.0
        return sign, vector, {n: v[0][0] for n, v in written.items()}
    if not items:
        raise DataError(f"{kind} blend is empty: give at least one {kind} name and weight")
    vector = np.zeros(len(names))
    seen: dict[int, bool] = {}
    for name, value in items:
        j = index(name)
        by_station = is_station_name(name) and names[j] != name
        if j in seen and not (by_station and seen[j]):
            raise DataError(f"{kind} {name!r} appears twice in the blend {spec!r}")
        seen[j] = by_station
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) \
                or not math.isfinite(float(value)):
            raise DataError(f"the weight of {kind} {name!r} must be a finite real number, "
                            f"got {value!r}")
        vector[j] += float(value)
        if by_station:
            station = written[names[j]][-1][0]
            written[names[j]][-1] = (station, float(value))
    if not np.any(vector):
        raise DataError(f"{kind} blend {spec!r}: every weight is zero")
    means: dict[str, float] = {}
    for n, pairs in written.items():
        total = sum(abs(w) for _, w in pairs)
        means[n] = (sum(s * abs(w) for s, w in pairs) / total if total
                    else float(np.mean([s for s, _ in pairs])))
    return 1, vector, means


def _make(vector: FloatArray, names: Sequence[str], stations: Stations | None = None,
          written: Mapping[str, float] | None = None) -> Blend:
    weights = FrozenDict({name: float(v) for name, v in zip(names, vector, strict=True) if v})
    where: FrozenDict[float | None] = FrozenDict()
    if stations is not None:
        written = written or {}
        where = FrozenDict({n: written.get(n, stations.station(n)) for n in weights})
    return Blend(weights, readonly(vector), blend_label(weights), where)


def input_blend(spec: object, names: Sequence[str], stations: Stations | None = None
                ) -> tuple[int, Blend]:
    """``(explicit sign, normalised blend)`` of an input spec (largest weight ``+1``).

    Raises
    ------
    NameLookupError
        An unknown name.
    DataError
        Malformed text, repeated names, non-finite or all-zero weights.
    """
    sign, vector, written = _parse(spec, names, "input", stations)
    lead = int(np.argmax(np.abs(vector)))
    scale = vector[lead]
    return sign * (1 if scale > 0 else -1), _make(vector / scale, names, stations, written)


def output_blend(spec: object, names: Sequence[str], stations: Stations | None = None
                 ) -> Blend:
    """The normalised blend of an output spec (weights summing to 1).

    Raises
    ------
    NameLookupError
        An unknown name, or a negated output (``"-alpha1"``).
    DataError
        Malformed text, repeated names, non-finite or all-zero weights, or weights that
        sum to zero within rounding (the sensor would not see a rigid rotation).
    """
    _, vector, written = _parse(spec, names, "output", stations)
    total = float(vector.sum())
    if abs(total) <= 4 * vector.size * _EPS * float(np.abs(vector).sum()):
        raise DataError(f"output weights {blend_label(_make(vector, names).weights)} sum to "
                        f"{total:.3g}, i.e. zero within rounding: such a sensor does not see a "
                        f"rigid rotation of the rocket, and cannot be normalised to a weighted "
                        f"mean (weights summing to 1)")
    return _make(_unit_sum(vector), names, stations, written)


def _unit_sum(vector: FloatArray) -> FloatArray:
    """``vector / sum(vector)``, with the largest weight corrected by the rounding residual
    so that the (exactly rounded) sum is 1: normalising a normalised blend changes nothing."""
    if math.fsum(vector) == 1.0:
        return vector
    out = vector / math.fsum(vector)
    lead = int(np.argmax(np.abs(out)))
    for _ in range(4):
        residual = 1.0 - math.fsum(out)
        if residual == 0:
            break
        out[lead] += residual
    return out


def _terms(x: FloatArray) -> int:
    """Rounding terms of ``x``-weighted sums: 0 for one unit weight (exact), else the count."""
    nz = np.flatnonzero(x)
    return 0 if nz.size == 1 and abs(x[nz[0]]) == 1.0 else int(nz.size)


def blended_pair(b: FloatArray, c: FloatArray, b_bound: FloatArray, c_bound: FloatArray,
                 w: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(b w, v c, bound of the products)`` for modal ``b`` (n, p), ``c`` (r, n)."""
    bw, vc = b @ w, v @ c
    nw, nv = _terms(w), _terms(v)
    bb = b_bound @ np.abs(w) + nw * _EPS * (np.abs(b) @ np.abs(w))
    cb = np.abs(v) @ c_bound + nv * _EPS * (np.abs(v) @ np.abs(c))
    bound = np.abs(bw) * cb + bb * np.abs(vc) + bb * cb
    return np.asarray(bw, dtype=float), np.asarray(vc, dtype=float), np.asarray(bound)
