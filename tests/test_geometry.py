"""Tests of urvm.hydro.geometry: geometric added mass and drag of primitive shapes.

Every expected value names its source: a closed form (Lamb 1932; strip theory), Lamb's
table of spheroid inertia coefficients, or an independent formula written out here.
"""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

from urvm.errors import ModelError
from urvm.hydro import geometry
from urvm.hydro.geometry import (
    ShapeCoefficients,
    box,
    cylinder,
    ellipsoid,
    from_geometry,
    lamb_integrals,
    sphere,
    spheroid,
    translate,
)

RHO = 1028.0


def assert_symmetric_psd(M, tol=1e-9):
    M = np.asarray(M)
    assert M.shape == (6, 6)
    np.testing.assert_allclose(M, M.T, atol=tol * max(1.0, np.abs(M).max()))
    assert np.linalg.eigvalsh(0.5 * (M + M.T)).min() >= -tol * max(1.0, np.abs(M).max())


def all_shapes():
    return {
        "sphere": sphere(0.1),
        "ellipsoid": ellipsoid(0.3, 0.2, 0.1),
        "spheroid_x": spheroid(1.0, 0.1, axis="x"),
        "spheroid_oblique": spheroid(1.0, 0.1, axis=[1.0, 2.0, 3.0]),
        "cylinder_z": cylinder(0.05, 0.6),
        "cylinder_oblique": cylinder(0.05, 0.6, axis="0 1 1"),
        "box": box((0.4, 0.2, 0.1)),
        "translated": translate(cylinder(0.05, 0.6, axis="x"), [0.3, 0.02, -0.01]),
    }


# --------------------------------------------------------------------------------------------
# sphere and ellipsoid


def test_sphere_added_mass_is_half_displaced_mass():
    # Lamb (1932) Art. 92: a sphere's added mass is ½ρV, and it has no added inertia.
    r = 0.137
    s = sphere(r, rho=RHO)
    V = 4.0 / 3.0 * math.pi * r**3
    assert s.volume == pytest.approx(V, rel=1e-15)
    np.testing.assert_allclose(np.diag(s.added_mass), [0.5 * RHO * V] * 3 + [0.0] * 3, rtol=1e-14, atol=0)
    assert np.count_nonzero(s.added_mass - np.diag(np.diag(s.added_mass))) == 0
    # drag ½ρ Cd πr² (Hoerner 1965), no rotational drag, no linear damping
    np.testing.assert_allclose(np.diag(s.quadratic_damping)[:3], 0.5 * RHO * 0.5 * math.pi * r * r)
    assert not s.quadratic_damping[3:, 3:].any()
    assert not s.linear_damping.any()


def test_lamb_integrals_sum_to_two_and_sphere_value():
    # α0 + β0 + γ0 = 2 for every ellipsoid (Lamb 1932, Art. 114); 2/3 each for a sphere.
    np.testing.assert_allclose(lamb_integrals(0.7, 0.7, 0.7), [2.0 / 3.0] * 3, rtol=1e-10)
    for abc in [(1.0, 2.0, 3.0), (0.05, 0.4, 0.1), (10.0, 1.0, 1.0), (0.01, 1.0, 1.0)]:
        assert sum(lamb_integrals(*abc)) == pytest.approx(2.0, rel=1e-9)


@pytest.mark.parametrize("abc", [(1.0, 2.0, 3.0), (1e-5, 1.0, 1.0), (10.0, 1.0, 1.0), (0.01, 0.4, 0.1)])
def test_lamb_integrals_against_carlson_elliptic_integral(abc):
    # Independent implementation: α0 = (2/3) abc R_D(b², c², a²) with Carlson's symmetric
    # elliptic integral R_D (scipy.special.elliprd; Carlson 1995, eq. 2.? of DLMF §19.16.5).
    from scipy.special import elliprd

    a, b, c = abc
    expected = [
        2.0 / 3.0 * a * b * c * elliprd(b * b, c * c, a * a),
        2.0 / 3.0 * a * b * c * elliprd(c * c, a * a, b * b),
        2.0 / 3.0 * a * b * c * elliprd(a * a, b * b, c * c),
    ]
    np.testing.assert_allclose(lamb_integrals(*abc), expected, rtol=1e-9, atol=1e-14)


