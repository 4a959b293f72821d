"""The compiled ABA coupling predictor against the Pinocchio plant.

Reference: the plant's reference engine (``System.with_engine("reference")``) computes the same
physics by another algorithm: Pinocchio's CRBA mass matrix plus ``sum J^T M_A J`` from its
LOCAL Jacobians, a Cholesky solve, and Pinocchio's RNEA with the hydrodynamic forces (a NumPy
block product) as external forces. The predictor runs
Featherstone's articulated-body recursions with general 6 x 6 body inertias. The two share
only the input constants, so agreement to round-off checks both. Tolerance 1e-9 relative to the
largest component: the two algorithms sum the same terms in different orders on states with
accelerations up to ~1e2 and wrenches up to ~1e3 (observed 1e-13).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import urvm
from urvm.dynamics import articulated
from urvm.errors import ModelError, SimulationError

from conftest import DATA, assert_engines_agree, random_state

TOL = 1e-9


def _box_arm(**options):
    system = urvm.load_system(vehicle=DATA / "box_vehicle.urdf", arms=[dict(urdf=DATA / "arm2.urdf", mount_frame="arm_mount")])
    return system.with_options(**options) if options else system


TWO_ARMS = [dict(urdf="arm3_workclass.urdf", name="left", xyz=(0, 0.4, 0)), dict(urdf="arm3_workclass.urdf", name="right", xyz=(0, -0.4, 0))]

SYSTEMS = {
    # the test vehicle: full (off-diagonal) added mass, cylinder links with element frames
    "box+arm2": lambda: _box_arm(),
    "box+arm2, current": lambda: _box_arm(current_N=(0.4, -0.3, 0.2)),
    "box+arm2, no arm hydro": lambda: _box_arm(arm_hydrodynamics=False),
    "box+arm2, dry": lambda: _box_arm(hydrodynamics=False),
    "box+arm2, no gravity": lambda: _box_arm(gravity=False),
    "paper, 20 % model error": lambda: urvm.load_system("paper").scaled(added_mass=1.2, damping=1.2),
    "bluerov2-alpha5": lambda: urvm.load_system("bluerov2-alpha5"),
    "panda (prismatic fingers)": lambda: urvm.load_system("workclass-rov", arms=["example-robot-data:panda"]),
    "kinova (unbounded joints)": lambda: urvm.load_system("workclass-rov", arms=["example-robot-data:kinova"]),
    "two arms": lambda: urvm.load_system("workclass-rov", arms=TWO_ARMS),
}


def _states(system, n, seed):
    for k in range(n):
        q, v = random_state(system, seed=seed + k)
        q = pin.normalize(system.model, q)  # unbounded joints keep (cos, sin) on the circle
        tau = 30.0 * np.random.default_rng(seed + k).normal(size=system.nv)
        yield q, v, tau


def _rel(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1.0)


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_prediction_equals_the_pinocchio_plant(name):
    system = SYSTEMS[name]()
    predictor, reference = system.predictor(), system.with_engine("reference")
    for q, v, tau in _states(system, 5, seed=11):
        qdd_ref = reference.forward_dynamics(q, v, tau)
        W_ref = reference.junction_wrenches(q, v, qdd_ref)
        qdd, W = predictor.predict(q, v, tau)
        assert _rel(qdd, qdd_ref) < TOL
        assert W.shape == W_ref.shape
        assert _rel(W, W_ref) < TOL


def test_hybrid_mode_solves_the_arm_rows_with_the_vehicle_acceleration_given():
    """``M_aa qdd_a = tau_a - b_a - M_av nu_dot`` (the arm rows of the plant), then RNEA."""
    system = _box_arm(current_N=(0.2, 0.1, 0.0))
    reference = system.with_engine("reference")
    for q, v, tau in _states(system, 4, seed=3):
        nu_dot = np.random.default_rng(5).normal(size=6)
        M, b = reference.mass_matrix(q), reference.bias(q, v)
        qdd_ref = np.concatenate([nu_dot, np.linalg.solve(M[6:, 6:], tau[6:] - b[6:] - M[6:, :6] @ nu_dot)])
        qdd, W = system.predictor().predict_hybrid(q, v, nu_dot, tau[6:])
        assert _rel(qdd, qdd_ref) < TOL
        assert _rel(W, reference.junction_wrenches(q, v, qdd_ref)) < TOL


def test_batch_equals_one_state_at_a_time():
    system = urvm.load_system("paper")
    Q, V, T = (np.array(x) for x in zip(*_states(system, 7, seed=1)))
    QDD, W = system.predictor().predict_batch(Q, V, T)
    for k in range(len(Q)):
        qdd, w = system.predictor().predict(Q[k], V[k], T[k])
        np.testing.assert_array_equal(QDD[k], qdd)
        np.testing.assert_array_equal(W[k], w)
    with pytest.raises(ValueError, match="predict_batch wants"):
        system.predictor().predict_batch(Q[:, :5], V, T)


def test_at_rest_the_arm_weighs_its_weight_minus_buoyancy():
    """Closed form: vehicle and arm held still (hybrid mode, nu_dot = 0, joint torques = the
    plant's gravity torques b_a), the arm pushes on the vehicle with its weight minus its
    buoyancy, straight down (+z of the level body frame)."""
    system = urvm.load_system("paper")
    arm = system.arms[0]
    q, v = system.neutral(), np.zeros(system.nv)
    tau_hold = system.bias(q, v)[6:]
    qdd, W = system.predictor().predict_hybrid(q, v, np.zeros(6), tau_hold)
    np.testing.assert_allclose(qdd, 0.0, atol=1e-9)
    g = 9.80665
    weight = sum(b.mass for b in system.bodies if b.owner == arm.name) * g
    buoyancy = sum(b.rho * b.volume for b in system.bodies if b.owner == arm.name) * g
    np.testing.assert_allclose(W[0, :3], [0.0, 0.0, weight - buoyancy], atol=1e-9 * weight)


def test_an_unsupported_joint_is_named(monkeypatch):
    monkeypatch.delitem(articulated._KINDS, "JointModelRY")
    system = urvm.load_system("paper")
    with pytest.raises(ModelError, match="joint type") as err:
        articulated.CouplingPredictor(system)
    assert "JointModelRY" in str(err.value) and "paper" in str(err.value)


def test_a_body_without_inertia_along_its_axis_is_an_error_not_a_nan():
    system = urvm.load_system("paper")
    predictor = articulated.CouplingPredictor(system)
    n = system.model.njoints - 1
    predictor._args[3][n] = 0.0  # the last link: no rigid inertia ...
    predictor._args[4][n] = 0.0  # ... and no added mass
    with pytest.raises(SimulationError, match="not positive definite"):
        predictor.predict(system.neutral(), np.zeros(system.nv), np.zeros(system.nv))


@pytest.mark.parametrize("name", ["box+arm2", "box+arm2, current", "box+arm2, dry", "two arms", "kinova (unbounded joints)"])
def test_the_plants_two_engines_agree(name):
    """The default engine (Pinocchio's rigid-body terms + the compiled fluid share) against the
    reference engine (Pinocchio's Jacobians + NumPy hydro): M, b, qdd, body forces, junction."""
    system = SYSTEMS[name]()
    reference = system.with_engine("reference")
    assert system.engine == "compiled" and system.copy().engine == "compiled" and reference.scaled(added_mass=2).engine == "reference"
    for q, v, tau in _states(system, 3, seed=21):
        qdd = assert_engines_agree(system, reference, q, v, tau, TOL)
        assert _rel(system.junction_wrenches(q, v, qdd), reference.junction_wrenches(q, v, qdd)) < TOL


def test_an_unknown_engine_is_refused():
    with pytest.raises(ValueError, match="engine must be one of"):
        urvm.load_system("paper").with_engine("fast")


def test_without_numba_the_plant_falls_back_to_the_reference_engine():
    # A platform where numba cannot be imported: the same equations on the reference engine, a
    # RuntimeWarning that says so, and the sliding-mode controller on its reference step.
    import subprocess
    import sys

    code = (
        "import sys, warnings; sys.modules['numba'] = None\n"
        "import numpy as np, urvm\n"
        "from urvm.control.registry import make_controller\n"
        "s = urvm.load_system('paper')\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        "    qdd = s.forward_dynamics(s.neutral(), np.zeros(9), np.ones(9))\n"
        "assert any('reference engine' in str(x.message) for x in w), [str(x.message) for x in w]\n"
        "ref = s.with_engine('reference').forward_dynamics(s.neutral(), np.zeros(9), np.ones(9))\n"
        "assert np.array_equal(qdd, ref)\n"
        "assert make_controller('smc', s, dt=0.02)._kernel is None\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]


def test_wrong_sizes_are_refused_before_the_kernels_read_them():
    system = urvm.load_system("paper")
    p, q, v = system.predictor(), system.neutral(), np.zeros(system.nv)
    with pytest.raises(ValueError, match=r"wants q \(10,\), v \(9,\)"):
        p.predict(q[:9], v, v)
    with pytest.raises(ValueError, match="input of"):
        p.predict(q, v, v[:8])
    with pytest.raises(ValueError, match="nu_dot must have 6"):
        p.predict_hybrid(q, v, np.zeros(5), np.zeros(3))
    with pytest.raises(ValueError, match="tau must have nv = 9"):
        system.forward_dynamics(q, v, np.zeros(8))
    qdd, W = p.predict(list(q), list(v), list(v))  # plain lists are fine
    assert qdd.shape == (9,) and W.shape == (1, 6)
