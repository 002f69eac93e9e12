"""Package-level behaviour: light import, lazy public names."""

import importlib
import pkgutil
import subprocess
import sys
import types

import pytest

import segrocket


@pytest.mark.subprocess
def test_import_segrocket_is_light():
    """``import segrocket`` and the CLI module load neither SymPy nor SciPy."""
    code = ("import sys, segrocket, segrocket.app._cli; "
            "print(sorted(m for m in ('sympy', 'scipy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_every_public_name_resolves_even_after_all_submodules_are_imported():
    """A submodule named like a public function would shadow it once imported."""
    for info in pkgutil.walk_packages(segrocket.__path__, "segrocket."):
        if not info.name.endswith("__main__"):
            importlib.import_module(info.name)
    for name in segrocket.__all__:
        value = getattr(segrocket, name)
        assert not isinstance(value, types.ModuleType), name
    assert set(segrocket.__all__) <= set(dir(segrocket))


@pytest.mark.subprocess
def test_heavy_modules_are_loaded_only_where_used():
    """Importing the numeric stages (and running the paper's linear pipeline) loads neither
    scipy.signal, scipy.integrate, scipy.optimize, matplotlib nor python-control: each is
    imported inside the function that needs it (start-up of `segrocket paper`)."""
    code = ("import sys, segrocket, segrocket.core, segrocket.model, segrocket.wavecontrol; "
            "v = segrocket.NumericRocket([[2.0]], [[0.0]], [[1.0, 1.0]], [[1.0]], ('theta',), "
            "('delta', 'f1'), ('alpha1',)); segrocket.modal_form(v); "
            "print(sorted(m for m in ('scipy.signal', 'scipy.integrate', 'scipy.optimize', "
            "'matplotlib', 'control', 'sympy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
