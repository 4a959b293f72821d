"""Compose one vehicle URDF and any number of arm URDFs into one URDF.

The vehicle and the arms are parsed and checked with yourdfpy; each arm's root link is fixed
to a named vehicle frame with a pose; the result is one URDF whose root is the massless link
``urvm_body_frd``. This is the one place where the ROS convention of the files (body x
forward, y left, z up) meets urvm's body frame (x forward, y starboard, z down): the vehicle's
own root link hangs below ``urvm_body_frd`` through a fixed joint turned by π about x
(docs/conventions.md).
"""

from __future__ import annotations

import copy
import dataclasses
import logging
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yourdfpy

from urvm.errors import ModelError
from urvm.model.hydro_params import HydroSpec, ThrusterSpec, parse_hydro_blocks, parse_thrusters

BODY_FRAME_LINK = "urvm_body_frd"
# yourdfpy logs every mesh it cannot resolve while writing; urvm resolves meshes itself and warns once.
logging.getLogger("yourdfpy").setLevel(logging.ERROR)
_ROS_TO_FRD_RPY = (math.pi, 0.0, 0.0)


@dataclass(frozen=True)
class ArmMount:
    """One arm to mount on the vehicle.

    Parameters
    ----------
    urdf : str or Path
        The arm's URDF file. Its root link is fixed to the vehicle.
    mount_frame : str
        A link of the vehicle URDF that carries the arm.
    xyz : tuple of float
        Position of the arm's root link in the mount frame, m (the mount frame's own axes,
        as written in the vehicle URDF).
    rpy : tuple of float
        Orientation of the arm's root link in the mount frame, rad (URDF roll-pitch-yaw).
    name : str
        A name for the arm, used in reports, results and to prefix its links when they
        collide with names already in the model.
    """

    urdf: str | Path
    mount_frame: str = "arm_mount"
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = "arm"


@dataclass(frozen=True)
class Composition:
    """A composed URDF and what is known about where each part came from."""

    xml: str
    vehicle_file: str
    vehicle_root: str
    arm_names: tuple[str, ...]
    arm_roots: dict[str, str]  # arm name -> composed name of its root link
    arm_links: dict[str, tuple[str, ...]]  # arm name -> composed names of all its links
    arm_mount_joints: dict[str, str]  # arm name -> the fixed joint that mounts it
    link_source: dict[str, str]  # composed link name -> file it came from
    hydro: tuple[HydroSpec, ...]
    thrusters: tuple[ThrusterSpec, ...]
    package_dirs: tuple[str, ...]
    links_without_blocks: tuple[str, ...] = field(default=())

    def write(self, path: str | Path) -> Path:
        """Write the composed URDF to ``path`` and return the path."""
        path = Path(path)
        path.write_text(self.xml)
        return path


