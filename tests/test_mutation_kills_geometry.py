"""Properties of urvm.hydro.geometry that mutation testing found unpinned (docs/develop.md,
"Mutation testing")."""

from __future__ import annotations

import numpy as np
import pytest

from urvm.errors import ModelError
from urvm.hydro.geometry import axis_rotation


@pytest.mark.parametrize("axis", [[0.0, 0.0, 0.0], [1e-13, 0.0, 0.0], "0 0 0"])
def test_a_zero_axis_is_an_error_not_a_nan(axis):
    # a direction needs a non-zero vector: below 1e-12 it has none (a NaN rotation otherwise)
    with pytest.raises(ModelError, match="non-zero 3-vector"):
        axis_rotation(axis)


def test_an_ellipsoid_relabelled_cyclically_has_its_coefficients_relabelled():
    # Physics does not depend on the names of the axes: the ellipsoid (b, c, a) with drag
    # coefficients (C_y, C_z, C_x) is the ellipsoid (a, b, c) with (C_x, C_y, C_z) seen with
    # x' = y, y' = z, z' = x, so every diagonal coefficient moves with its axis (translation and
    # rotation alike). Distinct semi-axes and coefficients, so that no two terms can stand in for
    # each other. 1e-12 relative: the same formulas on permuted inputs.
    import numpy as np

    from urvm.hydro.geometry import ellipsoid

    a, b, c, cd = 0.9, 0.4, 0.25, (0.3, 0.7, 1.1)
    s = ellipsoid(a, b, c, cd=cd)
    t = ellipsoid(b, c, a, cd=(cd[1], cd[2], cd[0]))
    perm = [1, 2, 0, 4, 5, 3]  # t's axis k is s's axis perm[k]
    for field in ("added_mass", "quadratic_damping"):
        np.testing.assert_allclose(np.diag(getattr(t, field)), np.diag(getattr(s, field))[perm], rtol=1e-12)


def test_a_boxs_rotational_drag_is_its_strip_integral():
    # Strip theory (the box docstring): a strip at s along a side p, of height H (the box's extent
    # along the rotation axis), moving at |s| omega, has drag ½ ρ C_d H |s|² omega²; its moment
    # arm is |s|, so D = ½ ρ C_d H ∫_{-p/2}^{p/2} |s|³ ds for each of the two sides normal to the
    # axis. The integral by the trapezoidal rule on 200001 points (relative error ~1e-10).
    import numpy as np

    from urvm.hydro.geometry import box

    size, rho, cd = (1.3, 0.7, 0.45), 1025.0, 0.9
    b = box(size, rho=rho, cd=cd)

    def strips(H, p):
        s = np.linspace(-p / 2, p / 2, 200001)
        return 0.5 * rho * cd * H * np.trapezoid(np.abs(s) ** 3, s)

    l, w, h = size
    expected = [strips(l, w) + strips(l, h), strips(w, l) + strips(w, h), strips(h, l) + strips(h, w)]
    np.testing.assert_allclose(np.diag(b.quadratic_damping)[3:], expected, rtol=1e-8)


# ---------------------------------------------------------------------------------------------
# axis_rotation: the named axis onto x, a proper rotation, the documented cyclic relabelling

_E_X = (1.0, 0.0, 0.0)


@pytest.mark.parametrize("axis, n", [
    ("x", (1, 0, 0)), ("+x", (1, 0, 0)), ("-x", (-1, 0, 0)),
    ("y", (0, 1, 0)), ("+y", (0, 1, 0)), ("-y", (0, -1, 0)),
    ("z", (0, 0, 1)), ("+z", (0, 0, 1)), ("-z", (0, 0, -1)),
    ([1.0, 2.0, 3.0], (1 / 14**0.5, 2 / 14**0.5, 3 / 14**0.5)), ("-1 0.5 0", (-2 / 5**0.5, 1 / 5**0.5, 0.0)),
])
def test_axis_rotation_is_a_proper_rotation_carrying_x_onto_the_axis(axis, n):
    # The docstring: R @ [1, 0, 0] is the (unit) axis, an explicit '+' as no sign, '-' the
    # opposite direction. A rotation matrix: R^T R = I and det R = +1 (a reflection, det -1,
    # would turn a right-handed body frame into a left-handed one). 1e-12: round-off of a 3x3
    # product and of Rodrigues' formula.
    R = axis_rotation(axis)
    np.testing.assert_allclose(R @ np.array(_E_X), n, atol=1e-12)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


