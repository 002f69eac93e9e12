"""The tuning frontier: fastest settling against required delay margin, WBC and baselines.

For each required delay margin (with the same gain and phase margins) :func:`tuning_frontier`
finds the fastest-settling design of each family that meets the margins on the truth model,
under the same actuator, with the same loop assembly (:func:`close_loop`), step response,
settling-time locator and margin search:

* ``"wbc"``: :func:`tune_wbc` with that delay margin;
* ``"pd"``: :func:`pd_controller` with ``bandwidth = rho w1`` and ``damping = 0.7 kappa``;
* ``"lqg"``: :func:`lqg_controller` with the regulator bandwidth ``w_c = rho w1`` (control
  weight ``r = 1 / (m^2 w_c^4)``, ``q = 1``) and the estimator bandwidth ``w_e = kappa w_c``
  (sensor noise ``v = 1 / (m^2 w_e^4)``, ``w = 1``), the ratio of the weights searched;

``w1`` is the design chain's first elastic frequency and ``m`` its total mass. ``(rho,
kappa)`` of the baselines are searched by the grid and compass search of :func:`tune_wbc`
(:func:`segrocket.wavecontrol._tuning.grid_compass`), on the same surrogate of a fine truth
model, with the same verification of the best tunings on the truth model itself. A
requirement that no design of a family meets is recorded as infeasible, with the best
margins its designs reached.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._display import html_table, text_table
from .._errors import OptionError, TuningError
from .._io import Tables, encode, import_pandas
from .._validation import (
    FloatArray,
    FrozenDict,
    as_finite_vector,
    check_type,
    positive_number,
    readonly,
    real_number,
)
from ..core._chain import EquivalentChain
from ..core._rocket_chain import rocket_chain
from ..core._weights import BlendSpec
from ..model._numeric import NumericRocket
from ._baselines import lqg_controller, pd_controller
from ._controller import LinearController
from ._plant import MechanicalPlant, rocket_plant
from ._servo import Servo
from ._step import StepResponse
from ._tuning import (
    _SURROGATE_CUTOFF,
    _evaluate,
    _surrogate,
    _Trial,
    best_margins,
    grid_compass,
    tune_wbc,
    verify,
)

__all__ = ["TuningFrontier", "tuning_frontier", "FAMILIES"]

#: The controller families of a frontier.
FAMILIES = ("wbc", "pd", "lqg")
#: The quantities recorded per family and required delay margin.
_COLUMNS = ("settling_time", "overshoot", "gain_margin", "phase_margin", "delay_margin",
            "peak_actuator", "peak_rate")
#: The largest ``rho`` of the grid (``2^2``): the surrogate keeps the truth's modes up to
#: ``_SURROGATE_CUTOFF`` times the fastest controller dynamics it can tune.
_RHO_MAX = 4.0


@dataclass(frozen=True, eq=False)
class TuningFrontier(Tables):
    """Fastest settling per required delay margin, for WBC and the PD and LQG baselines.

    Made by :func:`tuning_frontier`. Arrays are read-only; one entry per required delay
    margin.

    Attributes
    ----------
    input, output : str
        The pair (input with its sign).
    delay_margins : ndarray, shape (n_d,)
        The required delay margins [s].
    requirements : mapping of str to float
        The required ``gain_margin`` and ``phase_margin`` [deg].
    families : tuple of str
        The controller families, of ``("wbc", "pd", "lqg")``.
    feasible : mapping of str to ndarray of bool, shape (n_d,)
        Per family: whether a design met the requirement.
    settling_time, overshoot : mapping of str to ndarray, shape (n_d,)
        Slowest attitude's 2 % settling time [s] and largest attitude overshoot [%] of the
        unit step; ``inf`` where infeasible.
    gain_margin, phase_margin, delay_margin : mapping of str to ndarray, shape (n_d,)
        The design's margins (phase [deg], delay [s]); where infeasible, the best each
        reached over the family's stable designs (all three 0 when none was stable).
    peak_actuator, peak_rate : mapping of str to ndarray, shape (n_d,)
        Peak applied actuator ``|f0|`` (the gimbal angle [rad] per unit step for the
        engine) and its peak rate [1/s]; ``inf`` where infeasible.
    controllers : mapping of str to tuple of (LinearController or None)
        The designs (``None`` where infeasible).
    responses : mapping of str to tuple of (StepResponse or None)
        Their step responses on the truth model.

    See Also
    --------
    tuning_frontier, segrocket.plotting.plot_tuning_frontier

    Examples
    --------
    >>> from segrocket import derive, tuning_frontier
    >>> front = tuning_frontier(derive(3).numeric(), "delta", "alpha1", delay_margins=[0.01],
    ...                         phase_margin=20.0, families=("pd",))
    >>> front.families, bool(front.feasible["pd"][0])
    (('pd',), True)
    >>> bool(front.delay_margin["pd"][0] >= 0.01)
    True
    """

    input: str
    output: str
    delay_margins: FloatArray
    requirements: Mapping[str, float]
    families: tuple[str, ...]
    feasible: Mapping[str, np.ndarray]
    settling_time: Mapping[str, FloatArray]
    overshoot: Mapping[str, FloatArray]
    gain_margin: Mapping[str, FloatArray]
    phase_margin: Mapping[str, FloatArray]
    delay_margin: Mapping[str, FloatArray]
    peak_actuator: Mapping[str, FloatArray]
    peak_rate: Mapping[str, FloatArray]
    controllers: Mapping[str, tuple[LinearController | None, ...]]
    responses: Mapping[str, tuple[StepResponse | None, ...]]

    def __post_init__(self) -> None:
        object.__setattr__(self, "delay_margins", readonly(self.delay_margins))
        object.__setattr__(self, "families", tuple(self.families))
        object.__setattr__(self, "requirements", FrozenDict(dict(self.requirements)))
        flags = {}
        for k, v in self.feasible.items():
            arr = np.array(v, dtype=bool)
            arr.flags.writeable = False
            flags[k] = arr
        object.__setattr__(self, "feasible", FrozenDict(flags))
        for name in _COLUMNS:
            object.__setattr__(self, name, FrozenDict(
                {k: readonly(np.array(v, dtype=float)) for k, v in getattr(self, name).items()}))
        for name in ("controllers", "responses"):
            object.__setattr__(self, name, FrozenDict(
                {k: tuple(v) for k, v in getattr(self, name).items()}))

    def _rows(self) -> list[list[str]]:
        rows = [["family", "delay margin req. [ms]", "settling [s]", "overshoot [%]",
                 "gain margin", "phase margin [deg]", "delay margin [ms]", "peak |f0|",
                 "peak rate [1/s]"]]
        for fam in self.families:
            for j, need in enumerate(self.delay_margins):
                ok = bool(self.feasible[fam][j])

                def cell(name: str, scale: float = 1.0, fmt: str = ".4g", fam: str = fam,
                         j: int = j, ok: bool = ok) -> str:
                    value = float(getattr(self, name)[fam][j]) * scale
                    return f"{value:{fmt}}" if ok or name in ("gain_margin", "phase_margin",
                                                              "delay_margin") else "-"
                margins = [cell("gain_margin"), cell("phase_margin"),
                           cell("delay_margin", 1e3)]
                if not ok:
                    stable = any(getattr(self, name)[fam][j] > 0
                                 for name in ("gain_margin", "phase_margin", "delay_margin"))
                    margins = ([f"best {m}" for m in margins] if stable
                               else ["no stable loop", "", ""])
                rows.append([fam, f"{need * 1e3:g}",
                             cell("settling_time") if ok else "infeasible",
                             cell("overshoot", fmt=".3g"), *margins,
                             cell("peak_actuator"), cell("peak_rate")])
        return rows

    def summary(self) -> str:
        """Aligned text table: one row per family and required delay margin."""
        return text_table(self._rows(), "lrrrrrrrr")

    def __repr__(self) -> str:
        need = self.requirements
        return (f"TuningFrontier(pair ({self.input}, {self.output}); gain margin >= "
                f"{need['gain_margin']:g}, phase margin >= {need['phase_margin']:g} deg)\n"
                f"{self.summary()}")

    def _repr_html_(self) -> str:
        need = self.requirements
        return html_table(self._rows(), f"Tuning frontier of ({self.input}, {self.output}): "
                                        f"fastest settling per required delay margin, gain "
                                        f"margin >= {need['gain_margin']:g}, phase margin >= "
                                        f"{need['phase_margin']:g} deg")

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON dictionary (``kind`` ``"TuningFrontier"``): the pair, the
        requirements, and per family the recorded quantities and its controllers'
        ``to_dict()`` (``None`` where infeasible).

        Returns
        -------
        dict

        See Also
        --------
        to_pandas
        """
        per = {fam: {"feasible": [bool(x) for x in self.feasible[fam]],
                     **{name: encode(getattr(self, name)[fam]) for name in _COLUMNS},
                     "controllers": [None if c is None else c.to_dict()
                                     for c in self.controllers[fam]]}
               for fam in self.families}
        return {"kind": "TuningFrontier", "input": self.input, "output": self.output,
                "delay_margins": encode(self.delay_margins),
                "requirements": encode(dict(self.requirements)), "families": per}

    def to_pandas(self) -> Any:
        """One row per family and required delay margin.

        Columns ``family``, ``required_delay_margin`` [s], ``feasible`` and
        ``settling_time`` [s], ``overshoot`` [%], ``gain_margin``, ``phase_margin`` [deg],
        ``delay_margin`` [s], ``peak_actuator``, ``peak_rate``; the pair and the
        requirements in ``attrs``.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            If pandas is not installed (``pip install 'segrocket[tables]'``).

        See Also
        --------
        to_dict, to_xarray

        Examples
        --------
        >>> from segrocket import derive, tuning_frontier
        >>> front = tuning_frontier(derive(3).numeric(), "delta", "alpha1",
        ...                         delay_margins=[0.01], phase_margin=20.0, families=("pd",))
        >>> front.to_pandas().columns[:4].tolist()
        ['family', 'required_delay_margin', 'feasible', 'settling_time']
        """
        pd = import_pandas()
        rows = [[fam, float(need), bool(self.feasible[fam][j]),
                 *(float(getattr(self, name)[fam][j]) for name in _COLUMNS)]
                for fam in self.families for j, need in enumerate(self.delay_margins)]
        frame = pd.DataFrame(rows, columns=["family", "required_delay_margin", "feasible",
                                            *_COLUMNS])
        frame.attrs.update({"input": self.input, "output": self.output,
                            **{k: float(v) for k, v in self.requirements.items()}})
        return frame


