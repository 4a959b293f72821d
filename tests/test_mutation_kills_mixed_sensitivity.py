"""The augmented plant of the mixed-sensitivity problem (urvm.control.hinf.mixed_sensitivity):
properties its construction must keep, written for the mutants that survived the suite.

* A weight is a transfer function, not a realization: ``w_p = 2`` and ``w_p = 2 (s + 1)/(s + 1)``
  (the same function with a cancelled pole) give augmented plants with the same frequency
  response (the generalized plant of Skogestad & Postlethwaite, *Multivariable Feedback
  Control*, 2nd ed., section 3.8, depends on the weights only through their values).
* Properness of ``w_r G`` is a property of the functions, so it cannot depend on the units of
  ``G``: ``G`` scaled by 1e-12 is refused exactly as ``G`` is when ``w_r = s^2/10`` makes
  ``w_r G`` improper (a first-order ``G`` with ``C B != 0``). Nor on how fast ``G`` is: the
  coefficient of ``s`` in ``(s^2/10) G`` is ``C B / 10``, which has no ``A`` in it, so a lag
  ``a/(s + a)`` is refused at every bandwidth ``a`` (1e-3 to 1e12 rad/s), and the second-order
  ``a^2/(s^2 + a s + a^2)`` (relative degree 2) accepted at every one.
* The weighted channel is what Eq. 8-9 say it is: ``z2 = w_r G u``, so the ``z2 <- u`` block of
  ``P(j w)`` is ``w_r(j w) G(j w)`` for any ``w_r`` that makes ``w_r G`` proper, a weight whose
  coefficients are exactly 1 (``1``, ``s^2``, ``s^2 + s + 1``) included; ``G(j w)`` from
  python-control's frequency response and ``w_r(j w)`` from ``numpy.polyval``.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from urvm.control.hinf.mixed_sensitivity import mixed_sensitivity_plant
from urvm.errors import ControllerError


def _plant(scale: float = 1.0, order: int = 2) -> control.StateSpace:
    # a 2 x 2 mass-damper per axis: x'' = (u - x') / m, strictly proper (C B = 0 for order 2)
    if order == 2:
        A = np.array([[0.0, 1.0], [0.0, -1.0]])
        B = np.array([[0.0], [0.5]])
        C = np.array([[1.0, 0.0]])
    else:
        A, B, C = np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]])
    Ab, Bb, Cb = (np.kron(np.eye(2), M) for M in (A, B, C))
    return control.ss(Ab, scale * Bb, Cb, np.zeros((2, 2)))


def test_a_constant_weight_and_the_same_weight_with_a_cancelled_pole_give_one_plant():
    G = _plant()
    w_r = control.tf([1.0], [10.0])
    P_const = mixed_sensitivity_plant(G, 2.0, w_r)
    P_cancel = mixed_sensitivity_plant(G, control.tf([2.0, 2.0], [1.0, 1.0]), w_r)
    for w in (1e-3, 0.1, 1.0, 10.0, 1e3):
        np.testing.assert_allclose(P_const(1j * w), P_cancel(1j * w), rtol=1e-12, atol=1e-12)
    # and the constant weight is exactly 2 on e = r - y at every frequency: z_p = 2 (r - G u)
    np.testing.assert_allclose(np.asarray(P_const(1j))[:2, :2], 2.0 * np.eye(2), atol=1e-12)


@pytest.mark.parametrize("scale", [1.0, 1e-12])
def test_properness_of_w_r_g_does_not_depend_on_the_units_of_g(scale):
    w_r = control.tf([1.0, 0.0, 0.0], [10.0])  # s^2 / 10, the paper's Eq. 15
    with pytest.raises(ControllerError, match="w_r \\* G is improper"):
        mixed_sensitivity_plant(_plant(scale, order=1), control.tf([10.0, 100.0], [1000.0, 1.0]), w_r)
    # a second-order G (relative degree 2) makes w_r G proper at either scale
    P = mixed_sensitivity_plant(_plant(scale, order=2), control.tf([10.0, 100.0], [1000.0, 1.0]), w_r)
    assert P.ninputs == 4 and P.noutputs == 6



@pytest.mark.parametrize("a", [1e-3, 1.0, 1e6, 1e12])
def test_properness_of_w_r_g_does_not_depend_on_the_bandwidth_of_g(a):
    # _weighted_plant's docstring: s^2 G = C A^2 (sI - A)^-1 B + s C B + C A B + s^2 D. The s^1
    # coefficient of w_r G = s^2 G / 10 is C B / 10 = a / 10 for the lag a/(s + a): never zero, so
    # w_r G is improper at every bandwidth; a cancellation is judged against the size of the terms
    # that make that coefficient (|q_2| ||C|| ||A^0|| ||B||), not against the size of A.
    w_r = control.tf([1.0, 0.0, 0.0], [10.0])  # s^2 / 10, the paper's Eq. 15
    w_p = control.tf([10.0, 100.0], [1000.0, 1.0])
    lag = control.ss(-a * np.eye(2), a * np.eye(2), np.eye(2), np.zeros((2, 2)))
    with pytest.raises(ControllerError, match="w_r \\* G is improper: the coefficient of s\\^1"):
        mixed_sensitivity_plant(lag, w_p, w_r)
    # a^2 / (s^2 + a s + a^2) per axis: C B = 0 and D = 0 exactly, so w_r G is proper at every a
    A = np.kron(np.eye(2), np.array([[0.0, 1.0], [-a * a, -a]]))
    B = np.kron(np.eye(2), np.array([[0.0], [a * a]]))
    C = np.kron(np.eye(2), np.array([[1.0, 0.0]]))
    P = mixed_sensitivity_plant(control.ss(A, B, C, np.zeros((2, 2))), w_p, w_r)
    assert P.ninputs == 4 and P.noutputs == 6


@pytest.mark.parametrize("num_r, den_r", [([1.0], [1.0]), ([1.0, 0.0, 0.0], [1.0]), ([1.0, 1.0, 1.0], [1.0]),
                                          ([1.0, 0.0, 0.0], [0.01, 1.0]), ([3.0], [1.0])])
def test_the_weighted_channel_is_w_r_times_g(num_r, den_r):
    G = _plant(order=2)  # relative degree 2 per axis: w_r G proper for these w_r
    w_p = control.tf([10.0, 100.0], [1000.0, 1.0])
    P = mixed_sensitivity_plant(G, w_p, control.tf(num_r, den_r))
    for w in (0.05, 0.7, 3.0, 40.0):
        s = 1j * w
        expected = np.polyval(num_r, s) / np.polyval(den_r, s) * np.asarray(G(s))
        got = np.asarray(P(s))[2:4, 2:4]  # outputs [z1; z2; e], inputs [r; u]: the z2 <- u block
        # rtol 1e-9: a few products of O(1) matrices and a 2 x 2 solve per frequency
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())

def _fossen_restoring(eta, W, B, r_g, r_b):
    """Fossen (2011), *Handbook of Marine Craft Hydrodynamics and Motion Control*, Eq. 4.6: the
    restoring forces and moments g(eta) of a submerged body (body axes), written out here."""
    phi, theta = eta[3], eta[4]
    (xg, yg, zg), (xb, yb, zb) = r_g, r_b
    s, c = np.sin, np.cos
    return np.array([
        (W - B) * s(theta),
        -(W - B) * c(theta) * s(phi),
        -(W - B) * c(theta) * c(phi),
        -(yg * W - yb * B) * c(theta) * c(phi) + (zg * W - zb * B) * c(theta) * s(phi),
        (zg * W - zb * B) * s(theta) + (xg * W - xb * B) * c(theta) * c(phi),
        -(xg * W - xb * B) * c(theta) * s(phi) - (yg * W - yb * B) * s(theta),
    ])


def test_the_test_vehicles_stiffness_is_the_jacobian_of_fossens_restoring_forces():
    """sf30k_linear_model's K (recovered from its state space, M nu' = tau - D nu - K eta) is the
    Jacobian of Fossen's g(eta) at rest (central differences, step 1e-6 rad: error ~1e-9 of
    W - B), with W = m g and B = rho g V of the published figures and the centre of buoyancy
    0.3 m above the centre of gravity (FRD: z_b = -0.3 m)."""
    from urvm.control.hinf.mixed_sensitivity import sf30k_linear_model
    from urvm.model import published as pub

    sys = sf30k_linear_model()
    A, Bm = np.asarray(sys.A), np.asarray(sys.B)
    M = np.linalg.inv(Bm[:6])  # B = [M^-1; 0]
    K = -M @ A[:6, 6:]  # A = [[-M^-1 D, -M^-1 K], [I, 0]]
    g = 9.80665
    W, B = pub.SF30K_MASS * g, pub.SF30K_RHO * g * pub.SF30K_VOLUME
    r_g, r_b = (0.0, 0.0, 0.0), (0.0, 0.0, -pub.SF30K_COB_ABOVE_COM)
    h = 1e-6
    J = np.zeros((6, 6))
    for k in range(6):
        d = np.zeros(6)
        d[k] = h
        J[:, k] = (_fossen_restoring(d, W, B, r_g, r_b) - _fossen_restoring(-d, W, B, r_g, r_b)) / (2 * h)
    # g(eta) is a force on the left of M nu' + D nu + g(eta) = tau: K = dg/deta
    np.testing.assert_allclose(K, J, atol=1e-6 * abs(W - B) + 1e-9 * B)
