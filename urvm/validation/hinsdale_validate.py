"""Validation of urvm against the Hinsdale 2023 pool trials: trim calibration, predictions, scores.

The protocol is the one of ``docs/validation.md`` ("Validation protocol"), fixed before any
result:

1. the model is the shipped system ``hinsdale-trial`` (``models/urdf/bluerov2_hinsdale.urdf``
   with ``alpha5.urdf``; every figure and its source is in docs/validation.md, "The trial
   system");
2. only static quantities are calibrated, and only on the three baselines: the horizontal
   position of the vehicle's centre of buoyancy, so that the model's static trim with the arm
   at the baselines' mean pose equals the mean mocap roll and pitch (:func:`calibrate_trim`;
   the values are written in the URDF, after which the model is frozen);
3. every usable trajectory trial is predicted from its measured initial state (first valid
   mocap pose in the window; body velocity fitted over the first second), with the measured
   joint motion prescribed (spline, 0.5 Hz) and the thrusters off (:func:`predict_trial`);
4. predicted roll and pitch are scored against the mocap, raw, dropouts skipped
   (:func:`urvm.validation.metrics.score_attitude`);
5. per-trial RMSE, mean ± std overall and per kind, and the original study's RMSE on the same
   otherhome trials and windows (:func:`run_validation`).

:func:`run_error_budget` reruns step 3-5 with one ingredient changed at a time (added mass
off, drag halved or doubled, other joint-motion reconstructions, uncalibrated trim, ...), with
no per-trial tuning.

Command line (the figures of docs/validation.md)::

    python -m urvm.validation.hinsdale_validate run --out OUT        # = urvm validate hinsdale
    python -m urvm.validation.hinsdale_validate calibrate            # prints the CoB for the URDF
    python -m urvm.validation.hinsdale_validate budget --out OUT

Trials run in two worker processes by default; each trial is computed by the same function from
the same inputs in either case, so the numbers are identical to a serial run.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import multiprocessing as mp
import tempfile
import time
import xml.etree.ElementTree as ET
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np

from urvm.errors import UrvmError
from urvm.model.build import GRAVITY
from urvm.validation.hinsdale_data import (
    AXES,
    EXCLUDED_TRIALS,
    JOINT_CUTOFF_HZ,
    arm_joint_coordinates,
    find_dataset,
    joint_motion,
    list_trials,
    load_original_study_sim,
    load_trial,
    trial_window,
)
from urvm.validation.metrics import score_attitude, summarize

__all__ = [
    "TRIAL_SYSTEM", "SIM_DT", "INITIAL_FIT_S", "TARGET_ROLL_DEG", "TARGET_PITCH_DEG", "README_COB",
    "STUDY_ARM_COB", "SUMMARY_SCHEMA", "BUDGET_SCHEMA", "Variant", "PROTOCOL", "BUDGET_VARIANTS", "TrimTarget",
    "TrimCalibration", "Prediction", "trial_system", "vehicle_center_of_buoyancy", "static_trim",
    "restoring_moment", "baseline_trim_target", "calibrate_trim", "initial_state", "joint_path",
    "predict_trial", "usable_trials", "run_validation", "run_error_budget", "render_report",
    "render_budget",
]

#: The shipped system of the trials (models/urdf/systems.toml).
TRIAL_SYSTEM = "hinsdale-trial"
#: s, integration step (RKMK4). Halving it changes the RMSE by < 1e-5 deg (docs/validation.md).
SIM_DT = 0.01
#: s, span of mocap over which the initial body velocity is fitted (protocol step 3).
INITIAL_FIT_S = 1.0
#: deg, the protocol's targets for the mean raw RMSE over the usable trials (protocol step 6).
TARGET_ROLL_DEG = 1.0
TARGET_PITCH_DEG = 1.5
#: m, the original study's centre of buoyancy of the vehicle (README; ROS axes), uncalibrated.
README_COB = (0.0074, 0.0, 0.02)
#: The baselines the trim is calibrated on (protocol step 2).
BASELINES = ("baseline1", "baseline2", "baseline3")
#: m, the study's centres of buoyancy of the arm links in their link frames (MagicNumAlpha.jl;
#: "elbow" is alpha5.urdf's forearm); its arm base has none, its jaw's is alpha5.urdf's.
STUDY_ARM_COB = (("alpha_shoulder", (-0.001, -0.003, 0.032)), ("alpha_upper_arm", (0.073, 0.0, -0.002)),
                 ("alpha_forearm", (0.003, 0.001, -0.017)), ("alpha_wrist", (0.0, 0.0, -0.098)))
#: The arm's joints in the model, in the order of JointMotion.q_arm (base, shoulder, elbow, wrist).
ARM_MODEL_JOINTS = ("axis_e", "axis_d", "axis_c", "axis_b")

SUMMARY_SCHEMA = "urvm.validate.hinsdale/1"
BUDGET_SCHEMA = "urvm.validate.hinsdale.budget/1"

Progress = Callable[[str, float, float], None]


# ---------------------------------------------------------------------------------------
# Variants of the model and of the protocol (the error budget)
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Variant:
    """One way to run the prediction. :data:`PROTOCOL` is the protocol; the others change
    one ingredient for the error budget.

    Attributes
    ----------
    name : str
        Short identifier (file names, JSON keys).
    label : str
        What it is, in words (reports).
    added_mass : bool
        Added mass of every body in the mass matrix (False: none at all).
    damping_scale : float
        Multiplies every damping matrix (vehicle and arm).
    joints : {"measured", "savgol", "commanded"}
        The arm's motion: the logged joints by smoothing spline (protocol), by
        Savitzky-Golay, or the commanded quintic of the trial's YAML (from ``t = 0``).
    joint_cutoff_hz : float
        Hz, cutoff of the joint reconstruction (``"measured"`` and ``"savgol"``).
    cob_xy : (float, float) or None
        m, the vehicle's centre of buoyancy x, y in the URDF's ROS axes; None: the calibrated
        value written in ``bluerov2_hinsdale.urdf``.
    arm_fluid_density : float or None
        kg/m^3, the arm's water density instead of ``alpha5.urdf``'s 1028.
    vehicle_inertia : (float, float, float) or None
        kg m^2, the bare vehicle's principal moments (ROS axes) instead of the URDF's.
    arm_cob : tuple of (link, (x, y, z)) or None
        m, centres of buoyancy of arm links in their link frames instead of ``alpha5.urdf``'s
        (the geometric block moves with it).
    calibrate : bool
        Recalibrate the vehicle's centre of buoyancy on the baselines for this model (protocol
        step 2 redone; for variants that change the statics).
    initial_velocity : bool
        Start with the body velocity fitted from the mocap (False: at rest).
    predictor : {"dynamic", "quasi-static"}
        ``"quasi-static"``: no dynamics at all, the static trim at each instant's joint pose.
    """

    name: str
    label: str
    added_mass: bool = True
    damping_scale: float = 1.0
    joints: str = "measured"
    joint_cutoff_hz: float = JOINT_CUTOFF_HZ
    cob_xy: tuple | None = None
    arm_fluid_density: float | None = None
    vehicle_inertia: tuple | None = None
    arm_cob: tuple | None = None
    calibrate: bool = False
    initial_velocity: bool = True
    predictor: str = "dynamic"


#: The protocol of docs/validation.md.
PROTOCOL = Variant("protocol", "protocol: calibrated trim, measured joints (spline 0.5 Hz), all hydrodynamics")

#: The error budget of docs/validation.md: one ingredient changed at a time.
BUDGET_VARIANTS = (
    PROTOCOL,
    Variant("no-added-mass", "added mass off (vehicle and arm)", added_mass=False),
    Variant("drag-x0.5", "all damping x 0.5", damping_scale=0.5),
    Variant("drag-x2", "all damping x 2", damping_scale=2.0),
    Variant("joints-commanded", "joint motion: the commanded quintic from t = 0 instead of the measured joints",
            joints="commanded"),
    Variant("joints-savgol", "joint motion: Savitzky-Golay, 0.5 Hz, instead of the spline", joints="savgol"),
    Variant("joints-spline-1.5hz", "joint motion: spline with a 1.5 Hz cutoff", joint_cutoff_hz=1.5),
    Variant("trim-uncalibrated", "uncalibrated trim: the README's centre of buoyancy (0.0074, 0, 0.02) m",
            cob_xy=README_COB[:2]),
    Variant("arm-fresh-water", "arm at 997 kg/m^3 instead of alpha5.urdf's 1028, trim not recalibrated",
            arm_fluid_density=997.0),
    Variant("arm-fresh-water-recal", "arm at 997 kg/m^3, trim recalibrated on the baselines",
            arm_fluid_density=997.0, calibrate=True),
    Variant("arm-cob-study", "arm links' centres of buoyancy as in the study (MagicNumAlpha.jl), trim recalibrated",
            arm_cob=STUDY_ARM_COB, calibrate=True),
    Variant("inertia-study", "vehicle rigid inertia (0.076, 0.224, 0.250) kg m^2: the study's lumped figure "
            "minus its added inertia and our parts", vehicle_inertia=(0.076, 0.224, 0.250)),
    Variant("start-at-rest", "initial body velocity zero instead of fitted from the mocap", initial_velocity=False),
    Variant("quasi-static", "no dynamics: the static trim at each instant's joint pose", predictor="quasi-static"),
)


# ---------------------------------------------------------------------------------------
# The trial system and its variants
# ---------------------------------------------------------------------------------------

def _vehicle_and_arm_files():
    from urvm.model.registry import system_files

    vehicle, mounts, _ = system_files(TRIAL_SYSTEM)
    return vehicle, mounts


def vehicle_center_of_buoyancy(path=None) -> np.ndarray:
    """The vehicle's centre of buoyancy written in ``bluerov2_hinsdale.urdf`` (m, ROS axes)."""
    path = Path(path) if path is not None else _vehicle_and_arm_files()[0]
    root = ET.parse(path).getroot()
    for link in root.iter("link"):
        cob = link.find("center_of_buoyancy")
        if link.get("name") == "base_link" and cob is not None:
            return np.array([float(x) for x in cob.text.split()])
    raise UrvmError(f"{path}: no hydrodynamic block for base_link")


