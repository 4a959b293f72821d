"""Offline replays: one self-contained HTML file that plays a simulation result.

The file holds meshcat's viewer (its bundled ``main.min.js``, inlined), the scene built by
:class:`urvm.viz.meshcat_scene.UvmsScene` as meshcat commands (msgpack, base64), and one
animation, in a JSON block that a small loader script replays in order when the page opens.
No meshcat server is started and nothing is fetched: the file plays offline in any browser
with WebGL, from ``file://`` or attached to a mail.

How meshcat-python makes static HTML, and what this module does instead
-----------------------------------------------------------------------
``meshcat.Visualizer.static_html()`` asks the zmq server that ``Visualizer()`` spawns for
its scene tree; the server inlines ``viewer/dist/main.min.js`` in an HTML template and adds
one ``fetch("data:...")`` per stored command. :func:`record_replay` builds the same command
list itself (``SetObject``/``SetTransform``/``SetProperty`` lowered and packed with
``umsgpack``, exactly what ``ViewerWindow.send`` puts on the wire) and writes the same kind of
page, so it needs no server, no port and no subprocess. The loader decodes the commands
synchronously and in order (``viewer.handle_command_bytearray``; the server's page uses one
asynchronous ``fetch`` each, whose order is not guaranteed), so the scene is complete when
the loader returns.

Animation
---------
The result is resampled onto the instants ``t0 + k / fps`` (plus the last sample) with
``pinocchio.interpolate`` for the configuration and linear interpolation for wrenches and
thrusts. Each moving node gets one clip of meshcat's ``set_animation`` command keyed in
simulation time: ``fps = 1`` in the clip, so key times are seconds, and animation time 0 is
the result's first sample ``t0``. Key times (stored once, shared by all tracks) and values
are little-endian float32, base64 in the JSON block; the loader builds the
``set_animation`` command from them and hands it to ``viewer.handle_command``. A property
that does not change during the run is not animated. The trail is cut into chunks that
appear (a ``visible`` track) once the vehicle has passed them.

Open ``replay.html#t=12.5`` to start paused at simulation time 12.5 s. The page exposes
``window.urvmReplay`` with ``ready``, ``info``, ``seek(t)``, ``play()``, ``pause()`` and
``time()`` (simulation time, s) for scripting, e.g. the browser test.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import umsgpack

from urvm.errors import ResultError

from .drawing import ROOT, Scales, auto_scales
from .meshcat_scene import CloneObject, SceneOptions, UvmsScene, _P, _set_property, trail_command

__all__ = ["ReplayInfo", "record_replay", "resample_result", "replay_html"]

#: Properties whose track is dropped when they move less than this over the run.
_STATIC_TOL = {"position": 1e-5, "quaternion": 1e-6, "scale": 1e-6}
_TRACK_TYPE = {"position": "vector3", "quaternion": "quaternion", "scale": "vector3"}


@dataclass(frozen=True)
class ReplayInfo:
    """What :func:`record_replay` wrote.

    Attributes
    ----------
    path : pathlib.Path
        The HTML file.
    size_bytes : int
        Its size.
    n_frames : int
        Animation key frames.
    fps : float
        Frames per second of simulation time.
    duration : float
        s, simulation time covered.
    scales : Scales
        Arrow scales used (per metre of arrow).
    n_tracks : int
        Animated properties.
    fallbacks : tuple of str
        Geometry drawn as stand-ins (missing mesh files).
    """

    path: Path
    size_bytes: int
    n_frames: int
    fps: float
    duration: float
    scales: Scales
    n_tracks: int
    fallbacks: tuple


def _col(result, name, n, width=None):
    a = getattr(result, name, None)
    if a is None:
        return None
    a = np.asarray(a, dtype=float)
    if a.size == 0 or a.shape[0] != n:
        return None
    if width is not None and a.shape[-1] != width:
        return None
    return a


def resample_result(model, result, fps):
    """Result values at the animation instants ``t0 + k/fps`` (and the last sample).

    Parameters
    ----------
    model : pinocchio.Model
        For interpolating configurations on the configuration manifold.
    result
        Object with ``t`` (N,), ``q`` (N, nq) and optionally ``wrench_body`` (N, 6),
        ``thrust`` (N, n) and ``junction_wrenches`` (N, n_arms, 6).
    fps : float
        Frames per second of simulation time.

    Returns
    -------
    dict
        ``t`` (K,), ``q`` (K, nq), ``wrench_body``, ``thrust``, ``junction_wrenches``
        (resampled or None).
    """
    t = np.asarray(result.t, dtype=float).reshape(-1)
    q = np.asarray(result.q, dtype=float)
    n = t.size
    if n == 0:
        raise ValueError("the result has no samples")
    if q.shape != (n, model.nq):
        raise ValueError(f"result.q has shape {q.shape}; expected ({n}, {model.nq}) "
                         "for this system")
    if n > 1 and np.any(np.diff(t) < 0):
        raise ValueError("result.t must be non-decreasing")
    t0, t1 = t[0], t[-1]
    k = int(math.floor((t1 - t0) * fps + 1e-9))
    tk = t0 + np.arange(k + 1) / fps
    if t1 - tk[-1] > 1e-6:
        tk = np.append(tk, t1)
    qk, idx, alpha = _interpolate_q(model, t, q, tk)

    def lerp(a):
        if a is None:
            return None
        if n == 1:
            return np.repeat(a[:1], tk.size, axis=0)
        shape = (-1,) + (1,) * (a.ndim - 1)
        al = alpha.reshape(shape)
        return (1.0 - al) * a[idx] + al * a[idx + 1]

    return {
        "t": tk,
        "q": qk,
        "wrench_body": lerp(_col(result, "wrench_body", n, 6)),
        "thrust": lerp(_col(result, "thrust", n)),
        "junction_wrenches": lerp(_col(result, "junction_wrenches", n, 6)),
    }


def _interpolate_q(model, t, q, tk):
    """Configurations ``q`` (N, nq) at times ``t`` interpolated on the manifold at ``tk`` (held
    outside ``[t[0], t[-1]]``); also the sample index and fraction of each instant."""
    n = t.size
    if n == 1:
        idx = np.zeros(tk.size, dtype=int)
        alpha = np.zeros(tk.size)
    else:
        idx = np.clip(np.searchsorted(t, tk, side="right") - 1, 0, n - 2)
        dt = t[idx + 1] - t[idx]
        alpha = np.where(dt > 0, (tk - t[idx]) / np.where(dt > 0, dt, 1.0), 0.0)
        alpha = np.clip(alpha, 0.0, 1.0)
    qk = np.empty((tk.size, model.nq))
    for j, (i, a) in enumerate(zip(idx, alpha)):
        if a <= 0.0 or n == 1:
            qk[j] = q[i]
        elif a >= 1.0:
            qk[j] = q[i + 1]
        else:
            qk[j] = pin.interpolate(model, q[i], q[i + 1], float(a))
    return qk, idx, alpha


def _ghost_series(model, ghost):
    """``(t, q)`` of a ghost given as an object with ``t`` and ``q`` or a ``(t, q)`` pair, checked."""
    t, q = (ghost.t, ghost.q) if hasattr(ghost, "q") else ghost
    t = np.asarray(t, dtype=float).reshape(-1)
    q = np.asarray(q, dtype=float)
    if t.size == 0 or q.shape != (t.size, model.nq):
        raise ValueError(f"the ghost's q has shape {q.shape}; expected ({t.size}, {model.nq}) for this system")
    if t.size > 1 and np.any(np.diff(t) < 0):
        raise ValueError("the ghost's t must be non-decreasing")
    if not np.all(np.isfinite(q)):
        raise ValueError("the ghost's q has values that are not finite")
    return t, q


#: Colour and opacity of a ghost (:func:`record_replay`'s ``ghost``).
GHOST_COLOR, GHOST_OPACITY = 0x30C0FF, 0.35


def _pack(cmd) -> str:
    return base64.b64encode(umsgpack.packb(cmd.lower())).decode("ascii")


def _f32(a) -> str:
    """base64 of little-endian float32 values (the loader turns it into a Float32Array)."""
    return base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")


def _continuous_quaternions(Q: np.ndarray) -> np.ndarray:
    """Flip signs so that consecutive quaternions are in the same hemisphere.

    Row ``i`` is flipped when its dot product with row ``i - 1`` *as already flipped* is
    negative; as a flip only changes signs, that is the running product of the signs of the
    dot products of the rows as given (one NumPy pass instead of a loop over the rows).
    """
    Q = np.asarray(Q, dtype=float)
    if Q.shape[0] < 2:
        return Q.copy()
    dots = (Q[1:, None, :] @ Q[:-1, :, None])[:, 0, 0]  # the np.dot of each consecutive pair
    sign = np.cumprod(np.where(dots < 0.0, -1.0, 1.0))
    return Q * np.concatenate([[1.0], sign])[:, None]


def _check_finite(result) -> None:
    """Refuse a result whose times or configurations are not finite (a replay would animate NaN)."""
    for key in ("t", "q"):
        values = np.asarray(getattr(result, key), dtype=float)
        bad = ~np.isfinite(values.reshape(values.shape[0], -1)).all(axis=1) if values.size else np.zeros(0, bool)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            t = np.asarray(result.t, dtype=float).reshape(-1)
            when = f" (t = {t[i]:g} s)" if i < t.size and np.isfinite(t[i]) else ""
            raise ResultError(f"result '{key}' is not finite from sample {i}{when} on ({int(bad.sum())} of "
                              f"{bad.size} samples): a replay would animate NaN; nothing written")


def record_replay(system, result, path, *, fps=30.0, meshes=True, actuation="auto",
                  junctions=True, trail=True, body_axes=True, scales=None,
                  arrow_length=None, floor_depth=None, autoplay=True, title=None,
                  ghost=None, ghost_label="ghost"):
    """Write a self-contained HTML replay of a simulation result.

    Parameters
    ----------
    system
        The simulated system (``model``, ``visual_model``, ``name``, ``arms``,
        ``thrusters``), see :class:`urvm.viz.meshcat_scene.UvmsScene`.
    result
        ``t`` (N,) s, ``q`` (N, nq), and optionally ``wrench_body`` (N, 6) N and N·m
        (body frame, about the body origin), ``thrust`` (N, n_thrusters) N,
        ``junction_wrenches`` (N, n_arms, 6) (body frame, about each mount), ``meta``.
    path : str or os.PathLike
        HTML file to write (parent directories are created).
    fps : float
        Animation key frames per second of simulation time.
    meshes : bool
        Embed mesh files; with False meshes are drawn as their bounding boxes (smaller file).
    actuation : {"auto", "wrench", "thrusters", "both", "none"}
        Arrows for the actuators: the commanded force and moment at the vehicle origin,
        one arrow per thruster, or both. "auto": thrusters if the result has ``thrust``
        and the system has thrusters, else the commanded wrench.
    junctions : bool
        Draw the junction force and moment at each arm's mount (if the result has them).
    trail : bool
        Draw the vehicle path (it grows as the animation plays).
    body_axes : bool
        Draw a small FRD triad at the vehicle origin.
    scales : Scales or dict, optional
        Arrow scales (quantity per metre of arrow) to use instead of the automatic ones,
        e.g. ``{"force": 100.0}``.
    arrow_length : float, optional
        m, length of the longest arrow of each family (default: the system size).
    floor_depth : float, optional
        m, NED depth of the sea-floor grid (default: 2 system sizes below the deepest
        point of the vehicle path).
    autoplay : bool
        Start playing when the page opens.
    title : str, optional
        Page title (default: ``"urvm replay: <system name>"``).
    ghost : object with ``t``, ``q`` or a ``(t, q)`` pair, optional
        A second configuration series of the same system, drawn as a translucent copy of
        every body (e.g. the measured pose of a validation trial beside the prediction): s on
        the result's time base, and (M, nq). Interpolated on the manifold at the replay's key
        frames, held before its first and after its last sample.
    ghost_label : str
        The ghost's line in the legend.

    Returns
    -------
    ReplayInfo
        The path written, its size and what was drawn.

    Examples
    --------
    >>> info = record_replay(system, result, "out/replay.html")   # doctest: +SKIP
    >>> print(info.path, info.size_bytes)                          # doctest: +SKIP
    """
    fps = float(fps)
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    if actuation not in ("auto", "wrench", "thrusters", "both", "none"):
        raise ValueError(f"actuation must be auto, wrench, thrusters, both or none; "
                         f"got {actuation!r}")
    model = system.model
    r_name = getattr(result, "system_name", None)
    s_name = getattr(system, "name", None)
    if r_name and s_name and r_name != s_name:
        warnings.warn(f"urvm.viz: result of system '{r_name}' replayed on system "
                      f"'{s_name}'", UserWarning, stacklevel=2)

    _check_finite(result)
    rs = resample_result(model, result, fps)
    tk, qk = rs["t"], rs["q"]
    tau = tk - tk[0]
    thr = getattr(system, "thrusters", None)
    has_thr = bool(thr) and bool(list(getattr(thr, "frame_ids", None) or []))
    has_thrust = rs["thrust"] is not None and has_thr and \
        rs["thrust"].shape[1] == len(thr.frame_ids)
    has_wrench = rs["wrench_body"] is not None
    arms = list(getattr(system, "arms", None) or [])
    has_junction = (junctions and rs["junction_wrenches"] is not None and arms
                    and rs["junction_wrenches"].shape[1] == len(arms))
    if actuation == "auto":
        draw_thr, draw_wrench = (True, False) if has_thrust else (False, has_wrench)
    else:
        draw_thr = actuation in ("thrusters", "both") and has_thrust
        draw_wrench = actuation in ("wrench", "both") and has_wrench

    p_path = qk[:, :3]
    anchor = tuple(float(x) for x in p_path[0])
    opts = SceneOptions(meshes=meshes, wrench=draw_wrench, thrusters=draw_thr,
                        junctions=bool(has_junction), trail=trail, body_axes=body_axes,
                        anchor_N=anchor, floor_depth=floor_depth, arrow_length=arrow_length)
    scene = UvmsScene(system, opts, q_ref=qk[0])
    n = np.asarray(result.t).size  # the scales come from every sample, not the key frames
    sc = auto_scales(
        scene.arrow_length, given=scales,
        wrench_B=_col(result, "wrench_body", n, 6) if draw_wrench else None,
        thrust=_col(result, "thrust", n) if draw_thr else None,
        junction_wrenches_B=_col(result, "junction_wrenches", n, 6) if has_junction else None)

    ghost_q = None
    if ghost is not None:
        tg, qg = _ghost_series(model, ghost)
        ghost_q = _interpolate_q(model, tg, qg, tk)[0]

    # Node properties at every frame: {node: {property: (K, d) array}}.
    series = scene.node_props_series(
        qk,
        wrench_B=rs["wrench_body"] if draw_wrench else None,
        thrust=rs["thrust"] if draw_thr else None,
        junction_wrenches_B=rs["junction_wrenches"] if has_junction else None,
        scales=sc)
    if ghost_q is not None:
        series.update(scene.ghost_props_series(ghost_q))

    # Static scene.
    zf = floor_depth
    if zf is None:
        zf = float(np.max(p_path[:, 2])) + 2.0 * scene.size
    xy_span = float(np.max(np.linalg.norm(p_path[:, :2] - p_path[0, :2], axis=1)))
    cmds = scene.setup_commands(floor_depth=zf, floor_center_N=p_path[0],
                                floor_half_extent=max(10.0, 5.0 * scene.size,
                                                      xy_span + 3.0 * scene.size))
    if ghost_q is not None:
        cmds += scene.ghost_commands(GHOST_COLOR, GHOST_OPACITY)
    cmds += scene.transform_commands({node: {prop: V[0] for prop, V in p.items()}
                                      for node, p in series.items()})

    # Tracks.
    animations: dict[str, list] = {}
    n_tracks = 0
    for node, node_series in series.items():
        for prop, V in node_series.items():
            if prop == "quaternion":
                V = _continuous_quaternions(V)
            if tk.size < 2 or np.max(np.ptp(V, axis=0)) < _STATIC_TOL[prop]:
                continue
            animations.setdefault(node, []).append({
                "name": "." + prop, "type": _TRACK_TYPE[prop],
                "times": 0, "values": _f32(V.reshape(-1))})
            n_tracks += 1

    # Trail: chunks that become visible once the vehicle has passed their end.
    if trail and tk.size >= 2:
        n_chunks = int(min(240, max(1, math.ceil(tau[-1] / 0.5))))
        m = max(1, math.ceil((tk.size - 1) / n_chunks))
        for c, start in enumerate(range(0, tk.size - 1, m)):
            end = min(start + m, tk.size - 1)
            p = f"{ROOT}/trail/{c:04d}"
            cmds.append(trail_command(p, p_path[start:end + 1]))
            cmds.append(_set_property(p, "visible", False))
            animations.setdefault(p, []).append({
                "name": ".visible", "type": "boolean",
                "times": [0.0, float(tau[end])], "values": [False, True]})
            n_tracks += 1

    anim = None
    if animations:
        anim = {
            "options": {"play": bool(autoplay), "repetitions": 1},
            "times": [_f32(tau)],
            "clips": [{"path": _P(p).lower(), "tracks": tr} for p, tr in animations.items()],
        }

    info = {
        "system": s_name or r_name or "",
        "t0": float(tk[0]),
        "t1": float(tk[-1]),
        "fps": fps,
        "n_frames": int(tk.size),
        "anchor_N": list(anchor),
        "floor_depth": float(zf),
        "scales": sc.as_dict(),
        "legend": scene.legend(sc) + ([(f"#{GHOST_COLOR:06x}", str(ghost_label), "")] if ghost_q is not None else []),
        "autoplay": bool(autoplay),
        "fallbacks": list(scene.fallbacks),
    }
    meta = getattr(result, "meta", None)
    if isinstance(meta, dict):
        info["meta"] = {str(k): v for k, v in meta.items()
                        if isinstance(v, (str, int, float, bool)) or v is None}
    page = replay_html(cmds, anim, info,
                       title=title or f"urvm replay: {info['system'] or 'system'}")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page, encoding="utf-8")
    return ReplayInfo(path=out, size_bytes=os.path.getsize(out), n_frames=int(tk.size),
                      fps=fps, duration=float(tau[-1]), scales=sc, n_tracks=n_tracks,
                      fallbacks=tuple(scene.fallbacks))


# ----------------------------------------------------------------------------------------
# HTML
# ----------------------------------------------------------------------------------------


def _viewer_js() -> str:
    import meshcat

    p = os.path.join(os.path.dirname(meshcat.__file__), "viewer", "dist", "main.min.js")
    with open(p, encoding="utf-8") as f:
        js = f.read()
    if "</script" in js.lower():  # pragma: no cover - would end the inline script early
        raise RuntimeError(f"{p} cannot be inlined: it contains '</script'")
    return js


_LOADER_JS = r"""
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("urvm-data").textContent);
  var info = data.info;
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  function bytes(b64) {
    var s = atob(b64), n = s.length, u = new Uint8Array(n);
    for (var i = 0; i < n; i++) { u[i] = s.charCodeAt(i); }
    return u;
  }
  function split(p) { return p.split("/").filter(function (x) { return x.length > 0; }); }
  data.commands.forEach(function (c) {
    if (typeof c === "string") {
      viewer.handle_command_bytearray(bytes(c));
    } else if (c.clone) {
      var src = viewer.scene_tree.find(split(c.clone[0]).concat(["<object>"])).object;
      var copy = src.clone();
      if (c.ghost) {  // a translucent copy with its own material
        copy.traverse(function (o) {
          if (o.material) {
            o.material = o.material.clone();
            o.material.transparent = true;
            o.material.opacity = c.ghost.opacity;
            o.material.depthWrite = false;
            if (o.material.color) { o.material.color.setHex(c.ghost.color); }
          }
        });
      }
      viewer.set_object(split(c.clone[1]), copy);
    }
  });
  function f32(b64) { var u = bytes(b64); return new Float32Array(u.buffer, 0, u.length >> 2); }
  var A = data.animation;
  if (A) {
    // Rebuild meshcat's set_animation command: one clip per node, keyed in seconds (fps 1);
    // key times are stored once and copied into each track.
    var shared = A.times.map(f32);
    viewer.handle_command({
      type: "set_animation", path: "", options: A.options,
      animations: A.clips.map(function (c) {
        return {path: c.path, clip: {fps: 1, name: "default", tracks: c.tracks.map(function (t) {
          return {name: t.name, type: t.type,
                  times: typeof t.times === "number" ? shared[t.times].slice() : t.times,
                  values: typeof t.values === "string" ? f32(t.values) : t.values};
        })}};
      })
    });
  }
  var an = viewer.animator;
  function tau(t) { return Math.max(0, Math.min(info.t1 - info.t0, t - info.t0)); }
  var api = {
    info: info,
    ready: false,
    time: function () { return info.t0 + an.time; },
    play: function () { an.play(); },
    pause: function () { an.pause(); },
    seek: function (t) {             // jump to simulation time t (s) and stay there
      an.play();                       // (re)activates every action ...
      an.pause();                      // ... and stops the clock
      an.seek(tau(t));
      an.display_progress(tau(t));
      viewer.set_dirty();
    }
  };
  window.urvmReplay = api;
  var m = /[#&?]t=([-+0-9.eE]+)/.exec(window.location.hash);
  if (m && data.animation) { api.seek(parseFloat(m[1])); }
  var clock = document.getElementById("urvm-time");
  function tick() {
    clock.textContent = "t = " + api.time().toFixed(2) + " s / " + info.t1.toFixed(2) + " s";
    window.requestAnimationFrame(tick);
  }
  tick();
  api.ready = true;
})();
"""

_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#urvm-legend {{ position: absolute; left: 8px; bottom: 8px; padding: 6px 9px;
  font: 12px/1.45 sans-serif; color: #f2f2f2; background: rgba(0, 0, 0, 0.45);
  border-radius: 4px; pointer-events: none; }}
#urvm-legend .sw {{ display: inline-block; width: 10px; height: 10px; margin-right: 6px; }}
#urvm-legend .sc {{ color: #bbbbbb; margin-left: 6px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="urvm-legend"><b>{heading}</b> <span id="urvm-time"></span><br>{rows}</div>
<script>
{viewer_js}
</script>
<script id="urvm-data" type="application/json">{data}</script>
<script>{loader}</script>
</body>
</html>
"""


