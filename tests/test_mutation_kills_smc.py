"""Properties of urvm.control.smc that mutation testing found unpinned (docs/develop.md,
"Mutation testing"). Each expected value is a closed form or a rule of the class docstring.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.linalg import block_diag
import pytest

import urvm
from urvm.control.smc import SlidingModeController
from urvm.control.vehicle_model import VehicleModel
from urvm.errors import ControllerError


@pytest.fixture(scope="module")
def model():
    return VehicleModel.from_system(urvm.load_system("paper").scaled(added_mass=1.2, damping=1.2))


@pytest.mark.parametrize("uncertainty", [1.0, (0.2, 1.0), (1.0, 0.2), -1.0])
def test_an_uncertainty_of_100_percent_is_refused(model, uncertainty):
    # beta = eps / (1 - eps) has no value at eps = 1 (|eps| is used: a sign is only a direction)
    with pytest.raises(ControllerError, match="below 1"):
        SlidingModeController(model, uncertainty=uncertainty)


def _full_block(model):
    """The model with symmetric off-diagonal quadratic damping (5 N s^2/m^2 between u and v)."""
    blocks = model.Dq_blocks.copy()
    blocks[:, 0, 1] = blocks[:, 1, 0] = 5.0
    return replace(model, Dq_blocks=blocks, Dq_flat=block_diag(*blocks))


def _no_quadratic(model):
    """The model with linear damping only (no element with quadratic damping)."""
    return replace(model, A_quad=np.zeros((0, 6)), Dq_blocks=np.zeros((0, 6, 6)), Dq_flat=np.zeros((0, 0)),
                   Dlfs_flat=np.zeros((0, 0)), lfs_select=np.zeros(0, dtype=int), has_lfs=False)


def _coupled_linear(model):
    """The model with an unsymmetric linear damping (a sway force from surge speed only, 20 N s/m),
    as a URDF's 6 x 6 linear damping may have: D_lin is taken as written, never symmetrized."""
    D_lin = model.D_lin.copy()
    D_lin[1, 0] += 20.0
    return replace(model, D_lin=D_lin)


@pytest.mark.parametrize("variant", [_full_block, _no_quadratic, _coupled_linear])
def test_the_damping_matrix_is_the_models_for_every_damping_structure(model, variant):
    # Independent implementation: VehicleModel.damping_matrix (columns of D(nu) e_i from
    # damping_times) against the controller's own path, which takes a shortcut only for
    # diagonal element blocks; sigma_D is the largest singular value (numpy's SVD). 1e-12
    # relative: the same sums in another order.
    m = variant(model)
    smc = SlidingModeController(m, dt=0.02)
    nu = np.array([0.4, -0.3, 0.2, 0.05, -0.1, 0.2])
    D = m.damping_matrix(nu)
    np.testing.assert_allclose(smc.damping_matrix(nu), D, rtol=1e-12, atol=1e-12 * np.abs(D).max())
    assert smc.sigma_D(nu) == pytest.approx(np.linalg.svd(D, compute_uv=False)[0], rel=1e-12)
    if variant is _no_quadratic:
        np.testing.assert_allclose(D, m.D_lin, rtol=0, atol=0)


def test_reset_clears_the_diagnostics_of_the_last_step(model):
    # reset's docstring: no internal state, the last step's s, K_s and rho are cleared
    smc = SlidingModeController(model, dt=0.02)
    q = np.r_[np.zeros(6), 1.0, np.zeros(len(model.arm_config))]
    from urvm.control.base import Measurement
    m = Measurement(t=0.0, q=q, v=np.zeros(6 + len(model.arm_config)), eta=np.array([1.0, 0, 0, 0, 0, 0.5]),
                    nu=np.zeros(6), tau_joint=np.zeros(len(model.arm_config)))
    smc.step_reference(m)
    assert smc.last_K_s > 0 and smc.last_rho > 0 and np.any(smc.last_s)
    smc.reset()
    assert smc.last_K_s == 0.0 and smc.last_rho == 0.0
    np.testing.assert_array_equal(smc.last_s, np.zeros(6))


