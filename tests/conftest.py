import sympy as sp
import pytest


@pytest.fixture(scope="session")
def paper_symbols():
    """Independently created symbols with the same names and assumptions as the model's."""
    return sp.symbols("m I h k T", positive=True)
