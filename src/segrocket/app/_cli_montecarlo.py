"""The ``segrocket montecarlo`` command: a dispersion campaign described by a TOML or JSON
file (:func:`segrocket.monte_carlo`), its summary, requirements and worst cases.

The campaign file (every key optional but ``n``; TOML shown, JSON has the same structure)::

    n = 1000                      # samples
    seed = 0
    backend = "processes"         # "none" (this process) or "processes" (every core)
    chunk = 100                   # samples per task (default: about 8 tasks per worker)
    path = "campaign.npz"         # written as it goes; resumed when it exists
    input = "delta"               # the pair of the loop metrics
    output = "alpha1"
    design = "nominal"            # or "sample" (each vehicle designs its own controller)
    metrics = ["feasible_pairs", "settling_time", "delay_margin"]

    [model]                       # the paper's rocket, Table 1 values unless given
    segments = 3
    params = {T = 2.3e6}

    [dispersions]                 # parameter -> distribution (Distribution.to_dict)
    k = {kind = "Uniform", rel = 0.1}
    T = {kind = "Normal", rel = 0.02}
    sensor_delay = {kind = "Uniform", low = 0.0, high = 0.005}

    [requirements]                # metric -> bound(s): the fraction meeting them
    settling_time = {below = 6.0}
    delay_margin = {above = 0.002}
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

__all__ = ["add_montecarlo_parser", "load_campaign", "CAMPAIGN_KEYS"]

#: The keys of a campaign file and their meaning (``segrocket montecarlo --help``).
CAMPAIGN_KEYS = {
    "n": "number of samples (required)",
    "seed": "seed of the campaign's SeedSequence (default 0)",
    "backend": '"none" (this process, default) or "processes" (a pool on every core)',
    "chunk": "samples per task (default: about 8 tasks per worker, at most 500)",
    "path": "campaign file (.npz) written as it goes, resumed when it exists",
    "input": "actuator of the loop metrics (default delta)",
    "output": "sensor of the loop metrics (default alpha1)",
    "design": '"nominal" (default) or "sample"',
    "metrics": "list of metric names (default feasible_pairs, settling_time, delay_margin)",
    "model": "table: segments (N, default 3), params (Table 1 values unless given)",
    "dispersions": 'table: parameter -> {kind = "Uniform" | "Normal" | "LogNormal" | '
                   '"Fixed", and its fields}',
    "requirements": "table: metric -> {below = x, above = y, confidence = 0.9}",
}

EXAMPLE = ("campaign file keys:\n"
           + "\n".join(f"  {k:<13}{v}" for k, v in CAMPAIGN_KEYS.items())
           + "\nsee docs/guide/monte-carlo.md for a complete file.\n"
           "JSON: outcomes, per-metric summary (range, 5/50/95 % quantiles), the requirements'\n"
           "fractions with Clopper-Pearson bounds, and the worst samples with their seeds.\n"
           "example:\n"
           "  segrocket montecarlo campaign.toml\n"
           "  segrocket montecarlo campaign.json --n 200 --backend none --json\n"
           "  segrocket montecarlo campaign.toml --npz run.npz   (resumes run.npz)")

MAX_CAMPAIGN_BYTES = 2**20
_MODEL_KEYS = ("segments", "params")
_REQUIREMENT_KEYS = ("below", "above", "confidence")
#: Metrics whose large values are the bad ones (the others: small ones, e.g. margins).
_LARGE_IS_BAD = ("settling_time", "overshoot", "peak_actuator")


def _read(path: str) -> dict[str, Any]:
    """The campaign file as a mapping: TOML (``.toml``) or JSON (anything else)."""
    from ._cli import CLIError, read_text
    text = read_text(path, "campaign", MAX_CAMPAIGN_BYTES)
    if Path(path).suffix.lower() == ".toml":
        import tomllib
        try:
            data: Any = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise CLIError(f"campaign file {path!r} is not valid TOML: {exc}") from None
    else:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise CLIError(f"campaign file {path!r} is not valid JSON: {exc.msg} (line "
                           f"{exc.lineno}, column {exc.colno})") from None
        except (RecursionError, ValueError) as exc:
            raise CLIError(f"campaign file {path!r} is not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise CLIError(f"campaign file {path!r} must hold a table (TOML) or an object (JSON) "
                       f"of the keys {', '.join(CAMPAIGN_KEYS)}; got {type(data).__name__}")
    return data


def _table(data: Mapping[str, Any], key: str, allowed: tuple[str, ...] | None = None
           ) -> dict[str, Any]:
    from ._cli import CLIError
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise CLIError(f"campaign key {key!r} must be a table (an object), got "
                       f"{type(value).__name__}")
    if allowed is not None:
        unknown = sorted(set(value) - set(allowed))
        if unknown:
            raise CLIError(f"campaign key {key!r}: unknown key(s) {', '.join(unknown)}; "
                           f"known: {', '.join(allowed)}")
    return value


def _distribution(name: str, spec: object) -> Any:
    """A distribution from its :meth:`Distribution.to_dict` form."""
    from .. import Fixed, LogNormal, Normal, Uniform
    from ._cli import CLIError
    kinds = {"Uniform": Uniform, "Normal": Normal, "LogNormal": LogNormal, "Fixed": Fixed}
    if not isinstance(spec, dict) or spec.get("kind") not in kinds:
        raise CLIError(f"dispersions.{name} must be a table with kind = one of "
                       f"{', '.join(kinds)} and its fields, such as "
                       f'{{kind = "Uniform", rel = 0.1}}; got {spec!r}')
    cls = kinds[spec["kind"]]
    fields = {k: v for k, v in spec.items() if k != "kind" and v is not None}
    allowed = [p for p in inspect.signature(cls).parameters if p != "self"]
    unknown = sorted(set(fields) - set(allowed))
    if unknown:
        raise CLIError(f"dispersions.{name}: {spec['kind']} has no field(s) "
                       f"{', '.join(unknown)}; its fields: {', '.join(allowed)}")
    return cls(**fields)


def load_campaign(path: str) -> dict[str, Any]:
    """The checked keyword arguments of :func:`segrocket.monte_carlo` described by a
    campaign file (``model`` as ``(segments, params)``), and its ``requirements``.

    Parameters
    ----------
    path : str
        A ``.toml`` file, or a JSON file (any other suffix).

    Returns
    -------
    dict
        ``n``, ``model`` (``(N, params)``), ``dispersions`` (distributions), ``metrics``,
        ``seed``, ``backend``, ``chunk``, ``path``, ``input``, ``output``, ``design`` and
        ``requirements`` (metric -> bounds).

    Raises
    ------
    CLIError
        The file cannot be read or parsed, an unknown key, a value of the wrong type.
    ParameterError
        Distribution numbers that do not make a distribution.

    Examples
    --------
    >>> import json, os, tempfile
    >>> from segrocket.app._cli_montecarlo import load_campaign
    >>> path = os.path.join(tempfile.mkdtemp(), "c.json")
    >>> with open(path, "w") as fh:
    ...     json.dump({"n": 10, "dispersions": {"k": {"kind": "Uniform", "rel": 0.1}}}, fh)
    >>> c = load_campaign(path)
    >>> c["n"], c["model"], c["dispersions"]["k"]
    (10, (3, {}), Uniform(rel=0.1))
    """
    from ._cli import CLIError
    data = _read(path)
    unknown = sorted(set(data) - set(CAMPAIGN_KEYS))
    if unknown:
        raise CLIError(f"campaign file {path!r}: unknown key(s) {', '.join(unknown)}; known: "
                       f"{', '.join(CAMPAIGN_KEYS)}")
    if "n" not in data:
        raise CLIError(f"campaign file {path!r} must give n, the number of samples")

    def typed(key: str, kind: type | tuple[type, ...], default: Any) -> Any:
        value = data.get(key, default)
        if value is not default and (not isinstance(value, kind) or isinstance(value, bool)):
            names = kind.__name__ if isinstance(kind, type) else " or ".join(
                k.__name__ for k in kind)
            raise CLIError(f"campaign key {key!r} must be {names}, got {value!r}")
        return value

    model = _table(data, "model", _MODEL_KEYS)
    segments = model.get("segments", 3)
    if not isinstance(segments, int) or isinstance(segments, bool):
        raise CLIError(f"model.segments must be an integer, got {segments!r}")
    params = model.get("params", {})
    if not isinstance(params, dict):
        raise CLIError(f"model.params must be a table of parameters such as {{T = 2.3e6}}, "
                       f"got {params!r}")
    metrics = data.get("metrics", ["feasible_pairs", "settling_time", "delay_margin"])
    if not isinstance(metrics, list) or not all(isinstance(m, str) for m in metrics):
        raise CLIError(f"campaign key 'metrics' must be a list of metric names, got {metrics!r}")
    requirements = _table(data, "requirements")
    for metric, bound in requirements.items():
        if metric not in metrics:
            raise CLIError(f"requirements.{metric}: not one of the metrics "
                           f"{', '.join(metrics)}")
        if not isinstance(bound, dict) or not bound or set(bound) - set(_REQUIREMENT_KEYS) \
                or not ({"below", "above"} & set(bound)):
            raise CLIError(f"requirements.{metric} must be a table with below and/or above "
                           f"(and optionally confidence), got {bound!r}")
    backend = typed("backend", str, "none")
    if backend not in ("none", "processes"):
        raise CLIError(f"campaign key 'backend' must be 'none' or 'processes', got {backend!r}")
    return {"n": typed("n", int, None), "model": (segments, params),
            "dispersions": {name: _distribution(name, spec) for name, spec
                            in _table(data, "dispersions").items()},
            "metrics": metrics, "seed": typed("seed", int, 0), "backend": backend,
            "chunk": typed("chunk", int, None), "path": typed("path", str, None),
            "input": typed("input", str, "delta"), "output": typed("output", str, "alpha1"),
            "design": typed("design", str, "nominal"), "requirements": requirements}


def _summary(result: Any) -> dict[str, Any]:
    """Per scalar metric: finite count, min, 5 / 50 / 95 % quantiles, max, nominal."""
    import numpy as np
    out: dict[str, Any] = {}
    for name, values in result.metrics.items():
        if values.ndim != 1:
            continue
        v = values[result.done]
        finite = v[np.isfinite(v)]
        stats = ([float(x) for x in (finite.min(), *np.quantile(finite, [0.05, 0.5, 0.95]),
                                     finite.max())] if finite.size else [None] * 5)
        nominal = float(result.nominal[name][0]) if name in result.nominal else math.nan
        out[name] = {"finite": int(finite.size), "min": stats[0], "q05": stats[1],
                     "median": stats[2], "q95": stats[3], "max": stats[4],
                     "nominal": nominal if math.isfinite(nominal) else None}
    return out


def _cmd_montecarlo(args: argparse.Namespace) -> int:
    from ..app._monte_carlo import monte_carlo
    from ..model._matrices import rocket_matrices
    from ._cli import CLIError, _bars, _json_safe, _output_file, _print_json, _progress
    if args.worst < 1:
        raise CLIError(f"--worst must be at least 1, got {args.worst}")
    campaign = load_campaign(args.campaign)
    if args.n is not None:
        campaign["n"] = args.n
    if args.backend is not None:
        campaign["backend"] = args.backend
    if args.npz is not None:
        campaign["path"] = args.npz
    if campaign["path"] is not None:
        if not campaign["path"].endswith(".npz"):
            raise CLIError(f"the campaign file must end in .npz, got {campaign['path']!r}")
        _output_file(campaign["path"], "--npz" if args.npz else "path")
    report = _progress(args)
    segments, params = campaign["model"]
    rocket = rocket_matrices(segments, params)
    report(f"flying {campaign['n']} dispersed {segments}-segment rockets "
           f"({campaign['backend']}; pair ({campaign['input']}, {campaign['output']}))")
    result = monte_carlo(rocket, campaign["dispersions"], campaign["n"],
                         metrics=campaign["metrics"], seed=campaign["seed"],
                         backend=None if campaign["backend"] == "none" else "processes",
                         chunk=campaign["chunk"], path=campaign["path"],
                         input=campaign["input"], output=campaign["output"],
                         design=campaign["design"], progress=_bars(args))
    fractions = {}
    for metric, bound in campaign["requirements"].items():
        fractions[metric] = {**bound, **result.fraction(
            metric, below=bound.get("below"), above=bound.get("above"),
            confidence=bound.get("confidence", 0.9))}
    scalar = [m for m in result.metrics if result.metrics[m].ndim == 1]
    worst = {m: result.worst(m, args.worst, largest=m in _LARGE_IS_BAD) for m in scalar}
    if campaign["path"] is not None:
        report(f"wrote the campaign to {campaign['path']}")
    if args.json:
        _print_json(_json_safe({"n": result.n, "seed": result.seed, "input": result.input,
                                "output": result.output, "outcomes": result.outcomes(),
                                "dispersions": dict(result.dispersions),
                                "summary": _summary(result), "requirements": fractions,
                                "worst": worst, "path": campaign["path"]}))
        return 0
    print(repr(result))
    for metric, f in fractions.items():
        bounds = " and ".join(f"{'<=' if k == 'below' else '>='} {f[k]:g}"
                              for k in ("below", "above") if k in f)
        print(f"{metric} {bounds}: {f['k']}/{f['n']} samples, p >= {f['lower']:.4f} at "
              f"{100 * f.get('confidence', 0.9):g} % confidence")
    for metric, rows in worst.items():
        cases = ", ".join(f"#{w['index']} ({w['value']:.4g}, {w['status']})" for w in rows)
        print(f"worst {metric}: {cases}")
    return 0


def add_montecarlo_parser(command: Callable[[str, str], argparse.ArgumentParser]) -> None:
    """Add ``segrocket montecarlo`` to the sub-commands."""
    p = command("montecarlo", "a Monte-Carlo dispersion campaign from a TOML or JSON file")
    p.epilog = EXAMPLE
    p.add_argument("campaign", metavar="CAMPAIGN.toml|.json",
                   help="the campaign file (keys below)")
    p.add_argument("--n", type=int, help="samples (overrides the file's n)")
    p.add_argument("--backend", choices=("none", "processes"),
                   help="where the samples run (overrides the file's backend)")
    p.add_argument("--npz", metavar="FILE.npz",
                   help="campaign file written as it goes and resumed when it exists "
                        "(overrides the file's path)")
    p.add_argument("--worst", type=int, default=3,
                   help="worst samples listed per metric (default 3)")
    p.set_defaults(func=_cmd_montecarlo)