def _first_elastic(chain: EquivalentChain) -> float:
    """The chain's first elastic frequency [rad/s] (its smallest positive eigenvalue)."""
    lam = np.asarray(chain.eigenvalues, dtype=float)
    positive = lam[lam > 1e-9 * float(np.abs(lam).max(initial=1.0))]
    if positive.size == 0:
        raise TuningError("the design chain has no elastic mode to scale the baselines by")
    return float(np.sqrt(positive.min()))


def _makers(chain: EquivalentChain) -> dict[str, Callable[[float, float], LinearController]]:
    """The baselines' design from the searched ``(rho, kappa)``."""
    w1 = _first_elastic(chain)
    m = float(np.sum(chain.masses))

    def pd(rho: float, kappa: float) -> LinearController:
        return pd_controller(chain, bandwidth=rho * w1, damping=0.7 * kappa)

    def lqg(rho: float, kappa: float) -> LinearController:
        wc = rho * w1
        we = kappa * wc
        return lqg_controller(chain, r=1.0 / (m * m * wc**4), v=1.0 / (m * m * we**4))

    return {"pd": pd, "lqg": lqg}


def _fastest_pole(chain: EquivalentChain, family: str) -> float:
    """The fastest controller dynamics the baselines' grid can reach [rad/s]."""
    w1 = _first_elastic(chain)
    if family == "pd":   # the derivative filter: 1 / tau = 10 w / (2 zeta), zeta >= 0.7/16
        return _RHO_MAX * w1 * 10.0 / (2.0 * 0.7 / 16.0)
    return _RHO_MAX * _RHO_MAX * _RHO_MAX * w1       # the estimator: kappa w_c


