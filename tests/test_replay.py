"""Replays (self-contained HTML) and the live viewer of urvm.viz.

The tests run on two systems (the ``uvms`` fixture): a synthetic one built in this file (a box
vehicle, two 3-link capsule arms and four thrusters, 11 geometry objects), which needs only
Pinocchio and meshcat, and the shipped ``urvm.load_system("paper")`` (skipped if it cannot be
loaded). ``synthetic_result`` makes a smooth made-up run for any system.
"""

from __future__ import annotations

import glob
import os
import re
import socket
import time
import warnings
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

coal = pytest.importorskip("coal")

from urvm.viz import LiveViewer, record_replay  # noqa: E402
from urvm.viz.drawing import R_DN, X_DN, auto_scales, nice_ceil, quaternion_from_y_to  # noqa: E402
from urvm.viz.meshcat_scene import CloneObject, SceneOptions, UvmsScene  # noqa: E402
from urvm.viz.replay import resample_result  # noqa: E402

# ----------------------------------------------------------------------------------------
# A synthetic UVMS
# ----------------------------------------------------------------------------------------


def _capsule_along_x(length):
    """Placement of a coal capsule (axis z) turned onto +x, starting at the joint."""
    R = pin.utils.rotate("y", np.pi / 2)
    return pin.SE3(R, np.array([length / 2, 0.0, 0.0]))


def make_test_system(name="synthetic_uvms"):
    """A free-flyer box vehicle (FRD body frame) with two 3-link arms and four thrusters.

    Returns a SimpleNamespace with the fields urvm.viz reads: ``model``, ``visual_model``,
    ``name``, ``arms`` (``name``, ``mount_frame_id``) and ``thrusters`` (``frame_ids``,
    ``max_thrust``).
    """
    model = pin.Model()
    model.name = name
    geom = pin.GeometryModel()
    ff = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "vehicle_joint")
    model.appendBodyToJoint(ff, pin.Inertia.FromBox(300.0, 1.6, 1.0, 0.6), pin.SE3.Identity())
    f_body = model.addBodyFrame("vehicle", ff, pin.SE3.Identity(), 0)
    hull = pin.GeometryObject("hull", ff, f_body, pin.SE3.Identity(), coal.Box(1.6, 1.0, 0.6))
    hull.meshColor = np.array([0.95, 0.75, 0.1, 1.0])
    geom.addGeometryObject(hull)

    arms = []
    for side, y in (("left", -0.3), ("right", 0.3)):
        mount = pin.SE3(np.eye(3), np.array([0.6, y, 0.35]))  # below the hull, forward
        f_mount = model.addFrame(pin.Frame(f"{side}_arm_mount", ff, f_body, mount,
                                           pin.FrameType.OP_FRAME))
        parent, placement, pframe = ff, mount, f_mount
        links = [("RZ", 0.25, pin.JointModelRZ()), ("RY", 0.5, pin.JointModelRY()),
                 ("RY", 0.4, pin.JointModelRY())]
        for k, (_, length, jm) in enumerate(links):
            j = model.addJoint(parent, jm, placement, f"{side}_joint{k + 1}")
            model.appendBodyToJoint(j, pin.Inertia.FromCylinder(5.0, 0.05, length),
                                    pin.SE3.Identity())
            fj = model.addFrame(pin.Frame(f"{side}_joint{k + 1}", j, pframe, pin.SE3.Identity(),
                                          pin.FrameType.JOINT))
            fb = model.addBodyFrame(f"{side}_link{k + 1}", j, pin.SE3.Identity(), fj)
            g = pin.GeometryObject(f"{side}_link{k + 1}", j, fb, _capsule_along_x(length),
                                   coal.Capsule(0.045, length))
            g.meshColor = np.array([0.7, 0.7, 0.75, 1.0])
            geom.addGeometryObject(g)
            parent, pframe = j, fb
            placement = pin.SE3(np.eye(3), np.array([length, 0.0, 0.0]))
        arms.append(SimpleNamespace(name=f"{side}_arm", mount_frame_id=f_mount))

    thr_ids = []
    for i, (x, y, yaw) in enumerate([(-0.8, -0.4, 0.0), (-0.8, 0.4, 0.0),
                                     (0.0, -0.55, np.pi / 2), (0.0, 0.55, np.pi / 2)]):
        X = pin.SE3(pin.utils.rotate("z", yaw), np.array([x, y, 0.0]))
        fid = model.addFrame(pin.Frame(f"thruster_{i}", ff, f_body, X, pin.FrameType.OP_FRAME))
        thr_ids.append(fid)
        # A duct along the thrust axis (+x of the thruster frame).
        g = pin.GeometryObject(f"thruster_{i}", ff, fid,
                               X * pin.SE3(pin.utils.rotate("y", np.pi / 2), np.zeros(3)),
                               coal.Cylinder(0.08, 0.2))
        g.meshColor = np.array([0.2, 0.2, 0.2, 1.0])
        geom.addGeometryObject(g)
    thrusters = SimpleNamespace(frame_ids=thr_ids, max_thrust=np.full(4, 500.0))
    return SimpleNamespace(name=name, model=model, visual_model=geom, arms=arms,
                           thrusters=thrusters)


