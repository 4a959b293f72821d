"""Properties of urvm.sim.metrics that mutation testing found unpinned (docs/develop.md,
"Mutation testing"): a time axis that does not start at 0, one sample, a waypoint exactly on a
sample. Every expected value is a closed form given next to it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from urvm.sim.metrics import reference_eta, run_metrics, signal_stats, wrench_stats
from tests.test_metrics import synthetic_result


def test_rms_and_mean_do_not_depend_on_the_time_origin():
    # RMS over [t0, t1] of y = sin(t) on a whole period is 1/sqrt(2) whatever t0 (closed form:
    # (1/T) ∫ sin² = 1/2); the trapezoid rule on 20001 samples is within 1e-8 of it. Shifting the
    # time axis by 5 s changes nothing; the duration is t1 - t0 = 2 pi.
    t = np.linspace(5.0, 5.0 + 2 * np.pi, 20001)
    s = signal_stats(np.sin(t - 5.0), t, "m")
    assert s["rms_m"] == pytest.approx(1 / math.sqrt(2), abs=1e-8)
    assert s["area_m_s"] == pytest.approx(0.0, abs=1e-8)
    # a constant wrench (3, -4, 0) N: its mean is itself and the RMS of its norm is 5 N
    W = np.zeros((len(t), 6))
    W[:, 0], W[:, 1] = 3.0, -4.0
    w = wrench_stats(W, t)
    assert w["force"]["mean_axis_N"] == pytest.approx([3.0, -4.0, 0.0], rel=1e-12)
    assert w["force"]["rms_N"] == pytest.approx(5.0, rel=1e-12)
    r = synthetic_result(t, np.zeros((len(t), 3)), np.zeros((len(t), 3)), wrench_cmd=W)
    assert run_metrics(r)["duration_s"] == pytest.approx(2 * np.pi, rel=1e-12)
    # a span shorter than a second: the mean of a ramp 0 -> 2 N over [0, 0.25] s is 1 N
    t_short = np.linspace(0.0, 0.25, 11)
    W_short = np.zeros((11, 6))
    W_short[:, 2] = 8.0 * t_short
    w_short = wrench_stats(W_short, t_short)["force"]
    assert w_short["mean_axis_N"] == pytest.approx([0.0, 0.0, 1.0], rel=1e-12)
    assert w_short["final_axis_N"] == pytest.approx([0.0, 0.0, 2.0], rel=1e-12)  # the last sample, 8 x 0.25


def test_one_sample_has_its_own_value_as_rms_mean_and_final():
    # one sample: no time span; the RMS and the mean are the sample's value itself (|y| and w)
    s = signal_stats(np.array([-0.3]), np.array([2.0]), "m")
    assert s == {"area_m_s": 0.0, "rms_m": pytest.approx(0.3), "peak_m": pytest.approx(0.3), "final_m": -0.3,
                 "t_peak_s": 2.0}
    w = wrench_stats(np.array([[1.0, -2.0, 2.0, 0.0, 0.0, -7.0]]), np.array([0.0]))
    assert w["force"]["mean_axis_N"] == [1.0, -2.0, 2.0]
    assert w["force"]["rms_N"] == pytest.approx(3.0)  # |(1, -2, 2)| = 3
    assert w["moment"]["rms_Nm"] == pytest.approx(7.0)


def test_a_waypoint_holds_from_its_own_sample_on():
    # the schedule is piecewise constant "from t on" (reference_eta's docstring): the sample at
    # exactly t = 1 s already has the new station, the one before it the initial station
    t = np.array([0.0, 0.5, 1.0, 1.5])
    eta1 = [1.0, 2.0, 3.0, 0.0, 0.0, 0.5]
    r = synthetic_result(t, np.zeros((4, 3)), np.zeros((4, 3)),
                         meta={"reference": {"initial": [0.0] * 6, "waypoints": [[1.0, eta1]]}})
    ref = reference_eta(r)
    np.testing.assert_array_equal(ref[:2], np.zeros((2, 6)))
    np.testing.assert_array_equal(ref[2:], [eta1, eta1])


def test_junction_names_come_from_the_system_meta_or_fall_back():
    # names from meta["system"]["arms"]; without them (or with the wrong count) arm0, arm1, ...
    t = np.linspace(0.0, 1.0, 3)
    J = np.zeros((3, 2, 6))
    J[:, 1, 2] = 9.0
    named = synthetic_result(t, np.zeros((3, 3)), np.zeros((3, 3)), junction=J,
                             meta={"system": {"arms": [{"name": "left"}, {"name": "right"}]}})
    m = run_metrics(named)
    assert list(m["junction"]) == ["left", "right"]
    assert m["junction"]["right"]["force"]["peak_N"] == pytest.approx(9.0)
    assert m["junction"]["left"]["force"]["peak_N"] == 0.0
    unnamed = synthetic_result(t, np.zeros((3, 3)), np.zeros((3, 3)), junction=J, meta={"system": {"arms": [{"name": "x"}]}})
    assert list(run_metrics(unnamed)["junction"]) == ["arm0", "arm1"]


def test_two_samples_are_one_trapezoid():
    # the trapezoidal rule on two samples: (y0 + y1) / 2 (t1 - t0) = (1 + 3) / 2 x 2 = 4, exact
    from urvm.sim.metrics import trapezoid

    assert trapezoid(np.array([1.0, 3.0]), np.array([0.0, 2.0])) == 4.0


def test_the_rms_of_a_span_under_a_second_is_still_an_integral():
    # a ramp 0 -> 1 over 0.5 s: RMS = sqrt((1/T) ∫ (t/T)^2 dt) = 1/sqrt(3) (closed form), the
    # trapezoid rule on 2001 samples within 1e-6 (error ~ h^2/6 = 1e-8 relative); the final value (1)
    # would be a different number
    t = np.linspace(0.0, 0.5, 2001)
    assert signal_stats(t / 0.5, t, "m")["rms_m"] == pytest.approx(1 / math.sqrt(3), abs=1e-6)
    W = np.zeros((len(t), 6))
    W[:, 5] = t / 0.5
    assert wrench_stats(W, t)["moment"]["rms_Nm"] == pytest.approx(1 / math.sqrt(3), abs=1e-6)


def test_no_time_span_gives_the_last_samples_value():
    # two samples at one instant (a span of 0 s, no integral to take): the RMS and the mean are
    # the last sample's, as for one sample (test_one_sample_has_its_own_value_as_rms_mean_and_final)
    t = np.array([1.0, 1.0])
    assert signal_stats(np.array([0.1, -0.4]), t, "m")["rms_m"] == pytest.approx(0.4)
    W = np.array([[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [2.0, -2.0, 1.0, 0.0, 0.0, 0.0]])
    w = wrench_stats(W, t)["force"]
    assert w["rms_N"] == pytest.approx(3.0)  # |(2, -2, 1)| = 3
    assert w["mean_axis_N"] == [2.0, -2.0, 1.0]


def test_the_peak_per_axis_is_the_largest_magnitude_on_each_axis():
    # force (3, -4, 0) N then (-1, 0, 2) N: per axis max |w| = (3, 4, 2); moments zero
    W = np.array([[3.0, -4.0, 0.0, 0.0, 0.0, 0.0], [-1.0, 0.0, 2.0, 0.0, 0.0, 0.0]])
    w = wrench_stats(W, np.array([0.0, 1.0]))
    assert w["force"]["peak_axis_N"] == [3.0, 4.0, 2.0]
    assert w["force"]["peak_N"] == pytest.approx(5.0)
    assert w["moment"]["peak_axis_Nm"] == [0.0, 0.0, 0.0]


def test_the_peak_pose_error_per_axis():
    # three samples; the largest |e| per axis by hand: position (2, 3, 1) m, orientation (0.1, 0.3, 0.2) rad
    # (small Euler angles, away from the wrap; round-trips through a quaternion to 1e-12)
    t = np.array([0.0, 1.0, 2.0])
    pos = np.array([[2.0, 0.0, -1.0], [-1.0, 3.0, 0.0], [0.0, -0.5, 0.5]])
    eul = np.array([[0.1, 0.0, -0.2], [0.0, -0.3, 0.0], [-0.05, 0.1, 0.1]])
    m = run_metrics(synthetic_result(t, pos, eul))
    assert m["position_axis_peak_m"] == pytest.approx([2.0, 3.0, 1.0], abs=1e-12)
    assert m["orientation_axis_peak_rad"] == pytest.approx([0.1, 0.3, 0.2], abs=1e-12)


def test_a_result_without_junction_wrenches_has_no_junction_entries():
    # a result whose junction history is not (N, n_arms, 6) (no arm recorded): no arm, no entry
    t = np.array([0.0, 1.0])
    r = synthetic_result(t, np.zeros((2, 3)), np.zeros((2, 3)))
    r.junction_wrenches = np.zeros((2, 0))
    assert run_metrics(r)["junction"] == {}


def test_an_improvement_needs_two_finite_areas():
    # improvement's docstring: None without a basis for a ratio (an area not finite); else 100 (1 - a/b)
    from urvm.sim.metrics import improvement

    assert improvement(float("nan"), 2.0) is None
    assert improvement(1.0, float("inf")) is None
    assert improvement(1.0, 4.0) == pytest.approx(75.0)


def test_feedforward_gains_are_those_of_each_plus_ff_run_over_its_own_base():
    # compare_runs' docstring: feedforward maps base -> improvement of base+ff over base, only for
    # names ending in "+ff" whose base is a run. Scaling a curve scales its area (ramp_result), so
    # each improvement is 100 (1 - ratio of the scales).
    from urvm.sim.metrics import compare_runs
    from tests.test_metrics import ramp_result

    metrics = {"hinf": run_metrics(ramp_result(1.0)), "hinf+ff": run_metrics(ramp_result(0.9)),
               "smc": run_metrics(ramp_result(1.0)), "smc+hinf": run_metrics(ramp_result(0.5)),
               "smc+hinf+ff": run_metrics(ramp_result(0.4)), "smc_v2": run_metrics(ramp_result(2.0))}
    c = compare_runs(metrics, "smc+hinf")
    assert c["reference"] == "smc+hinf"
    assert set(c["feedforward"]) == {"hinf", "smc+hinf"}  # smc_v2 is not smc's feedforward
    assert c["feedforward"]["hinf"]["position_pct"] == pytest.approx(10.0, rel=1e-9)
    assert c["feedforward"]["smc+hinf"]["position_pct"] == pytest.approx(20.0, rel=1e-9)  # 1 - 0.4 / 0.5
    assert compare_runs(metrics, "pid")["reference"] is None


def test_a_roll_error_is_an_orientation_error_only():
    # eta = (x, y, z, roll, pitch, yaw): a pure roll error of 0.3 rad is 0.3 rad of orientation
    # error and no position error (the norms split eta 3 + 3)
    t = np.array([0.0, 1.0])
    m = run_metrics(synthetic_result(t, np.zeros((2, 3)), np.array([[0.3, 0.0, 0.0], [0.3, 0.0, 0.0]])))
    assert m["position_error"]["peak_m"] == pytest.approx(0.0, abs=1e-12)
    assert m["orientation_error"]["peak_rad"] == pytest.approx(0.3, abs=1e-12)
