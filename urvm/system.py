"""``load_system``: the one way in from names and files to a :class:`~urvm.dynamics.plant.System`."""

from __future__ import annotations

import functools
from pathlib import Path

from urvm.dynamics.plant import HydroOptions, System
from urvm.errors import ModelError
from urvm.model.build import build
from urvm.model.compose import ArmMount, compose
from urvm.model.registry import resolve_urdf, shipped_systems, system_files


@functools.lru_cache(maxsize=32)
def _build_cached(vehicle: str, arms: tuple, name: str, stamps: tuple):
    # ``stamps`` (modification times of the files) only keys the cache: an edited file is reloaded.
    return build(compose(vehicle, [ArmMount(**dict(a)) for a in arms]), name=name)


def _stamp(path: str) -> float:
    try:
        return Path(path).stat().st_mtime_ns
    except OSError:
        return -1.0


def _freeze_arm(arm) -> tuple:
    if isinstance(arm, ArmMount):
        arm = {"urdf": arm.urdf, "mount_frame": arm.mount_frame, "xyz": arm.xyz, "rpy": arm.rpy, "name": arm.name}
    elif isinstance(arm, (str, Path)):
        arm = {"urdf": arm}
    else:
        arm = dict(arm)
    arm["urdf"] = str(resolve_urdf(arm["urdf"]))
    for key in ("xyz", "rpy"):
        if key in arm:
            arm[key] = tuple(float(x) for x in arm[key])
    return tuple(sorted(arm.items()))


def load_system(name: str | None = None, *, vehicle=None, arms=(), **options) -> System:
    """Load a shipped system by name, or compose one from URDF files.

    Parameters
    ----------
    name : str, optional
        A shipped system (``paper``, ``workclass-oberon7``, ``bluerov2-alpha5``,
        ``workclass-rov``, ``bluerov2-heavy``; see ``urvm model list``).
    vehicle : str or Path, optional
        A vehicle URDF (or a shipped file name) instead of ``name``.
    arms : sequence of ArmMount, dict or path
        Arms to mount on ``vehicle``; a plain path mounts at ``arm_mount`` with no offset.
        ``example-robot-data:ur5`` (``panda``, ``kinova``, ...) names an arm that
        example-robot-data ships.
    **options
        :class:`~urvm.dynamics.plant.HydroOptions` fields, e.g. ``damping=False``,
        ``current_N=(0.5, 0, 0)``, or ``hydrodynamics=False``.

    Examples
    --------
    >>> import urvm
    >>> system = urvm.load_system("paper")
    >>> system.nv
    9
    """
    if name is not None and vehicle is not None:
        raise ModelError("give a system name or a vehicle file, not both", field="name")
    if name is not None:
        if name.endswith(".urdf"):
            vehicle = name
            name = Path(name).stem
        else:
            vehicle_path, mounts, _ = system_files(name)
            vehicle, arms = vehicle_path, list(mounts) + list(arms)
    if vehicle is None:
        raise ModelError(f"no system given; shipped systems: {', '.join(sorted(shipped_systems()))}", field="name")
    vehicle = str(resolve_urdf(vehicle))
    frozen = tuple(_freeze_arm(a) for a in arms)
    label = name or Path(vehicle).stem
    stamps = (_stamp(vehicle),) + tuple(_stamp(dict(a)["urdf"]) for a in frozen)
    system_model = _build_cached(vehicle, frozen, label, stamps)
    spec = {"name": name, "vehicle": vehicle, "arms": [dict(a) for a in frozen]}
    system = System(system_model, spec=spec)
    return system.with_options(**options) if options else system


def system_from_spec(spec: dict) -> System:
    """Rebuild a System from ``System.spec`` (as stored in a saved result)."""
    if spec.get("name") in shipped_systems():
        return load_system(spec["name"])
    return load_system(vehicle=spec["vehicle"], arms=[dict(a) for a in spec.get("arms", [])])


__all__ = ["HydroOptions", "System", "load_system", "system_from_spec"]
