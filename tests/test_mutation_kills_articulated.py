"""The coupling predictor's feedforward mode refuses a vehicle body it cannot accelerate
(urvm.dynamics.articulated, the kernel's mode 2 in urvm/dynamics/_aba_kernel.py): mutation
testing found that no test gave that mode a vehicle inertia that is not positive definite
(docs/develop.md, "Mutation testing")."""

from __future__ import annotations

import numpy as np
import pytest

import urvm
from urvm.dynamics import articulated
from urvm.errors import SimulationError


def test_the_feedforward_mode_refuses_a_vehicle_body_without_inertia():
    """predict_feedforward's docstring: ``nu_dot* = M_v^-1 (u - p_v)`` with ``M_v`` the vehicle
    body's own rigid inertia plus added mass. With ``M_v = 0`` there is no such acceleration: the
    kernel's contract ("returns False when an articulated inertia is not positive definite") makes
    it a SimulationError, not a number. The full system (arms included, the slot of joint 1) is
    untouched, so forward dynamics still solve: only the vehicle-alone slot is refused."""
    system = urvm.load_system("paper")
    predictor = articulated.CouplingPredictor(system)
    q, v = system.neutral(), np.zeros(system.nv)
    predictor._args[3][-1] = 0.0  # the last slot: the vehicle body alone, no rigid inertia ...
    predictor._args[4][-1] = 0.0  # ... and no added mass
    qdd, _ = predictor.predict(q, v, np.zeros(system.nv))
    assert np.all(np.isfinite(qdd))
    with pytest.raises(SimulationError, match="not positive definite"):
        predictor.predict_feedforward(q, v, np.zeros(6), np.zeros(system.nv - 6))
