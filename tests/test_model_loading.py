"""Model loading: shipped systems, arms from example-robot-data, and clear errors on bad input."""

from __future__ import annotations

import numpy as np
import pytest

import urvm
from urvm.cli import main
from urvm.errors import ModelError
from urvm.sim.simulator import simulate

from conftest import DATA, vehicle_urdf

SHIPPED = ["paper", "workclass-oberon7", "bluerov2-alpha5", "workclass-rov", "bluerov2-heavy", "hinsdale-trial"]


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_system_loads_and_simulates_5_s(name):
    system = urvm.load_system(name)
    result = simulate(system, 5.0, dt=0.02, joint_torque=np.zeros(system.n_joints))
    assert result.t[-1] == pytest.approx(5.0)
    assert np.all(np.isfinite(result.q))
    np.testing.assert_allclose(np.linalg.norm(result.q[:, 3:7], axis=1), 1.0, atol=1e-12)
    assert result.junction_wrenches.shape == (len(result.t), len(system.arms), 6)


@pytest.mark.parametrize("arm", ["ur5", "panda", "kinova"])
def test_arms_of_example_robot_data_mount_and_simulate(arm):
    # Three dry-land arms shipped by example-robot-data, mounted on the work-class ROV; their
    # hydrodynamics are derived from their collision meshes (the model report says so).
    system = urvm.load_system("workclass-rov", arms=[f"example-robot-data:{arm}"])
    arm_bodies = [b for b in system.bodies if b.owner == "arm" and b.mass > 0]
    assert arm_bodies and all("derived" in b.hydro for b in arm_bodies if b.volume > 0)
    result = simulate(system, 3.0, dt=0.01, joint_torque=np.full(system.n_joints, 0.2))
    assert np.all(np.isfinite(result.v))
    assert np.abs(result.junction_wrenches).max() > 0


def test_two_arms_on_one_vehicle():
    arm = DATA / "arm2.urdf"
    system = urvm.load_system(
        vehicle=DATA / "box_vehicle.urdf",
        arms=[dict(urdf=arm, name="left", xyz=(0, 0.2, 0)), dict(urdf=arm, name="right", xyz=(0, -0.2, 0))],
    )
    assert system.arm_names == ("left", "right") and system.n_joints == 4
    assert any(b.link.startswith("right__") for b in system.bodies)  # colliding names are prefixed
    q, v = system.neutral(), np.zeros(system.nv)
    W = system.junction_wrenches(q, v, np.zeros(system.nv))
    np.testing.assert_allclose(W[0, :3], W[1, :3], atol=1e-9)  # same arm, same static load


def _bad(write_urdf, text, *, arms=()):
    path = write_urdf(text)
    with pytest.raises(ModelError) as info:
        urvm.load_system(vehicle=path, arms=arms)
    return str(info.value), path


def test_missing_file_names_the_file(tmp_path):
    with pytest.raises(ModelError, match="nope.urdf.*file not found"):
        urvm.load_system(vehicle=tmp_path / "nope.urdf")


def test_malformed_xml_names_the_line(write_urdf):
    msg, path = _bad(write_urdf, "<robot name='x'><link name='a'></robot>")
    assert str(path) in msg and "malformed XML at line 1" in msg


def test_moving_link_without_inertial(write_urdf):
    text = (DATA / "arm2.urdf").read_text().replace('<inertial><origin xyz="0.15 0 0"/><mass value="4.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.04"/></inertial>', "")
    arm = write_urdf(text, "arm.urdf")
    with pytest.raises(ModelError, match=r"body 'link2', field 'inertial'.*no <inertial>"):
        urvm.load_system(vehicle=DATA / "box_vehicle.urdf", arms=[arm])


def test_non_positive_mass(write_urdf):
    msg, _ = _bad(write_urdf, vehicle_urdf(mass=-3.0))
    assert "body 'base_link', field 'inertial/mass'" in msg and "positive" in msg


def test_inertia_not_positive_definite(write_urdf):
    msg, _ = _bad(write_urdf, vehicle_urdf(inertia=(10.0, 0, 0, -1.0, 0, 12.0)))
    assert "field 'inertial/inertia'" in msg and "positive definite" in msg


def test_added_mass_not_symmetric(write_urdf):
    A = np.diag([40, 60, 90, 5, 8, 3.0])
    A[0, 1] = 7.0
    msg, _ = _bad(write_urdf, vehicle_urdf(added_mass=A))
    assert "field 'added_mass'" in msg and "not symmetric" in msg


def test_added_mass_not_positive_semidefinite(write_urdf):
    msg, _ = _bad(write_urdf, vehicle_urdf(added_mass=np.diag([40, 60, -90, 5, 8, 3.0])))
    assert "positive semidefinite" in msg


def test_wrong_number_of_coefficients(write_urdf):
    msg, _ = _bad(write_urdf, vehicle_urdf(linear=(-1, -2, -3)))
    assert "field 'linear_damping'" in msg and "expected 6 or 36 values, got 3" in msg


def test_positive_damping_is_rejected(write_urdf):
    msg, _ = _bad(write_urdf, vehicle_urdf(quadratic=(50, -70, -90, -8, -9, -7)))
    assert "field 'quadratic_damping'" in msg and "written negative" in msg


def test_hydro_block_for_missing_link(write_urdf):
    msg, _ = _bad(write_urdf, vehicle_urdf().replace('<link name="base_link">\n      <neutrally', '<link name="hull">\n      <neutrally'))
    assert "body 'hull'" in msg and "does not exist" in msg


def test_missing_mount_frame():
    with pytest.raises(ModelError, match=r"body 'tool_plate', field 'mount_frame'"):
        urvm.load_system(vehicle=DATA / "box_vehicle.urdf", arms=[dict(urdf=DATA / "arm2.urdf", mount_frame="tool_plate")])


def test_cli_prints_the_message_without_traceback(write_urdf, capsys):
    path = write_urdf(vehicle_urdf(mass=0.0))
    assert main(["model", "show", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("urvm: error: file ") and "Traceback" not in err


def test_cli_model_show_reports_sources(capsys):
    assert main(["model", "show", "paper"]) == 0
    out = capsys.readouterr().out
    assert "base_link" in out and "given (fossen block)" in out and "net buoyancy" in out


def test_composed_urdf_can_be_written_and_reloaded(tmp_path):
    system = urvm.load_system("paper")
    path = tmp_path / "composed.urdf"
    assert main(["model", "show", "paper", "--write-urdf", str(path)]) == 0
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    assert model.nv == system.nv
