"""Access to the Hinsdale 2023 pool trials (BlueROV2 + Reach Alpha 5, thrusters off).

The dataset was recorded by H. Kolano, J. Palmer and J. R. Davidson (Oregon State
University, arXiv 2209.13577) and is published under the MIT licence (``LICENSE`` in the
dataset folder). Its layout and its known problems are described in the ``README.md`` beside
the data; ``docs/validation.md`` says how urvm reads it. In short:

* **Time base.** Every array of a :class:`Trial` is in seconds on one time base:
  ``t = t_clock - trial.time_offset``. For trajectory trials ``time_offset`` is the metadata
  ``start_time`` (so ``t = 0`` is the start of the commanded trajectory); for the baselines it
  is the first sample of any of the three files.
* **Frames.** The recording uses a z-up world and an x-forward / y-left / z-up body with
  quaternions (x, y, z, w). urvm uses world ``N`` (NED-like, z down) and body ``B`` (FRD). The
  one conversion is :func:`pose_recorded_to_urvm`: ``R_NB = R_x(pi) R_rec R_x(pi)``,
  ``p_N = R_x(pi) p_rec``; in components ``q_NB = (x, -y, -z, w)``, ``p_N = (x, -y, -z)``.
  Roll is unchanged, pitch and yaw change sign.
* **Mocap problems.** Orientation glitches (the README's "hemisphere flips": the tracker
  briefly locks onto a wrong orientation, 32-175 degrees away) are rejected by comparison
  with the IMU attitude; gaps and rejected spans are reported as dropout intervals, never
  interpolated over. Quaternion signs are made continuous.
* **Joint states.** Rows that repeat the previous row are dropped; each axis keeps its own
  mask of fresh samples. :func:`joint_motion` smooths and differentiates them.

Everything here is plain numpy / scipy / pandas / yaml.
"""

from __future__ import annotations

import argparse
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from scipy.interpolate import make_smoothing_spline
from scipy.signal import savgol_filter

from urvm.errors import UrvmError

__all__ = [
    "ENV_VAR",
    "AXES",
    "ARM_JOINT_NAMES",
    "ARM_JOINT_OFFSETS",
    "HOME_POSES",
    "EXCLUDED_TRIALS",
    "README_FLIP_TRIALS",
    "README_DROPOUT_TRIALS",
    "TrialInfo",
    "MocapTrack",
    "ImuTrack",
    "JointStates",
    "CommandedTrajectory",
    "Trial",
    "JointMotion",
    "OriginalStudySim",
    "find_dataset",
    "list_trials",
    "load_trial",
    "load_original_study_sim",
    "joint_motion",
    "trial_window",
    "score_original_study",
    "pose_recorded_to_urvm",
    "quat_recorded_to_urvm",
    "vector_recorded_to_urvm",
    "recorded_roll_pitch_to_urvm",
    "rpy_from_quat",
    "rotation_matrix_from_quat",
    "unwrap_quaternions",
    "reject_orientation_glitches",
    "quat_multiply",
    "quat_conjugate",
    "average_quaternion",
    "find_gaps",
    "fresh_samples",
    "arm_joint_coordinates",
    "quintic_point_to_point",
]

ENV_VAR = "URVM_HINSDALE_DATA"
"""Environment variable naming the dataset folder."""

_DATASET_RELPATH = Path("..") / "shared" / "data" / "hinsdale-2023"

AXES = ("a", "b", "c", "d", "e")
"""Logged joint axes of the Reach Alpha 5: a is the jaw, e the base rotation."""

ARM_JOINT_NAMES = ("base", "shoulder", "elbow", "wrist")
"""Joints of the original study's arm model, in their order (axes e, d, c, b)."""

ARM_JOINT_OFFSETS = {"base": ("e", -3.07), "shoulder": ("d", 0.0),
                     "elbow": ("c", 0.0), "wrist": ("b", -2.879)}
"""Model joint = logged axis + offset (rad), as the dataset README gives it."""

HOME_POSES = {
    "fullrange2": (0.0, 1.61, 0.0, 0.0, 3.054),
    "otherhome": (0.0, 0.0, 1.67, 0.1, 3.054),
}
"""Home poses (rad), axis order a..e, from the dataset README. Baselines use fullrange2."""

_ORIGINAL_EXCL = "excluded by the original study (arXiv 2209.13577)"
EXCLUDED_TRIALS: dict[str, str] = {
    "traj003-0-test": "duplicate: the same samples as traj003-1 on the same clock (plus a "
                      "few at the start); lacks the Euler columns",
    "traj003-1": "the vehicle touches the pool floor",
    "traj009-1": _ORIGINAL_EXCL + ": thrusters were used",
    "traj012-3": _ORIGINAL_EXCL + ": missed its end pose (axis e by 1.4 rad; start 0.3 rad "
                 "off on axis d)",
    "traj014-0": _ORIGINAL_EXCL + ": missed its start and end poses (axis e by 1.4 and "
                 "1.0 rad)",
    "traj014-1": _ORIGINAL_EXCL + ": started 1.0 rad away from its start pose (axis e)",
    "traj019-1": _ORIGINAL_EXCL + " (missed poses, joint limits or thrusters, the README "
                 "says; no missed pose is visible in the joint log)",
    "traj020-0": _ORIGINAL_EXCL + ": started 0.9 rad away from its start pose (axis e)",
    "traj_alt_009-0": _ORIGINAL_EXCL + " (missed poses, joint limits or thrusters, the "
                      "README says; no missed pose is visible in the joint log)",
}
"""Trials left out of the validation, with the reason. The pose misses quoted were measured
from the joint log (mean of the samples before ``start_time`` and of the last 20 rows, against
the commanded YAML)."""

README_FLIP_TRIALS = ("traj019-0", "traj007-1", "traj016-1", "baseline2", "baseline3")
"""Trials the README lists with mocap "hemisphere flips" (orientation glitches, in fact)."""

README_DROPOUT_TRIALS = ("traj006-0", "traj009-1", "traj014-1", "traj004-0", "baseline2",
                         "traj019-0", "traj007-1", "traj025-1")
"""Trials the README lists with mocap dropouts of 1-3.6 s."""

_ALIASES = {"traj003-0-test": "traj003-1"}
"""Trials whose metadata and commanded trajectory are those of another trial."""

# Dropout and glitch detection (see docs/validation.md for how these were chosen).
GAP_MIN_S = 0.1
"""A gap between samples is a dropout when longer than max(3 median periods, this), s."""
GATE_ANGLE_RAD = 0.3
"""Orientation gate: largest distance from the IMU-predicted attitude, rad (accepted samples
stay within 0.16 rad, glitches are 0.56 rad or more away); also the base of the rate gate."""
GATE_RATE_RAD_S = 0.3
"""Rate gate (samples without an IMU sample near): allowed angular rate, rad/s (the IMU
measures below 0.17 rad/s in every trial but 003-1, which hits the floor, and _alt_009-0)."""
IMU_REF_MAX_DT_S = 0.25
"""An IMU sample serves as reference for a mocap sample when this close in time, s."""
GATE_POS_M = 0.05
"""Position gate: allowed displacement between accepted samples, m, plus the speed term."""
GATE_SPEED_M_S = 0.2
"""Position gate: allowed speed, m/s (the vehicle rises a few cm/s)."""

