"""H-infinity output-feedback synthesis by linear matrix inequalities.

The Riccati route of python-control (``control.hinfsyn``, SLICOT ``SB10AD``) needs the
"regular" assumptions: no invariant zeros of ``P12`` or ``P21`` on the imaginary axis. The
linearized vehicle of the paper has four integrators that the reference does not excite,
which breaks them. The LMI route of Gahinet & Apkarian (1994) needs only that ``(A, B2)`` is
stabilizable and ``(C2, A)`` detectable, so it solves the paper's problem as posed
(Soylu, Buckham & Podhorodeski, section 3.4).

Formulation (details, and what was verified, in ``docs/hinf.md``):

0. *Scaling.* ``D22`` is set to zero (and put back on the controller at the end), the
   control and measurement channels are scaled to unit norm (free: ``u`` and ``y`` are
   internal to the loop) and the states are balanced by a diagonal similarity.
1. *Optimal level.* The elimination (projection) form of the bounded real lemma
   (Gahinet & Apkarian 1994, Theorem 4.3) in the gamma-scaled form, linear in
   ``(R, S, gamma)``::

       [N12 0; 0 I]' [AR + RA'  RC1'  B1 ; C1R  -gI  D11 ; B1'  D11'  -gI] [N12 0; 0 I] < 0
       [N21 0; 0 I]' [A'S + SA  SB1  C1' ; B1'S  -gI  D11' ; C1  D11  -gI] [N21 0; 0 I] < 0
       [R  I; I  S] >= 0

   with ``N12`` a basis of ker [B2' D12'] and ``N21`` one of ker [C2 D21]: only two
   symmetric n x n matrices and gamma are unknown (343 scalars for the paper's 18 states).
   The states are then changed so that the solution is balanced (``R = S = Sigma``).
2. *Reconstruction* at ``gamma_design = gamma_margin * gamma_opt``, cheapest first. With
   ``X = S`` and ``Y = R`` the change-of-variables LMI of Scherer, Gahinet & Chilali (1997)
   is affine in ``(Ahat, Bhat, Chat, Dhat)``. ``Ahat`` appears in one off-diagonal block
   only, so the LMI splits into a state-feedback half in ``(Chat, Dhat)`` and a filter half
   in ``Bhat``, each solved in closed form (Iwasaki & Skelton 1994), and ``Ahat`` follows
   from a Schur complement ("explicit", no solver). If that fails the numerical checks, the
   two halves are solved as one small SDP ("controller-sdp"), and failing that X, Y and
   the controller variables are re-solved at the analytic centre of the LMIs at
   ``gamma_design`` ("centring-sdp"). The controller follows from ``N M' = I - X Y``.
3. *Check.* Every candidate controller is connected to the original plant; it is kept only
   if the closed loop is internally stable and its H-infinity norm is at most
   ``gamma_design``. Otherwise the next route, then a larger margin (1.05, 1.2, 1.5).

A pole region ``Re(s) < -alpha`` (Chilali & Gahinet 1996) needs the controller variables
in the same LMI, so it uses the dense change-of-variables form (X, Y, Ahat, Bhat, Chat,
Dhat), which is several times slower.

The achieved level ``gamma`` that is reported is the H-infinity norm of the closed loop
built from the returned controller and the *original* plant (Bruinsma & Steinbuch 1990),
never the LMI value.

References
----------
P. Gahinet, P. Apkarian, "A linear matrix inequality approach to H-infinity control",
Int. J. Robust Nonlinear Control 4 (1994) 421-448.
C. Scherer, P. Gahinet, M. Chilali, "Multiobjective output-feedback control via LMI
optimization", IEEE Trans. Automat. Control 42 (1997) 896-911.
M. Chilali, P. Gahinet, "H-infinity design with pole placement constraints: an LMI
approach", IEEE Trans. Automat. Control 41 (1996) 358-367.
T. Iwasaki, R. E. Skelton, "All controllers for the general H-infinity control problem:
LMI existence conditions and state space formulas", Automatica 30 (1994) 1307-1317.
N. A. Bruinsma, M. Steinbuch, "A fast algorithm to compute the H-infinity norm of a
transfer function matrix", Systems & Control Letters 14 (1990) 287-293.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

import control

from urvm.errors import SynthesisError

__all__ = [
    "SynthesisReport",
    "hinfsyn_lmi",
    "hinf_norm",
    "closed_loop",
    "reduce_controller",
    "balance_states",
    "uncontrollable_unstable_modes",
    "DEFAULT_GAMMA_MARGIN",
]

#: Ratio of the level at which the controller is built to the optimal LMI level.
DEFAULT_GAMMA_MARGIN = 1.02

_FALLBACK_SOLVER = "SCS"


# --------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SynthesisReport:
    """What :func:`hinfsyn_lmi` did and what it got.

    Attributes
    ----------
    solver : str
        cvxpy solver that produced the controller (``"CLARABEL"``, ``"SCS"``, ...).
    status : str
        cvxpy status of the last solve (``"optimal"`` or ``"optimal_inaccurate"``).
    solve_time : float
        Time spent inside the conic solver, summed over all solves [s].
    total_time : float
        Wall-clock time of the whole call, checks and closed-loop analysis included [s].
    order : int
        Number of states of the controller.
    n_lmi_variables : int
        Scalar unknowns of the optimal-level problem (``n (n + 1) + 1`` for the
        elimination form).
    formulation : str
        ``"elimination"`` or ``"change-of-variables"`` (used when a pole region is asked).
    reconstruction : str
        How the controller was obtained from the LMI solution: ``"explicit"`` (closed
        form, no solver), ``"controller-sdp"``, ``"centring-sdp"``, or with a pole region
        ``"change-of-variables-optimum"`` (the solution of the optimal-level problem) and
        ``"change-of-variables"`` (a second, centred, solve at ``gamma_design``).
    gamma_opt : float
        Optimal level of the LMI problem (a numerical lower bound of the achievable norm).
    gamma_design : float
        Level at which the controller was reconstructed, ``gamma_margin * gamma_opt``.
    gamma : float
        H-infinity norm of the closed loop from w to z, computed from the closed loop.
    peak_frequency : float
        Frequency at which that norm is reached [rad/s].
    max_pole_real : float
        Largest real part of the closed-loop poles [1/s] (negative: stable).
    slowest_pole : complex
        The closed-loop pole with that real part [1/s].
    fallback_used : bool
        Whether the fallback solver replaced the requested one.
    fallback_reason : str or None
        Why it did.
    failed_condition : str or None
        The attempts that failed before the one that succeeded (a lower margin, a cheaper
        reconstruction route), ``None`` if the first attempt passed. When every attempt
        fails, :func:`hinfsyn_lmi` raises :class:`~urvm.errors.SynthesisError` with this
        text instead.
    pole_region : float or None
        ``alpha`` of the constraint ``Re(s) < -alpha`` on the closed-loop poles, if asked.
    """

    solver: str
    status: str
    solve_time: float
    total_time: float
    order: int
    n_lmi_variables: int
    formulation: str
    reconstruction: str
    gamma_opt: float
    gamma_design: float
    gamma: float
    peak_frequency: float
    max_pole_real: float
    slowest_pole: complex
    fallback_used: bool
    fallback_reason: str | None = None
    failed_condition: str | None = None
    pole_region: float | None = None


# --------------------------------------------------------------------------------------
# Plant data
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Plant:
    """The partitioned state-space data of a generalized plant."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    D22: np.ndarray

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def m1(self) -> int:
        return self.B1.shape[1]

    @property
    def m2(self) -> int:
        return self.B2.shape[1]

    @property
    def p1(self) -> int:
        return self.C1.shape[0]

    @property
    def p2(self) -> int:
        return self.C2.shape[0]

    def scale_io(self, su: np.ndarray, sy: np.ndarray) -> "_Plant":
        """The plant seen through ``u = diag(su) u_new`` and ``y_new = diag(sy) y``."""
        return _Plant(
            A=self.A,
            B1=self.B1,
            B2=self.B2 * su[None, :],
            C1=self.C1,
            C2=self.C2 * sy[:, None],
            D11=self.D11,
            D12=self.D12 * su[None, :],
            D21=self.D21 * sy[:, None],
            D22=self.D22 * sy[:, None] * su[None, :],
        )

    def transform(self, T: np.ndarray) -> "_Plant":
        """The same plant in the states ``x_new = T^-1 x``."""
        Ti = np.linalg.inv(T)
        return _Plant(
            A=Ti @ self.A @ T,
            B1=Ti @ self.B1,
            B2=Ti @ self.B2,
            C1=self.C1 @ T,
            C2=self.C2 @ T,
            D11=self.D11,
            D12=self.D12,
            D21=self.D21,
            D22=self.D22,
        )


