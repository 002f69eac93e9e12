import os
import shutil
import tempfile

import pytest
import sympy as sp


def pytest_configure(config):
    """Keep the test run away from the user's model cache: one fresh folder per session
    (inherited by the CLI and notebook subprocesses)."""
    folder = tempfile.mkdtemp(prefix="segrocket-test-cache-")
    config._segrocket_cache = (folder, os.environ.get("SEGROCKET_CACHE_DIR"))
    os.environ["SEGROCKET_CACHE_DIR"] = folder


def pytest_unconfigure(config):
    folder, previous = config._segrocket_cache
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