def _search_family(make: Callable[[float, float], LinearController], chain: EquivalentChain,
                   full: MechanicalPlant, truth: NumericRocket,
                   actuator: tuple[float, Servo | None, float | None],
                   gm: float, pm: float, delays: FloatArray, attitudes: list[str],
                   cutoff: float) -> list[_Trial | tuple[None, dict[str, float]]]:
    """Per required delay margin: the fastest feasible trial on the truth model, or ``(None,
    best margins)``; the trials are shared between the requirements (the weakest one
    decides which step responses are computed)."""
    surrogate = _surrogate(full, truth, cutoff)
    plant = surrogate or full
    weakest = {"gain_margin": gm, "phase_margin": pm, "delay_margin": float(delays.min())}
    cache: dict[tuple[float, float], _Trial] = {}
    checked: dict[tuple[float, float], _Trial] = {}
    kept: dict[tuple[float, float], _Trial] = {}

    def chosen(t: _Trial) -> _Trial:
        """The chosen tuning evaluated again on the truth model, with its response."""
        key = (t.rho, t.kappa)
        if key not in kept:
            kept[key] = _evaluate(t.rho, t.kappa, chain, None, full, actuator, weakest,
                                  attitudes, make, keep=True)
        return kept[key]

    def base(a: float, b: float) -> _Trial:
        key = (round(a, 9), round(b, 9))
        if key not in cache:
            cache[key] = _evaluate(2.0 ** a, 2.0 ** b, chain, None, plant, actuator, weakest,
                                   attitudes, make)
        return cache[key]

    def meets(t: _Trial, need: float) -> bool:
        return bool(t.feasible and t.margins is not None
                    and t.margins["delay_margin"] >= need)

    for need in delays:    # every search first: the fastest visited by any of them counts
        def trial(a: float, b: float, need: float = float(need)) -> _Trial:
            t = base(a, b)
            return dataclasses.replace(t, feasible=meets(t, need))
        grid_compass(trial)
    out: list[_Trial | tuple[None, dict[str, float]]] = []
    for need in delays:
        ranked = sorted((t for t in cache.values() if meets(t, float(need))),
                        key=lambda t: t.settling)
        if not ranked:
            out.append((None, best_margins(list(cache.values()))))
            continue
        if surrogate is None:
            out.append(chosen(ranked[0]))
            continue
        def on_truth(t: _Trial) -> _Trial:
            key = (t.rho, t.kappa)
            if key not in checked:
                checked[key] = _evaluate(t.rho, t.kappa, chain, None, full, actuator, weakest,
                                         attitudes, make)
            return checked[key]

        def ok(t: _Trial, need: float = float(need)) -> bool:
            return meets(t, need)

        passed, verified = verify(ranked, on_truth, ok)
        out.append(chosen(passed) if passed is not None else (None, best_margins(verified)))
    return out


