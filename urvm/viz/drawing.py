"""What a drawing of urvm means: the display frame, the colours and the arrow scales.

Pure functions and constants (NumPy and Pinocchio only, no meshcat), shared by the scene
(:mod:`urvm.viz.meshcat_scene`), the offline replay and the live view.

Frames
------
Everything urvm draws hangs below ONE root node, :data:`ROOT` (``/meshcat/urvm``), whose
transform ``X_DN`` takes NED world coordinates (``N``, z down) to meshcat's z-up display
frame ``D``::

    p_D = R_x(pi) (p_N - p_anchor_N),      R_x(pi) = diag(1, -1, -1)

i.e. NED ``(x, y, z)`` is drawn at display ``(x, -y, -z)``: north stays +x, east becomes -y,
down becomes -z (the sky is up). ``p_anchor_N`` (default: the vehicle's start position in
the replay, the NED origin in the live view) is drawn at the display origin, which is where
the meshcat camera orbits, so the vehicle is in view at any depth. Every pose, point and
vector below the root is written in NED, with the quaternions and positions Pinocchio gives.

Arrows
------
Each arrow is a cylinder shaft and a cone head (two stacked cones for a moment), drawn from
its point of application along the vector. An arrow family has one scale, in units of the
quantity per metre of arrow (N/m for forces, N·m/m for moments); the arrow's total length,
tip included, is ``|value| / scale``. Scales are "nice" numbers (1, 2, 2.5 or 5 × 10^k)
chosen by :func:`auto_scales` so that the largest value of the run draws at
``arrow_length`` metres (default: the system's size :attr:`UvmsScene.size`).
Moments are drawn as straight arrows along the moment axis (right-hand rule).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["COLORS", "ROOT", "R_DN", "Scales", "X_DN", "auto_scales", "nice_ceil", "quaternion_from_y_to",
           "quaternions_from_rotations", "quaternions_from_y_to"]

#: Root node of everything urvm draws. Its transform is X_DN (see the module docstring).
ROOT = "/meshcat/urvm"

#: R_x(pi): NED (x, y, z) -> display (x, -y, -z).
R_DN = np.diag([1.0, -1.0, -1.0])

#: Colours (0xRRGGBB), documented in docs/replays.md.
COLORS = {
    "force": 0xFFD21F,  # commanded force at the vehicle origin: yellow
    "moment": 0xFF7F0E,  # commanded moment: orange, double head
    "thrust": 0x00C8FF,  # per-thruster force: cyan
    "junction_force": 0xE6194B,  # force of each arm on the vehicle: red
    "junction_moment": 0xB04FE0,  # moment of each arm on the vehicle: purple, double head
    "trail": 0x9BFF9B,  # vehicle path: pale green
    "seafloor": 0xC2B280,  # sea-floor grid: sand
    "fallback": 0xFF00FF,  # stand-in for a mesh that could not be loaded: magenta
    "background_top": (0.30, 0.55, 0.72),  # RGB in [0, 1], gradient top
    "background_bottom": (0.02, 0.09, 0.18),  # RGB in [0, 1], gradient bottom
}

_ARROW_FAMILIES = ("force", "moment", "thrust", "junction_force", "junction_moment")


# ----------------------------------------------------------------------------------------
# Small pure functions
# ----------------------------------------------------------------------------------------


def X_DN(p_anchor_N=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Homogeneous transform from the NED world to the meshcat display frame.

    Parameters
    ----------
    p_anchor_N : array_like, shape (3,)
        NED point (m) drawn at the display origin.

    Returns
    -------
    numpy.ndarray, shape (4, 4)
        ``[[R_x(pi), -R_x(pi) p_anchor_N], [0, 1]]``.

    Examples
    --------
    >>> X = X_DN([0.0, 0.0, 10.0])
    >>> (X @ [1.0, 2.0, 13.0, 1.0])[:3].tolist()   # 3 m below the anchor: display z = -3
    [1.0, -2.0, -3.0]
    """
    X = np.eye(4)
    X[:3, :3] = R_DN
    X[:3, 3] = -R_DN @ np.asarray(p_anchor_N, dtype=float)
    return X


