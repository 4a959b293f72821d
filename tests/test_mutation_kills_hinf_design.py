"""The augmented plant of the H-infinity synthesis (urvm.control.hinf.mixed_sensitivity), against
its block transfer matrix, for a plant with a direct feedthrough: mutation testing found the
``D`` blocks unpinned because the vehicle's model is strictly proper (docs/develop.md,
"Mutation testing")."""

from __future__ import annotations

import control
import numpy as np
import pytest

from urvm.control.hinf.mixed_sensitivity import mixed_sensitivity_plant, paper_weights


def test_the_augmented_plant_is_its_block_transfer_matrix():
    # inputs [r, u], outputs [z1, z2, e] with e = r - G u, z1 = w_p e, z2 = w_r G u (the
    # docstring's mixed-sensitivity arrangement), so P(s) = [[w_p, -w_p G], [0, w_r G], [1, -G]]
    # at every s. G = (s + 2)/(s + 1) has D = 1, so the feedthrough blocks count. Compared
    # with the frequency responses of the parts at four frequencies, 1e-9 relative.
    G = control.ss([[-1.0]], [[1.0]], [[1.0]], [[1.0]])
    w_p = paper_weights()[0]
    w_r = control.tf([0.1, 0.1], [0.01, 1.0])  # proper, so w_r G is proper
    P = mixed_sensitivity_plant(G, w_p, w_r)
    for w in (0.01, 0.3, 2.0, 50.0):
        s = 1j * w
        g, wp, wr = (complex(np.squeeze(control.evalfr(sys, s))) for sys in (G, w_p, w_r))
        expected = np.array([[wp, -wp * g], [0.0, wr * g], [1.0, -g]])
        np.testing.assert_allclose(np.asarray(control.evalfr(P, s)), expected, rtol=1e-9, atol=1e-12)


