"""The continuum limit: one vehicle split into N = 2, 4, ..., 64 segments, per N the
eigenvalues, the critical thrust, the feasible pairs, the (delta, alpha1) chain and its WBC
settling time; Richardson extrapolation with the observed order; comparison with a
finite-element beam and with the published free-free beam values."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._display import html_table, text_table
from .._errors import ParameterError, SegmentCountError, SignConditionError, SpectrumError
from .._io import Tables
from .._progress import ProgressArg, track
from .._validation import FloatArray, check_bool, freeze, integer, positive_number
from ..core._chain import EquivalentChain
from ..core._continuum import BEAL_FLUTTER, FREE_FREE_BETA_L, ContinuumBeam, continuum_beam
from ..core._modal import modal_form
from ..core._rocket_chain import rocket_chain
from ..core._screening import screen
from ..core._stability import deflated_pencil, search_critical
from ..model._beam import beam_parameters
from ..model._matrices import linear_parts, rocket_matrices
from ..model._numeric import NumericRocket
from ..model._parameters import check_segments
from ..wavecontrol._closed_loop import close_loop
from ..wavecontrol._controller import wbc
from ..wavecontrol._plant import rocket_plant
from ..wavecontrol._step import step_response

__all__ = ["convergence", "ConvergenceStudy", "ConvergenceRow", "Extrapolation", "richardson"]

Distribution = float | Callable[[FloatArray], Any]


@dataclass(frozen=True)
class Extrapolation:
    """A Richardson extrapolation ``v(N) = v + c N^-p`` from the last three N.

    Attributes
    ----------
    value : float
        The extrapolated continuum value (the finest value when the sequence
        is not in its asymptotic range).
    order : float
        The observed order p (``nan`` when the last differences change sign or
        do not shrink).
    error : float
        Estimated error of ``value``: its change from the extrapolation of the
        previous three N (with only three N: the correction applied to the
        finest value); ``inf`` when the sequence is not in its asymptotic
        range (its differences change sign or do not shrink: nothing bounds
        the distance to the limit).
    asymptotic : bool
        Whether the sequence looks asymptotic: the differences shrink with one
        sign, the observed order agrees with the expected one (within a
        factor 1.5) where one is given, and with the order of the previous
        three N (within 25 %) where there are four or more.
    """

    value: float
    order: float
    error: float
    asymptotic: bool = True


def richardson(segments: Sequence[int], values: Sequence[float], *,
               expected_order: float | None = None) -> Extrapolation:
    """Extrapolate ``values`` measured at ``segments`` (ascending) to N = infinity.

    The order p solves ``(a - b) / (b - c) = (N_1^-p - N_2^-p) / (N_2^-p -
    N_3^-p)`` for the last three values ``a, b, c`` (Richardson's deferred
    approach to the limit with an observed order). A sequence whose last
    differences change sign or do not shrink has no order: the finest value
    is returned with ``error = inf`` and ``asymptotic = False``.

    Parameters
    ----------
    segments : sequence of int
        The N, ascending.
    values : sequence of float
        The value at each N (non-finite ones are dropped).
    expected_order : float, optional
        The order the theory predicts; an observed order off by more than a
        factor 1.5 marks the result not asymptotic.

    Returns
    -------
    Extrapolation

    References
    ----------
    L. F. Richardson, "The deferred approach to the limit", Phil. Trans. R.
    Soc. A 226 (1927) 299-361.

    Examples
    --------
    >>> from segrocket.app._convergence import richardson
    >>> ex = richardson([4, 8, 16], [3 + 5 / 4**2, 3 + 5 / 8**2, 3 + 5 / 16**2])
    >>> round(ex.value, 12), round(ex.order, 6), ex.asymptotic
    (3.0, 2.0, True)
    >>> richardson([2, 4, 8], [1.0, 2.0, 1.5]).error   # not converging yet
    inf
    """
    ns, vs = np.asarray(segments, dtype=float), np.asarray(values, dtype=float)
    ok = np.isfinite(vs)
    ns, vs = ns[ok], vs[ok]
    if ns.size < 3:
        last = float(vs[-1]) if vs.size else math.nan
        return Extrapolation(last, math.nan, math.inf if vs.size else math.nan, False)

    def from_three(n: Any, v: Any) -> tuple[float, float]:
        d1, d2 = v[0] - v[1], v[1] - v[2]
        if d2 == 0 or d1 / d2 <= 1:
            return float(v[2]), math.nan

        def ratio(p: float) -> float:
            a, b, c = n ** -p
            return float((a - b) / (b - c) - d1 / d2)

        from scipy.optimize import brentq  # here: importing scipy.optimize costs 0.3 s
        try:
            p = float(brentq(ratio, 0.05, 20.0, xtol=1e-12))
        except ValueError:
            return float(v[2]), math.nan
        c = d2 / (n[1] ** -p - n[2] ** -p)
        return float(v[2] - c * n[2] ** -p), p

    value, order = from_three(ns[-3:], vs[-3:])
    if not math.isfinite(order):
        return Extrapolation(value, order, math.inf, False)
    error = abs(value - float(vs[-1]))
    asymptotic = expected_order is None or 1 / 1.5 <= order / expected_order <= 1.5
    if ns.size >= 4:
        previous, previous_order = from_three(ns[-4:-1], vs[-4:-1])
        if math.isfinite(previous_order):
            error = abs(value - previous)
            asymptotic = asymptotic and abs(order - previous_order) <= 0.25 * order
        else:
            asymptotic = False
            error = max(error, float(np.max(np.abs(np.diff(vs[-4:])))))
    return Extrapolation(value, order, float(error), bool(asymptotic))


@dataclass(frozen=True, eq=False)
class ConvergenceRow:
    """One N of a convergence study.

    Attributes
    ----------
    n_segments : int
    eigenvalues : ndarray, shape (n_modes,)
        The first elastic eigenvalues ``omega^2`` [1/s^2] at the study's
        thrust (``nan`` beyond N - 1 modes, or above the critical thrust).
    free_eigenvalues : ndarray, shape (n_modes,)
        The same without thrust.
    critical_thrust : float
        [N].
    critical_kind : str
    feasible : tuple of str
        The pairs that satisfy Eq. 30/31, as ``"input,output"`` (``"-f3,alpha3"``).
    chain : EquivalentChain or None
        The chain of the study's pair (``None`` if infeasible or unstable).
    settling_time : float
        WBC 2 % settling time [s] of the pair's sensor (``nan`` without chain).
    settling_time_all : float
        The slowest settling time over all segment attitudes [s].
    """

    n_segments: int
    eigenvalues: FloatArray
    free_eigenvalues: FloatArray
    critical_thrust: float
    critical_kind: str
    feasible: tuple[str, ...]
    chain: EquivalentChain | None
    settling_time: float
    settling_time_all: float

    def __post_init__(self) -> None:
        freeze(self, arrays=("eigenvalues", "free_eigenvalues"), names=("feasible",))


@dataclass(frozen=True, eq=False)
class ConvergenceStudy(Tables):
    """The same rocket at several N, extrapolated to the continuum and compared with a beam.

    Made by :func:`convergence`.

    Attributes
    ----------
    rows : tuple of ConvergenceRow
        One per N, ascending.
    extrapolated : mapping of str to Extrapolation
        ``"lambda1"`` ... (at the thrust), ``"free_lambda1"`` ... (no
        thrust), ``"critical_thrust"``, ``"settling_time"``.
    reference : ContinuumBeam or None
        The finite-element beam (independent of the chains).
    published : mapping of str to float
        The published values for a uniform beam (empty otherwise):
        ``"free_lambda1"`` ... from the free-free roots ``(beta L)^2`` and
        ``"critical_thrust"`` from Beal's ``P L^2 / EI = 109.69``.
    length, total_mass, EI, thrust : float or None
        The vehicle (``total_mass`` and ``EI`` are ``None`` for distributions).
    pair : tuple of str
        The actuator/sensor pair of the chains.

    See Also
    --------
    convergence, segrocket.beam_parameters, segrocket.continuum_beam

    Examples
    --------
    >>> from segrocket import convergence
    >>> study = convergence(length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6,
    ...                     segments=[8, 16, 32], settling=False)
    >>> [row.critical_kind for row in study.rows]
    ['flutter', 'flutter', 'flutter']
    >>> round(study.extrapolated["critical_thrust"].value * 30.0**2 / 6e8, 1)  # Beal: 109.69
    109.7
    """

    rows: tuple[ConvergenceRow, ...]
    extrapolated: Mapping[str, Extrapolation]
    reference: ContinuumBeam | None
    published: Mapping[str, float]
    length: float
    total_mass: float | None
    EI: float | None
    thrust: float
    pair: tuple[str, str]

    def __post_init__(self) -> None:
        freeze(self, names=("rows", "pair"), mappings=("extrapolated", "published"))

    @property
    def segments(self) -> tuple[int, ...]:
        """The N of the rows."""
        return tuple(r.n_segments for r in self.rows)

    def _scale(self) -> tuple[float, float] | None:
        """``(L^4 mu / EI, L^2 / EI)`` for a uniform beam, else ``None``."""
        if self.total_mass is None or self.EI is None:
            return None
        L = self.length
        return L**3 * self.total_mass / self.EI, L**2 / self.EI

    def rows_table(self, markdown: bool = False) -> list[list[str]]:
        """The convergence table as rows of cells (see :meth:`table`)."""
        scale = self._scale()
        k = self.rows[0].eigenvalues.size

        def beta(lam: float) -> str:  # (beta L)^2 = L^2 sqrt(lambda mu / EI)
            return f"{math.sqrt(lam * scale[0]):.5f}" if scale and lam > 0 else "-"

        def load(t: float) -> str:
            return f"{t:.6g}" + (f" ({t * scale[1]:.4f})" if scale else "")

        head = ["N", *(f"lambda{i + 1}(T)" for i in range(k)),
                *(f"(b{i + 1}L)^2 at T=0" for i in range(k) if scale),
                "T_cr [N] (T L^2/EI)" if scale else "T_cr [N]", "kind", "feasible pairs",
                f"settling ({self.pair[0]}, {self.pair[1]}) [s]"]
        out = [head]
        for r in self.rows:
            out.append([str(r.n_segments), *(_number(x) for x in r.eigenvalues),
                        *(beta(x) for x in r.free_eigenvalues if scale),
                        load(r.critical_thrust), r.critical_kind,
                        " ".join(f"({p})" for p in r.feasible) if markdown or
                        len(r.feasible) < 5 else f"{len(r.feasible)} pairs",
                        f"{r.settling_time:.4f}" if np.isfinite(r.settling_time) else "-"])
        ex = self.extrapolated
        out.append(["extrapolated", *(f"{ex[f'lambda{i + 1}'].value:.6g}" for i in range(k)),
                    *(beta(ex[f"free_lambda{i + 1}"].value) for i in range(k) if scale),
                    load(ex["critical_thrust"].value), "", "",
                    f"{ex['settling_time'].value:.4f}" if np.isfinite(
                        ex["settling_time"].value) else "-"])
        out.append(["observed order", *(_order(ex[f"lambda{i + 1}"]) for i in range(k)),
                    *(_order(ex[f"free_lambda{i + 1}"]) for i in range(k) if scale),
                    _order(ex["critical_thrust"]), "", "", _order(ex["settling_time"])])
        if self.reference is not None:
            ref = self.reference
            out.append(["finite elements", *(f"{x:.6g}" for x in ref.eigenvalues),
                        *(beta(x) for x in ref.free_eigenvalues if scale),
                        load(ref.critical_thrust), ref.critical_kind, "", ""])
        if self.published:
            pub = self.published
            out.append(["published", *("" for _ in range(k)),
                        *(beta(pub[f"free_lambda{i + 1}"]) for i in range(k)),
                        load(pub["critical_thrust"]), "flutter", "", ""])
        return out

    def table(self, markdown: bool = False) -> str:
        """The convergence table: one row per N, then the extrapolated values, the observed
        orders, the finite-element beam and the published values (text or Markdown)."""
        rows = self.rows_table(markdown)
        if not markdown:
            return text_table(rows, "r" * len(rows[0]))
        lines = ["| " + " | ".join(rows[0]) + " |", "|" + "---:|" * len(rows[0])]
        lines += ["| " + " | ".join(r) + " |" for r in rows[1:]]
        return "\n".join(lines)

    def comparison(self) -> list[dict[str, Any]]:
        """Extrapolated chain values against the finite-element beam and the literature:
        ``[{"quantity", "extrapolated", "order", "error", "asymptotic", "finite_elements",
        "published", "rel_diff_fe", "rel_diff_published"}, ...]``."""
        out = []
        k = self.rows[0].eigenvalues.size
        names = [f"lambda{i + 1}" for i in range(k)] + [f"free_lambda{i + 1}" for i in range(k)]
        ref = self.reference
        for name in [*names, "critical_thrust"]:
            ex = self.extrapolated[name]
            fe = math.nan
            if ref is not None:
                if name == "critical_thrust":
                    fe = ref.critical_thrust
                elif name.startswith("free_"):
                    fe = float(ref.free_eigenvalues[int(name[11:]) - 1])
                else:
                    fe = float(ref.eigenvalues[int(name[6:]) - 1])
            pub = self.published.get(name, math.nan)
            out.append({"quantity": name, "extrapolated": ex.value, "order": ex.order,
                        "error": ex.error, "asymptotic": ex.asymptotic,
                        "finite_elements": fe, "published": pub,
                        "rel_diff_fe": abs(ex.value - fe) / abs(fe),
                        "rel_diff_published": abs(ex.value - pub) / abs(pub)})
        return out

    def to_pandas(self) -> Any:
        """One row per N: the eigenvalues at the thrust (``lambda1, ...``) and without
        (``free_lambda1, ...``) [1/s^2], ``critical_thrust`` [N], ``critical_kind``, the
        ``feasible`` pairs (joined by ``;``) and the settling times [s].

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            If pandas is not installed (``pip install 'segrocket[tables]'``).

        Examples
        --------
        >>> import segrocket
        >>> study = segrocket.convergence(length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6,
        ...                               segments=[4, 8, 16], settling=False, reference=False)
        >>> study.to_pandas()["n_segments"].tolist()
        [4, 8, 16]
        """
        from .._io import convergence_frame
        return convergence_frame(self)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (``nan`` as ``None``)."""
        def clean(x: Any) -> Any:
            if isinstance(x, float):
                return x if math.isfinite(x) else None
            if isinstance(x, (list, tuple)):
                return [clean(v) for v in x]
            if isinstance(x, dict):
                return {k: clean(v) for k, v in x.items()}
            return x
        rows = [{"n_segments": r.n_segments, "eigenvalues": r.eigenvalues.tolist(),
                 "free_eigenvalues": r.free_eigenvalues.tolist(),
                 "critical_thrust": r.critical_thrust, "critical_kind": r.critical_kind,
                 "feasible": list(r.feasible),
                 "chain": None if r.chain is None else {
                     "masses": r.chain.masses.tolist(), "springs": r.chain.springs.tolist(),
                     "sign": r.chain.sign},
                 "settling_time": r.settling_time, "settling_time_all": r.settling_time_all}
                for r in self.rows]
        data = {"length": self.length, "mass": self.total_mass, "EI": self.EI,
                "thrust": self.thrust, "pair": list(self.pair), "rows": rows,
                "extrapolated": {k: {"value": e.value, "order": e.order, "error": e.error,
                                     "asymptotic": e.asymptotic}
                                 for k, e in self.extrapolated.items()},
                "comparison": self.comparison()}
        out: dict[str, Any] = clean(data)
        return out

    def __repr__(self) -> str:
        return f"ConvergenceStudy(N = {list(self.segments)})\n{self.table()}"

    def _repr_html_(self) -> str:
        return html_table(self.rows_table(), f"Convergence study, N = {list(self.segments)}")


