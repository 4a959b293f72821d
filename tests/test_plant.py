"""The plant's equations of motion against closed forms, Pinocchio, Fossen's model and
conservation laws. Each expected value says where it comes from."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import urvm
from urvm.sim.simulator import simulate

from conftest import box_vehicle_fossen_params, random_state, vehicle_urdf

G = 9.80665


def test_hydrodynamics_off_equals_pinocchio_aba(box_arm_system):
    # Reference: Pinocchio's ABA (an independent recursive algorithm) on the same model.
    # Tolerance 1e-10: both are exact to rounding; the mass matrix is ~1e2, so 1e-10 is ~1e-12 relative.
    dry = box_arm_system.with_options(hydrodynamics=False)
    for seed in range(5):
        q, v = random_state(dry, seed)
        tau = np.random.default_rng(seed + 10).normal(size=dry.nv) * 10
        expected = pin.aba(dry.model, dry.model.createData(), q, v, tau)
        np.testing.assert_allclose(dry.forward_dynamics(q, v, tau), expected, atol=1e-10, rtol=0)


def test_forward_and_inverse_dynamics_are_inverse(box_arm_system):
    # Closed form: inverse_dynamics(forward_dynamics(tau)) == tau. Residual <= 1e-9 (issue #2).
    system = box_arm_system.with_options(current_N=(0.3, -0.2, 0.1))
    for seed in range(5):
        q, v = random_state(system, seed)
        tau = np.random.default_rng(seed).normal(size=system.nv) * 20
        qdd = system.forward_dynamics(q, v, tau)
        assert np.abs(system.inverse_dynamics(q, v, qdd) - tau).max() <= 1e-9


def test_mass_matrix_is_rigid_plus_added(box_arm_system):
    # M_total = M_rigid + sum J^T M_A J is symmetric positive definite (kinetic energy form).
    q, _ = random_state(box_arm_system, 3)
    M = box_arm_system.mass_matrix(q)
    np.testing.assert_allclose(M, M.T, atol=1e-12)
    assert np.linalg.eigvalsh(M)[0] > 0
    M_dry = box_arm_system.with_options(added_mass=False).mass_matrix(q)
    assert np.linalg.eigvalsh(M - M_dry)[0] > -1e-9  # added mass only adds inertia


def _fossen_vehicle_acceleration(q, nu, tau, *, m, I_B, M_A, D_l, D_q, W, Bf, r_g, r_b):
    """Fossen (2011) six-DOF model written out independently:
    (M_RB + M_A) nu_dot + C_RB(nu) nu + C_A(nu) nu + D(nu) nu + g(eta) = tau,
    M_RB Eq. 3.44, C_RB Eq. 3.57 (Lagrangian parametrization), C_A Eq. 6.43,
    D = D_l + D_q |nu| (Eq. 6.59-6.61, diagonal), g(eta) Eq. 4.6 (ZYX Euler angles)."""

    def S(a):
        return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])

    M_RB = np.block([[m * np.eye(3), -m * S(r_g)], [m * S(r_g), I_B]])

    def C_of(M, nu):
        n1, n2 = nu[:3], nu[3:]
        a1 = M[:3, :3] @ n1 + M[:3, 3:] @ n2
        a2 = M[3:, :3] @ n1 + M[3:, 3:] @ n2
        return np.block([[np.zeros((3, 3)), -S(a1)], [-S(a1), -S(a2)]])

    x, y, z, w = q[3:7]
    phi = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    theta = np.arcsin(2 * (w * y - z * x))
    sphi, cphi, sth, cth = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    xg, yg, zg = r_g
    xb, yb, zb = r_b
    g = np.array(
        [
            (W - Bf) * sth,
            -(W - Bf) * cth * sphi,
            -(W - Bf) * cth * cphi,
            -(yg * W - yb * Bf) * cth * cphi + (zg * W - zb * Bf) * cth * sphi,
            (zg * W - zb * Bf) * sth + (xg * W - xb * Bf) * cth * cphi,
            -(xg * W - xb * Bf) * cth * sphi - (yg * W - yb * Bf) * sth,
        ]
    )
    D = D_l + D_q @ np.diag(np.abs(nu))
    rhs = tau - C_of(M_RB, nu) @ nu - C_of(M_A, nu) @ nu - D @ nu - g
    return np.linalg.solve(M_RB + M_A, rhs)


def test_vehicle_alone_matches_fossen(write_urdf):
    # Reference: Fossen (2011) ch. 3, 4, 6, written out in the test above. The URDF block is in
    # the SNAME (FRD) body convention, so its numbers enter Fossen's model as they are; the
    # inertia and the centre of buoyancy are in the ROS link frame, turned by pi about x here.
    system = urvm.load_system(vehicle=write_urdf(vehicle_urdf()))
    params = box_vehicle_fossen_params(G)
    for seed in range(6):
        q, v = random_state(system, seed, speed=0.8)
        tau = np.random.default_rng(seed).normal(size=6) * 50
        expected = _fossen_vehicle_acceleration(q, v, tau, **params)
        # Tolerance: both are exact; 1e-9 absolute on accelerations of order 1.
        np.testing.assert_allclose(system.forward_dynamics(q, v, tau), expected, atol=1e-9, rtol=0)


def test_energy_and_momentum_conserved_without_dissipation(box_arm_system):
    # Conservation laws: with no damping, gravity, buoyancy or current, the kinetic energy of
    # bodies + fluid (1/2 v^T M_total v) and the total momentum (rigid + fluid impulse, world
    # frame) are constant (Kirchhoff's equations; Lamb 1932 Art. 124). Drift bound 1e-6 (issue #2)
    # over 10 s; RKMK4 at dt = 2 ms keeps it near 1e-9.
    system = box_arm_system.with_options(damping=False, gravity=False, buoyancy=False)
    q0, v0 = random_state(system, 7, speed=0.5)
    E0 = system.kinetic_energy(q0, v0)
    h0 = system.momentum_N(q0, v0)
    result = simulate(system, 10.0, dt=0.002, q0=q0, v0=v0, record_every=500)
    for q, v in zip(result.q, result.v):
        assert abs(system.kinetic_energy(q, v) - E0) / E0 <= 1e-6
        np.testing.assert_allclose(system.momentum_N(q, v), h0, atol=1e-6 * np.abs(h0).max())
    assert np.abs(result.v[-1] - v0).max() > 1e-2  # it really moved


def test_quaternion_stays_unit_and_integration_is_fourth_order(box_arm_system):
    # RKMK4 (Munthe-Kaas 1998) is 4th order: halving dt divides the error by about 16.
    system = box_arm_system.with_options(damping=False, gravity=False, buoyancy=False)
    q0, v0 = random_state(system, 2, speed=1.0)
    ref = simulate(system, 1.0, dt=0.0025, q0=q0, v0=v0)
    errs = []
    for dt in (0.04, 0.02):
        r = simulate(system, 1.0, dt=dt, q0=q0, v0=v0)
        errs.append(np.linalg.norm(pin.difference(system.model, r.q[-1], ref.q[-1])))
        np.testing.assert_allclose(np.linalg.norm(r.q[:, 3:7], axis=1), 1.0, atol=1e-12)
    assert errs[0] / errs[1] > 10.0


def test_neutral_centred_body_stays_at_rest(write_urdf):
    # Closed form: weight = buoyancy at the same point -> no restoring force, no motion.
    system = urvm.load_system(vehicle=write_urdf(vehicle_urdf(neutral=1, cob=(0, 0, 0))))
    q0 = system.neutral()
    q0[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.2, -0.1, 0.5)).coeffs()
    np.testing.assert_allclose(system.forward_dynamics(q0, np.zeros(6), np.zeros(6)), 0.0, atol=1e-12)
    result = simulate(system, 5.0, dt=0.05, q0=q0)
    np.testing.assert_allclose(result.v, 0.0, atol=1e-12)


def test_buoyant_body_rises_at_terminal_speed(write_urdf):
    # Closed form: steady heave with (B - W) = d_l w + d_q w^2 (Fossen 2011, Eq. 6.59-6.61),
    # diagonal added mass so that no Munk moment turns the body.
    volume = 0.12
    text = vehicle_urdf(volume=volume, cob=(0, 0, 0), added_mass=np.diag([40, 60, 90, 5, 8, 3.0]), inertia=(10, 0, 0, 14, 0, 12))
    system = urvm.load_system(vehicle=write_urdf(text))
    net = (1028.0 * volume - 100.0) * G
    d_l, d_q = 40.0, 90.0
    w_terminal = (-d_l + np.sqrt(d_l**2 + 4 * d_q * net)) / (2 * d_q)
    result = simulate(system, 30.0, dt=0.05)
    w = -result.v[-1, 2]  # rising: body z (down) velocity is negative
    assert w == pytest.approx(w_terminal, rel=1e-6)
    assert result.position[-1, 2] < -1.0


def test_junction_wrench_at_rest_is_weight_minus_buoyancy(box_arm_system):
    # Statics: with v = 0 and qdd = 0 the arm hangs on the vehicle with its weight minus its
    # buoyancy, each at its own centre; moments about the mount point.
    system = box_arm_system
    q = system.neutral()
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.3, -0.2, 1.0)).coeffs()
    R_NB = pin.Quaternion(q[3:7]).toRotationMatrix()
    e_down = R_NB.T @ np.array([0, 0, 1.0])
    arm = system.arms[0]
    p_mount = system.model.frames[arm.mount_frame_id].placement.translation
    force, moment = np.zeros(3), np.zeros(3)
    for body in system.bodies:
        if body.owner != "arm":
            continue
        f_w = body.mass * G * e_down
        force += f_w
        moment += np.cross(body.com_B - p_mount, f_w)
        if body.volume > 0:
            f_b = -body.rho * body.volume * G * e_down
            force += f_b
            moment += np.cross(body.cob_B - p_mount, f_b)
    W = system.junction_wrenches(q, np.zeros(system.nv), np.zeros(system.nv))[0]
    np.testing.assert_allclose(W[:3], force, atol=1e-9)
    np.testing.assert_allclose(W[3:], moment, atol=1e-9)


def test_junction_wrench_closes_the_vehicle_newton_euler_balance(box_arm_system):
    # Newton-Euler of the vehicle body alone (Fossen's model with the vehicle's own figures):
    # M_v nu_dot + C_v nu + D_v nu + g_v = tau_B + junction wrench moved to the body origin.
    system = box_arm_system
    params = box_vehicle_fossen_params(G)
    p_mount = system.model.frames[system.arms[0].mount_frame_id].placement.translation
    for seed in range(4):
        q, v = random_state(system, seed, speed=0.6)
        tau = np.random.default_rng(seed).normal(size=system.nv) * 30
        qdd = system.forward_dynamics(q, v, tau)
        W = system.junction_wrenches(q, v, qdd)[0]
        W_origin = np.concatenate([W[:3], W[3:] + np.cross(p_mount, W[:3])])
        nu_dot = _fossen_vehicle_acceleration(q, v[:6], tau[:6] + W_origin, **params)
        np.testing.assert_allclose(nu_dot, qdd[:6], atol=1e-8)


def test_a_run_past_its_time_budget_stops_with_a_named_error():
    # 1e-6 s of wall clock cannot hold one RKMK4 step (about 0.1 ms): the run stops at the first
    # check and says where it was; a budget that is no number of seconds is refused.
    import urvm
    from urvm.errors import SimulationError
    from urvm.sim.simulator import simulate

    system = urvm.load_system("paper")
    with pytest.raises(SimulationError, match=r"time budget of 1e-06 s .* at t = 0\.0200 s of 5 s simulated") as err:
        simulate(system, 5.0, dt=0.02, joint_torque=[40.0, 0.0, 0.0], timeout_s=1e-6)
    assert err.value.time == pytest.approx(0.02)
    assert simulate(system, 0.1, dt=0.02, timeout_s=60.0).t[-1] == pytest.approx(0.1)
    with pytest.raises(SimulationError, match="timeout_s must be a positive"):
        simulate(system, 0.1, timeout_s=0.0)
