"""segrocket: equivalent mass-spring models of multibody spacecraft for wave-based control.

The pipeline, one subpackage per stage (each layer imports only the layers
below it; a test enforces both rules):

=====================  =============================  ======================================  ======
stage                  subpackage                     contents                                SymPy
=====================  =============================  ======================================  ======
1. derive              :mod:`segrocket.symbolic`      Kane's method, canonical form, records  yes
2. numeric model       :mod:`segrocket.model`         parameters, compiled trees, cache       no
3. modal form, chains  :mod:`segrocket.core`          modal form, screening, Jacobi, chains   no
4. wave-based control  :mod:`segrocket.wavecontrol`   controller, closed loops, responses     no
5. applications        :mod:`segrocket.app`           CLI, paper reproduction, figures        paper
=====================  =============================  ======================================  ======

Every public name is available here (``segrocket.derive``,
``segrocket.rocket_chain``, ...) and is loaded on first use, so ``import
segrocket`` imports neither SymPy nor SciPy.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from ._errors import (
    ArgumentTypeError,
    CacheWarning,
    DataError,
    DescriptionError,
    IllConditionedError,
    NameLookupError,
    OptionError,
    ParameterError,
    SegmentCountError,
    SegrocketError,
    ShapeError,
    SignConditionError,
    SpectrumError,
    TuningError,
)
from ._version import __version__

if TYPE_CHECKING:  # the real signatures, for type checkers (the runtime import is lazy)
    from .app import ConvergenceStudy, convergence
    from .app._dispersions import Fixed, LogNormal, Normal, Uniform
    from .app._monte_carlo import MonteCarloResult, monte_carlo
    from .app._nonlinear_study import NonlinearStudy, equal_authority_limits, nonlinear_study
    from .app._optimise import BlendOptimum, optimise_blend
    from .core import (  # continuum and stability, blends
        BlendFeasibility,
        BlendMap,
        ContinuumBeam,
        CriticalThrust,
        EquivalentChain,
        ModalSystem,
        PairScreen,
        Screening,
        StabilityMap,
        blend_map,
        continuum_beam,
        critical_thrust,
        equivalent_chain,
        feasible_blend,
        jacobi_from_spectrum,
        modal_form,
        rocket_chain,
        screen,
        stability_map,
    )
    from .model import (  # multibody descriptions
        VEGA,
        Multibody,
        NonlinearMultibody,
        NonlinearNumericRocket,
        NumericRocket,
        NumericRocketBatch,
        SloshParameters,
        beam_parameters,
        hub_with_appendages,
        rocket_matrices,
        rocket_with_slosh,
        segmented_rocket,
        slosh_parameters,
    )
    from .symbolic import (
        NonlinearRocket,
        SymbolicMultibody,
        SymbolicRocket,
        derive,
        derive_nonlinear,
    )
    from .wavecontrol import (
        ClosedLoop,
        ForcedResponse,
        LinearController,
        MechanicalPlant,
        RobustnessStudy,
        Servo,
        SmoothStep,
        StepResponse,
        TuningFrontier,
        WBCController,
        WBCDesign,
        chain_plant,
        close_loop,
        lqg_controller,
        pd_controller,
        robustness_study,
        rocket_plant,
        simulate,
        step_response,
        tune_wbc,
        tuning_frontier,
        wbc,
    )

# Public name -> defining subpackage, imported on first use.
_LAZY = {
    **dict.fromkeys(["derive", "SymbolicRocket", "derive_nonlinear", "NonlinearRocket",
                     "SymbolicMultibody"], "segrocket.symbolic"),
    **dict.fromkeys(["VEGA", "NumericRocket", "NumericRocketBatch", "NonlinearNumericRocket"],
                    "segrocket.model"),
    **dict.fromkeys(["ModalSystem", "modal_form", "PairScreen", "Screening", "screen",
                     "jacobi_from_spectrum", "EquivalentChain", "equivalent_chain",
                     "rocket_chain"], "segrocket.core"),
    **dict.fromkeys(["WBCController", "wbc", "MechanicalPlant", "ClosedLoop", "chain_plant",
                     "rocket_plant", "close_loop", "StepResponse", "step_response", "simulate",
                     "RobustnessStudy", "robustness_study", "FrequencyResponse", "WBCDesign",
                     "tune_wbc", "ForcedResponse", "Servo", "SmoothStep"],
                    "segrocket.wavecontrol"),
    # baseline controllers and tuning frontiers
    **dict.fromkeys(["LinearController", "pd_controller", "lqg_controller", "TuningFrontier",
                     "tuning_frontier"], "segrocket.wavecontrol"),
    # continuum rockets and stability boundaries
    **dict.fromkeys(["beam_parameters", "rocket_matrices"], "segrocket.model"),
    **dict.fromkeys(["segment_mass_properties", "piecewise", "Profile"], "segrocket.model"),
    **dict.fromkeys(["critical_thrust", "CriticalThrust", "stability_map", "StabilityMap",
                     "continuum_beam", "ContinuumBeam"], "segrocket.core"),
    **dict.fromkeys(["convergence", "ConvergenceStudy"], "segrocket.app"),
    # blended actuators and sensors
    **dict.fromkeys(["feasible_blend", "BlendFeasibility", "blend_map", "BlendMap"],
                    "segrocket.core"),
    **dict.fromkeys(["optimise_blend", "BlendOptimum"], "segrocket.app._optimise"),
    **dict.fromkeys(["nonlinear_study", "NonlinearStudy", "equal_authority_limits"],
                    "segrocket.app._nonlinear_study"),
    # multibody descriptions, presets and slosh sizing
    **dict.fromkeys(["Multibody", "NonlinearMultibody", "segmented_rocket", "rocket_with_slosh",
                     "hub_with_appendages", "slosh_parameters", "SloshParameters"],
                    "segrocket.model"),
    # Monte-Carlo dispersion campaigns
    **dict.fromkeys(["monte_carlo", "MonteCarloResult"], "segrocket.app._monte_carlo"),
    **dict.fromkeys(["Normal", "Uniform", "LogNormal", "Fixed"], "segrocket.app._dispersions"),
}

__all__ = [
    "__version__",
    # 1. symbolic
    "derive", "SymbolicRocket", "derive_nonlinear", "NonlinearRocket", "SymbolicMultibody",
    # 2. numeric model
    "VEGA", "NumericRocket", "NumericRocketBatch", "NonlinearNumericRocket",
    # 3. core
    "ModalSystem", "modal_form", "PairScreen", "Screening", "screen", "jacobi_from_spectrum",
    "EquivalentChain", "equivalent_chain", "rocket_chain",
    # 4. wave-based control
    "WBCController", "wbc", "MechanicalPlant", "ClosedLoop", "chain_plant", "rocket_plant",
    "close_loop", "StepResponse", "step_response", "simulate", "RobustnessStudy",
    "robustness_study", "FrequencyResponse", "WBCDesign", "tune_wbc", "ForcedResponse",
    "Servo", "SmoothStep",
    # baseline controllers and tuning frontiers
    "LinearController", "pd_controller", "lqg_controller", "TuningFrontier", "tuning_frontier",
    # continuum rockets and stability boundaries
    "beam_parameters", "segment_mass_properties", "piecewise", "Profile", "rocket_matrices",
    "critical_thrust", "CriticalThrust", "stability_map",
    "StabilityMap", "continuum_beam", "ContinuumBeam", "convergence", "ConvergenceStudy",
    # blended actuators and sensors
    "feasible_blend", "BlendFeasibility", "blend_map", "BlendMap", "optimise_blend",
    "BlendOptimum",
    # multibody descriptions, presets and slosh sizing
    "Multibody", "NonlinearMultibody", "segmented_rocket", "rocket_with_slosh",
    "hub_with_appendages", "slosh_parameters", "SloshParameters",
    # 5. applications
    "nonlinear_study", "NonlinearStudy", "equal_authority_limits",
    # Monte-Carlo dispersion campaigns
    "monte_carlo", "MonteCarloResult", "Normal", "Uniform", "LogNormal", "Fixed",
    # errors and warnings
    "SegrocketError", "ArgumentTypeError", "OptionError", "ParameterError",
    "SegmentCountError", "NameLookupError", "ShapeError", "DataError", "SpectrumError",
    "SignConditionError", "TuningError", "CacheWarning",
    "IllConditionedError", "DescriptionError",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'segrocket' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
