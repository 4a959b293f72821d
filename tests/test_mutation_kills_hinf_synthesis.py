"""The H-infinity norm, the closed loop, the Riccati route and the LMI stages of the synthesis
(urvm.control.hinf.norms, riccati, lmis, synthesis) against closed forms and independent
implementations: mutation testing found their properties unpinned where the suite's problems
happen to be easy (docs/develop.md, "Mutation testing").

References: the resonant peak of a second-order system, ``1 / (2 zeta sqrt(1 - zeta^2))`` at
``wn sqrt(1 - 2 zeta^2)`` (the resonant peak M_r of any control textbook, e.g. Ogata, *Modern
Control Engineering*, the frequency-response chapter); ``1 / (s + a)`` has norm ``1 / a`` at
``w = 0``; python-control's ``lft`` for the closed loop; a dense frequency sweep
(``tests/test_hinf_lmi.py::sweep_norm``) for norms without a closed form; SLICOT's levels
(``tests/test_hinf_lmi.py``) for the Riccati and pole-region optima; projected bounded-real LMIs
worked out by hand (a Schur complement) for a one-state plant; riccati's numpy twin of the
elimination LMIs (``elimination_margins``) for their eigenvalues. Tolerances are stated where a
test has one.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from tests.test_hinf_lmi import sweep_norm
from urvm.control.hinf import norms
from urvm.control.hinf.norms import closed_loop, hinf_norm
from urvm.errors import SynthesisError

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
    from tests.test_hinf_lmi import SP_DESIGN1_SLICOT
    from urvm.control.hinf import riccati

    p = _design_plant("S&P Ex. 2.17")
    g1, _, _, _, n1 = riccati.riccati_optimum(p, eps_sequence=(1e-4,))
    g, _, _, eps_rel, _ = riccati.riccati_optimum(p)
    assert eps_rel < 1e-4 and g < 0.5 * g1
    assert g == pytest.approx(SP_DESIGN1_SLICOT, rel=1e-3)
    g2, _, _, eps2, n2 = riccati.riccati_optimum(p, max_iter=n1 + 2)
    assert n2 == n1 + 2 and eps2 == 1e-5
    assert g2 < g1 * (1 - 0.5e-3)


# --------------------------------------------------------------------------------------
# lmis: the LMI stages
# --------------------------------------------------------------------------------------


def _two_integrator_plant() -> control.StateSpace:
    """The paper's mixed-sensitivity plant of G = diag(1/(s(s+1)), 2/(s(s+2))): two references
    and four performance outputs (m1 = 2, p1 = 4), two integrators."""
    from urvm.control.hinf.mixed_sensitivity import (
        mixed_sensitivity_plant,
        paper_weights,
    )

    s = control.tf([1, 0], [1])
    G = control.append(control.ss(1 / (s * (s + 1))), control.ss(2 / (s * (s + 2))))
    return mixed_sensitivity_plant(G, *paper_weights())


def test_the_pole_region_of_a_two_channel_plant():
    # The MIMO twin of tests/test_hinf_lmi.py::test_pole_region_moves_slow_poles: the optimal
    # design leaves a closed-loop pole near 0 (the integrators); the Chilali-Gahinet region
    # Re(s) < -alpha moves it. The change-of-variables LMI has gamma I_m1 and gamma I_p1 blocks
    # of size 2 and 4 here. Checked: the poles in the region, a level no better than the
    # unconstrained optimum (the region only adds constraints; 1e-3 solver slack), and the
    # reported level against a dense sweep of the closed loop (tests/test_hinf_lmi.py).
    from tests.test_hinf_lmi import assert_closed_loop_ok
    from urvm.control.hinf import hinfsyn_lmi

    P = _two_integrator_plant()
    _, _, gam0, rep0 = hinfsyn_lmi(P, 2, 2)
    alpha = 5e-4
    assert rep0.max_pole_real > -alpha
    K, _, gam, rep = hinfsyn_lmi(P, 2, 2, pole_region=alpha)
    assert rep.formulation == "change-of-variables" and rep.pole_region == alpha
    assert rep.max_pole_real < -alpha
    assert gam >= gam0 * (1 - 1e-3)
    assert_closed_loop_ok(P, K, gam, 2, 2)


@pytest.mark.parametrize("name", ["SGC97 Ex. 7", "S&P Ex. 2.17"])
def test_the_pole_region_of_the_open_left_half_plane_costs_nothing(name):
    # Re(s) < -0 is implied by the bounded-real LMI (its Lyapunov matrix proves the loop
    # stable), and the change-of-variables form of that LMI is equivalent to the elimination
    # form (Gahinet & Apkarian 1994; Scherer, Gahinet & Chilali 1997): with alpha = 0 the region
    # LMI adds nothing, so the optimal level is the elimination LMI's (SLICOT's for these
    # plants). 1e-3: the two SDPs' solver tolerances. SGC97's A is unstable and not symmetric
    # (its design plant too), S&P's nearly singular (the weight's pole at -1e-3).
    from tests.test_hinf_fast import _problem
    from tests.test_hinf_lmi import assert_closed_loop_ok
    from urvm.control.hinf import hinfsyn_lmi

    P, ny, nu = _problem(name)
    _, _, _, rep0 = hinfsyn_lmi(P, ny, nu)
    K, _, gam, rep = hinfsyn_lmi(P, ny, nu, pole_region=0.0)
    assert rep.formulation == "change-of-variables"
    assert rep.gamma_opt == pytest.approx(rep0.gamma_opt, rel=1e-3)
    assert rep.max_pole_real < 0
    assert_closed_loop_ok(P, K, gam, ny, nu)


def test_the_centred_re_solve_at_the_design_level_alone(monkeypatch):
    # The second route of a pole-region design: the analytic centre of the change-of-variables
    # LMIs at gamma_design (trace(X + Y) <= tau), used when the optimum's controller fails the
    # check. Forced here as the only route, on the two-channel plant (gamma I blocks of size 2
    # and 4): its controller must satisfy the design (the poles in the region, the closed-loop
    # norm at most gamma_design, 1e-3) and the sweep.
    from tests.test_hinf_lmi import assert_closed_loop_ok
    from urvm.control.hinf import hinfsyn_lmi, synthesis

    monkeypatch.setattr(synthesis, "_attempts", lambda pole_region: ("change-of-variables",))
    P = _two_integrator_plant()
    alpha = 5e-4
    K, _, gam, rep = hinfsyn_lmi(P, 2, 2, pole_region=alpha)
    assert rep.reconstruction == "change-of-variables" and rep.failed_condition is None
    assert rep.max_pole_real < -alpha
    assert gam <= rep.gamma_design * (1 + 1e-3)
    assert_closed_loop_ok(P, K, gam, 2, 2)


def _plant_of(A, B1, B2, C1, C2, D11, D12, D21):
    from urvm.control.hinf.partition import _Plant

    A, B1, B2, C1, C2, D11, D12, D21 = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B1, B2, C1, C2, D11, D12, D21))
    return _Plant(A, B1, B2, C1, C2, D11, D12, D21, np.zeros((C2.shape[0], B2.shape[1])))


def test_the_strictness_margin_is_relative_to_the_largest_entry():
    # _margin's docstring: 1e-9 relative to the size of the data, i.e. 1e-9 max(1, max |entry|)
    # over the eight blocks: scaling every block by 1e3 scales the margin by 1e3; data below 1
    # keep the floor 1e-9.
    from urvm.control.hinf.lmis import _margin

    blocks = ([[-1.0, 2.0], [0.0, -3.0]], [[1.0], [0.5]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0, 1.0]], [[0.0]], [[1.0]], [[1.0]])
    p = _plant_of(*blocks)
    assert _margin(p) == pytest.approx(3e-9, rel=1e-12)
    assert _margin(_plant_of(*(1e3 * np.asarray(M) for M in blocks))) == pytest.approx(3e-6, rel=1e-12)
    assert _margin(_plant_of(*(1e-3 * np.asarray(M) for M in blocks))) == pytest.approx(1e-9, rel=1e-12)


def test_the_residual_of_small_violated_lmis_is_their_largest_eigenvalue():
    # _elimination_residual: the worst violation relative to the size of the entries, with a
    # floor of 1, so LMIs whose entries are all below 1 are measured absolutely. Here a slightly
    # unstable one-state plant with data of 0.05 and R = S = 2 (the coupling holds): both
    # elimination LMIs are violated; their largest eigenvalues come from riccati's numpy twin
    # of the same matrices (elimination_margins), 1e-9.
    from urvm.control.hinf.lmis import _elimination_residual
    from urvm.control.hinf.riccati import elimination_margins

    p = _plant_of([[0.05]], [[0.05]], [[0.0]], [[0.05], [0.0]], [[0.0]], [[0.0], [0.0]], [[0.0], [0.05]], [[0.05]])
    R = S = np.array([[2.0]])
    gamma = 0.05
    m1, m2 = elimination_margins(p, R, S, gamma)
    assert m1 < 0 and m2 < 0
    assert _elimination_residual(p, R, S, gamma) == pytest.approx(max(-m1, -m2), rel=1e-9)


def _slow_plant_with_a_large_output():
    """One slow state (A = -0.01) whose performance output C1 = 300 dwarfs |A|."""
    return _plant_of([[-0.01]], [[1.0]], [[1.0]], [[300.0], [0.0]], [[1.0]], [[0.0], [0.0]], [[0.0], [1.0]], [[1.0]])


@pytest.mark.parametrize("name", ["C1 dwarfs A", "S&P Ex. 2.17"])
def test_strictifying_keeps_half_the_margins(name):
    # _strictify's contract: R + dR I, S + dS I with both projected LMIs keeping at least half
    # their margins and the coupling strict. Its steps dR = m1 / (2 |A| + 2 |C1|), dS = m2 /
    # (2 |A| + 2 |B1|) change each LMI by at most (2 |A| + |C1|) dR < m1 (triangle inequality),
    # so the last factor 0.25 keeps 3/4 of each margin for any data, and larger factors are
    # taken only when they keep half. On both plants here (a slow state under a large output;
    # the S&P design plant) the factor 10 would leave L1 violated or nearly so. The point: the
    # Riccati one at 1.2 x the Riccati level (strict there).
    from urvm.control.hinf import lmis, riccati

    p = _slow_plant_with_a_large_output() if name == "C1 dwarfs A" else _design_plant(name)
    g, R, S, _, _ = riccati.riccati_optimum(p)
    for gamma in (1.02 * g, 1.2 * g):
        m1, m2 = riccati.elimination_margins(p, R, S, gamma)
        assert m1 > 0 and m2 > 0
        R1, S1 = lmis._strictify(p, R, S, gamma, margins=riccati.elimination_margins)
        k1, k2 = riccati.elimination_margins(p, R1, S1, gamma)
        assert k1 >= 0.5 * m1 and k2 >= 0.5 * m2
        assert np.linalg.eigvalsh(R1 - R).min() > 0 and np.linalg.eigvalsh(S1 - S).min() > 0
        assert np.sqrt(np.linalg.eigvals(R1 @ S1).real.min()) > 1.0 + 1e-9


def test_a_tight_coupling_without_room_in_the_lmis_is_refused():
    # A self-dual one-state plant (A = -1, B2 = C2 = 1, B1 = C1' = [1, 0], D12 = D21' = [0, 1])
    # with R = S = 1: the coupling [R, I; I, S] is singular (tight). The projected LMIs at R = 1
    # reduce (Schur complement, by hand) to -1 - gamma / 2 + 1 / gamma < 0, i.e. gamma > sqrt(3)
    # - 1, the same for L2 by the duality. Just above that level the margins are ~1e-13, so no
    # perturbation that keeps half of them moves the coupling 1e-9 from singular: refused (the
    # reconstruction inverts I - S R). At 1.001 x that level it is made strict.
    from urvm.control.hinf import lmis, riccati

    p = _plant_of([[-1.0]], [[1.0, 0.0]], [[1.0]], [[1.0], [0.0]], [[1.0]], np.zeros((2, 2)), [[0.0], [1.0]], [[0.0, 1.0]])
    R = S = np.eye(1)
    g_star = np.sqrt(3.0) - 1.0
    assert min(riccati.elimination_margins(p, R, S, g_star * (1 - 1e-6))) < 0
    m1, m2 = riccati.elimination_margins(p, R, S, g_star * (1 + 1e-12))
    assert 0 < m1 < 1e-9 and m1 == pytest.approx(m2, rel=1e-3)
    with pytest.raises(SynthesisError, match=r"coupling \[R, I; I, S\] of the optimal-level solution is violated"):
        lmis._strictify(p, R, S, g_star * (1 + 1e-12), margins=riccati.elimination_margins)
    R1, S1 = lmis._strictify(p, R, S, 1.001 * g_star, margins=riccati.elimination_margins)
    assert float(R1[0, 0] * S1[0, 0]) > 1.0 + 2e-9


# --------------------------------------------------------------------------------------
# synthesis: hinfsyn_lmi and its report
# --------------------------------------------------------------------------------------


def test_a_margin_of_one_is_allowed_and_one_below_is_refused():
    # hinfsyn_lmi's gamma_margin "must be >= 1": 1 (the controller at the optimal level itself,
    # then the larger margins 1.05, 1.2, 1.5 if it fails the check) is accepted; 0.99 is refused
    # before any solve. S&P Ex. 2.17: the achieved level lies in [gamma_opt, gamma_design].
    from tests.test_hinf_lmi import sp_design1_plant
    from urvm.control.hinf import hinfsyn_lmi

    P = sp_design1_plant()
    _, _, gam, rep = hinfsyn_lmi(P, 1, 1, gamma_margin=1.0)
    assert min(abs(rep.gamma_design / rep.gamma_opt - m) for m in (1.0, 1.05, 1.2, 1.5)) < 1e-12
    assert rep.gamma_opt * (1 - 1e-3) <= gam <= rep.gamma_design * (1 + 1e-3)
    with pytest.raises(SynthesisError, match="gamma_margin = 0.99 must be >= 1"):
        hinfsyn_lmi(P, 1, 1, gamma_margin=0.99)


def test_the_number_of_lmi_unknowns_is_reported():
    # SynthesisReport.n_lmi_variables: the elimination form's unknowns are R, S (symmetric,
    # n (n + 1) / 2 each) and gamma: n (n + 1) + 1; the change-of-variables form adds Ah (n x n),
    # Bh (n x p2), Ch (m2 x n) and Dh (m2 x p2). The Riccati route solves no SDP: 0. Counted
    # here from the cvxpy problem sizes would be the same sums; written out for S&P Ex. 2.17
    # (n = 4, one measurement and one control).
    from tests.test_hinf_lmi import sp_design1_plant
    from urvm.control.hinf import hinfsyn_lmi

    P = sp_design1_plant()
    n = P.nstates
    assert n == 4
    assert hinfsyn_lmi(P, 1, 1)[3].n_lmi_variables == n * (n + 1) + 1 == 21
    assert hinfsyn_lmi(P, 1, 1, pole_region=0.0)[3].n_lmi_variables == 21 + n * n + n + n + 1
    assert hinfsyn_lmi(P, 1, 1, method="riccati")[3].n_lmi_variables == 0


def test_the_riccati_route_reports_the_points_that_failed_before_the_one_kept(monkeypatch):
    # SynthesisReport.failed_condition: "the attempts that failed before the one that succeeded".
    # The Riccati route tries the best level's point first, then those of 10x and 100x larger
    # channels within RICCATI_RETRY_SPREAD of it. The first point's strictification is made to
    # fail here (SGC97 Ex. 7, a regular plant: the 10x channels give the same level to ~eps^2),
    # so the next point is kept, its size in the status and the failure in failed_condition;
    # the controller still passes the closed-loop check.
    from tests.test_hinf_lmi import (
        SGC97_SLICOT,
        assert_closed_loop_ok,
        sgc97_example7_plant,
    )
    from urvm.control.hinf import hinfsyn_lmi, synthesis

    calls = []
    true_strictify = synthesis._strictify

    def first_fails(*args, **kw):
        calls.append(args[3])
        if len(calls) == 1:
            raise SynthesisError("made to fail")
        return true_strictify(*args, **kw)

    monkeypatch.setattr(synthesis, "_strictify", first_fails)
    P = sgc97_example7_plant()
    K, _, gam, rep = hinfsyn_lmi(P, 1, 1, method="riccati")
    assert rep.method == "riccati" and rep.method_note is None
    assert rep.failed_condition == "eps = 0.0001: made to fail"
    assert rep.status.endswith("eps = 0.001")
    assert len(calls) == 2 and calls[0] == calls[1] == rep.gamma_design
    assert gam == pytest.approx(SGC97_SLICOT, rel=0.02)
    assert_closed_loop_ok(P, K, gam, 1, 1)


def test_the_closed_loop_check_of_a_candidate_controller():
    # _judge's contract: a failure is None when the loop is internally stable, inside the pole
    # region (to 1e-6 of alpha: the LMI region is strict only to its margin) and its norm at most
    # the design level (to 1e-3); otherwise it names the reason. A one-state plant x' = -x + w + u,
    # z = y = x under u = k y: the closed-loop pole is k - 1 and the norm 1 / (1 - k) (a first-
    # order lag, at w = 0).
    from urvm.control.hinf.synthesis import _judge

    P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], np.zeros((2, 2)))

    def static(k):
        return control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[k]])

    # unstable, though slowly: pole at +0.5, named as such
    _, slow, g, w, bad = _judge(P, static(1.5), 1, 1, 10.0, None)
    assert slow == pytest.approx(0.5) and g == np.inf and np.isnan(w)
    assert bad == "the closed loop is unstable (pole at 0.5+0j)"
    # stable with its norm exactly the design level: accepted; 2 % above it: refused
    _, slow, g, w, bad = _judge(P, static(-1.0), 1, 1, 0.5, None)
    assert slow == pytest.approx(-2.0) and g == pytest.approx(0.5, rel=1e-9) and w == 0.0 and bad is None
    bad = _judge(P, static(-1.0), 1, 1, 0.49, None)[4]
    assert bad.startswith("the closed-loop norm 0.5 exceeds the design level 0.49")
    # the pole exactly on the region's boundary Re(s) = -alpha: inside; 1 % beyond it: outside
    assert _judge(P, static(0.5), 1, 1, 10.0, 0.5)[4] is None
    assert _judge(P, static(0.5), 1, 1, 10.0, 0.505)[4] == "pole -0.5+0j is outside Re(s) < -0.505"