def _partition(P, nmeas: int, ncon: int) -> _Plant:
    """Split ``P`` (inputs [w; u], outputs [z; y]) into the blocks of the standard form."""
    if not isinstance(P, control.StateSpace):
        raise SynthesisError(f"P must be a control.StateSpace, got {type(P).__name__}")
    if not P.isctime():
        raise SynthesisError("P must be a continuous-time system (dt = 0)")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    n_in, n_out = B.shape[1], C.shape[0]
    if not (0 < ncon < n_in):
        raise SynthesisError(f"ncon = {ncon} must be in 1 .. {n_in - 1} (P has {n_in} inputs)")
    if not (0 < nmeas < n_out):
        raise SynthesisError(f"nmeas = {nmeas} must be in 1 .. {n_out - 1} (P has {n_out} outputs)")
    if A.shape[0] == 0:
        raise SynthesisError("P has no states; a static H-infinity problem is not supported")
    if not np.all(np.isfinite(np.concatenate([A.ravel(), B.ravel(), C.ravel(), D.ravel()]))):
        raise SynthesisError("P has non-finite entries")
    m1, p1 = n_in - ncon, n_out - nmeas
    return _Plant(
        A=A,
        B1=B[:, :m1],
        B2=B[:, m1:],
        C1=C[:p1, :],
        C2=C[p1:, :],
        D11=D[:p1, :m1],
        D12=D[:p1, m1:],
        D21=D[p1:, :m1],
        D22=D[p1:, m1:],
    )


# --------------------------------------------------------------------------------------
# Small numerical helpers (pure functions)
# --------------------------------------------------------------------------------------


def balance_states(A, B, C, *, sweeps: int = 30) -> np.ndarray:
    """Diagonal state scaling that balances a state-space realization.

    Osborne's iteration (as LAPACK ``gebal`` and MATLAB ``ssbal``) applied to the matrix
    ``[[A, B], [C, 0]]`` with the similarity acting on the states only, so that the
    transfer function is unchanged. Factors are powers of two (exact in floating point).

    Parameters
    ----------
    A : (n, n) array
    B : (n, m) array
    C : (p, n) array
    sweeps : int
        Maximum number of passes over the states.

    Returns
    -------
    t : (n,) array
        Scaling of the states: the balanced realization is ``(T^-1 A T, T^-1 B, C T)``
        with ``T = diag(t)``.
    """
    A = np.array(A, dtype=float)
    B = np.array(B, dtype=float)
    C = np.array(C, dtype=float)
    n = A.shape[0]
    t = np.ones(n)
    absA = np.abs(A) - np.diag(np.abs(np.diag(A)))
    rowB = np.abs(B).sum(axis=1)
    colC = np.abs(C).sum(axis=0)
    for _ in range(sweeps):
        converged = True
        for i in range(n):
            # Current scaled entries: A_ij t_j / t_i, B_i / t_i, C_i t_i.
            col = (absA[:, i] * t[i] / t).sum() + colC[i] * t[i]
            row = (absA[i, :] * t / t[i]).sum() + rowB[i] / t[i]
            if col == 0.0 or row == 0.0:
                continue
            f = 2.0 ** np.round(0.5 * np.log2(row / col))
            if f != 1.0 and (col * f + row / f) < 0.95 * (col + row):
                t[i] *= f
                converged = False
        if converged:
            break
    return t