def _write_variant_files(tmp: Path, cob_xy, arm_rho, inertia, arm_cob) -> tuple[str, list[dict]]:
    """A copy, in ``tmp``, of the trial system's files with the CoB, the vehicle's inertia, the
    arm's water density or its centres of buoyancy changed."""
    vehicle, mounts = _vehicle_and_arm_files()
    v_path = vehicle
    if cob_xy is not None or inertia is not None:
        tree = ET.parse(vehicle)
        for link in tree.getroot().iter("link"):
            if link.get("name") != "base_link":
                continue
            cob = link.find("center_of_buoyancy")
            if cob is not None and cob_xy is not None:
                z = float(cob.text.split()[2])
                cob.text = f"{float(cob_xy[0])!r} {float(cob_xy[1])!r} {z!r}"
            el = link.find("inertial/inertia")
            if el is not None and inertia is not None:
                for key, value in zip(("ixx", "iyy", "izz"), inertia):
                    el.set(key, repr(float(value)))
        v_path = tmp / vehicle.name
        tree.write(v_path)
    arms = []
    for m in mounts:
        a_path = Path(m.urdf)
        if arm_rho is not None or arm_cob is not None:
            tree = ET.parse(a_path)
            for el in tree.getroot().iter("fluid_density"):
                if arm_rho is not None:
                    el.text = repr(float(arm_rho))
            cobs = dict(arm_cob or ())
            for link in tree.getroot().iter("link"):
                cob = link.find("center_of_buoyancy")
                if cob is not None and link.get("name") in cobs:
                    cob.text = " ".join(repr(float(c)) for c in cobs[link.get("name")])
            a_path = tmp / a_path.name
            tree.write(a_path)
        arms.append({"urdf": str(a_path), "mount_frame": m.mount_frame, "xyz": tuple(m.xyz), "rpy": tuple(m.rpy),
                     "name": m.name})
    return str(v_path), arms


@functools.lru_cache(maxsize=16)
def _base_system(cob_xy, arm_rho, inertia, arm_cob):
    import urvm

    if cob_xy is None and arm_rho is None and inertia is None and arm_cob is None:
        return urvm.load_system(TRIAL_SYSTEM)
    with tempfile.TemporaryDirectory(prefix="urvm-hinsdale-") as tmp:  # read once, at load time
        vehicle, arms = _write_variant_files(Path(tmp), cob_xy, arm_rho, inertia, arm_cob)
        return urvm.load_system(vehicle=vehicle, arms=arms)


def trial_system(variant: Variant = PROTOCOL):
    """The System of the trials, as ``variant`` changes it (the protocol's by default).

    Returns a new System each call (its own Pinocchio workspace) sharing the cached model.
    """
    cob = None if variant.cob_xy is None else tuple(float(c) for c in variant.cob_xy)
    inertia = None if variant.vehicle_inertia is None else tuple(float(i) for i in variant.vehicle_inertia)
    system = _base_system(cob, variant.arm_fluid_density, inertia, variant.arm_cob).copy()
    if not variant.added_mass:
        system = system.with_options(added_mass=False)
    if variant.damping_scale != 1.0:
        system = system.scaled(damping=variant.damping_scale)
    return system


def _arm_q_indices(system) -> list[int]:
    """Indices into ``q`` of the arm joints base, shoulder, elbow, wrist."""
    model = system.model
    out = []
    for name in ARM_MODEL_JOINTS:
        candidates = [name] + [f"{a}__{name}" for a in system.arm_names]
        jid = next((model.getJointId(n) for n in candidates if model.existJointName(n)), None)
        if jid is None:
            raise UrvmError(f"the trial system has no joint '{name}' (alpha5.urdf)")
        out.append(model.idx_qs[jid])
    return out


def _joint_vector(system, q_arm) -> np.ndarray:
    """Model joint vector (``q[7:]``) with the arm's four joints set and the others (jaw) at 0."""
    q = np.zeros(system.nq - 7)
    for k, i in enumerate(_arm_q_indices(system)):
        q[i - 7] = q_arm[k]
    return q


# ---------------------------------------------------------------------------------------
# Static trim and its calibration (protocol step 2)
# ---------------------------------------------------------------------------------------

