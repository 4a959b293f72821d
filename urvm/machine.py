"""The machine a figure was measured on: printed beside every timing (reports, benchmarks)."""

from __future__ import annotations

import os
import platform
from importlib import metadata

_PACKAGES = ("pin", "numpy", "numba", "scipy", "control", "cvxpy", "clarabel", "meshcat", "dask")


def describe() -> dict:
    """CPU model, cores, OS, Python, library versions, load average, BLAS core override."""
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions = {}
    for pkg in _PACKAGES:
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    return {
        "cpu": cpu, "cores": os.cpu_count(), "os": platform.platform(), "python": platform.python_version(),
        "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None, "versions": versions,
        "numpy": versions.get("numpy"), "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE"),
    }


def header() -> str:
    """Two lines for the top of a benchmark table."""
    d = describe()
    libs = ", ".join(f"{k} {v}" for k, v in d["versions"].items() if v)
    return f"machine: {d['cpu']}, {d['cores']} cores, Python {d['python']}, load {d['load_average']}\nlibraries: {libs}"