def synthetic_result(system, duration=10.0, dt=0.01, depth=10.0):
    """A smooth made-up run: the vehicle drifts and turns, the arms swing, wrenches vary."""
    model = system.model
    t = np.arange(0.0, duration + 0.5 * dt, dt)
    n = t.size
    q = np.tile(pin.neutral(model), (n, 1))
    q[:, 0] = 1.5 * np.sin(0.3 * t)
    q[:, 1] = 0.8 * np.sin(0.2 * t)
    q[:, 2] = depth + 0.3 * np.sin(0.5 * t)
    for i in range(n):
        rpy = np.array([0.1 * np.sin(0.7 * t[i]), 0.05 * np.sin(0.4 * t[i]),
                        0.8 * np.sin(0.15 * t[i])])
        q[i, 3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(rpy)).coeffs()
    for j in range(7, model.nq):
        q[:, j] = 0.8 * np.sin(0.4 * t + j)
    v = np.zeros((n, model.nv))
    w = np.stack([200 * np.sin(0.5 * t), 120 * np.cos(0.3 * t), 80 * np.sin(0.9 * t),
                  20 * np.sin(0.2 * t), 30 * np.cos(0.6 * t), 40 * np.sin(0.25 * t)], axis=1)
    n_arms = len(system.arms)
    jw = np.zeros((n, n_arms, 6))
    for k in range(n_arms):
        jw[:, k, :3] = np.stack([30 * np.sin(0.8 * t + k), 20 * np.cos(0.5 * t),
                                 -40 + 10 * np.sin(t)], axis=1)
        jw[:, k, 3:] = np.stack([5 * np.sin(0.3 * t), 8 * np.cos(0.7 * t + k),
                                 3 * np.sin(0.2 * t)], axis=1)
    thr = getattr(system, "thrusters", None)
    nt = len(thr.frame_ids) if thr is not None else 0
    thrust = np.stack([400 * np.sin(0.3 * t + i) for i in range(nt)], axis=1) if nt else None
    return SimpleNamespace(t=t, q=q, v=v, wrench_body=w, thrust=thrust,
                           junction_wrenches=jw, system_name=system.name,
                           meta={"scenario": "synthetic", "dt": dt})


@pytest.fixture(scope="module", params=["synthetic", "paper"])
def uvms(request):
    """The systems the replay tests draw: the synthetic one above and the shipped one."""
    if request.param == "synthetic":
        return make_test_system()
    import urvm

    try:
        return urvm.load_system("paper")
    except Exception as e:  # noqa: BLE001 - the shipped system is not viz's to test
        pytest.skip(f'urvm.load_system("paper") failed: {e}')


@pytest.fixture(scope="module")
def run10(uvms):
    return synthetic_result(uvms, duration=10.0)


# ----------------------------------------------------------------------------------------
# Helpers
# ----------------------------------------------------------------------------------------