JOINT_CUTOFF_HZ = 0.5
"""Default cutoff of :func:`joint_motion` (gain 1/2 at this frequency), Hz."""


# ---------------------------------------------------------------------------------------
# Frames and rotations (pure functions on arrays)
# ---------------------------------------------------------------------------------------

def quat_recorded_to_urvm(q_rec):
    """Quaternion of the recorded attitude to the quaternion of ``R_NB``.

    ``R_NB = R_x(pi) R_rec R_x(pi)``: the first ``R_x(pi)`` maps the recorded z-up world to
    ``N`` (z down), the second maps body FRD to the recorded x-forward / y-left / z-up body.
    With ``q_x(pi) = (1, 0, 0, 0)`` (x, y, z, w), ``q_x(pi) q q_x(pi) = -(x, -y, -z, w)``, so
    the result is ``(x, -y, -z, w)`` (the overall sign is immaterial and is dropped).
    Conjugating by ``R_x(pi)`` turns ``R_z(psi) R_y(theta) R_x(phi)`` into
    ``R_z(-psi) R_y(-theta) R_x(phi)``: roll is unchanged, pitch and yaw change sign.

    Parameters
    ----------
    q_rec : array_like, shape (..., 4)
        Recorded quaternions (x, y, z, w), unit norm.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Quaternions (x, y, z, w) of ``R_NB``.

    Examples
    --------
    A recorded pitch of +0.1 rad (nose down in the z-up frame) is a pitch of -0.1 rad in
    urvm (positive pitch is nose up in NED / FRD):

    >>> import numpy as np
    >>> q_rec = [0.0, np.sin(0.05), 0.0, np.cos(0.05)]
    >>> print(np.round(rpy_from_quat(quat_recorded_to_urvm(q_rec)), 6) + 0.0)
    [ 0.  -0.1  0. ]
    """
    q = np.array(q_rec, dtype=float)
    q[..., 1] *= -1.0
    q[..., 2] *= -1.0
    return q


def vector_recorded_to_urvm(v_rec):
    """A vector in the recorded world or body frame to ``N`` or ``B``: ``R_x(pi) v``.

    Used for positions (``p_N = R_x(pi) p_rec``), and for body vectors of the IMU (angular
    velocity, specific force) from x-forward / y-left / z-up to FRD.

    Parameters
    ----------
    v_rec : array_like, shape (..., 3)

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``(x, -y, -z)``.
    """
    v = np.array(v_rec, dtype=float)
    v[..., 1] *= -1.0
    v[..., 2] *= -1.0
    return v


def pose_recorded_to_urvm(p_rec, q_rec):
    """The one conversion of a recorded pose to urvm's frames.

    Parameters
    ----------
    p_rec : array_like, shape (..., 3)
        Position in the recorded z-up world, m.
    q_rec : array_like, shape (..., 4)
        Recorded attitude quaternion (x, y, z, w) of the x-forward / y-left / z-up body.

    Returns
    -------
    p_N : numpy.ndarray, shape (..., 3)
        ``R_x(pi) p_rec``, m, in the NED-like world ``N`` (x along the recorded x, z down).
    q_NB : numpy.ndarray, shape (..., 4)
        Quaternion (x, y, z, w) of ``R_NB = R_x(pi) R_rec R_x(pi)``; see
        :func:`quat_recorded_to_urvm`.
    """
    return vector_recorded_to_urvm(p_rec), quat_recorded_to_urvm(q_rec)


def recorded_roll_pitch_to_urvm(roll_rec, pitch_rec):
    """Roll and pitch in the recorded convention to urvm's: ``(roll, -pitch)``.

    The recorded Euler angles are ZYX of the recorded quaternion (checked on the mocap files
    to 1e-15 rad). By :func:`quat_recorded_to_urvm` roll keeps its sign and pitch changes it.
    Used for the original study's outputs, which are in the recorded convention.
    """
    return np.asarray(roll_rec, dtype=float) + 0.0, -np.asarray(pitch_rec, dtype=float)


def rotation_matrix_from_quat(q):
    """Rotation matrices of unit quaternions (x, y, z, w), shape (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    r = np.empty(q.shape[:-1] + (3, 3))
    r[..., 0, 0] = 1 - 2 * (y * y + z * z)
    r[..., 0, 1] = 2 * (x * y - z * w)
    r[..., 0, 2] = 2 * (x * z + y * w)
    r[..., 1, 0] = 2 * (x * y + z * w)
    r[..., 1, 1] = 1 - 2 * (x * x + z * z)
    r[..., 1, 2] = 2 * (y * z - x * w)
    r[..., 2, 0] = 2 * (x * z - y * w)
    r[..., 2, 1] = 2 * (y * z + x * w)
    r[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def rpy_from_quat(q):
    """Roll, pitch, yaw (ZYX, ``R = R_z(yaw) R_y(pitch) R_x(roll)``) of quaternions.

    Fossen (2011), eq. 2.18 and 2.52 (the ``Theta_nb`` Euler angles).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Unit quaternions (x, y, z, w).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``[roll, pitch, yaw]`` in rad; yaw in (-pi, pi], pitch in [-pi/2, pi/2].
    """
    q = np.asarray(q, dtype=float)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=-1)


def unwrap_quaternions(q):
    """Make a quaternion series continuous: negate ``q_k`` when ``q_k . q_(k-1) < 0``.

    The first quaternion is taken with ``w >= 0``. ``q`` and ``-q`` are the same rotation, so
    this changes no attitude; it removes the sign jumps that break interpolation.

    Parameters
    ----------
    q : array_like, shape (n, 4)

    Returns
    -------
    numpy.ndarray, shape (n, 4)

    Examples
    --------
    >>> q = [[0, 0, 0, 1], [0, 0, 0, -1], [0, 0, 0.1, -0.995]]
    >>> print(unwrap_quaternions(q) + 0.0)
    [[ 0.     0.     0.     1.   ]
     [ 0.     0.     0.     1.   ]
     [ 0.     0.    -0.1    0.995]]
    """
    q = np.array(q, dtype=float)
    if len(q) == 0:
        return q
    s = np.ones(len(q))
    s[0] = -1.0 if q[0, 3] < 0 else 1.0
    if len(q) > 1:
        dots = np.sum(q[1:] * q[:-1], axis=1)
        s[1:] = np.where(dots < 0, -1.0, 1.0)
    return q * np.cumprod(s)[:, None]


def _rotation_angle(q1, q2):
    """Angle (rad) of the rotation between unit quaternions, sign-agnostic."""
    d = np.abs(np.sum(np.asarray(q1) * np.asarray(q2), axis=-1))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))


# ---------------------------------------------------------------------------------------
# Sample validity: glitches, gaps, repeated rows
# ---------------------------------------------------------------------------------------

def quat_multiply(a, b):
    """Hamilton product ``a b`` of quaternions (x, y, z, w): ``R(a b) = R(a) R(b)``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def quat_conjugate(q):
    """Conjugate (the inverse of a unit quaternion), (x, y, z, w) -> (-x, -y, -z, w)."""
    q = np.array(q, dtype=float)
    q[..., :3] *= -1.0
    return q


