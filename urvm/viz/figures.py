"""Matplotlib figures of runs, one per figure of the paper's section 4 (Fig. 4-7, 9, 10).

Figures are drawn on :class:`matplotlib.figure.Figure` objects with the Agg canvas, never
through ``pyplot``: no display, no global state, safe in worker processes. Axes are labelled
with units; angles are shown in degrees (a user-facing edge), everything else in SI.

===========  ================================================  =========================
function     what                                               the paper's
===========  ================================================  =========================
fig4         junction force and moment of each arm on the ROV   Fig. 4 (SMC run)
fig5         commanded compensation wrench at the body origin   Fig. 5 (SMC run)
fig6         x, y, z of the vehicle with control off and on     Fig. 6 (none / SMC)
fig_errors   position and orientation errors of one run         Fig. 7 (H∞), Fig. 9 (SMC+H∞)
fig10        norms of position and orientation error, per run   Fig. 10
===========  ================================================  =========================
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from urvm.sim.metrics import orientation_error_norm, pose_error, position_error_norm

__all__ = ["fig4", "fig5", "fig6", "fig_errors", "fig10", "write_figures", "FIGURE_FILES"]

#: File name of each figure in a reproduction folder.
FIGURE_FILES = {
    "fig4": "fig4_junction_wrench.png",
    "fig5": "fig5_compensation.png",
    "fig6": "fig6_positions_off_on.png",
    "fig7": "fig7_hinf_errors.png",
    "fig9": "fig9_combined_errors.png",
    "fig10": "fig10_error_norms.png",
}

_AXES = ("x", "y", "z")
_COLORS = ("tab:blue", "tab:orange", "tab:green")
_RUN_STYLE = {"smc": "tab:blue", "hinf": "tab:orange", "smc+hinf": "tab:green", "none": "tab:gray"}
_DPI = 110


def _figure(rows: int, title: str, height: float = 3.0) -> tuple[Figure, list]:
    fig = Figure(figsize=(8.0, height * rows), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(rows, 1, i + 1) for i in range(rows)]
    fig.suptitle(title)
    return fig, axes


def _save(fig: Figure, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def _three(ax, t, y, labels, ylabel, title=None):
    for k in range(3):
        ax.plot(t, y[:, k], color=_COLORS[k], label=labels[k], lw=1.2)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)


def _label(result) -> str:
    return str(result.meta.get("run") or result.meta.get("controller") or "run")


def fig4(result, path, *, arm: int = 0) -> Path:
    """Junction wrench of arm ``arm`` on the vehicle: force (N) and moment (N·m), B axes, about the mount."""
    W = np.asarray(result.junction_wrenches)[:, arm, :]
    fig, (a1, a2) = _figure(2, f"Junction wrench of the arm on the vehicle (run {_label(result)}) — cf. paper Fig. 4")
    _three(a1, result.t, W[:, :3], ("$F_x$", "$F_y$", "$F_z$"), "force [N]", "force, body axes")
    _three(a2, result.t, W[:, 3:], ("$M_x$", "$M_y$", "$M_z$"), "moment [N·m]", "moment about the mount point, body axes")
    return _save(fig, path)


def fig5(result, path) -> Path:
    """Commanded compensation wrench at the body origin (centre of mass): force (N), moment (N·m)."""
    W = np.asarray(result.wrench_cmd)
    fig, (a1, a2) = _figure(2, f"Commanded compensation wrench (run {_label(result)}) — cf. paper Fig. 5")
    _three(a1, result.t, W[:, :3], ("X", "Y", "Z"), "force [N]", "force at the centre of mass, body axes")
    _three(a2, result.t, W[:, 3:], ("K", "M", "N"), "moment [N·m]", "moment about the centre of mass, body axes")
    return _save(fig, path)


def fig6(result_off, result_on, path) -> Path:
    """Vehicle position x, y, z (NED, m) with control off (above) and on (below)."""
    fig, (a1, a2) = _figure(2, "Vehicle position, control off and on — cf. paper Fig. 6")
    _three(a1, result_off.t, result_off.position, _AXES, "position [m]", f"control off (run {_label(result_off)})")
    _three(a2, result_on.t, result_on.position, _AXES, "position [m]", f"control on (run {_label(result_on)})")
    return _save(fig, path)


def fig_errors(result, path, *, title: str) -> Path:
    """Position error (m) and orientation error (deg, ZYX Euler angles) of one run."""
    e = pose_error(result)
    fig, (a1, a2) = _figure(2, title)
    _three(a1, result.t, e[:, :3], ("x", "y", "z"), "position error [m]", "position error (NED)")
    _three(a2, result.t, np.degrees(e[:, 3:]), ("roll φ", "pitch θ", "yaw ψ"), "orientation error [deg]",
           "orientation error (ZYX Euler angles)")
    return _save(fig, path)


def fig10(results: dict, path) -> Path:
    """Norms of the position error (m) and of the Euler-angle error (deg), one line per run."""
    fig, (a1, a2) = _figure(2, "Euclidean norm of position and orientation error — cf. paper Fig. 10")
    for name, r in results.items():
        base = name[:-3] if name.endswith("+ff") else name
        style = dict(color=_RUN_STYLE.get(base), lw=1.4 if base == name else 1.0, ls="-" if base == name else "--")
        a1.plot(r.t, position_error_norm(r), label=name, **style)
        a2.plot(r.t, np.degrees(orientation_error_norm(r)), label=name, **style)
    for ax, ylabel in ((a1, "‖position error‖ [m]"), (a2, "‖orientation error‖ [deg]")):
        ax.set_xlabel("time t [s]")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    return _save(fig, path)


def write_figures(results: dict, out_dir, *, only=None) -> dict[str, str]:
    """Draw every figure the runs allow into ``out_dir``; returns figure key -> file name.

    ``only``: a collection of figure keys (``fig4`` ... ``fig10``) to draw, default all.

    Runs used: Fig. 4 and 5 from ``smc`` (else the first controlled run), Fig. 6 from
    ``none`` and ``smc``, Fig. 7 from ``hinf``, Fig. 9 from ``smc+hinf``, Fig. 10 from every
    controlled run (``+ff`` runs dashed). A figure whose runs are missing is left out.
    """
    out_dir = Path(out_dir)
    written = {}
    want = set(FIGURE_FILES) if only is None else set(only)
    controlled = {k: r for k, r in results.items() if k != "none"}
    main = results.get("smc") or next(iter(controlled.values()), None)
    if main is not None:
        if "fig4" in want and np.ndim(main.junction_wrenches) == 3 and main.junction_wrenches.shape[1] > 0:
            fig4(main, out_dir / FIGURE_FILES["fig4"])
            written["fig4"] = FIGURE_FILES["fig4"]
        if "fig5" in want:
            fig5(main, out_dir / FIGURE_FILES["fig5"])
            written["fig5"] = FIGURE_FILES["fig5"]
    if "fig6" in want and "none" in results and main is not None:
        fig6(results["none"], main, out_dir / FIGURE_FILES["fig6"])
        written["fig6"] = FIGURE_FILES["fig6"]
    if "fig7" in want and "hinf" in results:
        fig_errors(results["hinf"], out_dir / FIGURE_FILES["fig7"], title="Pose error, H∞ controller — cf. paper Fig. 7")
        written["fig7"] = FIGURE_FILES["fig7"]
    if "fig9" in want and "smc+hinf" in results:
        fig_errors(results["smc+hinf"], out_dir / FIGURE_FILES["fig9"],
                   title="Pose error, combined SMC + H∞ controller — cf. paper Fig. 9")
        written["fig9"] = FIGURE_FILES["fig9"]
    if "fig10" in want and controlled:
        fig10(controlled, out_dir / FIGURE_FILES["fig10"])
        written["fig10"] = FIGURE_FILES["fig10"]
    return written