def _null_basis(M: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """Orthonormal basis of the null space of ``M`` (columns)."""
    n_cols = M.shape[1]
    if M.shape[0] == 0:
        return np.eye(n_cols)
    _, s, Vh = np.linalg.svd(M)
    tol = rtol * max(1.0, s[0] if s.size else 0.0)
    rank = int(np.sum(s > tol))
    return Vh[rank:].T.conj()


def _unstable_eigs(A: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``A`` that are not in the open left half plane (with a tolerance)."""
    lam = np.linalg.eigvals(A)
    scale = max(1.0, np.linalg.norm(A, 1))
    return lam[lam.real > -1e-9 * scale]


def uncontrollable_unstable_modes(A, B, *, rtol: float = 1e-9) -> list[complex]:
    """Modes of ``A`` in the closed right half plane that ``B`` cannot move (PBH test).

    Parameters
    ----------
    A : (n, n) array
    B : (n, m) array
    rtol : float
        A mode is uncontrollable when the smallest singular value of ``[A - s I, B]`` is
        below ``rtol`` times the norm of ``[A, B]``.

    Returns
    -------
    list of complex
        The offending eigenvalues ``s`` (empty when ``(A, B)`` is stabilizable).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n = A.shape[0]
    scale = max(1.0, np.linalg.norm(np.hstack([A, B]), 2))
    bad = []
    for s in _unstable_eigs(A):
        sv = np.linalg.svd(np.hstack([A - s * np.eye(n), B]), compute_uv=False)
        if sv[-1] < rtol * scale:
            if not any(abs(s - b) < 1e-8 * scale for b in bad):
                bad.append(complex(s))
    return bad


def _fmt_modes(modes) -> str:
    return ", ".join(f"{m.real:.4g}{m.imag:+.4g}j" if abs(m.imag) > 0 else f"{m.real:.4g}" for m in modes)


def _check_plant(p: _Plant) -> None:
    """Raise :class:`SynthesisError` when (A, B2) or (C2, A) rule out any stabilizing K."""
    bad = uncontrollable_unstable_modes(p.A, p.B2)
    if bad:
        raise SynthesisError(
            f"(A, B2) is not stabilizable: mode at s = {_fmt_modes(bad)} is uncontrollable "
            "from the control input u"
        )
    bad = uncontrollable_unstable_modes(p.A.T, p.C2.T)
    if bad:
        raise SynthesisError(
            f"(C2, A) is not detectable: mode at s = {_fmt_modes(bad)} is unobservable "
            "from the measurement y"
        )


def _sigma_max(A, B, C, D, w: float) -> float:
    """Largest singular value of ``C (j w I - A)^-1 B + D``."""
    n = A.shape[0]
    G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D
    return float(np.linalg.svd(G, compute_uv=False)[0])


def hinf_norm(sys, *, rtol: float = 1e-7, max_iter: int = 60) -> tuple[float, float]:
    """H-infinity norm of a stable continuous-time system (Bruinsma & Steinbuch 1990).

    Parameters
    ----------
    sys : control.StateSpace or tuple (A, B, C, D)
    rtol : float
        Relative accuracy of the result.
    max_iter : int
        Maximum number of Hamiltonian iterations.

    Returns
    -------
    gamma : float
        ``sup_w sigma_max(G(jw))``; ``inf`` if ``A`` has an eigenvalue with real part
        >= 0.
    w_peak : float
        Frequency of the peak [rad/s] (``inf`` when the peak is the feedthrough).

    Examples
    --------
    >>> import control
    >>> g, w = hinf_norm(control.ss(control.tf([1], [1, 0.2, 1])))
    >>> round(g, 4), round(w, 4)
    (5.0252, 0.9899)
    """
    if isinstance(sys, control.StateSpace):
        A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    else:
        A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in sys)
    n = A.shape[0]
    sD = float(np.linalg.svd(D, compute_uv=False)[0]) if D.size else 0.0
    if n == 0:
        return sD, np.inf
    poles = np.linalg.eigvals(A)
    if np.any(poles.real >= 0):
        return np.inf, np.nan
    # Initial lower bound: D and the frequencies of the poles (and zero).
    cand = np.unique(np.concatenate([[0.0], np.abs(poles), np.abs(poles.imag)]))
    gam_lb, w_pk = sD, np.inf
    for w in cand:
        g = _sigma_max(A, B, C, D, w)
        if g > gam_lb:
            gam_lb, w_pk = g, w
    if gam_lb == 0.0:
        return 0.0, 0.0
    m, p = B.shape[1], C.shape[0]
    for _ in range(max_iter):
        gam = (1.0 + 2.0 * rtol) * gam_lb
        R = D.T @ D - gam**2 * np.eye(m)
        S = D @ D.T - gam**2 * np.eye(p)
        Ri = np.linalg.inv(R)
        Si = np.linalg.inv(S)
        H = np.block(
            [
                [A - B @ Ri @ D.T @ C, -gam * B @ Ri @ B.T],
                [gam * C.T @ Si @ C, -A.T + C.T @ D @ Ri @ B.T],
            ]
        )
        lam = np.linalg.eigvals(H)
        tol = 1e-8 * np.maximum(1.0, np.abs(lam))
        wi = np.sort(np.abs(lam[np.abs(lam.real) < tol].imag))
        wi = np.unique(np.round(wi, 12))
        if wi.size == 0:
            break
        if wi.size == 1:
            mids = wi
        else:
            mids = np.sqrt(np.maximum(wi[:-1] * wi[1:], 0.0))
            mids = np.where(mids > 0, mids, 0.5 * (wi[:-1] + wi[1:]))
            mids = np.concatenate([mids, wi])
        improved = False
        for w in mids:
            g = _sigma_max(A, B, C, D, w)
            if g > gam_lb * (1.0 + rtol):
                gam_lb, w_pk, improved = g, w, True
        if not improved:
            break
    return float(gam_lb), float(w_pk)


def closed_loop(P, K, nmeas: int, ncon: int) -> control.StateSpace:
    """Closed loop from w to z of ``P`` with ``u = K y`` (lower LFT, positive feedback).

    The sign convention is that of :func:`control.hinfsyn` and :meth:`control.StateSpace.lft`:
    ``F_l(P, K) = P11 + P12 K (I - P22 K)^-1 P21``.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs [w; u], outputs [z; y].
    K : control.StateSpace
        Controller, input y (``nmeas``), output u (``ncon``).
    nmeas, ncon : int

    Returns
    -------
    control.StateSpace
        States ordered [plant; controller].
    """
    p = _partition(P, nmeas, ncon)
    AK, BK, CK, DK = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (K.A, K.B, K.C, K.D))
    nk = AK.shape[0]
    if nk == 0:
        AK = np.zeros((0, 0))
        BK = np.zeros((0, p.p2))
        CK = np.zeros((p.m2, 0))
    E = np.eye(p.p2) - p.D22 @ DK
    try:
        Ei = np.linalg.inv(E)
    except np.linalg.LinAlgError as exc:
        raise SynthesisError("the loop is not well posed: I - D22 DK is singular") from exc
    # y = Ei (C2 x + D22 CK xk + D21 w);  u = CK xk + DK y
    Cy = Ei @ np.hstack([p.C2, p.D22 @ CK])
    Dy = Ei @ p.D21
    Cu = np.hstack([np.zeros((p.m2, p.n)), CK]) + DK @ Cy
    Du = DK @ Dy
    Acl = np.block([[p.A, np.zeros((p.n, nk))], [np.zeros((nk, p.n)), AK]])
    Acl = Acl + np.vstack([p.B2 @ Cu, BK @ Cy])
    Bcl = np.vstack([p.B1 + p.B2 @ Du, BK @ Dy])
    Ccl = np.hstack([p.C1, np.zeros((p.p1, nk))]) + p.D12 @ Cu
    Dcl = p.D11 + p.D12 @ Du
    return control.StateSpace(Acl, Bcl, Ccl, Dcl)


# --------------------------------------------------------------------------------------
# Solver seam
# --------------------------------------------------------------------------------------


def _resolve_solver(solver: str, fallback: str | None) -> tuple[str, str | None, str | None]:
    """Check the solver names; return (primary, fallback, reason primary was replaced)."""
    import cvxpy as cp

    known = {s.upper() for s in cp.settings.SOLVERS}
    installed = {s.upper() for s in cp.installed_solvers()}
    name = str(solver).upper()
    fb = None if fallback is None else str(fallback).upper()
    if name not in known:
        raise SynthesisError(
            f"unknown LMI solver '{solver}'; cvxpy knows {sorted(known)}, "
            f"installed here: {sorted(installed)}"
        )
    if fb is not None and fb not in known:
        raise SynthesisError(f"unknown fallback LMI solver '{fallback}'")
    if fb is not None and fb not in installed:
        fb = None
    if name not in installed:
        if name == "CLARABEL" and fb is not None:
            return fb, None, "CLARABEL is not installed"
        raise SynthesisError(
            f"LMI solver '{solver}' is not installed; installed here: {sorted(installed)}"
        )
    if fb == name:
        fb = None
    return name, fb, None


def _solver_options(name: str, rtol: float) -> dict:
    """Solver settings: tight tolerances; one thread (faster than two on these sizes)."""
    if name == "CLARABEL":
        return {"tol_gap_rel": rtol, "tol_gap_abs": rtol, "tol_feas": 1e-9, "max_iter": 300, "max_threads": 1}
    if name == "SCS":
        return {"eps_abs": 1e-8, "eps_rel": max(rtol, 1e-7), "max_iters": 100000}
    return {}


@dataclass
class _SolveLog:
    """Mutable bookkeeping of the solves of one synthesis (not part of the public API)."""

    solver: str
    fallback: str | None
    rtol: float
    solve_time: float = 0.0
    status: str = ""
    fallback_used: bool = False
    fallback_reason: str | None = None

    def solve(self, prob, what: str, rtol: float | None = None, verify=None) -> None:
        """Solve ``prob``; on failure of the primary solver, try the fallback.

        ``verify()``, if given, checks the returned point and gives ``None`` or the reason
        it is not acceptable (a solver can claim "optimal_inaccurate" for garbage).
        """
        import cvxpy as cp

        rtol = self.rtol if rtol is None else rtol
        ok = ("optimal", "optimal_inaccurate")
        attempts = [self.solver] + ([self.fallback] if self.fallback else [])
        errors = []
        for i, name in enumerate(attempts):
            if errors and errors[-1].endswith(": infeasible"):
                break  # a certificate of infeasibility, not a solver failure
            t0 = time.perf_counter()
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)  # "may be inaccurate": judged below
                    prob.solve(solver=name, **_solver_options(name, rtol))
                status = prob.status
            except (cp.error.SolverError, ValueError, ZeroDivisionError) as exc:
                status = f"solver error: {exc}".strip()
            self.solve_time += time.perf_counter() - t0
            if status in ok and verify is not None:
                bad = verify()
                if bad:
                    status = f"{status} but {bad}"
            if status in ok:
                self.status = status
                if i > 0:
                    self.fallback_used = True
                    self.solver = name
                    self.fallback = None
                    self.fallback_reason = f"{attempts[0]} failed on the {what} ({errors[0]})"
                return
            errors.append(f"{name}: {status}")
        if all(e.endswith(": infeasible") or e.endswith(": infeasible_inaccurate") for e in errors):
            raise SynthesisError(f"the {what} is infeasible ({'; '.join(errors)})")
        raise SynthesisError(f"the LMI solver failed on the {what} ({'; '.join(errors)})")