_EXTERNAL = [
    re.compile(r"<script[^>]*\bsrc\s*=", re.I),
    re.compile(r"<link\b", re.I),
    re.compile(r"<(?:img|iframe|source|video|audio|embed|object)\b[^>]*\b(?:src|data)\s*=", re.I),
    re.compile(r"""\b(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", re.I),
    re.compile(r"""url\(\s*["']?\s*(?:https?:)?//""", re.I),
    re.compile(r"@import", re.I),
    re.compile(r"""(?:fetch|importScripts)\(\s*["'`]https?:""", re.I),
]


def external_references(page: str) -> list[str]:
    """Snippets of ``page`` that would load something from another host."""
    hits = []
    for rx in _EXTERNAL:
        hits += [page[max(0, m.start() - 40):m.end() + 60] for m in rx.finditer(page)]
    # Any absolute http(s) URL other than XML namespace names (which are never fetched).
    for m in re.finditer(r"https?://[^\s\"'<>)]+", page):
        if not m.group(0).startswith("http://www.w3.org/"):
            hits.append(m.group(0))
    return hits


# ----------------------------------------------------------------------------------------
# Pure functions
# ----------------------------------------------------------------------------------------


def test_root_transform_is_rx_pi():
    # Closed form: R_x(pi) = diag(1, -1, -1); NED (x, y, z) -> display (x, -y, -z).
    np.testing.assert_allclose(R_DN, pin.utils.rotate("x", np.pi), atol=1e-15)
    X = X_DN([2.0, 3.0, 10.0])
    np.testing.assert_allclose(X @ [2.0, 3.0, 10.0, 1.0], [0, 0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(X @ [3.0, 3.0, 11.0, 1.0], [1.0, 0.0, -1.0, 1.0], atol=1e-15)


def test_nice_ceil_and_auto_scales():
    assert [nice_ceil(x) for x in (0.9, 1.0, 1.01, 2.4, 2.6, 6.0, 0.012)] == \
        [1.0, 1.0, 2.0, 2.5, 5.0, 10.0, 0.02]
    w = np.zeros((3, 6))
    w[1, :3] = [300.0, 400.0, 0.0]  # |f| = 500 N
    s = auto_scales(2.0, wrench_B=w, given={"moment": 7.0})
    assert s.force == 250.0 and s.moment == 7.0 and s.thrust == 1.0
    with pytest.raises(ValueError):
        auto_scales(1.0, given={"torque": 1.0})


@pytest.mark.parametrize("d", [[1, 0, 0], [0, 1, 0], [0, -1, 0], [0.3, -0.2, 0.9]])
def test_quaternion_from_y_to(d):
    x, y, z, w = quaternion_from_y_to(d)
    R = pin.Quaternion(w, x, y, z).toRotationMatrix()
    np.testing.assert_allclose(R @ [0, 1, 0], np.asarray(d) / np.linalg.norm(d), atol=1e-12)


def test_resample_interpolates_on_the_manifold(uvms, run10):
    rs = resample_result(uvms.model, run10, fps=30)
    assert rs["t"][0] == 0.0 and rs["t"][-1] == pytest.approx(10.0)
    assert rs["q"].shape == (301, uvms.model.nq)
    np.testing.assert_allclose(np.linalg.norm(rs["q"][:, 3:7], axis=1), 1.0, atol=1e-12)
    # At a sample instant, resampling returns the sample (t = 1 s is sample 100).
    np.testing.assert_allclose(rs["q"][30], run10.q[100], atol=1e-9)
    assert rs["junction_wrenches"].shape == (301, len(uvms.arms), 6)


def test_arrow_points_along_world_force(uvms):
    # A pure surge force on a vehicle yawed by 90 deg must point east in NED.
    scene = UvmsScene(uvms, SceneOptions(thrusters=True))
    q = pin.neutral(uvms.model)
    q[3:7] = pin.Quaternion(pin.utils.rotate("z", np.pi / 2)).coeffs()
    props = scene.node_props(q, wrench_B=[100.0, 0, 0, 0, 0, 0],
                             scales=auto_scales(1.0, wrench_B=[[100.0, 0, 0, 0, 0, 0]]))
    x, y, z, w = props["/meshcat/urvm/wrench/force"]["quaternion"]
    d = pin.Quaternion(w, x, y, z).toRotationMatrix() @ [0, 1, 0]
    np.testing.assert_allclose(d, [0, 1, 0], atol=1e-12)
    # 100 N at 100 N/m: tip at 1 m (shaft + head).
    a = next(a for a in scene.arrows if a.family == "force")
    ls = props["/meshcat/urvm/wrench/force/shaft"]["scale"][1]
    hs = props["/meshcat/urvm/wrench/force/head"]["scale"][0]
    assert ls + hs * a.head_length == pytest.approx(1.0)


# ----------------------------------------------------------------------------------------
# Replays
# ----------------------------------------------------------------------------------------


def test_replay_is_self_contained_html(uvms, run10, tmp_path):
    info = record_replay(uvms, run10, tmp_path / "sub" / "replay.html", fps=30)
    page = info.path.read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>")
    assert "MeshCat.Viewer" in page and "urvm-data" in page
    assert '"animation":{"options"' in page  # the animation is there
    assert info.n_frames == 301 and info.duration == pytest.approx(10.0)
    assert info.n_tracks > 20
    assert external_references(page) == []
    # Reasonable: viewer (~0.85 MB) + 10 s of animation.
    assert 0.8e6 < info.size_bytes < 2.0e6
    size = UvmsScene(uvms, q_ref=run10.q[0]).size
    assert info.scales.thrust == nice_ceil(np.max(np.abs(run10.thrust)) / size)


def test_replay_commands_decode(uvms, run10, tmp_path):
    """The embedded commands are meshcat commands for the expected nodes and tracks."""
    import base64
    import json

    import umsgpack

    info = record_replay(uvms, run10, tmp_path / "r.html", fps=10, actuation="both")
    page = info.path.read_text(encoding="utf-8")
    raw = re.search(r'<script id="urvm-data" type="application/json">(.*?)</script>',
                    page, re.S).group(1)
    data = json.loads(raw)
    cmds = [umsgpack.unpackb(base64.b64decode(c)) for c in data["commands"]
            if isinstance(c, str)]
    paths = {c["path"] for c in cmds}
    assert "/meshcat/urvm" in paths
    root = next(c for c in cmds if c["path"] == "/meshcat/urvm" and c["type"] == "set_transform")
    M = np.array(root["matrix"]).reshape(4, 4).T  # column-major on the wire
    np.testing.assert_allclose(M[:3, :3], R_DN)
    scene = UvmsScene(uvms, SceneOptions(thrusters=True))
    expected = {"/meshcat/urvm/seafloor", "/meshcat/urvm/ned_axes"}
    expected |= {b.path + "/scaled/shape" for b in scene.bodies}
    expected |= {a.path + "/shaft/geom" for a in scene.arrows}
    expected |= {a.path + "/head/cone1" for a in scene.arrows if a.heads == 2}
    assert {a.family for a in scene.arrows} == {"force", "moment", "thrust", "junction_force",
                                                "junction_moment"}
    assert expected <= paths, sorted(expected - paths)
    anim = data["animation"]
    clips = {c["path"]: c["tracks"] for c in anim["clips"]}
    # The vehicle's first geometry: its NED position at each key equals Pinocchio's oMg.
    body = scene.bodies[0]
    tr = {t["name"]: t for t in clips[body.path]}
    times = np.frombuffer(base64.b64decode(anim["times"][tr[".position"]["times"]]), "<f4")
    np.testing.assert_allclose(times, np.arange(101) / 10.0, atol=1e-6)  # seconds
    pos = np.frombuffer(base64.b64decode(tr[".position"]["values"]), "<f4").reshape(-1, 3)
    data_, gdata = uvms.model.createData(), pin.GeometryData(uvms.visual_model)
    for k, q in enumerate(run10.q[::10]):
        pin.forwardKinematics(uvms.model, data_, q)
        pin.updateGeometryPlacements(uvms.model, data_, uvms.visual_model, gdata)
        np.testing.assert_allclose(pos[k], gdata.oMg[body.index].translation, atol=1e-5)
    assert tr[".quaternion"]["type"] == "quaternion"
    assert any(p.startswith("/meshcat/urvm/trail/") for p in clips)
    assert data["info"]["scales"]["junction_force"] > 0


def test_ghost_draws_a_second_configuration_series(uvms, run10, tmp_path):
    """A ghost (e.g. a measured pose): a translucent clone of every body, animated along its own
    configurations. Reference: Pinocchio's geometry placements of the ghost's q at the key frames."""
    import base64
    import json

    ghost_q = run10.q.copy()
    ghost_q[:, 0] += 0.5  # 0.5 m north of the simulated vehicle
    ghost_q[:, 7:] *= -1.0  # the arms mirrored
    info = record_replay(uvms, run10, tmp_path / "g.html", fps=10, ghost=(run10.t, ghost_q), ghost_label="measured pose")
    page = info.path.read_text(encoding="utf-8")
    data = json.loads(re.search(r'<script id="urvm-data" type="application/json">(.*?)</script>', page, re.S).group(1))
    scene = UvmsScene(uvms)
    clones = {c["clone"][1]: c for c in data["commands"] if isinstance(c, dict) and "ghost" in c}
    ghost_paths = {b.path.replace("/meshcat/urvm/bodies/", "/meshcat/urvm/ghost/") for b in scene.bodies}
    assert set(clones) == {p + "/scaled/shape" for p in ghost_paths}
    assert all(0 < c["ghost"]["opacity"] < 1 for c in clones.values())
    assert ["#30c0ff", "measured pose", ""] in data["info"]["legend"]
    clips = {c["path"]: c["tracks"] for c in data["animation"]["clips"]}
    data_, gdata = uvms.model.createData(), pin.GeometryData(uvms.visual_model)
    for b in scene.bodies[:3]:
        tr = {t["name"]: t for t in clips[b.path.replace("/meshcat/urvm/bodies/", "/meshcat/urvm/ghost/")]}
        pos = np.frombuffer(base64.b64decode(tr[".position"]["values"]), "<f4").reshape(-1, 3)
        for k, q in enumerate(ghost_q[::10]):
            pin.forwardKinematics(uvms.model, data_, q)
            pin.updateGeometryPlacements(uvms.model, data_, uvms.visual_model, gdata)
            np.testing.assert_allclose(pos[k], gdata.oMg[b.index].translation, atol=1e-5)
    with pytest.raises(ValueError, match="ghost's q has shape"):
        record_replay(uvms, run10, tmp_path / "bad.html", ghost=(run10.t, ghost_q[:, :5]))


def test_replay_60s_size(uvms, tmp_path):
    """60 s at 30 frames/s with every arrow stays under 5 MB (11 and 13 bodies)."""
    run = synthetic_result(uvms, duration=60.0, dt=0.01)
    t0 = time.perf_counter()
    info = record_replay(uvms, run, tmp_path / "r60.html", fps=30)
    elapsed = time.perf_counter() - t0
    print(f"\n60 s replay: {info.size_bytes / 1e6:.2f} MB, {info.n_frames} frames, "
          f"{info.n_tracks} tracks, {elapsed:.2f} s to write")
    assert info.n_frames == 1801
    assert info.size_bytes < 5e6


def test_missing_mesh_warns_and_falls_back(tmp_path):
    system = make_test_system()
    run10 = synthetic_result(system, duration=10.0)
    # A hull mesh (a BVH, as Pinocchio loads it) whose file has since disappeared.
    bvh = coal.BVHModelOBBRSS()
    v = np.array([[x, y, z] for x in (-0.4, 0.4) for y in (-0.2, 0.2) for z in (-0.1, 0.1)])
    bvh.beginModel(12, 8)
    bvh.addVertices(v)
    bvh.addTriangles(np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5],
                               [0, 5, 1], [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4],
                               [1, 5, 7], [1, 7, 3]]))
    bvh.endModel()
    ff = system.model.getJointId("vehicle_joint")
    go = pin.GeometryObject("camera_pod", ff, pin.SE3(np.eye(3), np.array([0.8, 0, 0.3])),
                            bvh)
    go.meshPath = str(tmp_path / "gone" / "camera_pod.stl")
    system.visual_model.addGeometryObject(go)
    # The same mesh file twice is stored once (the second body is a clone).
    stl = tmp_path / "fin.stl"
    stl.write_text("solid fin\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                   "vertex 0.2 0 0\nvertex 0 0.2 0\nendloop\nendfacet\nendsolid fin\n")
    for k in range(2):
        g = pin.GeometryObject(f"fin{k}", ff, pin.SE3(np.eye(3), np.array([-0.8, 0, -0.3 - k])),
                               bvh)
        g.meshPath = str(stl)
        system.visual_model.addGeometryObject(g)
    # A mesh file that is there but cannot be parsed.
    broken = tmp_path / "sonar.dae"
    broken.write_text("this is not COLLADA")
    g = pin.GeometryObject("sonar", ff, pin.SE3(np.eye(3), np.array([0.0, 0, 0.4])), bvh)
    g.meshPath = str(broken)
    system.visual_model.addGeometryObject(g)

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        info = record_replay(system, run10, tmp_path / "r.html", fps=5)
    messages = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    assert len(messages) == 2, messages
    assert re.search(r"camera_pod\.stl.*camera_pod.*not found.*0\.8 x 0\.4 x 0\.2 m box",
                     messages[0])
    assert re.search(r"sonar\.dae.*'sonar' cannot be read", messages[1])
    assert info.fallbacks == ("camera_pod", "sonar")
    page = info.path.read_text(encoding="utf-8")
    assert '"clone":["/meshcat/urvm/bodies/fin0/scaled/shape",' \
           '"/meshcat/urvm/bodies/fin1/scaled/shape"]' in page
    assert "missing mesh" in page  # the legend says what magenta means

    # The stand-in is a box of the mesh's bounding size, at the bounding box centre.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = UvmsScene(system)
    shape = "/meshcat/urvm/bodies/camera_pod/scaled/shape"
    lowered = [c.lower() for c in scene._body_cmds if not isinstance(c, CloneObject)]
    obj = next(c for c in lowered if c["path"] == shape and c["type"] == "set_object")
    box = obj["object"]["geometries"][0]
    assert box["type"] == "BoxGeometry"
    assert [box["width"], box["height"], box["depth"]] == pytest.approx([0.8, 0.4, 0.2])
    assert obj["object"]["materials"][0]["color"] == 0xFF00FF
    T = next(c for c in lowered if c["path"] == shape and c["type"] == "set_transform")
    np.testing.assert_allclose(np.reshape(T["matrix"], (4, 4)).T, np.eye(4), atol=1e-12)
    assert any(isinstance(c, CloneObject) for c in scene._body_cmds)

    # meshes=False: every mesh becomes its bounding box, silently.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        info = record_replay(system, run10, tmp_path / "nomesh.html", fps=5, meshes=False)
    assert info.fallbacks == ()


def _ur5_paths():
    share = glob.glob(os.path.join(os.path.dirname(pin.__file__), "..", "..", "..", "..",
                                   "share", "example-robot-data"))
    if not share:
        pytest.skip("example-robot-data not found")
    share = os.path.dirname(os.path.abspath(share[0]))
    urdf = os.path.join(share, "example-robot-data", "robots", "ur_description", "urdf",
                        "ur5_robot.urdf")
    if not os.path.isfile(urdf):
        pytest.skip("ur5 URDF not found")
    return urdf, share


def test_replay_with_urdf_meshes(tmp_path):
    """A URDF with DAE meshes (example-robot-data's UR5 on a free flyer) embeds them."""
    urdf, share = _ur5_paths()
    model, _, visual = pin.buildModelsFromUrdf(urdf, share, pin.JointModelFreeFlyer())
    system = SimpleNamespace(name="ur5", model=model, visual_model=visual, arms=[],
                             thrusters=None)
    t = np.linspace(0.0, 2.0, 21)
    q = np.tile(pin.neutral(model), (t.size, 1))
    q[:, 7] = np.sin(t)
    result = SimpleNamespace(t=t, q=q, v=None, wrench_body=np.zeros((t.size, 6)), thrust=None,
                             junction_wrenches=None, system_name="ur5", meta={})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        info = record_replay(system, result, tmp_path / "ur5.html", fps=10)
    page = info.path.read_text(encoding="utf-8")
    assert info.size_bytes > 5e6  # the DAE files (6.4 MB) are inside
    assert external_references(page) == []

    # Missing mesh files: warning naming file and geometry, box stand-in, no crash.
    vm = visual.copy()
    vm.geometryObjects[0].meshPath = str(tmp_path / "nowhere" / "base.dae")
    system.visual_model = vm
    with pytest.warns(UserWarning, match=r"nowhere.base\.dae.*base_link_0"):
        info = record_replay(system, result, tmp_path / "ur5b.html", fps=10)
    assert info.fallbacks == ("base_link_0",)


# ----------------------------------------------------------------------------------------
# Live viewer
# ----------------------------------------------------------------------------------------


def _can_bind_localhost() -> bool:
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.bind(("127.0.0.1", 0))
        return True
    except OSError:
        return False


@pytest.fixture
def live_viewer(uvms):
    if not _can_bind_localhost():
        pytest.skip("cannot bind 127.0.0.1")
    try:
        viewer = LiveViewer(uvms, start_timeout=20.0)
    except Exception as e:  # noqa: BLE001 - any reason the server cannot start
        pytest.skip(f"meshcat server cannot start: {e}")
    yield viewer
    viewer.close()


def test_live_viewer_streams_without_browser(uvms, run10, live_viewer, capsys):
    v = live_viewer
    assert v.url.startswith("http://127.0.0.1:")
    pid = v.server_pid
    for i in range(0, 200, 10):
        v.show(run10.q[i], wrench_B=run10.wrench_body[i],
               junction_wrenches_B=run10.junction_wrenches[i], thrust=run10.thrust[i])
    for i in range(0, 100):
        v.update(run10.t[i], run10.q[i], run10.v[i])
    v.close()
    v.close()  # idempotent
    assert v.closed
    # The server process is gone.
    for _ in range(50):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        pytest.fail("meshcat server still running after close()")


def test_live_viewer_context_manager(uvms, run10):
    if not _can_bind_localhost():
        pytest.skip("cannot bind 127.0.0.1")
    try:
        with LiveViewer(uvms, every=5, start_timeout=20.0) as v:
            for i in range(50):
                v.update(run10.t[i], run10.q[i], run10.v[i])
            assert v.frames_shown == 10
            url = v.url
    except RuntimeError as e:
        if "meshcat server" in str(e):
            pytest.skip(str(e))
        raise
    assert v.closed and url


def test_live_viewer_accepts_partial_states(live_viewer, uvms):
    q = pin.neutral(uvms.model)
    shown = live_viewer.frames_shown
    live_viewer.show(q)  # no wrench: the arrows collapse
    live_viewer.show(q, wrench_B=np.ones(6))  # a commanded wrench alone (no arrow of its own by default)
    collapsed = {path: T.copy() for path, T in live_viewer._last.items()}
    live_viewer.show(q, junction_wrenches_B=np.ones((len(uvms.arms), 6)))
    assert live_viewer.frames_shown == shown + 3
    moved = {path for path, T in live_viewer._last.items() if path not in collapsed or not np.allclose(T, collapsed[path])}
    assert moved and all("/junction/" in path for path in moved), moved  # only the junction arrows redrawn

# ----------------------------------------------------------------------------------------
# The replay's series path (all key frames at once) against the per-frame path
# ----------------------------------------------------------------------------------------


def _with_zero_windows(result):
    """``result`` with every actuator and junction input zero over the first 0.5 s and over
    [3 s, 4 s): the zero-length arrow rule (keep the last direction) at the start and mid-run."""
    r = SimpleNamespace(**vars(result))
    off = (r.t < 0.5) | ((r.t >= 3.0) & (r.t < 4.0))
    for name in ("wrench_body", "thrust", "junction_wrenches"):
        a = getattr(r, name)
        if a is not None:
            a = np.array(a)
            a[off] = 0.0
            setattr(r, name, a)
    return r


def _per_frame_series(scene, Q, wrench_B=None, thrust=None, junction_wrenches_B=None, scales=None):
    """The reference: :meth:`UvmsScene.node_props` called frame by frame, stacked per property."""
    frames = [scene.node_props(Q[k], wrench_B=None if wrench_B is None else wrench_B[k],
                               thrust=None if thrust is None else thrust[k],
                               junction_wrenches_B=None if junction_wrenches_B is None else junction_wrenches_B[k],
                               scales=scales) for k in range(len(Q))]
    return {node: {prop: np.array([f[node][prop] for f in frames]) for prop in frames[0][node]}
            for node in frames[0]}


def _ghost_per_frame_series(scene, Q):
    frames = [scene.ghost_props(q) for q in Q]
    return {node: {prop: np.array([f[node][prop] for f in frames]) for prop in frames[0][node]}
            for node in frames[0]}


def _assert_same_series(a, b):
    assert list(a) == list(b)  # the same nodes in the same order (the replay's track order)
    for node in a:
        assert list(a[node]) == list(b[node]), node
        for prop in a[node]:
            np.testing.assert_allclose(a[node][prop], b[node][prop], rtol=0, atol=1e-12,
                                       err_msg=f"{node} {prop}")


def test_node_props_series_equals_per_frame_node_props(uvms, run10):
    """``node_props_series`` gives what ``node_props`` gives at each frame (to 1e-12: the same
    operations, vectorised; round-off is the only allowed difference), with the wrench, the
    thruster and the junction arrows, including the zero-length arrow rule, which carries over
    from earlier calls (the remembered directions) and is updated like the per-frame calls do."""
    r = _with_zero_windows(run10)
    opts = SceneOptions(wrench=True, thrusters=True, junctions=True)
    sc = auto_scales(1.0, wrench_B=r.wrench_body, thrust=r.thrust, junction_wrenches_B=r.junction_wrenches)
    Q, W, T, J = r.q[::5], r.wrench_body[::5], r.thrust[::5] if r.thrust is not None else None, r.junction_wrenches[::5]
    ref, new = UvmsScene(uvms, opts), UvmsScene(uvms, opts)
    half = len(Q) // 2  # two calls each: the second starts from the directions the first left
    for sl in (slice(0, half), slice(half, None)):
        expected = _per_frame_series(ref, Q[sl], W[sl], None if T is None else T[sl], J[sl], sc)
        got = new.node_props_series(Q[sl], wrench_B=W[sl], thrust=None if T is None else T[sl],
                                    junction_wrenches_B=J[sl], scales=sc)
        _assert_same_series(got, expected)
        assert ref._last_dir.keys() == new._last_dir.keys()
        for k in ref._last_dir:
            np.testing.assert_allclose(new._last_dir[k], ref._last_dir[k], rtol=0, atol=1e-12)
    # Without inputs every arrow has zero length from the start: it points along -z (the
    # documented default direction), i.e. +y turned onto -z: -90 deg about x, closed form.
    fresh = UvmsScene(uvms, opts).node_props_series(Q[:4])
    for a in UvmsScene(uvms, opts).arrows:
        np.testing.assert_allclose(fresh[a.path]["quaternion"],
                                   np.tile([-np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)], (4, 1)), atol=1e-15)
        np.testing.assert_allclose(fresh[a.path + "/head"]["scale"], 1e-6)


def test_zero_length_arrow_keeps_the_last_direction_in_the_series(uvms, run10):
    """In a window of zero wrench the force arrow keeps the quaternion of the last frame before
    the window (the rule of ``node_props``, stated in the class Notes), and has zero length."""
    r = _with_zero_windows(run10)
    Q, W = r.q, r.wrench_body
    s = UvmsScene(uvms, SceneOptions(wrench=True)).node_props_series(Q, wrench_B=W)
    quat = s["/meshcat/urvm/wrench/force"]["quaternion"]
    window = np.flatnonzero((r.t >= 3.0) & (r.t < 4.0))
    np.testing.assert_array_equal(quat[window], np.tile(quat[window[0] - 1], (window.size, 1)))
    np.testing.assert_allclose(s["/meshcat/urvm/wrench/force/head"]["scale"][window], 1e-6)
    # After the window the arrow follows the force again: R_NB f_B, as test_arrow_points_along_world_force.
    k = window[-1] + 1
    R_NB = pin.Quaternion(Q[k, 6], *Q[k, 3:6]).toRotationMatrix()
    y_N = pin.Quaternion(quat[k, 3], *quat[k, :3]).toRotationMatrix()[:, 1]
    f_N = R_NB @ W[k, :3]
    np.testing.assert_allclose(y_N, f_N / np.linalg.norm(f_N), atol=1e-12)


def test_ghost_props_series_equals_per_frame_ghost_props(uvms, run10):
    Q = run10.q[::7]
    scene = UvmsScene(uvms)
    _assert_same_series(scene.ghost_props_series(Q), _ghost_per_frame_series(UvmsScene(uvms), Q))


def test_vectorised_quaternions_equal_the_one_matrix_functions():
    """``quaternions_from_rotations`` against Pinocchio's ``Quaternion(R)`` (an independent, C++
    implementation) and ``quaternions_from_y_to`` against ``quaternion_from_y_to``, on random
    rotations/directions plus every branch: positive trace, each largest diagonal entry, the
    half turns, and +y itself and its antipode. Tolerance 1e-15: a few ulps of a unit quaternion."""
    from urvm.viz.drawing import quaternions_from_rotations, quaternions_from_y_to

    rng = np.random.default_rng(7)
    R = np.array([pin.exp3(rng.normal(size=3) * 1.5) for _ in range(500)]
                 + [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0]), np.eye(3)])
    expected = np.array([pin.Quaternion(Ri).coeffs() for Ri in R])
    np.testing.assert_allclose(quaternions_from_rotations(R), expected, rtol=0, atol=1e-15)
    D = np.vstack([rng.normal(size=(500, 3)), [[0.0, 1.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, -1.0], [1e-9, -1.0, 0.0]]])
    np.testing.assert_allclose(quaternions_from_y_to(D), [quaternion_from_y_to(d) for d in D], rtol=0, atol=1e-15)


