"""The compiled plant kernels (``urvm/dynamics/_aba_kernel.py``: ``mass_and_bias``,
``body_forces``, ``plant_accelerations``) against the reference engine on trees the other tests
do not build (docs/develop.md, "Mutation testing"): a prismatic joint with a hydrodynamic body,
alone and as the parent of a revolute one, and a tree whose last joint hangs from the vehicle
behind a three-joint arm.

Reference: the plant's reference engine (``System.with_engine("reference")``): Pinocchio's CRBA
plus ``sum J^T M_A J`` from its LOCAL Jacobians, its RNEA, and the hydrodynamic forces as a NumPy
block product. It shares only the input constants with the kernels (Featherstone's recursions on
6 x 6 body inertias). Tolerance 1e-9 relative to the largest component, as in
``tests/test_articulated.py``: the two algorithms sum the same terms in other orders (observed
1e-13 there).
"""

from __future__ import annotations

import numpy as np
import pytest

import urvm
from urvm.dynamics import articulated

from conftest import DATA, assert_engines_agree, random_state

TOL = 1e-9

# A slide: a prismatic joint along an oblique axis (x and z parts, so that every component of the
# joint's motion subspace S = [axis; 0] matters) carrying a carriage that is not neutrally buoyant
# (12 kg, 4 L) with its centre of buoyancy off its centre of mass and a full added-mass block;
# optionally a revolute wrist below it with a hydrodynamic cylinder.
_WRIST = """
  <link name="wrist">
    <inertial><origin xyz="0.1 0 0"/><mass value="3.0"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
    <collision><origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.04" length="0.2"/></geometry></collision>
  </link>
  <joint name="wrist_joint" type="revolute">
    <parent link="carriage"/><child link="wrist"/><origin xyz="0.2 0 0" rpy="0 0.4 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="50" velocity="5"/>
  </joint>"""

_SLIDE = """<?xml version="1.0"?>
<robot name="slide">
  <link name="slide_base">
    <inertial><origin xyz="0 0 -0.02"/><mass value="2.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="carriage">
    <inertial><origin xyz="0.05 0.02 -0.03" rpy="0.1 0.2 0.3"/><mass value="12.0"/>
      <inertia ixx="0.05" ixy="0.002" ixz="0" iyy="0.09" iyz="0.001" izz="0.07"/></inertial>
  </link>
  <joint name="slide_joint" type="prismatic">
    <parent link="slide_base"/><child link="carriage"/><origin xyz="0.1 0 -0.05" rpy="0.3 0 0"/>
    <axis xyz="0.6 0 0.8"/><limit lower="-1" upper="1" effort="100" velocity="1"/>
  </joint>{wrist}
  <gazebo>
    <plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
      <link name="carriage">
        <volume>0.004</volume>
        <center_of_buoyancy>0.06 0.01 0.02</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>
            2.0 0.1 0 0 0 0.2
            0.1 3.0 0 0 0 0.4
            0 0 3.5 0 -0.3 0
            0 0 0 0.002 0 0
            0 0 -0.3 0 0.08 0
            0.2 0.4 0 0 0 0.09
          </added_mass>
          <linear_damping>-1 -4 -4 -0.02 -0.3 -0.3</linear_damping>
          <quadratic_damping>-2 -30 -30 -0.01 -1 -1</quadratic_damping>
        </hydrodynamic_model>
      </link>
    </plugin>
  </gazebo>
</robot>
"""


def _slide_system(tmp_path, wrist: bool, behind_an_arm: bool):
    path = tmp_path / "slide.urdf"
    path.write_text(_SLIDE.format(wrist=_WRIST if wrist else ""))
    slide = dict(urdf=path, name="slide", mount_frame="arm_mount", xyz=(0.0, -0.3, 0.0))
    arms = [dict(urdf="arm3_workclass.urdf", name="arm", mount_frame="arm_mount"), slide] if behind_an_arm else [slide]
    system = urvm.load_system(vehicle=DATA / "box_vehicle.urdf", arms=arms)
    return system.with_options(current_N=(0.3, -0.2, 0.1))