def nice_ceil(x: float) -> float:
    """Smallest number of the form {1, 2, 2.5, 5} × 10^k that is >= ``x`` (1.0 for x <= 0).

    Examples
    --------
    >>> [nice_ceil(v) for v in (0.0, 0.03, 1.0, 1.2, 2.2, 3.0, 7.0, 120.0)]
    [1.0, 0.05, 1.0, 2.0, 2.5, 5.0, 10.0, 200.0]
    """
    if not np.isfinite(x) or x <= 0.0:
        return 1.0
    k = math.floor(math.log10(x))
    for m in (1.0, 2.0, 2.5, 5.0, 10.0):
        v = float(f"{m * 10.0 ** k:.12g}")
        if v >= x * (1.0 - 1e-12):
            return v
    return float(f"{10.0 ** (k + 1):.12g}")  # pragma: no cover


def quaternion_from_y_to(d) -> np.ndarray:
    """Quaternion ``[x, y, z, w]`` of the smallest rotation taking +y onto direction ``d``.

    three.js builds cylinders and cones along their local +y axis; this turns such an
    arrow onto ``d`` (any non-zero 3-vector).

    Examples
    --------
    >>> np.round(quaternion_from_y_to([0.0, 0.0, 1.0]), 6) + 0.0   # +90 deg about x
    array([0.707107, 0.      , 0.      , 0.707107])
    """
    d = np.asarray(d, dtype=float)
    d = d / np.linalg.norm(d)
    c = d[1]  # e_y . d
    if c < -1.0 + 1e-12:  # antiparallel: half turn about x
        return np.array([1.0, 0.0, 0.0, 0.0])
    axis = np.array([d[2], 0.0, -d[0]])  # e_y x d
    w = 1.0 + c
    q = np.array([axis[0], axis[1], axis[2], w])
    return q / np.linalg.norm(q)


def quaternions_from_y_to(D) -> np.ndarray:
    """:func:`quaternion_from_y_to` of each row of ``D`` (K, 3), in one NumPy pass: (K, 4) ``[x, y, z, w]``.

    The same operations in the same order as the one-vector function, so the results agree
    with it to round-off (the replay relies on that: ``tests/test_replay.py``).
    """
    D = np.asarray(D, dtype=float).reshape(-1, 3)
    D = D / _norms(D)[:, None]
    c = D[:, 1]
    anti = c < -1.0 + 1e-12  # antiparallel: half turn about x
    Q = np.stack([D[:, 2], np.zeros_like(c), -D[:, 0], 1.0 + c], axis=1)
    Q[anti] = (1.0, 0.0, 0.0, 0.0)
    return Q / _norms(Q)[:, None]


def quaternions_from_rotations(R) -> np.ndarray:
    """Unit quaternions ``[x, y, z, w]`` (K, 4) of rotation matrices ``R`` (K, 3, 3).

    Eigen's ``Quaternion(Matrix3)`` algorithm (Shoemake's, as Pinocchio's ``pin.Quaternion(R)``
    and :func:`urvm.spatial.quat_from_rotation` use it), vectorised: from the trace when it is
    positive, else from the largest diagonal entry.
    """
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    Q = np.empty((R.shape[0], 4))
    tr = (R[:, 1, 1] + R[:, 2, 2]) + R[:, 0, 0]  # Eigen's order of summation: bit-equal results
    pos = tr > 0.0
    if pos.any():
        Rp = R[pos]
        t = np.sqrt(tr[pos] + 1.0)
        w = 0.5 * t
        t = 0.5 / t
        Q[pos] = np.stack([(Rp[:, 2, 1] - Rp[:, 1, 2]) * t, (Rp[:, 0, 2] - Rp[:, 2, 0]) * t,
                           (Rp[:, 1, 0] - Rp[:, 0, 1]) * t, w], axis=1)
    rest = np.flatnonzero(~pos)
    if rest.size:
        Rr = R[rest]
        i = np.where(Rr[:, 1, 1] > Rr[:, 0, 0], 1, 0)
        i = np.where(Rr[:, 2, 2] > Rr[np.arange(rest.size), i, i], 2, i)
        for ii in range(3):  # each largest-diagonal case in one pass
            m = i == ii
            if not m.any():
                continue
            Rm, jj, kk = Rr[m], (ii + 1) % 3, (ii + 2) % 3
            t = np.sqrt(Rm[:, ii, ii] - Rm[:, jj, jj] - Rm[:, kk, kk] + 1.0)
            qi = 0.5 * t
            t = 0.5 / t
            q = np.empty((Rm.shape[0], 4))
            q[:, ii] = qi
            q[:, 3] = (Rm[:, kk, jj] - Rm[:, jj, kk]) * t
            q[:, jj] = (Rm[:, jj, ii] + Rm[:, ii, jj]) * t
            q[:, kk] = (Rm[:, kk, ii] + Rm[:, ii, kk]) * t
            Q[rest[m]] = q
    return Q