def test_the_coordinate_axes_are_the_cyclic_relabelling():
    # axis_rotation's docstring: for y the relabelling x->y, y->z, z->x, for z x->z, y->x, z->y
    # (columns: the images of x, y, z), exact, so that a diagonal matrix is only permuted.
    # The smallest rotation (Rodrigues) also carries x onto z but keeps y, so this pins the table.
    e = np.eye(3)
    R_y, R_z = axis_rotation("y"), axis_rotation("z")
    np.testing.assert_array_equal(R_y, np.column_stack([e[1], e[2], e[0]]))
    np.testing.assert_array_equal(R_z, np.column_stack([e[2], e[0], e[1]]))
    # the turn of pi for a negative axis (about the axis normal to n that the relabelling puts at z)
    np.testing.assert_array_equal(axis_rotation("-y"), np.column_stack([-e[1], -e[2], e[0]]))


# ---------------------------------------------------------------------------------------------
# coefficients in another frame: tensors rotate as T D T^T, forces and power are frame-free


def _spd(seed):
    A = np.random.default_rng(seed).normal(size=(6, 6))
    return A @ A.T + 6.0 * np.eye(6)


def _with_linear_damping(D):
    from urvm.hydro.geometry import ShapeCoefficients

    return ShapeCoefficients(added_mass=_spd(1), linear_damping=D, quadratic_damping=np.zeros((6, 6)),
                             volume=0.1, method="test")



def test_a_linear_damping_rotated_into_another_frame_is_the_same_force_and_power():
    # translate(coeffs, 0, R_OC): the coefficients in O's axes (Fossen 2011, §3.3). A twist nu_O
    # in O's axes is nu_C = T^T nu_O in C's axes (T = diag(R_OC, R_OC)); the damping force is a
    # vector, f_O = T f_C: so D_O nu_O = T D_C T^T nu_O, i.e. D_O = T D_C T^T, and the power
    # nu^T D nu is the same in both frames. A full (non-diagonal) D and an oblique R, so that
    # neither D nor R commutes with anything. 1e-10 relative: round-off of 6x6 products.
    from urvm.hydro.geometry import translate

    D_C = _spd(7)
    R = axis_rotation([0.3, -0.5, 0.8])
    T = np.zeros((6, 6))
    T[:3, :3] = T[3:, 3:] = R
    D_O = translate(_with_linear_damping(D_C), np.zeros(3), R).linear_damping
    np.testing.assert_allclose(D_O, T @ D_C @ T.T, rtol=1e-10, atol=1e-10 * np.abs(D_C).max())
    for nu_O in np.random.default_rng(3).normal(size=(5, 6)):
        nu_C = T.T @ nu_O
        np.testing.assert_allclose(D_O @ nu_O, T @ (D_C @ nu_C), rtol=1e-10, atol=1e-10)
        assert nu_O @ D_O @ nu_O == pytest.approx(nu_C @ D_C @ nu_C, rel=1e-10)


def test_a_linear_damping_moved_to_another_point_is_the_same_force_and_power():
    # translate(coeffs, p_OC): C at p from O, the same axes. A rigid body's twist at C is
    # v_C = v_O + w x p, w_C = w; the damping wrench at C, (f, m_C) = D_C nu_C, is at O the force f
    # and the moment m_C + p x f. The power f.v_C + m_C.w = nu_O^T D_O nu_O. Written with cross
    # products, not with translate's H. 1e-10 relative: round-off.
    from urvm.hydro.geometry import translate

    D_C, p = _spd(9), np.array([0.3, -0.2, 0.5])
    D_O = translate(_with_linear_damping(D_C), p).linear_damping
    for nu_O in np.random.default_rng(4).normal(size=(5, 6)):
        v, w = nu_O[:3], nu_O[3:]
        nu_C = np.r_[v + np.cross(w, p), w]
        f, m_C = np.split(D_C @ nu_C, 2)
        np.testing.assert_allclose(D_O @ nu_O, np.r_[f, m_C + np.cross(p, f)], rtol=1e-10, atol=1e-10)
        assert nu_O @ D_O @ nu_O == pytest.approx(nu_C @ D_C @ nu_C, rel=1e-10)


def test_a_translated_drag_turns_about_the_new_origin_as_a_lumped_drag():
    # translate's docstring: the translational drag lumped at C gains, about each axis k of O,
    # the moment of that drag when the body turns about k: C moves at u = e_k x p (per unit rate),
    # the drag force is F_i = -Dq_ii |u_i| u_i, and its moment about k is e_k.(p x F) = F.u =
    # -sum_i Dq_ii |u_i|^3. A sphere (no rotational drag of its own, the asymmetry factor is 0)
    # at p with a zero component, so that each axis sees another pair. 1e-12 relative: round-off.
    from urvm.hydro.geometry import sphere, translate

    s, p = sphere(0.2), np.array([0.0, 0.4, -0.7])
    Dq = np.diag(s.quadratic_damping)[:3]
    out = translate(s, p)
    for k in range(3):
        u = np.cross(np.eye(3)[k], p)
        F = -Dq * np.abs(u) * u
        assert out.quadratic_damping[3 + k, 3 + k] == pytest.approx(-np.eye(3)[k] @ np.cross(p, F), rel=1e-12)
    np.testing.assert_array_equal(np.diag(out.quadratic_damping)[:3], Dq)  # translation drag unchanged