def _rel(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1.0)


# (wrist, behind_an_arm): the slide as the parent of a revolute joint (the mass matrix's walk up
# the tree reads the prismatic parent's S); the slide alone as the sixth joint, hung from the
# vehicle behind the three joints of arm3_workclass.urdf (its world rotation is built from the
# vehicle's after every other joint's placement is written in the kernels' workspace)
TREES = {"slide and wrist": (True, False), "three-joint arm, then the slide": (False, True)}


@pytest.mark.parametrize("name", list(TREES))
def test_the_compiled_plant_equals_the_reference_engine_with_a_prismatic_joint(tmp_path, name):
    """M, b, qdd, inverse dynamics, body forces and junction wrenches of the compiled engine (the
    kernels' mass_and_bias, plant_accelerations, body_forces) and the predictor's accelerations
    equal the reference engine's at three random states in a row (the plant's workspace is
    reused from one call to the next)."""
    wrist, behind_an_arm = TREES[name]
    system = _slide_system(tmp_path, wrist, behind_an_arm)
    reference = system.with_engine("reference")
    assert system.engine == "compiled"
    predictor = system.predictor()
    kinds = predictor._args[0][:, 1]
    assert (kinds == articulated.PRISMATIC).sum() == 1  # the slide is the compiled recursions' prismatic kind
    topo = predictor._args[0]
    assert topo[-1, 0] == (1 if behind_an_arm else len(topo) - 2) and len(topo) == (6 if behind_an_arm else 4)
    for seed in (31, 32, 33):
        q, v = random_state(system, seed=seed)
        tau = 20.0 * np.random.default_rng(seed).normal(size=system.nv)
        qdd_ref = assert_engines_agree(system, reference, q, v, tau, TOL)
        assert _rel(system.junction_wrenches(q, v, qdd_ref), reference.junction_wrenches(q, v, qdd_ref)) < TOL
        qdd, _ = predictor.predict(q, v, tau)
        assert _rel(qdd, qdd_ref) < TOL


def test_a_body_without_inertia_along_its_axis_is_an_error_in_the_hybrid_mode_too(tmp_path):
    """predict's contract: False (a SimulationError) when an articulated inertia is not positive
    definite. A carriage with no rigid inertia and no added mass moves no inertia along its slide
    (``D_i = S^T I_i^A S = 0``, exactly). A zero pivot below another joint would also reach that
    joint's pivot test as a NaN, and in the forward mode the vehicle's solve; but the slide hangs
    from the vehicle and, in the hybrid mode, the vehicle's acceleration is given and nothing is
    solved at the root: the slide's own pivot test is the only one that can refuse it
    (tests/test_articulated.py has the forward-mode case)."""
    from urvm.errors import SimulationError

    system = _slide_system(tmp_path, wrist=False, behind_an_arm=False)
    predictor = articulated.CouplingPredictor(system)
    n = system.model.njoints - 1
    assert predictor._args[0][n, 0] == 1  # the slide's parent is the vehicle
    q, v = system.neutral(), np.zeros(system.nv)
    qdd, _ = predictor.predict_hybrid(q, v, np.zeros(6), np.zeros(system.nv - 6))
    assert np.all(np.isfinite(qdd))  # with its inertia, the slide is solved
    predictor._args[3][n] = 0.0  # the carriage: no rigid inertia ...
    predictor._args[4][n] = 0.0  # ... and no added mass
    with pytest.raises(SimulationError, match="not positive definite"):
        predictor.predict_hybrid(q, v, np.zeros(6), np.zeros(system.nv - 6))
    with pytest.raises(SimulationError, match="not positive definite"):
        predictor.predict(q, v, np.zeros(system.nv))
