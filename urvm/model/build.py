"""Build the Pinocchio model of a composed system, with the hydrodynamic parameters of every body.

The result, :class:`SystemModel`, is built once and never mutated. The plant
(:mod:`urvm.dynamics.plant`) turns it into equations of motion.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy

from urvm.errors import ModelError
from urvm.model.compose import BODY_FRAME_LINK, Composition, compose
from urvm.model.hydro_params import RHO_SEAWATER, HydroSpec, geometric_coefficients

GRAVITY = 9.80665  # m/s^2, standard gravity (along +z of the NED world)
VEHICLE_JOINT = 1  # Pinocchio joint id of the free flyer (the vehicle body)


@dataclass(frozen=True)
class HydroElement:
    """One link's hydrodynamic parameters, placed on the Pinocchio joint that carries it.

    ``X_ej`` maps the joint's LOCAL twist to the element frame's twist (a constant motion
    transform); forces map back with ``X_ej.T``.
    """

    link: str
    owner: str  # "vehicle" or the arm's name
    joint: int  # Pinocchio joint id
    X_ej: np.ndarray  # (6,6)
    added_mass: np.ndarray  # (6,6), element frame
    linear_damping: np.ndarray  # (6,6), element frame, positive
    quadratic_damping: np.ndarray  # (6,6), element frame, positive
    linear_damping_forward_speed: np.ndarray  # (6,6), element frame, positive
    buoyancy_mass: float  # rho V, kg (the mass of displaced water)
    cob_j: np.ndarray  # (3,) centre of buoyancy in the joint frame, m
    volume: float  # m^3
    origin: str


@dataclass(frozen=True)
class BodyInfo:
    """What the model report says of one URDF link."""

    link: str
    owner: str
    file: str
    mass: float  # kg
    volume: float  # m^3
    rho: float  # kg/m^3
    com_B: np.ndarray  # (3,) centre of mass in the body frame at q0, m
    cob_B: np.ndarray | None  # (3,) centre of buoyancy in the body frame at q0, m
    hydro: str  # "given (...)", "derived (...)" or "none (...)"

    @property
    def net_buoyancy(self) -> float:
        """Buoyancy minus weight in water, N (positive: it floats up)."""
        return (self.rho * self.volume - self.mass) * GRAVITY


@dataclass(frozen=True)
class ArmInfo:
    """One mounted arm: where it is and which part of the tree is its own."""

    name: str
    root_link: str
    mount_frame_id: int  # Pinocchio frame of the arm's root link
    root_joints: tuple[int, ...]  # moving joints whose parent is the vehicle
    joints: tuple[int, ...]  # every moving joint of the arm
    v_indices: tuple[int, ...]  # columns of v that belong to the arm
    fixed_inertia: pin.Inertia  # arm links merged into the vehicle body, in the body frame
    fixed_elements: tuple[int, ...]  # indices into SystemModel.elements of those links


@dataclass(frozen=True)
class Thrusters:
    """Thrusters fixed to the vehicle; thrust along each frame's +x."""

    links: tuple[str, ...]
    frame_ids: tuple[int, ...]
    allocation: np.ndarray  # (6, n): body wrench = allocation @ thrusts
    max_thrust: np.ndarray  # (n,) N
    min_thrust: np.ndarray  # (n,) N
    time_constant: np.ndarray  # (n,) s

    def __len__(self) -> int:
        return len(self.links)


@dataclass(frozen=True)
class SystemModel:
    """Pinocchio model + per-body hydrodynamics + bookkeeping. Immutable."""

    name: str
    model: pin.Model
    visual_model: pin.GeometryModel
    collision_model: pin.GeometryModel
    composition: Composition
    elements: tuple[HydroElement, ...]
    bodies: tuple[BodyInfo, ...]
    arms: tuple[ArmInfo, ...]
    thrusters: Thrusters | None
    notes: tuple[str, ...] = field(default=())

    @property
    def urdf_xml(self) -> str:
        return self.composition.xml


def _se3(T: np.ndarray) -> pin.SE3:
    return pin.SE3(np.asarray(T[:3, :3]), np.asarray(T[:3, 3]))


