"""The meshcat scene of a urvm system: bodies, sea floor, trail and wrench arrows.

One scene description serves both the offline replay (:mod:`urvm.viz.replay`, commands
packed into an HTML file) and the live view (:mod:`urvm.viz.live`, commands sent to a
meshcat server). This module only *builds* meshcat commands; it never talks to a server.

The display frame, the colours and the arrow scales are those of :mod:`urvm.viz.drawing`.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path as FsPath

import numpy as np
import pinocchio as pin

with warnings.catch_warnings():  # meshcat 0.3.2 imports a module pyzmq deprecates
    warnings.filterwarnings("ignore", message="zmq.eventloop.ioloop is deprecated",
                            category=DeprecationWarning)
    import meshcat.geometry as mg
    from meshcat.commands import SetObject, SetProperty, SetTransform
    from meshcat.path import Path

from urvm.spatial import quat_from_rotation
from urvm.viz.drawing import (
    _ARROW_FAMILIES,
    COLORS,
    R_DN,
    ROOT,
    X_DN,
    Scales,
    _compose,
    _css,
    _rgb_int,
    _safe,
    _norms,
    nice_ceil,
    quaternion_from_y_to,
    quaternions_from_rotations,
    quaternions_from_y_to,
)

__all__ = ["CloneObject", "SceneOptions", "UvmsScene", "trail_command"]

#: Mesh file formats meshcat can draw.
MESH_SUFFIXES = (".dae", ".obj", ".stl")

# ----------------------------------------------------------------------------------------
# Command helpers
# ----------------------------------------------------------------------------------------


class RawCommand:
    """A meshcat command given as its lowered dict (``type``, ``path``, ...)."""

    __slots__ = ("data",)

    def __init__(self, data: dict):
        self.data = data

    def lower(self) -> dict:
        return self.data


class CloneObject:
    """Replay-only pseudo-command: draw at ``path`` a copy of the object at ``source``.

    The replay's loader clones the three.js object (sharing geometry and material), so a
    mesh used by several bodies is stored once in the HTML file. The live view sends the
    original command instead (:attr:`fallback`).
    """

    __slots__ = ("source", "path", "fallback", "ghost")

    def __init__(self, source: str, path: str, fallback, ghost: dict | None = None):
        self.source = source
        self.path = path
        self.fallback = fallback
        self.ghost = ghost  # {"color": int, "opacity": float}: the copy gets that translucent material


def _P(path: str) -> Path:
    return Path(tuple(e for e in path.split("/") if e))


def _set_object(path, obj, material=None):
    return SetObject(obj, material, _P(path))


def _set_transform(path, T):
    return SetTransform(np.asarray(T, dtype=float), _P(path))


def _set_property(path, key, value):
    return SetProperty(key, value, _P(path))


# ----------------------------------------------------------------------------------------
# Geometry
# ----------------------------------------------------------------------------------------

# three.js cylinders/cones are along +y; coal's are along +z. R_x(pi/2) takes +y to +z.
_T_Y_TO_Z = np.array([[1.0, 0.0, 0.0, 0.0],
                      [0.0, 0.0, -1.0, 0.0],
                      [0.0, 1.0, 0.0, 0.0],
                      [0.0, 0.0, 0.0, 1.0]])


def _aabb(geometry):
    """Local axis-aligned bounding box (lo, hi) of a coal geometry, or None."""
    try:
        geometry.computeLocalAABB()
        lo = np.array(geometry.aabb_local.min_, dtype=float)
        hi = np.array(geometry.aabb_local.max_, dtype=float)
    except Exception:  # noqa: BLE001 - any geometry type without an AABB
        return None
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))) or np.any(hi - lo <= 0):
        return None
    if np.max(hi - lo) > 1e3:
        return None
    return lo, hi


def _fallback_shape(geometry):
    """(meshcat geometry, static 4x4) standing in for a shape that cannot be drawn."""
    box = _aabb(geometry) if geometry is not None else None
    if box is None:
        return mg.Sphere(0.05), np.eye(4), "a 5 cm sphere"
    lo, hi = box
    T = np.eye(4)
    T[:3, 3] = 0.5 * (lo + hi)
    ext = hi - lo
    return mg.Box(ext.tolist()), T, f"a {ext[0]:.3g} x {ext[1]:.3g} x {ext[2]:.3g} m box"


def _primitive(geometry):
    """(meshcat geometry, static 4x4) for a coal primitive, or None."""
    try:
        import coal
    except ImportError:  # pragma: no cover - pin wheels ship coal
        return None
    if isinstance(geometry, coal.Box):
        return mg.Box((2.0 * np.asarray(geometry.halfSide)).tolist()), np.eye(4)
    if isinstance(geometry, coal.Sphere):
        return mg.Sphere(float(geometry.radius)), np.eye(4)
    if isinstance(geometry, coal.Capsule):
        from pinocchio.visualize.meshcat_visualizer import createCapsule

        return createCapsule(2.0 * geometry.halfLength, geometry.radius), np.eye(4)
    if isinstance(geometry, coal.Cylinder):
        return mg.Cylinder(2.0 * geometry.halfLength, float(geometry.radius)), _T_Y_TO_Z
    if isinstance(geometry, coal.Cone):
        return (mg.Cylinder(2.0 * geometry.halfLength, radiusTop=0.0,
                            radiusBottom=float(geometry.radius)), _T_Y_TO_Z)
    if isinstance(geometry, coal.Ellipsoid):
        return mg.Ellipsoid(np.asarray(geometry.radii, dtype=float)), np.eye(4)
    return None


def _mesh_file(go) -> str | None:
    p = getattr(go, "meshPath", "") or ""
    return p if FsPath(p).suffix.lower() in MESH_SUFFIXES else None


@dataclass
class _Body:
    """One drawn geometry object."""

    name: str  # geometry object name
    path: str  # node whose pose is animated
    index: int  # index in the visual model
    fallback: bool  # drawn as a stand-in
    shape_T: np.ndarray = field(default_factory=lambda: np.eye(4))  # transform of path/scaled/shape
    scale: np.ndarray = field(default_factory=lambda: np.ones(3))  # mesh scale (path/scaled)


# ----------------------------------------------------------------------------------------
# Arrows
# ----------------------------------------------------------------------------------------


@dataclass
class _Arrow:
    path: str
    family: str  # key of Scales / COLORS
    heads: int  # 1 for a force, 2 for a moment
    radius: float  # m, shaft radius
    label: str
    index: int = 0  # thruster index or arm index

    @property
    def head_length(self) -> float:
        hc = 6.0 * self.radius
        return hc * (1.0 + 0.6 * (self.heads - 1))


def _arrow_commands(a: _Arrow) -> list:
    color = COLORS[a.family]
    mat = mg.MeshLambertMaterial(color=color)
    hc = 6.0 * a.radius
    cmds = [
        _set_object(a.path + "/shaft/geom", mg.Cylinder(1.0, a.radius), mat),
        _set_transform(a.path + "/shaft/geom", _compose(position=[0.0, 0.5, 0.0])),
    ]
    for i in range(a.heads):
        p = a.path + f"/head/cone{i}"
        cmds.append(_set_object(p, mg.Cylinder(hc, radiusTop=0.0, radiusBottom=2.5 * a.radius),
                                mat))
        cmds.append(_set_transform(p, _compose(position=[0.0, 0.6 * hc * i + 0.5 * hc, 0.0])))
    return cmds


# ----------------------------------------------------------------------------------------
# The scene
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SceneOptions:
    """What a :class:`UvmsScene` draws.

    Attributes
    ----------
    meshes : bool
        Draw mesh files; with False every mesh is drawn as its bounding box.
    wrench : bool
        Commanded force and moment arrows at the vehicle origin.
    thrusters : bool
        One arrow per thruster.
    junctions : bool
        Force and moment arrows at each arm's mount.
    trail : bool
        The vehicle path.
    body_axes : bool
        A small FRD triad at the vehicle origin (x red, y green, z blue).
    anchor_N : tuple of float
        m, NED point drawn at the display origin.
    floor_depth : float or None
        m, NED z of the sea-floor grid (None: 2 system sizes below the anchor).
    floor_half_extent : float or None
        m, half side of the square grid (None: max(10, 5 sizes)).
    arrow_length : float or None
        m, length of the longest arrow of a family (None: the system size).
    """

    meshes: bool = True
    wrench: bool = True
    thrusters: bool = False
    junctions: bool = True
    trail: bool = True
    body_axes: bool = True
    anchor_N: tuple = (0.0, 0.0, 0.0)
    floor_depth: float | None = None
    floor_half_extent: float | None = None
    arrow_length: float | None = None


class UvmsScene:
    """Meshcat scene of one system: its setup commands and the node poses of a state.

    Parameters
    ----------
    system
        Object with ``model`` (pinocchio.Model, free-flyer root = body frame B, NED world),
        ``visual_model`` (pinocchio.GeometryModel), ``name``, ``arms`` (objects with
        ``name`` and ``mount_frame_id``) and ``thrusters`` (``frame_ids``, ``max_thrust``)
        or None.
    options : SceneOptions
        What to draw.
    q_ref : array_like, optional
        Configuration used to measure the system size (default: the neutral one).

    Notes
    -----
    The scene keeps its own ``pinocchio.Data`` and ``GeometryData``; the system is only
    read. :meth:`node_props` remembers the last direction of each arrow so that an arrow
    shrinking to zero does not spin.
    """

    def __init__(self, system, options: SceneOptions | None = None, q_ref=None):
        self.system = system
        self.options = options or SceneOptions()
        self.model = system.model
        self.visual_model = getattr(system, "visual_model", None)
        first = self.model.joints[1].shortname() if self.model.njoints > 1 else "no joint"
        if first != "JointModelFreeFlyer":
            raise ValueError("urvm.viz expects a model whose first joint is a free flyer "
                             f"(the vehicle body frame); got {first}")
        self.data = self.model.createData()
        self.vdata = (pin.GeometryData(self.visual_model)
                      if self.visual_model is not None else None)
        self.arms = list(getattr(system, "arms", None) or [])
        thr = getattr(system, "thrusters", None)
        self.thruster_frame_ids = list(getattr(thr, "frame_ids", None) or []) if thr else []
        if not self.thruster_frame_ids:
            self.options = replace(self.options, thrusters=False)
        if not self.arms:
            self.options = replace(self.options, junctions=False)

        self.q_ref = (pin.neutral(self.model) if q_ref is None
                      else np.asarray(q_ref, dtype=float))
        self.size = self._measure_size(self.q_ref)
        self.arrow_length = float(self.options.arrow_length or self.size)
        self.bodies: list[_Body] = []
        self._body_cmds: list = []
        self.fallbacks: list[str] = []  # names of geometry drawn as stand-ins
        self._build_bodies()
        self.arrows: list[_Arrow] = self._build_arrows()
        self._last_dir: dict[str, np.ndarray] = {}

    # -- size ----------------------------------------------------------------------------

    def _measure_size(self, q) -> float:
        """Radius (m) about the vehicle origin of the geometry's bounding boxes, in [0.3, 50]."""
        r = 0.0
        if self.visual_model is not None and self.visual_model.ngeoms:
            pin.forwardKinematics(self.model, self.data, q)
            pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.vdata)
            p0 = self.data.oMi[1].translation
            for i, go in enumerate(self.visual_model.geometryObjects):
                box = _aabb(go.geometry)
                M = self.vdata.oMg[i]
                if box is None:
                    corners = np.zeros((1, 3))
                else:
                    lo, hi = box
                    s = np.asarray(go.meshScale, dtype=float)
                    corners = np.array([[x, y, z] for x in (lo[0], hi[0])
                                        for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]) * s
                pts = corners @ M.rotation.T + M.translation
                r = max(r, float(np.max(np.linalg.norm(pts - p0, axis=1))))
        return float(min(max(r, 0.3), 50.0))

    # -- static scene --------------------------------------------------------------------

    def _build_bodies(self):
        if self.visual_model is None:
            return
        used = set()
        seen_mesh: dict[tuple, str] = {}
        for i, go in enumerate(self.visual_model.geometryObjects):
            name = _safe(go.name)
            base, k = name, 1
            while name in used:
                k += 1
                name = f"{base}_{k}"
            used.add(name)
            path = f"{ROOT}/bodies/{name}"
            shape = path + "/scaled/shape"
            color = np.asarray(go.meshColor, dtype=float)
            mat = mg.MeshLambertMaterial(color=_rgb_int(color))
            if color.size > 3 and color[3] < 1.0:
                mat.transparent, mat.opacity = True, float(color[3])

            cmds = []
            prim = _primitive(go.geometry)
            mesh = None if prim is not None else _mesh_file(go)
            problem = None  # why the geometry is drawn as a stand-in
            shape_T = np.eye(4)
            if prim is not None:
                g, shape_T = prim
                cmds += [_set_object(shape, g, mat), _set_transform(shape, shape_T)]
            elif mesh is not None and self.options.meshes and os.path.isfile(mesh):
                try:
                    cmd = self._mesh_command(go, mesh, shape, mat)
                except Exception as e:  # noqa: BLE001 - unreadable mesh or texture
                    problem = f"mesh file '{mesh}' of geometry '{go.name}' cannot be read ({e})"
                else:
                    key = (os.path.abspath(mesh), tuple(color.round(4)),
                           bool(go.overrideMaterial))
                    if key in seen_mesh:
                        cmd = CloneObject(seen_mesh[key], shape, cmd)
                    else:
                        seen_mesh[key] = shape
                    cmds.append(cmd)
            elif mesh is not None and self.options.meshes:
                problem = f"mesh file '{mesh}' of geometry '{go.name}' not found"
            elif mesh is None:
                problem = (f"geometry '{go.name}' ({type(go.geometry).__name__}) "
                           "cannot be drawn")
            if not cmds:  # a stand-in: warned about, unless meshes=False asked for boxes
                g, T, what = _fallback_shape(go.geometry)
                fmat = mat
                if problem is not None:
                    warnings.warn(f"urvm.viz: {problem}; drawing {what} instead",
                                  UserWarning, stacklevel=3)
                    fmat = mg.MeshLambertMaterial(color=COLORS["fallback"], opacity=0.6,
                                                  transparent=True)
                    self.fallbacks.append(go.name)
                shape_T = T
                cmds += [_set_object(shape, g, fmat), _set_transform(shape, T)]
            fallback = problem is not None
            scale = np.asarray(go.meshScale, dtype=float)
            cmds.append(_set_transform(path + "/scaled", _compose(scale=scale)))
            self._body_cmds += cmds
            self.bodies.append(_Body(go.name, path, i, fallback, np.asarray(shape_T, dtype=float), scale))

    @staticmethod
    def _mesh_command(go, mesh, shape_path, mat):
        suffix = FsPath(mesh).suffix.lower()
        if suffix == ".dae":
            try:
                from pinocchio.visualize.meshcat_visualizer import DaeMeshGeometry
            except ImportError:  # pragma: no cover
                DaeMeshGeometry = None
            if DaeMeshGeometry is not None:
                obj = DaeMeshGeometry(mesh)
                obj.path = _P(shape_path)
                if go.overrideMaterial:
                    obj.material = mat
                return RawCommand(obj.lower())
            return _set_object(shape_path, mg.DaeMeshGeometry.from_file(mesh), mat)
        if suffix == ".obj":
            return _set_object(shape_path, mg.ObjMeshGeometry.from_file(mesh), mat)
        return _set_object(shape_path, mg.StlMeshGeometry.from_file(mesh), mat)

    def _build_arrows(self) -> list[_Arrow]:
        o = self.options
        r = max(0.003, 0.015 * self.arrow_length)
        arrows = []
        if o.wrench:
            arrows.append(_Arrow(f"{ROOT}/wrench/force", "force", 1, r, "commanded force"))
            arrows.append(_Arrow(f"{ROOT}/wrench/moment", "moment", 2, 0.8 * r,
                                 "commanded moment"))
        if o.thrusters:
            for i in range(len(self.thruster_frame_ids)):
                arrows.append(_Arrow(f"{ROOT}/thrusters/{i}", "thrust", 1, 0.7 * r,
                                     f"thruster {i}", i))
        if o.junctions:
            for k, arm in enumerate(self.arms):
                name = _safe(getattr(arm, "name", f"arm{k}"))
                arrows.append(_Arrow(f"{ROOT}/junction/{k}_{name}/force", "junction_force",
                                     1, 0.8 * r, f"junction force {name}", k))
                arrows.append(_Arrow(f"{ROOT}/junction/{k}_{name}/moment", "junction_moment",
                                     2, 0.7 * r, f"junction moment {name}", k))
        return arrows

    def world_commands(self, anchor_N=None, *, floor_depth=None, floor_center_N=None,
                       floor_half_extent=None) -> list:
        """Commands that place the world: root transform, sea-floor grid, NED triad.

        Parameters
        ----------
        anchor_N : array_like, shape (3,), optional
            m, NED point drawn at the display origin (default: ``options.anchor_N``).
        floor_depth : float, optional
            m, NED z of the grid (default: ``options.floor_depth``, else the anchor depth
            plus 2 system sizes).
        floor_center_N : array_like, optional
            m, NED point the grid is centred on (default: the anchor).
        floor_half_extent : float, optional
            m, half side of the square grid (default: ``options.floor_half_extent``, else
            max(10 m, 5 sizes)). The grid has at most 41 lines each way, 1-2-5 spacing.
        """
        o = self.options
        anchor = np.asarray(o.anchor_N if anchor_N is None else anchor_N, dtype=float)
        if floor_depth is None:
            floor_depth = o.floor_depth
        zf = float(anchor[2] + 2.0 * self.size if floor_depth is None else floor_depth)
        c = anchor if floor_center_N is None else np.asarray(floor_center_N, dtype=float)
        half = floor_half_extent or o.floor_half_extent or max(10.0, 5.0 * self.size)
        step = nice_ceil(max(2.0 * half / 40.0, 0.25))
        half = step * math.ceil(half / step)
        cx, cy = step * round(c[0] / step), step * round(c[1] / step)
        ticks = np.arange(-half, half + 0.5 * step, step)
        seg = []
        for u in ticks:
            seg += [[cx + u, cy - half, zf], [cx + u, cy + half, zf],
                    [cx - half, cy + u, zf], [cx + half, cy + u, zf]]
        seg = np.asarray(seg, dtype=np.float32).T
        return [
            _set_transform(ROOT, X_DN(anchor)),
            # Sea floor: a square grid of lines in the plane z = floor depth (NED).
            _set_object(f"{ROOT}/seafloor",
                        mg.LineSegments(mg.PointsGeometry(seg),
                                        mg.LineBasicMaterial(color=COLORS["seafloor"]))),
            # NED triad at the anchor (x north red, y east green, z down blue).
            _set_object(f"{ROOT}/ned_axes", mg.triad(0.5 * self.size)),
            _set_transform(f"{ROOT}/ned_axes", _compose(position=anchor)),
        ]

    def setup_commands(self, *, camera=True, **world) -> list:
        """Commands that build the whole static scene (once, before any pose).

        Keyword arguments go to :meth:`world_commands`.
        """
        o = self.options
        cmds = [
            _set_property("/Grid", "visible", False),
            _set_property("/Axes", "visible", False),
            _set_property("/Background", "top_color", list(COLORS["background_top"])),
            _set_property("/Background", "bottom_color", list(COLORS["background_bottom"])),
        ]
        cmds += self.world_commands(**world)
        cmds += self._body_cmds
        if o.body_axes:
            cmds.append(_set_object(f"{ROOT}/body_axes", mg.triad(0.6 * self.size)))
        for a in self.arrows:
            cmds += _arrow_commands(a)
        if camera:
            # Camera offset from the orbit centre (the anchor): aft, starboard and above.
            # The camera node's frame is meshcat's y-up frame: (x, y, z)_D -> (x, z, -y).
            d_D = R_DN @ (np.array([-1.6, 2.0, -1.0]) * self.size)
            cmds.append(_set_property("/Cameras/default/rotated/<object>", "position",
                                      [float(d_D[0]), float(d_D[2]), float(-d_D[1])]))
        return cmds

    # -- state -> node properties --------------------------------------------------------

    def node_props(self, q, *, wrench_B=None, thrust=None, junction_wrenches_B=None,
                   scales: Scales | None = None) -> dict:
        """Pose and scale of every moving node for one state.

        Parameters
        ----------
        q : array_like, shape (nq,)
            Pinocchio configuration [x y z qx qy qz qw, joints].
        wrench_B : array_like, shape (6,), optional
            Commanded wrench on the vehicle, body frame, about the body origin (N, N·m).
        thrust : array_like, shape (n_thrusters,), optional
            Thruster forces (N), along each thruster frame's +x.
        junction_wrenches_B : array_like, shape (n_arms, 6), optional
            Wrench each arm exerts on the vehicle, body frame, about the mount (N, N·m).
        scales : Scales, optional
            Arrow scales (default: all 1).

        Returns
        -------
        dict
            ``{node path: {"position": (3,), "quaternion": (4,) xyzw, "scale": (3,)}}``,
            in NED below :data:`ROOT`; a missing key means "unchanged".
        """
        scales = scales or Scales()
        q = np.asarray(q, dtype=float)
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        props: dict[str, dict] = {}
        if self.vdata is not None:
            pin.updateGeometryPlacements(model, data, self.visual_model, self.vdata)
            for b in self.bodies:
                M = self.vdata.oMg[b.index]
                props[b.path] = {"position": M.translation.copy(),
                                 "quaternion": quat_from_rotation(M.rotation)}
        oMb = data.oMi[1]
        R_NB = oMb.rotation
        p_NB = oMb.translation.copy()
        if self.options.body_axes:
            props[f"{ROOT}/body_axes"] = {"position": p_NB,
                                          "quaternion": quat_from_rotation(R_NB)}
        zero6 = np.zeros(6)
        w = zero6 if wrench_B is None else np.asarray(wrench_B, dtype=float)
        for a in self.arrows:
            if a.family == "force":
                origin, vec = p_NB, R_NB @ w[:3]
            elif a.family == "moment":
                origin, vec = p_NB, R_NB @ w[3:6]
            elif a.family == "thrust":
                i = a.index
                M = data.oMf[self.thruster_frame_ids[i]]
                f = 0.0 if thrust is None else float(np.asarray(thrust, dtype=float)[i])
                origin, vec = M.translation.copy(), f * M.rotation[:, 0]
            else:
                k = a.index
                M = data.oMf[self.arms[k].mount_frame_id]
                jw = zero6 if junction_wrenches_B is None else np.asarray(
                    junction_wrenches_B, dtype=float)[k]
                vec = R_NB @ (jw[:3] if a.family == "junction_force" else jw[3:6])
                origin = M.translation.copy()
            props.update(self._arrow_props(a, origin, vec, getattr(scales, a.family)))
        return props

    def _arrow_props(self, a: _Arrow, origin, vec, scale) -> dict:
        n = float(np.linalg.norm(vec))
        L = n / scale if n > 0 else 0.0
        if L > 1e-9:
            d = vec / n
            self._last_dir[a.path] = d
        else:
            d = self._last_dir.get(a.path, np.array([0.0, 0.0, -1.0]))
            L = 0.0
        h = a.head_length
        s = min(1.0, L / h)
        ls = max(L - s * h, 1e-6)
        return {
            a.path: {"position": np.asarray(origin, dtype=float),
                     "quaternion": quaternion_from_y_to(d)},
            a.path + "/shaft": {"scale": np.array([1.0, ls, 1.0])},
            a.path + "/head": {"position": np.array([0.0, ls, 0.0]),
                               "scale": np.array([max(s, 1e-6)] * 3)},
        }

    def node_props_series(self, Q, *, wrench_B=None, thrust=None, junction_wrenches_B=None,
                          scales: Scales | None = None) -> dict:
        """:meth:`node_props` of every state of a series at once (the replay's key frames).

        The same values as calling :meth:`node_props` frame by frame (bit for bit: the same
        operations, vectorised over the frames), including the rule that an arrow of zero
        length keeps the last direction it had (it continues from, and updates, the
        directions remembered by earlier calls).

        Parameters
        ----------
        Q : array_like, shape (K, nq)
            Pinocchio configurations.
        wrench_B : array_like, shape (K, 6), optional
            Commanded wrenches, body frame, about the body origin (N, N·m).
        thrust : array_like, shape (K, n_thrusters), optional
            Thruster forces (N).
        junction_wrenches_B : array_like, shape (K, n_arms, 6), optional
            Junction wrenches, body frame, about each mount (N, N·m).
        scales : Scales, optional
            Arrow scales (default: all 1).

        Returns
        -------
        dict
            ``{node path: {property: (K, 3) or (K, 4) array}}``, the nodes and properties of
            :meth:`node_props` in the same order; row ``k`` is frame ``k``.
        """
        scales = scales or Scales()
        Q = np.asarray(Q, dtype=float).reshape(-1, self.model.nq)
        K = Q.shape[0]
        model, data = self.model, self.data
        gids = [b.index for b in self.bodies] if self.vdata is not None else []
        fids = [self.thruster_frame_ids[a.index] for a in self.arrows if a.family == "thrust"]
        fids += [self.arms[a.index].mount_frame_id for a in self.arrows
                 if a.family in ("junction_force", "junction_moment")]
        fids = list(dict.fromkeys(fids))
        H_g = np.empty((K, len(gids), 4, 4))  # oMg of each body
        H_b = np.empty((K, 4, 4))  # oMi of the vehicle
        H_f = np.empty((K, len(fids), 4, 4))  # oMf of the thruster and mount frames
        for k in range(K):
            pin.forwardKinematics(model, data, Q[k])
            pin.updateFramePlacements(model, data)
            H_b[k] = data.oMi[1].homogeneous
            for j, f in enumerate(fids):
                H_f[k, j] = data.oMf[f].homogeneous
            if gids:
                pin.updateGeometryPlacements(model, data, self.visual_model, self.vdata)
                oMg = self.vdata.oMg
                for j, g in enumerate(gids):
                    H_g[k, j] = oMg[g].homogeneous
        props: dict[str, dict] = {}
        if gids:
            quats = quaternions_from_rotations(H_g[:, :, :3, :3]).reshape(K, len(gids), 4)
            for j, b in enumerate(self.bodies):
                props[b.path] = {"position": H_g[:, j, :3, 3], "quaternion": quats[:, j]}
        R_NB, p_NB = H_b[:, :3, :3], H_b[:, :3, 3]
        if self.options.body_axes:
            props[f"{ROOT}/body_axes"] = {"position": p_NB,
                                          "quaternion": quaternions_from_rotations(R_NB)}
        w = np.zeros((K, 6)) if wrench_B is None else np.asarray(wrench_B, dtype=float).reshape(K, 6)
        for a in self.arrows:
            if a.family == "force":
                origin, vec = p_NB, (R_NB @ w[:, :3, None])[:, :, 0]
            elif a.family == "moment":
                origin, vec = p_NB, (R_NB @ w[:, 3:6, None])[:, :, 0]
            elif a.family == "thrust":
                M = H_f[:, fids.index(self.thruster_frame_ids[a.index])]
                f = np.zeros(K) if thrust is None else np.asarray(thrust, dtype=float).reshape(K, -1)[:, a.index]
                origin, vec = M[:, :3, 3], f[:, None] * M[:, :3, 0]
            else:
                M = H_f[:, fids.index(self.arms[a.index].mount_frame_id)]
                jw = (np.zeros((K, 6)) if junction_wrenches_B is None
                      else np.asarray(junction_wrenches_B, dtype=float).reshape(K, -1, 6)[:, a.index])
                sl = slice(0, 3) if a.family == "junction_force" else slice(3, 6)
                origin, vec = M[:, :3, 3], (R_NB @ jw[:, sl, None])[:, :, 0]
            props.update(self._arrow_props_series(a, origin, vec, getattr(scales, a.family)))
        return props

    def _arrow_props_series(self, a: _Arrow, origin, vec, scale) -> dict:
        """:meth:`_arrow_props` of every frame: ``origin`` and ``vec`` are (K, 3)."""
        K = vec.shape[0]
        n = _norms(vec)
        with np.errstate(divide="ignore", invalid="ignore"):
            L = np.where(n > 0, n / scale, 0.0)
        drawn = L > 1e-9
        L = np.where(drawn, L, 0.0)
        # Direction: the frame's own where drawn, else that of the last drawn frame before it
        # (or the remembered one, or -z, before the first).
        last = np.maximum.accumulate(np.where(drawn, np.arange(K), -1))
        quat = np.empty((K, 4))
        if drawn.any():
            d = vec[drawn] / n[drawn][:, None]
            quat[drawn] = quaternions_from_y_to(d)
            quat[~drawn & (last >= 0)] = quat[last[~drawn & (last >= 0)]]
        before = last < 0
        if before.any():
            quat[before] = quaternion_from_y_to(self._last_dir.get(a.path, np.array([0.0, 0.0, -1.0])))
        if drawn.any():
            self._last_dir[a.path] = vec[last[-1]] / n[last[-1]]
        h = a.head_length
        s = np.minimum(1.0, L / h)
        ls = np.maximum(L - s * h, 1e-6)
        one = np.ones(K)
        return {
            a.path: {"position": np.asarray(origin, dtype=float), "quaternion": quat},
            a.path + "/shaft": {"scale": np.stack([one, ls, one], axis=1)},
            a.path + "/head": {"position": np.stack([np.zeros(K), ls, np.zeros(K)], axis=1),
                               "scale": np.repeat(np.maximum(s, 1e-6)[:, None], 3, axis=1)},
        }

    def ghost_props_series(self, Q) -> dict:
        """:meth:`ghost_props` of every configuration of ``Q`` (K, nq): ``{node: {property: (K, d)}}``."""
        props: dict[str, dict] = {}
        if self.vdata is None:
            return props
        Q = np.asarray(Q, dtype=float).reshape(-1, self.model.nq)
        K, nb = Q.shape[0], len(self.bodies)
        H = np.empty((K, nb, 4, 4))
        for k in range(K):
            pin.forwardKinematics(self.model, self.data, Q[k])
            pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.vdata)
            oMg = self.vdata.oMg
            for j, b in enumerate(self.bodies):
                H[k, j] = oMg[b.index].homogeneous
        quats = quaternions_from_rotations(H[:, :, :3, :3]).reshape(K, nb, 4)
        for j, b in enumerate(self.bodies):
            props[b.path.replace(f"{ROOT}/bodies/", f"{self.GHOST}/", 1)] = {
                "position": H[:, j, :3, 3], "quaternion": quats[:, j]}
        return props

    @staticmethod
    def transform_commands(props: dict) -> list:
        """set_transform commands that put the nodes at ``props`` (see :meth:`node_props`)."""
        return [_set_transform(path, _compose(p.get("position"), p.get("quaternion"),
                                              p.get("scale")))
                for path, p in props.items()]

    # -- legend --------------------------------------------------------------------------

    # -- ghost ---------------------------------------------------------------------------

    GHOST = f"{ROOT}/ghost"

    def ghost_commands(self, color: int = 0x30C0FF, opacity: float = 0.35) -> list:
        """A translucent copy of every body below :attr:`GHOST`, to show a second configuration
        series (e.g. a measured pose beside the simulated one). Replay only: the copies are
        :class:`CloneObject` pseudo-commands of the bodies drawn by :meth:`setup_commands`."""
        style = {"color": int(color), "opacity": float(opacity)}
        cmds = []
        for b in self.bodies:
            path = b.path.replace(f"{ROOT}/bodies/", f"{self.GHOST}/", 1)
            cmds.append(CloneObject(b.path + "/scaled/shape", path + "/scaled/shape", None, ghost=style))
            cmds.append(_set_transform(path + "/scaled/shape", b.shape_T))
            cmds.append(_set_transform(path + "/scaled", _compose(scale=b.scale)))
        return cmds

    def ghost_props(self, q) -> dict:
        """Pose of every ghost body for configuration ``q`` (as :meth:`node_props` does for the bodies)."""
        props: dict[str, dict] = {}
        if self.vdata is None:
            return props
        q = np.asarray(q, dtype=float)
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.vdata)
        for b in self.bodies:
            M = self.vdata.oMg[b.index]
            props[b.path.replace(f"{ROOT}/bodies/", f"{self.GHOST}/", 1)] = {
                "position": M.translation.copy(), "quaternion": quat_from_rotation(M.rotation)}
        return props

    def legend(self, scales: Scales) -> list[tuple[str, str, str]]:
        """(css colour, label, scale text) for each drawn arrow family and line."""
        rows = []
        fam = {a.family for a in self.arrows}
        text = {
            "force": ("commanded force", "N/m"),
            "moment": ("commanded moment (double head)", "N·m/m"),
            "thrust": ("thruster force", "N/m"),
            "junction_force": ("arm → vehicle force at mount", "N/m"),
            "junction_moment": ("arm → vehicle moment at mount (double head)", "N·m/m"),
        }
        for k in _ARROW_FAMILIES:
            if k in fam:
                label, unit = text[k]
                rows.append((_css(COLORS[k]), label, f"{getattr(scales, k):g} {unit}"))
        if self.options.trail:
            rows.append((_css(COLORS["trail"]), "vehicle path", ""))
        rows.append((_css(COLORS["seafloor"]), "sea floor grid", ""))
        if self.fallbacks:
            rows.append((_css(COLORS["fallback"]), "missing mesh (stand-in)", ""))
        return rows


def trail_command(path: str, points_N) -> object:
    """A line through ``points_N`` (n, 3) NED points, drawn at node ``path``."""
    pts = np.asarray(points_N, dtype=np.float32).reshape(-1, 3)
    if pts.shape[0] == 1:
        pts = np.vstack([pts, pts])
    return _set_object(path, mg.Line(mg.PointsGeometry(pts.T.copy()),
                                     mg.LineBasicMaterial(color=COLORS["trail"])))
