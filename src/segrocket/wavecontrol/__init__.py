"""Wave-based control: the controller, closed loops, step responses, simulations.

Stage 4 of the pipeline (paper Section 4.1, Eqs. 37-40, Fig. 4). Plain
numpy and scipy; nothing here imports SymPy (a test enforces it).

Public names (also ``segrocket.<name>``): :func:`wbc`,
:class:`WBCController`, :func:`chain_plant`, :func:`rocket_plant`,
:class:`MechanicalPlant`, :func:`close_loop`, :class:`ClosedLoop`,
:func:`step_response`, :class:`StepResponse`, :func:`simulate`,
:func:`robustness_study`, :class:`RobustnessStudy`, :class:`FrequencyResponse`,
:func:`tune_wbc`, :class:`WBCDesign`, :class:`ForcedResponse`, :class:`Servo`,
:class:`SmoothStep`, :class:`LinearController`, :func:`pd_controller`,
:func:`lqg_controller`, :func:`tuning_frontier`, :class:`TuningFrontier`.
"""

from ._baselines import lqg_controller, pd_controller
from ._closed_loop import ClosedLoop, close_loop
from ._controller import LinearController, WBCController, wbc
from ._forced import ForcedResponse
from ._frequency import FrequencyResponse
from ._frontier import TuningFrontier, tuning_frontier
from ._plant import MechanicalPlant, chain_plant, rocket_plant
from ._servo import Servo
from ._shaping import SmoothStep
from ._simulation import RobustnessStudy, robustness_study, simulate
from ._step import StepResponse, step_response
from ._tuning import WBCDesign, tune_wbc

__all__ = ["WBCController", "wbc", "MechanicalPlant", "ClosedLoop", "chain_plant",
           "rocket_plant", "close_loop", "StepResponse", "step_response", "simulate",
           "RobustnessStudy", "robustness_study", "FrequencyResponse", "WBCDesign", "tune_wbc",
           "ForcedResponse", "Servo", "SmoothStep",
           "LinearController", "pd_controller", "lqg_controller", "TuningFrontier",
           "tuning_frontier"]