def test_continuous_quaternions_equals_the_sequential_rule():
    """The one-pass sign flips against the rule written as a loop (flip a row when its dot
    product with the previous row, as already flipped, is negative)."""
    from urvm.viz.replay import _continuous_quaternions

    rng = np.random.default_rng(3)
    Q = rng.normal(size=(400, 4))
    Q /= np.linalg.norm(Q, axis=1)[:, None]
    expected = Q.copy()
    for i in range(1, len(expected)):
        if np.dot(expected[i], expected[i - 1]) < 0.0:
            expected[i] = -expected[i]
    np.testing.assert_array_equal(_continuous_quaternions(Q), expected)
    np.testing.assert_array_equal(_continuous_quaternions(Q[:1]), Q[:1])


def test_replay_file_is_the_same_through_the_per_frame_path(uvms, run10, tmp_path, monkeypatch):
    """The HTML that record_replay writes through ``node_props_series`` is byte for byte the one
    it writes when the series is built by calling ``node_props`` frame by frame (the previous
    implementation), with thrusters, wrench, junctions, zero-length arrows and a ghost. meshcat
    gives every geometry a time-based ``uuid.uuid1()``, so both files are written with the same
    deterministic uuids (otherwise no two replays are ever byte-identical)."""
    import itertools
    import uuid

    import meshcat.geometry

    r = _with_zero_windows(synthetic_result(uvms, duration=5.0))
    ghost = (r.t, r.q[::-1].copy())

    def write(name):
        counter = itertools.count()
        monkeypatch.setattr(meshcat.geometry.uuid, "uuid1", lambda: uuid.UUID(int=next(counter)))
        return record_replay(uvms, r, tmp_path / name, fps=20, actuation="both", ghost=ghost).path.read_bytes()

    series = write("series.html")
    monkeypatch.setattr(UvmsScene, "node_props_series", _per_frame_series)
    monkeypatch.setattr(UvmsScene, "ghost_props_series", _ghost_per_frame_series)
    per_frame = write("per_frame.html")
    assert series == per_frame
