"""The optimal level and an LMI point from Riccati equations: the fast route of H-infinity synthesis.

The elimination LMIs of :mod:`urvm.control.hinf.lmis` are Riccati *inequalities* in ``(R, S)``;
at a level above the optimum their boundary is reached by the stabilizing solutions
``X_inf``, ``Y_inf`` of the two H-infinity Riccati equations (Glover & Doyle 1988; Zhou,
Doyle & Glover 1996, Theorem 17.1 in its general-``D`` form), with ``R = gamma X_inf^-1`` and
``S = gamma Y_inf^-1`` (Gahinet & Apkarian 1994, section 5). Testing a level costs two
ordered Schur forms of ``2n x 2n`` Hamiltonians, so the optimal level is found by bisection in
milliseconds instead of an interior-point solve.

The Riccati equations need a *regular* plant: no invariant zeros of ``P12`` or ``P21`` on the
imaginary axis and ``D12``, ``D21`` of full rank. The paper's vehicle breaks this (its four
integrators are not excited by ``r``). :func:`_regularized` adds fictitious channels of size
``eps``: a disturbance ``eps w_x`` on every state, an output ``eps x``, an output ``eps u`` and
a measurement noise ``eps w_y``. The added channels leave ``A``, ``B2`` and ``C2`` alone, so

* the regularized plant is regular for every ``eps > 0``;
* any controller gives the same closed-loop ``A`` on both plants, and the original closed loop
  is a sub-block of the regularized one: its norm is at most the regularized norm;
* a Riccati point ``(R, S)`` of the regularized plant satisfies the elimination LMIs of the
  original plant *strictly* (the added channels contribute positive terms of size
  ``eps^2 / gamma`` that the original LMIs do not have), so the LMI reconstruction of
  :mod:`urvm.control.hinf.reconstruction` applies to it unchanged.

The regularized level is an upper bound of the original optimum and tends to it as
``eps -> 0``; ``docs/hinf.md`` ("The Riccati route") has the measured agreement with the LMI.
Nothing of it is trusted: :func:`urvm.control.hinf.hinfsyn_lmi` checks the LMIs at the point
and the closed loop of every controller, and falls back to the LMI route otherwise.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from urvm.control.hinf.partition import _null_basis, _Plant, _sym
from urvm.errors import SynthesisError

#: Sizes of the fictitious channels tried, relative to the channels they are added beside.
DEFAULT_EPSILONS = (1e-4, 1e-5, 1e-6, 1e-7)

#: Relative width of the bracket at which the bisection on the level stops.
DEFAULT_LEVEL_RTOL = 1e-4


def _regularized(p: _Plant, eps_rel: float) -> tuple[_Plant, float]:
    """The plant with fictitious channels added; ``A``, ``B2``, ``C2`` and ``D22`` unchanged.

    A disturbance ``eps_x w_x`` on every state and an output ``eps_x x``, with
    ``eps_x = eps_rel * max(|[B1 B2]|, |[C1; C2]|)`` (2-norms); and, only where ``D12`` lacks
    full column rank or ``D21`` full row rank, an output ``eps_u u`` or a measurement noise
    ``eps_y w_y`` of ``eps_rel`` times the size of ``D12`` or ``D21``'s block row (a full-rank
    ``D12`` or ``D21`` needs none, and a noise larger than a small but regular ``D21`` would
    change the problem). Returns ``(plant, eps_x)``.
    """
    n, m1, m2, p1, p2 = p.n, p.m1, p.m2, p.p1, p.p2
    eps_x = eps_rel * max(np.linalg.norm(np.hstack([p.B1, p.B2]), 2), np.linalg.norm(np.vstack([p.C1, p.C2]), 2), 1e-300)

    def deficient(D, k):
        sv = np.linalg.svd(D, compute_uv=False) if D.size else np.zeros(0)
        return sv.size < k or sv[-1] <= 1e-8 * max(sv[0], 1e-300)

    nu = m2 if deficient(p.D12, m2) else 0
    ny = p2 if deficient(p.D21, p2) else 0
    eps_u = eps_rel * max(np.linalg.norm(np.vstack([p.B2, p.D12]), 2), 1e-300)
    eps_y = eps_rel * max(np.linalg.norm(np.hstack([p.C2, p.D21]), 2), 1e-300)
    B1 = np.hstack([p.B1, eps_x * np.eye(n), np.zeros((n, ny))])
    C1 = np.vstack([p.C1, eps_x * np.eye(n), np.zeros((nu, n))])
    D11 = np.zeros((p1 + n + nu, m1 + n + ny))
    D11[:p1, :m1] = p.D11
    D12 = np.vstack([p.D12, np.zeros((n, m2)), eps_u * np.eye(m2)[:nu]])
    D21 = np.hstack([p.D21, np.zeros((p2, n)), eps_y * np.eye(p2)[:, :ny]])
    return _Plant(p.A, B1, p.B2, C1, p.C2, D11, D12, D21, p.D22), float(eps_x)


def _d11_bound(p: _Plant) -> float:
    """Lower bound of any achievable level from the feedthrough alone:
    ``max(|(I - D12 D12^+) D11|, |D11 (I - D21^+ D21)|)`` (Zhou, Doyle & Glover 1996,
    Theorem 17.1 (i) in unnormalized form)."""
    P12 = p.D12 @ np.linalg.pinv(p.D12)
    P21 = np.linalg.pinv(p.D21) @ p.D21
    a = np.linalg.norm((np.eye(p.p1) - P12) @ p.D11, 2) if p.D11.size else 0.0
    b = np.linalg.norm(p.D11 @ (np.eye(p.m1) - P21), 2) if p.D11.size else 0.0
    return float(max(a, b))


def _stable_subspace(H: np.ndarray, n: int):
    """``(U1, U2)`` spanning the stable invariant subspace of the Hamiltonian ``H``, or
    ``None`` when ``H`` has eigenvalues on (or too near) the imaginary axis."""
    try:
        T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    except ValueError:  # eigenvalues so near the axis that LAPACK's reordering flips them
        return None
    if sdim != n:
        return None
    lam = np.diag(T)
    scale = max(1.0, np.abs(lam).max())
    if np.abs(lam.real).min() < 1e-10 * scale:
        return None
    return Z[:n, :n], Z[n:, :n]


def _riccati_pair(p: _Plant, gamma: float):
    """Stabilizing solutions of the two H-infinity Riccati equations of a regular plant.

    State-feedback side, with ``B = [B1 B2]``, ``D1. = [D11 D12]`` and
    ``Rx = D1.' D1. - diag(gamma^2 I, 0)``::

        H_X = [[A - B Rx^-1 D1.' C1,           -B Rx^-1 B'],
               [-C1' (I - D1. Rx^-1 D1.') C1,  -(A - B Rx^-1 D1.' C1)']]

    and the dual for the filter side with ``C = [C1; C2]``, ``D.1 = [D11; D21]``. Returns
    ``(Ux1, Ux2, Uy1, Uy2)`` (``X_inf = Ux2 Ux1^-1``, ``Y_inf = Uy2 Uy1^-1``) or ``None``
    when either Hamiltonian has imaginary-axis eigenvalues.
    """
    n, m1, p1 = p.n, p.m1, p.p1
    B = np.hstack([p.B1, p.B2])
    D1 = np.hstack([p.D11, p.D12])
    Rx = D1.T @ D1
    Rx[:m1, :m1] -= gamma**2 * np.eye(m1)
    C = np.vstack([p.C1, p.C2])
    Dd = np.vstack([p.D11, p.D21])
    Ry = Dd @ Dd.T
    Ry[:p1, :p1] -= gamma**2 * np.eye(p1)
    try:
        Kx = np.linalg.solve(Rx, np.hstack([D1.T @ p.C1, B.T]))
        Ky = np.linalg.solve(Ry, np.hstack([C, Dd @ p.B1.T]))
    except np.linalg.LinAlgError:
        return None
    Ax = p.A - B @ Kx[:, :n]
    Hx = np.block([[Ax, -B @ Kx[:, n:]], [-p.C1.T @ p.C1 + p.C1.T @ D1 @ Kx[:, :n], -Ax.T]])
    Ay = p.A - Ky[:, n:].T @ C
    Hy = np.block([[Ay.T, -C.T @ Ky[:, :n]], [-p.B1 @ p.B1.T + p.B1 @ Dd.T @ Ky[:, n:], -Ay]])
    sx = _stable_subspace(Hx, n)
    if sx is None:
        return None
    sy = _stable_subspace(Hy, n)
    if sy is None:
        return None
    return (*sx, *sy)


def _lmi_point(p: _Plant, gamma: float):
    """``(R, S)`` of the elimination LMIs at ``gamma`` from the Riccati solutions, or ``None``
    when ``gamma`` is not achievable on ``p`` (a Hamiltonian with imaginary-axis
    eigenvalues, a Riccati solution that is not positive definite, or a violated coupling
    ``rho(X_inf Y_inf) < gamma^2``)."""
    pair = _riccati_pair(p, gamma)
    if pair is None:
        return None
    Ux1, Ux2, Uy1, Uy2 = pair
    try:
        # R = gamma X^-1 = gamma Ux1 Ux2^-1, S = gamma Uy1 Uy2^-1 (no inverse of X itself, which
        # grows without bound near the optimum).
        R = _sym(gamma * np.linalg.solve(Ux2.T, Ux1.T).T)
        S = _sym(gamma * np.linalg.solve(Uy2.T, Uy1.T).T)
    except np.linalg.LinAlgError:
        return None
    if not (np.all(np.isfinite(R)) and np.all(np.isfinite(S))):
        return None
    # Positive definite R, S and the coupling [R, I; I, S] > 0, that is R - S^-1 > 0, that is
    # eig(Lr' S Lr) > 1 with R = Lr Lr'.
    try:
        Lr = np.linalg.cholesky(R)
        np.linalg.cholesky(S)
    except np.linalg.LinAlgError:
        return None
    if not np.linalg.eigvalsh(_sym(Lr.T @ S @ Lr)).min() > 1.0 + 1e-10:
        return None
    return R, S


def elimination_margins(p: _Plant, R, S, gamma) -> tuple[float, float]:
    """``-lambda_max`` of the two projected elimination LMIs at ``(R, S, gamma)`` (> 0:
    strict), in plain numpy (the same matrices as :func:`urvm.control.hinf.lmis._elimination_lmis`)."""
    N12 = _null_basis(np.hstack([p.B2.T, p.D12.T]))
    N21 = _null_basis(np.hstack([p.C2, p.D21]))
    W12 = sla.block_diag(N12, np.eye(p.m1))
    W21 = sla.block_diag(N21, np.eye(p.p1))
    Ip1, Im1 = np.eye(p.p1), np.eye(p.m1)
    M1 = np.block([[p.A @ R + R @ p.A.T, R @ p.C1.T, p.B1], [p.C1 @ R, -gamma * Ip1, p.D11], [p.B1.T, p.D11.T, -gamma * Im1]])
    M2 = np.block([[p.A.T @ S + S @ p.A, S @ p.B1, p.C1.T], [p.B1.T @ S, -gamma * Im1, p.D11.T], [p.C1, p.D11, -gamma * Ip1]])
    L1, L2 = _sym(W12.T @ M1 @ W12), _sym(W21.T @ M2 @ W21)
    return -float(np.linalg.eigvalsh(L1).max()), -float(np.linalg.eigvalsh(L2).max())


def riccati_point(p: _Plant, gamma: float, eps_rel: float):
    """The elimination-LMI point ``(R, S)`` of the plant regularized by ``eps_rel`` at
    ``gamma``, or ``None`` when ``gamma`` is not achievable on it (:func:`_lmi_point`)."""
    return _lmi_point(_regularized(p, eps_rel)[0], gamma)


def _bisect(pe: _Plant, lo: float, hi: float, point, rtol: float, budget: int):
    """Geometric bisection of the level on ``[lo, hi]``, ``hi`` achievable with ``point``."""
    n_tests = 0
    lo = max(lo, 1e-12 * hi)
    while hi > lo * (1.0 + rtol) and n_tests < budget:
        n_tests += 1
        mid = np.sqrt(lo * hi)
        pt = _lmi_point(pe, mid)
        if pt is None:
            lo = mid
        else:
            hi, point = mid, pt
    return hi, point, n_tests


def riccati_optimum(p: _Plant, *, eps_sequence=DEFAULT_EPSILONS, rtol: float = DEFAULT_LEVEL_RTOL,
                    improvement: float = 1e-3, max_iter: int = 200):
    """The optimal level by bisection on regularized plants, and an LMI point there.

    The size of the fictitious channels is decreased along ``eps_sequence``: the first
    ``eps`` is bisected in full, each next one only if it improves the level by more than
    ``improvement`` (one test at ``(1 - improvement)`` times the best level so far), which
    ends the sequence otherwise. Every level found is, up to rounding, an upper bound of
    the optimum of ``p`` (the regularized problems are harder), so the smallest is kept.

    Parameters
    ----------
    p : _Plant
        Design plant (``D22 = 0``, scaled and balanced as for the LMIs).
    eps_sequence : sequence of float
        Sizes of the fictitious channels relative to the channels of ``p``
        (:func:`_regularized`), decreasing.
    rtol : float
        Relative width of the final bracket of a bisection.
    improvement : float
        Relative improvement of the level below which a smaller ``eps`` is not pursued.
    max_iter : int
        Maximum number of levels tested in all.

    Returns
    -------
    gamma : float
        The smallest level found achievable on a regularized plant.
    R, S : ndarray
        The elimination-LMI point at ``gamma`` (the caller checks it on ``p``).
    eps_rel : float
        The relative size of the channels that gave it.
    n_tests : int
        Levels tested.

    Raises
    ------
    SynthesisError
        When no level up to ``1e8`` times the starting guess is achievable.
    """
    scale = max(1.0, *(np.abs(M).max() for M in (p.A, p.B1, p.B2, p.C1, p.C2, p.D11, p.D12, p.D21) if M.size))
    n_tests, best = 0, None
    for eps_rel in eps_sequence:
        pe, _ = _regularized(p, eps_rel)
        lo = _d11_bound(pe)
        if best is None:
            # Bracket: grow from a first guess until a level is achievable.
            hi, point = max(2.0 * lo, 1e-3 * scale), None
            while n_tests < max_iter:
                n_tests += 1
                point = _lmi_point(pe, hi)
                if point is not None or hi > 1e8 * scale:
                    break
                lo, hi = hi, 4.0 * hi
            if point is None:
                raise SynthesisError(f"the Riccati equations have no admissible solution up to gamma = {hi:.3g}")
        else:
            hi = best[0] * (1.0 - improvement)
            n_tests += 1
            point = _lmi_point(pe, hi)
            if point is None:
                break
            # A smaller eps usually improves the level a little: try a narrow bracket first.
            n_tests += 1
            near = _lmi_point(pe, hi * (1.0 - 20.0 * improvement))
            if near is None:
                lo = max(lo, hi * (1.0 - 20.0 * improvement))
            else:
                hi, point, lo = hi * (1.0 - 20.0 * improvement), near, max(lo, 0.1 * hi)
        g, point, k = _bisect(pe, lo, hi, point, rtol, max_iter - n_tests)
        n_tests += k
        best = (g, point, eps_rel)
        if n_tests + 2 > max_iter:  # the next size's two first tests would overrun the budget
            break
    g, (R, S), eps_rel = best
    return float(g), R, S, float(eps_rel), n_tests
