"""The generalized plant's plumbing of the H-infinity synthesis (urvm.control.hinf.partition):
its partition, scalings, state changes and PBH test, each against what it must preserve (the
transfer function, a null space, a known uncontrollable mode). Mutation testing found these
checked only through whole syntheses (docs/develop.md, "Mutation testing").

Transfer functions are compared at three frequencies, ``D + C (sI - A)^-1 B`` with NumPy's
solve; round-off only, so 1e-10 relative."""

from __future__ import annotations

import control
import numpy as np
import pytest

from urvm.control.hinf.partition import (
    _io_scaling, _null_basis, _partition, _Plant, _scaled_design_plant, balance_states, uncontrollable_unstable_modes,
)
from urvm.errors import SynthesisError

S = (0.3j, 2.0j, 1.0 + 5.0j)


def _tf(A, B, C, D, s):
    return D + C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B)


def _blocks(p: _Plant, s):
    """[[P11, P12], [P21, P22]] at s from the partitioned data."""
    B = np.hstack([p.B1, p.B2])
    C = np.vstack([p.C1, p.C2])
    D = np.block([[p.D11, p.D12], [p.D21, p.D22]])
    return _tf(p.A, B, C, D, s)


def _plant(seed=0, n=3, n_in=3, n_out=4):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n)) - 3.0 * np.eye(n)
    return control.ss(A, rng.normal(size=(n, n_in)), rng.normal(size=(n_out, n)), rng.normal(size=(n_out, n_in)))


def test_the_partition_is_the_plant_cut_at_nmeas_and_ncon():
    P = _plant()
    p = _partition(P, nmeas=1, ncon=2)
    assert (p.m1, p.m2, p.p1, p.p2, p.n) == (1, 2, 3, 1, 3)
    for s in S:  # reassembled, the blocks are the plant itself
        np.testing.assert_allclose(_blocks(p, s), _tf(P.A, P.B, P.C, P.D, s), rtol=1e-10)
    np.testing.assert_array_equal(p.B2, P.B[:, 1:])  # the last ncon inputs are u
    np.testing.assert_array_equal(p.C2, P.C[3:, :])  # the last nmeas outputs are y
    np.testing.assert_array_equal(p.D21, P.D[3:, :1])
    # the largest allowed channels: every output but one measured, every input but one controlled
    q = _partition(P, nmeas=3, ncon=2)
    assert (q.p1, q.p2) == (1, 3)


@pytest.mark.parametrize("nmeas, ncon, match", [(0, 1, "nmeas"), (4, 1, "nmeas"), (1, 0, "ncon"), (1, 3, "ncon")])
def test_a_partition_without_both_channels_is_refused(nmeas, ncon, match):
    # 0 < ncon < inputs and 0 < nmeas < outputs: w and z (or u and y) would be empty otherwise
    with pytest.raises(SynthesisError, match=match):
        _partition(_plant(), nmeas=nmeas, ncon=ncon)


def test_a_plant_without_states_or_with_nan_is_refused():
    with pytest.raises(SynthesisError, match="no states"):
        _partition(control.ss([], [], [], np.ones((2, 2))), nmeas=1, ncon=1)
    P = _plant()
    A = np.array(P.A)
    A[0, 0] = np.nan
    with pytest.raises(SynthesisError, match="non-finite"):
        _partition(control.ss(A, P.B, P.C, P.D), nmeas=1, ncon=1)


def test_scaling_u_and_y_scales_only_those_channels():
    # u = diag(su) u_new, y_new = diag(sy) y: P12 su, sy P21, sy P22 su; P11 unchanged
    p = _partition(_plant(1), nmeas=2, ncon=1)
    su, sy = np.array([3.0]), np.array([0.5, -2.0])
    q = p.scale_io(su, sy)
    for s in S:
        P, Q = _blocks(p, s), _blocks(q, s)
        np.testing.assert_allclose(Q[:2, :2], P[:2, :2], rtol=1e-10)
        np.testing.assert_allclose(Q[:2, 2:], P[:2, 2:] * su, rtol=1e-10)
        np.testing.assert_allclose(Q[2:, :2], sy[:, None] * P[2:, :2], rtol=1e-10)
        np.testing.assert_allclose(Q[2:, 2:], sy[:, None] * P[2:, 2:] * su, rtol=1e-10)


def test_a_state_change_keeps_the_transfer_function():
    p = _partition(_plant(2), nmeas=1, ncon=1)
    T = np.array([[2.0, 0.5, 0.0], [0.0, 1.0, -1.0], [0.3, 0.0, 4.0]])
    q = p.transform(T)
    np.testing.assert_allclose(q.A, np.linalg.solve(T, p.A @ T), rtol=1e-10, atol=1e-12)
    for s in S:
        np.testing.assert_allclose(_blocks(q, s), _blocks(p, s), rtol=1e-10)