def average_quaternion(q):
    """Average rotation of quaternions: the principal eigenvector of ``sum q q^T``.

    Markley, Cheng, Crassidis and Oshman (2007), "Averaging quaternions", J. Guidance,
    Control, and Dynamics 30(4), eq. 12. Insensitive to the signs of the inputs.
    """
    q = np.asarray(q, dtype=float)
    _, vecs = np.linalg.eigh(q.T @ q)
    m = vecs[:, -1]
    return m if m[3] >= 0 else -m


def reject_orientation_glitches(t, q, p, q_ref=None, *, angle_rad=GATE_ANGLE_RAD,
                                rate_rad_s=GATE_RATE_RAD_S, pos_m=GATE_POS_M,
                                speed_m_s=GATE_SPEED_M_S):
    """Mask of mocap samples whose attitude is not a tracking glitch.

    The motion capture sometimes locks onto a wrong orientation of the marker body, for one
    sample up to 4 s: 32-175 degrees away, with a position jump of 0.1-0.3 m (the README calls these
    "hemisphere flips"; none is a plain ``q -> -q`` sign change).

    1. Where a reference attitude ``q_ref`` is given (the IMU, at the same times; NaN rows
       where it has no sample close enough), the constant offset ``q_off`` with
       ``q ~ q_off q_ref`` (the IMU's own yaw reference and mounting) is estimated robustly
       (:func:`average_quaternion`, then again over the samples within ``angle_rad``), and a
       sample is rejected when it is more than ``angle_rad`` from ``q_off q_ref``. Over the
       dataset, accepted samples stay within 9.3 degrees of it and glitches are 32 degrees
       or more away.
    2. Samples without a reference are gated against the last accepted sample ``j``: the
       rotation angle must be at most ``angle_rad + rate_rad_s |t_k - t_j|`` and the
       displacement at most ``pos_m + speed_m_s |t_k - t_j|``, sweeping forward and backward
       from the accepted samples (without any reference, from the longest run of samples
       whose consecutive steps pass the gate).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, s, increasing.
    q : array_like, shape (n, 4)
        Quaternions (x, y, z, w).
    p : array_like, shape (n, 3)
        Positions, m.
    q_ref : array_like, shape (n, 4), optional
        Reference attitudes at the same times (same frame convention as ``q``), NaN where
        there is none.
    angle_rad, rate_rad_s, pos_m, speed_m_s : float
        Gate parameters (rad, rad/s, m, m/s).

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        True for accepted samples.
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    p = np.asarray(p, dtype=float)
    n = len(t)
    keep = np.zeros(n, dtype=bool)
    decided = np.zeros(n, dtype=bool)
    if n == 0:
        return keep

    if q_ref is not None:
        q_ref = np.asarray(q_ref, dtype=float)
        covered = np.all(np.isfinite(q_ref), axis=1)
        if covered.sum() >= 10:
            d = quat_multiply(q[covered], quat_conjugate(q_ref[covered]))
            q_off = average_quaternion(d)
            inliers = _rotation_angle(d, q_off) <= angle_rad
            if inliers.any():
                q_off = average_quaternion(d[inliers])
            resid = _rotation_angle(q[covered],
                                    quat_multiply(q_off[None, :], q_ref[covered]))
            keep[covered] = resid <= angle_rad
            decided = covered

    def passes(k, j):
        dt = abs(t[k] - t[j])
        return (_rotation_angle(q[k], q[j]) <= angle_rad + rate_rad_s * dt
                and np.linalg.norm(p[k] - p[j]) <= pos_m + speed_m_s * dt)

    if not keep.any():
        # No reference: anchor on the longest run [a, b] of samples joined by good steps.
        dt = np.diff(t)
        step_ok = ((_rotation_angle(q[1:], q[:-1]) <= angle_rad + rate_rad_s * dt)
                   & (np.linalg.norm(p[1:] - p[:-1], axis=1) <= pos_m + speed_m_s * dt))
        best_a, best_b, start = 0, 0, 0
        for i, good in enumerate(np.append(step_ok, False)):
            if not good:
                if i - start > best_b - best_a:
                    best_a, best_b = start, i
                start = i + 1
        keep[:] = False
        keep[best_a:best_b + 1] = True
        decided = keep.copy()

    last = None
    for k in range(n):                      # forward from the accepted samples
        if decided[k]:
            last = k if keep[k] else last
        elif last is not None and passes(k, last):
            keep[k] = True
            last = k
    accepted = np.flatnonzero(keep)
    if len(accepted):                       # backward, before the first accepted sample
        last = accepted[0]
        for k in range(last - 1, -1, -1):
            if not decided[k] and passes(k, last):
                keep[k] = True
                last = k
    return keep


def find_gaps(t, *, min_gap_s=GAP_MIN_S):
    """Gaps in a sample time series: intervals between samples longer than a threshold.

    The threshold is ``max(3 * median sample period, min_gap_s)``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times of the valid samples, s, increasing.
    min_gap_s : float
        Lower bound of the threshold, s.

    Returns
    -------
    list of (float, float)
        ``(t_last_before, t_first_after)`` of each gap; no valid sample lies strictly inside.

    Examples
    --------
    >>> find_gaps([0.0, 0.01, 0.02, 0.5, 0.51])
    [(0.02, 0.5)]
    """
    t = np.asarray(t, dtype=float)
    if len(t) < 3:
        return []
    dt = np.diff(t)
    threshold = max(3.0 * float(np.median(dt)), float(min_gap_s))
    idx = np.flatnonzero(dt > threshold)
    return [(float(t[i]), float(t[i + 1])) for i in idx]


def _runs(mask):
    """Index ranges [a, b] (inclusive) of the True runs of a boolean array."""
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return []
    d = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    return list(zip(starts.tolist(), ends.tolist()))


def _repeats_previous(values):
    """True where a row equals the previous row exactly (the first row is never a repeat)."""
    v = np.asarray(values)
    rep = np.zeros(len(v), dtype=bool)
    if len(v) > 1:
        rep[1:] = np.all(v[1:] == v[:-1], axis=tuple(range(1, v.ndim)))
    return rep


def fresh_samples(pos, vel):
    """Per-axis mask of fresh joint samples: the axis's (position, velocity) changed.

    The arm's log repeats rows (a third to a half of them); each axis also updates on its own,
    so a row may be new for some axes and a repeat for others.

    Parameters
    ----------
    pos, vel : array_like, shape (n, n_axes)

    Returns
    -------
    numpy.ndarray of bool, shape (n, n_axes)
        ``fresh[i, j]`` is False when row ``i`` repeats row ``i - 1`` for axis ``j``
        (exactly, position and velocity). Row 0 is fresh.
    """
    pos = np.asarray(pos)
    vel = np.asarray(vel)
    fresh = np.ones(pos.shape, dtype=bool)
    if len(pos) > 1:
        fresh[1:] = (pos[1:] != pos[:-1]) | (vel[1:] != vel[:-1])
    return fresh


# ---------------------------------------------------------------------------------------
# Data classes
# ---------------------------------------------------------------------------------------

def _frozen_array(a, dtype=float):
    a = np.array(a, dtype=dtype)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class TrialInfo:
    """A trial of the dataset and which of its files are present.

    Attributes
    ----------
    name : str
        ``baselineN``, ``trajNNN-k`` or ``traj_alt_NNN-k``.
    kind : str
        ``"fullrange2"`` or ``"otherhome"`` (trajectory trials, by home pose) or
        ``"baseline"`` (arm still at the fullrange2 home pose).
    mocap_file, imu_file, joints_file, metadata_file, commanded_file, sim_file : Path or None
        The files, None when absent. ``sim_file`` is the original study's simulation.
    excluded : str or None
        Why the trial is left out of the validation (:data:`EXCLUDED_TRIALS`), else None.
    """

    name: str
    kind: str
    mocap_file: Path | None
    imu_file: Path | None
    joints_file: Path | None
    metadata_file: Path | None
    commanded_file: Path | None
    sim_file: Path | None
    excluded: str | None

    @property
    def is_trajectory(self) -> bool:
        return self.kind != "baseline"

    @property
    def complete(self) -> bool:
        """All the files the trial needs are present."""
        need = [self.mocap_file, self.imu_file, self.joints_file]
        if self.is_trajectory:
            need += [self.metadata_file, self.commanded_file]
        return all(f is not None for f in need)


@dataclass(frozen=True)
class MocapTrack:
    """Motion-capture pose of the vehicle, valid samples only, in urvm frames.

    Attributes
    ----------
    t : ndarray (n,)
        s, trial time base.
    p_N : ndarray (n, 3)
        m, position of the tracked body origin in ``N`` (recorded x, z down).
    quat_NB : ndarray (n, 4)
        Quaternion (x, y, z, w) of ``R_NB``, continuous (no sign jumps).
    rpy : ndarray (n, 3)
        rad, roll, pitch, yaw (ZYX) of ``R_NB``.
    dropouts : tuple of (float, float)
        s, intervals with no valid sample: time gaps and spans of rejected samples, merged.
        No sample of ``t`` lies strictly inside one.
    rejected : tuple of (float, float)
        s, first and last time of each run of samples removed as orientation glitches.
    n_raw : int
        Rows in the file.
    n_nan : int
        Rows dropped for NaN values.
    n_frozen : int
        Rows dropped because the pose repeated the previous row exactly.
    """

    t: np.ndarray
    p_N: np.ndarray
    quat_NB: np.ndarray
    rpy: np.ndarray
    dropouts: tuple
    rejected: tuple
    n_raw: int
    n_nan: int
    n_frozen: int

    @property
    def roll(self):
        return self.rpy[:, 0]

    @property
    def pitch(self):
        return self.rpy[:, 1]

    @property
    def yaw(self):
        return self.rpy[:, 2]

    @property
    def n_rejected(self) -> int:
        return self.n_raw - self.n_nan - self.n_frozen - len(self.t)


@dataclass(frozen=True)
class ImuTrack:
    """Onboard IMU, in urvm frames. Its yaw has its own reference (not the mocap's).

    Attributes
    ----------
    t : ndarray (n,)
        s, trial time base.
    quat_NB : ndarray (n, 4)
        Quaternion (x, y, z, w) of the IMU attitude, converted like the mocap, continuous.
    rpy : ndarray (n, 3)
        rad, roll, pitch, yaw (ZYX).
    omega_B : ndarray (n, 3)
        rad/s, angular velocity in ``B`` (FRD).
    f_B : ndarray (n, 3)
        m/s^2, specific force in ``B`` (about (0, 0, -9.8) at rest: it points up).
    dropouts : tuple of (float, float)
        s, time gaps (:func:`find_gaps`).
    """

    t: np.ndarray
    quat_NB: np.ndarray
    rpy: np.ndarray
    omega_B: np.ndarray
    f_B: np.ndarray
    dropouts: tuple


@dataclass(frozen=True)
class JointStates:
    """Logged joint states of the arm with repeated rows removed.

    Attributes
    ----------
    t : ndarray (n,)
        s, trial time base, the first occurrence of each distinct row.
    pos : ndarray (n, 5)
        rad, logged axis positions, columns :data:`AXES` (a..e).
    vel : ndarray (n, 5)
        rad/s, logged axis velocities.
    fresh : ndarray of bool (n, 5)
        Whether each axis's value is new in that row (see :func:`fresh_samples`).
    n_raw : int
        Rows in the file.
    """

    t: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    fresh: np.ndarray
    n_raw: int

    axes = AXES

    @property
    def n_duplicates(self) -> int:
        return self.n_raw - len(self.t)

    def axis(self, name):
        """Fresh samples of one axis: ``(t, pos, vel)``."""
        j = AXES.index(name)
        m = self.fresh[:, j]
        return self.t[m], self.pos[m, j], self.vel[m, j]


@dataclass(frozen=True)
class CommandedTrajectory:
    """Commanded point-to-point trajectory of a trial (from its YAML file).

    Attributes
    ----------
    duration : float
        s.
    start_pos, end_pos : ndarray (5,)
        rad, axis order a..e (raw joint angles, as logged).
    start_vel, end_vel : ndarray (5,)
        rad/s.
    file : Path
    """

    duration: float
    start_pos: np.ndarray
    end_pos: np.ndarray
    start_vel: np.ndarray
    end_vel: np.ndarray
    file: Path

    def evaluate(self, t):
        """The commanded quintic at trial times ``t`` (s; 0 is the start): q, qd, qdd.

        Assumes zero accelerations at both ends (rest to rest, as the README describes);
        holds the end pose after ``duration`` and the start pose before 0.
        """
        return quintic_point_to_point(t, self.duration, self.start_pos, self.end_pos,
                                      self.start_vel, self.end_vel)


@dataclass(frozen=True)
class Trial:
    """One pool trial, every series on one time base (see the module docstring).

    Attributes
    ----------
    name : str
    kind : str
        ``"fullrange2"``, ``"otherhome"`` or ``"baseline"``.
    time_offset : float
        s, trial-clock time of ``t = 0``: ``t_clock = t + time_offset``.
    start_time : float or None
        s, metadata ``start_time`` on the trial clock (trajectory trials).
    mocap : MocapTrack
    imu : ImuTrack
    joints : JointStates
    commanded : CommandedTrajectory or None
    excluded : str or None
        Reason from :data:`EXCLUDED_TRIALS`.
    info : TrialInfo
    """

    name: str
    kind: str
    time_offset: float
    start_time: float | None
    mocap: MocapTrack
    imu: ImuTrack
    joints: JointStates
    commanded: CommandedTrajectory | None
    excluded: str | None
    info: TrialInfo = field(repr=False)

    @property
    def dropouts(self):
        """Mocap dropout intervals, s, trial time base."""
        return self.mocap.dropouts


@dataclass(frozen=True)
class JointMotion:
    """Smoothed joint positions, velocities and accelerations on a uniform grid.

    Attributes
    ----------
    t : ndarray (m,)
        s, trial time base, uniform step ``dt``.
    q, qd, qdd : ndarray (m, 5)
        rad, rad/s, rad/s^2, axis order a..e.
    method : str
    cutoff_hz : float
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    method: str
    cutoff_hz: float

    axes = AXES

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0]) if len(self.t) > 1 else 0.0

    @property
    def q_arm(self):
        """Positions in the arm model's joint coordinates (base, shoulder, elbow, wrist)."""
        return arm_joint_coordinates(self.q)

    @property
    def qd_arm(self):
        return arm_joint_coordinates(self.qd, derivative=True)

    @property
    def qdd_arm(self):
        return arm_joint_coordinates(self.qdd, derivative=True)


