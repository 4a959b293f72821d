"""Exception types of urvm.

Every error a user can cause with bad input is a :class:`UrvmError`. Its message names
the file, the body and the field involved where they are known, so that the command line
can print it as is, without a traceback.
"""

from __future__ import annotations


class UrvmError(Exception):
    """Base class of every error urvm raises on purpose."""


class ModelError(UrvmError):
    """A URDF, a hydrodynamic block or a system description is wrong.

    Parameters
    ----------
    message : str
        What is wrong, in words.
    file : str, optional
        The file the problem is in.
    body : str, optional
        The link, joint or frame concerned.
    field : str, optional
        The XML element or parameter concerned.
    """

    def __init__(self, message: str, *, file=None, body=None, field=None):
        self.file = None if file is None else str(file)
        self.body = body
        self.field = field
        where = []
        if self.file:
            where.append(f"file {self.file}")
        if body:
            where.append(f"body '{body}'")
        if field:
            where.append(f"field '{field}'")
        prefix = ", ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class SimulationError(UrvmError):
    """A simulation diverged (NaN, Inf, or a state beyond a physical bound)."""

    def __init__(self, message: str, *, time=None, state=None):
        self.time = time
        self.state = state
        super().__init__(message)


class ControllerError(UrvmError):
    """A controller was configured with invalid gains, weights or rates."""


class SynthesisError(ControllerError):
    """An H-infinity synthesis is infeasible, ill-posed, or its solver failed."""


class ScenarioError(UrvmError):
    """A scenario or campaign file is malformed or names an unknown field."""