def test_balancing_uses_powers_of_two_and_evens_out_a_badly_scaled_realization():
    # states in units 1e4 apart: A = [[-1, 1e4], [1e-4, -2]], off-diagonal entries 1e8 apart.
    # Osborne's scaling (of [[A, B], [C, 0]], so B and C weigh in too) brings them within a few
    # hundred of each other (observed 381: more than four orders of magnitude closer); the
    # transfer function is unchanged (a similarity); factors are exact powers of two (its contract).
    A = np.array([[-1.0, 1e4], [1e-4, -2.0]])
    B = np.array([[1.0], [1.0]])
    C = np.array([[1.0, 1.0]])
    t = balance_states(A, B, C)
    assert np.all(np.log2(t) == np.round(np.log2(t)))
    T = np.diag(t)
    Ab = np.linalg.solve(T, A @ T)
    assert abs(Ab[0, 1]) / abs(Ab[1, 0]) < abs(A[0, 1]) / abs(A[1, 0]) / 1e4
    for s in S:
        np.testing.assert_allclose(_tf(Ab, np.linalg.solve(T, B), C @ T, np.zeros((1, 1)), s),
                                   _tf(A, B, C, np.zeros((1, 1)), s), rtol=1e-10)
    # an already balanced realization is left as it is
    assert np.all(balance_states(np.array([[-1.0, 1.0], [1.0, -1.0]]), np.ones((2, 1)), np.ones((1, 2))) == 1.0)


def test_the_null_basis_is_orthonormal_and_spans_the_kernel():
    M = np.array([[1.0, 2.0, 3.0, 4.0], [2.0, 4.0, 6.0, 8.0]])  # rank 1: a kernel of dimension 3
    N = _null_basis(M)
    assert N.shape == (4, 3)
    np.testing.assert_allclose(M @ N, 0.0, atol=1e-12)
    np.testing.assert_allclose(N.T @ N, np.eye(3), atol=1e-12)
    assert _null_basis(np.zeros((0, 3))).shape == (3, 3)  # no constraint: the whole space
    assert _null_basis(np.eye(3)).shape == (3, 0)


def test_the_pbh_test_names_each_unstable_uncontrollable_mode_once():
    # modes 1 (unstable, not reached by B), -1 (stable, not reached: stabilizable anyway) and 2
    # (unstable, reached): only s = 1 is reported; a repeated mode is reported once
    A = np.diag([1.0, -1.0, 2.0])
    B = np.array([[0.0], [0.0], [1.0]])
    assert uncontrollable_unstable_modes(A, B) == [pytest.approx(1.0)]
    A2 = np.diag([1.0, 1.0, 2.0])
    B2 = np.array([[0.0], [0.0], [1.0]])
    assert uncontrollable_unstable_modes(A2, B2) == [pytest.approx(1.0)]
    assert uncontrollable_unstable_modes(A, np.ones((3, 1))) == []
    # a mode on the imaginary axis (an integrator) is not stabilizable either
    assert uncontrollable_unstable_modes(np.diag([0.0, -1.0]), np.array([[0.0], [1.0]])) == [pytest.approx(0.0)]


def test_the_io_scaling_gives_unit_channels_and_leaves_empty_ones_alone():
    p = _Plant(A=-np.eye(2), B1=np.ones((2, 1)), B2=np.array([[3.0, 0.0, 0.3], [4.0, 0.0, 0.4]]), C1=np.ones((1, 2)),
               C2=np.array([[0.0, 2.0]]), D11=np.zeros((1, 1)), D12=np.zeros((1, 3)), D21=np.zeros((1, 1)),
               D22=np.ones((1, 3)))
    su, sy = _io_scaling(p)
    # |(3, 4, 0)| = 5 and |(0.3, 0.4, 0)| = 0.5 are scaled to 1 (a small channel is enlarged);
    # an all-zero column keeps 1
    np.testing.assert_allclose(su, [1 / 5, 1.0, 2.0])
    np.testing.assert_allclose(sy, [1 / 2])
    q, su2, sy2 = _scaled_design_plant(p, balance=True)
    np.testing.assert_array_equal(q.D22, 0.0)  # D22 is put back on the controller at the end
    np.testing.assert_allclose(np.linalg.norm(np.vstack([q.B2, q.D12]), axis=0)[:1], 1.0)  # T^-1 only rescales rows
    r, su3, sy3 = _scaled_design_plant(p, balance=False)
    np.testing.assert_array_equal(su3, 1.0)
    np.testing.assert_array_equal(r.B2, p.B2)


def test_the_imaginary_axis_tolerance_is_relative_to_the_size_of_a():
    # _unstable_eigs: "not in the open left half plane (with a tolerance)", the tolerance 1e-9 ||A||_1.
    # Beside a mode at -1000 (||A||_1 = 1000), a mode at -1e-8 is within 1e-6 of the axis: an
    # integrator as far as round-off can tell, and B does not reach it, so it is reported.
    A = np.diag([-1e-8, -1000.0])
    B = np.array([[0.0], [1.0]])
    assert uncontrollable_unstable_modes(A, B) == [pytest.approx(-1e-8, abs=1e-12)]