def _norms(A) -> np.ndarray:
    """Euclidean norm of each row of ``A`` (K, n), bit-equal to ``np.linalg.norm`` of each row (a
    stacked matmul calls the same BLAS dot product that ``np.linalg.norm`` of one vector does)."""
    return np.sqrt((A[:, None, :] @ A[:, :, None])[:, 0, 0])


def _compose(position=None, quaternion=None, scale=None) -> np.ndarray:
    """4x4 matrix T(position) R(quaternion xyzw) S(scale), as three.js Matrix4.compose."""
    T = np.eye(4)
    if quaternion is not None:
        x, y, z, w = quaternion
        T[:3, :3] = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    if scale is not None:
        T[:3, :3] = T[:3, :3] * np.asarray(scale, dtype=float)[None, :]
    if position is not None:
        T[:3, 3] = position
    return T


def _rgb_int(rgba) -> int:
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) + (g << 8) + b


def _css(color: int) -> str:
    return f"#{color:06x}"


def _safe(name: str) -> str:
    """A name usable as one meshcat path element."""
    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)).strip("_")
    return s or "unnamed"


@dataclass(frozen=True)
class Scales:
    """Arrow scales, each in units of the quantity per metre of arrow.

    Attributes
    ----------
    force : float
        N/m, commanded force at the vehicle origin.
    moment : float
        N·m/m, commanded moment at the vehicle origin.
    thrust : float
        N/m, per-thruster force along each thruster's +x axis.
    junction_force : float
        N/m, force each arm exerts on the vehicle, at its mount point.
    junction_moment : float
        N·m/m, moment each arm exerts on the vehicle, about its mount point.
    """

    force: float = 1.0
    moment: float = 1.0
    thrust: float = 1.0
    junction_force: float = 1.0
    junction_moment: float = 1.0

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in _ARROW_FAMILIES}


def auto_scales(arrow_length, *, wrench_B=None, thrust=None, junction_wrenches_B=None,
                given=None) -> Scales:
    """Scales that draw the largest value of each family at ``arrow_length`` metres.

    Parameters
    ----------
    arrow_length : float
        m, length of the longest arrow of each family.
    wrench_B : array_like, shape (N, 6), optional
        Commanded wrenches [X Y Z K M N] (N, N·m).
    thrust : array_like, shape (N, n_thrusters), optional
        Thruster forces (N).
    junction_wrenches_B : array_like, shape (N, n_arms, 6), optional
        Junction wrenches, body frame, about each mount (N, N·m).
    given : Scales or dict, optional
        Scales fixed by the caller; they win over the automatic ones.

    Returns
    -------
    Scales
        Each ``nice_ceil(max / arrow_length)``; 1.0 for a family with no data.

    Examples
    --------
    >>> auto_scales(1.0, wrench_B=[[120.0, 0, 0, 0, 0, 3.0]]).force
    200.0
    """
    def peak(a, sl, axis_len):
        if a is None:
            return 0.0
        a = np.asarray(a, dtype=float)
        if a.size == 0:
            return 0.0
        v = a[..., sl]
        if axis_len == 1:
            return float(np.nanmax(np.abs(v)))
        return float(np.nanmax(np.linalg.norm(v, axis=-1)))

    L = float(arrow_length)
    s = {
        "force": nice_ceil(peak(wrench_B, slice(0, 3), 3) / L),
        "moment": nice_ceil(peak(wrench_B, slice(3, 6), 3) / L),
        "thrust": nice_ceil(peak(thrust, slice(None), 1) / L),
        "junction_force": nice_ceil(peak(junction_wrenches_B, slice(0, 3), 3) / L),
        "junction_moment": nice_ceil(peak(junction_wrenches_B, slice(3, 6), 3) / L),
    }
    if given is not None:
        g = given.as_dict() if isinstance(given, Scales) else dict(given)
        unknown = set(g) - set(_ARROW_FAMILIES)
        if unknown:
            raise ValueError(f"unknown arrow scale(s) {sorted(unknown)}; "
                             f"known: {list(_ARROW_FAMILIES)}")
        for k, v in g.items():
            if v is not None:
                if not v > 0:
                    raise ValueError(f"arrow scale '{k}' must be > 0, got {v}")
                s[k] = float(v)
    return Scales(**s)
