"""The H-infinity norm, the closed loop, the Riccati route and the LMI stages of the synthesis
(urvm.control.hinf.norms, riccati, lmis, synthesis) against closed forms and independent
implementations: mutation testing found their properties unpinned where the suite's problems
happen to be easy (docs/develop.md, "Mutation testing").

References: the resonance peak of a second-order system, ``1 / (2 zeta sqrt(1 - zeta^2))`` at
``wn sqrt(1 - 2 zeta^2)`` (any control textbook, e.g. Ogata, *Modern Control Engineering*,
section 8-2); ``1 / (s + a)`` has norm ``1 / a`` at ``w = 0``; python-control's ``lft`` for the
closed loop; a dense frequency sweep (``tests/test_hinf_lmi.py::sweep_norm``) for norms without
a closed form.
"""

from __future__ import annotations

import numpy as np
import pytest

import control

from urvm.control.hinf import norms
from urvm.control.hinf.norms import closed_loop, hinf_norm
from urvm.errors import SynthesisError

from tests.test_hinf_lmi import sweep_norm

pytestmark = pytest.mark.filterwarnings("ignore:connect\\(\\) is deprecated:FutureWarning")


def _second_order(zeta: float, wn: float = 1.0) -> control.StateSpace:
    return control.ss(control.tf([wn**2], [1.0, 2.0 * zeta * wn, wn**2]))


# --------------------------------------------------------------------------------------
# hinf_norm
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("zeta", [0.3, 0.5, 0.6])
def test_the_norm_of_a_moderately_damped_resonance_is_its_peak_off_the_pole_frequency(zeta):
    # Closed form: peak 1 / (2 zeta sqrt(1 - zeta^2)) at w = wn sqrt(1 - 2 zeta^2). Unlike
    # zeta = 0.1 (tests/test_hinf_lmi.py), the peak is far from the pole frequency wn and above
    # the DC gain 1, so the starting bound (w = 0, |p| = wn) is poor and only the Hamiltonian
    # iteration finds the peak. Tolerance 1e-6 on the level (rtol = 1e-7 plus round-off), 1e-3
    # on the frequency (a level accurate to rtol fixes w only to about sqrt(rtol)).
    wn = 2.0
    g, w = hinf_norm(_second_order(zeta, wn))
    assert g == pytest.approx(1.0 / (2.0 * zeta * np.sqrt(1.0 - zeta**2)), rel=1e-6)
    assert w == pytest.approx(wn * np.sqrt(1.0 - 2.0 * zeta**2), rel=1e-3)


def test_a_coarse_tolerance_still_gives_the_documented_accuracy():
    # rtol is the relative accuracy of the result: the level is a lower bound within rtol of
    # the closed-form peak (zeta = 0.5: 2 / sqrt(3)), also when rtol is coarse.
    true = 2.0 / np.sqrt(3.0)
    for rtol in (0.05, 1e-3):
        g, _ = hinf_norm(_second_order(0.5), rtol=rtol)
        assert true * (1.0 - rtol) <= g <= true * (1.0 + 1e-12)


def test_the_level_is_the_largest_value_evaluated_and_its_frequency(monkeypatch):
    # The bisection keeps a lower bound that never decreases: the result is the largest
    # sigma_max evaluated, w_peak where it was evaluated, and sigma_max(G(j w_peak)) computed
    # independently (control.evalfr) is that level. A coarse rtol (0.05) lets values within
    # rtol below the bound be evaluated after it.
    seen = []
    true_sigma = norms._sigma_max

    def recording(A, B, C, D, w):
        g = true_sigma(A, B, C, D, w)
        seen.append((g, w))
        return g

    monkeypatch.setattr(norms, "_sigma_max", recording)
    G = _second_order(0.5)
    for rtol in (0.05, 0.02, 1e-7):
        seen.clear()
        g, w = hinf_norm(G, rtol=rtol)
        assert g == max(s for s, _ in seen)
        assert (g, w) in seen
        assert g == pytest.approx(float(np.abs(control.evalfr(G, 1j * w))), rel=1e-12)


def test_a_first_order_lag_peaks_at_dc():
    # 1 / (s + a): |G(jw)| = 1 / sqrt(w^2 + a^2), largest at w = 0, 1 / a.
    g, w = hinf_norm(control.ss([[-0.5]], [[1.0]], [[1.0]], [[0.0]]))
    assert g == pytest.approx(2.0, rel=1e-12) and w == 0.0


