"""Validation of the linear WBC design on the nonlinear rocket: where it holds, where it breaks.

For each pair and step size the controller designed on the linear model (the paper's
tuning) is closed around (a) the same linear plant, integrated with the same ODE solver
and tolerances, and (b) the nonlinear rocket of :func:`segrocket.derive_nonlinear`, with
and without actuator limits. The deviation is ``max_t max_i |alpha_i^NL - alpha_i^L| / r``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._display import html_table, text_table
from .._io import Tables
from .._progress import ProgressArg, track
from .._validation import as_finite_vector, check_type
from ..core._rocket_chain import rocket_chain
from ..model._engine import NonlinearMultibody
from ..model._nonlinear import NonlinearNumericRocket
from ..model._numeric import NumericRocket
from ..wavecontrol._controller import wbc
from ..wavecontrol._nonlinear_loop import nonlinear_step_response
from ..wavecontrol._step import StepResponse

__all__ = ["NonlinearStudy", "nonlinear_study", "equal_authority_limits", "PAPER_PAIRS"]

#: The three feasible pairs of the paper (Section 4).
PAPER_PAIRS = (("delta", "alpha1"), ("-f2", "alpha2"), ("-f3", "alpha3"))


def equal_authority_limits(model: NumericRocket, gimbal: float = 0.1) -> dict[str, float]:
    """Actuator limits of equal control moment: ``delta`` at ``gimbal`` [rad], and each
    thruster ``f_i`` at the force whose moment about the mass centre equals the gimbal's.

    The moment of a force on the stack about the mass centre is the first-order torque
    on the rigid rotation, i.e. the ``theta`` row of ``B`` (a column's first entry) — for
    the gimbal ``T w_sum delta`` (``w_sum`` the height of the mass centre), for thruster
    ``f_i`` its lever ``|z_i - z_cm|``. Thrusters at the mass centre's height get no limit
    (they have no rigid-body authority).

    Parameters
    ----------
    model : NumericRocket
    gimbal : float, default 0.1
        Gimbal limit [rad].

    Returns
    -------
    dict of str to float
        ``{"delta": gimbal, "f1": ..., ...}`` [rad, N].

    Raises
    ------
    ArgumentTypeError
        If ``model`` is not a NumericRocket.

    See Also
    --------
    nonlinear_study, segrocket.simulate

    Examples
    --------
    >>> from segrocket import derive
    >>> from segrocket import equal_authority_limits
    >>> limits = equal_authority_limits(derive(3).numeric())
    >>> round(limits["f3"]), round(limits["f2"])  # levers 15 m and 5 m, T = 2.3e6 N
    (229617, 688851)
    """
    check_type("model", model, NumericRocket)
    torque = abs(model.B[0, 0]) * np.sin(gimbal)  # rigid-body moment of the gimbal at the limit
    limits = {"delta": float(gimbal)}
    for j, name in enumerate(model.inputs[1:], start=1):
        lever = abs(model.B[0, j])
        if lever > 1e-12 * abs(model.B[0, 1:]).max():
            limits[name] = float(torque / lever)
    return limits


@dataclass(frozen=True, eq=False)
class NonlinearStudy(Tables):
    """Rows of the validation study (one per pair, step and limit setting).

    Attributes
    ----------
    rows : tuple of dict
        ``pair``, ``step`` [rad], ``limited`` (bool), ``settling`` (2 % settling time of
        the slowest segment attitude, relative to the step [s]), ``overshoot`` [%],
        ``peak_input`` (peak ``|physical input|``: rad or N), ``deviation`` (from the linear
        response, normalised by the step), ``final_error`` (``|final - r| / r`` of the slowest
        attitude), ``at_rest``.
    limits : mapping of str to float
        The actuator limits used for the limited rows.
    responses : mapping
        ``(pair, step, limited) -> StepResponse`` of the nonlinear plant.

    Examples
    --------
    >>> from segrocket import derive, derive_nonlinear
    >>> from segrocket import nonlinear_study
    >>> study = nonlinear_study(derive(3).numeric(), derive_nonlinear(3).numeric(),
    ...                         pairs=[("-f3", "alpha3")], steps=[0.01], t_end=10.0)
    >>> row = study.rows[0]
    >>> row["pair"], row["limited"], bool(row["deviation"] < 1e-4)
    ('(-f3, alpha3)', False, True)
    """

    rows: tuple[dict[str, Any], ...]
    limits: Mapping[str, float]
    responses: Mapping[tuple[str, float, bool], StepResponse]

    def _table_rows(self) -> list[list[str]]:
        rows = [["pair", "step [rad]", "limits", "settling [s]", "overshoot [%]",
                 "peak input", "deviation / r", "final error / r"]]
        for row in self.rows:
            rows.append([row["pair"], f"{row['step']:g}", "yes" if row["limited"] else "no",
                         f"{row['settling']:.2f}", f"{row['overshoot']:.1f}",
                         f"{row['peak_input']:.3g}", f"{row['deviation']:.2e}",
                         f"{row['final_error']:.2e}"])
        return rows

    def to_pandas(self) -> Any:
        """One row per run, the columns of :attr:`rows`.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            If pandas is not installed (``pip install 'segrocket[tables]'``).

        Examples
        --------
        >>> from segrocket import derive, derive_nonlinear, nonlinear_study
        >>> study = nonlinear_study(derive(3).numeric(), derive_nonlinear(3).numeric(),
        ...                         pairs=[("-f3", "alpha3")], steps=[0.01], t_end=10.0)
        >>> list(study.to_pandas().columns)[:3]
        ['pair', 'step', 'limited']
        """
        from .._io import import_pandas
        return import_pandas().DataFrame.from_records(list(self.rows))

    def table(self) -> str:
        """Aligned text table of the rows."""
        return text_table(self._table_rows(), "lrlrrrrr")

    def __repr__(self) -> str:
        return f"NonlinearStudy({len(self.rows)} runs)\n{self.table()}"

    def _repr_html_(self) -> str:
        return html_table(self._table_rows(), "WBC on the nonlinear rocket")


def nonlinear_study(model: NumericRocket, plant: NonlinearNumericRocket | NonlinearMultibody, *,
                    pairs: Sequence[tuple[str, str]] = PAPER_PAIRS,
                    steps: Sequence[float] = (0.001, 0.01, 0.1, 0.5, 1.0),
                    limits: Mapping[str, float] | None = None, t_end: float = 60.0,
                    progress: ProgressArg = None) -> NonlinearStudy:
    """Run the linear WBC design on the nonlinear plant for pairs and step sizes.

    Parameters
    ----------
    model : NumericRocket
        The linear model the controllers are designed on.
    plant : NonlinearNumericRocket or NonlinearMultibody
        The nonlinear plant (same parameters or others): ``derive_nonlinear(N).numeric()``
        or the engine's ``model.description.nonlinear()``.
    pairs : sequence of (input, output), default the paper's three
    steps : sequence of float, default 0.001, 0.01, 0.1, 0.5, 1
        Step sizes [rad].
    limits : mapping of str to float, optional
        Actuator limits of the limited runs (default :func:`equal_authority_limits`:
        ±0.1 rad gimbal, thrusters of equal control moment).
    t_end : float, default 60
        Simulated time of every run [s].
    progress : bool or callable, optional
        ``True``: a progress bar on a terminal (needs tqdm). A callable is
        called with a message per run. The messages are also logged (logger
        ``"segrocket"``, level INFO).

    Returns
    -------
    NonlinearStudy

    Raises
    ------
    SignConditionError, NameLookupError, TuningError
        As for :func:`segrocket.simulate`.
    ArgumentTypeError
        If ``progress`` is neither a bool nor a callable.

    See Also
    --------
    segrocket.simulate, equal_authority_limits

    Examples
    --------
    >>> from segrocket import derive, derive_nonlinear
    >>> from segrocket import nonlinear_study
    >>> study = nonlinear_study(derive(3).numeric(), derive_nonlinear(3).numeric(),
    ...                         pairs=[("delta", "alpha1")], steps=[0.5], t_end=20.0)
    >>> [(row["limited"], row["peak_input"] <= 0.1 + 1e-12) for row in study.rows]
    [(False, False), (True, True)]
    """
    step_values = as_finite_vector("steps", steps)
    limits = dict(equal_authority_limits(model) if limits is None else limits)
    rows: list[dict[str, Any]] = []
    responses: dict[tuple[str, float, bool], StepResponse] = {}
    with track(progress, "nonlinear study", 2 * len(pairs) * len(step_values),
               unit="run") as bar:
        for pair in pairs:
            chain = rocket_chain(model, *pair)
            controller = wbc(chain)
            label = f"({pair[0]}, {pair[1]})"
            attitudes = model.outputs
            for r in step_values:
                linear = nonlinear_step_response(model, chain, controller, None, r=float(r),
                                                 saturation=None, rate_limit=None,
                                                 actuator_lag=0.0, t_end=t_end)
                for limited in (False, True):
                    bar.step(f"{label} step {r:g} rad{' with limits' if limited else ''}")
                    resp = nonlinear_step_response(
                        model, chain, controller, plant, r=float(r),
                        saturation=limits if limited else None, rate_limit=None,
                        actuator_lag=0.0, t_end=t_end)
                    responses[(label, float(r), limited)] = resp
                    times = {a: resp.settling_time[a] for a in attitudes}
                    slowest = max(times, key=times.__getitem__)
                    physical = next(iter(resp.actuators.values()))
                    deviation = max(float(np.abs(resp.y[a] - linear.y[a]).max())
                                    for a in attitudes)
                    rows.append({"pair": label, "step": float(r), "limited": limited,
                                 "settling": resp.settling_time[slowest],
                                 "overshoot": max(resp.overshoot[a] for a in attitudes),
                                 "peak_input": float(np.abs(physical).max()),
                                 "deviation": deviation / abs(r),
                                 "final_error": abs(resp.final[slowest] - r) / abs(r),
                                 "at_rest": resp.at_rest})
    return NonlinearStudy(tuple(rows), limits, responses)