def _sym(M):
    return 0.5 * (M + M.T)


# --------------------------------------------------------------------------------------
# LMIs
# --------------------------------------------------------------------------------------


def _elimination_lmis(p: _Plant, R, S, gamma):
    """The two projected bounded-real LMIs of Gahinet & Apkarian (1994), Theorem 4.3.

    Returns the left-hand sides (cvxpy expressions) that must be negative definite.
    """
    import cvxpy as cp

    N12 = _null_basis(np.hstack([p.B2.T, p.D12.T]))
    N21 = _null_basis(np.hstack([p.C2, p.D21]))
    W12 = sla.block_diag(N12, np.eye(p.m1))
    W21 = sla.block_diag(N21, np.eye(p.p1))
    Ip1, Im1 = np.eye(p.p1), np.eye(p.m1)
    M1 = cp.bmat(
        [
            [p.A @ R + R @ p.A.T, R @ p.C1.T, p.B1],
            [p.C1 @ R, -gamma * Ip1, p.D11],
            [p.B1.T, p.D11.T, -gamma * Im1],
        ]
    )
    M2 = cp.bmat(
        [
            [p.A.T @ S + S @ p.A, S @ p.B1, p.C1.T],
            [p.B1.T @ S, -gamma * Im1, p.D11.T],
            [p.C1, p.D11, -gamma * Ip1],
        ]
    )
    return _sym(W12.T @ M1 @ W12), _sym(W21.T @ M2 @ W21)


def _coupling(R, S, n):
    """``[[R, I], [I, S]]``, positive semidefinite for a full-order controller."""
    import cvxpy as cp

    I = np.eye(n)
    return _sym(cp.bmat([[R, I], [I, S]]))


def _cov_hinf_lmi(p: _Plant, X, Y, Ah, Bh, Ch, Dh, gamma):
    """Change-of-variables bounded-real LMI (Scherer, Gahinet & Chilali 1997, section IV).

    ``X`` is the top-left block of the closed-loop Lyapunov matrix ``X_cl`` and ``Y`` that
    of its inverse (``X = S``, ``Y = R`` of the elimination form).
    """
    import cvxpy as cp

    Ip1, Im1 = np.eye(p.p1), np.eye(p.m1)
    M11 = p.A @ Y + p.B2 @ Ch
    M21 = Ah + (p.A + p.B2 @ Dh @ p.C2).T
    M22 = X @ p.A + Bh @ p.C2
    M31 = (p.B1 + p.B2 @ Dh @ p.D21).T
    M32 = (X @ p.B1 + Bh @ p.D21).T
    M41 = p.C1 @ Y + p.D12 @ Ch
    M42 = p.C1 + p.D12 @ Dh @ p.C2
    M43 = p.D11 + p.D12 @ Dh @ p.D21
    L = cp.bmat(
        [
            [M11 + M11.T, M21.T, M31.T, M41.T],
            [M21, M22 + M22.T, M32.T, M42.T],
            [M31, M32, -gamma * Im1, M43.T],
            [M41, M42, M43, -gamma * Ip1],
        ]
    )
    return _sym(L)


def _cov_region_lmi(p: _Plant, X, Y, Ah, Bh, Ch, Dh, alpha: float):
    """Closed-loop poles in ``Re(s) < -alpha`` (Chilali & Gahinet 1996) with the same X, Y."""
    import cvxpy as cp

    n = p.n
    M11 = p.A @ Y + p.B2 @ Ch + alpha * Y
    M12 = p.A + p.B2 @ Dh @ p.C2 + Ah.T + 2 * alpha * np.eye(n)
    M22 = X @ p.A + Bh @ p.C2 + alpha * X
    return _sym(cp.bmat([[M11 + M11.T, M12], [M12.T, M22 + M22.T]]))


def _split_coupling(X: np.ndarray, Y: np.ndarray):
    """SVD factors ``(U, V, s)`` of ``I - X Y = U diag(s) V'``, so that ``N = U sqrt(s)``
    and ``M = V sqrt(s)`` satisfy ``N M' = I - X Y``.

    The smallest singular value is known to about ``eps * s[0]``; below ``64 eps s[0]`` the
    matrix counts as singular and :class:`SynthesisError` is raised (a full-order
    reconstruction is impossible from this X, Y).
    """
    U, sv, Vh = np.linalg.svd(np.eye(X.shape[0]) - X @ Y)
    if not sv[-1] > 64 * np.finfo(float).eps * max(sv[0], 1.0):
        raise SynthesisError("I - X Y is singular: the controller cannot be reconstructed")
    return U, Vh.T, sv


def _recover_controller(p: _Plant, X, Y, Ah, Bh, Ch, Dh):
    """Controller from the change of variables (Scherer, Gahinet & Chilali 1997, section IV).

    ``X`` is the top-left block of the closed-loop Lyapunov matrix, ``Y`` that of its
    inverse, ``N M' = I - X Y``, and
    ``Ahat = N AK M' + N BK C2 Y + X B2 CK M' + X (A + B2 DK C2) Y``,
    ``Bhat = N BK + X B2 DK``, ``Chat = CK M' + DK C2 Y``, ``Dhat = DK``.
    With the SVD factors of :func:`_split_coupling` the inverses of ``N`` and ``M'`` are
    ``diag(1/sqrt(s)) U'`` and ``V diag(1/sqrt(s))``.
    """
    U, V, sv = _split_coupling(X, Y)
    q = 1.0 / np.sqrt(sv)
    N, M = U * np.sqrt(sv)[None, :], V * np.sqrt(sv)[None, :]
    DK = Dh
    CK = (Ch - DK @ p.C2 @ Y) @ V * q[None, :]
    BK = q[:, None] * (U.T @ (Bh - X @ p.B2 @ DK))
    T = Ah - X @ (p.A + p.B2 @ DK @ p.C2) @ Y - N @ BK @ p.C2 @ Y - X @ p.B2 @ CK @ M.T
    AK = q[:, None] * (U.T @ T @ V) * q[None, :]
    return AK, BK, CK, DK


def _explicit_theta(Psi: np.ndarray, Gam: np.ndarray, Lam: np.ndarray):
    """A solution of ``Psi + Gam Theta Lam + (Gam Theta Lam)' < 0`` in closed form.

    Iwasaki & Skelton (1994), all-solutions formula with ``L = 0`` and ``R^-1 = mu I``:
    ``Theta = -mu Gam' Phi Lam' (Lam Phi Lam')^-1`` with
    ``Phi = (mu Gam Gam' - Psi)^-1 > 0``. A few ``mu`` above the smallest admissible one
    are tried and the most negative result kept.

    Returns
    -------
    Theta : array or None
    lam_max : float
        Largest eigenvalue of the resulting left-hand side (negative on success).
    """
    U, sv, _ = np.linalg.svd(Gam)
    r = int(np.sum(sv > 1e-12 * sv[0]))
    U1, U2 = U[:, :r], U[:, r:]
    T11, T12, T22 = U1.T @ Psi @ U1, U1.T @ Psi @ U2, U2.T @ Psi @ U2
    if T22.size and np.linalg.eigvalsh(T22).max() >= 0:
        return None, np.inf
    Mm = T11 - T12 @ np.linalg.solve(T22, T12.T) if T22.size else T11
    Si = 1.0 / sv[:r]
    mu_min = max(float(np.linalg.eigvalsh(_sym(Si[:, None] * Mm * Si[None, :])).max()), 0.0)
    mu_ref = max(mu_min, 1e-12 * np.abs(Psi).max() / sv[0] ** 2)
    best, best_lam = None, np.inf
    for f in (1.2, 2.0, 5.0, 20.0, 100.0):
        mu = f * mu_ref
        try:
            Phi = np.linalg.inv(_sym(mu * Gam @ Gam.T - Psi))
            LPL = _sym(Lam @ Phi @ Lam.T)
            Theta = -mu * Gam.T @ Phi @ Lam.T @ np.linalg.pinv(LPL, rcond=1e-14, hermitian=True)
        except np.linalg.LinAlgError:
            continue
        GTL = Gam @ Theta @ Lam
        lam = float(np.linalg.eigvalsh(_sym(Psi + GTL + GTL.T)).max())
        if lam < best_lam:
            best, best_lam = Theta, lam
    return best, best_lam