def _number(x: float) -> str:
    return f"{x:.6g}" if np.isfinite(x) else "-"


def _order(e: Extrapolation) -> str:
    """The observed order; ``"-"`` without one, a ``?`` where the sequence does not look
    asymptotic."""
    if not np.isfinite(e.order):
        return "-"
    return f"{e.order:.2f}" + ("" if e.asymptotic else "?")


def _pad(values: Any, k: int) -> FloatArray:
    out = np.full(k, np.nan)
    v = np.asarray(values, dtype=float)[:k]
    out[:v.size] = v
    return out


def _row(n: int, params: Mapping[str, Any], thrust: float, k: int, pair: tuple[str, str],
         settling: bool) -> ConvergenceRow:
    parts = linear_parts(n, params)
    pencil = deflated_pencil(parts)
    critical = search_critical(pencil, n)
    free = _pad(pencil.eigenvalues(0.0).real, k)
    stable = thrust < critical.thrust
    at = _pad(pencil.eigenvalues(thrust).real, k) if stable else np.full(k, np.nan)
    feasible: tuple[str, ...] = ()
    chain, settle, settle_all = None, math.nan, math.nan
    if stable:
        rocket = rocket_matrices(n, params)
        try:
            modal = modal_form(rocket)
        except SpectrumError:
            modal = None
        if modal is not None:
            feasible = tuple(f"{p.signed_input},{p.output}" for p in screen(modal).feasible)
            try:
                chain = rocket_chain(rocket, *pair, modal=modal)
            except SignConditionError:
                chain = None
        if chain is not None and settling:
            settle, settle_all = _settling(rocket, chain)
    return ConvergenceRow(n, at, free, critical.thrust, critical.kind, feasible, chain,
                          settle, settle_all)


