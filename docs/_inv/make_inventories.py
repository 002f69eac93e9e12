"""Write the intersphinx inventories the documentation links against.

The documentation is built without network access, so ``docs/conf.py`` reads
the inventories of NumPy, SciPy, SymPy and python-control from the files in
this folder. Each holds exactly the objects the segrocket documentation
references, under the names and at the addresses (relative to the base URL
of ``intersphinx_mapping``) of the projects' own published inventories.
Run ``python docs/_inv/make_inventories.py`` after adding a reference.
"""

from __future__ import annotations

import zlib
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: project -> (name, version, [(object, role, uri, display name)])
INVENTORIES: dict[str, tuple[str, str, list[tuple[str, str, str, str]]]] = {
    "numpy": ("NumPy", "2.2", [
        ("numpy.ndarray", "py:class", "reference/generated/numpy.ndarray.html#$", "-"),
        ("numpy.linalg.eigvals", "py:function",
         "reference/generated/numpy.linalg.eigvals.html#$", "-"),
        ("numpy.random.Generator", "py:class",
         "reference/random/generator.html#$", "-"),
        ("numpy.random.default_rng", "py:function",
         "reference/random/generator.html#$", "-"),
        ("numpy.finfo", "py:class", "reference/generated/numpy.finfo.html#$", "-"),
    ]),
    "scipy": ("SciPy", "1.15", [
        ("scipy.linalg.eig", "py:function", "reference/generated/scipy.linalg.eig.html#$", "-"),
        ("scipy.linalg.ordqz", "py:function",
         "reference/generated/scipy.linalg.ordqz.html#$", "-"),
        ("scipy.linalg.eigh_tridiagonal", "py:function",
         "reference/generated/scipy.linalg.eigh_tridiagonal.html#$", "-"),
        ("scipy.linalg.expm", "py:function",
         "reference/generated/scipy.linalg.expm.html#$", "-"),
        ("scipy.integrate.solve_ivp", "py:function",
         "reference/generated/scipy.integrate.solve_ivp.html#$", "-"),
        ("scipy.optimize.differential_evolution", "py:function",
         "reference/generated/scipy.optimize.differential_evolution.html#$", "-"),
    ]),
    "sympy": ("SymPy", "1.14", [
        ("sympy.physics.mechanics.kane.KanesMethod", "py:class",
         "modules/physics/mechanics/api/kane_lagrange.html#$", "-"),
        ("sympy.physics.mechanics.kane.KanesMethod.linearize", "py:method",
         "modules/physics/mechanics/api/kane_lagrange.html#$", "-"),
        ("sympy.utilities.lambdify.lambdify", "py:function",
         "modules/utilities/lambdify.html#$", "-"),
    ]),
    "control": ("python-control", "0.10", [
        ("control.StateSpace", "py:class", "generated/control.StateSpace.html#$", "-"),
        ("control.interconnect", "py:function",
         "generated/control.interconnect.html#$", "-"),
        ("control.step_response", "py:function",
         "generated/control.step_response.html#$", "-"),
        ("control.stability_margins", "py:function",
         "generated/control.stability_margins.html#$", "-"),
        ("control.feedback", "py:function", "generated/control.feedback.html#$", "-"),
    ]),
}


def inventory(project: str, version: str, objects: list[tuple[str, str, str, str]]) -> bytes:
    """The bytes of a Sphinx version-2 inventory (``objects.inv``)."""
    header = ("# Sphinx inventory version 2\n"
              f"# Project: {project}\n"
              f"# Version: {version}\n"
              "# The remainder of this file is compressed using zlib.\n").encode()
    body = "".join(f"{name} {role} 1 {uri} {disp}\n" for name, role, uri, disp in objects)
    return header + zlib.compress(body.encode())


def main() -> None:
    for key, (project, version, objects) in INVENTORIES.items():
        (HERE / f"{key}.inv").write_bytes(inventory(project, version, objects))


if __name__ == "__main__":
    main()