def _half_matrices(p: _Plant, X, Y, Bh, Ch, Dh, gamma, bmat):
    """The two halves of the change-of-variables LMI once ``Ahat`` is eliminated.

    The change-of-variables LMI in the blocks (Y-side n, X-side n, w m1, z p1) contains
    ``Ahat`` only in the (X-side, Y-side) block; by the projection lemma it has a solution
    ``Ahat`` iff both principal sub-blocks without one of the two sides are negative:

    ``H1(Chat, Dhat)``: ``[[AY + YA' + B2 Chat + (.)', B1 + B2 Dhat D21, (C1 Y + D12 Chat)'],
    [., -g I, Dcl'], [., ., -g I]]`` (the state-feedback half) and
    ``H2(Bhat, Dhat)``: ``[[XA + A'X + Bhat C2 + (.)', X B1 + Bhat D21, (C1 + D12 Dhat C2)'],
    [., -g I, Dcl'], [., ., -g I]]`` (the filter half), with
    ``Dcl = D11 + D12 Dhat D21``. Built with ``bmat``: ``np.block`` for numbers, ``cp.bmat`` for cvxpy expressions.
    """
    Ip1, Im1 = np.eye(p.p1), np.eye(p.m1)
    Dcl = p.D11 + p.D12 @ Dh @ p.D21
    M11 = p.A @ Y + p.B2 @ Ch
    B1c = p.B1 + p.B2 @ Dh @ p.D21
    C1y = p.C1 @ Y + p.D12 @ Ch
    H1 = bmat([[M11 + M11.T, B1c, C1y.T], [B1c.T, -gamma * Im1, Dcl.T], [C1y, Dcl, -gamma * Ip1]])
    M22 = X @ p.A + Bh @ p.C2
    XB = X @ p.B1 + Bh @ p.D21
    C1c = p.C1 + p.D12 @ Dh @ p.C2
    H2 = bmat([[M22 + M22.T, XB, C1c.T], [XB.T, -gamma * Im1, Dcl.T], [C1c, Dcl, -gamma * Ip1]])
    return _sym(H1), _sym(H2)


def _a_hat(p: _Plant, X, Y, Bh, Ch, Dh, gamma):
    """The central ``Ahat``: it zeroes the off-diagonal block of the Schur complement.

    ``Ahat = -(A + B2 Dhat C2)' + P2c Pcc^-1 P1c'`` where ``P1c``, ``P2c`` are the rows of
    the two sides against the (w, z) blocks and ``Pcc = [[-g I, Dcl'], [Dcl, -g I]]``.
    """
    Dcl = p.D11 + p.D12 @ Dh @ p.D21
    P1c = np.hstack([p.B1 + p.B2 @ Dh @ p.D21, (p.C1 @ Y + p.D12 @ Ch).T])
    P2c = np.hstack([X @ p.B1 + Bh @ p.D21, (p.C1 + p.D12 @ Dh @ p.C2).T])
    Pcc = np.block([[-gamma * np.eye(p.m1), Dcl.T], [Dcl, -gamma * np.eye(p.p1)]])
    return -(p.A + p.B2 @ Dh @ p.C2).T + P2c @ np.linalg.solve(Pcc, P1c.T)


def _controller_variables_explicit(p: _Plant, X, Y, gamma):
    """``(Ahat, Bhat, Chat, Dhat)`` from X, Y with no solver.

    ``(Chat, Dhat)`` solve the state-feedback half ``H1`` (basic LMI with
    ``Gamma = [B2; 0; D12]``, ``Lambda = [[I, 0, 0], [0, D21, 0]]``), then ``Bhat`` the
    filter half ``H2`` with that ``Dhat`` (``Gamma = [I; 0; 0]``,
    ``Lambda = [C2, D21, 0]``); that is always solvable, as its projection does not depend
    on ``Dhat``. Then :func:`_a_hat`.
    """
    n, m1, m2, p1, p2 = p.n, p.m1, p.m2, p.p1, p.p2
    Z = np.zeros
    Psi1, _ = _half_matrices(p, X, Y, Z((n, p2)), Z((m2, n)), Z((m2, p2)), gamma, np.block)
    Gam1 = np.vstack([p.B2, Z((m1, m2)), p.D12])
    Lam1 = np.block([[np.eye(n), Z((n, m1)), Z((n, p1))], [Z((p2, n)), p.D21, Z((p2, p1))]])
    Th1, lam1 = _explicit_theta(Psi1, Gam1, Lam1)
    if Th1 is None or not lam1 < 0:
        raise SynthesisError("the state-feedback half has no explicit solution")
    Ch, Dh = Th1[:, :n], Th1[:, n:]
    _, Psi2 = _half_matrices(p, X, Y, Z((n, p2)), Ch, Dh, gamma, np.block)
    Gam2 = np.vstack([np.eye(n), Z((m1 + p1, n))])
    Lam2 = np.hstack([p.C2, p.D21, Z((p2, p1))])
    Bh, lam2 = _explicit_theta(Psi2, Gam2, Lam2)
    if Bh is None or not lam2 < 0:
        raise SynthesisError("the filter half has no explicit solution")
    return _a_hat(p, X, Y, Bh, Ch, Dh, gamma), Bh, Ch, Dh


def _controller_variables_sdp(p: _Plant, X, Y, gamma, log: _SolveLog):
    """``(Ahat, Bhat, Chat, Dhat)`` from X, Y through one small SDP (both halves, the
    largest common margin), then :func:`_a_hat`."""
    import cvxpy as cp

    n, m2, p2 = p.n, p.m2, p.p2
    Bh = cp.Variable((n, p2))
    Ch = cp.Variable((m2, n))
    Dh = cp.Variable((m2, p2))
    t = cp.Variable()
    H1, H2 = _half_matrices(p, X, Y, Bh, Ch, Dh, gamma, cp.bmat)
    cons = [H1 << -t * np.eye(H1.shape[0]), H2 << -t * np.eye(H2.shape[0]), t <= gamma]
    log.solve(cp.Problem(cp.Maximize(t), cons), f"controller LMI at gamma = {gamma:.6g}", rtol=1e-6)
    if t.value is None or not t.value > 0:
        raise SynthesisError(f"the controller LMI has no strict solution at gamma = {gamma:.6g}")
    Bv, Cv, Dv = Bh.value, Ch.value, Dh.value
    return _a_hat(p, X, Y, Bv, Cv, Dv, gamma), Bv, Cv, Dv


def _centre_sdp(p: _Plant, gamma, log: _SolveLog, tau: float):
    """X, Y and the controller variables at ``gamma``: the analytic centre (zero
    objective) of both halves and the coupling, with ``trace(X + Y) <= tau``."""
    import cvxpy as cp

    n, m2, p2 = p.n, p.m2, p.p2
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Bh = cp.Variable((n, p2))
    Ch = cp.Variable((m2, n))
    Dh = cp.Variable((m2, p2))
    H1, H2 = _half_matrices(p, X, Y, Bh, Ch, Dh, gamma, cp.bmat)
    cons = [H1 << 0, H2 << 0, _coupling(Y, X, n) >> 0, cp.trace(X) + cp.trace(Y) <= tau]
    log.solve(cp.Problem(cp.Minimize(0), cons), f"centring problem at gamma = {gamma:.6g}", rtol=1e-6)
    Xv, Yv = _sym(X.value), _sym(Y.value)
    Bv, Cv, Dv = Bh.value, Ch.value, Dh.value
    return Xv, Yv, (_a_hat(p, Xv, Yv, Bv, Cv, Dv, gamma), Bv, Cv, Dv)