def test_a_peak_at_infinity_is_the_feedthrough():
    # (s + 0.5) / (s + 1) = 1 - 0.5 / (s + 1): |G| rises from 0.5 at DC to 1 as w -> inf, so the
    # norm is sigma_max(D) = 1, reached at w = inf.
    g, w = hinf_norm(control.ss([[-1.0]], [[1.0]], [[-0.5]], [[1.0]]))
    assert g == 1.0 and w == np.inf


def test_the_norm_of_a_mimo_system_against_a_dense_sweep():
    # Two resonances with their peaks off the pole frequencies, coupled by a random input and
    # output rotation, plus a feedthrough below the peak: no closed form, so a dense sweep
    # (independent: batched solves and an SVD per frequency) is the reference, 1e-6.
    rng = np.random.default_rng(18)
    G = control.append(_second_order(0.5, 1.0), 1.5 * _second_order(0.45, 7.0))
    U, _ = np.linalg.qr(rng.standard_normal((2, 2)))
    V, _ = np.linalg.qr(rng.standard_normal((2, 2)))
    A, B, C = np.asarray(G.A), np.asarray(G.B) @ V, U @ np.asarray(G.C)
    sys = control.ss(A, B, C, 0.1 * rng.standard_normal((2, 2)))
    g, w = hinf_norm(sys)
    g_ref, w_ref = sweep_norm(sys)
    assert g == pytest.approx(g_ref, rel=1e-6)
    assert w == pytest.approx(w_ref, rel=1e-2)
    # the same data given as a tuple of arrays
    assert hinf_norm((A, B, C, np.asarray(sys.D)))[0] == g


def test_the_degenerate_cases_of_the_norm():
    # No states: the norm is the feedthrough's, reached at w = inf. No output: 0 at 0. An
    # integrator or an unstable pole: infinite norm (the docstring's "inf if A has an
    # eigenvalue with real part >= 0").
    assert hinf_norm((np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[3.0, 4.0]])) == (5.0, np.inf)
    assert hinf_norm(control.ss([[-1.0]], [[1.0]], [[0.0]], [[0.0]])) == (0.0, 0.0)
    for pole in (0.0, 0.5):
        g, w = hinf_norm(control.ss([[pole]], [[1.0]], [[1.0]], [[0.0]]))
        assert g == np.inf and np.isnan(w)


# --------------------------------------------------------------------------------------
# closed_loop
# --------------------------------------------------------------------------------------