@dataclass(frozen=True)
class OriginalStudySim:
    """The original study's simulation of an otherhome trial, in urvm's conventions.

    Attributes
    ----------
    name : str
        Trial name (``traj_alt_NNN-k``).
    t : ndarray (n,)
        s, the trial's time base (``time_secs - start_time``).
    t_clock : ndarray (n,)
        s, ``time_secs`` of the file: the trial clock.
    roll, pitch : ndarray (n,)
        rad, their simulated roll ``qs1`` and pitch ``-qs2`` (urvm convention).
    imu_roll, imu_pitch : ndarray (n,)
        rad, the IMU roll and pitch columns of the file, in urvm convention.
    """

    name: str
    t: np.ndarray
    t_clock: np.ndarray
    roll: np.ndarray
    pitch: np.ndarray
    imu_roll: np.ndarray
    imu_pitch: np.ndarray


# ---------------------------------------------------------------------------------------
# Locating and listing
# ---------------------------------------------------------------------------------------

def _is_dataset(path: Path) -> bool:
    return (path / "trials").is_dir()


def find_dataset(path=None) -> Path:
    """The dataset folder.

    Parameters
    ----------
    path : str or Path, optional
        The folder. When None, tried in order: ``$URVM_HINSDALE_DATA``, then
        ``../shared/data/hinsdale-2023`` relative to the current directory, then relative to
        the repository root (the parent of the ``urvm`` package directory).

    Returns
    -------
    Path
        The folder (it holds ``trials/``).

    Raises
    ------
    UrvmError
        When the folder is not found, naming the places tried.
    """
    hint = (f"pass the dataset folder with --data DIR (or set {ENV_VAR}=DIR); it is the "
            f"folder that holds trials/, commanded-*/ and original-study-sims/")
    if path is not None:
        p = Path(path).expanduser()
        if not _is_dataset(p):
            raise UrvmError(f"Hinsdale dataset not found at {p} (no trials/ folder there): "
                            + hint)
        return p.resolve()
    tried = []
    env = os.environ.get(ENV_VAR)
    if env:
        p = Path(env).expanduser()
        if _is_dataset(p):
            return p.resolve()
        tried.append(f"${ENV_VAR}={p}")
    repo_root = Path(__file__).resolve().parents[2]
    for base in (Path.cwd(), repo_root):
        p = base / _DATASET_RELPATH
        if _is_dataset(p):
            return p.resolve()
        tried.append(str(p))
    raise UrvmError("Hinsdale dataset not found (tried: " + "; ".join(tried) + "): " + hint)


