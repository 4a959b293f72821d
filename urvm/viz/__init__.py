"""Visualisation of urvm systems and results with meshcat.

* :func:`record_replay` writes one self-contained HTML file that plays a result offline.
* :class:`LiveViewer` streams states to a meshcat server while a simulation runs
  (hook: ``viewer.update(t, q, v)``).
* :mod:`urvm.viz.meshcat_scene` builds the scene both use (one root transform from the NED
  world to meshcat's z-up display, sea floor, trail, wrench arrows).

This package is the seam behind which meshcat sits: nothing else in urvm imports it.
See docs/replays.md.
"""

from __future__ import annotations

from .live import LiveViewer
from .meshcat_scene import COLORS, ROOT, Scales, SceneOptions, UvmsScene, auto_scales
from .replay import ReplayInfo, record_replay

__all__ = [
    "COLORS",
    "LiveViewer",
    "ROOT",
    "ReplayInfo",
    "Scales",
    "SceneOptions",
    "UvmsScene",
    "auto_scales",
    "record_replay",
]
