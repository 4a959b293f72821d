"""The H-infinity controller's realization from the LMI solution X, Y
(urvm.control.hinf.reconstruction): the explicit Iwasaki-Skelton route, the SDP fallback and, at
the end, reduce_controller at full order; written for the mutants that survived the suite
(docs/develop.md, "Mutation testing").

Both routes return ``(Ahat, Bhat, Chat, Dhat)`` for which the two halves of the
change-of-variables LMI (``_half_matrices``: H1, the state-feedback half in Y, and H2, the filter
half in X) are negative definite, or raise :class:`SynthesisError`. The problems are built by
hand (n = 2) so that feasibility has a closed-form certificate:

* ``_plant``: ``z2 = u + d w2`` with ``w2`` unmeasured (``D21 e2 = 0``), so the closed loop's
  feedthrough from ``w2`` to ``z2`` is ``d`` for every controller and ``||CL||_inf >= |d|``
  (the feedthrough bounds the norm: ``sigma_max(CL(j inf))``). In both halves the (w2, z2)
  principal block is ``[[-g, d], [d, -g]]`` whatever ``Bhat, Chat, Dhat``, so by Cauchy
  interlacing each half's largest eigenvalue is at least ``d - g``: a level ``g < d`` is
  infeasible, with a margin ``d - g`` as small as one likes.
* The state ``x2`` is not measured (``C2 e2 = 0``), so H2's (x2, x2) entry is ``2 (X A)_22`` for
  every ``Bhat``: an X with ``(X A)_22 > 0`` fails the filter half, however good Y is.
* Where a half is feasible, the projection lemma (Gahinet & Apkarian 1994, Lemma 3.1) says so
  independently: ``N' Psi N < 0`` on the null spaces of ``Gamma'`` and ``Lambda`` (scipy's
  ``null_space``).

The closed loop of the SDP route's controller is built by python-control's ``lft`` (not
urvm's ``closed_loop``) and its norm checked by the Hamiltonian test of Boyd, Balakrishnan &
Kabamba (1989): for a stable loop with ``sigma_max(D) < g``, ``||CL||_inf < g`` iff the
Hamiltonian at ``g`` has no eigenvalue on the imaginary axis.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg as sla

from urvm.control.hinf import reduce_controller
from urvm.control.hinf.partition import _Plant
from urvm.control.hinf.reconstruction import (
    _controller_variables_explicit, _controller_variables_sdp, _explicit_theta, _half_matrices, _recover_controller,
)
from urvm.control.hinf.solvers import _SolveLog
from urvm.errors import SynthesisError

pytestmark = pytest.mark.filterwarnings("ignore:connect\\(\\) is deprecated:FutureWarning")

D = 2.0  # the unchangeable feedthrough w2 -> z2
Z = np.zeros


def _plant(d: float = D) -> _Plant:
    """x1' = -x1 + x2 + w1, x2' = -x2 + u; z1 = x1, z2 = u + d w2; y = x1 + w1."""
    return _Plant(
        A=np.array([[-1.0, 1.0], [0.0, -1.0]]), B1=np.array([[1.0, 0.0], [0.0, 0.0]]), B2=np.array([[0.0], [1.0]]),
        C1=np.array([[1.0, 0.0], [0.0, 0.0]]), C2=np.array([[1.0, 0.0]]),
        D11=np.array([[0.0, 0.0], [0.0, d]]), D12=np.array([[0.0], [1.0]]), D21=np.array([[1.0, 0.0]]), D22=Z((1, 1)),
    )


X_OK, Y_OK = 5.0 * np.eye(2), np.eye(2)  # [[Y, I], [I, X]] > 0 (X - Y^-1 = 4 I), I - X Y = -4 I invertible


def _log() -> _SolveLog:
    return _SolveLog(solver="CLARABEL", fallback="SCS", rtol=1e-7)


def _blocks(p: _Plant):
    """Gamma and Lambda of the two halves (the docstring of _controller_variables_explicit)."""
    n, m1, m2, p1, p2 = p.n, p.m1, p.m2, p.p1, p.p2
    Gam1 = np.vstack([p.B2, Z((m1, m2)), p.D12])
    Lam1 = np.block([[np.eye(n), Z((n, m1)), Z((n, p1))], [Z((p2, n)), p.D21, Z((p2, p1))]])
    Gam2 = np.vstack([np.eye(n), Z((m1 + p1, n))])
    Lam2 = np.hstack([p.C2, p.D21, Z((p2, p1))])
    return Gam1, Lam1, Gam2, Lam2


def _projections(p: _Plant, X, Y, gamma) -> list[float]:
    """Largest eigenvalues of the projection lemma's four conditions (both halves at Bhat = 0,
    Chat = 0, Dhat = 0: on these null spaces the D-terms cancel, see the module docstring)."""
    Psi1, Psi2 = _half_matrices(p, X, Y, Z((p.n, p.p2)), Z((p.m2, p.n)), Z((p.m2, p.p2)), gamma, np.block)
    Gam1, Lam1, Gam2, Lam2 = _blocks(p)
    out = []
    for Psi, M in ((Psi1, Gam1.T), (Psi1, Lam1), (Psi2, Gam2.T), (Psi2, Lam2)):
        N = sla.null_space(M)
        out.append(float(np.linalg.eigvalsh(N.T @ Psi @ N).max()) if N.size else -np.inf)
    return out


def _largest_eigenvalues(p, X, Y, gamma, Bh, Ch, Dh) -> tuple[float, float]:
    H1, H2 = _half_matrices(p, X, Y, Bh, Ch, Dh, gamma, np.block)
    return float(np.linalg.eigvalsh(H1).max()), float(np.linalg.eigvalsh(H2).max())


def _hamiltonian_norm_below(CL: control.StateSpace, gamma: float) -> bool:
    """||CL||_inf < gamma for a stable CL (Boyd, Balakrishnan & Kabamba 1989; Zhou, Doyle &
    Glover 1996, Lemma 4.7): sigma_max(D) < gamma and no imaginary-axis eigenvalue of
    H = [[A + B R^-1 D'C, B R^-1 B'], [-C'(I + D R^-1 D')C, -(A + B R^-1 D'C)']],
    R = gamma^2 I - D'D. "On the axis": |Re| <= 1e-8 |lambda| (round-off of a 12 x 12 eig)."""
    A, B, C, Dm = (np.asarray(M, dtype=float) for M in (CL.A, CL.B, CL.C, CL.D))
    if not np.linalg.svd(Dm, compute_uv=False)[0] < gamma:
        return False
    Ri = np.linalg.inv(gamma**2 * np.eye(Dm.shape[1]) - Dm.T @ Dm)
    F = A + B @ Ri @ Dm.T @ C
    H = np.block([[F, B @ Ri @ B.T], [-C.T @ (np.eye(Dm.shape[0]) + Dm @ Ri @ Dm.T) @ C, -F.T]])
    lam = np.linalg.eigvals(H)
    return not np.any(np.abs(lam.real) <= 1e-8 * np.maximum(np.abs(lam), 1.0))


