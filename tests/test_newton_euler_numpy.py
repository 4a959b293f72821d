"""urvm's junction wrench and forward dynamics against an independent implementation.

Reference: ``benchmarks/newton_euler_numpy.py``, a pure-NumPy recursive Newton-Euler and
articulated-body algorithm (Featherstone 2008, Tables 5.1 and 7.1) written for the benchmarks.
It reads the Pinocchio model's placements, axes and inertias and the hydrodynamic elements'
arrays as data, and computes the hydrodynamic force per element in the element's frame
(urvm sums added mass and linear damping per body and evaluates all bodies as one block
matrix product). Agreement to 1e-9 on random states is a correctness test of both. The
statics check at the end compares it with a closed form as well.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

import urvm

from conftest import DATA, ROOT, random_state

try:
    from benchmarks.newton_euler_numpy import NewtonEulerNumpy
except ImportError:  # pytest run from another folder
    sys.path.insert(0, str(ROOT))
    from benchmarks.newton_euler_numpy import NewtonEulerNumpy

G = 9.80665
TWO_ARMS = [dict(urdf="arm3_workclass.urdf", name="left", xyz=(0, 0.4, 0)), dict(urdf="arm3_workclass.urdf", name="right", xyz=(0, -0.4, 0))]

# Every option of the plant that changes the equations (docs/physics.md).
VARIANTS = {
    "exact": {},
    "current": {"current_N": (0.4, -0.3, 0.2)},
    "no_arm_hydrodynamics": {"arm_hydrodynamics": False},
    "rigid_only": {"hydrodynamics": False},
    "no_gravity_with_current": {"gravity": False, "current_N": (0.2, 0.0, -0.1)},
}


def _arm_with_forward_speed_damping(tmp_path):
    """tests/data/arm2.urdf with a linear forward-speed damping block on link1 (UUV Simulator's
    ``linear_damping_forward_speed``), which no shipped model has."""
    text = (DATA / "arm2.urdf").read_text()
    block = "<quadratic_damping>-1 -40 -40 -0.01 -2 -2</quadratic_damping>"
    assert block in text
    text = text.replace(block, block + "\n<linear_damping_forward_speed>-2 -5 -6 -0.1 -0.2 -0.3</linear_damping_forward_speed>")
    path = tmp_path / "arm2_lfs.urdf"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def systems(tmp_path_factory):
    arm = _arm_with_forward_speed_damping(tmp_path_factory.mktemp("lfs"))
    return {
        # full non-diagonal added mass, forward-speed damping, an arm mounted turned
        "box+arm2 (turned mount, lfs damping)": urvm.load_system(
            vehicle=DATA / "box_vehicle.urdf", arms=[dict(urdf=arm, mount_frame="arm_mount", xyz=(0.1, 0.2, 0.0), rpy=(0.3, -0.2, 0.5))]),
        "paper": urvm.load_system("paper"),
        "workclass-oberon7": urvm.load_system("workclass-oberon7"),
        "bluerov2-alpha5": urvm.load_system("bluerov2-alpha5"),
        "workclass-rov + panda": urvm.load_system("workclass-rov", arms=["example-robot-data:panda"]),
        "workclass-rov + two arms": urvm.load_system("workclass-rov", arms=TWO_ARMS),
    }


def _inputs(system, seed):
    q, v = random_state(system, seed)
    tau = np.random.default_rng(100 + seed).normal(size=system.nv) * 30.0
    return q, v, tau


def test_the_forward_speed_damping_is_in_the_test_model(systems):
    system = systems["box+arm2 (turned mount, lfs damping)"]
    assert any(np.any(e.linear_damping_forward_speed) for e in system.system_model.elements)


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_junction_wrench_and_forward_dynamics_agree(systems, variant):
    # Reference: the independent NumPy implementation; tolerance 1e-9 of the quantity's size
    # (both are exact to rounding; the differences seen are ~1e-13 relative).
    for name, base in systems.items():
        system = base.with_options(**VARIANTS[variant]) if VARIANTS[variant] else base
        scaled = system.scaled(added_mass=1.2, damping=0.8)
        for s in (system, scaled):
            ne = NewtonEulerNumpy(s)
            for seed in range(3):
                q, v, tau = _inputs(s, seed)
                qdd = s.forward_dynamics(q, v, tau)
                w = s.junction_wrenches(q, v, qdd)
                scale_w, scale_a = 1.0 + np.abs(w).max(), 1.0 + np.abs(qdd).max()
                np.testing.assert_allclose(ne.junction_wrenches(q, v, qdd), w, rtol=0, atol=1e-9 * scale_w, err_msg=f"{name} {variant}")
                np.testing.assert_allclose(ne.forward_dynamics(q, v, tau), qdd, rtol=0, atol=1e-9 * scale_a, err_msg=f"{name} {variant}")
                w_pred, qdd_pred = ne.predict(q, v, tau)
                np.testing.assert_allclose(w_pred, w, rtol=0, atol=1e-9 * scale_w, err_msg=f"{name} {variant}")


def test_batch_equals_one_state_at_a_time(systems):
    # The vectorized path over 80 states against urvm, one state at a time.
    system = systems["workclass-oberon7"].with_options(current_N=(0.3, 0.1, 0.0))
    ne = NewtonEulerNumpy(system)
    states = [_inputs(system, seed) for seed in range(80)]
    Q, V, T = (np.array(x) for x in zip(*states))
    W, QDD = ne.predict(Q, V, T)
    for k in (0, 41, 79):
        qdd = system.forward_dynamics(Q[k], V[k], T[k])
        w = system.junction_wrenches(Q[k], V[k], qdd)
        np.testing.assert_allclose(QDD[k], qdd, rtol=0, atol=1e-9 * (1 + np.abs(qdd).max()))
        np.testing.assert_allclose(W[k], w, rtol=0, atol=1e-9 * (1 + np.abs(w).max()))
        np.testing.assert_allclose(ne.junction_wrenches(Q, V, QDD)[k], w, rtol=0, atol=1e-9 * (1 + np.abs(w).max()))


def test_wrench_at_rest_is_the_arms_weight_in_water(systems):
    # Closed form (statics): level and at rest, each arm pushes on the vehicle with its weight
    # minus its buoyancy, straight down (+z in B, FRD): sum over the arm's links of (m - rho V) g.
    for name in ("paper", "workclass-rov + two arms"):
        system = systems[name]
        ne = NewtonEulerNumpy(system)
        zero = np.zeros(system.nv)
        w = ne.junction_wrenches(system.neutral(), zero, zero)
        for i, arm in enumerate(system.arms):
            net = sum((b.mass - b.rho * b.volume) * G for b in system.bodies if b.owner == arm.name)
            np.testing.assert_allclose(w[i, :3], [0.0, 0.0, net], rtol=0, atol=1e-9 * (1 + abs(net)))
