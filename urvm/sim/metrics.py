"""Metrics of a run: pure functions of a :class:`~urvm.sim.result.Result`.

What the paper measures (section 4, Fig. 4-10) and how urvm computes it:

* **Pose error** ``e = eta - eta_ref`` with ``eta = [x y z phi theta psi]`` (NED m, ZYX Euler
  rad) and ``eta_ref`` the station (``Result.meta["reference"]``, zero when absent, as in the
  paper). Angle differences are wrapped to ``[-pi, pi)``.
* **Position error norm** ``||e[:3]||`` (m) and **orientation error norm** ``||e[3:]||``
  (rad): the Euclidean norm of the Euler-angle error, as the paper's Fig. 10 plots it ("the
  Euclidean norm of position and orientation error"). It is not the rotation angle of the
  error rotation; for the small errors of station keeping the two agree to second order.
* **Area** ``∫ ||e|| dt`` by the trapezoidal rule on the recorded samples (the "area underneath
  each curve in Figure 10"), m·s and rad·s.
* **Improvement** of controller A over controller B, as in section 4.4:
  ``100 (1 - area_A / area_B)`` percent (positive: A has the smaller area).
* **RMS** of a signal ``y(t)`` over the run: ``sqrt(∫ y² dt / T)`` (trapezoidal, time-weighted,
  so it does not depend on the recording rate); **peak**: ``max |y|``; **final**: the last
  sample.
* Wrenches (the commanded compensation of Fig. 5, the junction wrench of Fig. 4) are
  summarised force and moment apart: the RMS and peak of ``||F||`` (N) and ``||M||`` (N·m),
  and the peak ``|.|`` of each axis. The commanded wrench is in ``B`` about the body origin;
  a junction wrench is what the arm exerts on the vehicle, in ``B``, about the mount point.

Examples
--------
>>> import numpy as np
>>> trapezoid(np.array([0.0, 1.0, 1.0]), np.array([0.0, 1.0, 2.0]))
1.5
>>> improvement(0.65, 1.0)
35.0
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "trapezoid",
    "signal_stats",
    "wrench_stats",
    "reference_eta",
    "pose_error",
    "position_error_norm",
    "orientation_error_norm",
    "run_metrics",
    "improvement",
    "ranking",
    "compare_runs",
]


def trapezoid(y, t) -> float:
    """``∫ y dt`` by the trapezoidal rule (0 for fewer than two samples)."""
    y = np.asarray(y, dtype=float)
    t = np.asarray(t, dtype=float)
    if len(t) < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _rms(y, t) -> float:
    y = np.asarray(y, dtype=float)
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    if span <= 0:
        return float(abs(y[-1])) if len(y) else 0.0
    return math.sqrt(trapezoid(y * y, t) / span)


def signal_stats(y, t, unit: str) -> dict:
    """Area (``∫ y dt``), RMS, peak ``max |y|`` and final value of a scalar signal.

    Keys carry the unit: ``area_<unit>_s``, ``rms_<unit>``, ``peak_<unit>``, ``final_<unit>``,
    and ``t_peak_s``, the time of the peak.
    """
    y = np.asarray(y, dtype=float)
    t = np.asarray(t, dtype=float)
    i = int(np.argmax(np.abs(y)))
    return {
        f"area_{unit}_s": trapezoid(y, t),
        f"rms_{unit}": _rms(y, t),
        f"peak_{unit}": float(abs(y[i])),
        f"final_{unit}": float(y[-1]),
        "t_peak_s": float(t[i]),
    }


def wrench_stats(wrench, t) -> dict:
    """Summary of a wrench history ``(N, 6)`` (linear first), force and moment apart.

    ``{"force": {"rms_N", "peak_N", "peak_axis_N", "mean_axis_N", "final_axis_N"},
    "moment": {"rms_Nm", "peak_Nm", "peak_axis_Nm", "mean_axis_Nm", "final_axis_Nm"}}`` where
    ``rms``/``peak`` are of the vector norm and the ``axis`` entries are three values (x y z).
    ``mean`` is the time average ``∫ w dt / T``.
    """
    W = np.asarray(wrench, dtype=float)
    t = np.asarray(t, dtype=float)
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    out = {}
    for part, sl, unit in (("force", slice(0, 3), "N"), ("moment", slice(3, 6), "Nm")):
        w = W[:, sl]
        norm = np.linalg.norm(w, axis=1)
        mean = [trapezoid(w[:, k], t) / span if span > 0 else float(w[-1, k]) for k in range(3)]
        out[part] = {
            f"rms_{unit}": _rms(norm, t),
            f"peak_{unit}": float(np.max(norm)) if len(norm) else 0.0,
            f"peak_axis_{unit}": [float(x) for x in np.max(np.abs(w), axis=0)],
            f"mean_axis_{unit}": [float(x) for x in mean],
            f"final_axis_{unit}": [float(x) for x in w[-1]],
        }
    return out


# ------------------------------------------------------------------------------ pose errors
def reference_eta(result) -> np.ndarray:
    """The station ``eta_ref`` (N, 6) at each sample (m, rad).

    Read from ``result.meta["reference"]`` = ``{"initial": eta0, "waypoints": [[t, eta], ...]}``
    (piecewise constant: from ``t`` on, ``eta``); without it the station is the origin, as in
    the paper's section 4.
    """
    t = np.asarray(result.t, dtype=float)
    ref = (getattr(result, "meta", None) or {}).get("reference") or {}
    out = np.tile(np.asarray(ref.get("initial", np.zeros(6)), dtype=float), (len(t), 1))
    for t_w, eta in ref.get("waypoints", []):
        out[t >= float(t_w) - 1e-12] = np.asarray(eta, dtype=float)
    return out


def pose_error(result) -> np.ndarray:
    """``eta - eta_ref`` (N, 6): NED position error (m) and Euler-angle error wrapped to [-pi, pi) (rad)."""
    e = np.asarray(result.eta, dtype=float) - reference_eta(result)
    e[:, 3:] = (e[:, 3:] + np.pi) % (2 * np.pi) - np.pi
    return e


def position_error_norm(result) -> np.ndarray:
    """``||p - p_ref||`` (N,), m: the upper curve of the paper's Fig. 10."""
    return np.linalg.norm(pose_error(result)[:, :3], axis=1)


