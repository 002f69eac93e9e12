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

__version__ = "0.1.0"

# Public name -> defining module. Everything is imported on first use, so
# ``import segrocket`` (and the CLI's start-up) stays light; the numeric core
# never imports SymPy.
_LAZY = {
    **dict.fromkeys(["EquivalentChain", "equivalent_chain", "rocket_chain"], "segrocket.chain"),
    **dict.fromkeys(["ClosedLoop", "MechanicalPlant", "chain_plant", "close_loop", "rocket_plant"],
                    "segrocket.closed_loop"),
    "jacobi_from_spectrum": "segrocket.jacobi",
    **dict.fromkeys(["ModalSystem", "modal_form"], "segrocket.modal"),
    **dict.fromkeys(["NumericRocket", "NumericRocketBatch"], "segrocket.numeric_rocket"),
    "VEGA": "segrocket.parameters",
    **dict.fromkeys(["PairScreen", "Screening", "screen"], "segrocket.screening"),
    **dict.fromkeys(["RobustnessStudy", "robustness_study", "simulate"], "segrocket.simulation"),
    **dict.fromkeys(["StepResponse", "step_response"], "segrocket.step"),
    **dict.fromkeys(["WBCController", "wbc"], "segrocket.controller"),
    **dict.fromkeys(["derive", "SymbolicRocket"], "segrocket.rocket"),
    "CacheWarning": "segrocket.cache",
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
    "NumericRocketBatch",
    "CacheWarning",
    "derive",
    "SymbolicRocket",
]


def __getattr__(name):
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'segrocket' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