# --------------------------------------------------------------------------------------
# Stages
# --------------------------------------------------------------------------------------


def _margin(p: _Plant) -> float:
    """Strictness margin of the LMIs, relative to the size of the (balanced) data."""
    sizes = [np.abs(M).max() for M in (p.A, p.B1, p.B2, p.C1, p.C2, p.D11, p.D12, p.D21) if M.size]
    return 1e-9 * max(1.0, *sizes)


def _elimination_residual(p: _Plant, R, S, gamma) -> float:
    """Worst violation of the elimination LMIs at ``(R, S, gamma)``, relative to the size
    of their entries (0 when they hold)."""
    import cvxpy as cp

    L1, L2 = _elimination_lmis(p, cp.Constant(R), cp.Constant(S), gamma)
    C = np.block([[R, np.eye(p.n)], [np.eye(p.n), S]])
    worst = 0.0
    for Mx, sign in ((L1.value, 1.0), (L2.value, 1.0), (C, -1.0)):
        lam = np.linalg.eigvalsh(_sym(sign * Mx)).max()
        worst = max(worst, lam / max(1.0, np.abs(Mx).max()))
    return worst


def _elimination_optimum(p: _Plant, log: _SolveLog):
    """Stage 1: the minimal gamma of the elimination LMIs; returns ``(gamma, R, S)``."""
    import cvxpy as cp

    n, eps = p.n, _margin(p)
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    L1, L2 = _elimination_lmis(p, R, S, g)
    cons = [
        L1 << -eps * np.eye(L1.shape[0]),
        L2 << -eps * np.eye(L2.shape[0]),
        _coupling(R, S, n) >> 0,
        g >= 0,
    ]

    def verify():
        if R.value is None or g.value is None:
            return "returned no point"
        bad = _elimination_residual(p, _sym(R.value), _sym(S.value), float(g.value))
        return f"the LMIs are violated by {bad:.2g} (relative)" if bad > 1e-6 else None

    log.solve(cp.Problem(cp.Minimize(g), cons), "optimal-level problem (elimination LMIs)", verify=verify)
    return float(g.value), _sym(R.value), _sym(S.value)


def _solution_balancing(R: np.ndarray, S: np.ndarray):
    """State transformation ``T`` that makes ``T^-1 R T^-T = T' S T = Sigma`` diagonal.

    ``Sigma^2`` are the eigenvalues of ``R S`` (>= 1 by the coupling constraint); returns
    ``(T, diag(Sigma))``. This is the balancing of balanced truncation applied to the LMI
    solution: both unknowns get the same, square-rooted, spread.
    """
    lam, V = np.linalg.eigh(_sym(R))
    floor = 1e-12 * max(lam.max(), 1e-300)
    Lr = V * np.sqrt(np.clip(lam, floor, None))[None, :]
    sig2, U = np.linalg.eigh(_sym(Lr.T @ S @ Lr))
    sig = np.sqrt(np.clip(sig2, 1e-24 * max(sig2.max(), 1e-300), None))
    return (Lr @ U) / np.sqrt(sig)[None, :], sig


def _elimination_margins(p: _Plant, R, S, gamma) -> tuple[float, float]:
    """``-lambda_max`` of the two elimination LMIs at ``(R, S, gamma)`` (> 0: strict)."""
    import cvxpy as cp

    L1, L2 = _elimination_lmis(p, cp.Constant(R), cp.Constant(S), gamma)
    return -float(np.linalg.eigvalsh(L1.value).max()), -float(np.linalg.eigvalsh(L2.value).max())


def _strictify(p: _Plant, R, S, gamma):
    """Make the coupling of an optimal-level solution strict, for reuse at ``gamma``.

    At ``gamma`` above the optimum the two elimination LMIs hold with margins ``m1, m2``.
    ``R + dR I`` and ``S + dS I`` push ``[R, I; I, S]`` away from singular (so that
    ``I - S R`` can be inverted). The steps start at ``dR = m1 / (2|A| + 2|C1|)`` and
    ``dS = m2 / (2|A| + 2|B1|)`` times 1000 and are divided by 10 until both LMIs keep
    at least half their margin (the first factor 1 is safe by the triangle inequality;
    the larger ones are tried because that bound is usually very pessimistic). Raises
    :class:`SynthesisError` when ``(R, S)`` cannot be reused (no margin, or a coupling that
    is violated rather than tight).
    """
    m1, m2 = _elimination_margins(p, R, S, gamma)
    if not (m1 > 0 and m2 > 0):
        raise SynthesisError(f"the optimal-level solution is not strictly feasible at gamma = {gamma:.6g}")
    nA = np.linalg.norm(p.A, 2)
    dR0 = m1 / (2 * nA + 2 * np.linalg.norm(p.C1, 2) + 1e-300)
    dS0 = m2 / (2 * nA + 2 * np.linalg.norm(p.B1, 2) + 1e-300)
    for f in (1e3, 1e2, 1e1, 1.0, 0.25):
        R1, S1 = R + f * dR0 * np.eye(p.n), S + f * dS0 * np.eye(p.n)
        k1, k2 = _elimination_margins(p, R1, S1, gamma)
        if k1 >= 0.5 * m1 and k2 >= 0.5 * m2:
            break
    else:
        raise SynthesisError("no strict perturbation of the optimal-level solution was found")
    _, sig = _solution_balancing(R1, S1)
    if not sig.min() > 1.0 + 1e-9:
        raise SynthesisError("the coupling [R, I; I, S] of the optimal-level solution is violated")
    return R1, S1


def _io_scaling(p: _Plant):
    """Scalings of u and y (free: they do not change the achievable level) that give the
    columns of [B2; D12] and the rows of [C2, D21] unit norm."""
    su = np.linalg.norm(np.vstack([p.B2, p.D12]), axis=0)
    sy = np.linalg.norm(np.hstack([p.C2, p.D21]), axis=1)
    su = 1.0 / np.where(su > 0, su, 1.0)
    sy = 1.0 / np.where(sy > 0, sy, 1.0)
    return su, sy


def _change_of_variables(p: _Plant, log: _SolveLog, alpha: float | None, gamma_fixed: float | None, tau: float):
    """Dense formulation: X, Y and the controller variables together, optionally with the
    pole region ``Re(s) < -alpha``.

    Minimizes gamma (``gamma_fixed=None``), or at ``gamma_fixed`` finds the analytic
    centre (with ``trace(X + Y) <= tau``). Returns ``(gamma, thunk)`` where ``thunk()``
    reconstructs the controller from the solution (it may raise when the coupling is
    singular at the optimum)."""
    import cvxpy as cp

    n, m2, p2 = p.n, p.m2, p.p2
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Ah = cp.Variable((n, n))
    Bh = cp.Variable((n, p2))
    Ch = cp.Variable((m2, n))
    Dh = cp.Variable((m2, p2))
    eps = _margin(p)
    g = cp.Variable() if gamma_fixed is None else gamma_fixed
    L = _cov_hinf_lmi(p, X, Y, Ah, Bh, Ch, Dh, g)
    cons = [L << -eps * np.eye(L.shape[0]), _coupling(Y, X, n) >> 0]
    if alpha is not None:
        Lr = _cov_region_lmi(p, X, Y, Ah, Bh, Ch, Dh, alpha)
        cons.append(Lr << -eps * np.eye(2 * n))
    if gamma_fixed is None:
        prob = cp.Problem(cp.Minimize(g), cons + [g >= 0])
        log.solve(prob, "optimal-level problem (change-of-variables LMIs)")
        g_out = float(g.value)
    else:
        cons.append(cp.trace(X) + cp.trace(Y) <= tau)
        prob = cp.Problem(cp.Minimize(0), cons)
        log.solve(prob, f"change-of-variables problem at gamma = {gamma_fixed:.6g}", rtol=1e-6)
        g_out = gamma_fixed
    vals = [_sym(X.value), _sym(Y.value), Ah.value, Bh.value, Ch.value, Dh.value]
    return g_out, lambda: _recover_controller(p, *vals)