_NAME_RE = re.compile(r"^(?:(?P<baseline>baseline\d+)"
                      r"|traj(?P<alt>_alt_)?(?P<nnn>\d{3})-(?P<k>\d+)(?P<test>-test)?)$")


def _parse_name(name):
    m = _NAME_RE.match(name)
    if not m:
        raise UrvmError(f"not a trial name of the Hinsdale dataset: '{name}' (expected "
                        "baselineN, trajNNN-k or traj_alt_NNN-k)")
    return m


def _trial_info(root: Path, name: str) -> TrialInfo:
    _parse_name(name)
    trials = root / "trials"

    def opt(p):
        return p if p.is_file() else None

    mocap = opt(trials / f"{name}_mocap.csv")
    imu = opt(trials / f"{name}_imu.csv")
    joints = opt(trials / f"{name}_joint_states.csv")
    base = _ALIASES.get(name, name)
    m = _parse_name(base)
    if m.group("baseline"):
        kind, meta, cmd, sim = "baseline", None, None, None
    else:
        nnn, k = m.group("nnn"), m.group("k")
        if m.group("alt"):
            kind = "otherhome"
            meta = opt(trials / f"metadata__alt_{nnn}-{k}.yml")
            cmd = opt(root / "commanded-otherhome" / f"traj{nnn}" / f"traj{nnn}-{k}.yaml")
            sim = opt(root / "original-study-sims" / f"_alt_{nnn}-{k}.csv")
        else:
            kind = "fullrange2"
            meta = opt(trials / f"metadata_{nnn}-{k}.yml")
            cmd = opt(root / "commanded-fullrange2" / f"traj{nnn}" / f"traj{nnn}-{k}.yaml")
            sim = None
    return TrialInfo(name=name, kind=kind, mocap_file=mocap, imu_file=imu, joints_file=joints,
                     metadata_file=meta, commanded_file=cmd, sim_file=sim,
                     excluded=EXCLUDED_TRIALS.get(name))


def _sort_key(name):
    m = _parse_name(name)
    if m.group("baseline"):
        return (0, int(name[len("baseline"):]), 0, name)
    return (2 if m.group("alt") else 1, int(m.group("nnn")), int(m.group("k")), name)


def list_trials(root=None) -> list[TrialInfo]:
    """The trials in the dataset folder, baselines first, then fullrange2, then otherhome.

    Parameters
    ----------
    root : str or Path, optional
        Dataset folder; :func:`find_dataset` when None.

    Returns
    -------
    list of TrialInfo
    """
    root = find_dataset(root)
    names = set()
    for f in (root / "trials").glob("*.csv"):
        m = re.match(r"^(.*)_(mocap|imu|joint_states)\.csv$", f.name)
        if m and _NAME_RE.match(m.group(1)):
            names.add(m.group(1))
    return [_trial_info(root, n) for n in sorted(names, key=_sort_key)]


# ---------------------------------------------------------------------------------------
# Loading
# ---------------------------------------------------------------------------------------

_MOCAP_COLS = ["time_secs", "x_pose", "y_pose", "z_pose", "x_ori", "y_ori", "z_ori", "w_ori"]
_IMU_COLS = ["time_secs", "x_ori", "y_ori", "z_ori", "w_ori", "x_angvel", "y_angvel",
             "z_angvel", "x_linacc", "y_linacc", "z_linacc"]
_JOINT_COLS = (["time_secs"] + [f"axis_{a}_pos" for a in AXES]
               + [f"axis_{a}_vel" for a in AXES])


def _read_csv(path: Path, columns) -> pd.DataFrame:
    try:
        df = pd.read_csv(path)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise UrvmError(f"cannot read {path}: {exc}") from exc
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise UrvmError(f"{path}: missing columns {missing}")
    df = df[columns]
    t = df["time_secs"].to_numpy()
    if np.any(np.diff(t) <= 0):
        df = df.sort_values("time_secs", kind="stable").drop_duplicates("time_secs")
    return df.reset_index(drop=True)


def _read_yaml(path: Path):
    try:
        with open(path) as fh:
            return yaml.safe_load(fh)
    except (OSError, yaml.YAMLError) as exc:
        raise UrvmError(f"cannot read {path}: {exc}") from exc


def _merge_intervals(intervals):
    """Merge overlapping intervals; intervals that only touch stay apart (the sample at the
    shared end is valid)."""
    out = []
    for a, b in sorted(intervals):
        if out and a < out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return tuple((float(a), float(b)) for a, b in out)


