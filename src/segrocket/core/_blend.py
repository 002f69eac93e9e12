"""Feasibility of blended actuators and sensors: the sign condition over blends.

A blend ``b = B w``, ``c = C v`` (``B``: the modal input columns of the chosen actuators,
``C``: the modal output rows of the chosen sensors, transposed) satisfies Eq. 30/31 when
every product ``(B w)_i (C v)_i`` has one sign. The condition is bilinear in ``(w, v)``,
but it splits: it holds exactly when some sign pattern ``sigma`` (one sign per mode) is
attained both by ``B w`` and by ``C v`` (up to one global sign, absorbed by ``w -> -w``).
Whether a pattern is attained by ``B w`` is a linear program,

    max t  subject to  sigma_i (B w)_i / ||B_i|| >= t (every mode i),  |w_k| <= 1,  t <= 1,

attained when ``t* > PATTERN_TOL``. :func:`feasible_blend` enumerates the attainable
patterns of each side depth first (a prefix that no ``w`` attains is pruned; a side of
full row rank attains every pattern, by ``w = B^+ sigma``), with the first sign fixed to
``+``, intersects the two sets, and for each common pattern maximises the margin
``min |b_i c_i| / max |b_i c_i|`` by alternating linear programs in ``w`` and in ``v`` (for
fixed ``v`` the best ``w`` solves ``max t: t <= d_i (B w)_i <= 1`` with
``d = C v``, and the margin is then ``t``). The example returned is certified: its
products are non-zero beyond the modal form's error bounds carried through the weights
(:meth:`ModalSystem.blend_bound`). "No blend" is therefore exact up to the tolerance
``PATTERN_TOL`` of the pattern test (a blend whose weakest normalised modal gain is below
1e-9 of its row norm is not looked for).

:func:`blend_map` evaluates the margin of every two-actuator blend ``w = (cos phi, sin
phi)`` on a grid of angles, for a list of sensors (single or blended).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._display import html_table, name_list
from .._errors import ArgumentTypeError, DataError, OptionError
from .._validation import FloatArray, FrozenDict, check_type, freeze, integer, lookup_name
from ..model._numeric import NumericRocket
from ..model._stations import Stations, is_station_name
from ._modal import ModalSystem, modal_form
from ._weights import BlendSpec, blend_label, blend_spec, input_blend, output_blend

__all__ = ["BlendFeasibility", "feasible_blend", "BlendMap", "blend_map", "PATTERN_TOL"]

#: A sign pattern counts as attained when its linear program reaches ``t* > PATTERN_TOL``.
PATTERN_TOL = 1e-9
#: Common patterns whose margin is optimised (the deepest ones first).
_OPTIMISED = 64
#: The most sign patterns one side may attain before the enumeration is refused (each is
#: kept with its weights: about 100 bytes plus 8 per actuator or sensor).
_MAX_PATTERNS = 2**20

#: The most angles a blend scan takes (one chain each).
MAX_ANGLES = 100_000


def _pattern_count(n: int, rank: int) -> int:
    """The most sign patterns (first sign +) of ``G x`` for ``n`` rows of rank ``rank``:
    the regions of ``n`` central hyperplanes in ``R^rank``, halved (Cover, 1965)."""
    from math import comb
    return sum(comb(n - 1, k) for k in range(min(rank, n)))


@dataclass(frozen=True, eq=False)
class BlendFeasibility:
    """Whether a blend over given actuators and sensors satisfies Eq. 30/31.

    Made by :func:`feasible_blend`.

    Attributes
    ----------
    feasible : bool
    input, output : mapping of str to float
        An example blend (normalised as everywhere: input largest weight +1,
        output weights summing to 1), the one of largest margin found; empty
        when infeasible.
    sign : int
        The sign of Eq. 31 the example needs (+1, -1; 0 when infeasible).
    margin : float
        ``min |b_i c_i| / max |b_i c_i|`` of the example (1 for equal
        products; 0 when infeasible).
    products : ndarray, shape (n,)
        ``b_i c_i`` of the example (signed with ``sign``).
    patterns : tuple of str
        The sign patterns (``"+-+"``, first sign ``+``) attained by both
        sides: each is a family of feasible blends.
    inputs, outputs : tuple of str
        The actuators and sensors searched over.
    reason : str
        Why there is no blend ("" when feasible).

    See Also
    --------
    feasible_blend, blend_map, optimise_blend

    Examples
    --------
    >>> from segrocket import derive, feasible_blend
    >>> found = feasible_blend(derive(3).numeric(), inputs=["f2", "f3"], outputs="alpha2")
    >>> found.feasible, found.patterns, found.signed_input
    (True, ('+--',), 'f2=-1,f3=0.265496059177')
    """

    feasible: bool
    input: FrozenDict[float]
    output: FrozenDict[float]
    sign: int
    margin: float
    products: FloatArray
    patterns: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    reason: str

    def __post_init__(self) -> None:
        freeze(self, arrays=("products",), names=("patterns", "inputs", "outputs"),
               mappings=("input", "output"))

    @property
    def signed_input(self) -> str:
        """The example input with the sign applied (``"f2=-1,f3=-0.25"``), "" if none."""
        return blend_spec(self.input, self.sign) if self.input else ""

    def __repr__(self) -> str:
        head = (f"BlendFeasibility(inputs={name_list(self.inputs)}, "
                f"outputs={name_list(self.outputs)}): ")
        if not self.feasible:
            return head + f"no blend; {self.reason}"
        return (head + f"feasible, {len(self.patterns)} sign pattern(s)\n"
                f"  example: input {self.signed_input}, output {blend_label(self.output)}, "
                f"margin {self.margin:.4g}")

    def _repr_html_(self) -> str:
        rows: list[list[object]] = [["", ""], ["feasible", "yes" if self.feasible else "no"]]
        if self.feasible:
            rows += [["input (signed)", self.signed_input],
                     ["output", blend_label(self.output)],
                     ["margin min|b c| / max|b c|", f"{self.margin:.4g}"],
                     ["sign patterns", ", ".join(self.patterns[:16])]]
        else:
            rows.append(["reason", self.reason])
        return html_table(rows[1:], "BlendFeasibility (Eq. 30/31 over blends)")


def _modal(rocket: object) -> ModalSystem:
    check_type("rocket", rocket, (NumericRocket, ModalSystem))
    return modal_form(rocket) if isinstance(rocket, NumericRocket) else rocket  # type: ignore


def _names(value: object, names: tuple[str, ...], kind: str,
           stations: Stations | None = None) -> tuple[str, ...]:
    """The model's names of ``value`` (default all); a name ``"alpha@4.5"`` is the signal
    at that station on a model with stations."""
    if value is None:
        return names
    if isinstance(value, str):
        value = (value,)
    if not isinstance(value, Sequence) or not value:
        raise ArgumentTypeError(f"{kind}s must be a non-empty sequence of {kind} names, got "
                                f"{value!r}")
    chosen = tuple(stations.resolve(name, names, kind)[0]
                   if stations is not None and is_station_name(name) and name not in names
                   else name for name in value)
    for name in chosen:
        lookup_name(name, names, kind)
    if len(set(chosen)) != len(chosen):
        raise DataError(f"{kind}s {list(chosen)} name one {kind} twice")
    return chosen


def _attained(G: FloatArray, sigma: npt.NDArray[np.int8]) -> tuple[float, FloatArray]:
    """``(t*, x)`` of ``max t: sigma_i G_i x >= t, |x| <= 1, t <= 1`` (rows of G normalised)."""
    import scipy.optimize  # (loaded here only: start-up of the linear pipeline)
    k, p = len(sigma), G.shape[1]
    A = np.hstack([-(sigma[:, None] * G[:k]), np.ones((k, 1))])
    res = scipy.optimize.linprog(np.r_[np.zeros(p), -1.0], A_ub=A, b_ub=np.zeros(k),
                                 bounds=[(-1, 1)] * p + [(None, 1)], method="highs")
    if res.status != 0:  # pragma: no cover - the problem is always feasible and bounded
        return -np.inf, np.zeros(p)
    return float(-res.fun), np.asarray(res.x[:p])


def _patterns(G: FloatArray, *, shortcut: bool = True) -> dict[str, tuple[float, FloatArray]]:
    """Every sign pattern (first sign +) that ``G x`` attains: pattern -> (t*, x)."""
    n = G.shape[0]
    out: dict[str, tuple[float, FloatArray]] = {}
    if shortcut and n > 1 and np.linalg.matrix_rank(G) == n:
        # full row rank: every pattern is attained, by x = G^+ sigma (one product for all)
        signs = np.array(list(itertools.product((1.0, -1.0), repeat=n - 1)))
        sigma = np.hstack([np.ones((signs.shape[0], 1)), signs]).T        # (n, 2^(n-1))
        X = np.linalg.pinv(G) @ sigma
        X /= np.abs(X).max(axis=0)
        depth = (sigma * (G @ X)).min(axis=0)
        if np.all(depth > PATTERN_TOL):  # else (nearly rank deficient) the linear programs
            for k in range(sigma.shape[1]):
                out["".join("+" if v > 0 else "-" for v in sigma[:, k])] = (
                    float(depth[k]), X[:, k])
            return out
    stack: list[list[int]] = [[1]]
    while stack:
        prefix = stack.pop()
        t, x = _attained(G, np.array(prefix, dtype=np.int8))
        if t <= PATTERN_TOL:
            continue
        if len(prefix) == n:
            out["".join("+" if s > 0 else "-" for s in prefix)] = (t, x)
        else:
            stack += [prefix + [-1], prefix + [1]]
    return out


def _best_side(G: FloatArray, d: FloatArray) -> tuple[float, FloatArray]:
    """``max t: t <= d_i (G x)_i <= 1`` over free ``x``: (t, x) (``d`` the other side's
    gains, so every product ``d_i (G x)_i`` is positive)."""
    import scipy.optimize
    n, p = G.shape
    H = d[:, None] * G
    A = np.vstack([np.hstack([-H, np.ones((n, 1))]), np.hstack([H, np.zeros((n, 1))])])
    res = scipy.optimize.linprog(np.r_[np.zeros(p), -1.0], A_ub=A,
                                 b_ub=np.r_[np.zeros(n), np.ones(n)],
                                 bounds=[(None, None)] * p + [(None, 1)], method="highs")
    if res.status != 0:
        return 0.0, np.zeros(p)
    return float(-res.fun), np.asarray(res.x[:p])


def _margin(products: FloatArray) -> float:
    a = np.abs(products)
    return float(a.min() / a.max()) if a.max() > 0 else 0.0


def feasible_blend(rocket: NumericRocket | ModalSystem, *,
                   inputs: Sequence[str] | str | None = None,
                   outputs: Sequence[str] | str | None = None,
                   max_modes: int = 16) -> BlendFeasibility:
    """Is there a blend of these actuators and sensors that satisfies Eq. 30/31?

    Parameters
    ----------
    rocket : NumericRocket or ModalSystem
        The model (``modal_form`` is applied to a NumericRocket).
    inputs : sequence of str or str, optional
        The actuators to blend (default all); one name fixes the actuator. On a
        segmented rocket a name may be a station (``"f@20"``, see :func:`rocket_chain`).
    outputs : sequence of str or str, optional
        The sensors to blend (default all); one name fixes the sensor (or a station,
        ``"alpha@4.5"``).
    max_modes : int, default 16
        The enumeration of sign patterns is exponential in the number of
        modes in the worst case; models with more modes are refused.

    Returns
    -------
    BlendFeasibility
        The verdict, an example of largest margin found and the attained
        sign patterns (see the module notes for the method and its exactness).

    Raises
    ------
    ArgumentTypeError
        ``rocket`` of the wrong kind, or ``inputs``/``outputs`` not names.
    NameLookupError, DataError
        Unknown or repeated names.
    OptionError
        More than ``max_modes`` modes, or more sign patterns than
        ``2^20`` attainable by one side (up to ``sum_(k <
        rank) C(n - 1, k)``), refused before the enumeration starts.

    See Also
    --------
    blend_map, screen, optimise_blend

    Examples
    --------
    >>> from segrocket import derive, feasible_blend
    >>> vega = derive(3).numeric()
    >>> feasible_blend(vega, inputs=["f1"], outputs=["alpha1"]).feasible  # Section 5: no chain
    False
    >>> best = feasible_blend(vega, inputs=["f1", "f2", "f3"], outputs="alpha2")
    >>> best.feasible, round(best.margin, 6)
    (True, 1.0)
    """
    modal = _modal(rocket)
    n = modal.n_modes
    max_modes = integer("max_modes", max_modes, low=1)
    if n > max_modes:
        raise OptionError(f"feasible_blend enumerates sign patterns of {n} modes, more than "
                          f"max_modes = {max_modes} (the work grows up to 2^n); raise max_modes "
                          f"or blend fewer modes")
    ins = _names(inputs, modal.inputs, "input", modal.stations)
    outs = _names(outputs, modal.outputs, "output", modal.stations)
    B = modal.b[:, [modal.inputs.index(u) for u in ins]]
    C = modal.c[[modal.outputs.index(y) for y in outs], :].T

    def fail(reason: str) -> BlendFeasibility:
        return BlendFeasibility(False, FrozenDict(), FrozenDict(), 0, 0.0, np.zeros(n), (),
                                ins, outs, reason)

    for G, side in ((B, "actuator"), (C, "sensor")):
        dead = np.flatnonzero(~np.any(G, axis=1))
        if dead.size:
            return fail(f"mode(s) {', '.join(str(i + 1) for i in dead)}: no blend of the "
                        f"chosen {side}s reaches them (their modal gains are exactly zero)")
    Bn = B / np.linalg.norm(B, axis=1)[:, None]
    Cn = C / np.linalg.norm(C, axis=1)[:, None]
    for G, side in ((Bn, "actuators"), (Cn, "sensors")):
        count = _pattern_count(n, int(np.linalg.matrix_rank(G)))
        if count > _MAX_PATTERNS:
            raise OptionError(
                f"feasible_blend: the {side} of {n} modes can attain up to {count} sign "
                f"patterns (max_modes = {max_modes}), more than the {_MAX_PATTERNS} the "
                f"enumeration keeps in memory; blend fewer {side} (the count grows as "
                f"n^rank) or fewer modes")
    pw, pv = _patterns(Bn), _patterns(Cn)
    common = sorted(set(pw) & set(pv), key=lambda s: -min(pw[s][0], pv[s][0]))
    if not common:
        return fail(f"no sign pattern is attained by both sides: the actuators attain "
                    f"{len(pw)} of the {2 ** (n - 1)} patterns, the sensors {len(pv)}, none in "
                    f"common (so every blend has b_i c_i of both signs or a zero)")
    best: tuple[float, FloatArray, FloatArray] | None = None
    for pattern in common[:_OPTIMISED]:
        w, v = pw[pattern][1], pv[pattern][1]
        margin = 0.0
        for _ in range(20):
            _, w_new = _best_side(B, C @ v)
            t_v, v_new = _best_side(C, B @ w_new)
            w, v = w_new, v_new
            if t_v <= margin * (1 + 1e-9):
                margin = max(margin, t_v)
                break
            margin = t_v
        products = (B @ w) * (C @ v)
        if best is None or _margin(products) > best[0]:
            best = (_margin(products), w, v)
    assert best is not None
    _, w, v = best
    full_w = dict(zip(ins, w.tolist(), strict=True))
    full_v = dict(zip(outs, v.tolist(), strict=True))
    explicit, wb = input_blend({k: x for k, x in full_w.items() if x}, modal.inputs)
    try:
        vb = output_blend({k: x for k, x in full_v.items() if x}, modal.outputs)
    except DataError:
        return fail("the blends found read no rigid rotation (their sensor weights sum to zero)")
    products = explicit * (modal.b @ wb.vector) * (vb.vector @ modal.c)
    bound = modal.blend_bound(wb, vb)
    if np.any(np.abs(products) <= bound) or not (np.all(products > 0) or np.all(products < 0)):
        return fail("the best blend found has a product b_i c_i within its accuracy bound")
    sign = explicit * (1 if products[0] > 0 else -1)
    return BlendFeasibility(True, wb.weights, vb.weights, sign, _margin(products),
                            np.abs(products), tuple(common), ins, outs, "")


@dataclass(frozen=True, eq=False)
class BlendMap:
    """The margin of two-actuator blends ``w = (cos phi, sin phi)`` against sensors.

    Made by :func:`blend_map`.

    Attributes
    ----------
    inputs : tuple of str
        The two actuators.
    outputs : tuple of str
        The sensors (labels of names or blends), one row each.
    angles : ndarray, shape (n_angles,)
        ``phi`` [deg] in ``[0, 180)``: weights ``(cos phi, sin phi)`` (half a
        turn covers every blend: ``-w`` is the same blend with the other sign).
    margin : ndarray, shape (n_outputs, n_angles)
        ``min |b_i c_i| / max |b_i c_i|`` where Eq. 30/31 holds beyond the
        accuracy bounds, else 0.
    sign : ndarray of int, shape (n_outputs, n_angles)
        The sign of Eq. 30/31 (+1, -1; 0 where infeasible).

    See Also
    --------
    blend_map, feasible_blend

    Examples
    --------
    >>> from segrocket import blend_map, derive
    >>> m = blend_map(derive(3).numeric(), ["delta", "f3"], ["alpha1", "alpha3"], n_angles=8)
    >>> m.angles.tolist()
    [0.0, 22.5, 45.0, 67.5, 90.0, 112.5, 135.0, 157.5]
    >>> (m.margin > 0).astype(int).tolist()
    [[1, 1, 1, 1, 0, 1, 1, 1], [0, 0, 0, 0, 1, 0, 0, 0]]
    """

    inputs: tuple[str, str]
    outputs: tuple[str, ...]
    angles: FloatArray
    margin: FloatArray
    sign: npt.NDArray[np.int_]

    def __post_init__(self) -> None:
        freeze(self, arrays=("angles", "margin"), names=("inputs", "outputs"))
        sign = np.array(self.sign, dtype=int)
        sign.setflags(write=False)
        object.__setattr__(self, "sign", sign)

    def feasible_ranges(self, output: str) -> list[tuple[float, float]]:
        """The angle intervals [deg] (first and last grid angle) where ``output`` is feasible.

        Parameters
        ----------
        output : str
            One of :attr:`outputs`.

        Returns
        -------
        list of (float, float)
        """
        row = self.margin[lookup_name(output, self.outputs, "output")] > 0
        ranges, start = [], None
        for k, ok in enumerate(row):
            if ok and start is None:
                start = k
            if start is not None and (not ok or k == row.size - 1):
                end = k if ok else k - 1
                ranges.append((float(self.angles[start]), float(self.angles[end])))
                start = None
        return ranges

    def _repr_html_(self) -> str:
        rows: list[list[object]] = [["sensor", "feasible phi [deg]", "best margin"]]
        for i, y in enumerate(self.outputs):
            spans = self.feasible_ranges(y)
            rows.append([y, ", ".join(f"{a:.4g}..{b:.4g}" for a, b in spans) or "none",
                         f"{self.margin[i].max():.3g}" if spans else "-"])
        return html_table(rows, f"BlendMap: {self.inputs[0]} cos φ + {self.inputs[1]} sin φ, "
                                f"{self.angles.size} angles")

    def __repr__(self) -> str:
        head = (f"BlendMap({self.inputs[0]} cos(phi) + {self.inputs[1]} sin(phi), "
                f"{self.angles.size} angles)")
        lines = [head]
        for y in self.outputs:
            spans = self.feasible_ranges(y)
            best = float(self.margin[self.outputs.index(y)].max())
            text = ", ".join(f"{a:.4g}..{b:.4g}" for a, b in spans) or "none"
            lines.append(f"  {y}: feasible for phi in {text} deg"
                         + (f" (best margin {best:.3g})" if spans else ""))
        return "\n".join(lines)


def blend_map(rocket: NumericRocket | ModalSystem, inputs: Sequence[str],
              outputs: Sequence[BlendSpec] | None = None, *,
              n_angles: int = 361) -> BlendMap:
    """The feasible region of two-actuator blends, sensor by sensor.

    Parameters
    ----------
    rocket : NumericRocket or ModalSystem
    inputs : sequence of two str
        The actuators blended as ``cos(phi) u_1 + sin(phi) u_2``.
    outputs : sequence of str or mapping, optional
        The sensors, names or blends (default every output).
    n_angles : int, default 361
        Grid of ``phi`` in ``[0, 180)`` degrees.

    Returns
    -------
    BlendMap

    Raises
    ------
    ArgumentTypeError
        ``rocket`` of the wrong kind, or ``inputs`` not two names.
    NameLookupError, DataError
        Unknown names, repeated inputs, malformed sensor blends.
    OptionError
        ``n_angles`` below 2.

    See Also
    --------
    feasible_blend, segrocket.plotting.plot_blend_map

    Examples
    --------
    >>> from segrocket import blend_map, derive
    >>> m = blend_map(derive(3).numeric(), ["f2", "f3"], ["alpha2"], n_angles=181)
    >>> [(round(a), round(b)) for a, b in m.feasible_ranges("alpha2")]
    [(0, 26), (164, 179)]
    """
    modal = _modal(rocket)
    ins = _names(inputs, modal.inputs, "input", modal.stations)
    if len(ins) != 2:
        raise ArgumentTypeError(f"blend_map blends exactly two inputs, got {list(ins)}")
    n_angles = integer("n_angles", n_angles, low=2, high=MAX_ANGLES,
                       rule="one chain per angle")
    specs = list(modal.outputs) if outputs is None else list(outputs)
    if not specs:
        raise ArgumentTypeError("outputs must name at least one sensor")
    sensors = [output_blend(y, modal.outputs, modal.stations) for y in specs]
    angles = np.asarray(np.arange(n_angles) * (180.0 / n_angles), dtype=float)
    ja, jb = modal.inputs.index(ins[0]), modal.inputs.index(ins[1])
    margin = np.zeros((len(sensors), n_angles))
    sign = np.zeros((len(sensors), n_angles), dtype=int)
    for k, phi in enumerate(np.radians(angles)):
        vector = np.zeros(len(modal.inputs))
        vector[ja], vector[jb] = np.cos(phi), np.sin(phi)
        vector[np.abs(vector) < 1e-15] = 0.0  # exactly one actuator at 0 and 90 degrees
        _, w = input_blend(dict(zip(modal.inputs, vector.tolist(), strict=True)),
                           modal.inputs)
        scale = float(vector[np.argmax(np.abs(vector))])
        for i, v in enumerate(sensors):
            products = (modal.b @ w.vector) * (v.vector @ modal.c)
            bound = modal.blend_bound(w, v)
            if np.all(np.abs(products) > bound) and (np.all(products > 0)
                                                     or np.all(products < 0)):
                margin[i, k] = _margin(products)
                sign[i, k] = int(np.sign(products[0]) * np.sign(scale))
    return BlendMap((ins[0], ins[1]), tuple(v.label for v in sensors), angles, margin, sign)
