"""The composition law of urvm.control.combined.CombinedController, which mutation testing found
unpinned (docs/develop.md, "Mutation testing"): ``tau = u_inner + u_outer`` with the outer
output held between its samples, and an outer period that is a whole multiple (>= 1) of the
inner one (the class docstring). The two loops are replaced by controllers whose outputs are
known, so every expected value is a count or a sum.
"""

from __future__ import annotations

import numpy as np
import pytest

from urvm.control.base import Measurement
from urvm.control.combined import CombinedController
from urvm.errors import ControllerError


class _Counting:
    """A controller whose k-th output (from 0 after reset) is ``gain * (k + 1)`` on every axis."""

    def __init__(self, dt, gain):
        self.dt, self.gain, self.calls = dt, gain, 0

    def reset(self):
        self.calls = 0

    def step(self, m):
        self.calls += 1
        return self.gain * self.calls * np.ones(6)

    def design_report(self):
        return {"kind": "counting", "gain": self.gain}


def _m(t=0.0):
    return Measurement(t=t, q=np.r_[np.zeros(6), 1.0], v=np.zeros(6), eta=np.zeros(6), nu=np.zeros(6), tau_joint=np.zeros(0))


def test_the_outer_output_is_held_for_its_period_and_added_to_the_inner():
    inner, outer = _Counting(0.02, 1.0), _Counting(0.06, 100.0)
    c = CombinedController(inner, outer)
    out = [c.step(_m(0.02 * k))[0] for k in range(7)]
    # the outer runs at steps 0, 3, 6 (outputs 100, 200, 300) and is held in between;
    # the inner runs every step (1, 2, ..., 7)
    assert out == [101.0, 102.0, 103.0, 204.0, 205.0, 206.0, 307.0]
    assert outer.calls == 3 and inner.calls == 7
    assert c.last_outer[0] == 300.0 and c.last_inner[0] == 7.0
    c.reset()  # the outputs are cleared and the count starts again: the next step samples the outer loop
    np.testing.assert_array_equal(c.last_outer, np.zeros(6))
    np.testing.assert_array_equal(c.last_inner, np.zeros(6))
    assert c.step(_m())[0] == 101.0
    report = c.design_report()  # the outer's report at the top level, the name as its kind
    assert report == {"kind": "smc+hinf", "gain": 100.0, "inner": {"kind": "counting", "gain": 1.0},
                      "outer": {"kind": "counting", "gain": 100.0}, "loop_radius": None}


@pytest.mark.parametrize("outer_dt", [0.01, 0.05, 0.0])
def test_an_outer_period_that_is_no_whole_multiple_of_at_least_one_is_refused(outer_dt):
    # 0.01 s is half the inner period (k = 0 after rounding), 0.05 s is 2.5 periods
    with pytest.raises(ControllerError, match="whole multiple"):
        CombinedController(_Counting(0.02, 1.0), _Counting(outer_dt, 1.0))


def test_equal_periods_sample_the_outer_loop_every_step():
    c = CombinedController(_Counting(0.02, 1.0), _Counting(0.02, 10.0))
    assert [c.step(_m())[0] for _ in range(3)] == [11.0, 22.0, 33.0]


def test_the_whole_multiple_check_is_relative_to_the_ratio():
    # 1.00000000001 s over 1 ms is 1000.00000001 periods: a relative deviation of 1e-11, round-off of the
    # periods' decimal values, so it is a whole multiple (k = 1000); the check's 1e-9 is relative
    c = CombinedController(_Counting(0.001, 1.0), _Counting(1.00000000001, 1.0))
    assert c._every == 1000


def test_the_default_combined_design_is_not_flagged_unstable():
    # The counterpart of test_combined.py's open-loop case: with the outer synthesis on the
    # sliding-mode loop (the default) the linearized sampled loop is stable (spectral radius
    # below 1, docs/controllers.md) and no "unstable" warning is given.
    import warnings

    import urvm
    from urvm.control.combined import design_combined

    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        c = design_combined(urvm.load_system("paper").scaled(added_mass=1.2, damping=1.2), dt=0.02)
    assert 0.0 < c.loop_radius < 1.0
    assert not [w for w in record if "unstable" in str(w.message)]


