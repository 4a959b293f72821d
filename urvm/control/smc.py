"""MIMO sliding-mode station keeping (the paper's section 3.1, Eq. 5-7; Antonelli 2014, ch. 6).

Sliding variable and reference velocity (Eq. 5-6)::

    r = Upsilon [R_NB^T e1; e2],   s = r - nu,   e1 = eta1_d - eta1 (m),  e2 = eta2_d - eta2 (rad, ZYX)

Control law (Eq. 7)::

    tau = K_D s + M^ r_dot + (C^(nu) + D^(nu)) r + g^(eta) + K_s sat(s / Phi)

with ``r_dot = Upsilon [-omega x (R^T e1) - nu1; -T(Theta) omega]`` computed analytically from
``eta_dot = J(eta) nu`` (the set-point is constant). ``B^dagger`` of Eq. 7 is applied by the
actuator: the controller returns the body wrench ``B u`` (a
:class:`~urvm.actuators.thrusters.ThrusterArray` allocates it with the pseudo-inverse; the
paper's wrench at the centre of mass is ``B = I``).

``K_s I`` is recomputed at every step from the SVD bound of the model-error terms
(docs/controllers.md, "The K_s bound")::

    rho_M = beta_A sigma(M^_A) (||r_dot|| + sqrt(3) ||nu|| ||r||) + beta_D sigma(D^(nu)) ||r||
          >= ||dM r_dot + dC r + dD r + dg||

``sigma`` the largest singular value (``sigma(M^_A)`` once at construction, ``sigma(D^(nu))``
every step), ``beta = eps / (1 - eps)`` for a relative model error ``eps``. Two readings of the
paper's "K_s is updated using SVD ... so that the convergence condition given in [17] is
guaranteed" (``switching_bound=``):

* ``"literal"``: ``K_s = rho_M``, Antonelli's convergence condition ``lambda_min(K_s) >= ||model
  error terms||`` and nothing else; outside the boundary layer ``dV/dt <= -s^T (K_D + D) s``
  (Antonelli 2006, section 7.6.1);
* ``"robust-bound"`` (default): ``K_s = rho_M + d_bar + eta_margin``, with ``d_bar`` the bound of
  the coupling the frozen-arm model leaves out, so that with the coupling
  ``dV/dt <= -s^T K_D s - eta_margin ||s||``.

``sat`` is the vector saturation ``s / max(||s||, Phi)``: outside the boundary layer
``||s|| > Phi`` it is the unit vector of ``s``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg.lapack import dsyevd as _dsyevd

from urvm.control.base import Measurement
from urvm.control.vehicle_model import VehicleModel, coriolis_restoring
from urvm.errors import ControllerError
from urvm.spatial import quat_rotation_entries

__all__ = ["SlidingModeController", "PAPER_GAINS", "DEFAULT_UNCERTAINTY", "DEFAULT_ETA_MARGIN", "SWITCHING_BOUNDS",
           "as_gain_matrix"]

#: The paper's section 4.2: Upsilon = 0.5 I, K_D = 10 I, Phi = 0.2.
PAPER_GAINS = {"upsilon": 0.5, "K_D": 10.0, "phi": 0.2}

#: Relative model error the switching gain covers by default: the paper's 20 % (section 4.1).
DEFAULT_UNCERTAINTY = 0.2

#: Reaching margin of the ``"robust-bound"`` switching gain, N (not in the paper).
DEFAULT_ETA_MARGIN = 10.0

#: The readings of the switching gain K_s (docs/controllers.md, "The K_s bound"): the SVD bound
#: of the model-error terms alone (Antonelli's convergence condition), or that bound plus a
#: coupling bound and a reaching margin.
SWITCHING_BOUNDS = ("literal", "robust-bound")

_SQRT3 = math.sqrt(3.0)
_TWO_PI = 2.0 * math.pi


def as_gain_matrix(value, name: str) -> np.ndarray:
    """A 6 x 6 positive definite gain from a scalar, six diagonal values or a matrix.

    Raises
    ------
    ControllerError
        If the gain (its symmetric part) is not positive definite, naming ``name``.
    """
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        G = float(arr) * np.eye(6)
    elif arr.shape == (6,):
        G = np.diag(arr)
    elif arr.shape == (6, 6):
        G = arr.copy()
    else:
        raise ControllerError(f"{name} must be a scalar, 6 values or a 6 x 6 matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(G)):
        raise ControllerError(f"{name} must be finite")
    lam = np.linalg.eigvalsh(0.5 * (G + G.T))
    if lam[0] <= 0:
        raise ControllerError(f"{name} must be positive definite; its smallest eigenvalue is {lam[0]:.4g}")
    return G


def _diag_or_matrix(G: np.ndarray) -> list:
    """A gain as JSON-ready numbers: its diagonal if it is diagonal, else its rows."""
    return np.diag(G).tolist() if np.array_equal(G, np.diag(np.diag(G))) else G.tolist()


class SlidingModeController:
    """The paper's MIMO sliding-mode controller with the SVD-updated switching gain.

    Parameters
    ----------
    model : VehicleModel
        The controller's (imperfect) model.
    dt : float
        Control period, s.
    upsilon : scalar, (6,) or (6, 6)
        Bandwidth of the sliding surface, 1/s (the paper: 0.5). Positive definite.
    K_D : scalar, (6,) or (6, 6)
        Dissipative gain, N s/m and N m s/rad (the paper: 10). Positive definite.
    phi : float
        Boundary-layer thickness on ``||s||`` (m/s and rad/s together; the paper: 0.2).
    switching_bound : {"robust-bound", "literal"}
        What ``K_s`` bounds. ``"literal"``: the SVD bound of the model-error terms alone, the
        convergence condition of Antonelli (the paper's [17]) that section 4.2 names; no coupling
        bound, no margin. ``"robust-bound"`` (default): that bound plus ``d_bar`` and ``eta_margin``.
    eta_margin : float, optional
        Reaching margin ``eta`` of ``dV/dt <= -eta ||s||``, N (default 10 for ``"robust-bound"``;
        ``"literal"`` takes none: ``None`` or 0).
    uncertainty : float or (float, float), optional
        Relative errors ``(eps_A, eps_D)`` of the model's added mass and damping that ``K_s``
        must cover. Default: the paper's 20 % (section 4.1). A design assumption: it does not
        depend on how far off the model really is (the designer does not know that); ``0``
        trusts the model.
    disturbance_bound : float, optional
        Bound ``d_bar`` of the wrench the frozen-arm model leaves out (the arm's motion, the
        pilot), N and N m together. Default: ``model.arm_restoring_bound + ||tau_joint||``
        at each step (the arms' restoring change plus the pilot's joint torques, which react
        on the vehicle); ``"literal"`` takes none (``None`` or 0).
    eta_d : (6,) array, optional
        Set-point pose (m, rad); default the origin, level.

    Examples
    --------
    >>> import urvm
    >>> from urvm.control.vehicle_model import VehicleModel
    >>> plant = urvm.load_system("paper")
    >>> smc = SlidingModeController(VehicleModel.from_system(plant.scaled(added_mass=1.2, damping=1.2)), dt=0.02)
    >>> float(smc.K_D[0, 0]), smc.phi
    (10.0, 0.2)
    """

    name = "smc"

    def __init__(
        self,
        model: VehicleModel,
        dt: float = 0.02,
        *,
        upsilon=PAPER_GAINS["upsilon"],
        K_D=PAPER_GAINS["K_D"],
        phi: float = PAPER_GAINS["phi"],
        eta_margin: float | None = None,
        uncertainty=None,
        disturbance_bound: float | None = None,
        eta_d=None,
        switching_bound: str = "robust-bound",
    ):
        if not (np.isfinite(dt) and dt > 0):
            raise ControllerError(f"dt must be a positive number of seconds, got {dt}")
        self.model = model
        self.dt = float(dt)
        self.upsilon = as_gain_matrix(upsilon, "upsilon")
        self.K_D = as_gain_matrix(K_D, "K_D")
        if not (np.isfinite(phi) and phi > 0):
            raise ControllerError(f"phi (the boundary layer) must be positive, got {phi}")
        if switching_bound not in SWITCHING_BOUNDS:
            raise ControllerError(f"switching_bound must be one of {', '.join(SWITCHING_BOUNDS)}, got {switching_bound!r}")
        self.switching_bound = switching_bound
        if eta_margin is None:
            eta_margin = DEFAULT_ETA_MARGIN if switching_bound == "robust-bound" else 0.0
        if not (np.isfinite(eta_margin) and eta_margin >= 0):
            raise ControllerError(f"eta_margin must be non-negative, got {eta_margin}")
        if switching_bound == "literal":
            # Antonelli's condition bounds the model-error terms only: a margin or a coupling
            # bound would be the other reading, so asking for one here is a contradiction.
            if eta_margin != 0 or (disturbance_bound is not None and disturbance_bound != 0):
                raise ControllerError(
                    "switching_bound='literal' is the SVD bound of the model-error terms alone: "
                    f"it takes no eta_margin (got {eta_margin}) and no disturbance_bound (got {disturbance_bound}); "
                    "use switching_bound='robust-bound' for those"
                )
            disturbance_bound = 0.0
        self.phi = float(phi)
        self.eta_margin = float(eta_margin)
        if uncertainty is None:
            uncertainty = (DEFAULT_UNCERTAINTY, DEFAULT_UNCERTAINTY)
        elif np.ndim(uncertainty) == 0:
            uncertainty = (float(uncertainty), float(uncertainty))
        eps_A, eps_D = (abs(float(u)) for u in uncertainty)
        if eps_A >= 1 or eps_D >= 1:
            raise ControllerError(f"uncertainty must be below 1 (100 %), got {uncertainty}")
        # The model is the true value times (1 + e) with |e| <= eps, so
        # |true - model| = |e / (1 + e)| |model| <= eps / (1 - eps) |model|.
        self.beta_A = eps_A / (1.0 - eps_A)
        self.beta_D = eps_D / (1.0 - eps_D)
        if disturbance_bound is not None and not (np.isfinite(disturbance_bound) and disturbance_bound >= 0):
            raise ControllerError(f"disturbance_bound must be a non-negative number, got {disturbance_bound}")
        self.disturbance_bound = None if disturbance_bound is None else float(disturbance_bound)
        self.eta_d = np.zeros(6) if eta_d is None else np.asarray(eta_d, dtype=float).copy()
        if self.eta_d.shape != (6,):
            raise ControllerError(f"eta_d must have 6 values, got shape {self.eta_d.shape}")

        # Constants of the per-step path.
        self._M = np.ascontiguousarray(model.M)
        self._sigma_A = float(np.linalg.svd(model.M_A, compute_uv=False)[0]) if np.any(model.M_A) else 0.0
        diag_ups = np.allclose(self.upsilon, np.diag(np.diag(self.upsilon)))
        self._ups_list = np.diag(self.upsilon).tolist() if diag_ups else None
        self._A = np.ascontiguousarray(model.A_quad)
        n_e = self._A.shape[0] // 6
        blocks = model.Dq_blocks
        diagonal = all(np.allclose(b, np.diag(np.diag(b))) for b in blocks) and not model.has_lfs
        self._dq_diag = np.concatenate([np.diag(b) for b in blocks]) if (n_e and diagonal) else None
        self._D_lin = np.ascontiguousarray(model.D_lin, dtype=float)  # as it is: D_lin may couple axes unsymmetrically
        self._symmetric_D = diagonal and np.allclose(model.D_lin, model.D_lin.T)
        # D_q(nu) = sum_k w_k a_k a_k^T over the rows a_k of A (w = d_q |A nu|): one product
        # with the precomputed outer products P[k] = vec(a_k a_k^T).
        self._P = np.einsum("ki,kj->kij", self._A, self._A).reshape(-1, 36) if self._dq_diag is not None else None
        # The compiled step (urvm/control/_smc_kernel.py) for the common case; the gains and the
        # model are read here, once: a controller is configured at construction.
        self._kernel = None
        if self._ups_list is not None and self._dq_diag is not None and self._symmetric_D and _smc_kernel() is not None:
            params = np.array([self.beta_A, self._sigma_A, self.beta_D, self.eta_margin, self.phi, float(model.net_weight),
                               -1.0 if self.disturbance_bound is None else self.disturbance_bound,
                               float(model.arm_restoring_bound)])
            self._kernel = _smc_kernel().smc_step
            self._kernel_args = (self.eta_d, np.array(self._ups_list), np.ascontiguousarray(self.K_D), self._M, self._A,
                                 np.ascontiguousarray(self._dq_diag), np.ascontiguousarray(self._P),
                                 np.ascontiguousarray(self._D_lin), params, np.asarray(model.first_moment, dtype=float))
        self.reset()

    # ------------------------------------------------------------------ the protocol
    def design_report(self) -> dict:
        """What was designed: ``kind`` ``"smc"``, the period and the gains (diagonals where diagonal)."""
        return {"kind": "smc", "dt": self.dt, "upsilon": _diag_or_matrix(self.upsilon), "K_D": _diag_or_matrix(self.K_D),
                "phi": self.phi, "eta_margin": self.eta_margin, "beta_A": self.beta_A, "beta_D": self.beta_D,
                "disturbance_bound": self.disturbance_bound}

    def reset(self) -> None:
        """No internal state; clears the diagnostics of the last step."""
        self.last_s = np.zeros(6)
        self.last_K_s = 0.0
        self.last_rho = 0.0

    def sliding_variables(self, q: np.ndarray, eta: np.ndarray, nu: np.ndarray):
        """``(s, r, r_dot, e_z)`` of Eq. 5 at a state.

        ``q`` gives ``R_NB`` (its quaternion), ``eta`` the errors (ZYX angles, the angle errors
        wrapped to [-pi, pi)); ``e_z = R_NB^T [0 0 1]`` is returned for the restoring term.
        Scalar arithmetic on Python floats: a dozen NumPy calls on 3-vectors cost more.
        """
        x, y, z, w = q[3:7].tolist()
        ed = self.eta_d
        px, py, pz, phi, theta, psi = eta.tolist()
        u, v, ww, p, qr, rr = nu.tolist()
        e1x, e1y, e1z = ed[0] - px, ed[1] - py, ed[2] - pz
        e2 = [
            (ed[3] - phi + math.pi) % _TWO_PI - math.pi,
            (ed[4] - theta + math.pi) % _TWO_PI - math.pi,
            (ed[5] - psi + math.pi) % _TWO_PI - math.pi,
        ]
        # R_NB from the quaternion (Fossen 2011, Eq. 2.72); x1 = R^T e1
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = quat_rotation_entries(x, y, z, w)
        x1 = r00 * e1x + r10 * e1y + r20 * e1z
        x2 = r01 * e1x + r11 * e1y + r21 * e1z
        x3 = r02 * e1x + r12 * e1y + r22 * e1z
        # T(Theta) omega (Fossen 2011, Eq. 2.41): the Euler-angle rates
        sp, cp = math.sin(phi), math.cos(phi)
        ct, tt = math.cos(theta), math.tan(theta)
        wyz = sp * qr + cp * rr
        # d/dt (R^T e1) = -omega x (R^T e1) - nu1;  d/dt e2 = -T(Theta) omega
        xe = [x1, x2, x3, e2[0], e2[1], e2[2]]
        xe_dot = [
            -(qr * x3 - rr * x2) - u,
            -(rr * x1 - p * x3) - v,
            -(p * x2 - qr * x1) - ww,
            -(p + tt * wyz),
            -(cp * qr - sp * rr),
            -(wyz / ct),
        ]
        ups = self._ups_list
        if ups is not None:
            r = np.array([ups[i] * xe[i] for i in range(6)])
            r_dot = np.array([ups[i] * xe_dot[i] for i in range(6)])
        else:
            r = self.upsilon @ np.array(xe)
            r_dot = self.upsilon @ np.array(xe_dot)
        return r - nu, r, r_dot, (r20, r21, r22)

    def damping_matrix(self, nu: np.ndarray, nu_e: np.ndarray | None = None) -> np.ndarray:
        """``D^(nu)`` of the model (6 x 6)."""
        if self._dq_diag is None:
            return self.model.damping_matrix(nu)
        if nu_e is None:
            nu_e = self._A @ nu
        return self._D_lin + ((self._dq_diag * np.abs(nu_e)) @ self._P).reshape(6, 6)

    def sigma_D(self, nu: np.ndarray, nu_e: np.ndarray | None = None) -> float:
        """Largest singular value of ``D^(nu)`` (an eigenvalue when it is symmetric)."""
        return _sigma_max(self.damping_matrix(nu, nu_e), self._symmetric_D)

    def bound(self, nu, r, r_dot, tau_joint, nu_e=None) -> float:
        """``rho``: bound of ``||dM r_dot + dC r + dD r + d||`` (docs/controllers.md), N."""
        nr = math.sqrt(r @ r)
        rho = self.beta_A * self._sigma_A * (math.sqrt(r_dot @ r_dot) + _SQRT3 * math.sqrt(nu @ nu) * nr)
        if self.beta_D > 0:
            rho += self.beta_D * self.sigma_D(nu, nu_e) * nr
        return rho + self._d_bar(tau_joint)

    def step(self, m: Measurement) -> np.ndarray:
        if self._kernel is None:
            return self.step_reference(m)
        tau, s = np.empty(6), np.empty(6)
        self.last_K_s, self.last_rho = self._kernel(m.q, m.eta, m.nu, m.tau_joint, *self._kernel_args, tau, s)
        self.last_s = s
        return tau

    def step_reference(self, m: Measurement) -> np.ndarray:
        """:meth:`step` in NumPy and Python floats: every case, and the reference of the compiled
        step (``tests/test_smc.py`` holds them equal)."""
        nu = m.nu
        s, r, r_dot, e_z = self.sliding_variables(m.q, m.eta, nu)
        model = self.model
        if self._dq_diag is not None:
            # D^(nu) once: its product with r and its largest singular value (K_s update)
            nu_e = self._A @ nu
            D = self.damping_matrix(nu, nu_e)
            Dr = D @ r
            sigma_D = _sigma_max(D, self._symmetric_D)
        else:
            Dr = model.damping_times(nu, r)
            sigma_D = self.sigma_D(nu)
        nr = math.sqrt(r @ r)
        rho = self.beta_A * self._sigma_A * (math.sqrt(r_dot @ r_dot) + _SQRT3 * math.sqrt(nu @ nu) * nr)
        rho += self.beta_D * sigma_D * nr
        rho += self._d_bar(m.tau_joint)
        K_s = rho + self.eta_margin
        ns = math.sqrt(s @ s)
        tau = self.K_D @ s + self._M @ r_dot + Dr + coriolis_restoring(self._M, nu, r, e_z, model)
        tau += (K_s / max(ns, self.phi)) * s
        self.last_s = s
        self.last_K_s = K_s
        self.last_rho = rho
        return tau

    def _d_bar(self, tau_joint) -> float:
        if self.disturbance_bound is not None:
            return self.disturbance_bound
        return self.model.arm_restoring_bound + (math.sqrt(tau_joint @ tau_joint) if tau_joint.size else 0.0)

    # ------------------------------------------------------------------ linear analysis
    def hover_K_s(self, tau_joint=None) -> float:
        """``K_s`` at hover (``r = r_dot = nu = 0``) with the pilot's ``tau_joint`` (default none)."""
        tj = np.zeros(0) if tau_joint is None else np.asarray(tau_joint, dtype=float)
        z = np.zeros(6)
        return self.bound(z, z, z, tj) + self.eta_margin

    def linear_gains(self, tau_joint=None) -> tuple[np.ndarray, np.ndarray]:
        """``(K_nu, K_eta)`` of the controller linearized at hover inside the boundary layer.

        ``tau - g^(0) = -K_nu dnu - K_eta deta`` to first order, with ``K_s`` frozen at its
        hover value (its variation multiplies ``s``, so it is second order)::

            K_nu  = K_D + K_s/Phi I + M^ Upsilon
            K_eta = (K_D + K_s/Phi I + D^_lin) Upsilon - K^        (K^ = dg^/deta)
        """
        Kp = self.K_D + self.hover_K_s(tau_joint) / self.phi * np.eye(6)
        K_nu = Kp + self._M @ self.upsilon
        K_eta = (Kp + self.model.D_lin) @ self.upsilon - self.model.K_restoring
        return K_nu, K_eta


def _smc_kernel():
    """The compiled step's module, or None when numba cannot be imported (the reference step runs)."""
    try:
        from urvm.control import _smc_kernel as module
    except ImportError:
        return None
    return module


def _sigma_max(D: np.ndarray, symmetric: bool) -> float:
    """Largest singular value of a 6 x 6 matrix; for a symmetric positive semi-definite one,
    its largest eigenvalue (LAPACK dsyevd directly: half the overhead of ``eigvalsh``)."""
    if symmetric:
        w, info = _dsyevd(D, compute_v=0)[::2]
        if info == 0:
            return float(w[-1])
    return float(np.linalg.svd(D, compute_uv=False)[0])