def _monotone(found: list[_Trial | tuple[None, dict[str, float]]], delays: FloatArray
              ) -> list[_Trial | tuple[None, dict[str, float]]]:
    """Per requirement, the fastest of the designs found for it and for the stricter ones
    (each meets every weaker requirement too; the searches are local)."""
    out = []
    for need, item in zip(delays, found, strict=True):
        better = [t for d, t in zip(delays, found, strict=True)
                  if d >= need and isinstance(t, _Trial)]
        out.append(min(better, key=lambda t: t.settling) if better else item)
    return out


def tuning_frontier(rocket: NumericRocket, input: BlendSpec, output: BlendSpec, *,
                    plant: NumericRocket | None = None, modes: int | None = None,
                    actuator: Servo | float | None = None, sample_rate: float | None = None,
                    delay_margins: Sequence[float] = (0.0, 0.005, 0.01, 0.02, 0.04),
                    gain_margin: float = 2.0, phase_margin: float = 30.0,
                    families: Sequence[str] = FAMILIES) -> TuningFrontier:
    """Fastest settling against required delay margin for WBC, a PD and an LQG baseline.

    Every family is designed on the same model (the chain of ``(input, output)`` on
    ``rocket``, reduced to ``modes`` elastic modes if given) and evaluated on the same
    truth model, with the same actuator, by the same loop assembly, step response and
    margin search (see :mod:`segrocket.wavecontrol._frontier`).

    Parameters
    ----------
    rocket : NumericRocket
        The design model.
    input, output : str or mapping of str to float
        The pair, as for :func:`rocket_chain`.
    plant : NumericRocket, optional
        The truth model (default ``rocket``), as for :func:`tune_wbc`.
    modes : int, optional
        Design on the rigid mode and the first ``modes`` elastic modes.
    actuator : Servo or float, optional
        The actuator model (a :class:`Servo` or a first-order lag [s]; default ideal).
    sample_rate : float, optional
        [Hz] Every family's controller run digitally at this rate (:func:`close_loop`'s
        ``sample_rate``: zero-order hold, one sample of computation delay); a design
        whose controller has a pole above the Nyquist frequency is not sampled (it
        counts as infeasible).
    delay_margins : sequence of float, default (0, 5, 10, 20, 40) ms
        The required delay margins [s], each >= 0.
    gain_margin : float, default 2
        Required gain margin (a factor >= 1), for every point.
    phase_margin : float, default 30
        Required phase margin [deg], for every point.
    families : sequence of str, default ("wbc", "pd", "lqg")
        Which controller families to design.

    Returns
    -------
    TuningFrontier

    Raises
    ------
    TuningError
        Malformed requirements or ``sample_rate``, or a design chain with no elastic mode.
    OptionError
        An unknown family.
    ImportError
        With ``"lqg"`` when python-control is not installed.
    SignConditionError, NameLookupError, ShapeError
        As for :func:`rocket_chain` and :func:`rocket_plant`.

    See Also
    --------
    tune_wbc, pd_controller, lqg_controller, segrocket.plotting.plot_tuning_frontier

    Notes
    -----
    Each required delay margin costs one :func:`tune_wbc`; the baselines' evaluations are
    shared between the requirements.

    References
    ----------
    Franklin, Powell and Emami-Naeini, *Feedback Control of Dynamic Systems*, 8th ed.
    (2019), Secs. 4.3 and 7.6-7.9 (the baselines); the delay margin as the smallest
    ``phase margin / crossover frequency`` (:meth:`ClosedLoop.margins`).

    Examples
    --------
    >>> from segrocket import derive, tuning_frontier
    >>> front = tuning_frontier(derive(3).numeric(), "delta", "alpha1",
    ...                         delay_margins=[0.005, 1.0], phase_margin=20.0,
    ...                         families=("pd",))
    >>> front.feasible["pd"].tolist()  # no PD keeps 1 s of delay margin with 20 deg
    [True, False]
    """
    check_type("rocket", rocket, NumericRocket, " (see SymbolicRocket.numeric)")
    truth = rocket if plant is None else plant
    check_type("plant", truth, NumericRocket, " (a linear model of the vehicle)")
    rate = None if sample_rate is None else positive_number(
        "sample_rate", sample_rate, error=TuningError, unit="Hz")
    delays = as_finite_vector("delay_margins", delay_margins)
    for d in delays:
        positive_number("delay_margins", float(d), error=TuningError, allow_zero=True,
                        unit="s")
    fams = tuple(families)
    bad = [f for f in fams if f not in FAMILIES]
    if bad or not fams or len(set(fams)) != len(fams):
        raise OptionError(f"families must be distinct names of {FAMILIES}, got {families!r}")
    servo = actuator if isinstance(actuator, Servo) else None
    lag = 0.0 if actuator is None or servo is not None else positive_number(
        "actuator", actuator, error=TuningError, allow_zero=True, unit="s")
    chain = rocket_chain(rocket, input, output, modes=modes)
    full = rocket_plant(truth, chain)
    attitudes = [name for name in truth.outputs if name in full.names]
    gm = real_number("gain_margin", gain_margin, error=TuningError)
    pm = real_number("phase_margin", phase_margin, error=TuningError)
    if not gm >= 1:
        raise TuningError(f"gain_margin must be a factor >= 1, got {gm!r}")
    if not 0 <= pm < 180:
        raise TuningError(f"phase_margin must be in [0, 180) deg, got {pm!r}")
    results: dict[str, list[_Trial | tuple[None, dict[str, float]]]] = {}
    if "wbc" in fams:
        results["wbc"] = []
        for need in delays:
            try:
                design = tune_wbc(rocket, input, output, plant=plant, modes=modes,
                                  actuator=actuator, sample_rate=rate, gain_margin=gm,
                                  phase_margin=pm, delay_margin=float(need))
            except TuningError as exc:
                best = getattr(exc, "best_margins", None)
                if best is None:
                    raise
                results["wbc"].append((None, dict(best)))
                continue
            results["wbc"].append(_Trial(design.omega, design.k0, design.settling_time,
                                         dict(design.margins), True, design.loop,
                                         design.response))
        results["wbc"] = _monotone(results["wbc"], delays)
    makers = _makers(chain) if set(fams) - {"wbc"} else {}
    for fam in fams:
        if fam != "wbc":
            cutoff = _SURROGATE_CUTOFF * _fastest_pole(chain, fam)
            results[fam] = _search_family(makers[fam], chain, full, truth,
                                          (lag, servo, rate), gm, pm, delays, attitudes,
                                          cutoff)
    return _frontier(chain, delays, {"gain_margin": gm, "phase_margin": pm}, fams, results,
                     attitudes)


