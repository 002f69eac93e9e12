"""``segrocket paper``: the whole pipeline on the Vega defaults, side by side with the paper."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from decimal import Decimal
from pathlib import Path
from typing import Any

from .._display import text_table
from ..core._chain import EquivalentChain
from ..core._modal import modal_form
from ..core._rocket_chain import rocket_chain
from ..core._screening import screen
from ..symbolic._derive import derive
from ..wavecontrol._simulation import simulate
from ..wavecontrol._step import StepResponse
from . import _paper_data as paper

__all__ = ["reproduce_paper", "format_report"]


def _check(name: str, ours: float, text: str, misprint: str | None = None) -> dict[str, Any]:
    printed = float(Decimal(text))
    agrees = paper.within_printed(ours, text)
    rel = abs(ours - printed) / abs(printed) if printed != 0 else abs(ours)
    entry = {"name": name, "passed": agrees if misprint is None else not agrees,
             "ours": float(ours), "paper": text, "rel_diff": float(rel)}
    if misprint:
        entry["misprint"] = misprint
    return entry


def reproduce_paper(out_dir: str | Path = "segrocket-paper", *, figures: bool = True,
                    progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the pipeline of the paper on Table 1 and compare every printed number.

    Parameters
    ----------
    out_dir : str or pathlib.Path, default "segrocket-paper"
        Folder for the figures (created when ``figures`` is true).
    figures : bool, default True
        Draw Fig. 3 and Fig. 4 as PNG files (needs matplotlib).
    progress : callable, optional
        Called with a message at each stage.

    Returns
    -------
    dict
        JSON-ready: eigenvalues, b, c, pairs,
        chains with their step metrics, every check (ours, paper, relative
        difference, passed), figure paths, misprints and ``"passed"``. The
        key ``"_responses"`` holds the :class:`StepResponse` objects
        (dropped from JSON output).

    Raises
    ------
    ImportError
        If ``figures`` is true and matplotlib is missing.

    See Also
    --------
    format_report : the text report of the result.

    Examples
    --------
    >>> from segrocket.paper import reproduce_paper
    >>> result = reproduce_paper(figures=False)
    >>> result["passed"], len(result["checks"])
    (True, 74)
    """
    import sympy as sp

    def say(message: str) -> None:
        if progress is not None:
            progress(message)
    checks: list[dict[str, Any]] = []
    say("deriving N = 3 with Kane's method")
    rocket = derive(3)
    printed = paper.eq32(*sp.symbols("m I h k T", positive=True))
    for name in "MKBC":
        diff = (getattr(rocket, name) - printed[name]).applyfunc(sp.simplify)
        checks.append({"name": f"Eq. {33 if name == 'C' else 32} {name} exact", "passed":
                       bool(diff.is_zero_matrix), "ours": "symbolic", "paper": "symbolic",
                       "rel_diff": 0.0 if diff.is_zero_matrix else None})
    numeric = rocket.numeric()
    say("modal form and screening")
    modal = modal_form(numeric)
    for i, text in enumerate(paper.EIGENVALUES):
        misprint = paper.MISPRINTS["Eq. 34 third eigenvalue"] if i == 2 else None
        checks.append(_check(f"Eq. 34 lambda{i + 1}", modal.eigenvalues[i], text, misprint))
    for i, row in enumerate(paper.EQ34_B):
        for j, text in enumerate(row):
            checks.append(_check(f"Eq. 34 b[{i + 1},{modal.inputs[j]}]", modal.b[i, j], text))
    for i, c_row in enumerate(paper.EQ35_C):
        for j, text in enumerate(c_row):
            checks.append(_check(f"Eq. 35 c[{modal.outputs[i]},{j + 1}]", modal.c[i, j], text))
    pairs = screen(modal)
    feasible = [(p.signed_input, p.output) for p in pairs.feasible]
    checks.append({"name": "Section 4 feasible pairs", "passed": feasible == list(paper.PAIRS),
                   "ours": [",".join(p) for p in feasible],
                   "paper": [",".join(p) for p in paper.PAIRS], "rel_diff": None})
    chains: list[dict[str, Any]] = []
    responses: dict[str, StepResponse] = {}
    chain_objs: dict[str, EquivalentChain] = {}
    for pair in paper.PAIRS:
        label = f"({pair[0]}, {pair[1]})"
        say(f"chain and WBC simulation for {label}")
        chain = rocket_chain(numeric, *pair, modal=modal, certify=True)
        chain_objs[label] = chain
        for value, text, what in zip([*chain.masses, *chain.springs], paper.TABLE2[pair],
                                     ("m1", "m2", "m3", "k1", "k2"), strict=True):
            checks.append(_check(f"Table 2 {label} {what}", value, text))
        for i, p_row in enumerate(paper.EQ36[pair]):
            for j, text in enumerate(p_row):
                checks.append(_check(f"Eq. 36 {label} P[{i + 1},{j + 1}]", chain.P[i, j], text))
        resp = simulate(numeric, *pair)
        responses[label] = resp
        alphas = [n for n in resp.y if n.startswith("alpha")]
        chains.append({
            "input": pair[0].lstrip("-"), "output": pair[1], "sign": chain.sign,
            "masses": chain.masses.tolist(), "springs": chain.springs.tolist(),
            "P": chain.P.tolist(),
            "residual": chain.residual,
            "step": {"settling_time": {n: resp.settling_time[n] for n in alphas},
                     "overshoot": {n: resp.overshoot[n] for n in alphas},
                     "final": {n: resp.final[n] for n in alphas}, "at_rest": resp.at_rest}})
        worst = max(resp.settling_time[n] for n in alphas if n != pair[1])
        if pair[0] == "-f2":
            ok = resp.settling_time[pair[1]] < 5 and worst > 30
            claim = "sensor settles < 5 s, another segment needs > 30 s"
        else:
            ok = all(resp.settling_time[n] < 5 and resp.overshoot[n] < 10 for n in alphas)
            claim = "every segment settles < 5 s, overshoot < 10 %"
        checks.append({"name": f"Fig. 4 / Section 5 {label}: {claim}", "passed": bool(ok),
                       "ours": {n: round(resp.settling_time[n], 3) for n in alphas},
                       "paper": claim, "rel_diff": None})
    result: dict[str, Any] = {
        "eigenvalues": modal.eigenvalues.tolist(),
        "b": modal.b.tolist(), "c": modal.c.tolist(),
        "pairs": [{"input": p.input, "output": p.output, "feasible": p.feasible, "sign": p.sign,
                   "reason": p.reason} for p in pairs],
        "chains": chains, "checks": checks, "figures": [],
        "misprints": dict(paper.MISPRINTS),
    }
    if figures:
        from ._plotting import plot_chains, plot_step_responses, save
        say(f"writing figures to {out_dir}")
        out = Path(out_dir)
        result["figures"] = [
            str(save(plot_step_responses(responses), out / "fig4_step_responses.png")),
            str(save(plot_chains(chain_objs), out / "fig3_chains.png"))]
    result["passed"] = all(c["passed"] for c in checks)
    result["_responses"] = responses  # dropped before JSON output
    return result