def test_the_problem_is_feasible_by_the_projection_lemma():
    # the precondition of the tests below: at g = 2.5 > d, X = 5 I, Y = I satisfy all four
    # projections (each about -0.44 or -0.5, so not at a boundary)
    assert max(_projections(_plant(), X_OK, Y_OK, 2.5)) < -0.4


@pytest.mark.parametrize("route", ["explicit", "sdp"])
def test_the_returned_variables_make_both_halves_negative_definite(route):
    p, g = _plant(), 2.5
    if route == "explicit":
        Ah, Bh, Ch, Dh = _controller_variables_explicit(p, X_OK, Y_OK, g)
    else:
        Ah, Bh, Ch, Dh = _controller_variables_sdp(p, X_OK, Y_OK, g, _log())
    lam1, lam2 = _largest_eigenvalues(p, X_OK, Y_OK, g, Bh, Ch, Dh)
    assert lam1 < 0 and lam2 < 0
    assert Ah.shape == (2, 2) and Bh.shape == (2, 1) and Ch.shape == (1, 2) and Dh.shape == (1, 1)


def test_the_sdp_route_maximizes_the_common_margin_to_its_tolerance_and_its_controller_meets_gamma():
    """The SDP's point maximizes t with H1, H2 <= -t I, so its common margin is at least the
    explicit route's (a feasible point of the same SDP); Clarabel converges on a problem this
    small (status "optimal", not "optimal_inaccurate", and no fallback). The controller it gives
    (Scherer, Gahinet & Chilali 1997, section IV) closes a stable loop with d <= ||CL|| < g."""
    p, g, log = _plant(), 2.5, _log()
    Ah, Bh, Ch, Dh = _controller_variables_sdp(p, X_OK, Y_OK, g, log)
    assert log.status == "optimal" and not log.fallback_used and log.solver == "CLARABEL"
    margin_sdp = -max(_largest_eigenvalues(p, X_OK, Y_OK, g, Bh, Ch, Dh))
    e = _controller_variables_explicit(p, X_OK, Y_OK, g)
    margin_explicit = -max(_largest_eigenvalues(p, X_OK, Y_OK, g, *e[1:]))
    # 1e-6 relative: the duality-gap tolerance the route asks of the solver
    assert margin_sdp >= margin_explicit * (1 - 1e-6) > 0
    AK, BK, CK, DK = _recover_controller(p, X_OK, Y_OK, Ah, Bh, Ch, Dh)
    P = control.ss(p.A, np.hstack([p.B1, p.B2]), np.vstack([p.C1, p.C2]),
                   np.block([[p.D11, p.D12], [p.D21, p.D22]]))
    CL = P.lft(control.ss(AK, BK, CK, DK), nu=1, ny=1)
    assert np.linalg.eigvals(np.asarray(CL.A)).real.max() < 0
    assert _hamiltonian_norm_below(CL, g)
    assert not _hamiltonian_norm_below(CL, D)  # the feedthrough: ||CL|| >= d
    np.testing.assert_allclose(np.asarray(CL.D)[1, 1], D, rtol=1e-12)