def test_an_isotropic_tensor_is_the_same_in_every_frame_to_the_last_bit_off_the_diagonal():
    # a R R^T = a I: a sphere's added mass is the same in every frame. Rotated by Rodrigues'
    # matrix for an oblique axis the product leaves round-off (~1e-13 of ~2e3) off the diagonal,
    # which the symmetrization removes (below 1e-14 of the largest entry): the result is exactly
    # diagonal. For these axes the diagonal itself comes out exact too.
    from urvm.hydro.geometry import sphere, translate

    s = sphere(1.0)  # added mass 0.5 rho V ~ 2.2e3 kg: above 1, where the cleanup's scale matters
    for axis in ([1.0, 2.0, 3.0], [0.3, -0.5, 0.8]):
        M = translate(s, np.zeros(3), axis_rotation(axis)).added_mass
        np.testing.assert_array_equal(M - np.diag(np.diag(M)), np.zeros((6, 6)))
        np.testing.assert_array_equal(np.diag(M), np.diag(s.added_mass))


# ---------------------------------------------------------------------------------------------
# drag closed forms


@pytest.mark.parametrize("axis, k", [("x", 0), ("y", 1), ("z", 2)])
def test_a_cylinders_drag_along_each_axis_is_its_closed_form(axis, k):
    # cylinder's docstring (strip theory, Hoerner 1965; DNV-RP-C205): along the axis the end face,
    # 1/2 rho C_d,axial pi r^2; across it rho C_d r L; about the axis nothing; about a transverse
    # axis rho C_d r L^4 / 32. Each at the index of its axis after the relabelling (axis_rotation).
    # 1e-12 relative: the same formula.
    from urvm.hydro.geometry import cylinder

    r, L, rho, cd, cd_ax = 0.07, 1.3, 1025.0, 0.9, 0.75
    d = np.diag(cylinder(r, L, axis=axis, rho=rho, cd=cd, cd_axial=cd_ax).quadratic_damping)
    expected = np.full(6, 0.0)
    expected[:3] = rho * cd * r * L
    expected[k] = 0.5 * rho * cd_ax * np.pi * r * r
    expected[3:] = rho * cd * r * L**4 / 32.0
    expected[3 + k] = 0.0
    np.testing.assert_allclose(d, expected, rtol=1e-12)


def test_a_boxs_translational_drag_is_half_rho_cd_times_each_face():
    # box's docstring: 1/2 rho C_d A with the face normal to the motion (w h, l h, l w). Sides,
    # rho and C_d all different from 1, so that none of them can be divided instead of multiplied.
    from urvm.hydro.geometry import box

    (l, w, h), rho, cd = (1.3, 0.7, 0.45), 1025.0, 0.9
    d = np.diag(box((l, w, h), rho=rho, cd=cd).quadratic_damping)[:3]
    np.testing.assert_allclose(d, [0.5 * rho * cd * w * h, 0.5 * rho * cd * l * h, 0.5 * rho * cd * l * w], rtol=1e-12)


def test_an_ellipsoids_rotational_drag_is_its_strip_integral():
    # ellipsoid's docstring: about z, strips along x (height 2c sqrt(1 - s^2/a^2), moving along y,
    # C_d,y) and along y (C_d,x), each 1/2 rho C_d ∫ 2c sqrt(1 - s^2/p^2) |s|^3 ds over [-p, p],
    # times the asymmetry factor ((a^2 - b^2)/(a^2 + b^2))^2; cyclically about x and y. The
    # integrals by scipy.integrate.quad (absolute error ~1e-12 of values ~1e-2). Distinct
    # semi-axes (none 1) and coefficients, so that no term stands in for another.
    from scipy.integrate import quad

    from urvm.hydro.geometry import ellipsoid

    (a, b, c), rho, cd = (0.9, 0.4, 0.25), 1025.0, (0.3, 0.7, 1.1)
    d = np.diag(ellipsoid(a, b, c, rho=rho, cd=cd).quadratic_damping)[3:]

    def strip(p, height, cd_strip):
        value, _ = quad(lambda s: 2.0 * height * np.sqrt(max(0.0, 1.0 - s * s / (p * p))) * abs(s) ** 3, -p, p,
                        points=[0.0], epsabs=1e-13, epsrel=1e-12)
        return 0.5 * rho * cd_strip * value

    def about(p, q, h, cd_p, cd_q):  # rotation in the p-q plane, h the third semi-axis
        return (strip(p, h, cd_p) + strip(q, h, cd_q)) * ((p * p - q * q) / (p * p + q * q)) ** 2

    expected = [about(b, c, a, cd[2], cd[1]), about(c, a, b, cd[0], cd[2]), about(a, b, c, cd[1], cd[0])]
    np.testing.assert_allclose(d, expected, rtol=1e-9)