def _table(rows: Sequence[Sequence[object]]) -> str:
    return text_table(rows)


def format_report(result: dict[str, Any]) -> str:
    """The text report of :func:`reproduce_paper` (aligned tables).

    Parameters
    ----------
    result : dict
        What :func:`reproduce_paper` returned.

    Returns
    -------
    str
        The report ``segrocket paper`` prints; its last line counts the checks passed.

    Raises
    ------
    KeyError
        If ``result`` is not a result of :func:`reproduce_paper`.

    See Also
    --------
    reproduce_paper

    Examples
    --------
    >>> from segrocket.paper import format_report, reproduce_paper
    >>> format_report(reproduce_paper(figures=False)).splitlines()[-1]
    '74 of 74 checks passed'
    """
    out = ["segrocket: reproduction of 'Equivalent Mass-Spring Models of Multibody Spacecraft'",
           "(planar 3-segment rocket, Table 1 Vega parameters)", ""]
    checks = result["checks"]
    out.append("Eq. 32 / 33 (Kane's method vs printed, symbolic): "
               + ", ".join(f"{c['name'].split()[-2]} {'equal' if c['passed'] else 'DIFFERENT'}"
                           for c in checks[:4]))
    out.append("")
    out.append("Eigenvalues (Eq. 34): " + ", ".join(f"{v:.6g}" for v in result["eigenvalues"])
               + "   [paper: 0, 61.3, 309.0 -- 309.0 is a misprint for 5244/17 = 308.47]")
    out.append("")
    out.append("Screening (Eq. 30/31):")
    rows: list[tuple[Any, ...]] = [("input", "output", "feasible", "sign")]
    rows += [(p["input"], p["output"], "yes" if p["feasible"] else "no",
              {1: "+1", -1: "-1", 0: ""}[p["sign"]]) for p in result["pairs"]]
    out.append(_table(rows))
    out.append("")
    for ch in result["chains"]:
        label = f"({'-' if ch['sign'] < 0 else ''}{ch['input']}, {ch['output']})"
        out.append(f"Chain {label}: residual {ch['residual']:.1e}")
        rows = [("quantity", "ours", "paper", "rel. diff", "ok")]
        for c in checks:
            if c["name"].startswith(("Table 2 " + label, "Eq. 36 " + label)):
                before, after = c["name"].split(label)[:2]
                rows.append((before.strip() + " " + after.strip(),
                             f"{c['ours']:.6g}", c["paper"], f"{c['rel_diff']:.1e}",
                             "yes" if c["passed"] else "NO"))
        out.append(_table(rows))
        step = ch["step"]
        rows = [("output", "settling 2% [s]", "overshoot [%]", "final")]
        rows += [(n, f"{step['settling_time'][n]:.3f}", f"{step['overshoot'][n]:.2f}",
                  f"{step['final'][n]:.9f}") for n in step["settling_time"]]
        out.append("WBC step response (Fig. 4):")
        out.append(_table(rows))
        out.append("")
    modal_checks = [c for c in checks if c["name"].startswith(("Eq. 34 b", "Eq. 35"))]
    out.append(f"Eq. 34 b and Eq. 35 c: {sum(c['passed'] for c in modal_checks)} of "
               f"{len(modal_checks)} entries agree to the printed digits")
    for c in checks:
        if c["name"].startswith("Fig. 4"):
            out.append(f"{c['name']}: {'yes' if c['passed'] else 'NO'}")
    failed = [c["name"] for c in checks if not c["passed"]]
    out.append("")
    out.append(f"{len(checks) - len(failed)} of {len(checks)} checks passed"
               + (": FAILED " + ", ".join(failed) if failed else ""))
    if result["figures"]:
        out.append("figures: " + ", ".join(result["figures"]))
    return "\n".join(out)