def orientation_error_norm(result) -> np.ndarray:
    """``||[phi theta psi] - ref||`` (N,), rad: the lower curve of Fig. 10 (Euler-angle norm)."""
    return np.linalg.norm(pose_error(result)[:, 3:], axis=1)


def _arm_names(result, n_arms: int) -> list[str]:
    arms = ((getattr(result, "meta", None) or {}).get("system") or {}).get("arms") or []
    names = [a.get("name") if isinstance(a, dict) else None for a in arms]
    if len(names) != n_arms or not all(names):
        names = [f"arm{i}" for i in range(n_arms)]
    return names


def run_metrics(result) -> dict:
    """All metrics of one run, as plain JSON-ready data (schema in docs/results.md).

    Keys: ``duration_s``, ``samples``, ``position_error`` and ``orientation_error``
    (:func:`signal_stats` of the norms, m and rad), ``position_axis_peak_m`` and
    ``orientation_axis_peak_rad`` (peak ``|e|`` per axis), ``command`` (the commanded
    compensation, :func:`wrench_stats`), ``applied`` (the actuators' wrench), ``junction``
    (arm name -> :func:`wrench_stats` of its junction wrench).
    """
    t = np.asarray(result.t, dtype=float)
    e = pose_error(result)
    n_arms = result.junction_wrenches.shape[1] if np.ndim(result.junction_wrenches) == 3 else 0
    return {
        "duration_s": float(t[-1] - t[0]) if len(t) else 0.0,
        "samples": int(len(t)),
        "position_error": signal_stats(np.linalg.norm(e[:, :3], axis=1), t, "m"),
        "orientation_error": signal_stats(np.linalg.norm(e[:, 3:], axis=1), t, "rad"),
        "position_axis_peak_m": [float(x) for x in np.max(np.abs(e[:, :3]), axis=0)],
        "orientation_axis_peak_rad": [float(x) for x in np.max(np.abs(e[:, 3:]), axis=0)],
        "command": wrench_stats(result.wrench_cmd, t),
        "applied": wrench_stats(result.wrench_body, t),
        "junction": {
            name: wrench_stats(result.junction_wrenches[:, i, :], t) for i, name in enumerate(_arm_names(result, n_arms))
        },
    }