def _frontier(chain: EquivalentChain, delays: FloatArray, need: Mapping[str, float],
              fams: tuple[str, ...],
              results: Mapping[str, list[_Trial | tuple[None, dict[str, float]]]],
              attitudes: list[str]) -> TuningFrontier:
    """The frontier of the searches' results."""
    columns: dict[str, dict[str, list[float]]] = {name: {} for name in _COLUMNS}
    feasible: dict[str, list[bool]] = {}
    controllers: dict[str, list[LinearController | None]] = {}
    responses: dict[str, list[StepResponse | None]] = {}
    for fam in fams:
        for name in _COLUMNS:
            columns[name][fam] = []
        feasible[fam], controllers[fam], responses[fam] = [], [], []
        for item in results[fam]:
            if isinstance(item, tuple):
                best = item[1]
                values = {"gain_margin": best["gain_margin"],
                          "phase_margin": best["phase_margin"],
                          "delay_margin": best["delay_margin"]}
                for name in _COLUMNS:
                    columns[name][fam].append(values.get(name, math.inf))
                feasible[fam].append(False)
                controllers[fam].append(None)
                responses[fam].append(None)
                continue
            assert item.loop is not None and item.response is not None
            assert item.margins is not None
            resp = item.response
            values = {"settling_time": item.settling,
                      "overshoot": max(resp.overshoot[a] for a in attitudes),
                      "gain_margin": item.margins["gain_margin"],
                      "phase_margin": abs(item.margins["phase_margin"]),
                      "delay_margin": item.margins["delay_margin"],
                      "peak_actuator": resp.actuator_peaks["f0"],
                      "peak_rate": resp.actuator_peak_rates["f0"]}
            for name in _COLUMNS:
                columns[name][fam].append(float(values[name]))
            feasible[fam].append(True)
            controllers[fam].append(item.loop.controller)
            responses[fam].append(resp)
    arrays = {name: {fam: np.array(v, dtype=float) for fam, v in per.items()}
              for name, per in columns.items()}
    return TuningFrontier(chain.signed_input, chain.output, delays, need, fams,
                          {fam: np.array(v, dtype=bool) for fam, v in feasible.items()},
                          arrays["settling_time"], arrays["overshoot"], arrays["gain_margin"],
                          arrays["phase_margin"], arrays["delay_margin"],
                          arrays["peak_actuator"], arrays["peak_rate"],
                          {fam: tuple(v) for fam, v in controllers.items()},
                          {fam: tuple(v) for fam, v in responses.items()})
