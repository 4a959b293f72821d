"""Hydrodynamic formulas as small pure functions on plain arrays.

Every function takes 6-vectors linear first (``nu = [u v w p q r]``) and works on stacks:
leading dimensions are bodies. Equation numbers are Fossen, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, Wiley 2011.
"""

from __future__ import annotations

import numpy as np


def skew(a: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix ``S(a)`` with ``S(a) b = a x b`` (Fossen 2011, Eq. 2.10)."""
    a = np.asarray(a, dtype=float)
    S = np.zeros(a.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -a[..., 2], a[..., 1]
    S[..., 1, 0], S[..., 1, 2] = a[..., 2], -a[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -a[..., 1], a[..., 0]
    return S


_I1 = np.array([1, 2, 0])
_I2 = np.array([2, 0, 1])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (..., 3) arrays (as ``np.cross``, several times faster on small stacks)."""
    return a.take(_I1, -1) * b.take(_I2, -1) - a.take(_I2, -1) * b.take(_I1, -1)


def coriolis_force(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Coriolis-centripetal force ``C(nu) nu`` of a symmetric 6x6 inertia ``M``.

    With ``[a1; a2] = M nu`` the Kirchhoff form is ``[w x a1; v x a1 + w x a2]``: Fossen 2011,
    Eq. 6.43 for the added mass (C_A) and Eq. 3.57 for the rigid body (C_RB). Its power
    ``nu . C(nu) nu`` is zero, so it conserves the kinetic energy ``1/2 nu^T M nu``.

    Parameters
    ----------
    M : (..., 6, 6) array
        Inertia (kg, kg m, kg m^2), about the point and in the axes of ``nu``.
    nu : (..., 6) array
        Twist [m/s, rad/s].

    Returns
    -------
    (..., 6) array
        ``C(nu) nu`` [N, N m], the force to *add* on the left of ``M nu_dot + C(nu) nu = tau``.
    """
    a = np.einsum("...ij,...j->...i", M, nu)
    v, w = nu[..., :3], nu[..., 3:]
    a1, a2 = a[..., :3], a[..., 3:]
    # one cross product of stacked operands: [w x a1, v x a1, w x a2]
    c = cross(np.concatenate([w, v, w], axis=-1).reshape(nu.shape[:-1] + (3, 3)), np.concatenate([a1, a1, a2], axis=-1).reshape(nu.shape[:-1] + (3, 3)))
    return np.concatenate([c[..., 0, :], c[..., 1, :] + c[..., 2, :]], axis=-1)


def coriolis_matrix(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """``C(nu)`` such that ``C(nu) nu == coriolis_force(M, nu)`` (Fossen 2011, Eq. 6.43)."""
    a = M @ nu
    C = np.zeros((6, 6))
    S1, S2 = skew(a[:3]), skew(a[3:])
    C[:3, 3:] = -S1
    C[3:, :3] = -S1
    C[3:, 3:] = -S2
    return C


def damping_force(D_lin: np.ndarray, D_quad: np.ndarray, nu_r: np.ndarray, D_lfs: np.ndarray | None = None) -> np.ndarray:
    """Damping ``D(nu_r) nu_r`` on the velocity relative to the fluid (Fossen 2011, Eq. 6.59-6.61).

    ``D(nu_r) nu_r = (D_lin + u_r D_lfs) nu_r + D_quad (|nu_r| * nu_r)`` with positive matrices,
    the quadratic part in UUV Simulator's form (``D_quad diag(|nu_r|)``).
    """
    f = np.einsum("...ij,...j->...i", D_lin, nu_r) + np.einsum("...ij,...j->...i", D_quad, np.abs(nu_r) * nu_r)
    if D_lfs is not None:
        f = f + nu_r[..., :1] * np.einsum("...ij,...j->...i", D_lfs, nu_r)
    return f


def restoring_wrench(weight: float, buoyancy: float, r_g: np.ndarray, r_b: np.ndarray, R_NB: np.ndarray, g: float = 9.80665) -> np.ndarray:
    """Gravity and buoyancy as a body-frame wrench *acting on* the body (``-g(eta)``, Fossen Eq. 4.5).

    Parameters
    ----------
    weight, buoyancy : float
        Mass and displaced-water mass rho*V, kg (multiplied by ``g`` here).
    r_g, r_b : (3,) array
        Centres of gravity and buoyancy in the body frame, m.
    R_NB : (3, 3) array
        Rotation of the body in the NED world.
    """
    e_z = R_NB.T @ np.array([0.0, 0.0, 1.0])  # world down, in body axes
    f_g = weight * g * e_z
    f_b = -buoyancy * g * e_z
    return np.concatenate([f_g + f_b, np.cross(r_g, f_g) + np.cross(r_b, f_b)])


def current_twist(R_NB: np.ndarray, v_current_N: np.ndarray) -> np.ndarray:
    """Twist of a uniform irrotational current seen in body axes: ``[R^T v_c; 0]`` (Fossen Eq. 8.2)."""
    return np.concatenate([np.einsum("...ji,j->...i", R_NB, v_current_N), np.zeros(np.shape(R_NB)[:-2] + (3,))], axis=-1)