def _absorb_d22(AK, BK, CK, DK, D22):
    """Controller for the plant with D22 from one designed for D22 = 0.

    With ``y0 = y - D22 u`` and ``u = K0 y0`` the loop is ``u = K0 (I + D22 K0)^-1 y``
    (Zhou, Doyle & Glover 1996, section 17.2, "removing D22").
    """
    if not np.any(D22):
        return AK, BK, CK, DK
    Z = np.eye(DK.shape[0]) + DK @ D22
    try:
        Zi = np.linalg.inv(Z)
    except np.linalg.LinAlgError as exc:
        raise SynthesisError("I + DK D22 is singular: the loop with D22 is not well posed") from exc
    CKn = Zi @ CK
    DKn = Zi @ DK
    AKn = AK - BK @ D22 @ CKn
    BKn = BK @ (np.eye(D22.shape[0]) - D22 @ DKn)
    return AKn, BKn, CKn, DKn


def _design_margins(gamma_margin: float) -> list[float]:
    """Levels tried for the controller, as ratios to the optimum: the asked one first."""
    return sorted({gamma_margin, max(gamma_margin, 1.05), max(gamma_margin, 1.2), max(gamma_margin, 1.5)})


def _attempts(pole_region):
    """Reconstruction routes, cheapest first."""
    if pole_region is not None:
        return ("change-of-variables-optimum", "change-of-variables")
    return ("explicit", "controller-sdp", "centring-sdp")


# --------------------------------------------------------------------------------------
# Public entry points
# --------------------------------------------------------------------------------------


def hinfsyn_lmi(
    P,
    nmeas: int,
    ncon: int,
    *,
    solver: str = "CLARABEL",
    fallback: str | None = _FALLBACK_SOLVER,
    gamma_tol: float = 1e-7,
    gamma_margin: float = DEFAULT_GAMMA_MARGIN,
    gamma: float | None = None,
    pole_region: float | None = None,
    balance: bool = True,
):
    """H-infinity output-feedback synthesis by LMIs (Gahinet & Apkarian 1994).

    Same call as :func:`control.hinfsyn`: ``P`` has inputs ``[w; u]`` and outputs
    ``[z; y]``; the last ``ncon`` inputs are controls and the last ``nmeas`` outputs are
    measurements. The controller is ``u = K y`` (the lower LFT
    ``P11 + P12 K (I - P22 K)^-1 P21``, as in :func:`control.hinfsyn` and
    :meth:`control.StateSpace.lft`).

    Parameters
    ----------
    P : control.StateSpace
        Continuous-time generalized plant. ``D22`` may be non-zero. ``A`` may have
        eigenvalues on the imaginary axis (integrators), as long as ``(A, B2)`` is
        stabilizable and ``(C2, A)`` detectable.
    nmeas : int
        Number of measurements (inputs of K).
    ncon : int
        Number of controls (outputs of K).
    solver : str
        cvxpy solver for the semidefinite programs, ``"CLARABEL"`` by default.
    fallback : str or None
        Solver tried when ``solver`` fails (``"SCS"``), or when the default Clarabel is
        not installed. ``None``: no fallback.
    gamma_tol : float
        Relative duality-gap tolerance of the optimal-level problem.
    gamma_margin : float
        The controller is built at ``gamma_design = gamma_margin * gamma_opt`` (default
        1.02) so that its closed loop keeps a numerical margin; the achieved norm lies in
        ``[gamma_opt, gamma_design]``. If no controller passes the closed-loop check at
        that level, 1.05, 1.2 and 1.5 are tried in turn (the report says which was used).
    gamma : float, optional
        Sub-optimal synthesis: skip the minimization and build a controller at this
        level; :class:`~urvm.errors.SynthesisError` if none exists.
    pole_region : float, optional
        ``alpha >= 0``: also require the closed-loop poles to satisfy ``Re(s) < -alpha``
        (Chilali & Gahinet 1996). Uses the larger change-of-variables formulation, with
        one Lyapunov matrix for both constraints (so gamma is an upper bound).
    balance : bool
        Scale the plant before handing it to the solver (recommended): a diagonal state
        balancing and unit-norm control and measurement channels first, then the
        balancing of the first LMI solution.

    Returns
    -------
    K : control.StateSpace
        Full-order controller (``P.nstates`` states), input y, output u.
    CL : control.StateSpace
        Closed loop from w to z, states [plant; controller].
    gamma : float
        H-infinity norm of ``CL``, computed from the closed loop.
    report : SynthesisReport

    Raises
    ------
    SynthesisError
        Bad dimensions, an unstabilizable or undetectable plant (naming the mode), an
        unknown or missing solver, an infeasible level, a solver failure, or a controller
        that fails the closed-loop check at every level tried.

    Examples
    --------
    The test problem of python-control's ``robust_test.py``, where the measurement
    ``y = x + w`` lets an observer cancel ``w`` exactly (optimal level 0):

    >>> import control
    >>> P = control.ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]])
    >>> K, CL, gam, rep = hinfsyn_lmi(P, 1, 1)
    >>> bool(rep.max_pole_real < 0), bool(gam < 1e-3)
    (True, True)
    """
    t_start = time.perf_counter()
    p0 = _partition(P, nmeas, ncon)
    if not gamma_margin >= 1.0:
        raise SynthesisError(f"gamma_margin = {gamma_margin} must be >= 1")
    if pole_region is not None and not pole_region >= 0:
        raise SynthesisError(f"pole_region = {pole_region} must be >= 0 (Re(s) < -alpha)")
    if gamma is not None and not gamma > 0:
        raise SynthesisError(f"gamma = {gamma} must be positive")
    _check_plant(p0)
    primary, fb, reason = _resolve_solver(solver, fallback)
    log = _SolveLog(solver=primary, fallback=fb, rtol=gamma_tol)
    if reason is not None:
        log.fallback_used, log.fallback_reason = True, reason

    p, su, sy = _scaled_design_plant(p0, balance)
    n = p.n

    # Stage 1: the optimal level, then the states in which that solution is balanced.
    g_opt, R0, S0 = _elimination_optimum(p, log)
    _check_level(gamma, g_opt, None)
    T, _ = _solution_balancing(R0, S0)
    if balance:
        p = p.transform(T)
        Ti = np.linalg.inv(T)
        R0, S0 = _sym(Ti @ R0 @ Ti.T), _sym(T.T @ S0 @ T)
    tau = 20.0 * (np.trace(R0) + np.trace(S0))
    n_vars = n * (n + 1) + 1
    formulation, from_optimum = "elimination", None
    if pole_region is not None:
        formulation = "change-of-variables"
        n_vars += n * n + n * p.p2 + p.m2 * n + p.m2 * p.p2
        g_opt, from_optimum = _change_of_variables(p, log, pole_region, None, tau)
        _check_level(gamma, g_opt, pole_region)

    def build(route: str, g_design: float):
        """Controller matrices of the design plant by one reconstruction route."""
        if route in ("explicit", "controller-sdp"):
            R1, S1 = _strictify(p, R0, S0, g_design)
            if route == "explicit":
                return _recover_controller(p, S1, R1, *_controller_variables_explicit(p, S1, R1, g_design))
            return _recover_controller(p, S1, R1, *_controller_variables_sdp(p, S1, R1, g_design, log))
        if route == "centring-sdp":
            X, Y, hat = _centre_sdp(p, g_design, log, tau)
            return _recover_controller(p, X, Y, *hat)
        if route == "change-of-variables-optimum":
            return from_optimum()
        return _change_of_variables(p, log, pole_region, g_design, tau)[1]()

    failures = []
    for mg in [gamma / g_opt] if gamma is not None else _design_margins(gamma_margin):
        g_design = mg * g_opt
        for route in _attempts(pole_region):
            try:
                AK, BK, CK, DK = build(route, g_design)
            except (SynthesisError, np.linalg.LinAlgError) as exc:
                failures.append(f"{route} at {mg:g} x gamma_opt: {exc}")
                continue
            # Undo the u / y scalings, then D22.
            BK, CK, DK = BK * sy[None, :], su[:, None] * CK, su[:, None] * DK * sy[None, :]
            K = control.StateSpace(*_absorb_d22(AK, BK, CK, DK, p0.D22))
            CL, slow, g_cl, w_pk, bad = _judge(P, K, nmeas, ncon, g_design, pole_region)
            if bad:
                failures.append(f"{route} at {mg:g} x gamma_opt: {bad}")
                continue
            report = SynthesisReport(
                solver=log.solver,
                status=log.status,
                solve_time=log.solve_time,
                total_time=time.perf_counter() - t_start,
                order=K.nstates,
                n_lmi_variables=n_vars,
                formulation=formulation,
                reconstruction=route,
                gamma_opt=g_opt,
                gamma_design=g_design,
                gamma=g_cl,
                peak_frequency=w_pk,
                max_pole_real=slow.real,
                slowest_pole=slow,
                fallback_used=log.fallback_used,
                fallback_reason=log.fallback_reason,
                failed_condition="; ".join(failures) or None,
                pole_region=pole_region,
            )
            return K, CL, g_cl, report
    raise SynthesisError("no controller passed the closed-loop check: " + "; ".join(failures))


