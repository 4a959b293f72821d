"""Metrics against hand-computed cases: synthetic Results with known error curves.

Every expected number is a closed form worked out in the comment next to it.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from urvm.sim.metrics import (
    compare_runs,
    improvement,
    orientation_error_norm,
    pose_error,
    position_error_norm,
    ranking,
    run_metrics,
    signal_stats,
    trapezoid,
    wrench_stats,
)
from urvm.sim.result import Result


def synthetic_result(t, position, euler, *, wrench_cmd=None, junction=None, meta=None) -> Result:
    """A Result with the given pose history (one arm, three joints, zero velocities)."""
    n = len(t)
    q = np.zeros((n, 10))
    q[:, :3] = position
    for i, (r, p, y) in enumerate(euler):
        q[i, 3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(r, p, y)).coeffs()
    wrench_cmd = np.zeros((n, 6)) if wrench_cmd is None else wrench_cmd
    junction = np.zeros((n, 1, 6)) if junction is None else junction
    return Result(t=np.asarray(t, float), q=q, v=np.zeros((n, 9)), tau_joint=np.zeros((n, 3)), wrench_cmd=wrench_cmd,
                  wrench_body=wrench_cmd.copy(), actuator_state=wrench_cmd.copy(), junction_wrenches=junction,
                  meta=meta or {"system": {"name": "paper", "arms": [{"name": "arm"}]}})


T = np.linspace(0.0, 10.0, 1001)  # s, h = 0.01


def ramp_result(scale=1.0):
    """Position error (0.1 t, 0, 0) m and a constant yaw error of 0.2 rad, both times ``scale``."""
    pos = np.zeros((len(T), 3))
    pos[:, 0] = scale * 0.1 * T
    eul = np.zeros((len(T), 3))
    eul[:, 2] = scale * 0.2
    return synthetic_result(T, pos, eul)


def test_trapezoid_closed_forms():
    # ∫0^2 of the piecewise-linear (0,0)-(1,1)-(2,1) = 0.5 + 1 = 1.5 (trapezoid is exact on it)
    assert trapezoid([0.0, 1.0, 1.0], [0.0, 1.0, 2.0]) == pytest.approx(1.5, abs=1e-15)
    assert trapezoid([3.0], [0.0]) == 0.0


def test_error_norms_and_areas_of_a_ramp():
    r = ramp_result()
    m = run_metrics(r)
    # ||e_p|| = 0.1 t: area = 0.1 * 10^2 / 2 = 5 m·s (exact for a linear curve), peak = final = 1 m at t = 10 s
    assert m["position_error"]["area_m_s"] == pytest.approx(5.0, rel=1e-12)
    assert m["position_error"]["peak_m"] == pytest.approx(1.0, rel=1e-12)
    assert m["position_error"]["final_m"] == pytest.approx(1.0, rel=1e-12)
    assert m["position_error"]["t_peak_s"] == pytest.approx(10.0)
    # RMS = sqrt(∫ 0.01 t^2 dt / 10) = sqrt(1/3); the trapezoid over-estimates ∫ t^2 by (b-a) h^2 f''/12
    # = 10 * 1e-4 * 2 / 12, i.e. a relative 5e-6 on the mean square
    assert m["position_error"]["rms_m"] == pytest.approx(math.sqrt(1.0 / 3.0), rel=1e-5)
    # ||e_o|| = 0.2 rad for all t: area 2 rad·s, rms = peak = final = 0.2 rad
    assert m["orientation_error"]["area_rad_s"] == pytest.approx(2.0, rel=1e-9)
    assert m["orientation_error"]["rms_rad"] == pytest.approx(0.2, rel=1e-9)
    assert m["orientation_axis_peak_rad"] == pytest.approx([0.0, 0.0, 0.2], abs=1e-12)
    assert m["position_axis_peak_m"] == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)
    assert m["duration_s"] == 10.0 and m["samples"] == 1001


def test_orientation_error_is_the_norm_of_the_euler_angle_error():
    # roll 0.03, pitch -0.04, yaw 0 -> ||.|| = 0.05 rad (a 3-4-5 triangle), as Fig. 10 plots it
    eul = np.tile([0.03, -0.04, 0.0], (len(T), 1))
    r = synthetic_result(T, np.zeros((len(T), 3)), eul)
    assert orientation_error_norm(r) == pytest.approx(np.full(len(T), 0.05), rel=1e-12)
    assert position_error_norm(r) == pytest.approx(np.zeros(len(T)), abs=1e-15)


def test_angle_error_wraps_across_pi():
    # yaw pi - 0.01 against a station at yaw -pi + 0.01: the error is -0.02 rad, not 2 pi - 0.02
    eul = np.tile([0.0, 0.0, math.pi - 0.01], (3, 1))
    meta = {"reference": {"initial": [0, 0, 0, 0, 0, -math.pi + 0.01], "waypoints": []}}
    r = synthetic_result(np.array([0.0, 1.0, 2.0]), np.zeros((3, 3)), eul, meta=meta)
    assert pose_error(r)[:, 5] == pytest.approx([-0.02] * 3, abs=1e-9)


def test_reference_schedule_from_meta():
    # station (0,0,0) until t = 5 s, then (1, 0, 0); the vehicle sits at x = 1 throughout:
    # ||e_p|| = 1 m on [0, 5) and 0 from 5 s on; with samples every 0.01 s the trapezoid gives
    # area = 5 - 0.01/2 (half a step where the curve drops) = 4.995 m·s
    pos = np.zeros((len(T), 3))
    pos[:, 0] = 1.0
    meta = {"reference": {"initial": [0.0] * 6, "waypoints": [[5.0, [1.0, 0, 0, 0, 0, 0]]]}}
    r = synthetic_result(T, pos, np.zeros((len(T), 3)), meta=meta)
    assert run_metrics(r)["position_error"]["area_m_s"] == pytest.approx(4.995, rel=1e-12)


def test_wrench_summary_force_and_moment_apart():
    # force (3, 4, 0) N constant: ||F|| = 5 N; moment (0, 0, 2 sin(2 pi t / 2)) N·m over 5 full periods:
    # RMS = 2/sqrt(2), peak 2, mean 0 (trapezoid on whole periods of a sine is exact to rounding)
    W = np.zeros((len(T), 6))
    W[:, 0], W[:, 1] = 3.0, 4.0
    W[:, 5] = 2.0 * np.sin(math.pi * T)
    s = wrench_stats(W, T)
    assert s["force"]["rms_N"] == pytest.approx(5.0, rel=1e-12)
    assert s["force"]["peak_N"] == pytest.approx(5.0, rel=1e-12)
    assert s["force"]["mean_axis_N"] == pytest.approx([3.0, 4.0, 0.0], rel=1e-12)
    assert s["moment"]["rms_Nm"] == pytest.approx(math.sqrt(2.0), rel=1e-9)
    assert s["moment"]["peak_Nm"] == pytest.approx(2.0, rel=1e-6)
    assert s["moment"]["mean_axis_Nm"] == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)
    assert s["moment"]["final_axis_Nm"] == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)


def test_run_metrics_summarise_command_and_junction():
    W = np.zeros((len(T), 6))
    W[:, 2] = -100.0  # N, constant heave command
    J = np.zeros((len(T), 1, 6))
    J[:, 0, 3] = 40.0  # N·m, constant junction roll moment
    r = synthetic_result(T, np.zeros((len(T), 3)), np.zeros((len(T), 3)), wrench_cmd=W, junction=J)
    m = run_metrics(r)
    assert m["command"]["force"]["rms_N"] == pytest.approx(100.0)
    assert m["command"]["moment"]["peak_Nm"] == 0.0
    assert list(m["junction"]) == ["arm"]
    assert m["junction"]["arm"]["moment"]["peak_axis_Nm"] == pytest.approx([40.0, 0.0, 0.0])


def test_improvement_as_in_section_4_4():
    # 100 (1 - area_combined / area_other): 0.65 -> 35 %, 0.51 -> 49 %
    assert improvement(0.65, 1.0) == pytest.approx(35.0)
    assert improvement(0.51, 1.0) == pytest.approx(49.0)
    assert improvement(2.0, 1.0) == pytest.approx(-100.0)
    assert improvement(1.0, 0.0) is None


def test_compare_runs_computes_improvements_and_ranking_from_runs():
    # the combined run's error curves are 0.65 x SMC's in position; scaling a curve scales its area,
    # so the position improvement is 35 % against SMC and 49 % against H-inf (0.65 / 1.2745... = 0.51)
    smc = run_metrics(ramp_result(1.0))
    comb = run_metrics(ramp_result(0.65))
    hinf = run_metrics(ramp_result(0.65 / 0.51))
    metrics = {"none": run_metrics(ramp_result(10.0)), "smc": smc, "hinf": hinf, "smc+hinf": comb,
               "smc+ff": run_metrics(ramp_result(0.8)), "smc+hinf+ff": run_metrics(ramp_result(0.4))}
    c = compare_runs(metrics, "smc+hinf")
    assert c["improvements"]["smc"]["position_pct"] == pytest.approx(35.0, rel=1e-9)
    assert c["improvements"]["smc"]["orientation_pct"] == pytest.approx(35.0, rel=1e-9)
    assert c["improvements"]["hinf"]["position_pct"] == pytest.approx(49.0, rel=1e-9)
    assert c["feedforward"]["smc"]["position_pct"] == pytest.approx(20.0, rel=1e-9)  # 1 - 0.8
    assert c["improvements_with_feedforward"] == {"smc+ff": {"position_pct": pytest.approx(50.0),
                                                             "orientation_pct": pytest.approx(50.0)}}  # 1 - 0.4/0.8
    assert c["ranking"]["position"] == ["smc+hinf+ff", "smc+hinf", "smc+ff", "smc", "hinf"]  # "none" is not ranked
    assert c["best"] == {"position": "smc+hinf+ff", "orientation": "smc+hinf+ff"}
    assert ranking(metrics, "orientation", exclude=()) [-1] == "none"


def test_signal_stats_keys_carry_units():
    s = signal_stats(np.array([0.0, -2.0, 1.0]), np.array([0.0, 1.0, 2.0]), "m")
    assert s == {"area_m_s": -1.5, "rms_m": pytest.approx(math.sqrt((2.0 + 2.5) / 2.0)), "peak_m": 2.0, "final_m": 1.0,
                 "t_peak_s": 1.0}
