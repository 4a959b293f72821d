"""Shared fixtures: small test models written from templates, so each test states its numbers."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

from urvm.spatial import quat_to_rotation

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).resolve().parents[1]

os.environ.setdefault("MPLBACKEND", "Agg")
# urvm's on-disk stores (the H-infinity designs of urvm.control.hinf.design_store) in a folder of
# this test session, not the user's cache: each session starts empty, and the tests that run a
# study twice see the store work.
os.environ.setdefault("URVM_CACHE_DIR", tempfile.mkdtemp(prefix="urvm-test-cache-"))


# The test vehicle's figures (tests/data/box_vehicle.urdf and vehicle_urdf() defaults): the
# added-mass block in the SNAME (FRD) convention, inertia in the ROS link frame.
BOX_ADDED_MASS = np.array(
    [
        [40, 1, -2, 0.5, -3, 0.2],
        [1, 60, 1.5, 4, 0.1, 0.6],
        [-2, 1.5, 90, 0.1, -4, 0.1],
        [0.5, 4, 0.1, 5, 0.1, 0.2],
        [-3, 0.1, -4, 0.1, 8, 0.05],
        [0.2, 0.6, 0.1, 0.2, 0.05, 3],
    ],
    dtype=float,
)


def box_vehicle_fossen_params(g=9.80665) -> dict:
    """The test vehicle in Fossen's body frame (FRD): inertia and CoB turned by pi about x."""
    T3 = np.diag([1.0, -1.0, -1.0])
    I_flu = np.array([[10.0, 0.5, -0.3], [0.5, 14.0, 0.2], [-0.3, 0.2, 12.0]])
    return dict(
        m=100.0, I_B=T3 @ I_flu @ T3, M_A=BOX_ADDED_MASS, D_l=np.diag([20, 30, 40, 5, 6, 4.0]),
        D_q=np.diag([50, 70, 90, 8, 9, 7.0]), W=100.0 * g, Bf=1028.0 * 0.1 * g, r_g=np.zeros(3),
        r_b=T3 @ np.array([0.01, -0.02, 0.05]),
    )


def vehicle_urdf(
    *,
    mass=100.0,
    inertia=(10.0, 0.5, -0.3, 14.0, 0.2, 12.0),
    volume=0.1,
    cob=(0.01, -0.02, 0.05),
    added_mass=None,
    linear=(-20, -30, -40, -5, -6, -4),
    quadratic=(-50, -70, -90, -8, -9, -7),
    neutral=0,
    rho=1028.0,
) -> str:
    """Text of a one-body vehicle URDF (ROS convention) with a fossen block."""
    if added_mass is None:
        added_mass = BOX_ADDED_MASS
    am = " ".join(str(float(x)) for x in np.asarray(added_mass).ravel())
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    return f"""<?xml version="1.0"?>
<robot name="test_vehicle">
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="{mass}"/>
      <inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/></inertial>
    <collision><geometry><box size="1.0 0.8 0.6"/></geometry></collision>
  </link>
  <link name="arm_mount"/>
  <joint name="arm_mount_joint" type="fixed"><parent link="base_link"/><child link="arm_mount"/><origin xyz="0.5 0.1 -0.3"/></joint>
  <gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
    <fluid_density>{rho}</fluid_density>
    <link name="base_link">
      <neutrally_buoyant>{neutral}</neutrally_buoyant>
      <volume>{volume}</volume>
      <center_of_buoyancy>{cob[0]} {cob[1]} {cob[2]}</center_of_buoyancy>
      <hydrodynamic_model><type>fossen</type>
        <added_mass>{am}</added_mass>
        <linear_damping>{' '.join(map(str, linear))}</linear_damping>
        <quadratic_damping>{' '.join(map(str, quadratic))}</quadratic_damping>
      </hydrodynamic_model>
    </link>
  </plugin></gazebo>
</robot>
"""


@pytest.fixture
def write_urdf(tmp_path):
    """Write URDF text to a file in the test's folder and return its path."""

    def _write(text: str, name: str = "model.urdf") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return _write


@pytest.fixture
def box_arm_system():
    """The test vehicle with the two-link test arm (tests/data)."""
    import urvm

    return urvm.load_system(vehicle=DATA / "box_vehicle.urdf", arms=[dict(urdf=DATA / "arm2.urdf", mount_frame="arm_mount")])


def assert_engines_agree(system, reference, q, v, tau, tol=1e-9):
    """The compiled engine against the reference one at one state: the mass matrix, the bias, the
    accelerations, the inverse dynamics and every body's force, each to ``tol`` relative to its
    largest entry (or 1). Returns the reference accelerations."""

    def rel(a, b):
        return np.abs(a - b).max() / max(np.abs(b).max(), 1.0)

    assert rel(system.mass_matrix(q), reference.mass_matrix(q)) < tol
    assert rel(system.bias(q, v), reference.bias(q, v)) < tol
    qdd = reference.forward_dynamics(q, v, tau)
    assert rel(system.forward_dynamics(q, v, tau), qdd) < tol
    assert rel(system.inverse_dynamics(q, v, qdd), tau) < tol
    F, F_ref = system.body_forces(q, v, qdd), reference.body_forces(q, v, qdd)
    assert F.keys() == F_ref.keys()
    scale = max(max(np.abs(f).max() for f in F_ref.values()), 1.0)
    assert max(np.abs(F[j] - F_ref[j]).max() for j in F) < tol * scale
    return qdd


def random_state(system, seed=0, speed=1.0):
    """A random configuration (any orientation) and velocity."""
    rng = np.random.default_rng(seed)
    q = system.neutral()
    q[:3] = rng.normal(size=3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] = rng.uniform(-2.0, 2.0, size=system.nq - 7)
    v = speed * rng.normal(size=system.nv)
    return q, v


class StandInPD:
    """A body-frame PD station keeper for tests that need a controller but not the real ones."""

    def __init__(self, name, dt, scale=1.0):
        self.name, self.dt = name, dt
        self.kp = scale * np.array([2000.0, 2000, 2000, 3000, 3000, 3000])
        self.kd = np.array([3000.0, 3000, 3000, 2000, 2000, 2000])

    def reset(self):
        pass

    def step(self, m):
        R = quat_to_rotation(m.q[3:7])
        e = m.eta
        return np.concatenate([-self.kp[:3] * (R.T @ e[:3]) - self.kd[:3] * m.nu[:3],
                               -self.kp[3:] * e[3:] - self.kd[3:] * m.nu[3:]])


def leaf_numbers(tree, path: str = "", *, bools: bool = False):
    """``(path, float)`` for every number of a nested dict/list tree (a metrics or summary
    tree), paths as ``.key`` and ``[i]``; booleans only with ``bools``."""
    if isinstance(tree, dict):
        for key, value in tree.items():
            yield from leaf_numbers(value, f"{path}.{key}", bools=bools)
    elif isinstance(tree, (list, tuple)):
        for i, value in enumerate(tree):
            yield from leaf_numbers(value, f"{path}[{i}]", bools=bools)
    elif isinstance(tree, (int, float)) and (bools or not isinstance(tree, bool)):
        yield path, float(tree)


def need_campaign_extras():
    """Skip unless the campaign extras (Dask, pandas, pyarrow) are installed."""
    for module in ("distributed", "pandas", "pyarrow"):
        pytest.importorskip(module)


@pytest.fixture(scope="module")
def cluster():
    """A running two-worker cluster the campaigns connect to by address (a user's scheduler),
    one per test module."""
    need_campaign_extras()
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
        with Client(lc) as client:
            yield lc, client