def replay_html(commands, animation, info, *, title="urvm replay") -> str:
    """The replay page: meshcat's viewer, the commands and the loader, in one string.

    Parameters
    ----------
    commands : list
        meshcat commands (objects with ``lower()``) and
        :class:`~urvm.viz.meshcat_scene.CloneObject` entries, replayed in order.
    animation : dict or None
        ``{"options", "times", "clips"}``: shared key-time arrays and, per node, tracks
        ``{"name", "type", "times", "values"}`` where ``times`` is an index into the shared
        arrays or a list, and ``values`` a base64 float32 string or a list. The loader turns
        it into meshcat's ``set_animation`` command, sent last.
    info : dict
        JSON-serialisable description (``t0``, ``t1`` s, ``legend`` rows, ...).
    title : str
        Page title.
    """
    packed = []
    for c in commands:
        if isinstance(c, CloneObject):
            packed.append({"clone": [c.source, c.path], **({"ghost": c.ghost} if c.ghost else {})})
        else:
            packed.append(_pack(c))
    data = json.dumps({"info": info, "commands": packed, "animation": animation},
                      separators=(",", ":"))
    data = data.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    rows = []
    for color, label, scale in info.get("legend", []):
        s = f'<span class="sc">{html.escape(scale)}</span>' if scale else ""
        rows.append(f'<span class="sw" style="background:{html.escape(color)}"></span>'
                    f"{html.escape(label)}{s}")
    return _PAGE.format(title=html.escape(title), heading=html.escape(info.get("system", "")),
                        rows="<br>".join(rows), viewer_js=_viewer_js(), data=data,
                        loader=_LOADER_JS)
