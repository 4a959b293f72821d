"""urvm: underwater vehicle-manipulator systems on Pinocchio, with exact hydrodynamics.

>>> import urvm
>>> system = urvm.load_system("paper")
"""

from urvm.errors import ControllerError, ModelError, ScenarioError, SimulationError, SynthesisError, UrvmError
from urvm.model.compose import ArmMount
from urvm.system import HydroOptions, System, load_system

__version__ = "0.1.0"

__all__ = [
    "ArmMount",
    "ControllerError",
    "HydroOptions",
    "ModelError",
    "ScenarioError",
    "SimulationError",
    "SynthesisError",
    "System",
    "UrvmError",
    "load_system",
]
