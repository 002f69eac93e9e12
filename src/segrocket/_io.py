"""Data out and in (private): JSON-ready dictionaries, ``.npz`` files, pandas tables.

Every ``to_dict()`` of a model, chain, controller or loop is strict JSON
(``json.dumps(..., allow_nan=False)`` works): floats are written as Python
floats, which ``json`` prints with the shortest repr that reads back to the
same double, so ``from_dict(json.loads(json.dumps(d)))`` rebuilds the object
bit for bit; the non-finite floats are written as the strings ``"NaN"``,
``"Infinity"``, ``"-Infinity"``. Each dictionary carries its ``"kind"``
(checked by ``from_dict``). ``save_npz(path)`` writes the matrices with
:func:`numpy.savez`; ``to_pandas()`` needs the optional extra
``segrocket[tables]`` (pandas).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ._errors import ArgumentTypeError, DataError

__all__ = ["import_pandas", "dataset", "Tables", "encode", "decode_float", "decode_array",
           "check_kind", "field", "names", "save_npz", "TABLES", "step_frame", "frequency_frame",
           "robustness_frame", "convergence_frame"]

#: What to install when pandas is missing.
TABLES = "pip install 'segrocket[tables]'  (or: pip install pandas)"

_NONFINITE = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}


def import_pandas() -> Any:
    """The ``pandas`` module, or an ImportError that says how to install it."""
    try:
        import pandas  # type: ignore[import-untyped,unused-ignore]
    except ImportError as exc:
        raise ImportError(f"to_pandas() needs pandas: {TABLES}") from exc
    return pandas


def dataset(obj: Any) -> Any:
    """``obj.to_pandas()`` as an ``xarray.Dataset``: one variable per column over the
    frame's index (a dimension per level of a multi-index), the frame's ``attrs`` as the
    dataset's; an ImportError that says how to install xarray when it is missing."""
    try:
        import xarray  # type: ignore[import-untyped,unused-ignore]
    except ImportError as exc:
        raise ImportError("to_xarray() needs xarray: pip install 'segrocket[tables]'  "
                          "(or: pip install xarray)") from exc
    frame = obj.to_pandas()
    data = xarray.Dataset.from_dataframe(frame)
    data.attrs.update(frame.attrs)
    return data


class Tables:
    """Base of the results that have ``to_pandas()``: their :meth:`to_xarray` (private)."""

    def to_pandas(self) -> Any:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def to_xarray(self) -> Any:
        """:meth:`to_pandas` as an ``xarray.Dataset`` (its columns as variables over its
        index, its ``attrs`` as the dataset's).

        Returns
        -------
        xarray.Dataset

        Raises
        ------
        ImportError
            If pandas or xarray is not installed (``pip install 'segrocket[tables]'``).
        """
        return dataset(self)


def _float(x: float) -> float | str:
    if math.isfinite(x):
        return float(x)
    return "NaN" if math.isnan(x) else ("Infinity" if x > 0 else "-Infinity")


