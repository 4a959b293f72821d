"""Properties of the plant (urvm.dynamics.plant, urvm.dynamics.hydro_table) that mutation
testing found unpinned (docs/develop.md, "Mutation testing"). The plant's two engines read
the same hydrodynamic table, so a wrong line there moves both: these tests compare against an
independent model (the vehicle alone, the fluid switched off) instead.
"""

from __future__ import annotations

import numpy as np
import pytest

import urvm
from tests.conftest import DATA, random_state


def _fluid_mass(system, q):
    """The fluid's share of the mass matrix: M(q) minus the same system with no hydrodynamics."""
    return system.mass_matrix(q) - system.with_options(hydrodynamics=False).mass_matrix(q)


def test_without_arm_hydrodynamics_only_the_vehicle_carries_added_mass(box_arm_system):
    # arm_hydrodynamics=False: "arm links get no hydrodynamic force at all" (HydroOptions). The
    # fluid's share of M is then J_B^T M_A,B J_B of the vehicle alone: zero in the arm joints'
    # rows and columns, and in the vehicle block equal to the added mass of the vehicle loaded
    # without any arm (the free-flyer's Jacobian is the identity in the body frame). 1e-9
    # relative: the same numbers through two model builds.
    no_arm_fluid = box_arm_system.with_options(arm_hydrodynamics=False)
    vehicle = urvm.load_system(vehicle=DATA / "box_vehicle.urdf")
    M_A_vehicle = _fluid_mass(vehicle, vehicle.neutral())[:6, :6]
    assert np.abs(M_A_vehicle).max() > 10.0  # kg: the test vehicle's added mass is 40-90 kg on the diagonal
    for seed in range(3):
        q, _ = random_state(no_arm_fluid, seed)
        F = _fluid_mass(no_arm_fluid, q)
        scale = np.abs(F).max()
        np.testing.assert_allclose(F[6:, :], 0.0, atol=1e-9 * scale)
        np.testing.assert_allclose(F[:, 6:], 0.0, atol=1e-9 * scale)
        np.testing.assert_allclose(F[:6, :6], M_A_vehicle, rtol=1e-9, atol=1e-9 * scale)
    # with the arm's hydrodynamics on, the arm joints do see added mass (the contrast)
    q, _ = random_state(box_arm_system, 0)
    assert np.abs(_fluid_mass(box_arm_system, q)[6:, 6:]).max() > 1e-6


def test_the_system_names_its_arms_and_holds_its_collision_geometry():
    # the arms are named as loaded (their dict's "name"); the collision model is the URDFs'
    # collision geometry (Pinocchio's GeometryModel: box_vehicle.urdf and arm2.urdf have some)
    import pinocchio as pin

    s = urvm.load_system(vehicle=DATA / "box_vehicle.urdf",
                         arms=[dict(urdf=DATA / "arm2.urdf", mount_frame="arm_mount", name="left")])
    assert s.arm_names == ("left",)
    assert isinstance(s.collision_model, pin.GeometryModel) and s.collision_model.ngeoms > 0


def test_kinetic_energy_and_momentum_of_a_surging_vehicle():
    # The test vehicle (tests/data/box_vehicle.urdf: 100 kg, surge added mass X_udot = 40 kg, the
    # first entry of tests/conftest.py's BOX_ADDED_MASS; its x axis is forward in both ROS and
    # Fossen's conventions) surging at 2 m/s, level, at rest otherwise: the fluid's impulse of a
    # surge also has the sway, heave and moment entries of the added mass's first column, but
    # the energy is 1/2 (m + X_udot) u^2 = 280 J and the surge momentum (m + X_udot) u = 280 N s
    # (Fossen 2011, Eq. 6.2 and 6.15). 1e-9 relative.
    vehicle = urvm.load_system(vehicle=DATA / "box_vehicle.urdf")
    q, v = vehicle.neutral(), np.array([2.0, 0, 0, 0, 0, 0])
    assert vehicle.kinetic_energy(q, v) == pytest.approx(0.5 * (100.0 + 40.0) * 2.0**2, rel=1e-9)
    assert vehicle.momentum_N(q, v)[0] == pytest.approx((100.0 + 40.0) * 2.0, rel=1e-9)