def _derive_from_collision(link: yourdfpy.Link, file: str, rho: float, package_dirs) -> list[HydroSpec]:
    """Coefficients from the collision geometry of a link without a hydrodynamic block."""
    out = []
    for col in link.collisions:
        g = col.geometry
        T = np.eye(4) if col.origin is None else np.asarray(col.origin, dtype=float)
        if g.box is not None:
            kind, dims = "box", {"size": tuple(float(s) for s in g.box.size)}
        elif g.cylinder is not None:
            kind, dims = "cylinder", {"radius": float(g.cylinder.radius), "length": float(g.cylinder.length), "axis": "z"}
        elif g.sphere is not None:
            kind, dims = "sphere", {"radius": float(g.sphere.radius)}
        elif g.mesh is not None:
            box = _mesh_box(g.mesh, file, link.name, package_dirs)
            if box is None:
                continue
            center, size = box
            T = T @ np.block([[np.eye(3), center[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]])
            kind, dims = "box", {"size": tuple(float(s) for s in size)}
        else:
            continue
        c = geometric_coefficients(kind, dims, rho, file, link.name)
        out.append(
            HydroSpec(
                link=link.name, file=file, volume=c.volume, center_of_buoyancy=T[:3, 3].copy(), neutrally_buoyant=False,
                rho=rho, pose=T, added_mass=c.added_mass, linear_damping=c.linear_damping,
                quadratic_damping=c.quadratic_damping, linear_damping_forward_speed=np.zeros((6, 6)),
                origin=f"derived from collision {kind}: {c.method}",
            )
        )
    return out


def resolve_mesh(filename: str, package_dirs) -> Path | None:
    """Find a mesh file named in a URDF (absolute, ``file://`` or ``package://``)."""
    if filename.startswith("file://"):
        filename = filename[len("file://"):]
    if filename.startswith("package://"):
        rel = filename[len("package://"):]
        for d in package_dirs:
            p = Path(d) / rel
            if p.is_file():
                return p
        return None
    p = Path(filename)
    return p if p.is_file() else None


def _mesh_box(mesh, file, link, package_dirs):
    """Centre and size of a mesh's axis-aligned bounding box, or None with a warning."""
    path = resolve_mesh(mesh.filename, package_dirs)
    if path is None:
        warnings.warn(f"{file}: body '{link}': collision mesh '{mesh.filename}' not found; the link gets no hydrodynamics", stacklevel=4)
        return None
    import trimesh

    try:
        loaded = trimesh.load(str(path), force="mesh")
        lo, hi = loaded.bounds
        # The displaced volume is the mesh's own (convex hull when it is not watertight); the
        # box keeps the bounding box's proportions, scaled to that volume.
        volume = abs(loaded.volume) if loaded.is_watertight else abs(loaded.convex_hull.volume)
    except Exception as exc:  # trimesh raises many types
        warnings.warn(f"{file}: body '{link}': cannot read mesh '{path}' ({exc}); the link gets no hydrodynamics", stacklevel=4)
        return None
    scale = np.ones(3) if mesh.scale is None else np.broadcast_to(np.asarray(mesh.scale, dtype=float), (3,))
    size = np.maximum((hi - lo) * scale, 1e-4)
    volume *= abs(np.prod(scale))
    if volume > 0:
        size = size * (volume / np.prod(size)) ** (1.0 / 3.0)
    return 0.5 * (lo + hi) * scale, size


def _joint_placement(model: pin.Model, frame_id: int) -> tuple[int, pin.SE3]:
    frame = model.frames[frame_id]
    return frame.parentJoint, frame.placement


def build(composition: Composition, *, name: str = "custom") -> SystemModel:
    """Build the Pinocchio model and hydrodynamic elements of a composed URDF."""
    xml = composition.xml
    try:
        model = pin.buildModelFromXML(xml, pin.JointModelFreeFlyer())
    except Exception as exc:
        raise ModelError(f"Pinocchio could not build the composed model: {exc}", file=composition.vehicle_file) from None
    model.gravity = pin.Motion(np.array([0.0, 0.0, GRAVITY, 0.0, 0.0, 0.0]))
    for j in range(1, model.njoints):
        if model.inertias[j].mass <= 0.0:
            body = next((f.name for f in model.frames if f.parentJoint == j and f.type == pin.FrameType.BODY), model.names[j])
            raise ModelError(
                f"the body moved by joint '{model.names[j]}' has no mass (it and every link fixed to it are massless)",
                file=composition.link_source.get(body, composition.vehicle_file), body=body, field="inertial/mass",
            )
    package_dirs = list(composition.package_dirs)
    geoms = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for gtype, key in ((pin.GeometryType.VISUAL, "visual"), (pin.GeometryType.COLLISION, "collision")):
            try:
                geoms[key] = pin.buildGeomFromUrdfString(model, xml, gtype, package_dirs=package_dirs)
            except Exception:
                # Meshes that cannot be found: fall back to an empty geometry model.
                geoms[key] = pin.GeometryModel()

    urdf = yourdfpy.URDF.load(io.BytesIO(xml.encode()), build_scene_graph=False, load_meshes=False, filename_handler=yourdfpy.filename_handler_null)
    links = {l.name: l for l in urdf.robot.links}

    owner = {}
    for arm_name, arm_links in composition.arm_links.items():
        for l in arm_links:
            owner[l] = arm_name
    given = {h.link: h for h in composition.hydro}

    data = model.createData()
    q0 = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q0)

    elements: list[HydroElement] = []
    bodies: list[BodyInfo] = []
    for lname, link in links.items():
        if lname == BODY_FRAME_LINK:
            continue
        if not model.existFrame(lname, pin.FrameType.BODY):
            continue
        fid = model.getFrameId(lname, pin.FrameType.BODY)
        joint, jMl = _joint_placement(model, fid)
        file = composition.link_source.get(lname, composition.vehicle_file)
        who = owner.get(lname, "vehicle")
        if lname in given:
            specs = [given[lname]]
        else:
            specs = _derive_from_collision(link, file, RHO_SEAWATER, package_dirs)
        mass = 0.0 if link.inertial is None else float(link.inertial.mass)
        com_l = np.zeros(3) if link.inertial is None or link.inertial.origin is None else np.asarray(link.inertial.origin)[:3, 3]
        oMl = data.oMf[fid]
        volume, cob_acc, rho = 0.0, np.zeros(3), RHO_SEAWATER
        for spec in specs:
            lMe = _se3(spec.pose)
            jMe = jMl * lMe
            X_ej = jMe.inverse().action
            vol = spec.volume
            if spec.neutrally_buoyant:
                vol = mass / spec.rho
            cob_j = jMl.act(np.asarray(spec.center_of_buoyancy, dtype=float))
            elements.append(
                HydroElement(
                    link=lname, owner=who, joint=joint, X_ej=X_ej, added_mass=spec.added_mass,
                    linear_damping=spec.linear_damping, quadratic_damping=spec.quadratic_damping,
                    linear_damping_forward_speed=spec.linear_damping_forward_speed, buoyancy_mass=spec.rho * vol,
                    cob_j=cob_j, volume=vol, origin=spec.origin,
                )
            )
            volume += vol
            cob_acc += vol * oMl.act(np.asarray(spec.center_of_buoyancy, dtype=float))
            rho = spec.rho
        if specs:
            hydro_text = "; ".join(sorted({s.origin for s in specs}))
        elif link.collisions:
            hydro_text = "none (collision geometry could not be used)"
        else:
            hydro_text = "none (no block and no collision geometry)"
        bodies.append(
            BodyInfo(
                link=lname, owner=who, file=file, mass=mass, volume=volume, rho=rho, com_B=oMl.act(com_l),
                cob_B=cob_acc / volume if volume > 0 else None, hydro=hydro_text,
            )
        )

    arms = _arm_infos(model, composition, urdf, elements)
    thrusters = _thrusters(model, data, composition)
    return SystemModel(
        name=name, model=model, visual_model=geoms["visual"], collision_model=geoms["collision"], composition=composition,
        elements=tuple(elements), bodies=tuple(bodies), arms=tuple(arms), thrusters=thrusters,
    )