def _origin(xyz, rpy) -> np.ndarray:
    """Homogeneous transform of a URDF origin (xyz in m, rpy in rad: R = Rz(y) Ry(p) Rx(r))."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    T = np.eye(4)
    T[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    T[:3, 3] = xyz
    return T


def _read_urdf(path: Path) -> tuple[yourdfpy.Robot, ET.Element]:
    """Parse ``path`` twice: as XML (for the gazebo blocks) and with yourdfpy (the model)."""
    if not path.is_file():
        raise ModelError("file not found", file=path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        line, col = exc.position
        raise ModelError(f"malformed XML at line {line}, column {col}: {exc}", file=path) from None
    if root.tag != "robot":
        raise ModelError(f"the root element is <{root.tag}>, not <robot>", file=path)
    try:
        urdf = yourdfpy.URDF.load(
            str(path),
            build_scene_graph=False,
            load_meshes=False,
            filename_handler=yourdfpy.filename_handler_null,
        )
    except Exception as exc:  # yourdfpy raises several types, and sometimes plain ones
        raise ModelError(f"not a valid URDF: {exc}", file=path) from None
    return urdf.robot, root


def _check_links(robot: yourdfpy.Robot, path: Path) -> str:
    """Check the links' inertials and the tree; return the root link's name."""
    children = {j.child for j in robot.joints}
    names = [link.name for link in robot.links]
    link_names = set(names)
    for name in names:
        if names.count(name) > 1:
            raise ModelError("link name used twice", file=path, body=name)
    for joint in robot.joints:
        for end, attr in ((joint.parent, "parent"), (joint.child, "child")):
            if end not in link_names:
                raise ModelError(f"joint names {attr} link '{end}', which does not exist", file=path, body=joint.name, field=attr)
        if joint.type not in ("fixed", "revolute", "continuous", "prismatic"):
            raise ModelError(f"joint type '{joint.type}' is not supported (fixed, revolute, continuous, prismatic)", file=path, body=joint.name, field="type")
    roots = [n for n in names if n not in children]
    if len(roots) != 1:
        raise ModelError(f"expected one root link, found {roots}", file=path)
    moving_children = {j.child for j in robot.joints if j.type != "fixed"}
    for link in robot.links:
        inertial = link.inertial
        if inertial is None:
            if link.name in moving_children or link.name == roots[0] and not robot.joints:
                raise ModelError("link has no <inertial>, but it moves on its own joint", file=path, body=link.name, field="inertial")
            continue
        if inertial.mass == 0.0 and not np.any(inertial.inertia):
            continue  # a massless frame (end-effector, tool point); the moving body it rides on is checked at build
        check_inertial(inertial.mass, inertial.inertia, path, link.name)
    return roots[0]


def check_inertial(mass, inertia, path, body) -> None:
    """Raise ModelError unless ``mass`` > 0 and ``inertia`` is a physical inertia tensor."""
    if mass is None or not np.isfinite(mass) or mass <= 0.0:
        raise ModelError(f"mass must be positive, got {mass}", file=path, body=body, field="inertial/mass")
    I = np.asarray(inertia, dtype=float)
    if I.shape != (3, 3) or not np.all(np.isfinite(I)):
        raise ModelError("inertia must be six finite numbers", file=path, body=body, field="inertial/inertia")
    if not np.allclose(I, I.T):
        raise ModelError("inertia matrix is not symmetric", file=path, body=body, field="inertial/inertia")
    eig = np.linalg.eigvalsh(I)
    if eig[0] <= 0.0:
        raise ModelError(f"inertia matrix is not positive definite (eigenvalues {eig})", file=path, body=body, field="inertial/inertia")
    # Principal moments of a real body satisfy the triangle inequality (Featherstone 2008, §2.15).
    tol = 1e-9 * eig[-1]
    if eig[0] + eig[1] < eig[2] - tol:
        raise ModelError(f"principal moments {eig} violate the triangle inequality: no rigid body has them", file=path, body=body, field="inertial/inertia")


def _absolute_mesh_paths(robot: yourdfpy.Robot, base_dir: Path) -> None:
    """Make relative mesh filenames absolute, in place, so that the composed file finds them."""
    for link in robot.links:
        for geom_holder in list(link.visuals) + list(link.collisions):
            mesh = getattr(geom_holder.geometry, "mesh", None)
            if mesh is None or mesh.filename is None:
                continue
            name = mesh.filename
            if "://" in name or Path(name).is_absolute():
                continue
            mesh.filename = str((base_dir / name).resolve())


def _package_dirs(path: Path) -> list[str]:
    """Ancestors of ``path``: where ``package://`` URIs of the file are looked for."""
    return [str(p) for p in path.resolve().parents]