@pytest.mark.parametrize("g", [1.9, 1.99])
def test_a_level_below_the_unmeasured_feedthrough_is_refused_by_both_routes(g):
    """g < d: the (w2, z2) block [[-g, d], [d, -g]] of H1 has the eigenvalue d - g > 0 whatever
    Chat, Dhat, so H1 < 0 has no solution (and the projection on null(Lambda1) says the same);
    the explicit route names the state-feedback half, the SDP finds no strict solution. The
    margins d - g = 0.1 and 0.01 are small on purpose: a refusal must not depend on the size of
    the violation."""
    p = _plant()
    proj = _projections(p, X_OK, Y_OK, g)
    assert proj[0] < 0 < proj[1]  # only the Lambda side of the state-feedback half fails
    np.testing.assert_allclose(proj[1], D - g, rtol=1e-9)
    with pytest.raises(SynthesisError, match="the state-feedback half has no explicit solution"):
        _controller_variables_explicit(p, X_OK, Y_OK, g)
    with pytest.raises(SynthesisError, match="no strict solution"):
        _controller_variables_sdp(p, X_OK, Y_OK, g, _log())


@pytest.mark.parametrize("x12", [2.0, 1.1])
def test_an_x_that_fails_the_filter_half_is_refused_by_both_routes(x12):
    """X = [[5, x12], [x12, 1]] is positive definite, but (X A)_22 = x12 - 1 > 0 and x2 is not
    measured (C2 e2 = 0): H2's (x2, x2) entry is 2 (x12 - 1) for every Bhat, so the filter half
    is infeasible (its largest eigenvalue at least 2 and 0.2) while Y = I still satisfies the
    state-feedback half. The explicit route names the filter half; the SDP finds no strict
    solution."""
    p, g = _plant(), 2.5
    X = np.array([[5.0, x12], [x12, 1.0]])
    assert np.linalg.eigvalsh(X).min() > 0
    np.testing.assert_allclose((X @ p.A)[1, 1], x12 - 1.0, rtol=1e-12)
    proj = _projections(p, X, Y_OK, g)
    assert max(proj[:3]) < 0 < 2.0 * (x12 - 1.0) <= proj[3] * (1 + 1e-12)  # H2 fails only on null(Lambda2)
    with pytest.raises(SynthesisError, match="the filter half has no explicit solution"):
        _controller_variables_explicit(p, X, Y_OK, g)
    with pytest.raises(SynthesisError, match="no strict solution"):
        _controller_variables_sdp(p, X, Y_OK, g, _log())