def test_ellipsoid_with_equal_axes_is_the_sphere():
    r = 0.21
    e = ellipsoid(r, r, r, rho=RHO)
    s = sphere(r, rho=RHO)
    np.testing.assert_allclose(e.added_mass, s.added_mass, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(e.quadratic_damping, s.quadratic_damping, rtol=1e-10, atol=1e-12)
    assert e.volume == pytest.approx(s.volume, rel=1e-14)


def _lamb_prolate_k(L_over_D):
    """Lamb's closed form for the prolate spheroid (Lamb 1932 Art. 373; Fossen 2011 §6.4)."""
    e = math.sqrt(1.0 - (1.0 / L_over_D) ** 2)
    ln = math.log((1.0 + e) / (1.0 - e))
    a0 = 2.0 * (1.0 - e * e) / e**3 * (0.5 * ln - e)
    b0 = 1.0 / e**2 - (1.0 - e * e) / (2.0 * e**3) * ln
    k1 = a0 / (2.0 - a0)
    k2 = b0 / (2.0 - b0)
    kp = e**4 * (b0 - a0) / ((2.0 - e * e) * (2.0 * e * e - (2.0 - e * e) * (b0 - a0)))
    return k1, k2, kp


def _spheroid_k(L_over_D):
    radius = 0.1
    s = spheroid(2.0 * radius * L_over_D, radius, axis="x", rho=RHO)
    a, b = radius * L_over_D, radius
    m = RHO * 4.0 / 3.0 * math.pi * a * b * b
    inertia = m * (a * a + b * b) / 5.0
    return s.added_mass[0, 0] / m, s.added_mass[1, 1] / m, s.added_mass[5, 5] / inertia


@pytest.mark.parametrize("L_over_D", [1.5, 2.0, 3.0, 5.0, 8.0, 10.0])
def test_spheroid_matches_lambs_closed_form(L_over_D):
    # The general ellipsoid (numerical α0, β0, γ0) against the prolate closed form.
    np.testing.assert_allclose(_spheroid_k(L_over_D), _lamb_prolate_k(L_over_D), rtol=1e-8)


@pytest.mark.parametrize(
    "L_over_D, k1, k2, kprime",
    [
        # Lamb (1932), Art. 373, table of k1, k2, k' for prolate spheroids (a/b = L/D).
        (2.0, 0.210, 0.704, 0.240),
        (3.0, 0.122, 0.803, 0.465),
        # L/D = 5: the formula gives k1 = 0.0591, k2 = 0.8943, k' = 0.6999; Lamb's table row
        # a/b = 4.99 reads 0.059, 0.895, 0.701 (rounding of his tabulated axis ratio).
        (5.0, 0.059, 0.895, 0.701),
    ],
)
def test_spheroid_k_factors_against_lambs_table(L_over_D, k1, k2, kprime):
    got = _spheroid_k(L_over_D)
    np.testing.assert_allclose(got, (k1, k2, kprime), atol=2.5e-3)


def test_spheroid_has_no_roll_added_inertia_or_roll_drag():
    s = spheroid(1.2, 0.15, axis="x")
    assert s.added_mass[3, 3] == 0.0
    assert s.quadratic_damping[3, 3] == 0.0
    assert s.added_mass[4, 4] == pytest.approx(s.added_mass[5, 5], rel=1e-12)


def test_oblate_spheroid_tends_to_the_disc():
    # A thin disc of radius r moving face-on has added mass (8/3) ρ r³ (Lamb 1932, Art. 108).
    r = 0.2
    s = spheroid(1e-5, r, axis="x", rho=RHO)
    assert s.added_mass[0, 0] == pytest.approx(8.0 / 3.0 * RHO * r**3, rel=1e-3)


# --------------------------------------------------------------------------------------------
# cylinder


def test_cylinder_strip_theory_values():
    r, L = 0.06, 0.8
    c = cylinder(r, L, axis="x", rho=RHO, cd=1.0, cd_axial=0.82)
    # transverse added mass ρπr²L and rotational ρπr²L³/12 (strip theory, Newman 1977 ch. 4)
    assert c.added_mass[1, 1] == pytest.approx(RHO * math.pi * r * r * L, rel=1e-14)
    assert c.added_mass[2, 2] == pytest.approx(RHO * math.pi * r * r * L, rel=1e-14)
    assert c.added_mass[4, 4] == pytest.approx(RHO * math.pi * r * r * L**3 / 12.0, rel=1e-14)
    assert c.added_mass[5, 5] == pytest.approx(RHO * math.pi * r * r * L**3 / 12.0, rel=1e-14)
    # no added inertia or drag in roll about the axis
    assert c.added_mass[3, 3] == 0.0 and c.quadratic_damping[3, 3] == 0.0
    # axial added mass: that of the spheroid with the same length and radius (documented)
    assert c.added_mass[0, 0] == pytest.approx(spheroid(L, r, axis="x", rho=RHO).added_mass[0, 0], rel=1e-12)
    assert c.added_mass[0, 0] < 0.1 * c.added_mass[1, 1]
    # drag: ½ρ Cd 2r L across, ½ρ Cd,ax πr² along, ½ρ Cd 2r ∫|s|s² ds = ρ Cd r L⁴/32 in rotation
    assert c.quadratic_damping[1, 1] == pytest.approx(0.5 * RHO * 1.0 * 2 * r * L, rel=1e-14)
    assert c.quadratic_damping[0, 0] == pytest.approx(0.5 * RHO * 0.82 * math.pi * r * r, rel=1e-14)
    strip = 0.5 * RHO * 1.0 * 2 * r * 2 * (L / 2) ** 4 / 4  # ∫_{-L/2}^{L/2} |s|s² ds = (L/2)⁴/2
    assert c.quadratic_damping[5, 5] == pytest.approx(strip, rel=1e-14)
    assert c.volume == pytest.approx(math.pi * r * r * L, rel=1e-15)


@pytest.mark.parametrize(
    "axis, along, linear_perm",
    [("x", 0, [0, 1, 2]), ("y", 1, [2, 0, 1]), ("z", 2, [1, 2, 0]), ("-z", 2, [1, 2, 0])],
)
def test_axis_argument_permutes_the_diagonal(axis, along, linear_perm):
    ref = cylinder(0.05, 0.7, axis="x")
    c = cylinder(0.05, 0.7, axis=axis)
    d_ref = np.diag(ref.added_mass)
    d = np.diag(c.added_mass)
    # the axial value lands on the named axis, the transverse ones on the other two
    assert d[along] == pytest.approx(d_ref[0])
    assert d[3 + along] == 0.0
    for i in range(3):
        if i != along:
            assert d[i] == pytest.approx(d_ref[1])
            assert d[3 + i] == pytest.approx(d_ref[4])
    np.testing.assert_allclose(sorted(np.diag(c.quadratic_damping)), sorted(np.diag(ref.quadratic_damping)))
    # still diagonal after the permutation
    assert np.allclose(c.added_mass, np.diag(d))


def test_spheroid_axis_is_a_permutation_of_the_x_case():
    sx = spheroid(1.0, 0.2, axis="x")
    sz = spheroid(1.0, 0.2, axis="z")
    dx, dz = np.diag(sx.added_mass), np.diag(sz.added_mass)
    assert dz[2] == pytest.approx(dx[0]) and dz[0] == pytest.approx(dx[1]) and dz[5] == 0.0
    assert dz[3] == pytest.approx(dx[4])


def test_oblique_axis_rotates_added_mass_as_a_tensor():
    ref = cylinder(0.05, 0.7, axis="x")
    n = np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0)
    c = cylinder(0.05, 0.7, axis=n)
    # the added mass along n is the axial value, and across n the transverse one
    assert n @ c.added_mass[:3, :3] @ n == pytest.approx(ref.added_mass[0, 0], rel=1e-12)
    t = np.cross(n, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    assert t @ c.added_mass[:3, :3] @ t == pytest.approx(ref.added_mass[1, 1], rel=1e-12)
    assert n @ c.added_mass[3:, 3:] @ n == pytest.approx(0.0, abs=1e-12)
    # quadratic damping is kept diagonal and non-negative for oblique axes (documented)
    assert np.allclose(c.quadratic_damping, np.diag(np.diag(c.quadratic_damping)))
    assert np.all(np.diag(c.quadratic_damping) >= 0)


# --------------------------------------------------------------------------------------------
# box, dispatch, translation


def test_box_uses_the_equal_volume_ellipsoid():
    size = (0.5, 0.3, 0.2)
    b = box(size, rho=RHO)
    s = (6.0 / math.pi) ** (1.0 / 3.0)
    e = ellipsoid(0.25 * s, 0.15 * s, 0.1 * s, rho=RHO)
    np.testing.assert_allclose(b.added_mass, e.added_mass, rtol=1e-12)
    assert b.volume == pytest.approx(0.03, rel=1e-14)
    assert e.volume == pytest.approx(b.volume, rel=1e-12)
    # a cube gets the added mass of the sphere of equal volume, ½ρV
    assert box((0.3, 0.3, 0.3), rho=RHO).added_mass[0, 0] == pytest.approx(0.5 * RHO * 0.027, rel=1e-10)
    # face drag ½ρ Cd A
    assert b.quadratic_damping[0, 0] == pytest.approx(0.5 * RHO * 1.05 * 0.3 * 0.2)
    assert b.quadratic_damping[5, 5] == pytest.approx(RHO * 1.05 * 0.2 * (0.5**4 + 0.3**4) / 64.0)


@pytest.mark.parametrize("name", list(all_shapes()))
def test_matrices_symmetric_psd_and_positive(name):
    s = all_shapes()[name]
    assert isinstance(s, ShapeCoefficients)
    assert_symmetric_psd(s.added_mass)
    assert_symmetric_psd(s.linear_damping)
    assert np.all(s.quadratic_damping >= 0.0)
    assert s.volume > 0.0
    assert s.method
    with pytest.raises(ValueError):
        s.added_mass[0, 0] = 1.0  # read-only arrays in a frozen dataclass


def test_from_geometry_dispatch():
    np.testing.assert_allclose(
        from_geometry("cylinder", radius=0.05, length=0.4, axis="x", drag_coefficient=1.2).quadratic_damping,
        cylinder(0.05, 0.4, axis="x", cd=1.2).quadratic_damping,
    )
    np.testing.assert_allclose(
        from_geometry("box", length=0.4, width=0.2, height=0.1).added_mass, box((0.4, 0.2, 0.1)).added_mass
    )
    np.testing.assert_allclose(from_geometry("Sphere", radius=0.1, rho=1000.0).added_mass, sphere(0.1, rho=1000.0).added_mass)
    np.testing.assert_allclose(
        from_geometry("spheroid", length=1.0, radius=0.1, axis="y").added_mass, spheroid(1.0, 0.1, axis="y").added_mass
    )
    with pytest.raises(ModelError):
        from_geometry("torus", radius=1.0)
    with pytest.raises(ModelError):
        from_geometry("box", length=1.0, width=1.0)
    with pytest.raises(ModelError):
        from_geometry("cylinder", radius=-0.1, length=1.0)
    with pytest.raises(ModelError):
        from_geometry("cylinder", radius=0.1, length=1.0, axis="w")
    with pytest.raises(ModelError):
        from_geometry("sphere", radius=0.1, colour="red")


def test_translate_added_mass_matches_rigid_body_transformation():
    # Moving the reference point must agree with the kinetic energy computed at the centre:
    # ½ ν_Oᵀ M_O ν_O = ½ ν_Cᵀ M_C ν_C with v_C = v_O + ω × p (independent check).
    c = cylinder(0.05, 0.6, axis="x")
    p = np.array([0.3, -0.02, 0.05])
    t = translate(c, p)
    rng = np.random.default_rng(1)
    for _ in range(5):
        nu_O = rng.normal(size=6)
        v_C = nu_O[:3] + np.cross(nu_O[3:], p)
        nu_C = np.concatenate([v_C, nu_O[3:]])
        assert nu_O @ t.added_mass @ nu_O == pytest.approx(nu_C @ c.added_mass @ nu_C, rel=1e-12)
    # the rotational quadratic drag grows (lumped estimate), the translational is unchanged
    assert np.all(np.diag(t.quadratic_damping)[3:] >= np.diag(c.quadratic_damping)[3:])
    np.testing.assert_allclose(np.diag(t.quadratic_damping)[:3], np.diag(c.quadratic_damping)[:3])
    # with a rotation too
    R = geometry.axis_rotation("z")
    t2 = translate(cylinder(0.05, 0.6, axis="x"), p, R)
    np.testing.assert_allclose(t2.added_mass, translate(cylinder(0.05, 0.6, axis="z"), p).added_mass, atol=1e-12)


def test_bad_input_raises_model_error():
    with pytest.raises(ModelError):
        sphere(0.0)
    with pytest.raises(ModelError):
        ellipsoid(1.0, float("nan"), 1.0)
    with pytest.raises(ModelError):
        box((1.0, 2.0))
    with pytest.raises(ModelError):
        cylinder(0.1, 1.0, cd=-1.0)


def test_docstring_examples_run():
    failures, _ = doctest.testmod(geometry, verbose=False)
    assert failures == 0