def _nearest_reference(t, t_ref, q_ref, max_dt):
    """Reference quaternions at times ``t`` (nearest sample within ``max_dt``), else NaN."""
    out = np.full((len(t), 4), np.nan)
    if len(t_ref) == 0:
        return out
    if len(t_ref) == 1:
        i = np.zeros(len(t), dtype=int)
    else:
        right = np.clip(np.searchsorted(t_ref, t), 1, len(t_ref) - 1)
        left = right - 1
        i = np.where(np.abs(t - t_ref[left]) <= np.abs(t_ref[right] - t), left, right)
    ok = np.abs(t_ref[i] - t) <= max_dt
    out[ok] = q_ref[i[ok]]
    return out


def _load_mocap(path: Path, time_offset: float, min_gap_s: float,
                imu: ImuTrack | None) -> MocapTrack:
    df = _read_csv(path, _MOCAP_COLS)
    n_raw = len(df)
    finite = np.isfinite(df.to_numpy(dtype=float)).all(axis=1)
    df = df[finite]
    vals = df[_MOCAP_COLS[1:]].to_numpy(dtype=float)
    frozen = _repeats_previous(vals)
    df = df[~frozen]
    t = df["time_secs"].to_numpy(dtype=float) - time_offset
    p_rec = df[["x_pose", "y_pose", "z_pose"]].to_numpy(dtype=float)
    q_rec = df[["x_ori", "y_ori", "z_ori", "w_ori"]].to_numpy(dtype=float)
    q_rec = q_rec / np.linalg.norm(q_rec, axis=1, keepdims=True)
    p_N, q_NB = pose_recorded_to_urvm(p_rec, q_rec)
    q_ref = None if imu is None else _nearest_reference(t, imu.t, imu.quat_NB,
                                                        IMU_REF_MAX_DT_S)
    keep = reject_orientation_glitches(t, q_NB, p_N, q_ref)
    rejected = tuple((float(t[a]), float(t[b])) for a, b in _runs(~keep))
    t_ok = t[keep]
    q_NB = unwrap_quaternions(q_NB[keep])
    # Gaps between accepted samples; a run of rejected samples always lies in the interval
    # between the accepted samples around it, reported even when shorter than the threshold.
    dropouts = list(find_gaps(t_ok, min_gap_s=min_gap_s))
    for a, b in rejected:
        before = t_ok[t_ok < a]
        after = t_ok[t_ok > b]
        dropouts.append((float(before[-1]) if len(before) else a,
                         float(after[0]) if len(after) else b))
    return MocapTrack(t=_frozen_array(t_ok), p_N=_frozen_array(p_N[keep]),
                      quat_NB=_frozen_array(q_NB), rpy=_frozen_array(rpy_from_quat(q_NB)),
                      dropouts=_merge_intervals(dropouts), rejected=rejected, n_raw=n_raw,
                      n_nan=int((~finite).sum()), n_frozen=int(frozen.sum()))


def _load_imu(path: Path, time_offset: float, min_gap_s: float) -> ImuTrack:
    df = _read_csv(path, _IMU_COLS)
    df = df[np.isfinite(df.to_numpy(dtype=float)).all(axis=1)]
    t = df["time_secs"].to_numpy(dtype=float) - time_offset
    q_rec = df[["x_ori", "y_ori", "z_ori", "w_ori"]].to_numpy(dtype=float)
    q_rec = q_rec / np.linalg.norm(q_rec, axis=1, keepdims=True)
    q_NB = unwrap_quaternions(quat_recorded_to_urvm(q_rec))
    omega_B = vector_recorded_to_urvm(df[["x_angvel", "y_angvel", "z_angvel"]].to_numpy(float))
    f_B = vector_recorded_to_urvm(df[["x_linacc", "y_linacc", "z_linacc"]].to_numpy(float))
    return ImuTrack(t=_frozen_array(t), quat_NB=_frozen_array(q_NB),
                    rpy=_frozen_array(rpy_from_quat(q_NB)), omega_B=_frozen_array(omega_B),
                    f_B=_frozen_array(f_B),
                    dropouts=tuple(find_gaps(t, min_gap_s=min_gap_s)))


def _load_joints(path: Path, time_offset: float) -> JointStates:
    df = _read_csv(path, _JOINT_COLS)
    df = df[np.isfinite(df.to_numpy(dtype=float)).all(axis=1)]
    n_raw = len(df)
    pos = df[[f"axis_{a}_pos" for a in AXES]].to_numpy(dtype=float)
    vel = df[[f"axis_{a}_vel" for a in AXES]].to_numpy(dtype=float)
    fresh = fresh_samples(pos, vel)
    new_row = fresh.any(axis=1)        # not an exact repeat of the previous row
    t = df["time_secs"].to_numpy(dtype=float) - time_offset
    return JointStates(t=_frozen_array(t[new_row]), pos=_frozen_array(pos[new_row]),
                       vel=_frozen_array(vel[new_row]),
                       fresh=_frozen_array(fresh[new_row], dtype=bool), n_raw=n_raw)


def _load_commanded(path: Path) -> CommandedTrajectory:
    d = _read_yaml(path)
    try:
        vecs = {k: np.asarray(d[k], dtype=float) for k in
                ("start_pos", "end_pos", "start_vel", "end_vel")}
        duration = float(d["duration"])
    except (KeyError, TypeError, ValueError) as exc:
        raise UrvmError(f"{path}: malformed commanded trajectory ({exc})") from exc
    for k, v in vecs.items():
        if v.shape != (5,):
            raise UrvmError(f"{path}: '{k}' should have 5 values (axes a..e), has {v.size}")
    return CommandedTrajectory(duration=duration, file=path,
                               **{k: _frozen_array(v) for k, v in vecs.items()})


def load_trial(name, root=None, *, min_gap_s=GAP_MIN_S) -> Trial:
    """Load one trial in urvm's conventions.

    Parameters
    ----------
    name : str
        ``baselineN``, ``trajNNN-k``, ``traj_alt_NNN-k`` (or ``traj003-0-test``).
    root : str or Path, optional
        Dataset folder; :func:`find_dataset` when None.
    min_gap_s : float
        Lower bound of the dropout gap threshold (:func:`find_gaps`), s.

    Returns
    -------
    Trial

    Raises
    ------
    UrvmError
        Unknown trial, missing or malformed file.
    """
    root = find_dataset(root)
    info = _trial_info(root, name)
    for label, f in (("mocap", info.mocap_file), ("imu", info.imu_file),
                     ("joint states", info.joints_file)):
        if f is None:
            raise UrvmError(f"trial '{name}': no {label} file in {root / 'trials'}")
    start_time = None
    commanded = None
    if info.is_trajectory:
        if info.metadata_file is None:
            raise UrvmError(f"trial '{name}': no metadata file (start_time) in "
                            f"{root / 'trials'}")
        meta = _read_yaml(info.metadata_file)
        try:
            start_time = float(meta["start_time"])
        except (KeyError, TypeError, ValueError) as exc:
            raise UrvmError(f"{info.metadata_file}: no numeric start_time") from exc
        time_offset = start_time
        if info.commanded_file is not None:
            commanded = _load_commanded(info.commanded_file)
    else:
        firsts = []
        for f in (info.mocap_file, info.imu_file, info.joints_file):
            firsts.append(float(pd.read_csv(f, usecols=["time_secs"], nrows=1).iloc[0, 0]))
        time_offset = min(firsts)
    imu = _load_imu(info.imu_file, time_offset, min_gap_s)
    return Trial(name=name, kind=info.kind, time_offset=time_offset, start_time=start_time,
                 mocap=_load_mocap(info.mocap_file, time_offset, min_gap_s, imu), imu=imu,
                 joints=_load_joints(info.joints_file, time_offset),
                 commanded=commanded, excluded=info.excluded, info=info)


