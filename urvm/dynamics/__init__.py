"""The plant: equations of motion with hydrodynamics, the junction wrench, linearization."""

from urvm.dynamics.plant import HydroOptions, System

__all__ = ["HydroOptions", "System"]