def _random_plant(seed: int, n: int = 3, d22: bool = True) -> control.StateSpace:
    """A stable plant with two inputs [w; u] and two outputs [z; y], all blocks random."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) - 3.0 * np.eye(n)
    D = rng.standard_normal((2, 2))
    if not d22:
        D[1, 1] = 0.0
    return control.ss(A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)), D)


def test_the_closed_loop_of_a_static_controller_is_python_controls_lft():
    # u = k y with a static gain (a controller without states): the lower LFT of
    # control.StateSpace.lft, compared at four frequencies and in its state matrix (1e-12,
    # round-off of one 1 x 1 inversion).
    P = _random_plant(5)
    K = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[0.3]])
    ours, ref = closed_loop(P, K, 1, 1), P.lft(K, 1, 1)
    assert ours.nstates == P.nstates
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(ours.A)), np.sort_complex(np.linalg.eigvals(ref.A)),
                               rtol=1e-10)
    for w in (0.0, 0.3, 3.0, 30.0):
        np.testing.assert_allclose(ours(1j * w), ref(1j * w), rtol=1e-10, atol=1e-12)


def test_a_loop_that_is_not_well_posed_is_refused():
    # I - D22 DK = 0: the loop equations y = D22 u + ..., u = DK y have no unique solution.
    P = _random_plant(6)
    d22 = float(np.asarray(P.D)[1, 1])
    K = control.ss([[-1.0]], [[1.0]], [[1.0]], [[1.0 / d22]])
    with pytest.raises(SynthesisError, match="not well posed"):
        closed_loop(P, K, 1, 1)


# --------------------------------------------------------------------------------------
# riccati: the bisection on the level
# --------------------------------------------------------------------------------------


def _design_plant(name: str):
    from tests.test_hinf_fast import _problem
    from urvm.control.hinf.partition import _partition, _scaled_design_plant

    P, ny, nu = _problem(name)
    return _scaled_design_plant(_partition(P, ny, nu), True)[0]


@pytest.mark.parametrize("name", ["SGC97 Ex. 7", "1/(s(s+1)), paper weights", "S&P Ex. 2.17"])
def test_the_levels_tested_are_counted_positive_and_bracketed_by_factors_of_four(name, monkeypatch):
    # riccati_optimum's contract: n_tests is the number of levels tested (each one test of the
    # two Riccati equations, _lmi_point), and the first bracket grows from the first guess
    # max(2 lo, 1e-3 scale) by a factor 4 per unachievable level; a level is a bound on a
    # norm, so every level tested is positive. Counted by wrapping _lmi_point.
    from urvm.control.hinf import riccati

    tested = []
    true_point = riccati._lmi_point

    def counting(p, gamma):
        point = true_point(p, gamma)
        tested.append((float(gamma), point is not None))
        return point

    monkeypatch.setattr(riccati, "_lmi_point", counting)
    p = _design_plant(name)
    g, _, _, _, n_tests = riccati.riccati_optimum(p)
    assert n_tests == len(tested)
    assert all(level > 0 for level, _ in tested)
    first = next(k for k, (_, ok) in enumerate(tested) if ok)
    assert first >= 1  # the first guess is below the optimum on both problems
    for k in range(first):
        assert tested[k + 1][0] == pytest.approx(4.0 * tested[k][0], rel=1e-12)
    # max_iter is the "maximum number of levels tested in all", over every size of the channels;
    # the level found within a smaller budget is still an achievable one, and no better than the
    # full bisection's (to its bracket, 1e-4)
    for budget in (first + 1, first + 4, first + 9, n_tests - 1):
        tested.clear()
        g_short, _, _, eps_rel, n_short = riccati.riccati_optimum(p, max_iter=budget)
        assert n_short == len(tested) <= budget
        assert g_short >= g * (1 - 1e-4)
        assert true_point(riccati._regularized(p, eps_rel)[0], g_short) is not None


def test_the_kept_channel_size_is_one_of_the_sizes_tried():
    # riccati_optimum returns the relative size of the fictitious channels that gave the level:
    # a size, positive, and the one whose own bisection gives that level. On SGC97 Ex. 7 (a
    # regular plant: the channels change the level by about eps^2) the first size is kept.
    from urvm.control.hinf import riccati

    p = _design_plant("SGC97 Ex. 7")
    g, _, _, eps_rel, _ = riccati.riccati_optimum(p)
    assert eps_rel > 0 and eps_rel == max(riccati.DEFAULT_EPSILONS)
    assert riccati.riccati_optimum(p, eps_sequence=(eps_rel,))[0] == g


def test_a_smaller_channel_size_is_pursued_while_it_improves_and_the_budget_is_used_up(monkeypatch):
    # S&P Ex. 2.17: its weight's pole at -1e-3 makes the level of the 1e-4 channels far above the
    # optimum, so the next size (1e-5) improves it: riccati_optimum tests that size at
    # (1 - improvement) times the best level, then a narrow bracket at (1 - 20 improvement), and
    # bisects. The level found is SLICOT's (tests/test_hinf_fast.py), below the 1e-4 level. With
    # a budget of exactly the first size's tests plus two, those two tests still run (max_iter
    # is the number of levels tested in all) and already improve on the first size's level.
    from urvm.control.hinf import riccati
    from tests.test_hinf_lmi import SP_DESIGN1_SLICOT

    p = _design_plant("S&P Ex. 2.17")
    g1, _, _, _, n1 = riccati.riccati_optimum(p, eps_sequence=(1e-4,))
    g, _, _, eps_rel, n_tests = riccati.riccati_optimum(p)
    assert eps_rel < 1e-4 and g < 0.5 * g1
    assert g == pytest.approx(SP_DESIGN1_SLICOT, rel=1e-3)
    g2, _, _, eps2, n2 = riccati.riccati_optimum(p, max_iter=n1 + 2)
    assert n2 == n1 + 2 and eps2 == 1e-5
    assert g2 < g1 * (1 - 0.5e-3)