def _scaled_design_plant(p0: _Plant, balance: bool):
    """The plant the LMIs are solved on: D22 = 0, unit-norm control and measurement
    channels, balanced states. Returns ``(p, su, sy)`` with ``u = su * u_new`` and
    ``y_new = sy * y``; the level is the same as that of ``p0``."""
    p = _Plant(p0.A, p0.B1, p0.B2, p0.C1, p0.C2, p0.D11, p0.D12, p0.D21, np.zeros_like(p0.D22))
    su, sy = np.ones(p.m2), np.ones(p.p2)
    if balance:
        su, sy = _io_scaling(p)
        p = p.scale_io(su, sy)
        t = balance_states(p.A, np.hstack([p.B1, p.B2]), np.vstack([p.C1, p.C2]))
        p = p.transform(np.diag(t))
    return p, su, sy


def _check_level(gamma, g_opt: float, pole_region) -> None:
    """Raise when a requested sub-optimal level is below the optimal one."""
    if gamma is None or gamma >= g_opt * (1 - 1e-6):
        return
    where = "" if pole_region is None else f" with the poles in Re(s) < -{pole_region}"
    raise SynthesisError(
        f"no controller achieves gamma = {gamma:.6g}{where}: the optimal level is {g_opt:.6g} "
        "(the bounded-real LMIs are infeasible below it)"
    )


def _judge(P, K, nmeas: int, ncon: int, g_design: float, pole_region):
    """Closed-loop check of a candidate controller on the original plant.

    Returns ``(CL, slowest_pole, gamma, peak_frequency, failure)``; ``failure`` is
    ``None`` when the loop is internally stable, inside the pole region if any, and its
    H-infinity norm is at most the design level.
    """
    CL = closed_loop(P, K, nmeas, ncon)
    poles = np.linalg.eigvals(CL.A)
    slow = complex(poles[np.argmax(poles.real)])
    if not slow.real < 0:
        return CL, slow, np.inf, np.nan, f"the closed loop is unstable (pole at {slow:.4g})"
    if pole_region is not None and not slow.real < -pole_region * (1 - 1e-6):
        return CL, slow, np.nan, np.nan, f"pole {slow:.4g} is outside Re(s) < -{pole_region}"
    g_cl, w_pk = hinf_norm(CL)
    if not g_cl <= g_design * (1 + 1e-3):
        return CL, slow, g_cl, w_pk, f"the closed-loop norm {g_cl:.6g} exceeds the design level {g_design:.6g}"
    return CL, slow, g_cl, w_pk, None


def reduce_controller(K, order: int, P=None, nmeas: int | None = None, ncon: int | None = None):
    """Balanced truncation of a stable controller, with the level after reduction.

    Parameters
    ----------
    K : control.StateSpace
        Controller; its unstable part (if any) is kept whole.
    order : int
        Number of states to keep.
    P : control.StateSpace, optional
        Generalized plant; with ``nmeas`` and ``ncon``, the closed-loop norm of the reduced
        controller is computed.

    Returns
    -------
    Kr : control.StateSpace
        Reduced controller.
    gamma : float or None
        H-infinity norm of the closed loop with ``Kr`` (``inf`` if it does not stabilize),
        ``None`` when ``P`` is not given.
    """
    A, B, C, D = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    n = A.shape[0]
    if not (0 <= order <= n):
        raise SynthesisError(f"order = {order} must be in 0 .. {n}")
    # Split into stable (Re < 0) and the rest by an ordered real Schur form.
    T, Z, n_s = sla.schur(A, output="real", sort="lhp")
    if n_s < n:
        # Decouple the blocks: solve T11 Q - Q T22 + T12 = 0.
        T11, T12, T22 = T[:n_s, :n_s], T[:n_s, n_s:], T[n_s:, n_s:]
        Q = sla.solve_sylvester(T11, -T22, -T12)
        V = Z @ np.block([[np.eye(n_s), Q], [np.zeros((n - n_s, n_s)), np.eye(n - n_s)]])
        Vi = np.linalg.inv(V)
        Ab, Bb, Cb = Vi @ A @ V, Vi @ B, C @ V
        As, Bs, Cs = Ab[:n_s, :n_s], Bb[:n_s], Cb[:, :n_s]
        Au, Bu, Cu = Ab[n_s:, n_s:], Bb[n_s:], Cb[:, n_s:]
    else:
        As, Bs, Cs = A, B, C
        Au, Bu, Cu = np.zeros((0, 0)), np.zeros((0, B.shape[1])), np.zeros((C.shape[0], 0))
    n_u = Au.shape[0]
    if order < n_u:
        raise SynthesisError(f"K has {n_u} unstable modes; order = {order} cannot keep them")
    k = order - n_u
    if As.shape[0] > 0:
        Wc = sla.solve_continuous_lyapunov(As, -Bs @ Bs.T)
        Wo = sla.solve_continuous_lyapunov(As.T, -Cs.T @ Cs)
        Lc = _psd_factor(Wc)
        Lo = _psd_factor(Wo)
        U, hsv, Vh = np.linalg.svd(Lo.T @ Lc)
        k = min(k, int(np.sum(hsv > 1e-14 * max(hsv[0], 1e-300))))
        s = hsv[:k] ** -0.5
        Tl = (Lo @ U[:, :k]) * s[None, :]
        Tr = (Lc @ Vh[:k].T) * s[None, :]
        Ar, Br, Cr = Tl.T @ As @ Tr, Tl.T @ Bs, Cs @ Tr
    else:
        Ar, Br, Cr = np.zeros((0, 0)), np.zeros((0, B.shape[1])), np.zeros((C.shape[0], 0))
    Kr = control.StateSpace(
        sla.block_diag(Ar, Au), np.vstack([Br, Bu]), np.hstack([Cr, Cu]), D
    )
    if P is None:
        return Kr, None
    CL = closed_loop(P, Kr, nmeas, ncon)
    return Kr, hinf_norm(CL)[0]


def _psd_factor(W: np.ndarray) -> np.ndarray:
    """``L`` with ``L L' = W`` for a symmetric positive semidefinite ``W``."""
    lam, V = np.linalg.eigh(_sym(W))
    return V * np.sqrt(np.clip(lam, 0.0, None))[None, :]