def _arm_infos(model, composition, urdf, elements) -> list[ArmInfo]:
    infos = []
    links = {l.name: l for l in urdf.robot.links}
    for name in composition.arm_names:
        arm_links = set(composition.arm_links[name])
        root = composition.arm_roots[name]
        fid = model.getFrameId(root, pin.FrameType.BODY)
        joints = []
        for jid in range(2, model.njoints):
            # A joint belongs to the arm when the link it moves does.
            body_frames = [f for f in model.frames if f.parentJoint == jid and f.type == pin.FrameType.BODY]
            if body_frames and body_frames[0].name in arm_links:
                joints.append(jid)
        root_joints = tuple(j for j in joints if model.parents[j] == VEHICLE_JOINT)
        v_idx = []
        for j in joints:
            v_idx.extend(range(model.idx_vs[j], model.idx_vs[j] + model.nvs[j]))
        fixed = pin.Inertia.Zero()
        for lname in arm_links:
            frame = model.frames[model.getFrameId(lname, pin.FrameType.BODY)]
            if frame.parentJoint != VEHICLE_JOINT:
                continue
            inertial = links[lname].inertial
            if inertial is None:
                continue
            T = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin)
            I_c = T[:3, :3] @ np.asarray(inertial.inertia) @ T[:3, :3].T
            fixed += frame.placement.act(pin.Inertia(float(inertial.mass), T[:3, 3].copy(), I_c))
        fixed_elements = tuple(i for i, e in enumerate(elements) if e.owner == name and e.joint == VEHICLE_JOINT)
        infos.append(
            ArmInfo(
                name=name, root_link=root, mount_frame_id=fid, root_joints=root_joints, joints=tuple(joints),
                v_indices=tuple(v_idx), fixed_inertia=fixed, fixed_elements=fixed_elements,
            )
        )
    return infos


def _thrusters(model, data, composition) -> Thrusters | None:
    specs = composition.thrusters
    if not specs:
        return None
    cols, fids = [], []
    oMb = data.oMi[VEHICLE_JOINT]
    for spec in specs:
        fid = model.getFrameId(spec.link, pin.FrameType.BODY)
        if model.frames[fid].parentJoint != VEHICLE_JOINT:
            raise ModelError("a thruster must be fixed to the vehicle body", file=spec.file, body=spec.link, field="thruster/link")
        bMt = oMb.actInv(data.oMf[fid])
        d = bMt.rotation[:, 0]
        p = bMt.translation
        cols.append(np.concatenate([d, np.cross(p, d)]))
        fids.append(fid)
    return Thrusters(
        links=tuple(s.link for s in specs), frame_ids=tuple(fids), allocation=np.array(cols).T,
        max_thrust=np.array([s.max_thrust for s in specs]), min_thrust=np.array([s.min_thrust for s in specs]),
        time_constant=np.array([s.time_constant for s in specs]),
    )


def build_system_model(vehicle, arms=(), *, name="custom") -> SystemModel:
    """Compose and build in one call."""
    return build(compose(vehicle, arms), name=name)