def _element(joint, buoyancy_mass, cob):
    """A hydro element with buoyancy only, in its joint's frame (the fields HydroTable reads)."""
    from types import SimpleNamespace

    zero = np.zeros((6, 6))
    return SimpleNamespace(joint=joint, X_ej=np.eye(6), added_mass=zero, linear_damping=zero, quadratic_damping=zero,
                           linear_damping_forward_speed=zero, buoyancy_mass=buoyancy_mass, cob_j=np.asarray(cob, float))


def test_the_centre_of_buoyancy_is_the_volume_weighted_centroid_however_small():
    # Two volumes on one body buoy at their displaced-mass-weighted centroid (Archimedes: the
    # buoyancy of the union is the sum of the parts, its moment the sum of their moments):
    # (0.3 (0.1, 0, 0) + 0.1 (-0.1, 0.2, 0)) / 0.4 = (0.05, 0.05, 0) m. Displaced masses well
    # below 1 kg (a small link), exact to round-off.
    from urvm.dynamics.hydro_table import HydroOptions, HydroTable

    table = HydroTable([_element(1, 0.3, [0.1, 0.0, 0.0]), _element(1, 0.1, [-0.1, 0.2, 0.0]),
                        _element(2, 0.0, [0.0, 0.0, 0.0])], HydroOptions())
    np.testing.assert_allclose(table.rhoV, [0.4, 0.0], rtol=1e-15)
    np.testing.assert_allclose(table.cob, [[0.05, 0.05, 0.0], [0.0, 0.0, 0.0]], rtol=1e-12, atol=1e-15)


def test_forward_speed_damping_acts_in_its_element_frame():
    # An element whose frame is turned 30 deg about z from its joint's (X = diag(R, R), a motion
    # transform) with forward-speed damping only: in its own frame the force is
    # F_e = -u_e D_lfs nu_e with nu_e = X nu (HydroTable's docstring, UUV Simulator's Eq.), and a
    # force goes back to the joint frame with X^T (the dual of a motion transform), so the
    # power is the same in both frames: F . nu = F_e . nu_e. 1e-12 relative.
    from urvm.dynamics.hydro_table import HydroOptions, HydroTable

    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    X = np.zeros((6, 6))
    X[:3, :3] = X[3:, 3:] = R
    D = np.diag([3.0, 5.0, 7.0, 0.5, 0.7, 0.9])
    D[0, 1] = 1.5  # not symmetric, not commuting with X
    e = _element(1, 0.0, [0.0, 0.0, 0.0])
    e.X_ej, e.linear_damping_forward_speed = X, D
    table = HydroTable([e], HydroOptions())
    nu = np.array([0.8, -0.4, 0.3, 0.2, -0.1, 0.25])
    F = table.forces(nu[None, :], np.zeros((1, 6)), np.eye(3)[None, :, :])[0]
    nu_e = X @ nu
    F_e = -nu_e[0] * (D @ nu_e)
    np.testing.assert_allclose(F, X.T @ F_e, rtol=1e-12, atol=1e-14)
    assert F @ nu == pytest.approx(F_e @ nu_e, rel=1e-12)


def test_system_data_is_this_threads_pinocchio_data_after_an_evaluation():
    """``System.data``: the Pinocchio data of this thread's workspace, as the last evaluation left
    it (its docstring). After the reference engine's forward dynamics at a configuration whose
    vehicle sits at p_N = (1, 2, 3), the root joint's placement there is that translation (the
    kinematics Pinocchio ran for the evaluation)."""
    import pinocchio as pin

    system = urvm.load_system("paper").with_engine("reference")
    q = system.neutral()
    q[:3] = (1.0, 2.0, 3.0)
    system.forward_dynamics(q, np.zeros(system.nv), np.zeros(system.nv))
    data = system.data
    assert isinstance(data, pin.Data) and data is system.workspace().data
    np.testing.assert_allclose(data.oMi[1].translation, [1.0, 2.0, 3.0], atol=1e-12)