def compose(vehicle: str | Path, arms=()) -> Composition:
    """Compose a vehicle URDF and arm URDFs into one URDF with the body-FRD root.

    Parameters
    ----------
    vehicle : str or Path
        The vehicle URDF (ROS convention; its root link is the vehicle body).
    arms : sequence of ArmMount
        The arms to mount.

    Returns
    -------
    Composition
        The composed URDF text and the bookkeeping the model builder needs.
    """
    vehicle_path = Path(vehicle)
    v_robot, v_xml = _read_urdf(vehicle_path)
    v_root = _check_links(v_robot, vehicle_path)
    v_robot = copy.deepcopy(v_robot)
    _absolute_mesh_paths(v_robot, vehicle_path.parent)

    links = list(v_robot.links)
    joints = list(v_robot.joints)
    materials = {m.name: m for m in (v_robot.materials or [])}
    link_source = {link.name: str(vehicle_path) for link in links}
    hydro = list(parse_hydro_blocks(v_xml, vehicle_path, {l.name for l in links}))
    thrusters = list(parse_thrusters(v_xml, vehicle_path, {l.name for l in links}))
    package_dirs = _package_dirs(vehicle_path)

    body = yourdfpy.Link(name=BODY_FRAME_LINK)
    links.insert(0, body)
    joints.insert(
        0,
        yourdfpy.Joint(name=f"{BODY_FRAME_LINK}_to_{v_root}", type="fixed", parent=BODY_FRAME_LINK, child=v_root, origin=_origin((0, 0, 0), _ROS_TO_FRD_RPY)),
    )

    arm_names, arm_roots, arm_links, mount_joints = [], {}, {}, {}
    for arm in arms:
        if not isinstance(arm, ArmMount):
            arm = ArmMount(**arm)
        path = Path(arm.urdf)
        if arm.name in arm_names:
            raise ModelError(f"two arms are named '{arm.name}'", file=path, field="name")
        if arm.mount_frame not in link_source:
            raise ModelError(
                f"mount frame '{arm.mount_frame}' is not a link of the vehicle (links: {', '.join(sorted(link_source))})",
                file=vehicle_path,
                body=arm.mount_frame,
                field="mount_frame",
            )
        a_robot, a_xml = _read_urdf(path)
        a_root = _check_links(a_robot, path)
        a_robot = copy.deepcopy(a_robot)
        _absolute_mesh_paths(a_robot, path.parent)
        taken = set(link_source) | {j.name for j in joints}
        own = {l.name for l in a_robot.links} | {j.name for j in a_robot.joints}
        prefix = f"{arm.name}__" if own & taken else ""
        rename = {l.name: prefix + l.name for l in a_robot.links}
        for link in a_robot.links:
            links.append(dataclasses.replace(link, name=rename[link.name]))
            link_source[rename[link.name]] = str(path)
        for joint in a_robot.joints:
            joints.append(dataclasses.replace(joint, name=prefix + joint.name, parent=rename[joint.parent], child=rename[joint.child]))
        for m in a_robot.materials or []:
            materials.setdefault(m.name, m)
        mount_joint = f"urvm_mount_{arm.name}"
        joints.append(
            yourdfpy.Joint(name=mount_joint, type="fixed", parent=arm.mount_frame, child=rename[a_root], origin=_origin(arm.xyz, arm.rpy))
        )
        for spec in parse_hydro_blocks(a_xml, path, set(rename)):
            hydro.append(dataclasses.replace(spec, link=rename[spec.link]))
        arm_names.append(arm.name)
        arm_roots[arm.name] = rename[a_root]
        arm_links[arm.name] = tuple(rename.values())
        mount_joints[arm.name] = mount_joint
        package_dirs += [d for d in _package_dirs(path) if d not in package_dirs]

    robot = yourdfpy.Robot(name="urvm_system", links=links, joints=joints, materials=list(materials.values()))
    xml = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False).write_xml_string()
    if isinstance(xml, bytes):
        xml = xml.decode()
    given = {h.link for h in hydro}
    return Composition(
        xml=xml,
        vehicle_file=str(vehicle_path),
        vehicle_root=v_root,
        arm_names=tuple(arm_names),
        arm_roots=arm_roots,
        arm_links=arm_links,
        arm_mount_joints=mount_joints,
        link_source=link_source,
        hydro=tuple(hydro),
        thrusters=tuple(thrusters),
        package_dirs=tuple(package_dirs),
        links_without_blocks=tuple(l.name for l in links if l.name not in given and l.name != BODY_FRAME_LINK),
    )
