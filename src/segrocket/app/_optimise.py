"""Optimised blends of actuators and sensors (the paper's Section 6 future work).

:func:`optimise_blend` searches the input weights ``w``, the output weights ``v`` and,
optionally, the WBC tuning ``omega`` and the thruster positions ``s`` for the blend that
minimises one objective of the closed loop on the linear rocket:

* ``"settling"``: the 2 % settling time [s] of the slowest segment attitude (the largest
  over ``alpha1..alphaN`` of :attr:`StepResponse.settling_time`, the exact one of
  :func:`step_response`);
* ``"uniformity"``: how far the equivalent chain is from uniform masses and springs, the
  paper's suggestion, measured as ``sqrt(var(log m_i) + var(log k_i))`` (population
  variances of the natural logarithms; 0 for a uniform chain, independent of the chain's
  scale; e.g. ``ln(2) / 2 = 0.347`` for equal masses and springs alternating ``k, 2k``);
* ``"robustness"``: the sensor-delay margin [s] (:meth:`ClosedLoop.delay_margin`),
  maximised.

``"uniformity"`` and ``"robustness"`` count only blends whose loop settles: the slowest
attitude within ``max_settling`` (default twice that of the best single pair by settling
time), so that neither a perfectly uniform chain nor a large margin is bought with a loop
that never comes to rest.

The input weights are searched in units of modal authority (each input's weight scaled by
``max_k ||b_k|| / ||b_j||``), so that a gimbal angle [rad] and thruster forces [N], whose
modal gains differ by about 1e6, are blended on equal terms. The search is global and
reproducible: :func:`scipy.optimize.differential_evolution`
(``seed``; a population whose first members are every feasible single pair, the best one
first, and the example of :func:`feasible_blend`; the rest a Latin hypercube), then a
Nelder-Mead polish from the best point. Blends that fail Eq. 30/31 or whose loop is
unstable get a penalty larger than any feasible value (growing with the number of modes
of the wrong sign, so the search is led back to the feasible set). Differential evolution
keeps a member only when it improves, so the result is never worse than the best single
pair (which is in the population). The reported blend is re-simulated with the public
:func:`simulate`, and its objective is recomputed from that response.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._display import html_table
from .._errors import (
    ArgumentTypeError,
    OptionError,
    SegrocketError,
    SignConditionError,
    TuningError,
)
from .._progress import ProgressArg, track
from .._validation import (
    FloatArray,
    FrozenDict,
    check_choice,
    check_type,
    freeze,
    integer,
    positive_number,
)
from ..core._blend import _names, feasible_blend
from ..core._chain import EquivalentChain
from ..core._modal import ModalSystem, modal_form
from ..core._rocket_chain import rocket_chain
from ..core._weights import blend_label, blend_spec
from ..model._matrices import rocket_matrices
from ..model._numeric import NumericRocket
from ..wavecontrol._closed_loop import close_loop
from ..wavecontrol._controller import wbc
from ..wavecontrol._plant import rocket_plant
from ..wavecontrol._simulation import simulate
from ..wavecontrol._step import StepResponse, step_response
from ._objectives import OBJECTIVES

__all__ = ["BlendOptimum", "optimise_blend", "OBJECTIVES", "uniformity"]

#: Objective values of infeasible or unstable blends start here.
_PENALTY = 1e9


def uniformity(chain: EquivalentChain) -> float:
    """``sqrt(var(log m_i) + var(log k_i))``: 0 for a uniform chain (see the module notes).

    Parameters
    ----------
    chain : EquivalentChain

    Returns
    -------
    float
    """
    check_type("chain", chain, EquivalentChain)
    logs_m = np.log(chain.masses)
    logs_k = np.log(chain.springs) if chain.springs.size else np.zeros(1)
    return float(math.sqrt(float(np.var(logs_m)) + float(np.var(logs_k))))


@dataclass(frozen=True, eq=False)
class BlendOptimum:
    """The best blend found by :func:`optimise_blend`.

    Attributes
    ----------
    input, output : mapping of str to float
        The blends, normalised (input: largest weight +1; output: weights
        summing to 1); pass them to :func:`simulate` or :func:`rocket_chain`.
    chain : EquivalentChain
    response : StepResponse
        ``simulate(rocket, input, output, omega=omega)`` on :attr:`rocket`.
    settling_time : float
        2 % settling time [s] of the slowest segment attitude in :attr:`response`.
    objective : str
    value : float
        The objective: settling time [s], uniformity, or delay margin [s].
    uniformity, delay_margin : float
        Both measures for the blend found (delay margin at the sensor [s]).
    omega : float or None
        The WBC tuning used (``None``: the paper's rule ``sqrt(k1/m1)``).
    positions : mapping of str to float
        Thruster positions ``s`` (fraction of the segment height) that were
        searched; empty when they were not.
    rocket : NumericRocket
        The model the blend acts on (with the positions found).
    single : tuple of (str, str, float)
        The best single pair of the same search space (signed input, output,
        objective value), the starting point.
    evaluations : int
        Objective evaluations.

    See Also
    --------
    optimise_blend

    Examples
    --------
    >>> from segrocket import derive, optimise_blend
    >>> best = optimise_blend(derive(3).numeric(), inputs=["delta", "f3"],
    ...                       outputs=["alpha1"], objective="uniformity", maxiter=2, popsize=3)
    >>> best.objective, best.value <= best.single[2], sorted(best.to_dict())[:3]
    ('uniformity', True, ['delay_margin', 'evaluations', 'input'])
    """

    input: FrozenDict[float]
    output: FrozenDict[float]
    chain: EquivalentChain
    response: StepResponse
    settling_time: float
    objective: str
    value: float
    uniformity: float
    delay_margin: float
    omega: float | None
    positions: FrozenDict[float]
    rocket: NumericRocket
    single: tuple[str, str, float]
    evaluations: int

    def __post_init__(self) -> None:
        freeze(self, mappings=("input", "output", "positions"))

    @property
    def signed_input(self) -> str:
        """The input blend with the sign of Eq. 31 applied."""
        return blend_spec(self.input, self.chain.sign)

    def _rows(self) -> list[list[str]]:
        unit = {"settling": " s", "robustness": " s", "uniformity": ""}[self.objective]
        rows = [["", "best single pair", "best blend"],
                ["input", self.single[0], self.signed_input],
                ["output", self.single[1], blend_label(self.output)],
                [self.objective, f"{self.single[2]:.5g}{unit}", f"{self.value:.5g}{unit}"]]
        if self.positions:
            rows.append(["positions s", "", blend_label(self.positions)])
        if self.omega is not None:
            rows.append(["omega [rad/s]", "", f"{self.omega:.5g}"])
        return rows

    def __repr__(self) -> str:
        from .._display import text_table
        return (f"BlendOptimum({self.objective}, {self.evaluations} evaluations; slowest "
                f"attitude settles in {self.settling_time:.4g} s)\n" + text_table(self._rows()))

    def _repr_html_(self) -> str:
        return html_table(self._rows(), f"BlendOptimum ({self.objective}), "
                                        f"{self.evaluations} evaluations")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (``None`` for ``inf``)."""
        def num(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None
        return {"objective": self.objective, "value": num(self.value),
                "input": dict(self.input), "output": dict(self.output),
                "sign": self.chain.sign, "signed_input": self.signed_input,
                "settling_time": num(self.settling_time), "uniformity": num(self.uniformity),
                "delay_margin": num(self.delay_margin), "omega": self.omega,
                "positions": dict(self.positions),
                "masses": self.chain.masses.tolist(), "springs": self.chain.springs.tolist(),
                "single": {"input": self.single[0], "output": self.single[1],
                           "value": num(self.single[2])},
                "evaluations": self.evaluations}


@dataclass
class _Problem:
    """The search space and the objective of one optimisation (private)."""

    rocket: NumericRocket
    modal: ModalSystem
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    objective: str
    tune: bool
    placed: tuple[str, ...]
    max_settling: float = math.inf
    max_overshoot: float = math.inf
    negative_outputs: bool = False
    evaluations: int = 0
    best: float = math.inf

    @property
    def size(self) -> int:
        return len(self.inputs) + len(self.outputs) + int(self.tune) + len(self.placed)

    def bounds(self) -> list[tuple[float, float]]:
        low = -1.0 if self.negative_outputs else 0.0
        return ([(-1.0, 1.0)] * len(self.inputs) + [(low, 1.0)] * len(self.outputs)
                + [(-2.0, 2.0)] * int(self.tune) + [(0.0, 1.0)] * len(self.placed))

    @functools.cached_property
    def input_scale(self) -> FloatArray:
        """Weight per unit of the searched variable: ``max_k ||b_k|| / ||b_j||``, so that every
        input's modal authority spans the same range (the gimbal in rad and the thrusters in
        N differ by 1e6). Computed once per search."""
        gains = np.linalg.norm(self.modal.b[:, [self.modal.inputs.index(u)
                                                 for u in self.inputs]], axis=0)
        gains = np.where(gains > 0, gains, gains.max() if gains.max() > 0 else 1.0)
        return np.asarray(gains.max() / gains, dtype=float)

    def decode(self, x: FloatArray) -> tuple[dict[str, float], dict[str, float], float,
                                             dict[str, float]]:
        p, r = len(self.inputs), len(self.outputs)
        scaled = x[:p] * self.input_scale
        w = {u: float(a) for u, a in zip(self.inputs, scaled, strict=True) if a}
        v = {y: float(a) for y, a in zip(self.outputs, x[p:p + r], strict=True) if a}
        scale = float(2.0 ** x[p + r]) if self.tune else 1.0
        s = {f: float(a) for f, a in zip(self.placed, x[p + r + int(self.tune):], strict=True)}
        return w, v, scale, s

    def model(self, positions: Mapping[str, float]) -> tuple[NumericRocket, ModalSystem]:
        if not positions:
            return self.rocket, self.modal
        rocket = placed_rocket(self.rocket, positions)
        return rocket, modal_form(rocket)

    def evaluate(self, x: FloatArray) -> float:
        value = self._evaluate(x)
        self.best = min(self.best, value)
        return value

    def _evaluate(self, x: FloatArray) -> float:
        self.evaluations += 1
        w, v, scale, s = self.decode(np.asarray(x, dtype=float))
        if not w or not v or abs(sum(v.values())) < 1e-9 * sum(abs(a) for a in v.values()):
            return 2 * _PENALTY
        try:
            rocket, modal = self.model(s)
            _, wb, vb = modal.blends(w, v)
            products = (modal.b @ wb.vector) * (vb.vector @ modal.c)
            wrong = min(int(np.sum(products <= 0)), int(np.sum(products >= 0)))
            if wrong:
                return _PENALTY * (1 + wrong / products.size)
            chain = rocket_chain(rocket, w, v, modal=modal)
            return self.value(rocket, chain, scale)[0]
        except SegrocketError:
            return 2 * _PENALTY
        except np.linalg.LinAlgError:  # pragma: no cover - defensive
            return 2 * _PENALTY

    def value(self, rocket: NumericRocket, chain: EquivalentChain, scale: float
              ) -> tuple[float, StepResponse | None]:
        """Objective (minimised) of a feasible chain, and the response when computed."""
        omega = scale * math.sqrt(chain.springs[0] / chain.masses[0]) if self.tune else None
        loop = close_loop(rocket_plant(rocket, chain), wbc(chain, omega=omega))
        resp = step_response(loop)
        slowest = max(resp.settling_time[y] for y in rocket.outputs)
        if not math.isfinite(slowest):
            return 1.5 * _PENALTY, resp
        overshoot = max(resp.overshoot[y] for y in rocket.outputs)
        if overshoot > self.max_overshoot:
            return _PENALTY * (1 + min(overshoot / max(self.max_overshoot, 1e-3), 1e3) * 1e-6), resp
        if self.objective == "settling":
            return slowest, resp
        if slowest > self.max_settling:
            return _PENALTY * (1 + min(slowest / self.max_settling, 1e3) * 1e-6), resp
        if self.objective == "uniformity":
            return uniformity(chain), resp
        try:
            return -loop.delay_margin("sensor"), resp
        except SegrocketError:
            return 2 * _PENALTY, resp


def placed_rocket(rocket: NumericRocket, positions: Mapping[str, float]) -> NumericRocket:
    """``rocket`` rebuilt by :func:`rocket_matrices` with thrusters ``f_i`` at ``s_i``."""
    n = rocket.n_segments
    s = [_position(rocket, f"f{i + 1}") for i in range(n)]
    for name, value in positions.items():
        s[int(name[1:]) - 1] = value
    params = {k: v for k, v in rocket.params.items() if k != "s"}
    return rocket_matrices(n, {**params, "s": tuple(s)})


def _check_placeable(rocket: NumericRocket) -> None:
    """Positions rebuild the model from its parameters: they must all be recorded."""
    missing = [k for k in ("m", "I", "h", "k", "T") if k not in rocket.params]
    if missing:
        raise ArgumentTypeError(
            f"positions: the rocket must carry its parameters (made by derive(N).numeric() or "
            f"rocket_matrices) to be rebuilt with other thruster positions; missing "
            f"{', '.join(missing)}")
    if rocket.inputs != ("delta", *(f"f{i + 1}" for i in range(rocket.n_segments))):
        raise ArgumentTypeError(f"positions: the rocket's inputs must be delta, f1..fN, got "
                                f"{list(rocket.inputs)}")


def _single_pairs(problem: _Problem) -> list[tuple[float, FloatArray, str, str]]:
    """Every single pair of the search space with its objective: (value, x, input, output)."""
    out = []
    base = np.zeros(problem.size)  # (the tuning variable 0: the paper's rule)
    if problem.placed:
        base[-len(problem.placed):] = [float(_position(problem.rocket, f))
                                       for f in problem.placed]
    for j, u in enumerate(problem.inputs):
        for i, y in enumerate(problem.outputs):
            x = base.copy()
            x[j], x[len(problem.inputs) + i] = 1.0, 1.0
            value = problem.evaluate(x)
            if value < _PENALTY:
                chain = rocket_chain(problem.rocket, u, y, modal=problem.modal)
                out.append((value, x, chain.signed_input, y))
    return sorted(out, key=lambda item: item[0])


def _position(rocket: NumericRocket, thruster: str) -> float:
    s = rocket.params.get("s", 1.0)
    return float(s) if isinstance(s, (int, float)) else float(s[int(thruster[1:]) - 1])


def optimise_blend(rocket: NumericRocket, *, inputs: Sequence[str] | None = None,
                   outputs: Sequence[str] | None = None, objective: str = "settling",
                   seed: int = 0, tune: bool = False,
                   positions: Sequence[str] | bool = False,
                   max_settling: float | None = None, max_overshoot: float | None = None,
                   negative_outputs: bool = False,
                   maxiter: int = 25,
                   popsize: int = 6, progress: ProgressArg = None) -> BlendOptimum:
    """The blend of actuators and sensors that optimises the WBC loop (see the module notes).

    Parameters
    ----------
    rocket : NumericRocket
        The linear model (controller design and plant).
    inputs, outputs : sequence of str, optional
        The actuators and sensors to blend (default all).
    objective : {"settling", "uniformity", "robustness"}, default "settling"
        Minimise the slowest attitude's settling time, minimise the chain's
        non-uniformity, or maximise the sensor-delay margin.
    seed : int, default 0
        Seed of the search (same seed, same result).
    tune : bool, default False
        Also search ``omega`` within a factor 4 of the paper's rule
        ``sqrt(k1/m1)`` (``k0 = k1`` stays the rule).
    positions : bool or sequence of str, default False
        Also search the positions ``s`` in [0, 1] of these thrusters (``True``:
        every blended thruster ``f1..fN``); the model is rebuilt by
        :func:`rocket_matrices` with the parameter ``"s"``.
    max_settling : float, optional
        [s] For ``"uniformity"`` and ``"robustness"``: only blends whose slowest
        attitude settles within this time count (default twice the settling
        time of the best single pair by settling).
    max_overshoot : float, optional
        [%] Only blends whose every attitude overshoots by at most this much
        count (all objectives; default: no limit — the settling time alone can
        favour loops that swing the far segments far beyond the reference).
    negative_outputs : bool, default False
        Allow negative sensor weights (differential sensing). By default the
        blended sensor is a weighted mean with weights >= 0: with signs mixed,
        weights normalised to sum 1 can be large and amplify sensor noise.
    maxiter : int, default 25
        Generations of differential evolution.
    popsize : int, default 6
        Population size per searched variable (at least the single pairs).
    progress : bool or callable, optional
        ``True``: a progress bar on a terminal (tqdm); a callable gets a
        message per generation and a last one with the value after the
        Nelder-Mead polish (the result's); messages are logged (logger
        ``"segrocket"``).

    Returns
    -------
    BlendOptimum

    Raises
    ------
    ArgumentTypeError
        ``rocket`` not a NumericRocket, or arguments of the wrong type.
    NameLookupError, DataError
        Unknown or repeated names (positions: thruster names ``f1..fN`` among the inputs).
    OptionError
        Unknown objective, bad ``maxiter``/``popsize``/``seed``.
    SignConditionError
        No blend of the given actuators and sensors satisfies Eq. 30/31.
    TuningError
        No blend found meets ``max_settling`` and ``max_overshoot``.

    See Also
    --------
    feasible_blend, simulate, rocket_chain

    References
    ----------
    Section 6 of the paper (actuator and sensor placement "to make the
    resulting equivalent mass-spring system as close to uniform as possible").

    Examples
    --------
    >>> from segrocket import derive, optimise_blend, simulate
    >>> vega = derive(3).numeric()
    >>> best = optimise_blend(vega, inputs=["delta", "f3"], outputs=["alpha1", "alpha3"],
    ...                       maxiter=3, popsize=4)
    >>> best.settling_time <= best.single[2]
    True
    >>> again = simulate(vega, best.input, best.output)
    >>> max(again.settling_time[y] for y in vega.outputs) == best.settling_time
    True
    """
    check_type("rocket", rocket, NumericRocket, " (see SymbolicRocket.numeric)")
    objective = check_choice("objective", objective, OBJECTIVES)
    maxiter, popsize, seed = (integer(name, number, low=low) for name, number, low in
                              (("maxiter", maxiter, 1), ("popsize", popsize, 1),
                               ("seed", seed, 0)))
    for name, flag in (("tune", tune), ("negative_outputs", negative_outputs)):
        if not isinstance(flag, bool):
            raise ArgumentTypeError(f"{name} must be True or False, got {flag!r}")
    modal = modal_form(rocket)
    ins = _names(inputs, rocket.inputs, "input")
    outs = _names(outputs, rocket.outputs, "output")
    placed = _placed(positions, ins, rocket)
    problem = _Problem(rocket, modal, ins, outs, objective, tune, placed,
                       negative_outputs=negative_outputs)
    if max_overshoot is not None:
        problem.max_overshoot = positive_number("max_overshoot", max_overshoot,
                                                error=OptionError, allow_zero=True, unit="%")
    if max_settling is not None:  # (checked for every objective, used by the last two)
        problem.max_settling = positive_number("max_settling", max_settling,
                                               error=OptionError, unit="s")
    elif objective != "settling":
        by_settling = _single_pairs(_Problem(rocket, modal, ins, outs, "settling", tune,
                                             placed, max_overshoot=problem.max_overshoot))
        problem.max_settling = 2 * by_settling[0][0] if by_settling else math.inf
    singles = _single_pairs(problem)
    starts = [x for _, x, _, _ in singles]
    if not singles and (math.isfinite(problem.max_overshoot)
                        or math.isfinite(problem.max_settling)):
        # pairs that satisfy Eq. 30/31 but miss the limits still start the search (and
        # the limits, not the sign condition, are what a failure reports)
        starts = [x for _, x, _, _ in _single_pairs(_Problem(
            rocket, modal, ins, outs, "settling", tune, placed,
            negative_outputs=negative_outputs))]
    if not starts:
        example = feasible_blend(modal, inputs=ins, outputs=outs)
        if not example.feasible:
            raise SignConditionError(f"no blend of inputs {list(ins)} and outputs {list(outs)} "
                                     f"satisfies Eq. 30/31: {example.reason}")
        x = np.zeros(problem.size)
        raw = np.array([example.input.get(u, 0.0) for u in ins]) / problem.input_scale
        x[:len(ins)] = raw / np.abs(raw).max()
        if not negative_outputs and any(a < 0 for a in example.output.values()):
            raise SignConditionError(
                f"no single pair of inputs {list(ins)} and outputs {list(outs)} satisfies Eq. "
                f"30/31, and the blend found needs negative sensor weights: pass "
                f"negative_outputs=True")
        total = max(abs(a) for a in example.output.values())
        x[len(ins):len(ins) + len(outs)] = [example.output.get(y, 0.0) / total for y in outs]
        if placed:
            x[-len(placed):] = [_position(rocket, f) for f in placed]
        starts.append(x)
    best_single = singles[0] if singles else (math.inf, starts[0], "", "")
    result = _search(problem, starts, seed, maxiter, popsize, progress)
    found = problem.evaluate(result)
    if found >= _PENALTY:
        raise TuningError(
            f"optimise_blend found no blend of inputs {list(ins)} and outputs {list(outs)} "
            f"that satisfies Eq. 30/31, has a stable loop that settles"
            + (f" within max_settling = {problem.max_settling:.4g} s"
               if math.isfinite(problem.max_settling) else "")
            + (f" and overshoots at most max_overshoot = {problem.max_overshoot:g} %"
               if math.isfinite(problem.max_overshoot) else "")
            + f" in {problem.evaluations} evaluations; relax the limits or raise maxiter")
    w, v, scale, s = problem.decode(result)
    if found > best_single[0]:  # pragma: no cover - DE is elitist
        w, v, scale, s = problem.decode(best_single[1])
    model, modal_used = problem.model(s)
    chain = rocket_chain(model, w, v, modal=modal_used)
    omega = scale * math.sqrt(chain.springs[0] / chain.masses[0]) if tune else None
    response = simulate(model, dict(chain.input_weights), dict(chain.output_weights),
                        omega=omega)
    settling = max(response.settling_time[y] for y in model.outputs)
    margin: float
    loop = response.loop  # the loop simulate closed (the linear loop: never None here)
    assert loop is not None
    try:
        margin = loop.delay_margin("sensor")
    except SegrocketError:
        margin = math.nan
    evenness = uniformity(chain)
    value = {"settling": settling, "uniformity": evenness, "robustness": margin}[objective]
    single_value = (-best_single[0] if objective == "robustness" else best_single[0])
    return BlendOptimum(FrozenDict(chain.input_weights), FrozenDict(chain.output_weights),
                        chain, response, settling,
                        objective, value, evenness, margin, omega,
                        FrozenDict(s), model, (best_single[2], best_single[3], single_value),
                        problem.evaluations)


def _placed(positions: Sequence[str] | bool, ins: tuple[str, ...],
            rocket: NumericRocket) -> tuple[str, ...]:
    thrusters = tuple(u for u in ins if u.startswith("f") and u[1:].isdigit())
    if positions is False:
        return ()
    _check_placeable(rocket)
    if positions is True:
        if not thrusters:
            raise OptionError("positions=True needs thrusters f1..fN among the inputs")
        return thrusters
    chosen = _names(positions, rocket.inputs, "input")
    for name in chosen:
        if name not in thrusters:
            from .._errors import DataError
            raise DataError(f"positions: {name!r} is not a blended thruster; the thrusters "
                            f"searched are {list(thrusters)}")
    return chosen


def _search(problem: _Problem, starts: list[FloatArray], seed: int, maxiter: int,
            popsize: int, progress: ProgressArg) -> FloatArray:
    """Differential evolution from ``starts`` plus a Latin hypercube, then Nelder-Mead."""
    import scipy.optimize
    from scipy.stats import qmc

    bounds = problem.bounds()
    low, high = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    size = max(popsize * problem.size, len(starts) + 5)
    sample = qmc.LatinHypercube(d=problem.size, seed=seed).random(size)
    population = low + sample * (high - low)
    population[:len(starts)] = np.clip(np.array(starts), low, high)
    # one step per generation, and a last one for the polish: the last message's value is
    # the result's (the polish improves on the best member of the last generation)
    with track(progress, "optimise_blend", maxiter + 1, unit="step") as bar:
        def step(xk: FloatArray, convergence: float) -> None:
            # (xk, convergence): the callback signature of every SciPy from 1.10 on
            bar.step(f"best {problem.objective} {_shown(problem, problem.best)}")
        found = scipy.optimize.differential_evolution(
            problem.evaluate, bounds, init=population, seed=seed, maxiter=maxiter, tol=1e-6,
            polish=False, callback=step)
        best_x, best_f = np.asarray(found.x), float(found.fun)
        polish = scipy.optimize.minimize(problem.evaluate, best_x, method="Nelder-Mead",
                                         bounds=bounds, options={"maxfev": 20 * problem.size,
                                                                 "xatol": 1e-6, "fatol": 1e-9})
        if polish.fun < best_f:
            best_x, best_f = np.asarray(polish.x), float(polish.fun)
        bar.step(f"best {problem.objective} {_shown(problem, best_f)} (polished)")
    return best_x


def _shown(problem: _Problem, value: float) -> str:
    if value >= _PENALTY:
        return "(none feasible yet)"
    return f"{-value if problem.objective == 'robustness' else value:.5g}"

