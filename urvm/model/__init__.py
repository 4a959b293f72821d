"""Model loading: URDF composition, hydrodynamic parameters, Pinocchio model building."""

from urvm.model.build import SystemModel, build, build_system_model
from urvm.model.compose import ArmMount, compose
from urvm.model.registry import models_dir, resolve_urdf, shipped_systems, system_files

__all__ = ["ArmMount", "SystemModel", "build", "build_system_model", "compose", "models_dir", "resolve_urdf", "shipped_systems", "system_files"]