def _settling(rocket: NumericRocket, chain: EquivalentChain) -> tuple[float, float]:
    resp = step_response(close_loop(rocket_plant(rocket, chain), wbc(chain)))
    times = [v for name, v in resp.settling_time.items() if name.startswith("alpha")]
    return float(resp.settling_time[resp.sensor]), float(max(times))


def convergence(*, length: float, mass: Distribution, EI: Distribution, thrust: float,
                segments: Sequence[int] = (2, 4, 8, 16, 32, 64), n_modes: int = 3,
                pair: tuple[str, str] = ("delta", "alpha1"), settling: bool = True,
                reference: bool = True, progress: ProgressArg = None) -> ConvergenceStudy:
    """Split one vehicle into each N of ``segments`` and extrapolate to the continuum.

    Per N: the segment parameters (:func:`segrocket.beam_parameters`, slender-rod
    inertia), the model (:func:`segrocket.rocket_matrices`), its first
    eigenvalues with and without the thrust, its critical thrust and kind
    (:func:`segrocket.critical_thrust`), the feasible actuator/sensor pairs
    (Eq. 30/31), the equivalent chain of ``pair`` and the WBC step response's
    settling time. Then Richardson extrapolation of each quantity with its
    observed order, and the comparison with an independent finite-element
    beam (:func:`segrocket.continuum_beam`) and, for a uniform rocket, with
    the published free-free beam values.

    Parameters
    ----------
    length : float
        Length L [m].
    mass : float or callable
        Total mass [kg] (uniform), or the mass per unit length ``mu(s)``
        [kg/m] as a function of the heights s [m] (a numpy array).
    EI : float or callable
        Bending stiffness [N m^2], a number or a function of s.
    thrust : float
        Thrust T >= 0 [N] of the eigenvalues, chains and step responses.
    segments : sequence of int, default (2, 4, 8, 16, 32, 64)
        The N (at least three, each >= 2), in ascending order.
    n_modes : int, default 3
        Elastic eigenvalues per N.
    pair : tuple of str, default ("delta", "alpha1")
        The actuator and sensor of the chains (an input may carry a ``-``).
    settling : bool, default True
        Simulate the WBC step responses (a few seconds at N = 64).
    reference : bool, default True
        Compute the finite-element beam.
    progress : bool or callable, optional
        ``True``: a progress bar on a terminal (needs tqdm). A callable is
        called with a message per N (and for the beam). The messages are also
        logged (logger ``"segrocket"``, level INFO).

    Returns
    -------
    ConvergenceStudy

    Raises
    ------
    SegmentCountError
        If an N is not an integer >= 2, or fewer than three are given, or
        they are not ascending.
    ParameterError
        Bad vehicle data (as for :func:`segrocket.beam_parameters`).
    NameLookupError
        Unknown pair names.
    ArgumentTypeError
        If ``progress`` is neither a bool nor a callable.

    See Also
    --------
    segrocket.beam_parameters, segrocket.critical_thrust, segrocket.continuum_beam

    References
    ----------
    L. F. Richardson, "The deferred approach to the limit", Phil. Trans. R.
    Soc. A 226 (1927) 299-361; T. R. Beal, AIAA J. 3 (1965) 486-494;
    R. D. Blevins, "Formulas for Natural Frequency and Mode Shape" (1979).

    Examples
    --------
    >>> from segrocket import convergence
    >>> study = convergence(length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6,
    ...                     segments=[3, 6, 12], reference=False)
    >>> [round(row.settling_time, 2) for row in study.rows]  # (delta, alpha1)
    [2.56, 1.88, 1.83]
    """
    ns = [check_segments(n) for n in segments]
    if len(ns) < 3 or any(n < 2 for n in ns) or ns != sorted(set(ns)):
        raise SegmentCountError(f"segments must hold at least three distinct N >= 2 in "
                                f"ascending order, got {list(segments)!r}")
    n_modes = integer("n_modes", n_modes, low=1, error=ParameterError)
    settling = check_bool("settling", settling)
    reference = check_bool("reference", reference)
    L = positive_number("length", length, error=ParameterError, unit="m")
    T = positive_number("thrust", thrust, error=ParameterError, allow_zero=True, unit="N")
    k = int(n_modes)
    pair = (str(pair[0]), str(pair[1]))
    rows = []
    beam: ContinuumBeam | None = None
    with track(progress, "convergence", len(ns) + reference, unit="model") as bar:
        for n in ns:
            bar.step(f"N = {n}: eigenvalues, critical thrust, chain"
                     f"{', WBC step response' if settling else ''}")
            params = beam_parameters(n, length=L, mass=mass, EI=EI, thrust=T)
            rows.append(_row(n, params, T, k, pair, settling))
        if reference:
            bar.step("finite-element beam")
            beam = continuum_beam(length=L, mass=mass, EI=EI, thrust=T, n_modes=k)
    extrapolated = {}
    # the orders of derivation/MODEL.md: eigenvalues 1/N^4, the critical thrust 1/N^2
    for i in range(k):
        extrapolated[f"lambda{i + 1}"] = richardson(ns, [r.eigenvalues[i] for r in rows],
                                                    expected_order=4.0)
    for i in range(k):
        extrapolated[f"free_lambda{i + 1}"] = richardson(
            ns, [r.free_eigenvalues[i] for r in rows], expected_order=4.0)
    extrapolated["critical_thrust"] = richardson(ns, [r.critical_thrust for r in rows],
                                                 expected_order=2.0)
    extrapolated["settling_time"] = richardson(ns, [r.settling_time for r in rows])
    uniform = not callable(mass) and not callable(EI)
    published: dict[str, float] = {}
    total = positive_number("mass", mass, error=ParameterError) if uniform else None
    stiffness = positive_number("EI", EI, error=ParameterError) if uniform else None
    if total is not None and stiffness is not None:
        for i in range(min(k, len(FREE_FREE_BETA_L))):  # omega^2 = (beta L)^4 EI / (mu L^4)
            published[f"free_lambda{i + 1}"] = FREE_FREE_BETA_L[i] ** 4 * stiffness / (
                total / L * L**4)
        published["critical_thrust"] = BEAL_FLUTTER * stiffness / L**2
    return ConvergenceStudy(tuple(rows), extrapolated, beam, published, L, total, stiffness,
                            T, pair)
