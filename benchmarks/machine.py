"""Describe the machine next to every benchmark figure (the package's own description)."""

from urvm.machine import describe, header

__all__ = ["describe", "header"]