def load_original_study_sim(name, root=None) -> OriginalStudySim:
    """The original study's simulation output for an otherhome trial.

    Their ``qs1``, ``qs2`` (simulated roll, pitch) and their ``roll``, ``pitch`` (IMU) columns
    are in the recorded convention: the ``roll``/``pitch`` columns equal the ZYX roll/pitch of
    the trial's recorded IMU quaternion at the same clock times, and ``qs1``/``qs2`` correlate
    positively with the recorded mocap roll/pitch. They are converted here, and only here,
    with :func:`recorded_roll_pitch_to_urvm` (roll kept, pitch negated). The file's
    ``time_secs`` is the trial clock; ``t`` is put on the trial's time base.

    Parameters
    ----------
    name : str
        ``traj_alt_NNN-k`` or the file stem ``_alt_NNN-k``.
    root : str or Path, optional

    Returns
    -------
    OriginalStudySim
    """
    root = find_dataset(root)
    trial_name = name if name.startswith("traj") else "traj" + name
    info = _trial_info(root, trial_name)
    if info.sim_file is None:
        raise UrvmError(f"no original-study simulation for '{name}' in "
                        f"{root / 'original-study-sims'} (only otherhome trials have one)")
    if info.metadata_file is None:
        raise UrvmError(f"trial '{trial_name}': no metadata file (start_time)")
    start_time = float(_read_yaml(info.metadata_file)["start_time"])
    df = _read_csv(info.sim_file, ["time_secs", "qs1", "qs2", "roll", "pitch"])
    t_clock = df["time_secs"].to_numpy(dtype=float)
    roll, pitch = recorded_roll_pitch_to_urvm(df["qs1"].to_numpy(), df["qs2"].to_numpy())
    imu_roll, imu_pitch = recorded_roll_pitch_to_urvm(df["roll"].to_numpy(),
                                                      df["pitch"].to_numpy())
    return OriginalStudySim(name=trial_name, t=_frozen_array(t_clock - start_time),
                            t_clock=_frozen_array(t_clock), roll=_frozen_array(roll),
                            pitch=_frozen_array(pitch), imu_roll=_frozen_array(imu_roll),
                            imu_pitch=_frozen_array(imu_pitch))


# ---------------------------------------------------------------------------------------
# Arm joints
# ---------------------------------------------------------------------------------------

def arm_joint_coordinates(axes_values, *, derivative=False):
    """Logged axes a..e to the arm model's joints (base, shoulder, elbow, wrist).

    ``base = axis_e - 3.07``, ``shoulder = axis_d``, ``elbow = axis_c``,
    ``wrist = axis_b - 2.879`` (rad), as the dataset README gives them (checked against the
    original study's simulated joint states ``qs7..qs10``). The jaw (axis a) is not a joint
    of the model.

    Parameters
    ----------
    axes_values : array_like, shape (..., 5)
        Positions (rad) in axis order a..e, or their derivatives.
    derivative : bool
        True for velocities or accelerations: the offsets are not applied.

    Returns
    -------
    numpy.ndarray, shape (..., 4)

    Examples
    --------
    >>> print(arm_joint_coordinates([0.0, 2.879, 1.0, 0.5, 3.07]))
    [0.  0.5 1.  0. ]
    """
    v = np.asarray(axes_values, dtype=float)
    out = np.stack([v[..., AXES.index(ax)] for ax, _ in ARM_JOINT_OFFSETS.values()], axis=-1)
    if not derivative:
        out = out + np.array([off for _, off in ARM_JOINT_OFFSETS.values()])
    return out