# ------------------------------------------------------------------------------ comparisons
def improvement(area_a: float, area_b: float) -> float | None:
    """Improvement of A over B in percent, section 4.4: ``100 (1 - area_A / area_B)``.

    ``None`` when ``area_B`` is zero or not finite (no basis for a ratio).
    """
    if not (math.isfinite(area_a) and math.isfinite(area_b)) or area_b == 0:
        return None
    return 100.0 * (1.0 - area_a / area_b)


def _area(metrics: dict, which: str) -> float:
    unit = "m" if which == "position" else "rad"
    return float(metrics[f"{which}_error"][f"area_{unit}_s"])


def ranking(metrics_by_run: dict[str, dict], which: str = "position", *, exclude=("none",)) -> list[str]:
    """Run names from the smallest to the largest error area (``which``: position or orientation)."""
    names = [n for n in metrics_by_run if n not in exclude]
    return sorted(names, key=lambda n: (_area(metrics_by_run[n], which), n))


def compare_runs(metrics_by_run: dict[str, dict], reference: str) -> dict:
    """Improvements and rankings computed from the runs' metrics (nothing is written in).

    Returns
    -------
    dict
        ``reference``: the run compared; ``improvements``: other run -> ``{"position_pct",
        "orientation_pct"}`` of ``reference`` over it (section 4.4's 35 / 47 / 49 / 49 % are
        the values for ``smc`` and ``hinf``); ``improvements_with_feedforward``: the same for
        ``reference+ff`` over the other ``+ff`` runs; ``feedforward``: base run -> improvement of
        ``base+ff`` over ``base``; ``ranking``: ``{"position": [...], "orientation": [...]}``
        (controlled runs, best first); ``best``: the first of each ranking.
    """
    out = {"reference": reference if reference in metrics_by_run else None, "improvements": {},
           "improvements_with_feedforward": {}, "feedforward": {}}
    if reference in metrics_by_run:
        ref = metrics_by_run[reference]
        for name, m in metrics_by_run.items():
            if name == reference:
                continue
            out["improvements"][name] = {
                f"{w}_pct": improvement(_area(ref, w), _area(m, w)) for w in ("position", "orientation")
            }
    ref_ff = reference + "+ff"
    if ref_ff in metrics_by_run:
        ref = metrics_by_run[ref_ff]
        for name, m in metrics_by_run.items():
            if name != ref_ff and name.endswith("+ff"):
                out["improvements_with_feedforward"][name] = {
                    f"{w}_pct": improvement(_area(ref, w), _area(m, w)) for w in ("position", "orientation")
                }
    for name, m in metrics_by_run.items():
        if name.endswith("+ff") and name[:-3] in metrics_by_run:
            base = metrics_by_run[name[:-3]]
            out["feedforward"][name[:-3]] = {
                f"{w}_pct": improvement(_area(m, w), _area(base, w)) for w in ("position", "orientation")
            }
    out["ranking"] = {w: ranking(metrics_by_run, w) for w in ("position", "orientation")}
    out["best"] = {w: (r[0] if r else None) for w, r in out["ranking"].items()}
    return out
