"""Prescribed joint motion: the joints follow a given motion and the free vehicle responds."""

from __future__ import annotations

import numpy as np

from urvm.sim.simulator import simulate

from conftest import random_state


def test_prescribed_accelerations_are_consistent_with_forward_dynamics(box_arm_system):
    # Closed form: applying the joint torques that the prescribed motion needs, the free plant's
    # forward dynamics gives back the same accelerations (one system of equations, two partitions).
    system = box_arm_system
    for seed in range(3):
        q, v = random_state(system, seed)
        qdd_j = np.random.default_rng(seed).normal(size=system.n_joints)
        wrench = np.random.default_rng(seed + 5).normal(size=6) * 10
        qdd, tau_j = system.forward_dynamics_prescribed(q, v, qdd_j, wrench)
        np.testing.assert_allclose(qdd[6:], qdd_j)
        np.testing.assert_allclose(system.forward_dynamics(q, v, np.concatenate([wrench, tau_j])), qdd, atol=1e-9)


def test_zero_joint_motion_equals_the_free_plant_holding_the_arm(box_arm_system):
    # With the joints held still, the prescribed-motion run equals a free-plant run in which the
    # arm applies, at every instant, the torques that hold it (recorded by the first run).
    system = box_arm_system
    q0 = system.neutral()
    q0[7:] = [0.4, -0.3]
    hold = lambda t: (np.array([0.4, -0.3]), np.zeros(2), np.zeros(2))  # noqa: E731
    prescribed = simulate(system, 2.0, dt=0.01, q0=q0, joint_motion=hold)
    assert np.allclose(prescribed.q[:, 7:], [0.4, -0.3])
    from scipy.interpolate import CubicSpline

    torque = CubicSpline(prescribed.t, prescribed.tau_joint)
    free = simulate(system, 2.0, dt=0.01, q0=q0, joint_torque=lambda t: torque(t))
    # Tolerance: the recorded torque is interpolated by a cubic spline between steps (measured
    # errors 1e-10 m and 4e-8 rad at dt = 0.01 s, falling with dt^3 to dt^4).
    np.testing.assert_allclose(free.q[:, :3], prescribed.q[:, :3], atol=1e-8)
    np.testing.assert_allclose(free.q[:, 7:], prescribed.q[:, 7:], atol=1e-6)
    assert np.abs(prescribed.q[-1, :3] - q0[:3]).max() > 1e-3  # the vehicle did move (buoyancy, CoB offset)
