"""Describe the machine next to every benchmark figure."""

from __future__ import annotations

import os
import platform
from importlib import metadata


def describe() -> dict:
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions = {}
    for pkg in ("pin", "numpy", "scipy", "control", "cvxpy", "clarabel", "meshcat"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {
        "cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform(),
        "load_average": load, "versions": versions,
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE"),
    }


def header() -> str:
    d = describe()
    v = ", ".join(f"{k} {val}" for k, val in d["versions"].items() if val)
    return f"machine: {d['cpu']}, {d['cores']} cores, Python {d['python']}, load {d['load_average']}\nlibraries: {v}"
