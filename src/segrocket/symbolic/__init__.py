"""The symbolic layer: Kane's-method derivation of the N-segment rocket (SymPy).

Stage 1 of the pipeline. :func:`derive` builds the linearised equations of
motion with :mod:`sympy.physics.mechanics` (Kane's equations from kinematics
linearised to the order the linear model needs), puts every entry in one
canonical form and caches the result;
:func:`derive_nonlinear` builds the exact nonlinear equations. SymPy itself
is imported only when a model is actually derived or its symbolic matrices
are asked for.

Public names (also ``segrocket.<name>``): :func:`derive`,
:class:`SymbolicRocket`, :func:`derive_nonlinear`, :class:`NonlinearRocket`,
:class:`SymbolicMultibody` (``derive`` of a :class:`~segrocket.Multibody`).
"""

from typing import TYPE_CHECKING, Any

from ._derive import SymbolicRocket, derive

if TYPE_CHECKING:
    from ._multibody import SymbolicMultibody
    from ._nonlinear_rocket import NonlinearRocket, derive_nonlinear

__all__ = ["derive", "SymbolicRocket", "derive_nonlinear", "NonlinearRocket",
           "SymbolicMultibody"]


def __getattr__(name: str) -> Any:
    if name in ("derive_nonlinear", "NonlinearRocket"):  # loaded on first use
        from . import _nonlinear_rocket
        return getattr(_nonlinear_rocket, name)
    if name == "SymbolicMultibody":  # imports SymPy: loaded on first use
        from . import _multibody
        return _multibody.SymbolicMultibody
    raise AttributeError(f"module 'segrocket.symbolic' has no attribute {name!r}")