class _SetPointReader:
    """An inner controller with a public set-point eta_d; its output is the set-point it reads."""

    def __init__(self, dt):
        self.dt, self.eta_d = dt, np.full(6, 0.5)

    def reset(self):
        pass

    def step(self, m):
        return self.eta_d.copy()

    def design_report(self):
        return {"kind": "reader"}


def test_the_reference_form_moves_the_set_point_every_outer_period():
    # SetPointCascade docstring: inner.eta_d = eta_d0 + u_outer before every inner step, the
    # offset held between outer steps; the command is the inner controller's. With the outer
    # output 100 (k + 1) sampled at steps 0, 3, 6 the set-points read are 0.5 + 100, 200, 300
    from urvm.control.combined import SetPointCascade

    inner, outer = _SetPointReader(0.02), _Counting(0.06, 100.0)
    c = SetPointCascade(inner, outer)
    out = [c.step(_m(0.02 * k))[0] for k in range(7)]
    assert out == [100.5, 100.5, 100.5, 200.5, 200.5, 200.5, 300.5]
    assert outer.calls == 3
    c.reset()  # the set-point is put back
    np.testing.assert_array_equal(inner.eta_d, np.full(6, 0.5))


def test_the_reference_forms_sampled_loop_is_the_composition_of_its_parts():
    # design_combined's loop_radius for combination="reference": the outer controller's output is
    # a set-point offset delta, which the sliding-mode law turns into the wrench M_delta delta
    # (set_point_gain's docstring); the loop is the vehicle G behind the thruster lag, held by ZOH
    # at dt, with the linearized sliding-mode feedback -[K_nu K_eta] x on G's state and the outer
    # K_d on e = -eta (sampled_loop_radius' docstring). Composed here with python-control's own
    # series / append / feedback and c2d (not with sampled_loop_radius): the outer branch is
    # series(K_d, M_delta), M_delta applied after K_d. Its spectral radius must be the design's.
    # The loop is lightly damped (radius ~0.998): two realizations of one closed loop give its
    # eigenvalues to ~1e-12; the order M_delta K_d against K_d M_delta moves it by ~1e-4; 1e-9 abs.
    import warnings

    import control

    import urvm
    from urvm.control.combined import PAPER_THRUSTER_LAG, design_combined, linearize, set_point_gain
    from urvm.control.hinf.controller import ControllerRateWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ControllerRateWarning)
        c = design_combined(urvm.load_system("paper").scaled(added_mass=1.2, damping=1.2), dt=0.02,
                            combination="reference")
    smc, K_d = c.inner, c.outer.K_d
    dt, T = float(K_d.dt), PAPER_THRUSTER_LAG
    G = linearize(smc.model)
    n, m = G.nstates, G.ninputs
    K_nu, K_eta = smc.linear_gains()
    # plant: u -> lag -> G, measured: the pose and G's state (for the inner feedback)
    lag = control.ss(-np.eye(m) / T, np.eye(m) / T, np.eye(m), np.zeros((m, m)))
    G_out = control.ss(G.A, G.B, np.vstack([np.asarray(G.C), np.eye(n)]), np.zeros((G.noutputs + n, m)))
    P_d = control.c2d(control.series(lag, G_out), dt, method="zoh")
    # controller: u = K_set (-eta) - K_in x = -(K_set eta + K_in x)
    K_set = control.series(K_d, control.ss([], [], [], set_point_gain(smc), dt))
    K_in = control.ss([], [], [], np.hstack([K_nu, K_eta]), dt)
    summed = control.series(control.append(K_set, K_in), control.ss([], [], [], np.hstack([np.eye(m), np.eye(m)]), dt))
    loop = control.feedback(P_d, summed, sign=-1)
    expected = float(np.max(np.abs(np.linalg.eigvals(np.asarray(loop.A)))))
    assert c.loop_radius == pytest.approx(expected, abs=1e-9)
