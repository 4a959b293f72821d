"""Actuators of the vehicle: thrusters with first-order lag, allocation and saturation.

Two actuators share one interface (``n`` channels, a state of ``n`` actual outputs):

* :class:`WrenchActuator` — the paper's simple case: a 6-DOF body wrench applied at the body
  origin (the centre of mass), each axis with its own first-order lag.
* :class:`ThrusterArray` — thrusters at their frames: a commanded body wrench is allocated to
  thrust commands by the pseudo-inverse, saturated keeping the wrench direction, and each
  thrust follows its command with a first-order lag.

The state is integrated by the simulator together with the plant; ``derivative`` gives
``d/dt state = (command - state) / T`` (first-order lag, step response ``1 - exp(-t/T)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from urvm.errors import ModelError


def allocate(B: np.ndarray, wrench: np.ndarray, f_min: np.ndarray, f_max: np.ndarray, B_pinv: np.ndarray | None = None) -> np.ndarray:
    """Thrusts that produce ``wrench``, saturated without turning the wrench.

    The minimum-norm solution ``f = B^+ w`` is scaled down by the one factor ``s <= 1`` that
    brings every thrust inside ``[f_min, f_max]``: the produced wrench is then ``s w``, same
    direction, smaller magnitude (direction-preserving saturation). An unachievable component
    (outside the range of ``B``) is dropped by the pseudo-inverse as a least-squares fit.
    """
    f = (np.linalg.pinv(B) if B_pinv is None else B_pinv) @ wrench
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(f > f_max, f_max / f, np.where(f < f_min, f_min / f, 1.0))
    s = float(np.min(ratio, initial=1.0))
    return f * max(s, 0.0)


@dataclass(frozen=True)
class WrenchActuator:
    """A body wrench at the centre of mass with a first-order lag per axis.

    Parameters
    ----------
    time_constant : float or (6,) array
        Lag of each axis, s (the paper: 0.07).
    max_wrench : (6,) array, optional
        Symmetric saturation per axis, N and N m (``inf``: none).
    """

    time_constant: np.ndarray | float = 0.07
    max_wrench: np.ndarray | None = None

    def __post_init__(self):
        T = np.broadcast_to(np.asarray(self.time_constant, dtype=float), (6,)).copy()
        if np.any(~np.isfinite(T)) or np.any(T <= 0):
            raise ModelError(f"time constants must be finite and positive, got {T}", field="time_constant")
        object.__setattr__(self, "time_constant", T)
        object.__setattr__(self, "_rate", 1.0 / T)
        m = np.full(6, np.inf) if self.max_wrench is None else np.broadcast_to(np.asarray(self.max_wrench, float), (6,)).copy()
        if np.any(m <= 0):
            raise ModelError("max_wrench must be positive", field="max_wrench")
        object.__setattr__(self, "max_wrench", m)

    n = 6

    def command(self, wrench_cmd: np.ndarray) -> np.ndarray:
        """Channel commands from a commanded body wrench (saturated per axis)."""
        return np.clip(wrench_cmd, -self.max_wrench, self.max_wrench)

    def derivative(self, state: np.ndarray, command: np.ndarray) -> np.ndarray:
        """``(command - state) / T`` per axis."""
        return (command - state) * self._rate

    def wrench(self, state: np.ndarray) -> np.ndarray:
        """Body wrench the actuator applies, body frame about the body origin."""
        return state

    def initial_state(self) -> np.ndarray:
        return np.zeros(6)


class ThrusterArray:
    """Thrusters of a System: allocation, saturation and a first-order lag each."""

    def __init__(self, thrusters, time_constant: float | None = None):
        if thrusters is None or len(thrusters) == 0:
            raise ModelError("the system has no thrusters (use a WrenchActuator)", field="thrusters")
        self.thrusters = thrusters
        self.B = np.asarray(thrusters.allocation)
        self.B_pinv = np.linalg.pinv(self.B)
        self.f_min = np.asarray(thrusters.min_thrust, float)
        self.f_max = np.asarray(thrusters.max_thrust, float)
        T = thrusters.time_constant if time_constant is None else np.full(len(thrusters), float(time_constant))
        self.time_constant = np.asarray(T, float)
        self.n = len(thrusters)
        self.rank = int(np.linalg.matrix_rank(self.B))

    def command(self, wrench_cmd: np.ndarray) -> np.ndarray:
        return allocate(self.B, wrench_cmd, self.f_min, self.f_max, self.B_pinv)

    def derivative(self, state, command):
        return (command - state) / self.time_constant

    def wrench(self, state):
        return self.B @ state

    def initial_state(self):
        return np.zeros(self.n)
