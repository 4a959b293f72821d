"""Finished H-infinity designs kept on disk, for a study that repeats its syntheses from one
process to the next (``urvm reproduce`` run twice designs the same controllers twice).

A design is stored under a key that is a SHA-256 of everything its numbers depend on: the
linear plant's matrices (their bytes), the synthesis options, the versions of Python, urvm,
NumPy, SciPy, python-control, cvxpy and Clarabel, and the source text of every module of
``urvm/control/hinf/``. Any change of these is another key, so a stored design is only ever
the one the same synthesis would give again; a store that cannot be read or written costs a
synthesis, never a number. What is stored is the finished :class:`HinfDesign` (the
controller, the plants, gamma and the solver's report, already judged by the synthesis); a
design loaded from the store says so in its ``design_report()`` (``design_store``).

The store is off unless a study turns it on (:func:`enabled`): a campaign whose samples each
change the model would otherwise fill it with designs nobody asks for twice. Where it lives:
``$URVM_CACHE_DIR/hinf-designs`` if that variable is set (``URVM_CACHE_DIR=off``: no store),
else ``$XDG_CACHE_HOME/urvm/hinf-designs``, else ``~/.cache/urvm/hinf-designs``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import os
import pickle
import platform
import tempfile
from pathlib import Path

__all__ = ["enabled", "is_enabled", "key", "load", "save", "store_dir"]

_enabled = 0
_sources_digest: str | None = None


@contextlib.contextmanager
def enabled():
    """Within the block, :func:`urvm.control.hinf.controller.design_hinf_cached` reads and
    writes the store (nested blocks are fine)."""
    global _enabled
    _enabled += 1
    try:
        yield
    finally:
        _enabled -= 1


def is_enabled() -> bool:
    return _enabled > 0 and store_dir() is not None


def store_dir() -> Path | None:
    """The store's folder (not created here); None when ``URVM_CACHE_DIR`` is ``off``."""
    root = os.environ.get("URVM_CACHE_DIR")
    if root is not None:
        if root.strip().lower() in ("", "off", "none", "0"):
            return None
        return Path(root) / "hinf-designs"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "urvm" / "hinf-designs"


def _versions() -> tuple:
    import importlib.metadata as md

    import numpy
    import scipy

    import urvm

    def version(dist):
        try:
            return md.version(dist)
        except md.PackageNotFoundError:
            return None

    return (platform.python_version(), urvm.__version__, numpy.__version__, scipy.__version__,
            version("control"), version("cvxpy"), version("clarabel"))


def _sources() -> str:
    """SHA-256 of the synthesis code itself (every module of this package, in name order)."""
    global _sources_digest
    if _sources_digest is None:
        h = hashlib.sha256()
        for path in sorted(Path(__file__).parent.glob("*.py")):
            h.update(path.name.encode())
            h.update(path.read_bytes())
        _sources_digest = h.hexdigest()
    return _sources_digest


def key(G_arrays, options) -> str:
    """The key of a design: ``G_arrays`` the plant's (A, B, C, D) as nested tuples of floats,
    ``options`` the synthesis options as sorted ``(name, value)`` pairs."""
    import numpy as np

    h = hashlib.sha256()
    for M in G_arrays:
        a = np.ascontiguousarray(np.asarray(M, dtype=np.float64))
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    h.update(repr(tuple(options)).encode())
    h.update(repr(_versions()).encode())
    h.update(_sources().encode())
    return h.hexdigest()


def load(k: str):
    """The stored design of key ``k`` (marked as loaded), or None."""
    folder = store_dir()
    if folder is None:
        return None
    path = folder / f"{k}.pkl"
    try:
        with open(path, "rb") as f:
            stored_key, design = pickle.load(f)
    except Exception:  # noqa: BLE001 - absent, unreadable or from another layout: synthesize
        return None
    if stored_key != k:
        return None
    return dataclasses.replace(design, stored=str(path))


def save(k: str, design) -> None:
    """Store ``design`` under ``k`` (written to a temporary file, then renamed: a reader never
    sees half a file); a store that cannot be written is left alone."""
    folder = store_dir()
    if folder is None:
        return
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            pickle.dump((k, design), f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, folder / f"{k}.pkl")
    except Exception:  # noqa: BLE001 - a read-only or full disk: the next run synthesizes again
        with contextlib.suppress(Exception):
            os.unlink(tmp)
