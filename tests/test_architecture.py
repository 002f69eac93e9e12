"""Architecture contracts: the layers of the pipeline, and no SymPy in the numeric stages.

Layers, lowest first (``segrocket/__init__.py`` is the lazy facade and is not a layer):

0. base: ``_version``, then ``_errors``, then ``_validation``, ``_display``, ``_control``,
   ``_io``, ``_progress`` and ``_threads``
1. ``model``: parameters, numeric rockets, compiled trees, cache
2. ``symbolic`` (derivation) and ``core`` (modal form, chains): siblings, independent
3. ``wavecontrol``: WBC controller, closed loops, step responses
4. ``app``: CLI, paper reproduction, figures
5. the front doors ``plotting``, ``paper`` (public namespaces) and ``__main__``

A module may import modules of a lower layer and of its own subpackage, nothing else.
The numeric layers (``model``, ``core``, ``wavecontrol``) never import SymPy, not even lazily.
"""

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

import segrocket

PACKAGE = Path(segrocket.__file__).resolve().parent
LAYERS = {"_version": 0.0, "_errors": 0.1, "_validation": 0.2, "_display": 0.2, "_control": 0.2,
          "_io": 0.2, "_progress": 0.2, "_threads": 0.2, "model": 1, "symbolic": 2, "core": 2,
          "wavecontrol": 3, "app": 4, "plotting": 5, "paper": 5, "__main__": 5}
NUMERIC = ("model", "core", "wavecontrol")


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts == ("__init__",):
            continue
        yield path, parts


def _imports(path, parts):
    """Every module named by an import statement anywhere in the file (lazy ones included),
    as (absolute dotted name, line)."""
    package = ["segrocket", *parts[:-1]]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            yield name, node.lineno
            for alias in node.names:  # `from . import _paper_data` names a module
                yield f"{name}.{alias.name}", node.lineno


def _top(name):
    """The layer key of a segrocket module name, or None for a foreign module."""
    parts = name.split(".")
    if parts[0] != "segrocket" or len(parts) == 1:
        return None
    return parts[1]


def test_every_module_belongs_to_a_layer():
    keys = {parts[0] for _, parts in _modules()}
    assert keys <= set(LAYERS), keys - set(LAYERS)


def test_imports_go_only_downwards():
    """A lower layer never imports a higher one, and siblings never import each other: every
    module, all offenders in one message."""
    modules = list(_modules())
    assert len(modules) > 10, "module discovery found almost nothing"
    bad = []
    for path, parts in modules:
        own = parts[0]
        for name, line in _imports(path, parts):
            top = _top(name)
            if top is None or top == own or top not in LAYERS:
                continue
            if LAYERS[top] >= LAYERS[own]:
                bad.append(f"{path.relative_to(PACKAGE)} line {line}: imports {name} "
                           f"(layer {LAYERS[top]}, own layer {LAYERS[own]})")
    assert not bad, "\n".join(bad)


def test_numeric_layers_never_import_sympy():
    modules = [m for m in _modules() if m[1][0] in NUMERIC]
    assert {parts[0] for _, parts in modules} == set(NUMERIC)
    bad = [f"{path.relative_to(PACKAGE)} line {line}: imports {name}"
           for path, parts in modules for name, line in _imports(path, parts)
           if name.split(".")[0] == "sympy"]
    assert not bad, "\n".join(bad)


@pytest.mark.subprocess
def test_numeric_pipeline_runs_without_sympy(vega):
    """Run modal form, screening, chains, WBC and a step response in a process where SymPy
    has not been imported (the model comes in as plain numbers), and check it never is."""
    vega = vega.to_dict()
    modules = sorted({".".join(("segrocket", *p)) for _, p in _modules() if p[0] in NUMERIC})
    code = (
        "import json, sys\n"
        f"import {', '.join(modules)}\n"
        "import segrocket as s\n"
        "d = json.load(sys.stdin)\n"
        "r = s.NumericRocket(d['M'], d['K'], d['B'], d['C'], d['coordinates'], d['inputs'],"
        " d['outputs'])\n"
        "modal = s.modal_form(r)\n"
        "assert len(s.screen(modal).feasible) == 3\n"
        "chain = s.rocket_chain(r, '-f2', 'alpha2', modal=modal)\n"
        "resp = s.simulate(r, 'delta', 'alpha1')\n"
        "assert resp.stable and abs(resp.final['alpha3'] - 1) < 1e-9\n"
        "print(json.dumps(sorted(m for m in ('sympy', 'mpmath') if m in sys.modules)))\n")
    out = subprocess.run([sys.executable, "-c", code], input=json.dumps(vega),
                         capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == []
