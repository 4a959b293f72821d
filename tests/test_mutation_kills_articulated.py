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


def test_a_model_without_a_vehicle_joint_is_refused_by_name():
    # no joint at all (only Pinocchio's universe): the predictor's contract is a ModelError naming
    # the file and the field, not an IndexError from reading a joint that is not there
    from types import SimpleNamespace

    import pinocchio as pin

    from urvm.errors import ModelError

    with pytest.raises(ModelError, match="free-flyer root"):
        articulated.CouplingPredictor(SimpleNamespace(model=pin.Model(), name="empty"))


def test_a_vehicle_without_arms_is_predicted_like_the_plant():
    # one joint (the free-flyer) is a valid tree: the predictor's accelerations equal the reference
    # engine's (the independent CRBA + RNEA route of tests/test_articulated.py), 1e-9 relative
    from conftest import DATA, random_state

    system = urvm.load_system(vehicle=DATA / "box_vehicle.urdf")
    predictor, reference = articulated.CouplingPredictor(system), system.with_engine("reference")
    q, v = random_state(system, seed=3)
    tau = np.array([30.0, -20.0, 10.0, 3.0, -2.0, 1.0])
    qdd_ref = reference.forward_dynamics(q, v, tau)
    qdd, _ = predictor.predict(q, v, tau)
    assert np.abs(qdd - qdd_ref).max() < 1e-9 * max(np.abs(qdd_ref).max(), 1.0)


def test_the_first_use_message_is_printed_only_without_a_cached_kernel(monkeypatch, capsys):
    # _compile's docstring: numba compiles on first use and says so; with the kernel in its cache
    # nothing is printed. numba_cached asks numba's own index loader for entries of this source
    # (an index file alone is not enough: a flushed or stale cache has one and nothing to load),
    # and an unknown numba layout counts as cached.
    from types import SimpleNamespace

    def fake(entries):
        index = SimpleNamespace(_load_index=lambda: entries)
        return SimpleNamespace(plant_accelerations=SimpleNamespace(_cache=SimpleNamespace(_cache_file=index)))

    assert articulated.numba_cached(fake({})) is False
    assert articulated.numba_cached(fake({"(array(float64, 1d, C),)": "an overload"})) is True
    assert articulated.numba_cached(SimpleNamespace(plant_accelerations=SimpleNamespace())) is True  # another numba

    def broken():
        raise EOFError("a truncated index")

    unreadable = SimpleNamespace(plant_accelerations=SimpleNamespace(_cache=SimpleNamespace(
        _cache_file=SimpleNamespace(_load_index=broken))))
    assert articulated.numba_cached(unreadable) is False  # numba will compile: say so
    for cached, expected in ((True, ""), (False, "compiling the dynamics kernels")):
        monkeypatch.setattr(articulated, "_kernels", None)
        monkeypatch.setattr(articulated, "numba_cached", lambda module, cached=cached: cached)
        kernels = articulated._compile()
        err = capsys.readouterr().err
        assert (expected in err) if expected else err == ""
        assert kernels is not None and hasattr(kernels, "predict")


_FORK_URDF = """<?xml version="1.0"?>
<robot name="fork">
  <link name="fork_base">
    <inertial><mass value="2.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="tine_a">
    <inertial><origin xyz="0.1 0 0"/><mass value="1.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
  </link>
  <link name="tine_b">
    <inertial><origin xyz="0 0.1 0"/><mass value="1.0"/><inertia ixx="0.005" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.005"/></inertial>
  </link>
  <joint name="tine_a_joint" type="revolute">
    <parent link="fork_base"/><child link="tine_a"/><origin xyz="0 0.05 -0.05"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="50" velocity="5"/>
  </joint>
  <joint name="tine_b_joint" type="prismatic">
    <parent link="fork_base"/><child link="tine_b"/><origin xyz="0 -0.05 -0.05"/>
    <axis xyz="0 0.6 0.8"/><limit lower="-0.2" upper="0.2" effort="50" velocity="1"/>
  </joint>
</robot>
"""


def test_an_arm_with_two_root_joints_beside_one_with_one(tmp_path):
    # arms with different numbers of joints on their mount (arm2: one; the fork: two, both on
    # its base, one revolute, one prismatic along an axis with a z part): the predictor's junction wrenches and accelerations equal the reference engine's
    # (tests/test_articulated.py's independent CRBA + RNEA route), 1e-9 relative
    from conftest import DATA, random_state

    (tmp_path / "fork.urdf").write_text(_FORK_URDF)
    system = urvm.load_system(vehicle=DATA / "box_vehicle.urdf",
                              arms=[dict(urdf=DATA / "arm2.urdf", mount_frame="arm_mount"),
                                    dict(urdf=tmp_path / "fork.urdf", name="fork", xyz=(0.3, 0.0, 0.2))])
    assert sorted(len(arm.root_joints) for arm in system.arms) == [1, 2]
    predictor, reference = articulated.CouplingPredictor(system), system.with_engine("reference")
    for seed in (5, 6):
        q, v = random_state(system, seed=seed)
        tau = 20.0 * np.random.default_rng(seed).normal(size=system.nv)
        qdd_ref = reference.forward_dynamics(q, v, tau)
        W_ref = reference.junction_wrenches(q, v, qdd_ref)
        qdd, W = predictor.predict(q, v, tau)
        assert np.abs(qdd - qdd_ref).max() < 1e-9 * max(np.abs(qdd_ref).max(), 1.0)
        assert np.abs(W - W_ref).max() < 1e-9 * max(np.abs(W_ref).max(), 1.0)
        # forward_dynamics is the accelerations alone (as System.forward_dynamics)
        assert np.abs(predictor.forward_dynamics(q, v, tau) - qdd_ref).max() < 1e-9 * max(np.abs(qdd_ref).max(), 1.0)


def test_the_feedforward_coupling_is_one_wrench():
    # predict_feedforward's docstring: the sum of the arms' junction wrenches about the body origin,
    # [f; m + p x f], one 6-vector. At rest with no input and no joint torque the vehicle alone is
    # accelerated by its weight minus buoyancy only, so the wrench is finite, and it equals the
    # predicted junction wrench moved to the origin (predict_hybrid at the same acceleration is
    # tests/test_feedforward.py's check; here the shape and the arms' sum)
    system = urvm.load_system("paper")
    predictor = articulated.CouplingPredictor(system)
    W_B = predictor.predict_feedforward(system.neutral(), np.zeros(system.nv), np.zeros(6), np.zeros(system.nv - 6))
    assert W_B.shape == (6,) and np.all(np.isfinite(W_B))


def test_a_batch_names_its_first_row_that_is_not_physical():
    # predict_batch's rows are states of one model: with the last link massless (as in
    # tests/test_articulated.py's single-state case) row 0 already fails, and the error says so
    system = urvm.load_system("paper")
    predictor = articulated.CouplingPredictor(system)
    n = system.model.njoints - 1
    predictor._args[3][n] = 0.0
    predictor._args[4][n] = 0.0
    Q = np.tile(system.neutral(), (2, 1))
    V = np.zeros((2, system.nv))
    with pytest.raises(SimulationError, match="row 0: "):
        predictor.predict_batch(Q, V, V)


def test_a_predictor_crosses_a_process_boundary():
    # __getstate__'s docstring: everything but the kernels' module is pickled, and the kernels are
    # loaded again on the other side: the copy predicts the very same numbers (the same kernels
    # on the same arrays: equal to the last bit)
    import pickle

    system = urvm.load_system("paper")
    predictor = articulated.CouplingPredictor(system)
    copy = pickle.loads(pickle.dumps(predictor))
    q, v = system.neutral(), 0.1 * np.ones(system.nv)
    tau = np.linspace(-5.0, 5.0, system.nv)
    for a, b in zip(copy.predict(q, v, tau), predictor.predict(q, v, tau)):
        np.testing.assert_array_equal(a, b)


def test_the_kernels_run_interpreted_under_numba_disable_jit():
    # benchmarks/mutation.py runs a mutated kernel file with NUMBA_DISABLE_JIT=1 so that the mutated
    # source itself runs; the kernels must then give what they give compiled (the same arithmetic).
    # A fresh interpreter: numba reads NUMBA_DISABLE_JIT when it is imported. 1e-9 relative:
    # compiled against interpreted floating point (fused operations may differ in the last bits).
    import json
    import os
    import subprocess
    import sys

    code = ("import json, numpy as np, urvm; from urvm.dynamics.articulated import CouplingPredictor; "
            "s = urvm.load_system('paper'); q = s.neutral(); v = 0.1 * np.ones(s.nv); "
            "tau = np.linspace(-5.0, 5.0, s.nv); qdd, W = CouplingPredictor(s).predict(q, v, tau); "
            "print(json.dumps(qdd.tolist()))")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    system = urvm.load_system("paper")
    qdd, _ = articulated.CouplingPredictor(system).predict(system.neutral(), 0.1 * np.ones(system.nv),
                                                           np.linspace(-5.0, 5.0, system.nv))
    np.testing.assert_allclose(json.loads(out.stdout.strip().splitlines()[-1]), qdd, rtol=1e-9, atol=1e-12)


def test_kernels_cached_is_true_once_the_plants_kernels_are_compiled():
    # kernels_cached's docstring: whether a warm-up of the groups loads every kernel from numba's
    # cache. After a warm-up of the plant (which compiles, or loads, and caches its kernels)
    # the plant group is cached; no group at all needs nothing (all of none: True).
    from urvm.dynamics import articulated

    urvm.load_system("paper").warm_up()
    assert articulated.kernels_cached(("plant",)) is True
    assert articulated.kernels_cached(()) is True
