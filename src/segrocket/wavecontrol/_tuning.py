"""WBC tuned on margins: the fastest-settling (omega, k0) that a truth model tolerates.

The paper tunes WBC by the first mass and spring of the chain, ``omega = sqrt(k1/m1)`` and
``k0 = k1``. On a fine model of a vehicle that follows the bottom *segment*, not the vehicle,
and nothing in it looks at the margins the loop keeps. :func:`tune_wbc` searches the
tuning instead: ``omega = rho sqrt(k1/m1)`` and ``k0 = kappa k1`` of the (possibly reduced)
design chain, for the smallest slowest-attitude settling time (2 % band, the exact one of
:func:`step_response`) among the tunings whose loop around the truth model is stable and
keeps the required gain, phase and delay margins (:meth:`ClosedLoop.margins`, the loop
broken at the actuator).

The search (deterministic, no random start):

1. a grid of ``log2 rho`` and ``log2 kappa`` from -4 to 2 in steps of 1 (7 x 7 tunings, the
   paper's rule among them);
2. while no tuning of the grid is feasible, or the fastest feasible one lies on its lower
   edge in ``rho`` or ``kappa``, the grid grows by two unit steps on that side (toward
   slower wave filters and softer virtual springs, the robust direction: a slow actuator
   or a digital controller leaves stable only tunings far below the rule), down to
   ``log2 rho = -10`` and ``log2 kappa = -16``;
3. from the fastest feasible tuning, a compass search on ``(log2 rho, log2 kappa)``: the
   four neighbours at the current step, moving to any feasible faster one, halving the
   step when none is, from 1/2 down to 1/32 (a tuning within 2.2 % of its neighbours).

A tuning is first checked for stability (the closed-loop eigenvalues), then for its margins,
and only then its step response is computed. On a truth model much finer than the design
the search runs on a *surrogate*: the truth model's modes up to 40 times the fastest wave
filter the search can tune (``4 sqrt(k1/m1)``), in modal coordinates with the truth's
damping projected on them. Its best tunings, fastest first, are then evaluated on the truth
model itself, and the first that meets the requirements there is the design: the margins and
the response of a :class:`WBCDesign` are always the truth model's.

Settling time is piecewise smooth in the tuning (it jumps where the last crossing of the
band moves to another oscillation), so the result is the best of the points visited, not
a certified global optimum; the margins of the returned design are those of its loop,
computed as for any loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from .._display import html_table, text_table
from .._errors import SegrocketError, TuningError
from .._validation import check_type, freeze, positive_number, real_number
from ..core._chain import EquivalentChain
from ..core._modal import modal_form
from ..core._rocket_chain import rocket_chain
from ..core._weights import BlendSpec
from ..model._numeric import NumericRocket
from ._closed_loop import ClosedLoop, close_loop
from ._controller import LinearController, WBCController, wbc
from ._plant import MechanicalPlant, rocket_plant
from ._servo import Servo
from ._step import StepResponse, analyse, step_response

__all__ = ["WBCDesign", "tune_wbc", "grid_compass", "verify", "best_margins"]

_GRID = np.arange(-4.0, 2.01, 1.0)         # log2 of rho and of kappa
#: How far the WBC grid may grow toward slow filters and soft springs (log2 rho, log2 kappa).
_FLOOR = (-10.0, -16.0)
_FINEST = 1.0 / 32
#: The surrogate keeps the truth's modes up to this multiple of the fastest wave filter.
_SURROGATE_CUTOFF = 40.0
#: How many of the surrogate's best tunings are tried on the truth model.
_VERIFIED = 8


@dataclass(frozen=True, eq=False)
class WBCDesign:
    """A WBC tuning that meets margin requirements on a truth model (from :func:`tune_wbc`).

    Attributes
    ----------
    controller : WBCController
        The tuned controller (``omega``, ``k0``).
    chain : EquivalentChain
        The design chain it was tuned on.
    loop : ClosedLoop
        The controller closed around the truth model.
    response : StepResponse
        The loop's exact unit step response.
    margins : mapping of str to float
        :meth:`ClosedLoop.margins` of the loop.
    settling_time : float
        The slowest attitude's 2 % settling time [s] (the objective).
    rule : mapping of str to float
        ``omega`` and ``k0`` of the paper's rule on the same chain, for comparison.
    requirements : mapping of str to float
        The margins asked for.
    evaluations : int
        Number of tunings evaluated.

    See Also
    --------
    tune_wbc

    Examples
    --------
    >>> from segrocket import derive, tune_wbc
    >>> design = tune_wbc(derive(3).numeric(), "delta", "alpha1", phase_margin=20.0)
    >>> design.omega > design.rule["omega"], design.response.stable
    (True, True)
    """

    controller: WBCController
    chain: EquivalentChain
    loop: ClosedLoop
    response: StepResponse
    margins: Mapping[str, float]
    settling_time: float
    rule: Mapping[str, float]
    requirements: Mapping[str, float]
    evaluations: int

    def __post_init__(self) -> None:
        freeze(self, mappings=("margins", "rule", "requirements"))

    @property
    def omega(self) -> float:
        """The tuned wave-filter frequency [rad/s]."""
        return float(self.controller.omega)

    @property
    def k0(self) -> float:
        """The tuned actuator spring."""
        return float(self.controller.k0)

    def _rows(self) -> list[list[str]]:
        m, need = self.margins, self.requirements
        return [["quantity", "design", "required", "paper's rule"],
                ["omega [rad/s]", f"{self.omega:.5g}", "", f"{self.rule['omega']:.5g}"],
                ["k0", f"{self.k0:.5g}", "", f"{self.rule['k0']:.5g}"],
                ["settling 2% [s]", f"{self.settling_time:.4g}", "", ""],
                ["gain margin", f"{m['gain_margin']:.4g}", f">= {need['gain_margin']:g}", ""],
                ["phase margin [deg]", f"{m['phase_margin']:.4g}",
                 f">= {need['phase_margin']:g}", ""],
                ["delay margin [s]", f"{m['delay_margin']:.4g}",
                 f">= {need['delay_margin']:g}", ""]]

    def summary(self) -> str:
        """Aligned text table of the tuning, its margins and the requirements."""
        return text_table(self._rows(), "lrrr")

    def __repr__(self) -> str:
        return (f"WBCDesign(pair ({self.chain.signed_input}, {self.chain.output}), "
                f"{self.evaluations} tunings evaluated)\n{self.summary()}")

    def _repr_html_(self) -> str:
        return html_table(self._rows(), f"WBC tuned on margins for the pair "
                                        f"({self.chain.signed_input}, {self.chain.output}); "
                                        f"{self.evaluations} tunings evaluated")


@dataclass
class _Trial:
    """One evaluated tuning: feasible when stable, settled and within every margin."""

    rho: float
    kappa: float
    settling: float = math.inf
    margins: dict[str, float] | None = None
    feasible: bool = False
    loop: ClosedLoop | None = None
    response: StepResponse | None = None


def tune_wbc(rocket: NumericRocket, input: BlendSpec, output: BlendSpec, *,
             plant: NumericRocket | None = None, modes: int | None = None,
             actuator: Servo | float | None = None, sample_rate: float | None = None,
             gain_margin: float = 2.0, phase_margin: float = 30.0,
             delay_margin: float = 0.0) -> WBCDesign:
    """The fastest-settling WBC tuning that keeps the given margins on a truth model.

    Parameters
    ----------
    rocket : NumericRocket
        The design model; its chain of ``(input, output)`` (on the rigid mode and the
        first ``modes`` elastic modes if given) is what the controller is built on.
    input, output : str or mapping of str to float
        The pair, as for :func:`rocket_chain` (station names such as ``"alpha@4.5"``
        included).
    plant : NumericRocket, optional
        The truth model the loop is closed around (default ``rocket``): any linear
        model of the same vehicle (another number of segments, damping), the pair moved
        to it by station (:func:`rocket_plant`).
    modes : int, optional
        Design on a reduced model (:func:`rocket_chain`'s ``modes``).
    actuator : Servo or float, optional
        The actuator model of the loop: a :class:`Servo` (its limits are not part of
        the linear loop the margins are of), or the time constant [s] of a first-order
        lag (default: ideal).
    sample_rate : float, optional
        [Hz] A digital controller (:func:`close_loop`'s ``sample_rate``: zero-order
        hold, one sample of computation delay) in every loop the search closes
        (around the truth model and its modal surrogate); the margins and step
        responses are then the sampled loop's. A tuning whose wave filter is faster
        than the Nyquist frequency is not a candidate. Default: continuous.
    gain_margin : float, default 2
        Required (upper) gain margin, a factor >= 1.
    phase_margin : float, default 30
        Required phase margin [deg], 0 to 180.
    delay_margin : float, default 0
        Required delay margin [s], >= 0.

    Returns
    -------
    WBCDesign

    Raises
    ------
    TuningError
        If no tuning visited meets the requirements (the message states the best
        margins reached, each with its tuning; the error's ``best_margins`` holds
        them as a mapping), or the requirements are malformed.
    SignConditionError, NameLookupError, ShapeError
        As for :func:`rocket_chain` and :func:`rocket_plant`.

    See Also
    --------
    wbc, simulate, rocket_chain, ClosedLoop.margins

    Notes
    -----
    See :mod:`segrocket.wavecontrol._tuning` for the search. Each tuning costs one
    margin search and one step response of the truth loop.

    Examples
    --------
    >>> from segrocket import derive, tune_wbc
    >>> vega = derive(3).numeric()
    >>> design = tune_wbc(vega, "delta", "alpha1", phase_margin=20.0)
    >>> bool(design.margins["phase_margin"] >= 20.0 and design.margins["gain_margin"] >= 2.0)
    True
    >>> bool(design.settling_time > 0), design.response.stable
    (True, True)
    """
    check_type("rocket", rocket, NumericRocket, " (see SymbolicRocket.numeric)")
    truth = rocket if plant is None else plant
    check_type("plant", truth, NumericRocket, " (a linear model of the vehicle)")
    need = {
        "gain_margin": real_number("gain_margin", gain_margin, error=TuningError),
        "phase_margin": real_number("phase_margin", phase_margin, error=TuningError),
        "delay_margin": positive_number("delay_margin", delay_margin, error=TuningError,
                                        allow_zero=True, unit="s"),
    }
    if not need["gain_margin"] >= 1:
        raise TuningError(f"gain_margin must be a factor >= 1, got {need['gain_margin']!r}")
    if not 0 <= need["phase_margin"] < 180:
        raise TuningError(f"phase_margin must be in [0, 180) deg, got "
                          f"{need['phase_margin']!r}")
    servo = actuator if isinstance(actuator, Servo) else None
    lag = 0.0 if actuator is None or servo is not None else positive_number(
        "actuator", actuator, error=TuningError, allow_zero=True, unit="s")
    rate = None if sample_rate is None else positive_number(
        "sample_rate", sample_rate, error=TuningError, unit="Hz")
    chain = rocket_chain(rocket, input, output, modes=modes)
    rule = wbc(chain)
    full = rocket_plant(truth, chain)
    attitudes = [name for name in truth.outputs if name in full.names]
    surrogate = _surrogate(full, truth, _SURROGATE_CUTOFF * 2.0 ** _GRID[-1] * rule.omega)
    trials: dict[tuple[float, float], _Trial] = {}

    def trial(a: float, b: float) -> _Trial:
        key = (round(a, 9), round(b, 9))
        if key not in trials:
            trials[key] = _evaluate(2.0 ** a, 2.0 ** b, chain, rule, surrogate or full,
                                    (lag, servo, rate), need, attitudes)
        return trials[key]

    found, grid = grid_compass(trial, _FLOOR)
    if found is None:
        raise _refusal(grid, _infeasible(grid, need, surrogate is not None))
    best = found
    evaluations = len(trials)
    if surrogate is not None:
        ranked = sorted((t for t in trials.values() if t.feasible), key=lambda t: t.settling)
        passed, checked = verify(
            ranked, lambda t: _evaluate(t.rho, t.kappa, chain, rule, full, (lag, servo, rate),
                                        need, attitudes), lambda t: t.feasible)
        evaluations += len(checked)
        if passed is None:
            raise _refusal(checked, _infeasible(checked, need, False, verified=True))
        best = passed
    best = _evaluate(best.rho, best.kappa, chain, rule, full, (lag, servo, rate), need,
                     attitudes, keep=True)
    assert best.loop is not None and best.response is not None and best.margins is not None
    assert isinstance(best.loop.controller, WBCController)
    return WBCDesign(best.loop.controller, chain, best.loop, best.response, best.margins,
                     best.settling, {"omega": float(rule.omega), "k0": float(rule.k0)},
                     need, evaluations)


def grid_compass(trial: Callable[[float, float], _Trial],
                 floor: tuple[float, float] = (_GRID[0], _GRID[0])
                 ) -> tuple[_Trial | None, list[_Trial]]:
    """The search of the module notes: ``(best, grid)``, ``best`` the fastest feasible
    trial visited (None when no trial of the grid is feasible).

    ``trial(a, b)`` evaluates the tuning ``(rho, kappa) = (2^a, 2^b)`` (and caches it):
    the 7 x 7 grid of ``a, b`` from -4 to 2, grown by two unit steps at a time toward
    ``floor`` (the lowest ``(a, b)``; by default the grid does not grow) while it has no
    feasible trial or its fastest lies on the grid's lower edge, then the compass search
    from the grid's fastest feasible trial, steps 1/2 down to 1/32. Shared by
    :func:`tune_wbc` and the baselines of :func:`segrocket.tuning_frontier` (their own two
    design parameters).
    """
    top = float(_GRID[-1])
    lo = [float(_GRID[0]), float(_GRID[0])]
    grid = [trial(a, b) for a in _GRID for b in _GRID]
    while True:
        feasible = [t for t in grid if t.feasible]
        best = min(feasible, key=lambda t: t.settling) if feasible else None
        at = (-math.inf, -math.inf) if best is None else (math.log2(best.rho),
                                                           math.log2(best.kappa))
        grow = [at[i] <= lo[i] and lo[i] - 2 >= floor[i] for i in (0, 1)]
        if not any(grow):
            break
        new = [lo[i] - 2 if grow[i] else lo[i] for i in (0, 1)]
        grid += [trial(a, b) for a in np.arange(new[0], top + 0.01)
                 for b in np.arange(new[1], top + 0.01) if a < lo[0] or b < lo[1]]
        lo = new
    if best is None:
        return None, grid
    a, b, step = math.log2(best.rho), math.log2(best.kappa), 0.5
    while step >= _FINEST:
        moves = [trial(a + da, b + db) for da, db in
                 ((step, 0.0), (-step, 0.0), (0.0, step), (0.0, -step))]
        better = [t for t in moves if t.feasible and t.settling < best.settling]
        if better:
            best = min(better, key=lambda t: t.settling)
            a, b = math.log2(best.rho), math.log2(best.kappa)
        else:
            step /= 2
    return best, grid


def verify(ranked: list[_Trial], on_truth: Callable[[_Trial], _Trial],
           ok: Callable[[_Trial], bool]) -> tuple[_Trial | None, list[_Trial]]:
    """The surrogate's best tunings on the truth model: ``(best, checked)``, the fastest of
    the first ``_VERIFIED`` of ``ranked`` (fastest first) that passes ``ok`` once evaluated
    by ``on_truth``, None when none does."""
    checked = [on_truth(t) for t in ranked[:_VERIFIED]]
    passed = [t for t in checked if ok(t)]
    return (min(passed, key=lambda t: t.settling) if passed else None), checked


def _surrogate(plant: MechanicalPlant, truth: NumericRocket, cutoff: float
               ) -> MechanicalPlant | None:
    """The truth plant's modes up to ``cutoff`` [rad/s] in modal coordinates, or None when
    that would not halve the number of states.

    With ``q = V xi`` (the undamped modes of the truth model), ``(M V)^-1`` applied to
    ``M q'' + D q' + K q = b f0`` gives ``xi'' + (M V)^-1 D V xi' + diag(lambda) xi =
    (M V)^-1 b f0``; the kept block of each is the surrogate (the damping's coupling to the
    dropped modes is dropped with them).
    """
    modal = modal_form(truth)
    omega = np.sqrt(np.maximum(modal.eigenvalues, 0.0))
    keep = np.flatnonzero(omega <= cutoff)
    if 2 * keep.size > omega.size:
        return None
    V = modal.modes
    assert plant.D is not None
    projected = np.linalg.solve(truth.M @ V, np.column_stack([plant.b, plant.D @ V[:, keep]]))
    k = keep.size
    return MechanicalPlant(np.eye(k), np.diag(modal.eigenvalues[keep]), projected[keep, 0],
                           plant.c @ V[:, keep], plant.Y @ V[:, keep], plant.names,
                           tuple(f"xi{i + 1}" for i in keep),
                           projected[np.ix_(keep, np.arange(1, k + 1))])


def _evaluate(rho: float, kappa: float, chain: EquivalentChain, rule: WBCController | None,
              plant: MechanicalPlant, actuator: tuple[float, Servo | None, float | None],
              need: Mapping[str, float], attitudes: list[str],
              make: Callable[[float, float], LinearController] | None = None, *,
              keep: bool = False) -> _Trial:
    """One tuning: stability, then margins, then (when they are met) the step response.

    ``make(rho, kappa)`` builds another controller than the WBC tuning (the baselines of
    :func:`segrocket.tuning_frontier`). The response is kept only with ``keep`` (a
    search visits hundreds of tunings; on a fine model each response holds megabytes),
    and the loop likewise: the result's tuning is evaluated again with them, to the same
    bits."""
    t = _Trial(rho, kappa)
    try:
        if make is not None:
            controller = make(rho, kappa)
        else:
            assert rule is not None
            controller = wbc(chain, omega=rho * rule.omega, k0=kappa * rule.k0)
        loop = close_loop(plant, controller, actuator_lag=actuator[0], actuator=actuator[1],
                          sample_rate=actuator[2])
        if not analyse(loop, 1.0).stable:
            return t
        t.margins = loop.margins()
        t.loop = loop if keep else None
        if not (t.margins["gain_margin"] >= need["gain_margin"]
                and abs(t.margins["phase_margin"]) >= need["phase_margin"]
                and t.margins["delay_margin"] >= need["delay_margin"]):
            return t
        response = step_response(loop)
    except SegrocketError:
        return t          # a tuning out of the double range, or margins unresolved
    if not response.at_rest:
        return t
    t.response = response if keep else None
    t.settling = max(response.settling_time[name] for name in attitudes)
    t.feasible = math.isfinite(t.settling)
    return t


def best_margins(trials: list[_Trial]) -> dict[str, float]:
    """The best of each margin (the phase margin in magnitude) over the stable trials;
    0 for each when none is stable."""
    stable = [t.margins for t in trials if t.margins is not None]
    return {key: max((abs(m[key]) for m in stable), default=0.0)
            for key in ("gain_margin", "phase_margin", "delay_margin")}


def _refusal(trials: list[_Trial], message: str) -> TuningError:
    """The TuningError of an infeasible search, with its ``best_margins``."""
    error = TuningError(message)
    error.best_margins = best_margins(trials)  # type: ignore[attr-defined]
    return error


def _infeasible(trials: list[_Trial], need: Mapping[str, float], surrogate: bool,
                verified: bool = False) -> str:
    """The refusal: the best of each margin over the stable tunings evaluated."""
    stable = [t for t in trials if t.margins is not None]
    where = (" on the truth model's modes up to 40 times the fastest wave filter"
             if surrogate else "")
    if not stable:
        rho = min(t.rho for t in trials)
        kappa = min(t.kappa for t in trials)
        return (f"no tuning of the grid (omega from {rho:.4g} to 4 times the paper's rule, "
                f"k0 from {kappa:.4g} to 4 times k1) gives a stable loop{where}")
    parts = []
    for key, unit in (("gain_margin", ""), ("phase_margin", " deg"), ("delay_margin", " s")):
        top = max(stable, key=lambda t: abs(t.margins[key]) if t.margins else -1.0)
        assert top.margins is not None
        parts.append(f"{key} {abs(top.margins[key]):.4g}{unit} (required {need[key]:g}; at "
                     f"omega = {top.rho:.4g} x rule, k0 = {top.kappa:.4g} x k1)")
    head = ("the tunings that meet the margins on the surrogate fail them on the truth model"
            if verified else f"no tuning visited meets the margins{where}")
    return f"{head}; the best reached over the stable loops: " + "; ".join(parts)
