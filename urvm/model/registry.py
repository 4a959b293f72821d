"""Where the shipped models are, and the systems they make by name.

The URDF files live in the repository's ``models/urdf/`` folder; a wheel carries them as
``urvm/_models/urdf``. ``systems.toml`` beside them names the shipped systems.
example-robot-data's URDFs are found through the files its distribution installed
(``importlib.metadata``), so no network and no loader package is needed.
"""

from __future__ import annotations

import functools
import os
import tomllib
from importlib import metadata
from pathlib import Path

from urvm.errors import ModelError
from urvm.model.compose import ArmMount

_PACKAGE_DIR = Path(__file__).resolve().parent.parent


def models_dir() -> Path:
    """The folder of shipped URDFs (wheel layout first, then the source tree)."""
    for candidate in (_PACKAGE_DIR / "_models" / "urdf", _PACKAGE_DIR.parent / "models" / "urdf"):
        if (candidate / "systems.toml").is_file():
            return candidate
    raise ModelError("the shipped models folder (models/urdf with systems.toml) is missing from this installation")


@functools.lru_cache(maxsize=1)
def shipped_systems() -> dict[str, dict]:
    """The systems of ``systems.toml``: name -> {description, vehicle, arms}."""
    path = models_dir() / "systems.toml"
    try:
        table = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"malformed TOML: {exc}", file=path) from None
    systems = table.get("systems", {})
    if not systems:
        raise ModelError("no [systems.NAME] tables", file=path)
    return systems


def system_files(name: str) -> tuple[Path, list[ArmMount], str]:
    """Vehicle path, arm mounts and description of a shipped system."""
    systems = shipped_systems()
    if name not in systems:
        raise ModelError(f"unknown system '{name}'; shipped systems: {', '.join(sorted(systems))}", field="system")
    entry = systems[name]
    base = models_dir()
    arms = []
    for arm in entry.get("arms", []):
        arm = dict(arm)
        arm["urdf"] = resolve_urdf(arm["urdf"], base)
        arms.append(ArmMount(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in arm.items()}))
    return resolve_urdf(entry["vehicle"], base), arms, entry.get("description", "")


# Arms of example-robot-data that mount as serial arms: name -> path below robots/.
ROBOT_DATA_ARMS = {
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "z1": "z1_description/urdf/z1.urdf",
    "double_pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
}


@functools.lru_cache(maxsize=1)
def robot_data_dir() -> Path:
    """The ``robots/`` folder of the installed example-robot-data (or $EXAMPLE_ROBOT_DATA_DIR)."""
    env = os.environ.get("EXAMPLE_ROBOT_DATA_DIR")
    if env:
        return Path(env)
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise ModelError("example-robot-data is not installed (pip install example-robot-data)") from None
    for f in dist.files or []:
        parts = Path(f).parts
        if "robots" in parts and parts[-1].endswith(".urdf"):
            idx = parts.index("robots")
            return Path(dist.locate_file(Path(*parts[: idx + 1])))
    raise ModelError("example-robot-data is installed but ships no robots/ folder")


def resolve_urdf(ref: str | Path, base: Path | None = None) -> Path:
    """A URDF path from a file path, a shipped file name, or ``example-robot-data:NAME``."""
    text = str(ref)
    if text.startswith("example-robot-data:"):
        key = text.split(":", 1)[1]
        rel = ROBOT_DATA_ARMS.get(key, key)
        path = robot_data_dir() / rel
        if not path.is_file():
            raise ModelError(f"example-robot-data has no '{key}' (known: {', '.join(sorted(ROBOT_DATA_ARMS))})", file=path)
        return path
    path = Path(text)
    if not path.is_absolute() and not path.exists():
        shipped = (base or models_dir()) / path
        if shipped.exists():
            return shipped
    return path