def test_linear_damping_acts_in_its_element_frame_and_scales_with_damping_scale():
    # An element placed off its joint's origin and turned (X = the action matrix of an SE(3)
    # placement, Pinocchio's toActionMatrix: X^T X is not I) with linear damping only. In its
    # own frame the force is F_e = -D nu_e, nu_e = X nu (Fossen 2011, Eq. 6.59); it goes back to
    # the joint frame with X^T (HydroElement's docstring: the dual of a motion transform), so the
    # power is the same in both frames. damping_scale multiplies every damping matrix
    # (HydroOptions): the force of 1.2 is 1.2 times it. 1e-12 relative (a few products).
    import pinocchio as pin

    from urvm.dynamics.hydro_table import HydroOptions, HydroTable

    X = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([0.4, -0.3, 0.2])).toActionMatrix()
    assert not np.allclose(X.T @ X, np.eye(6))
    D = np.diag([30.0, 50.0, 70.0, 5.0, 7.0, 9.0])
    D[0, 1], D[4, 2] = 15.0, -2.0  # not symmetric, not commuting with X
    e = _element(1, 0.0, [0.0, 0.0, 0.0])
    e.X_ej, e.linear_damping = X, D
    nu = np.array([0.8, -0.4, 0.3, 0.2, -0.1, 0.25])
    nu_e = X @ nu
    F_e = -D @ nu_e
    for scale in (1.0, 1.2):
        table = HydroTable([e], HydroOptions(damping_scale=scale))
        F = table.forces(nu[None, :], np.zeros((1, 6)), np.eye(3)[None, :, :])[0]
        np.testing.assert_allclose(F, scale * X.T @ F_e, rtol=1e-12, atol=1e-12 * np.abs(F_e).max())
        assert F @ nu == pytest.approx(scale * F_e @ nu_e, rel=1e-12)


def test_added_mass_acts_in_its_element_frame_and_scales_with_added_mass_scale():
    # The same placement with an added mass only, the body at rest (no Coriolis term): in the
    # element frame the force is -M_A a_e with a_e = X a (Fossen 2011, Eq. 6.42's inertia
    # term), back in the joint frame X^T of it; added_mass_scale multiplies every added-mass
    # matrix (HydroOptions), so 1.2 gives 1.2 times the force. 1e-12 relative.
    import pinocchio as pin

    from urvm.dynamics.hydro_table import HydroOptions, HydroTable

    X = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([0.4, -0.3, 0.2])).toActionMatrix()
    M_A = np.diag([20.0, 30.0, 40.0, 2.0, 3.0, 4.0])
    M_A[0, 4] = M_A[4, 0] = 1.5  # symmetric (an added mass is), coupling surge and pitch
    e = _element(1, 0.0, [0.0, 0.0, 0.0])
    e.X_ej, e.added_mass = X, M_A
    a = np.array([0.5, -0.2, 0.1, 0.3, -0.4, 0.2])
    F_e = -M_A @ (X @ a)
    for scale in (1.0, 1.2):
        table = HydroTable([e], HydroOptions(added_mass_scale=scale))
        F = table.forces(np.zeros((1, 6)), a[None, :], np.eye(3)[None, :, :])[0]
        np.testing.assert_allclose(F, scale * X.T @ F_e, rtol=1e-12, atol=1e-12 * np.abs(F_e).max())


