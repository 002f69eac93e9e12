"""segrocket: equivalent mass-spring models of multibody spacecraft for wave-based control.

The numeric core (modal form, chains, control) imports no SymPy; the
symbolic layer (:func:`derive`, :class:`SymbolicRocket`) is loaded on first
use, so ``import segrocket`` stays light.
"""

from importlib import import_module

from .errors import (
    NameLookupError,
    ParameterError,
    SegmentCountError,
    SegrocketError,
    ShapeError,
    SignConditionError,
    SpectrumError,
    TuningError,
)
from .chain import EquivalentChain, equivalent_chain, rocket_chain
from .closed_loop import ClosedLoop, MechanicalPlant, chain_plant, close_loop, rocket_plant
from .jacobi import jacobi_from_spectrum
from .modal import ModalSystem, modal_form
from .numeric_rocket import NumericRocket
from .parameters import VEGA
from .screening import PairScreen, Screening, screen
from .simulate import RobustnessStudy, robustness_study, simulate
from .step import StepResponse, step_response
from .wbc import WBCController, wbc

__version__ = "0.1.0"

_LAZY = {
    "derive": "segrocket.rocket",
    "SymbolicRocket": "segrocket.rocket",
}

__all__ = [
    "VEGA",
    "NumericRocket",
    "ModalSystem",
    "modal_form",
    "PairScreen",
    "Screening",
    "screen",
    "jacobi_from_spectrum",
    "EquivalentChain",
    "equivalent_chain",
    "rocket_chain",
    "WBCController",
    "wbc",
    "MechanicalPlant",
    "ClosedLoop",
    "chain_plant",
    "rocket_plant",
    "close_loop",
    "StepResponse",
    "step_response",
    "simulate",
    "RobustnessStudy",
    "robustness_study",
    "SegrocketError",
    "ParameterError",
    "SegmentCountError",
    "NameLookupError",
    "ShapeError",
    "SpectrumError",
    "SignConditionError",
    "TuningError",
    *_LAZY,
]


def __getattr__(name):
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'segrocket' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