def test_full_gain_matrices_enter_the_law_and_its_linearization_as_matrices(model):
    # Eq. 5-7 with Upsilon and K_D full 6 x 6 matrices (as_gain_matrix takes them; only their
    # symmetric part must be positive definite): r = Upsilon x_e, tau = K_D s + M r_dot + ...
    # Neither gain is symmetric here nor commutes with M (the paper vehicle's M has off-diagonal
    # coupling), so a transposed gain or a product taken in the other order changes the result.
    # Independent check: central finite differences of the control law at hover (inside the
    # boundary layer) against linear_gains' closed form (its docstring)
    #   K_nu = K_D + K_s/Phi I + M Upsilon,  K_eta = (K_D + K_s/Phi I + D_lin) Upsilon - K^.
    # With uncertainty 0 (beta_A = beta_D = 0) K_s is the constant d_bar + eta_margin, so inside
    # the layer the law is smooth and central differences at h = 1e-6 are exact to O(h^2) plus
    # round-off (~1e-16 |tau| / h, measured 1e-11 of the largest gain): 1e-8 of it.
    from urvm.control.base import Measurement
    from urvm.spatial import quat_from_euler_zyx

    upsilon = np.diag([0.4, 0.5, 0.6, 0.7, 0.8, 0.9]) + np.triu(np.full((6, 6), 0.05), 1)
    K_D = np.diag([10.0, 12.0, 14.0, 8.0, 9.0, 11.0]) + np.triu(np.full((6, 6), 1.5), 1)
    assert not np.allclose(upsilon, upsilon.T) and not np.allclose(K_D, K_D.T)
    assert not np.allclose(model.M @ upsilon, upsilon @ model.M)
    smc = SlidingModeController(model, dt=0.02, upsilon=upsilon, K_D=K_D, uncertainty=0.0)
    nj = len(model.arm_config)
    tj = np.zeros(nj)

    def law(eta, nu):
        q = np.r_[eta[:3], quat_from_euler_zyx(*eta[3:]), np.zeros(nj)]
        return smc.step(Measurement(t=0.0, q=q, v=np.r_[nu, np.zeros(nj)], eta=eta, nu=nu, tau_joint=tj))

    h, z = 1e-6, np.zeros(6)
    J_eta = np.column_stack([(law(h * e, z) - law(-h * e, z)) / (2 * h) for e in np.eye(6)])
    J_nu = np.column_stack([(law(z, h * e) - law(z, -h * e)) / (2 * h) for e in np.eye(6)])
    K_s = smc.hover_K_s(tj)
    K_nu = K_D + K_s / smc.phi * np.eye(6) + model.M @ upsilon
    K_eta = (K_D + K_s / smc.phi * np.eye(6) + model.D_lin) @ upsilon - model.K_restoring
    np.testing.assert_allclose(smc.linear_gains(tj)[0], K_nu, rtol=1e-14, atol=1e-12 * np.abs(K_nu).max())
    np.testing.assert_allclose(smc.linear_gains(tj)[1], K_eta, rtol=1e-14, atol=1e-12 * np.abs(K_eta).max())
    np.testing.assert_allclose(-J_nu, K_nu, rtol=0, atol=1e-8 * np.abs(K_nu).max())
    np.testing.assert_allclose(-J_eta, K_eta, rtol=0, atol=1e-8 * np.abs(K_eta).max())
    # and r is Upsilon x_e itself: at a pure position error e1 = (0.3, -0.2, 0.1), level and at
    # rest, x_e = (R^T e1, 0) with R = I, so r = Upsilon [-p; 0] for the measured position p
    p = np.array([-0.3, 0.2, -0.1])
    q = np.r_[p, 0.0, 0.0, 0.0, 1.0, np.zeros(nj)]
    s, r, r_dot, _ = smc.sliding_variables(q, np.r_[p, z[:3]], z)
    np.testing.assert_allclose(r, upsilon @ np.r_[-p, z[:3]], rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(s, r, rtol=0, atol=0)  # s = r - nu, nu = 0


def test_the_design_report_is_what_was_designed_in_json_numbers(model):
    # design_report's docstring: kind "smc", the period and the gains, diagonals where diagonal
    # (else the rows); beta = eps / (1 - eps) of the paper's 20 % (0.25); the JSON round trip
    # gives back the same report (plain floats and lists, no arrays)
    import json

    smc = SlidingModeController(model, dt=0.05, upsilon=[0.4, 0.5, 0.6, 0.7, 0.8, 0.9], K_D=10.0, phi=0.3,
                                eta_margin=2.0, disturbance_bound=7.0)
    report = smc.design_report()
    assert report == {"kind": "smc", "dt": 0.05, "upsilon": [0.4, 0.5, 0.6, 0.7, 0.8, 0.9], "K_D": [10.0] * 6,
                      "phi": 0.3, "eta_margin": 2.0, "beta_A": pytest.approx(0.25, rel=1e-15),
                      "beta_D": pytest.approx(0.25, rel=1e-15), "disturbance_bound": 7.0}
    assert json.loads(json.dumps(report)) == report
    full = np.diag([10.0, 12.0, 14.0, 8.0, 9.0, 11.0]) + np.triu(np.full((6, 6), 1.5), 1)
    assert SlidingModeController(model, K_D=full).design_report()["K_D"] == full.tolist()


@pytest.mark.parametrize("dt", [0.0, -0.02, np.inf, np.nan])
def test_the_period_must_be_a_positive_finite_number_of_seconds(model, dt):
    with pytest.raises(ControllerError, match="dt must be a positive number of seconds"):
        SlidingModeController(model, dt=dt)


@pytest.mark.parametrize("bound", [-1.0, np.inf, np.nan])
def test_the_disturbance_bound_must_be_a_non_negative_number(model, bound):
    with pytest.raises(ControllerError, match="disturbance_bound must be a non-negative number"):
        SlidingModeController(model, disturbance_bound=bound)


def test_the_literal_bound_takes_a_zero_disturbance_bound_but_no_other(model):
    # switching_bound="literal" is the SVD bound of the model-error terms alone: a coupling bound
    # would be the other reading, but 0 (no coupling bound) says the same as none at all
    smc = SlidingModeController(model, switching_bound="literal", disturbance_bound=0.0)
    assert smc.disturbance_bound == 0.0 and smc.eta_margin == 0.0
    for bound in (1.0, 5.0):
        with pytest.raises(ControllerError, match="takes no eta_margin"):
            SlidingModeController(model, switching_bound="literal", disturbance_bound=bound)


def test_without_added_mass_the_bound_has_no_acceleration_term(model):
    # rho = beta_A sigma(M_A) (|r_dot| + sqrt(3) |nu| |r|) + beta_D sigma(D) |r| + d_bar
    # (docs/controllers.md): with no added mass sigma(M_A) = 0, so rho does not depend on r_dot,
    # and at nu = r = 0 it is d_bar alone (the given disturbance_bound)
    no_added_mass = replace(model, M_A=np.zeros((6, 6)))
    smc = SlidingModeController(no_added_mass, disturbance_bound=3.0)
    z, tj = np.zeros(6), np.zeros(len(model.arm_config))
    assert smc.bound(z, z, np.array([1.0, -2.0, 0.5, 0.3, 0.2, -0.1]), tj) == 3.0
    nu, r = np.array([0.3, 0.1, 0.0, 0.0, 0.0, 0.2]), np.array([0.1, -0.2, 0.05, 0.0, 0.1, 0.0])
    assert smc.bound(nu, r, 10.0 * r, tj) == smc.bound(nu, r, z, tj)
    # the same model with its added mass has the term
    assert SlidingModeController(model, disturbance_bound=3.0).bound(z, z, np.ones(6), tj) > 3.0


@pytest.mark.parametrize("uncertainty", [0.2, (0.2, 0.0), (0.0, 0.3)])
def test_the_bound_is_the_rho_of_the_step_and_its_closed_form(model, uncertainty):
    # bound()'s docstring: rho, the bound of ||dM r_dot + dC r + dD r + d|| (docs/controllers.md)
    #   rho = beta_A sigma(M_A) (|r_dot| + sqrt(3) |nu| |r|) + beta_D sigma(D(nu)) |r| + d_bar,
    # beta = eps / (1 - eps), d_bar = the arm's restoring bound + |tau_joint| with no
    # disturbance_bound. Against the same sum in NumPy (SVDs of M_A and of the model's D(nu))
    # and against the rho the step computed inline at that state (last_rho). 1e-12 relative.
    smc = SlidingModeController(model, dt=0.02, uncertainty=uncertainty)
    nj = len(model.arm_config)
    from urvm.control.base import Measurement

    q = np.r_[0.2, -0.1, 0.05, 0.0, 0.0, np.sin(0.15), np.cos(0.15), np.zeros(nj)]  # 0.3 rad of yaw
    eta = np.array([0.2, -0.1, 0.05, 0.0, 0.0, 0.3])
    nu = np.array([0.4, -0.3, 0.2, 0.05, -0.1, 0.2])
    tj = np.array([40.0, -5.0, 3.0])[:nj]
    _s, r, r_dot, _ = smc.sliding_variables(q, eta, nu)
    eps_A, eps_D = (uncertainty, uncertainty) if np.ndim(uncertainty) == 0 else uncertainty
    beta_A, beta_D = eps_A / (1 - eps_A), eps_D / (1 - eps_D)
    sigma_A = np.linalg.svd(model.M_A, compute_uv=False)[0]
    sigma_D = np.linalg.svd(model.damping_matrix(nu), compute_uv=False)[0]
    nr = np.linalg.norm(r)
    expected = (beta_A * sigma_A * (np.linalg.norm(r_dot) + np.sqrt(3.0) * np.linalg.norm(nu) * nr)
                + beta_D * sigma_D * nr + model.arm_restoring_bound + np.linalg.norm(tj))
    assert smc.bound(nu, r, r_dot, tj) == pytest.approx(expected, rel=1e-12)
    smc.step_reference(Measurement(t=0.0, q=q, v=np.r_[nu, np.zeros(nj)], eta=eta, nu=nu, tau_joint=tj))
    assert smc.last_rho == pytest.approx(expected, rel=1e-12)
    assert smc.last_K_s == pytest.approx(expected + smc.eta_margin, rel=1e-12)


def test_an_unsymmetric_linear_damping_is_the_models_as_written(tmp_path):
    # A URDF's 6 x 6 linear damping may couple the axes unsymmetrically (the parser asks only
    # that its symmetric part dissipates); the plant applies it as written (hydro_table: the
    # element's force is -X^T D_e X nu), so the controller's model must hold the same matrix,
    # D_lin = A_e^T D_e A_e for the one vehicle element (A_e = X_ej at the root joint), not its
    # symmetric part, and the sliding-mode law's D(nu) r must use it too.
    from pathlib import Path

    source = Path(__file__).resolve().parents[1] / "models" / "urdf" / "workclass_rov.urdf"
    text = source.read_text()
    diagonal = "<linear_damping>-74.82  -69.48  -728.4  -268.8  -309.77  -105</linear_damping>"
    assert text.count(diagonal) == 1
    D_e = np.diag([74.82, 69.48, 728.4, 268.8, 309.77, 105.0])
    D_e[1, 0] = 20.0  # a sway force from surge speed alone
    coupled = tmp_path / "coupled_rov.urdf"
    coupled.write_text(text.replace(diagonal, "<linear_damping>" + " ".join(f"{-x:g}" for x in D_e.ravel()) + "</linear_damping>"))
    plain_path = tmp_path / "plain_rov.urdf"
    plain_path.write_text(text)
    system = urvm.load_system(str(coupled))
    (e,) = [el for el in system.system_model.elements if el.owner == "vehicle"]
    plain_system = urvm.load_system(str(plain_path))
    (e0,) = [el for el in plain_system.system_model.elements if el.owner == "vehicle"]
    dD = e.linear_damping - e0.linear_damping  # the coupling, in the body frame (FRD: its sign may flip)
    assert abs(dD[1, 0]) == pytest.approx(20.0, rel=1e-12) and np.count_nonzero(dD) == 1
    m, plain = VehicleModel.from_system(system), VehicleModel.from_system(plain_system)
    np.testing.assert_allclose(m.D_lin - plain.D_lin, e.X_ej.T @ dD @ e.X_ej, rtol=0, atol=1e-9)
    assert not np.allclose(m.D_lin, m.D_lin.T)
    smc = SlidingModeController(m, dt=0.02)
    nu = np.array([0.4, -0.3, 0.2, 0.05, -0.1, 0.2])
    D = m.damping_matrix(nu)
    np.testing.assert_allclose(smc.damping_matrix(nu), D, rtol=1e-12, atol=1e-12 * np.abs(D).max())
    assert smc.sigma_D(nu) == pytest.approx(np.linalg.svd(D, compute_uv=False)[0], rel=1e-12)