def test_the_element_frame_damping_the_predictor_reads_is_the_one_the_plant_applies():
    # The table holds the quadratic and forward-speed damping twice: folded into K (the plant's
    # forces) and element by element as applied, flags and scale in (quad_X, quad_Dq, quad_Dl,
    # read by the coupling predictor, urvm/dynamics/articulated.py). Both must give the same force,
    # F = -X^T (D_q |nu_e| nu_e + u_e D_lfs nu_e), nu_e = X nu, which damping_scale multiplies
    # (HydroOptions). An element turned and off its joint's origin, 1e-12 relative.
    import pinocchio as pin

    from urvm.dynamics.hydro_table import HydroOptions, HydroTable

    X = pin.SE3(pin.rpy.rpyToMatrix(-0.4, 0.1, 0.7), np.array([-0.2, 0.5, 0.1])).toActionMatrix()
    Dq = np.diag([40.0, 60.0, 80.0, 4.0, 6.0, 8.0])
    Dl = np.diag([3.0, 5.0, 7.0, 0.5, 0.7, 0.9])
    Dl[0, 1] = 1.5
    e = _element(1, 0.0, [0.0, 0.0, 0.0])
    e.X_ej, e.quadratic_damping, e.linear_damping_forward_speed = X, Dq, Dl
    nu = np.array([0.8, -0.4, 0.3, 0.2, -0.1, 0.25])
    nu_e = X @ nu
    F_e = -(Dq @ (np.abs(nu_e) * nu_e) + nu_e[0] * (Dl @ nu_e))
    for scale in (1.0, 1.2):
        table = HydroTable([e], HydroOptions(damping_scale=scale))
        F = table.forces(nu[None, :], np.zeros((1, 6)), np.eye(3)[None, :, :])[0]
        np.testing.assert_allclose(F, scale * X.T @ F_e, rtol=1e-12, atol=1e-12 * np.abs(F_e).max())
        Xt, Dq_t, Dl_t = table.quad_X[0], table.quad_Dq[0], table.quad_Dl[0]
        n_e = Xt @ nu
        F_pred = -Xt.T @ (Dq_t @ (np.abs(n_e) * n_e) + n_e[0] * (Dl_t @ n_e))
        np.testing.assert_allclose(F_pred, F, rtol=1e-12, atol=1e-12 * np.abs(F).max())


def test_scaling_a_model_twice_multiplies_the_scales():
    # System.scaled's docstring: the added-mass and damping matrices are scaled, so scaling by a
    # then by b scales by a b. The added mass enters the mass matrix linearly (M = M_RB + M_A,
    # Fossen 2011, Eq. 6.2 with Eq. 6.42): the fluid's share of M of the twice-scaled model is
    # 1.2 x 1.5 = 1.8 times the model's, 1e-12 relative (one product of the same sums).
    system = urvm.load_system("paper")
    q, _ = random_state(system, seed=5)
    twice = system.scaled(added_mass=1.2, damping=0.5).scaled(added_mass=1.5, damping=3.0)
    M_A = _fluid_mass(system, q)
    np.testing.assert_allclose(_fluid_mass(twice, q), 1.8 * M_A, rtol=1e-12, atol=1e-12 * np.abs(M_A).max())
    assert twice.options.added_mass_scale == pytest.approx(1.8, rel=1e-15)
    assert twice.options.damping_scale == pytest.approx(1.5, rel=1e-15)


def test_a_systems_spec_rebuilds_it(box_arm_system):
    # System.spec is what a saved result stores (meta["system"]) and system_from_spec reads back:
    # for a system composed from URDF files it names the files, so the rebuilt system has the
    # same mass matrix (bit for bit: the same files, the same build); a System made without one
    # still names itself ({"name": ...}), and every derived System keeps its parent's spec.
    from urvm.dynamics.plant import System
    from urvm.system import system_from_spec

    system = box_arm_system
    assert system.spec["vehicle"].endswith("box_vehicle.urdf") and len(system.spec["arms"]) == 1
    rebuilt = system_from_spec(system.spec)
    q, _ = random_state(system, seed=6)
    np.testing.assert_array_equal(rebuilt.mass_matrix(q), system.mass_matrix(q))
    for derived in (system.scaled(added_mass=1.2), system.with_options(current_N=(0.1, 0.0, 0.0)), system.copy(),
                    system.with_engine("reference")):
        assert derived.spec == system.spec
    bare = System(system.system_model)
    assert bare.spec == {"name": system.system_model.name}
