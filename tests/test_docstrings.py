"""Docstrings match signatures (as python-control checks): numpydoc sections of every public name.

Every public function documents each of its parameters (and nothing else) in the order of
its signature, and has Returns, Raises, See Also and an Examples section (the examples run
under ``--doctest-modules``). Every public class has Attributes and Examples, and its
documented attributes exist. Each check is one test over every discovered name that lists all
offenders at once.
"""

import dataclasses
import inspect

import pytest

numpydoc = pytest.importorskip("numpydoc.docscrape")

import segrocket  # noqa: E402
import segrocket.paper  # noqa: E402
import segrocket.plotting  # noqa: E402

ERRORS = {name for name in segrocket.__all__ if name.endswith(("Error", "Warning"))}
PUBLIC = [(f"segrocket.{name}", getattr(segrocket, name)) for name in segrocket.__all__
          if name not in ERRORS and not name.startswith("_")
          and (inspect.isfunction(getattr(segrocket, name))
               or inspect.isclass(getattr(segrocket, name)))]
PUBLIC += [(f"segrocket.plotting.{name}", getattr(segrocket.plotting, name))
           for name in segrocket.plotting.__all__]
PUBLIC += [(f"segrocket.paper.{name}", getattr(segrocket.paper, name))
           for name in ("reproduce_paper", "format_report", "eq32")]
FUNCTIONS = [(n, f) for n, f in PUBLIC if inspect.isfunction(f)]
CLASSES = [(n, c) for n, c in PUBLIC if inspect.isclass(c)]


def _documented(doc, section):
    return [p.name.strip("*") for p in doc[section]]


def _signature_names(func, skip_self=False):
    params = list(inspect.signature(func).parameters.values())
    if skip_self:
        params = params[1:]
    return [p.name for p in params if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def _split(names):
    """numpydoc allows ``omega, k0 : float`` for two parameters."""
    return [part.strip() for name in names for part in name.split(",")]


def _public_methods():
    for name, cls in CLASSES:
        for attr, member in vars(cls).items():
            if not attr.startswith("_") and inspect.isfunction(member):
                yield f"{name}.{attr}", member


METHODS = list(_public_methods())


def _function_parameters(name, func):
    documented = _split(_documented(numpydoc.FunctionDoc(func), "Parameters"))
    expected = _signature_names(func)
    if documented != expected:
        return f"{name}: documents {documented}, signature {expected}"
    return None


def _function_sections(name, func):
    doc = numpydoc.FunctionDoc(func)
    missing = [s for s in ("Returns", "Raises", "See Also", "Examples") if not doc[s]]
    return f"{name} lacks {missing}" if missing else None


def _class_attributes(name, cls):
    doc = numpydoc.ClassDoc(cls)
    if not doc["Examples"]:
        return f"{name} has no Examples"
    documented = _split(_documented(doc, "Attributes"))
    if issubclass(cls, tuple) and not dataclasses.is_dataclass(cls):
        return None  # Screening: a tuple of PairScreen
    if not documented:
        return f"{name} documents no attributes"
    fields = ({f.name for f in dataclasses.fields(cls) if not f.name.startswith("_")}
              if dataclasses.is_dataclass(cls) else set())
    missing = [attr for attr in documented if attr not in fields and not hasattr(cls, attr)]
    if missing:
        return f"{name} documents missing attributes {missing}"
    undocumented = fields - set(documented)
    if undocumented:
        return f"{name}: fields {sorted(undocumented)} are not documented"
    return None


def _method_parameters(name, method):
    if not inspect.getdoc(method):
        return f"{name} has no docstring"
    expected = _signature_names(method, skip_self=True)
    documented = _split(_documented(numpydoc.FunctionDoc(method), "Parameters"))
    if (documented or len(expected) > 1) and documented != expected:
        return f"{name}: documents {documented}, signature {expected}"
    return None


@pytest.mark.parametrize("check, names", [
    pytest.param(_function_parameters, FUNCTIONS, id="function-parameters-in-order"),
    pytest.param(_function_sections, FUNCTIONS, id="function-returns-raises-see-also-examples"),
    pytest.param(_class_attributes, CLASSES, id="class-attributes-and-examples"),
    pytest.param(_method_parameters, METHODS, id="method-parameters"),
])
def test_every_public_name(check, names):
    """One check over every discovered name; the message lists all offenders."""
    assert names, "no names discovered"
    offenders = [problem for name, obj in names if (problem := check(name, obj)) is not None]
    assert not offenders, f"{len(offenders)} of {len(names)}:\n" + "\n".join(offenders)


def test_discovery_finds_the_pipeline():
    """The discovered names include the entry points of every stage (so that a discovery bug
    cannot make the checks above vacuous)."""
    found = {name for name, _ in PUBLIC} | {name for name, _ in METHODS}
    for name in ("segrocket.derive", "segrocket.modal_form", "segrocket.rocket_chain",
                 "segrocket.wbc", "segrocket.simulate", "segrocket.critical_thrust",
                 "segrocket.EquivalentChain", "segrocket.SymbolicRocket.numeric",
                 "segrocket.paper.reproduce_paper"):
        assert name in found, name
