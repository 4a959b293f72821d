"""urvm: underwater vehicle-manipulator systems on Pinocchio, with exact hydrodynamics.

>>> import urvm
>>> system = urvm.load_system("paper")
"""

from urvm.errors import ControllerError, ModelError, ScenarioError, SimulationError, SynthesisError, UrvmError

#: The names below the errors, imported on first use (PEP 562): ``import urvm.cli`` then costs a
#: fraction of a second, and a command shows its first line before Pinocchio and the URDF parser
#: are loaded.
_LAZY = {"ArmMount": "urvm.model.compose", "HydroOptions": "urvm.system", "System": "urvm.system",
         "load_system": "urvm.system"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'urvm' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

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