def encode(value: Any) -> Any:
    """``value`` as strict JSON: arrays and tuples as (nested) lists, numpy scalars as
    Python numbers, non-finite floats as strings, mappings with string keys."""
    if isinstance(value, np.ndarray):
        return encode(value.tolist())
    if isinstance(value, Mapping):
        return {str(k): encode(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [encode(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _float(float(value))
    return value


def decode_float(name: str, value: Any) -> float:
    """A float written by :func:`encode` (a number or one of the non-finite strings)."""
    if isinstance(value, str) and value in _NONFINITE:
        return _NONFINITE[value]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DataError(f"{name} must be a number, got {value!r}")
    return float(value)


def decode_array(name: str, value: Any, ndim: int) -> npt.NDArray[np.float64]:
    """A float array of ``ndim`` dimensions written by :func:`encode`."""
    def walk(v: Any, depth: int) -> Any:
        if depth == 0:
            return decode_float(name, v)
        if not isinstance(v, list):
            raise DataError(f"{name} must be a {ndim}-D nested list of numbers, got "
                            f"{type(v).__name__} at depth {ndim - depth}")
        return [walk(x, depth - 1) for x in v]
    try:
        out = np.array(walk(value, ndim), dtype=float)
    except ValueError as exc:  # ragged rows
        raise DataError(f"{name} must be a rectangular {ndim}-D list: {exc}") from exc
    if out.ndim != ndim:
        raise DataError(f"{name} must be {ndim}-D, got {out.ndim}-D")
    return out


def check_kind(data: Any, kind: str) -> Mapping[str, Any]:
    """``data`` if it is a mapping written by ``to_dict()`` of ``kind``."""
    if not isinstance(data, Mapping):
        raise ArgumentTypeError(f"from_dict needs a mapping (a parsed to_dict()), got "
                                f"{type(data).__name__}")
    if data.get("kind") != kind:
        raise DataError(f"from_dict of a {kind} needs kind = {kind!r}, got "
                        f"{data.get('kind')!r}")
    return data


def field(data: Mapping[str, Any], key: str, kind: str) -> Any:
    """``data[key]``, or a DataError naming the missing key."""
    if key not in data:
        raise DataError(f"{kind} dictionary has no {key!r} (keys: {', '.join(map(str, data))})")
    return data[key]


def names(data: Mapping[str, Any], key: str, kind: str) -> tuple[str, ...]:
    """A tuple of strings ``data[key]``."""
    value = field(data, key, kind)
    if not isinstance(value, Sequence) or isinstance(value, str) or not all(
            isinstance(v, str) for v in value):
        raise DataError(f"{kind} {key} must be a list of strings, got {value!r}")
    return tuple(value)


def save_npz(path: str | Path, arrays: Mapping[str, Any]) -> Path:
    """Write ``arrays`` to ``path`` (``.npz`` appended if missing, as numpy does); the path."""
    target = Path(path)
    if target.suffix != ".npz":
        target = target.with_name(target.name + ".npz")
    contents: dict[str, Any] = {k: np.asarray(v) for k, v in arrays.items()}
    np.savez(target, **contents)
    return target


def step_frame(resp: Any) -> Any:
    """A :class:`~segrocket.StepResponse` as a DataFrame (see ``StepResponse.to_pandas``)."""
    pd = import_pandas()
    columns = {**{k: np.asarray(v) for k, v in resp.y.items()},
               **{k: np.asarray(v) for k, v in resp.actuators.items()}}
    frame = pd.DataFrame(columns, index=pd.Index(np.asarray(resp.t), name="t"))
    frame.attrs.update({"sensor": resp.sensor, "reference": float(resp.reference),
                        "plant": resp.plant, "final": dict(resp.final),
                        "settling_time": dict(resp.settling_time),
                        "overshoot": dict(resp.overshoot)})
    return frame


def frequency_frame(fr: Any) -> Any:
    """A :class:`~segrocket.FrequencyResponse` as a DataFrame of complex columns."""
    pd = import_pandas()
    frame = pd.DataFrame({k: fr.values[i] for i, k in enumerate(fr.outputs)},
                         index=pd.Index(np.asarray(fr.omega), name="omega"))
    frame.attrs["input"] = fr.input
    return frame


def robustness_frame(study: Any) -> Any:
    """A :class:`~segrocket.RobustnessStudy` as one row per perturbation."""
    pd = import_pandas()
    rows = [("delay", d, s, f) for d, s, f in zip(study.delays, study.delay_sensor,
                                                  study.delay_far, strict=True)]
    rows += [("stiffness_error", e, s, f) for e, s, f in zip(
        study.stiffness_errors, study.stiffness_sensor, study.stiffness_far, strict=True)]
    frame = pd.DataFrame(rows, columns=["perturbation", "value",
                                        f"settling_{study.output}", f"settling_{study.far}"])
    frame.attrs.update({"input": study.input, "output": study.output, "far": study.far})
    return frame


def convergence_frame(study: Any) -> Any:
    """A :class:`~segrocket.ConvergenceStudy` as one row per N (eigenvalues as
    ``lambda1, ...`` and ``free_lambda1, ...``)."""
    pd = import_pandas()
    records = []
    for r in study.rows:
        record: dict[str, Any] = {"n_segments": r.n_segments}
        record.update({f"lambda{i + 1}": v for i, v in enumerate(r.eigenvalues)})
        record.update({f"free_lambda{i + 1}": v for i, v in enumerate(r.free_eigenvalues)})
        record.update({"critical_thrust": r.critical_thrust, "critical_kind": r.critical_kind,
                       "feasible": ";".join(r.feasible), "settling_time": r.settling_time,
                       "settling_time_all": r.settling_time_all})
        records.append(record)
    return pd.DataFrame.from_records(records)
