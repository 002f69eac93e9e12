import os
import shutil
import sys
import tempfile

import pytest
import sympy as sp

# The run writes bytecode caches (``__pycache__``, ignored by git) even where the
# environment sets PYTHONDONTWRITEBYTECODE: otherwise every pytest-xdist worker and every CLI
# and notebook subprocess compiles the package and the rewritten test modules again (a
# tenth to a fifth of the default run on two cores). Set here, at the first conftest import,
# before the test modules are imported and the workers and subprocesses are started.
sys.dont_write_bytecode = False
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)


def pytest_configure(config):
    """Keep the test run away from the user's model cache: one fresh folder per run, inherited
    by the CLI and notebook subprocesses and shared by pytest-xdist workers (the cache is safe
    for concurrent use), removed by the process that made it."""
    shared = os.environ.get("SEGROCKET_TEST_CACHE_DIR")
    if shared and os.environ.get("PYTEST_XDIST_WORKER"):
        config._segrocket_cache = None
        os.environ["SEGROCKET_CACHE_DIR"] = shared
        return
    folder = tempfile.mkdtemp(prefix="segrocket-test-cache-")
    config._segrocket_cache = (folder, os.environ.get("SEGROCKET_CACHE_DIR"))
    os.environ["SEGROCKET_CACHE_DIR"] = os.environ["SEGROCKET_TEST_CACHE_DIR"] = folder


#: Docstring examples (run by ``--doctest-modules``) that integrate the nonlinear rocket or
#: run an optimiser search: seconds each, so they run with the slow tests.
SLOW_DOCTESTS = frozenset({
    "segrocket.app._nonlinear_study.nonlinear_study",
    "segrocket.app._nonlinear_study.NonlinearStudy",
    "segrocket.app._optimise.optimise_blend",
    "segrocket.app._optimise.BlendOptimum",
    "segrocket.app._plotting.plot_nonlinear",
    "segrocket.wavecontrol._simulation.simulate",
    "segrocket.wavecontrol._tuning.tune_wbc",
    "segrocket.wavecontrol._tuning.WBCDesign",
    "segrocket.symbolic._multibody.SymbolicMultibody.numeric",
    "segrocket.wavecontrol._frontier.tuning_frontier",
    "segrocket.wavecontrol._frontier.TuningFrontier",
    "segrocket.wavecontrol._frontier.TuningFrontier.to_pandas",
    "segrocket.app._control_plots.plot_tuning_frontier",
})


@pytest.hookimpl(tryfirst=True)  # before -m deselects
def pytest_collection_modifyitems(config, items):
    """Mark the docstring examples of :data:`SLOW_DOCTESTS` slow (a doctest cannot carry a
    marker itself; this conftest applies whenever tests/ is collected, as in the default
    run); a listed name that its collected module no longer has is an error."""
    doctests = {item.name: item for item in items if isinstance(item, pytest.DoctestItem)}
    for name in SLOW_DOCTESTS:
        if name in doctests:
            doctests[name].add_marker(pytest.mark.slow)
        elif any(other.startswith(name.rsplit(".", 1)[0] + ".") for other in doctests):
            raise pytest.UsageError(f"SLOW_DOCTESTS: {name} has no docstring example")


def pytest_unconfigure(config):
    if config._segrocket_cache is None:  # an xdist worker: the controller owns the folder
        return
    folder, previous = config._segrocket_cache
    os.environ.pop("SEGROCKET_TEST_CACHE_DIR", None)
    shutil.rmtree(folder, ignore_errors=True)
    if previous is None:
        os.environ.pop("SEGROCKET_CACHE_DIR", None)
    else:
        os.environ["SEGROCKET_CACHE_DIR"] = previous


@pytest.fixture(scope="session")
def paper_symbols():
    """Independently created symbols with the same names and assumptions as the model's."""
    return sp.symbols("m I h k T", positive=True)


@pytest.fixture(scope="session")
def vega():
    """The paper's 3-segment rocket at the Table 1 values, as a numeric model (immutable)."""
    import segrocket

    return segrocket.derive(3).numeric()


@pytest.fixture(scope="session")
def vega_modal(vega):
    """The modal form of :func:`vega` (Eqs. 34, 35)."""
    import segrocket

    return segrocket.modal_form(vega)