def quintic_point_to_point(t, duration, q0, q1, v0=0.0, v1=0.0):
    """Quintic from (q0, v0) at t=0 to (q1, v1) at t=duration, zero end accelerations.

    Held at rest outside [0, duration] (position clamped, zero velocity and acceleration).
    Returns ``q, qd, qdd`` with shape
    ``(len(t),) + shape(q0)``.

    Examples
    --------
    >>> q, qd, qdd = quintic_point_to_point([0.0, 5.0, 10.0], 10.0, 0.0, 1.0)
    >>> print(q.round(6), qd.round(6))
    [0.  0.5 1. ] [0.     0.1875 0.    ]
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    q0, q1, v0, v1 = (np.asarray(x, dtype=float) for x in (q0, q1, v0, v1))
    T = float(duration)
    # q(s) = sum c_i s^i with q(0)=q0, q'(0)=v0, q''(0)=0, q(T)=q1, q'(T)=v1, q''(T)=0.
    d = q1 - q0 - v0 * T
    e = v1 - v0
    c3 = (10 * d - 4 * e * T) / T**3
    c4 = (-15 * d + 7 * e * T) / T**4
    c5 = (6 * d - 3 * e * T) / T**5
    s = np.clip(t, 0.0, T).reshape((-1,) + (1,) * q0.ndim)
    inside = ((t >= 0) & (t <= T)).reshape(s.shape)
    q = q0 + v0 * s + c3 * s**3 + c4 * s**4 + c5 * s**5
    qd = v0 + 3 * c3 * s**2 + 4 * c4 * s**3 + 5 * c5 * s**4
    qdd = 6 * c3 * s + 12 * c4 * s**2 + 20 * c5 * s**3
    qd = np.where(inside, qd, 0.0)     # held at rest outside [0, duration]
    qdd = np.where(inside, qdd, 0.0)
    return q, qd, qdd


def joint_motion(source, *, method="spline", cutoff_hz=JOINT_CUTOFF_HZ, dt=0.01):
    """Joint positions, velocities and accelerations on a uniform grid.

    Each axis is fitted on its own fresh samples (repeats removed,
    :class:`JointStates`). Methods:

    ``"spline"`` (default)
        A cubic smoothing spline (:func:`scipy.interpolate.make_smoothing_spline`) through
        the non-uniform samples, minimising ``sum (y_i - f(t_i))^2 + lam * int f''^2`` with
        ``lam = 1 / (h * (2 pi cutoff_hz)^4)``, ``h`` the mean sample spacing. For uniform
        samples this is the zero-phase filter ``H(f) = 1 / (1 + (f / cutoff_hz)^4)``: gain
        1/2 at the cutoff, 0.94 at half of it, 0.06 at twice it. Velocity and acceleration
        are the spline's derivatives: the acceleration is continuous and piecewise linear.
    ``"savgol"``
        Linear interpolation onto the grid, then a cubic Savitzky-Golay filter (derivatives
        0, 1, 2) whose window gives the same cutoff, from Schafer (2011), "What is a
        Savitzky-Golay filter?", IEEE Signal Processing Magazine 28(4):
        ``f_c = (N + 1) / (3.2 M - 4.6) * fs / 2`` for a window of ``2M + 1`` samples.

    Why 0.5 Hz: the arm's log timestamps each new value when it arrives, 0-45 ms after it was
    sampled, which puts up to ~5 mrad of noise on positions moving at 0.35 rad/s. The
    commanded quintics last 4-22 s, so their content lies below 0.3 Hz. Over the trajectory
    trials the spline's velocity agrees best with the logged velocity (independently
    measured) for cutoffs of 0.5-0.7 Hz (rms 0.008 rad/s) and worse at 0.2 Hz (0.014) or
    1.5 Hz (0.014); above 1 Hz the acceleration is dominated by the timing noise.

    Parameters
    ----------
    source : Trial or JointStates
    method : {"spline", "savgol"}
    cutoff_hz : float
        Hz.
    dt : float
        Grid step, s. The grid runs from the first to the last joint sample.

    Returns
    -------
    JointMotion
    """
    js = source.joints if isinstance(source, Trial) else source
    if not isinstance(js, JointStates):
        raise UrvmError("joint_motion needs a Trial or JointStates")
    if method not in ("spline", "savgol"):
        raise UrvmError(f"joint_motion: unknown method '{method}' (spline or savgol)")
    if not (cutoff_hz > 0 and dt > 0):
        raise UrvmError("joint_motion: cutoff_hz and dt must be positive")
    if len(js.t) < 2:
        raise UrvmError("joint_motion: fewer than two joint samples")
    t0, t1 = float(js.t[0]), float(js.t[-1])
    grid = t0 + dt * np.arange(int(np.floor((t1 - t0) / dt + 1e-9)) + 1)
    q = np.empty((len(grid), len(AXES)))
    qd = np.empty_like(q)
    qdd = np.empty_like(q)
    for j, ax in enumerate(AXES):
        ta, ya, _ = js.axis(ax)
        if len(ta) < 5 or np.ptp(ya) == 0.0:
            q[:, j] = np.mean(ya)
            qd[:, j] = 0.0
            qdd[:, j] = 0.0
            continue
        if method == "spline":
            h = (ta[-1] - ta[0]) / (len(ta) - 1)
            lam = 1.0 / (h * (2.0 * np.pi * cutoff_hz) ** 4)
            spl = make_smoothing_spline(ta, ya, lam=lam)
            q[:, j] = spl(grid)
            qd[:, j] = spl.derivative(1)(grid)
            qdd[:, j] = spl.derivative(2)(grid)
        else:
            y = np.interp(grid, ta, ya)
            fs = 1.0 / dt
            half = int(round(((3 + 1) * fs / (2.0 * cutoff_hz) + 4.6) / 3.2))
            window = min(2 * half + 1, len(grid) - (1 - len(grid) % 2))
            if window <= 3:
                raise UrvmError("joint_motion: too few grid points for the Savitzky-Golay "
                                "window; lower dt or raise cutoff_hz")
            q[:, j] = savgol_filter(y, window, 3, deriv=0, mode="interp")
            qd[:, j] = savgol_filter(y, window, 3, deriv=1, delta=dt, mode="interp")
            qdd[:, j] = savgol_filter(y, window, 3, deriv=2, delta=dt, mode="interp")
    return JointMotion(t=_frozen_array(grid), q=_frozen_array(q), qd=_frozen_array(qd),
                       qdd=_frozen_array(qdd), method=method, cutoff_hz=float(cutoff_hz))


# ---------------------------------------------------------------------------------------
# Validation helpers
# ---------------------------------------------------------------------------------------

def trial_window(trial: Trial):
    """The comparison window of a trial, s, trial time base.

    From ``t = 0`` (the commanded start; the first sample for baselines), or the first mocap
    or joint sample if later, to the last sample that both the mocap and the joint log have.
    """
    t0 = max(0.0, float(trial.mocap.t[0]), float(trial.joints.t[0]))
    t1 = min(float(trial.mocap.t[-1]), float(trial.joints.t[-1]))
    if t1 <= t0:
        raise UrvmError(f"trial '{trial.name}': empty comparison window")
    return t0, t1


def score_original_study(root=None, names=None, *, include_excluded=False):
    """RMSE of the original study's simulated roll/pitch against urvm's mocap roll/pitch.

    For each otherhome trial with a simulation file: :func:`urvm.validation.metrics.rmse_deg`
    on the mocap samples inside :func:`trial_window` (cut to the simulation's time span),
    skipping mocap dropouts, raw (no time shift, no offset removal).

    Parameters
    ----------
    root : str or Path, optional
    names : iterable of str, optional
        Trials to score; all otherhome trials with a simulation when None.
    include_excluded : bool
        Also score trials in :data:`EXCLUDED_TRIALS` when ``names`` is None.

    Returns
    -------
    list of urvm.validation.metrics.TrialScore
    """
    from urvm.validation.metrics import score_attitude

    root = find_dataset(root)
    if names is None:
        names = [i.name for i in list_trials(root)
                 if i.sim_file is not None and (include_excluded or i.excluded is None)]
    scores = []
    for name in names:
        trial = load_trial(name, root)
        sim = load_original_study_sim(name, root)
        a, b = trial_window(trial)
        window = (max(a, float(sim.t[0])), min(b, float(sim.t[-1])))
        scores.append(score_attitude(name, sim.t, sim.roll, sim.pitch, trial.mocap.t,
                                     trial.mocap.roll, trial.mocap.pitch, window=window,
                                     exclude=trial.mocap.dropouts))
    return scores


def _main(argv=None):
    """``python -m urvm.validation.hinsdale_data [--data DIR]``: summary and the original
    study's scores."""
    from urvm.validation.metrics import summarize

    ap = argparse.ArgumentParser(prog="python -m urvm.validation.hinsdale_data",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--data", metavar="DIR", default=None, help="dataset folder")
    ap.add_argument("--trials", action="store_true", help="list the trials and their problems")
    args = ap.parse_args(argv)
    try:
        root = find_dataset(args.data)
        print(f"dataset: {root}")
        if args.trials:
            for info in list_trials(root):
                tr = load_trial(info.name, root)
                long = [(round(a, 2), round(b, 2)) for a, b in tr.mocap.dropouts if b - a >= 1.0]
                print(f"{info.name:16s} {info.kind:10s} dup {tr.joints.n_duplicates:4d}/"
                      f"{tr.joints.n_raw:4d}  rejected {tr.mocap.n_rejected:3d}  "
                      f"dropouts {len(tr.mocap.dropouts):2d} (>=1 s: {long})"
                      + (f"  EXCLUDED: {info.excluded}" if info.excluded else ""))
        for include in (False, True):
            scores = score_original_study(root, include_excluded=include)
            print("\noriginal study vs mocap, RMSE (deg), raw"
                  + (" (incl. excluded trials)" if include else ""))
            for s in scores:
                print(f"  {s.name:16s} roll {s.roll_deg:5.2f}  pitch {s.pitch_deg:5.2f}  "
                      f"window {s.window[0]:.2f}..{s.window[1]:.2f} s  n={s.n_samples}")
            print(f"  {summarize(scores)}")
    except UrvmError as exc:
        raise SystemExit(f"error: {exc}") from None


if __name__ == "__main__":
    _main()