def _quat_roll_pitch(roll, pitch) -> np.ndarray:
    """Quaternion (x, y, z, w) of R_NB = R_y(pitch) R_x(roll) (ZYX with zero yaw)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    return np.array([sr * cp, cr * sp, -sr * sp, cr * cp])


def restoring_moment(system, roll, pitch, q_joints) -> np.ndarray:
    """Roll and pitch components (body axes, about the body origin) of the generalized bias at
    rest, N m: minus the moment of gravity and buoyancy. Zero at a static trim.

    Parameters
    ----------
    roll, pitch : float
        rad (ZYX, yaw 0).
    q_joints : (nq - 7,) array
        rad, the model's joints (``q[7:]``).
    """
    q = system.neutral()
    q[3:7] = _quat_roll_pitch(roll, pitch)
    q[7:] = q_joints
    return system.bias(q, np.zeros(system.nv))[3:5]


def static_trim(system, q_joints, *, guess=(0.0, 0.0)) -> np.ndarray:
    """Roll and pitch (rad) at which gravity and buoyancy exert no moment on the still system.

    This is the attitude of the vehicle rising (or sinking) steadily with the arm held at
    ``q_joints``: the vehicle's drag acts at its origin, so in the steady state the moment of
    gravity and buoyancy about the origin vanishes (the arm links' drag at the few cm/s of the
    baselines changes it by about 0.01 deg).

    Parameters
    ----------
    system : System
    q_joints : array
        rad, the model's joints (``q[7:]``); or the four arm joints (base, shoulder, elbow,
        wrist), the jaw then held at 0.
    guess : (float, float)
        rad, the starting point of the root finder.

    Returns
    -------
    numpy.ndarray (2,)
        rad, roll and pitch.

    Examples
    --------
    The shipped trial system with the arm at the baselines' mean pose trims at the baselines'
    mean mocap attitude (docs/validation.md, "Calibration of the trim"):

    >>> import numpy as np
    >>> roll, pitch = np.degrees(static_trim(trial_system(), [0.0305, 0.0777, 0.0274, -1.269]))
    >>> print(f"{roll:.2f} {pitch:.2f}")
    3.16 -1.56
    """
    from scipy.optimize import root

    q_joints = np.asarray(q_joints, dtype=float)
    if q_joints.shape == (len(ARM_MODEL_JOINTS),) and system.nq - 7 != len(ARM_MODEL_JOINTS):
        q_joints = _joint_vector(system, q_joints)
    sol = root(lambda x: restoring_moment(system, x[0], x[1], q_joints), np.asarray(guess, dtype=float),
               method="hybr", tol=1e-14)
    if not np.all(np.isfinite(sol.x)) or np.max(np.abs(sol.fun)) > 1e-9:  # N m; "hybr" may stop at xtol first
        raise UrvmError(f"static trim: no equilibrium found ({sol.message}; residual {np.max(np.abs(sol.fun)):.3g} N m)")
    return sol.x


@dataclass(frozen=True)
class TrimTarget:
    """What the baselines say about the still vehicle (protocol step 2).

    Attributes
    ----------
    roll, pitch : float
        rad, the mean over the three baselines of each baseline's mean mocap roll / pitch
        (whole record, dropouts skipped), urvm convention.
    q_arm : ndarray (4,)
        rad, the baselines' mean joint pose (base, shoulder, elbow, wrist).
    baselines : tuple of dict
        Per baseline: ``name``, ``roll``, ``pitch`` (rad), ``n_samples``, ``q_arm``.
    """

    roll: float
    pitch: float
    q_arm: np.ndarray
    baselines: tuple


def baseline_trim_target(data=None) -> TrimTarget:
    """The calibration target from the three baselines (each weighted equally)."""
    root = find_dataset(data)
    rows = []
    for name in BASELINES:
        trial = load_trial(name, root)
        axes_mean = np.array([np.mean(trial.joints.axis(ax)[1]) for ax in AXES])
        rows.append({"name": name, "roll": float(np.mean(trial.mocap.roll)), "pitch": float(np.mean(trial.mocap.pitch)),
                     "n_samples": int(len(trial.mocap.t)), "q_arm": arm_joint_coordinates(axes_mean)})
    return TrimTarget(roll=float(np.mean([r["roll"] for r in rows])), pitch=float(np.mean([r["pitch"] for r in rows])),
                      q_arm=np.mean([r["q_arm"] for r in rows], axis=0), baselines=tuple(rows))


@dataclass(frozen=True)
class TrimCalibration:
    """Result of :func:`calibrate_trim`.

    Attributes
    ----------
    target : TrimTarget
    cob_start, cob_calibrated : ndarray (3,)
        m, the vehicle's centre of buoyancy before and after, in the URDF's ROS axes (x forward,
        y left, z up); only x and y change.
    trim_start, trim_calibrated : ndarray (2,)
        rad, the model's static trim (roll, pitch) at the baselines' pose before and after (the
        latter recomputed on a model rebuilt with ``cob_calibrated``).
    """

    target: TrimTarget
    cob_start: np.ndarray
    cob_calibrated: np.ndarray
    trim_start: np.ndarray
    trim_calibrated: np.ndarray


def calibrate_trim(data=None, *, start_cob_xy=None, variant: Variant = PROTOCOL) -> TrimCalibration:
    """Centre-of-buoyancy x, y that make the model's static trim the baselines' mean attitude.

    At the target attitude the moment of buoyancy is linear in the shift ``d`` of the centre
    of buoyancy: it adds ``B d × down_B`` to the bias (``B = ρ V g`` of the vehicle's own
    volume), so the two conditions "no roll moment, no pitch moment" are two linear equations
    in ``(d_x, d_y)``, solved exactly (FRD: ``d_y = -b_K / (B down_z)``,
    ``d_x = b_M / (B down_z)``). Nothing else is changed.

    Parameters
    ----------
    data : str or Path, optional
        Dataset folder.
    start_cob_xy : (float, float), optional
        m, ROS axes: start from this centre of buoyancy (e.g. :data:`README_COB`) instead of
        the one in the URDF (or ``variant``'s). The result does not depend on it.
    variant : Variant
        The model to calibrate (the protocol's by default; the error budget recalibrates the
        variants that change the statics).

    Returns
    -------
    TrimCalibration
    """
    target = baseline_trim_target(data)
    if start_cob_xy is None:
        start_cob_xy = variant.cob_xy
    start = replace(variant, cob_xy=None if start_cob_xy is None else tuple(float(c) for c in start_cob_xy),
                    calibrate=False)
    system = trial_system(start)
    cob_urdf = vehicle_center_of_buoyancy()
    cob_start = cob_urdf.copy() if start_cob_xy is None else np.array([start_cob_xy[0], start_cob_xy[1], cob_urdf[2]])
    q_joints = _joint_vector(system, target.q_arm)
    trim_start = static_trim(system, q_joints)
    q = system.neutral()
    q[3:7] = _quat_roll_pitch(target.roll, target.pitch)
    q[7:] = q_joints
    b = system.bias(q, np.zeros(system.nv))
    base = [e for e in system.system_model.elements if e.owner == "vehicle" and e.link == system.system_model.composition.vehicle_root]
    if len(base) != 1:
        raise UrvmError("calibrate_trim: the vehicle's own hydrodynamic block was not found")
    B = base[0].buoyancy_mass * GRAVITY
    down_z = math.cos(target.roll) * math.cos(target.pitch)  # z of the world's down in B (FRD)
    d_x, d_y = b[4] / (B * down_z), -b[3] / (B * down_z)  # FRD shift
    cob_new = cob_start + np.array([d_x, -d_y, 0.0])  # back to the URDF's ROS axes (y left)
    check = trial_system(replace(start, cob_xy=(float(cob_new[0]), float(cob_new[1]))))
    trim_new = static_trim(check, q_joints, guess=trim_start)
    return TrimCalibration(target=target, cob_start=cob_start, cob_calibrated=cob_new, trim_start=trim_start,
                           trim_calibrated=trim_new)


# ---------------------------------------------------------------------------------------
# One trial (protocol steps 3 and 4)
# ---------------------------------------------------------------------------------------

class _Path:
    """Joint positions, velocities, accelerations on a grid, interpolated linearly."""

    def __init__(self, t, q, qd, qdd):
        self.t, self.q, self.qd, self.qdd = (np.asarray(a, dtype=float) for a in (t, q, qd, qdd))

    def __call__(self, t):
        t_grid = self.t
        k = int(np.clip(np.searchsorted(t_grid, t, side="right") - 1, 0, len(t_grid) - 2))
        w = min(max((t - t_grid[k]) / (t_grid[k + 1] - t_grid[k]), 0.0), 1.0)
        return tuple(a[k] + w * (a[k + 1] - a[k]) for a in (self.q, self.qd, self.qdd))


def joint_path(trial, system, variant: Variant = PROTOCOL, *, window=None):
    """The arm motion that drives the prediction, in the model's joint coordinates.

    Returns ``(t, q, qd, qdd)``: a 0.01 s grid (s, trial time base) and the model's joints
    (``q[7:]`` layout: base, shoulder, elbow, wrist, jaw held at 0), rad, rad/s, rad/s^2.
    """
    n = system.nq - 7
    idx = [i - 7 for i in _arm_q_indices(system)]
    if variant.joints in ("measured", "savgol"):
        method = "spline" if variant.joints == "measured" else "savgol"
        jm = joint_motion(trial, method=method, cutoff_hz=variant.joint_cutoff_hz)
        t, arrays = jm.t, (jm.q_arm, jm.qd_arm, jm.qdd_arm)
    elif variant.joints == "commanded":
        if trial.commanded is None:
            raise UrvmError(f"trial '{trial.name}' has no commanded trajectory")
        lo = min(0.0, window[0] if window else 0.0)
        hi = max(trial.commanded.duration, window[1] if window else 0.0) + 0.02
        t = lo + 0.01 * np.arange(int(np.ceil((hi - lo) / 0.01)) + 1)
        q, qd, qdd = trial.commanded.evaluate(t)
        arrays = (arm_joint_coordinates(q), arm_joint_coordinates(qd, derivative=True),
                  arm_joint_coordinates(qdd, derivative=True))
    else:
        raise UrvmError(f"unknown joint source '{variant.joints}' (measured, savgol, commanded)")
    out = []
    for a in arrays:
        full = np.zeros((len(t), n))
        full[:, idx] = a
        out.append(full)
    return (np.asarray(t, dtype=float), *out)


def initial_state(system, trial, t0, q_joints, qd_joints, *, fit_s=INITIAL_FIT_S, with_velocity=True):
    """Initial ``(q0, v0)`` of a trial (protocol step 3).

    The pose is the first valid mocap sample at or after ``t0``. The body velocity is the
    slope of a straight-line fit over the next ``fit_s`` seconds of mocap: of the position
    (turned into B with the initial attitude) and of the rotation vector of ``R_0^T R(t)``
    (body-frame angular velocity). The joints are set to ``q_joints``, ``qd_joints``.
    """
    from scipy.spatial.transform import Rotation

    m = trial.mocap
    i0 = int(np.searchsorted(m.t, t0 - 1e-9))
    if i0 >= len(m.t):
        raise UrvmError(f"trial '{trial.name}': no mocap sample after t = {t0:.3f} s")
    q0 = system.neutral()
    q0[:3] = m.p_N[i0]
    q0[3:7] = m.quat_NB[i0] / np.linalg.norm(m.quat_NB[i0])
    q0[7:] = q_joints
    v0 = np.zeros(system.nv)
    v0[6:] = qd_joints
    if with_velocity:
        sel = (m.t >= m.t[i0]) & (m.t <= m.t[i0] + fit_s)
        if np.count_nonzero(sel) >= 3:
            tt = m.t[sel] - m.t[i0]
            R0 = Rotation.from_quat(q0[3:7])
            v_N = np.polyfit(tt, m.p_N[sel], 1)[0]
            rotvec = (R0.inv() * Rotation.from_quat(m.quat_NB[sel])).as_rotvec()
            v0[:3] = R0.as_matrix().T @ v_N
            v0[3:6] = np.polyfit(tt, rotvec, 1)[0]
    return q0, v0


@dataclass
class Prediction:
    """The prediction of one trial.

    Attributes
    ----------
    name : str
    window : (float, float)
        s, trial time base: what was simulated and is scored.
    t, roll, pitch : ndarrays
        s (trial time base), rad: the predicted attitude (ZYX of ``R_NB``).
    t_joints, q_joints : ndarrays
        s, rad (n, 4): the arm motion used (base, shoulder, elbow, wrist).
    result : urvm.sim.result.Result or None
        The simulation (its own time starts at 0 = ``window[0]``); None for ``quasi-static``.
    """

    name: str
    window: tuple
    t: np.ndarray
    roll: np.ndarray
    pitch: np.ndarray
    t_joints: np.ndarray
    q_joints: np.ndarray
    result: object = None


def predict_trial(trial, system=None, variant: Variant = PROTOCOL, *, dt=SIM_DT, window=None) -> Prediction:
    """Simulate one trial from its measured initial state with its joint motion prescribed.

    Parameters
    ----------
    trial : urvm.validation.hinsdale_data.Trial
    system : System, optional
        Default: :func:`trial_system` of ``variant``.
    variant : Variant
    dt : float
        s, integration step.
    window : (float, float), optional
        s, default :func:`trial_window`.

    Returns
    -------
    Prediction
    """
    from urvm.sim.simulator import simulate

    system = trial_system(variant) if system is None else system
    t0, t1 = trial_window(trial) if window is None else (float(window[0]), float(window[1]))
    tj, qj, qdj, qddj = joint_path(trial, system, variant, window=(t0, t1))
    path = _Path(tj, qj, qdj, qddj)
    arm = [i - 7 for i in _arm_q_indices(system)]
    sel = (tj >= t0 - 0.5) & (tj <= t1 + 0.5)
    if variant.predictor == "quasi-static":
        t = np.linspace(t0, t1, max(2, int(math.ceil((t1 - t0) / 0.05)) + 1))
        rp = np.zeros((len(t), 2))
        guess = (0.0, 0.0)
        for k, tk in enumerate(t):
            rp[k] = guess = static_trim(system, path(tk)[0], guess=guess)
        return Prediction(trial.name, (t0, t1), t, rp[:, 0], rp[:, 1], tj[sel], qj[sel][:, arm])
    n = max(1, int(math.ceil((t1 - t0) / dt - 1e-9)))
    q_start, qd_start, _ = path(t0)
    q0, v0 = initial_state(system, trial, t0, q_start, qd_start, with_velocity=variant.initial_velocity)
    result = simulate(system, n * dt, dt=dt, joint_motion=lambda s: path(t0 + s), q0=q0, v0=v0,
                      wrench_cmd=np.zeros(6), meta={"trial": trial.name, "variant": variant.name, "t0": t0})
    euler = result.euler
    return Prediction(trial.name, (t0, t1), t0 + result.t, euler[:, 0], euler[:, 1], tj[sel], qj[sel][:, arm], result)


def usable_trials(data=None) -> list[str]:
    """The trajectory trials of the protocol: every trajectory trial not in EXCLUDED_TRIALS."""
    return [i.name for i in list_trials(data) if i.is_trajectory and i.excluded is None]


def _score_dict(score):
    return None if score is None else {"roll_deg": score.roll_deg, "pitch_deg": score.pitch_deg,
                                       "n_samples": score.n_samples, "window": list(score.window)}


def _run_trial(root, name, variant, out_dir, figure, replay, max_duration):
    """One trial, start to end: load, predict, score, figure, replay. Returns a JSON-able dict."""
    wall = time.perf_counter()
    root = str(root)
    trial = load_trial(name, root)
    entry = {"name": name, "kind": trial.kind, "excluded": trial.excluded, "error": None}
    try:
        t0, t1 = trial_window(trial)
        if max_duration is not None:
            t1 = min(t1, t0 + float(max_duration))
        entry["window"] = [t0, t1]
        system = trial_system(variant)
        pred = predict_trial(trial, system, variant, window=(t0, t1))
        m = trial.mocap
        score = score_attitude(name, pred.t, pred.roll, pred.pitch, m.t, m.roll, m.pitch, window=(t0, t1),
                               exclude=m.dropouts)
        entry.update(_score_dict(score))
        entry["change_deg"] = _attitude_change(m, pred, (t0, t1))
        study = study_score = ours_on_study = None
        if trial.info.sim_file is not None:
            study = load_original_study_sim(name, root)
            w = (max(t0, float(study.t[0])), min(t1, float(study.t[-1])))
            if w[1] > w[0]:
                study_score = score_attitude(name, study.t, study.roll, study.pitch, m.t, m.roll, m.pitch, window=w,
                                             exclude=m.dropouts)
                ours_on_study = score_attitude(name, pred.t, pred.roll, pred.pitch, m.t, m.roll, m.pitch, window=w,
                                               exclude=m.dropouts)
        entry["study"] = _score_dict(study_score)
        entry["urvm_on_study_window"] = _score_dict(ours_on_study)
        if out_dir is not None and figure:
            from urvm.validation.figures import trial_figure

            js = trial.joints
            path = trial_figure(
                Path(out_dir) / "figures" / f"{name}.png", name=name, window=(t0, t1), t_meas=m.t,
                roll_meas=m.roll, pitch_meas=m.pitch, t_pred=pred.t, roll_pred=pred.roll, pitch_pred=pred.pitch,
                t_joints=pred.t_joints, q_joints=pred.q_joints, t_joint_samples=js.t,
                q_joint_samples=arm_joint_coordinates(js.pos), dropouts=m.dropouts, score=score, study=study,
                study_score=study_score)
            entry["figure"] = str(path.relative_to(out_dir))
        if out_dir is not None and replay and pred.result is not None:
            entry["replay"] = _replay(system, pred.result, Path(out_dir) / "replays" / f"{name}.html", out_dir,
                                      ghost=measured_configurations(m, pred.result, t0, t1))
    except UrvmError as exc:  # a failed simulation counts as a failure (protocol step 5)
        entry["error"] = str(exc)
        entry.setdefault("roll_deg", None)
        entry.setdefault("pitch_deg", None)
    entry["wall_time_s"] = time.perf_counter() - wall
    return entry


def _attitude_change(mocap, pred, window, *, start_s=1.0, end_s=2.0):
    """How far the attitude moved during the trial, measured and predicted, deg: the mean over
    the last ``end_s`` of the window minus the mean over its first ``start_s`` (mocap samples,
    the prediction interpolated onto them). None when either span has no sample."""
    t0, t1 = window
    sel = (mocap.t >= t0) & (mocap.t <= t1)
    t = mocap.t[sel]
    first, last = t < t0 + start_s, t > t1 - end_s
    if not first.any() or not last.any():
        return None
    out = {}
    for key, meas, predicted in (("roll", mocap.roll[sel], pred.roll), ("pitch", mocap.pitch[sel], pred.pitch)):
        y = np.interp(t, pred.t, predicted)
        out[f"{key}_measured"] = math.degrees(float(np.mean(meas[last]) - np.mean(meas[first])))
        out[f"{key}_predicted"] = math.degrees(float(np.mean(y[last]) - np.mean(y[first])))
    return out


def _response_ratio(entries):
    """Least-squares slope through zero of the predicted against the measured attitude change
    over the trials (1: the quasi-static response has the right size)."""
    rows = [e["change_deg"] for e in entries if e.get("change_deg")]
    if not rows:
        return None
    out = {}
    for key in ("roll", "pitch"):
        x = np.array([r[f"{key}_measured"] for r in rows])
        y = np.array([r[f"{key}_predicted"] for r in rows])
        out[key] = float(x @ y / (x @ x)) if x @ x > 0 else None
        out[f"{key}_mean_abs_error_deg"] = float(np.mean(np.abs(y - x)))
    out["n_trials"] = len(rows)
    return out


def measured_configurations(mocap, result, t0, t1):
    """The measured vehicle pose as configurations of the simulated system, for a replay's ghost.

    At the motion-capture samples inside ``[t0, t1]``: position and attitude measured, arm joints
    those of the simulation (prescribed from the logged joints, so the same), on the result's
    time base (0 = ``t0``). Returns ``(t, q)``, or None when no sample lies in the window.
    """
    sel = (mocap.t >= t0) & (mocap.t <= t1)
    if not sel.any():
        return None
    t = mocap.t[sel] - t0
    q = np.empty((t.size, result.q.shape[1]))
    q[:, :3] = mocap.p_N[sel]
    quat = mocap.quat_NB[sel]
    q[:, 3:7] = quat / np.linalg.norm(quat, axis=1)[:, None]
    for j in range(7, q.shape[1]):
        q[:, j] = np.interp(t, result.t, result.q[:, j])
    return t, q


def _replay(system, result, path, out_dir, ghost=None):
    """A meshcat replay with the measured pose as a translucent ghost, if urvm.viz.replay is
    installed; None (skipped) otherwise."""
    try:
        from urvm.viz.replay import record_replay
    except ImportError:
        return None
    info = record_replay(system, result, path, ghost=ghost, ghost_label="measured pose (motion capture)")
    return str(Path(getattr(info, "path", path)).relative_to(out_dir))


def _execute(root, names, variant, out_dir, figures, replay, max_duration, progress, workers):
    """Run the trials, in ``workers`` processes (same function, same inputs either way)."""
    total = len(names)
    entries = {}
    args = (variant, None if out_dir is None else str(out_dir), figures, replay, max_duration)
    if workers <= 1 or total <= 1:
        for k, name in enumerate(names):
            entries[name] = _run_trial(str(root), name, *args)
            if progress is not None:
                progress(name, k + 1, total)
        return [entries[n] for n in names]
    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else mp.get_context()
    trial_system(variant).warm_up()  # the compiled kernels once, before the workers start (not once each)
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        pending = {pool.submit(_run_trial, str(root), name, *args): name for name in names}
        done_count = 0
        while pending:
            done, _ = wait(list(pending), timeout=0.2, return_when=FIRST_COMPLETED)
            for fut in done:
                name = pending.pop(fut)
                entries[name] = fut.result()
                done_count += 1
                if progress is not None:
                    progress(name, done_count, total)
    return [entries[n] for n in names]


def _stats(entries):
    """mean ± std (sample std) of roll and pitch RMSE over the entries that have scores."""
    from urvm.validation.metrics import TrialScore

    scores = [TrialScore(e["name"], e["roll_deg"], e["pitch_deg"], e.get("n_samples", 0), tuple(e.get("window", (0, 0))))
              for e in entries if e.get("roll_deg") is not None]
    if not scores:
        return None
    s = summarize(scores)
    return {"n_trials": s.n_trials, "roll_mean_deg": s.roll_mean_deg, "roll_std_deg": s.roll_std_deg,
            "pitch_mean_deg": s.pitch_mean_deg, "pitch_std_deg": s.pitch_std_deg}


def _nan_to_none(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_nan_to_none(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _nan_to_none(obj.tolist())
    if isinstance(obj, (np.floating, np.integer)):
        return _nan_to_none(obj.item())
    return obj


def _trial_names(root, trials):
    if trials is None:
        return usable_trials(root)
    names = list(trials)
    known = {i.name for i in list_trials(root)}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise UrvmError(f"unknown trial(s) {', '.join(unknown)}; the dataset at {root} has "
                        f"{', '.join(sorted(known))}")
    return names


def _summarize_entries(entries):
    counted = [e for e in entries if e["kind"] != "baseline" and not e.get("excluded")]
    out = {"all": _stats(counted)}
    for kind in ("fullrange2", "otherhome"):
        out[kind] = _stats([e for e in counted if e["kind"] == kind])
    common = [e for e in counted if e.get("study") is not None]
    ours = [dict(e, **e["urvm_on_study_window"]) for e in common]
    theirs = [dict(e, **e["study"]) for e in common]
    comparison = {"trials": [e["name"] for e in common], "urvm": _stats(ours), "original_study": _stats(theirs)}
    out["response_ratio"] = _response_ratio(counted)
    return counted, out, comparison


def _headline(stats, comparison, targets, entries) -> list[str]:
    """A few lines that say the result (the command line prints them)."""
    lines = []
    a = stats["all"]
    if a:
        met = lambda key: "met" if targets.get(f"{key}_met") else "not met"  # noqa: E731
        lines.append(f"urvm, raw RMSE over {a['n_trials']} trials: roll {_pm(a, 'roll')} deg, pitch {_pm(a, 'pitch')} deg "
                     f"(targets <= {TARGET_ROLL_DEG} deg roll: {met('roll')}, <= {TARGET_PITCH_DEG} deg pitch: {met('pitch')})")
    if comparison["urvm"] and comparison["original_study"]:
        u, o = comparison["urvm"], comparison["original_study"]
        lines.append(f"on the {o['n_trials']} trial(s) the original study simulated: urvm roll {_pm(u, 'roll')}, "
                     f"pitch {_pm(u, 'pitch')} deg; original study roll {_pm(o, 'roll')}, pitch {_pm(o, 'pitch')} deg")
    failed = [e["name"] for e in entries if e.get("error")]
    if failed:
        lines.append(f"{len(failed)} trial(s) failed: {', '.join(failed)}")
    return lines


def run_validation(data=None, trials=None, out_dir=None, *, progress: Progress | None = None, replay=False,
                   workers=2, max_duration=None, variant: Variant = PROTOCOL, figures=True) -> dict:
    """Predict the Hinsdale trials by the protocol and score them against the motion capture.

    Parameters
    ----------
    data : str or Path, optional
        Dataset folder (:func:`~urvm.validation.hinsdale_data.find_dataset`).
    trials : iterable of str, optional
        Trial names; default every usable trajectory trial (:func:`usable_trials`). Trials in
        ``EXCLUDED_TRIALS`` and baselines may be named: they are run and listed but never
        counted in the means.
    out_dir : str or Path, optional
        Folder to write ``summary.json``, ``report.md``, ``summary.png``,
        ``figures/<trial>.png`` (and ``replays/<trial>.html``) into; nothing is written when
        None.
    progress : callable ``(what, done, total)``, optional
        Called as trials finish.
    replay : bool
        Also write a meshcat replay per trial with :func:`urvm.viz.replay.record_replay`
        (skipped when that module is not installed).
    workers : int
        Worker processes (1: serial). The numbers do not depend on it.
    max_duration : float, optional
        s, cut every trial's window to this length (tests, quick looks). Not the protocol.
    variant : Variant
        :data:`PROTOCOL` by default (the error budget passes the others).
    figures : bool
        Per-trial figures (when ``out_dir`` is given).

    Returns
    -------
    dict
        The content of ``summary.json`` (schema :data:`SUMMARY_SCHEMA`): ``trials`` (per-trial
        RMSE, windows, the original study's RMSE where it exists), ``summary`` (mean ± std over
        all counted trials and per kind), ``comparison`` (urvm and the original study on the
        common trials), ``targets``, ``excluded``, ``failures``, ``calibration``, ``protocol``.

    Examples
    --------
    >>> s = run_validation(trials=["traj026-1"], max_duration=2.0, workers=1)  # doctest: +SKIP
    >>> s["trials"][0]["pitch_deg"]                                              # doctest: +SKIP
    """
    root = find_dataset(data)
    names = _trial_names(root, trials)
    if variant.calibrate:  # protocol step 2 redone for a model whose statics differ
        cal = calibrate_trim(root, variant=variant)
        variant = replace(variant, cob_xy=(float(cal.cob_calibrated[0]), float(cal.cob_calibrated[1])), calibrate=False)
    out = None if out_dir is None else Path(out_dir)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    wall = time.perf_counter()
    entries = _execute(root, names, variant, out, figures, replay, max_duration, progress, workers)
    counted, stats, comparison = _summarize_entries(entries)
    system = trial_system(variant)
    target = baseline_trim_target(root)
    trim = static_trim(system, _joint_vector(system, target.q_arm))
    all_stats = stats["all"]
    targets = {"roll_deg": TARGET_ROLL_DEG, "pitch_deg": TARGET_PITCH_DEG}
    if all_stats is not None:
        targets["roll_met"] = bool(all_stats["roll_mean_deg"] <= TARGET_ROLL_DEG)
        targets["pitch_met"] = bool(all_stats["pitch_mean_deg"] <= TARGET_PITCH_DEG)
    if comparison["urvm"] and comparison["original_study"]:
        targets["lower_than_study_roll"] = bool(comparison["urvm"]["roll_mean_deg"] < comparison["original_study"]["roll_mean_deg"])
        targets["lower_than_study_pitch"] = bool(comparison["urvm"]["pitch_mean_deg"] < comparison["original_study"]["pitch_mean_deg"])
    summary = {
        "schema": SUMMARY_SCHEMA,
        "headline": _headline(stats, comparison, targets, entries),
        "dataset": str(root),
        "system": TRIAL_SYSTEM,
        "variant": asdict(variant),
        "protocol": {"dt_s": SIM_DT, "joint_motion": variant.joints, "joint_cutoff_hz": variant.joint_cutoff_hz,
                     "initial_velocity_fit_s": INITIAL_FIT_S, "metric": "raw RMSE of ZYX roll and pitch vs mocap, "
                     "prediction interpolated onto the mocap samples, dropouts skipped, no time shift",
                     "max_duration_s": max_duration},
        "calibration": {
            "center_of_buoyancy_ros_m": vehicle_center_of_buoyancy().tolist() if variant.cob_xy is None
            else [*variant.cob_xy, float(vehicle_center_of_buoyancy()[2])],
            "target_roll_deg": math.degrees(target.roll), "target_pitch_deg": math.degrees(target.pitch),
            "model_trim_roll_deg": math.degrees(trim[0]), "model_trim_pitch_deg": math.degrees(trim[1]),
            "baselines": [{"name": b["name"], "roll_deg": math.degrees(b["roll"]), "pitch_deg": math.degrees(b["pitch"]),
                           "n_samples": b["n_samples"]} for b in target.baselines],
        },
        "trials": entries,
        "summary": stats,
        "comparison": comparison,
        "targets": targets,
        "excluded": dict(EXCLUDED_TRIALS),
        "failures": [{"name": e["name"], "error": e["error"]} for e in entries if e.get("error")],
        "wall_time_s": time.perf_counter() - wall,
        "workers": workers,
    }
    summary = _nan_to_none(summary)
    if out is not None:
        from urvm.validation.figures import summary_figure

        summary["files"] = {"summary": "summary.json", "report": "report.md", "figure": "summary.png"}
        if any(e.get("roll_deg") is not None for e in entries):
            summary_figure(out / "summary.png", [e for e in entries if e["kind"] != "baseline"])
        (out / "summary.json").write_text(json.dumps(summary, indent=2))
        (out / "report.md").write_text(render_report(summary))
    return summary


# ---------------------------------------------------------------------------------------
# Error budget
# ---------------------------------------------------------------------------------------

def run_error_budget(data=None, trials=None, out_dir=None, *, variants=BUDGET_VARIANTS,
                     progress: Progress | None = None, workers=2, max_duration=None) -> dict:
    """Every trial under each variant (one ingredient changed at a time), no per-trial tuning.

    Writes ``budget.json``, ``budget.md`` and ``budget.png`` into ``out_dir`` when given.

    Returns
    -------
    dict
        ``variants``: per variant its label, per-trial RMSE and mean ± std over all counted
        trials, per kind, and on the trials the original study simulated.
    """
    root = find_dataset(data)
    names = _trial_names(root, trials)
    rows = []
    for variant in variants:
        calibrated = None
        if variant.calibrate:  # protocol step 2 redone for a model whose statics differ
            cal = calibrate_trim(root, variant=variant)
            calibrated = cal.cob_calibrated.tolist()
            variant = replace(variant, cob_xy=(float(cal.cob_calibrated[0]), float(cal.cob_calibrated[1])),
                              calibrate=False)
        relay = None if progress is None else (lambda what, d, t, _v=variant.name: progress(f"{_v}: {what}", d, t))
        entries = _execute(root, names, variant, None, False, False, max_duration, relay, workers)
        _, stats, comparison = _summarize_entries(entries)
        rows.append({"name": variant.name, "label": variant.label, "variant": asdict(variant),
                     "recalibrated_cob_ros_m": calibrated, "summary": stats,
                     "comparison": comparison,
                     "trials": [{"name": e["name"], "roll_deg": e.get("roll_deg"), "pitch_deg": e.get("pitch_deg"),
                                 "error": e.get("error")} for e in entries]})
    budget = _nan_to_none({"schema": BUDGET_SCHEMA, "dataset": str(root), "trials": names, "max_duration_s": max_duration,
                           "variants": rows})
    if out_dir is not None:
        from urvm.validation.figures import budget_figure

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "budget.json").write_text(json.dumps(budget, indent=2))
        (out / "budget.md").write_text(render_budget(budget))
        budget_figure(out / "budget.png", [dict(label=r["name"], **r["summary"]["all"]) for r in rows if r["summary"]["all"]])
    return budget


# ---------------------------------------------------------------------------------------
# Reports
# ---------------------------------------------------------------------------------------

def _fmt(x, nd=2):
    return "–" if x is None else f"{x:.{nd}f}"


def _pm(stats, key):
    if not stats:
        return "–"
    std = stats[f"{key}_std_deg"]
    return f"{stats[f'{key}_mean_deg']:.2f} ± {'–' if std is None or not math.isfinite(std) else f'{std:.2f}'}"


def render_report(summary: dict) -> str:
    """``report.md`` from a summary dict."""
    lines = ["# urvm against the Hinsdale 2023 pool trials", ""]
    cal = summary["calibration"]
    lines += [
        f"Dataset: `{summary['dataset']}`. System: `{summary['system']}`; variant `{summary['variant']['name']}` "
        f"({summary['variant']['label']}).",
        "",
        f"Protocol: docs/validation.md. {summary['protocol']['metric']}. Integration step "
        f"{summary['protocol']['dt_s']} s.",
        "",
        f"Trim: centre of buoyancy (ROS axes) {', '.join(f'{c:.6f}' for c in cal['center_of_buoyancy_ros_m'])} m. "
        f"Model's static trim at the baselines' pose: roll {cal['model_trim_roll_deg']:.3f}°, pitch "
        f"{cal['model_trim_pitch_deg']:.3f}°; baselines' mean mocap: roll {cal['target_roll_deg']:.3f}°, pitch "
        f"{cal['target_pitch_deg']:.3f}°.",
        "",
    ]
    if summary["protocol"].get("max_duration_s"):
        lines += [f"**Windows cut to {summary['protocol']['max_duration_s']} s: not the protocol.**", ""]
    lines += ["## Per trial", "", "| trial | kind | window (s) | samples | roll RMSE (°) | pitch RMSE (°) | "
              "original study roll (°) | original study pitch (°) |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for e in summary["trials"]:
        w = e.get("window")
        st = e.get("study") or {}
        note = f" ({e['excluded']})" if e.get("excluded") else ""
        if e.get("error"):
            lines.append(f"| {e['name']}{note} | {e['kind']} | {'' if not w else f'{w[0]:.2f}–{w[1]:.2f}'} | | "
                         f"FAILED: {e['error']} | | | |")
            continue
        lines.append(f"| {e['name']}{note} | {e['kind']} | {w[0]:.2f}–{w[1]:.2f} | {e.get('n_samples', '')} | "
                     f"{_fmt(e.get('roll_deg'))} | {_fmt(e.get('pitch_deg'))} | {_fmt(st.get('roll_deg'))} | "
                     f"{_fmt(st.get('pitch_deg'))} |")
    s = summary["summary"]
    lines += ["", "## Mean ± std (sample std) over the counted trials", "",
              "| trials | n | roll RMSE (°) | pitch RMSE (°) |", "| --- | --- | --- | --- |"]
    for key in ("all", "fullrange2", "otherhome"):
        st = s.get(key)
        lines.append(f"| {key} | {st['n_trials'] if st else 0} | {_pm(st, 'roll')} | {_pm(st, 'pitch')} |")
    rr = s.get("response_ratio")
    if rr:
        lines += ["", f"Size of the response (attitude change from the first 1 s to the last 2 s of each window, "
                  f"least-squares slope of predicted on measured over {rr['n_trials']} trials): roll "
                  f"{_fmt(rr['roll'])}, pitch {_fmt(rr['pitch'])} (1 = right size); mean |error| of the change "
                  f"{_fmt(rr['roll_mean_abs_error_deg'])}° roll, {_fmt(rr['pitch_mean_abs_error_deg'])}° pitch."]
    c = summary["comparison"]
    if c["trials"]:
        lines += ["", f"## Against the original study ({len(c['trials'])} common otherhome trials, same metric and windows)",
                  "", "| | roll RMSE (°) | pitch RMSE (°) |", "| --- | --- | --- |",
                  f"| urvm | {_pm(c['urvm'], 'roll')} | {_pm(c['urvm'], 'pitch')} |",
                  f"| original study | {_pm(c['original_study'], 'roll')} | {_pm(c['original_study'], 'pitch')} |"]
    t = summary["targets"]
    lines += ["", "## Targets", "",
              f"Mean raw RMSE ≤ {t['roll_deg']}° roll: {'met' if t.get('roll_met') else 'not met'}; "
              f"≤ {t['pitch_deg']}° pitch: {'met' if t.get('pitch_met') else 'not met'}."]
    if "lower_than_study_roll" in t:
        lines.append(f"Lower than the original study on the common trials: roll "
                     f"{'yes' if t['lower_than_study_roll'] else 'no'}, pitch {'yes' if t['lower_than_study_pitch'] else 'no'}.")
    lines += ["", "## Excluded trials", "", "| trial | reason |", "| --- | --- |"]
    lines += [f"| {k} | {v} |" for k, v in summary["excluded"].items()]
    if summary["failures"]:
        lines += ["", "## Failures", ""] + [f"- {f['name']}: {f['error']}" for f in summary["failures"]]
    figs = [e for e in summary["trials"] if e.get("figure")]
    if figs:
        lines += ["", "## Figures", "", "- [summary.png](summary.png)"] + [f"- [{e['name']}]({e['figure']})" for e in figs]
    lines.append("")
    return "\n".join(lines)


def render_budget(budget: dict) -> str:
    """``budget.md`` from :func:`run_error_budget`'s dict."""
    lines = ["# Error budget (urvm vs the Hinsdale 2023 trials)", "",
             f"{len(budget['trials'])} trials; one ingredient changed at a time; raw RMSE, mean ± std (°).", "",
             "| variant | what changes | roll, all | pitch, all | roll, fullrange2 | pitch, fullrange2 | roll, otherhome | "
             "pitch, otherhome | response ratio roll / pitch | failures |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in budget["variants"]:
        s = r["summary"]
        rr = s.get("response_ratio") or {}
        fails = sum(1 for t in r["trials"] if t.get("error"))
        lines.append(f"| {r['name']} | {r['label']} | {_pm(s['all'], 'roll')} | {_pm(s['all'], 'pitch')} | "
                     f"{_pm(s['fullrange2'], 'roll')} | {_pm(s['fullrange2'], 'pitch')} | {_pm(s['otherhome'], 'roll')} | "
                     f"{_pm(s['otherhome'], 'pitch')} | {_fmt(rr.get('roll'))} / {_fmt(rr.get('pitch'))} | {fails} |")
    lines.append("")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------
# Command line (docs/validation.md); `urvm validate hinsdale` calls run_validation
# ---------------------------------------------------------------------------------------

def _print_progress(what, done, total):
    print(f"  [{int(done)}/{int(total)}] {what}", flush=True)


def _main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m urvm.validation.hinsdale_validate",
                                 description="urvm against the Hinsdale 2023 pool trials (docs/validation.md)")
    sub = ap.add_subparsers(dest="command", required=True)
    for name, text in (("run", "the protocol: predict and score every usable trial"),
                       ("calibrate", "print the calibrated centre of buoyancy (written in bluerov2_hinsdale.urdf)"),
                       ("budget", "the error budget: every trial under each variant")):
        sp = sub.add_parser(name, help=text)
        sp.add_argument("--data", metavar="DIR", default=None, help="dataset folder")
        if name != "calibrate":
            sp.add_argument("--trial", nargs="+", action="extend", metavar="NAME", default=None,
                            help="trials (repeatable; default: every usable one)")
            sp.add_argument("--out", metavar="DIR", default=None, help="output folder")
            sp.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
        sp.add_argument("--json", action="store_true", help="print the result as JSON")
    sub.choices["run"].add_argument("--replay", action="store_true", help="also write meshcat replays")
    sub.choices["calibrate"].add_argument("--from-readme", action="store_true",
                                          help="start from the README's centre of buoyancy instead of the URDF's")
    args = ap.parse_args(argv)
    try:
        if args.command == "calibrate":
            cal = calibrate_trim(args.data, start_cob_xy=README_COB[:2] if args.from_readme else None)
            doc = {"target_roll_deg": math.degrees(cal.target.roll), "target_pitch_deg": math.degrees(cal.target.pitch),
                   "baselines": [{"name": b["name"], "roll_deg": math.degrees(b["roll"]),
                                  "pitch_deg": math.degrees(b["pitch"])} for b in cal.target.baselines],
                   "q_arm_rad": cal.target.q_arm.tolist(), "cob_start_ros_m": cal.cob_start.tolist(),
                   "cob_calibrated_ros_m": cal.cob_calibrated.tolist(),
                   "trim_start_deg": np.degrees(cal.trim_start).tolist(),
                   "trim_calibrated_deg": np.degrees(cal.trim_calibrated).tolist()}
            if args.json:
                print(json.dumps(doc, indent=2))
            else:
                for b in doc["baselines"]:
                    print(f"{b['name']}: mocap roll {b['roll_deg']:.3f} deg, pitch {b['pitch_deg']:.3f} deg")
                print(f"target (mean of the three): roll {doc['target_roll_deg']:.4f} deg, pitch {doc['target_pitch_deg']:.4f} deg")
                print(f"baselines' arm pose (base, shoulder, elbow, wrist): {np.round(cal.target.q_arm, 4).tolist()} rad")
                print(f"start: CoB {np.round(cal.cob_start, 6).tolist()} m -> trim roll {doc['trim_start_deg'][0]:.4f}, "
                      f"pitch {doc['trim_start_deg'][1]:.4f} deg")
                x, y, z = cal.cob_calibrated
                print(f"calibrated: CoB {x:.6f} {y:.6f} {z:g} m (ROS axes) -> trim roll {doc['trim_calibrated_deg'][0]:.4f}, "
                      f"pitch {doc['trim_calibrated_deg'][1]:.4f} deg")
                print(f'URDF: <center_of_buoyancy>{x:.6f} {y:.6f} {z:g}</center_of_buoyancy>')
            return
        progress = None if args.json else _print_progress
        if args.command == "run":
            summary = run_validation(args.data, args.trial, args.out, progress=progress, replay=args.replay,
                                     workers=args.workers)
            print(json.dumps(summary, indent=2) if args.json else render_report(summary))
        else:
            budget = run_error_budget(args.data, args.trial, args.out, progress=progress, workers=args.workers)
            print(json.dumps(budget, indent=2) if args.json else render_budget(budget))
    except UrvmError as exc:
        raise SystemExit(f"error: {exc}") from None


if __name__ == "__main__":
    _main()
