"""Thrusters: first-order lag, allocation, direction-preserving saturation."""

from __future__ import annotations

import numpy as np
import pytest

import urvm
from urvm.actuators.thrusters import ThrusterArray, WrenchActuator, allocate
from urvm.sim.simulator import simulate


def test_first_order_lag_reaches_63_percent_at_the_time_constant():
    # Closed form: step response 1 - exp(-t/T); at t = T it is 1 - 1/e = 0.632.
    system = urvm.load_system("workclass-rov").with_options(hydrodynamics=False, gravity=False)
    T = 0.07
    act = WrenchActuator(time_constant=T)
    result = simulate(system, 0.21, dt=0.0035, actuator=act, wrench_cmd=np.array([100.0, 0, 0, 0, 0, 0]))
    i = int(round(T / 0.0035))
    # Tolerance 1e-6: RK4 at h = T/20 has a local error ~ (h/T)^5/120.
    assert result.wrench_body[i, 0] / 100.0 == pytest.approx(1 - np.exp(-1), abs=1e-6)
    assert result.wrench_body[-1, 0] / 100.0 == pytest.approx(1 - np.exp(-3), abs=1e-6)


def test_allocation_reproduces_achievable_wrenches():
    thr = urvm.load_system("paper").thrusters
    arr = ThrusterArray(thr)
    assert arr.rank == 6
    rng = np.random.default_rng(0)
    for _ in range(20):
        w = rng.normal(size=6) * [300, 300, 300, 100, 100, 100]
        f = arr.command(w)
        assert np.all(f <= thr.max_thrust + 1e-9) and np.all(f >= thr.min_thrust - 1e-9)
        np.testing.assert_allclose(arr.wrench(f), w, atol=1e-8)  # small enough: not saturated


def test_saturation_keeps_the_wrench_direction():
    thr = urvm.load_system("paper").thrusters
    w = np.array([50000.0, 2000.0, -30000.0, 500.0, 0.0, 800.0])
    f = allocate(thr.allocation, w, thr.min_thrust, thr.max_thrust)
    produced = thr.allocation @ f
    assert np.max(f) <= thr.max_thrust.max() + 1e-9 and np.min(f) >= thr.min_thrust.min() - 1e-9
    assert np.isclose(np.abs(f).max(), 2000.0)  # at least one thruster at its limit
    cos = produced @ w / (np.linalg.norm(produced) * np.linalg.norm(w))
    assert cos == pytest.approx(1.0, abs=1e-12)


def test_thruster_array_drives_the_vehicle():
    system = urvm.load_system("workclass-rov")
    arr = ThrusterArray(system.thrusters)
    result = simulate(system, 2.0, dt=0.02, actuator=arr, wrench_cmd=np.array([500.0, 0, 0, 0, 0, 0]))
    assert result.thrust is not None and result.thrust.shape[1] == 8
    assert result.v[-1, 0] > 0.05  # surges forward