def test_the_cached_design_with_explicit_weights_is_synthesized_afresh():
    # design_hinf_cached's docstring: only the paper's weights are cached; explicit weights are
    # synthesized afresh, so the result is design_hinf's own (the same LMI problem: the same gamma)
    from urvm.control.hinf.controller import design_hinf, design_hinf_cached

    G = control.ss([[0.0, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])  # 1/(s(s+1))
    w_p, w_r = paper_weights()
    fresh = design_hinf(G, w_p, w_r)
    cached = design_hinf_cached(G, w_p, w_r)
    assert cached is not None and cached.gamma == fresh.gamma and cached.K.nstates == fresh.K.nstates


def test_residualizing_a_fast_mode_counts_it_and_keeps_the_dc_gain():
    # K(s) = 1/(s + 1) + 1/(s + 1000) (diagonal realization): above omega_max = 100 rad/s one
    # mode, so one is residualized, one is kept; singular perturbation keeps the DC gain exactly
    # (1 + 1/1000) and the slow mode's pole (-1). Round-off only: 1e-12.
    from urvm.control.hinf.controller import residualize_fast

    K = control.ss(np.diag([-1.0, -1000.0]), [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    reduced, n_fast = residualize_fast(K, 100.0)
    assert n_fast == 1 and reduced.nstates == 1
    np.testing.assert_allclose(np.real(reduced.poles()), [-1.0], rtol=1e-12)
    assert complex(np.squeeze(control.evalfr(reduced, 0.0))).real == pytest.approx(1.001, rel=1e-12)


def test_a_control_period_equal_to_the_lag_is_allowed():
    """check_rate's contract (its message: "use dt <= actuator_time_constant"): dt equal to the
    lag passes, a longer one warns once; no lag given, nothing to check."""
    from urvm.control.hinf.controller import check_rate

    K = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    assert check_rate(K, 0.07, 0.07) == []
    assert len(check_rate(K, 0.0701, 0.07)) == 1
    assert check_rate(K, 1.0, None) == []


def test_a_slow_controller_is_left_alone_and_nothing_is_reported(caplog):
    """Modes slower than 1/dt need no residualization: the realization is kept as given and the
    INFO line about removed modes is not written (a 1 rad/s mode at dt = 0.02 s, 1/dt = 50 rad/s)."""
    import logging

    from urvm.control.hinf.controller import HinfController

    K = control.ss([[-1.0]], [[1.0]], [[2.0]], [[0.5]])
    with caplog.at_level(logging.INFO, logger="urvm.control.hinf.controller"):
        ctrl = HinfController.from_statespace(control.append(*[K] * 6), 0.02)
    assert ctrl.residualized_modes == 0
    assert not [r for r in caplog.records if "residualized" in r.getMessage()]


def test_the_test_vehicles_inertia_is_the_published_one_turned_into_frd():
    """sf30k_linear_model's docstring: the published (ROS body axes) rigid inertia and added mass
    turned into FRD, a rotation by pi about x. The expected inertia is built independently with
    Pinocchio: the rigid body as ``pin.Inertia`` (centre of mass at the origin) moved by
    ``SE3(Rx(pi), 0).act``, the symmetrized added mass by the same rotation's 6 x 6 motion
    transform, ``X M_A X^T``. The model's inertia is read back from ``B = [M^-1; 0]``. Tolerance
    1e-9 relative: one 6 x 6 inversion of a matrix of condition ~30 (round-off ~1e-14)."""
    import pinocchio as pin

    from urvm.control.hinf.mixed_sensitivity import sf30k_linear_model
    from urvm.model import published as pub

    to_frd = pin.SE3(pin.utils.rpyToMatrix(np.pi, 0.0, 0.0), np.zeros(3))
    rigid = to_frd.act(pin.Inertia(pub.SF30K_MASS, np.zeros(3), pub.sf30k_inertia_matrix())).matrix()
    X = to_frd.action
    added = X @ (0.5 * (pub.SF30K_ADDED_MASS + pub.SF30K_ADDED_MASS.T)) @ X.T
    M = np.linalg.inv(np.asarray(sf30k_linear_model().B)[:6, :6])
    np.testing.assert_allclose(M, rigid + added, rtol=1e-9, atol=1e-9 * np.abs(rigid + added).max())
    # by hand: y and z reverse, so the surge-sway added mass changes sign, sway-heave's does not
    assert M[0, 1] - rigid[0, 1] == pytest.approx(-pub.SF30K_ADDED_MASS[0, 1], rel=1e-9)
    assert M[1, 2] - rigid[1, 2] == pytest.approx(pub.SF30K_ADDED_MASS[1, 2], rel=1e-9)


def test_a_weight_left_out_is_the_papers():
    """design_hinf's docstring: a weight not given is the paper's (paper_weights). Given one
    weight only, the design is the one with that weight and the paper's other: the same LMI
    problem, so the same gamma (to the solver's determinism: equal), on 1/(s(s+1))."""
    from urvm.control.hinf.controller import design_hinf

    G = control.ss([[0.0, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    w_p, w_r = paper_weights()
    w_r_other = control.tf([0.2, 0.1], [0.01, 1.0])
    full = design_hinf(G, w_p, w_r_other)
    assert design_hinf(G, w_r=w_r_other).gamma == pytest.approx(full.gamma, rel=1e-9)
    w_p_other = 0.5 * w_p
    assert design_hinf(G, w_p=w_p_other).gamma == pytest.approx(design_hinf(G, w_p_other, w_r).gamma, rel=1e-9)


def test_the_default_thruster_lag_is_the_papers():
    """The paper's section 4.1: thrusters of first order with a time constant of 0.07 (s). By
    default from_statespace checks the control period against it: 0.1 s warns, 0.05 s does not."""
    import warnings

    from urvm.control.hinf.controller import PAPER_THRUSTER_LAG, ControllerRateWarning, HinfController

    assert PAPER_THRUSTER_LAG == 0.07
    K = control.ss(-np.eye(6), np.eye(6), np.eye(6), np.zeros((6, 6)))  # 1 rad/s modes: nothing to residualize
    with pytest.warns(ControllerRateWarning, match="actuator_time_constant = 0.07"):
        HinfController.from_statespace(K, 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ControllerRateWarning)
        HinfController.from_statespace(K, 0.05)


def test_the_cache_keys_designs_by_plant_and_options():
    """design_hinf_cached's docstring: designs with the paper's weights and hashable options are
    memoized on the plant's matrices; anything else is synthesized afresh. So a repeated call is
    the very same design object; input_disturbance=False is the default (the same entry); w_d as a
    number, a vector or a matrix is one scaling (the same level, 1e-9); an explicit weight is
    designed with that weight (design_hinf's level, not the cached paper design's)."""
    from urvm.control.hinf.controller import design_hinf, design_hinf_cached

    G = control.ss([[0.0, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])  # 1/(s(s+1))
    paper = design_hinf_cached(G)
    assert design_hinf_cached(G) is paper
    assert design_hinf_cached(G, input_disturbance=False) is paper
    levels = [design_hinf_cached(G, input_disturbance=True, w_d=w).gamma
              for w in (2.0, np.array([2.0]), np.array([[2.0]]))]
    assert levels == pytest.approx([levels[0]] * 3, rel=1e-9)
    assert design_hinf_cached(G, input_disturbance=True, w_d=np.array([2.0])).gamma == levels[1]
    w_p = 0.5 * paper_weights()[0]
    own = design_hinf_cached(G, w_p=w_p)
    assert own.gamma == pytest.approx(design_hinf(G, w_p=w_p).gamma, rel=1e-9)
    assert own.gamma != pytest.approx(paper.gamma, rel=1e-3)


def test_residualizing_a_one_state_controller_and_a_static_gain():
    # K(s) = 1/(s + 1000), above omega_max = 100 rad/s: its one mode goes and the static gain left
    # is its DC gain 1/1000 (singular perturbation keeps it exactly); a static gain has no mode to
    # remove and comes back as it is, with a count of 0 (residualize_fast's contract)
    from urvm.control.hinf.controller import residualize_fast

    reduced, n_fast = residualize_fast(control.ss([[-1000.0]], [[1.0]], [[1.0]], [[0.0]]), 100.0)
    assert n_fast == 1 and reduced.nstates == 0
    assert float(np.squeeze(reduced.D)) == pytest.approx(1e-3, rel=1e-12)
    static = control.ss([], [], [], [[2.0]])
    same, n0 = residualize_fast(static, 100.0)
    assert n0 == 0 and same is static
    slow = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])  # every mode below omega_max: nothing to do
    kept, n1 = residualize_fast(slow, 100.0)
    assert n1 == 0 and kept is slow


def test_the_sampled_loop_radius_of_an_integrator_under_a_static_gain():
    """G = 1/s held by ZOH at dt under u = -k y: x+ = (1 - k dt) x, radius |1 - k dt| (closed
    form); an inner gain g adds: |1 - (k + g) dt|. The controller carries one decoupled state
    (pole 0.2, no input, no output), so the loop's radius is the larger of the two. With a
    first-order lag T the plant has two states; the expected radius is built independently with
    scipy.signal.cont2discrete (ZOH) of the lagged plant [[0, 1], [0, -1/T]], [0; 1/T]. Round-off
    only: 1e-12."""
    import scipy.signal

    from urvm.control.hinf.controller import sampled_loop_radius

    G = control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    dt, k, g, T = 0.1, 5.0, 2.0, 0.07
    K_d = control.ss([[0.2]], [[0.0]], [[0.0]], [[k]], dt)
    assert sampled_loop_radius(G, K_d) == pytest.approx(abs(1 - k * dt), rel=1e-12)
    assert sampled_loop_radius(G, K_d, inner_gain=np.array([[g]])) == pytest.approx(abs(1 - (k + g) * dt), rel=1e-12)
    Ad, Bd, *_ = scipy.signal.cont2discrete((np.array([[0.0, 1.0], [0.0, -1 / T]]), np.array([[0.0], [1 / T]]),
                                             np.array([[1.0, 0.0]]), np.zeros((1, 1))), dt, method="zoh")
    expected = max(np.max(np.abs(np.linalg.eigvals(Ad - Bd @ np.array([[k, 0.0]])))), 0.2)
    assert sampled_loop_radius(G, K_d, actuator_time_constant=T) == pytest.approx(expected, rel=1e-12)


def test_the_sampled_loop_radius_of_a_static_controller():
    # the same loop as above with a static gain: radius |1 - k dt| = 0.5 (closed form)
    from urvm.control.hinf.controller import sampled_loop_radius

    G = control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    assert sampled_loop_radius(G, control.ss([], [], [], [[5.0]], 0.1)) == pytest.approx(0.5, rel=1e-12)


@pytest.mark.parametrize("dt", [0.0, -0.1, float("inf"), float("nan")])
def test_a_control_period_that_is_not_a_positive_number_is_refused(dt):
    # from_statespace's contract: dt a positive number of seconds (ControllerError naming it)
    from urvm.control.hinf.controller import HinfController
    from urvm.errors import ControllerError

    K = control.ss(-np.eye(6), np.eye(6), np.eye(6), np.zeros((6, 6)))
    with pytest.raises(ControllerError, match="dt must be a positive number"):
        HinfController.from_statespace(K, dt)


def test_a_controller_needs_six_inputs_and_six_outputs():
    # the pose error in, the wrench out: six and six (a 6-in, 1-out controller is refused too)
    from urvm.control.hinf.controller import HinfController
    from urvm.errors import ControllerError

    with pytest.raises(ControllerError, match="6 inputs and 6 outputs"):
        HinfController(control.ss([], [], [], np.ones((1, 6)), 0.1))
    with pytest.raises(ControllerError, match="6 inputs and 6 outputs"):
        HinfController(control.ss([], [], [], np.ones((6, 1)), 0.1))


def test_a_zero_lag_is_no_lag():
    """check_rate and sampled_loop_radius read actuator_time_constant = 0 as no actuator lag
    (their condition: a lag "> 0"): nothing to warn about, and the loop of the integrator under a
    static gain has the no-lag radius |1 - k dt| (closed form)."""
    from urvm.control.hinf.controller import check_rate, sampled_loop_radius

    G = control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    assert check_rate(G, 0.1, 0.0) == []
    K_d = control.ss([[0.2]], [[0.0]], [[0.0]], [[5.0]], 0.1)
    assert sampled_loop_radius(G, K_d, actuator_time_constant=0.0) == pytest.approx(0.5, rel=1e-12)


def _discrete_controller(dt=0.1, seed=18):
    # a 2-state discrete 6-in 6-out controller with no symmetry (a transposed product differs)
    rng = np.random.default_rng(seed)
    A = 0.5 * rng.standard_normal((2, 2))
    B, C, D = rng.standard_normal((2, 6)), rng.standard_normal((6, 2)), rng.standard_normal((6, 6))
    return A, B, C, D, control.ss(A, B, C, D, dt)


def _measurement(eta):
    from urvm.control.base import Measurement

    return Measurement(t=0.0, q=np.zeros(7), v=np.zeros(6), eta=np.asarray(eta, dtype=float), nu=np.zeros(6),
                       tau_joint=np.zeros(0))


def test_the_controller_steps_its_state_space_recursion():
    """HinfController's docstring: ``tau = tau_0 + C x + D e``, ``x+ = A x + B e``, ``e = eta_d -
    eta``; without tau_0 and eta_d both are zero (six of each). Three steps of a given discrete
    controller against that recursion written out by hand (x0 = 0); ``state`` is x after each
    step, and reset puts it back to 0. Round-off only: 1e-12."""
    from urvm.control.hinf.controller import HinfController

    A, B, C, D, K_d = _discrete_controller()
    ctrl = HinfController(K_d)
    assert ctrl.dt == 0.1 and ctrl.tau_0.shape == (6,) and ctrl.eta_d.shape == (6,)
    x = np.zeros(2)
    for eta in ([0.3, -0.2, 0.1, 0.05, -0.04, 0.02], [1.0, 2.0, -3.0, 0.5, 0.1, -0.3], [0.0] * 5 + [1.0]):
        e = -np.asarray(eta)  # eta_d = 0, angles within (-pi, pi]: no wrap
        tau = C @ x + D @ e
        x = A @ x + B @ e
        np.testing.assert_allclose(ctrl.step(_measurement(eta)), tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ctrl.state, x, rtol=1e-12, atol=1e-12)
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.state, np.zeros(2))


def test_the_trim_and_the_set_point_enter_the_step():
    """``tau = tau_0 + C x + D e`` with ``e = eta_d - eta``: at eta = eta_d the first step (x0 = 0)
    is tau_0 exactly; one metre off in x, the first step adds D's first column times -1."""
    from urvm.control.hinf.controller import HinfController

    *_, D, K_d = _discrete_controller()
    tau_0, eta_d = np.arange(1.0, 7.0), np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    ctrl = HinfController(K_d, tau_0=tau_0, eta_d=eta_d)
    np.testing.assert_array_equal(ctrl.step(_measurement(eta_d)), tau_0)
    ctrl.reset()
    np.testing.assert_allclose(ctrl.step(_measurement(eta_d + np.eye(6)[0])), tau_0 - D[:, 0], rtol=1e-12)


def test_the_angle_errors_wrap_and_the_positions_do_not():
    """error's docstring: ``e = eta_d - eta`` with the angle errors wrapped to (-pi, pi]: an error
    of -3.5 rad is 2 pi - 3.5, one of 3.5 rad is 3.5 - 2 pi, 7 rad is 7 - 2 pi; position errors of
    7 m stay 7 m. Round-off: 1e-12."""
    from urvm.control.hinf.controller import HinfController

    ctrl = HinfController(_discrete_controller()[-1])
    e = ctrl.error(np.array([-7.0, 7.0, 0.5, 3.5, -3.5, -7.0]))
    np.testing.assert_allclose(e, [7.0, -7.0, -0.5, 2 * np.pi - 3.5, 3.5 - 2 * np.pi, 7.0 - 2 * np.pi], rtol=1e-12)


def test_a_controller_from_a_state_space_reports_no_synthesis():
    """design_report's docstring: built from a given controller, gamma and order are None, no
    synthesis keys; running_order is the discrete controller's states, residualized_modes 0,
    loop_radius None (not judged), dt the period."""
    from urvm.control.hinf.controller import HinfController

    report = HinfController(_discrete_controller()[-1]).design_report()
    assert report == {"kind": "hinf", "gamma": None, "order": None, "running_order": 2, "residualized_modes": 0,
                      "loop_radius": None, "dt": 0.1}


def test_the_design_report_of_a_synthesis_and_its_route():
    """design_report's docstring: gamma and order of the synthesis with the solver's gamma_opt,
    max_pole_real, solver and total_time, non-finite numbers as None (JSON has no inf); the
    synthesis route and its note only when the route is not the default LMI or a note was
    written. The report is a stand-in object with those fields (the synthesis itself is tested in
    tests/test_hinf_lmi.py)."""
    from types import SimpleNamespace

    from urvm.control.hinf.controller import HinfController, HinfDesign

    *_, K_d = _discrete_controller()
    K = control.ss(-np.eye(3), np.ones((3, 6)), np.ones((6, 3)), np.zeros((6, 6)))

    def report_of(**report):
        info = HinfDesign(K=K, G=K, P=K, gamma=0.25, report=SimpleNamespace(**report))
        return HinfController(K_d, design_info=info).design_report()

    lmi = report_of(gamma_opt=float("inf"), max_pole_real=-0.5, solver="CLARABEL", total_time=1.5)
    assert lmi["gamma"] == 0.25 and lmi["order"] == 3 and lmi["running_order"] == 2
    assert lmi["gamma_opt"] is None and lmi["max_pole_real"] == -0.5 and lmi["solver"] == "CLARABEL"
    assert lmi["total_time"] == 1.5 and "synthesis" not in lmi and "synthesis_note" not in lmi
    assert "max_pole_real" not in report_of(solver="CLARABEL")  # a field the report lacks is left out
    riccati = report_of(method="riccati")
    assert riccati["synthesis"] == "riccati" and "synthesis_note" not in riccati
    noted = report_of(method="lmi", method_note="the Riccati route failed; the LMI was solved")
    assert noted["synthesis"] == "lmi" and noted["synthesis_note"] == "the Riccati route failed; the LMI was solved"
    assert report_of(gamma_opt=float("nan"))["gamma_opt"] is None
    ctrl = HinfController(K_d)
    ctrl.loop_radius = float("inf")
    assert ctrl.design_report()["loop_radius"] is None
    ctrl.loop_radius = 0.75
    assert ctrl.design_report()["loop_radius"] == 0.75


def test_a_discrete_controller_runs_at_its_own_period_only():
    """from_statespace: a discrete controller is run as it is at its own period (to round-off,
    1e-12 relative), and refused, naming both periods, at another one; one part in 1e9 is another
    period. No lag check: actuator_time_constant=None."""
    from urvm.control.hinf.controller import HinfController
    from urvm.errors import ControllerError

    *_, K_d = _discrete_controller(dt=0.02)
    ctrl = HinfController.from_statespace(K_d, 0.02, actuator_time_constant=None)
    assert ctrl.K_d is K_d and ctrl.residualized_modes == 0
    assert HinfController.from_statespace(K_d, 0.02 * (1 + 1e-14), actuator_time_constant=None).K_d is K_d
    with pytest.raises(ControllerError, match="dt = 0.02, not 0.1"):
        HinfController.from_statespace(K_d, 0.1, actuator_time_constant=None)
    with pytest.raises(ControllerError, match="not 0.02000000002"):
        HinfController.from_statespace(K_d, 0.02 * (1 + 1e-9), actuator_time_constant=None)


def test_the_residualization_is_logged_with_its_threshold(caplog):
    """from_statespace's docstring: the modes faster than 1/dt are residualized and the
    ``urvm.control.hinf.controller`` logger says how many at INFO level. A 1000 rad/s mode per
    axis at dt = 0.02 s: 6 modes above 1/dt = 50 rad/s."""
    import logging

    from urvm.control.hinf.controller import HinfController

    K = control.ss(-1000.0 * np.eye(6), np.eye(6), np.eye(6), np.zeros((6, 6)))
    with caplog.at_level(logging.INFO, logger="urvm.control.hinf.controller"):
        ctrl = HinfController.from_statespace(K, 0.02)
    assert ctrl.residualized_modes == 6 and ctrl.K_d.nstates == 0
    messages = [r.getMessage() for r in caplog.records if "residualized" in r.getMessage()]
    assert len(messages) == 1 and "had 6 modes faster than 1/dt = 50 rad/s" in messages[0]
    assert "the fastest at 1e+03 rad/s, dt = 0.02 s" in messages[0]


@pytest.fixture(scope="module")
def paper_vehicle():
    import urvm
    from urvm.control.vehicle_model import VehicleModel

    return VehicleModel.from_system(urvm.load_system("paper"))


@pytest.mark.parametrize("k, unstable", [(100.0, False), (-100.0, True)])
def test_the_design_warns_when_its_sampled_loop_is_unstable(monkeypatch, paper_vehicle, k, unstable):
    """design's docstring: loop_radius is the linearized sampled loop's spectral radius, with a
    ControllerRateWarning when it is not below 1. The synthesis is replaced by a given controller
    (so no LMI is solved; design_hinf is tested in tests/test_hinf_lmi.py): a proportional gain
    u = k e on every axis (plus 6 decoupled slow states, which sampled_loop_radius needs, see the
    xfail above). k = 100 (N/m, N m/rad) is a weak spring on the damped vehicle: stable, radius
    below 1 (0.99980 computed). k = -100 is positive feedback on the yaw, which has no restoring
    moment: psi'' = +100/I_z psi grows as exp(sqrt(100/I_z) t), so the radius exceeds 1."""
    import warnings

    from urvm.control.hinf import controller as hc

    K = control.ss(-np.eye(6), np.zeros((6, 6)), np.zeros((6, 6)), k * np.eye(6))
    monkeypatch.setattr(hc, "design_hinf", lambda G, w_p, w_r, **kw: hc.HinfDesign(K=K, G=G, P=G, gamma=1.0,
                                                                                   report=None))
    if unstable:
        with pytest.warns(hc.ControllerRateWarning, match="is unstable"):
            ctrl = hc.HinfController.design(paper_vehicle, dt=0.02, cache=False)
        assert ctrl.loop_radius > 1.0
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("error", hc.ControllerRateWarning)
            ctrl = hc.HinfController.design(paper_vehicle, dt=0.02, cache=False)
        assert 0.99 < ctrl.loop_radius < 1.0
    np.testing.assert_array_equal(ctrl.tau_0, paper_vehicle.trim)