def test_the_explicit_theta_does_not_depend_on_the_units_of_the_control():
    """A plant whose second state is an integrator driven by u alone (x2' = u, unseen by z and
    y, not driven by w): H1 at Chat = Dhat = 0 has a zero row, which only the feedback can make
    strictly negative, so the smallest admissible mu is 0 and the route's relative floor on mu
    decides the margin. Measuring u in other units (B2, D12 -> c B2, c D12, so Gamma -> c
    Gamma) maps every solution Theta of the LMI to Theta / c with the same left-hand side; the
    Iwasaki-Skelton formula does the same when mu scales as 1/c^2 (Phi = (mu Gam Gam' - Psi)^-1
    unchanged). So the largest eigenvalue and c Theta must not depend on c, over fourteen
    decades of c (the rank of Gamma, too, is judged relative to its largest singular value).
    Tolerance 1e-3 relative: the margin is only about 3e-10 |Psi|, and eigvalsh's worst-case
    round-off (eps |Psi|, 1e-15) is 3e-6 of it (the five agree to 1e-11 here); a floor on mu
    that does not scale as 1/c^2 moves the margin by a factor of order c."""
    X = Y = np.eye(2)
    g = 5.0
    results = []
    for c in (1e-7, 1e-3, 1.0, 1e3, 1e7):
        p = _Plant(A=np.diag([-1.0, 0.0]), B1=np.array([[1.0], [0.0]]), B2=c * np.array([[1.0], [1.0]]),
                   C1=np.array([[1.0, 0.0], [0.0, 0.0]]), C2=np.array([[1.0, 0.0]]), D11=Z((2, 1)),
                   D12=c * np.array([[0.0], [1.0]]), D21=np.array([[1.0]]), D22=Z((1, 1)))
        Psi1, _ = _half_matrices(p, X, Y, Z((2, 1)), Z((1, 2)), Z((1, 1)), g, np.block)
        assert np.all(Psi1[1] == 0.0)  # the integrator's row
        Gam1, Lam1, _, _ = _blocks(p)
        Theta, lam = _explicit_theta(Psi1, Gam1, Lam1)
        GTL = Gam1 @ Theta @ Lam1
        np.testing.assert_allclose(float(np.linalg.eigvalsh(Psi1 + GTL + GTL.T).max()), lam, rtol=1e-9)
        assert lam < 0
        results.append((lam, c * Theta))
    for lam, cTheta in results[:2] + results[3:]:
        np.testing.assert_allclose(lam, results[2][0], rtol=1e-3)
        np.testing.assert_allclose(cTheta, results[2][1], rtol=1e-3, atol=1e-3 * np.abs(results[2][1]).max())


# ------------------------------------------------------------------ reduce_controller at full order

@pytest.mark.parametrize("poles", [(-1.0,), (-1.0, 2.0), (2.0,), (2.0, 3.0)])
def test_reducing_to_the_full_order_keeps_the_controller(poles):
    """Balanced truncation that keeps every state of a minimal controller is a similarity
    transform of its stable part, the unstable part kept whole: the transfer function is
    unchanged (the truncation error bound, twice the sum of the discarded Hankel singular
    values, is 0; Zhou, Doyle & Glover 1996, chapter 7). K = sum 1/(s - p_i) + 0.5, with one
    stable state, a stable and an unstable one, or only unstable ones (no stable part at all).
    Round-off only: 1e-10 relative."""
    n = len(poles)
    K = control.ss(np.diag(poles), np.ones((n, 1)), np.ones((1, n)), [[0.5]])
    Kr, _ = reduce_controller(K, n)
    assert Kr.nstates == n
    for w in (0.01, 0.3, 1.0, 10.0):
        expected = sum(1.0 / (1j * w - a) for a in poles) + 0.5
        np.testing.assert_allclose(complex(np.asarray(Kr(1j * w)).ravel()[0]), expected, rtol=1e-10)
