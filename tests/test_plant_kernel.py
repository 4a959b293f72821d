"""The plant's compiled forward dynamics (``System.forward_dynamics`` on the compiled engine).

One compiled call, ``urvm.dynamics._aba_kernel.plant_accelerations``: the articulated-body
algorithm with added mass on the predictor's arrays packed in two, carved inside the kernel by
reference-free views, its scratch in each thread's Workspace.

References:

* the plant's reference engine (``System.with_engine("reference")``): Pinocchio's CRBA plus
  ``sum J^T M_A J`` from its LOCAL Jacobians, the hydrodynamic bias as a NumPy block product, a
  LAPACK Cholesky solve. Another algorithm on the same constants: 1e-9 relative to the largest
  component, as ``tests/test_articulated.py`` (observed about 1e-14);
* the predictor's ``predict`` (mode 0): the same passes in the same order on unpacked arrays, so
  round-off apart nothing may differ: 1e-14 relative (observed 0);
* NumPy's ``reshape`` for the view intrinsic: exact.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest
from numba import njit
from test_articulated import SYSTEMS, _rel, _states

import urvm
from urvm.dynamics import _aba_kernel
from urvm.errors import SimulationError

TOL = 1e-9


@pytest.fixture(scope="module")
def paper():
    return urvm.load_system("paper")


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_forward_dynamics_equals_the_reference_engine_and_the_predictor(name):
    system = SYSTEMS[name]()
    reference, predictor = system.with_engine("reference"), system.predictor()
    for q, v, tau in _states(system, 6, seed=31):
        qdd = system.forward_dynamics(q, v, tau)
        assert _rel(qdd, reference.forward_dynamics(q, v, tau)) < TOL
        assert _rel(qdd, predictor.predict(q, v, tau)[0]) < 1e-14


def test_other_argument_types_are_converted_not_compiled(paper):
    q, v, tau = next(_states(paper, 1, seed=7))
    qdd = paper.forward_dynamics(q, v, tau)
    kernel = paper._plant_kernel()[0]
    read_only = q.copy()
    read_only.flags.writeable = False
    strided = np.zeros(2 * paper.nv)
    strided[::2] = tau
    for args in [(list(q), list(v), list(tau)), (read_only, v, tau), (q, v, strided[::2]), (q, tuple(v), tau)]:
        np.testing.assert_array_equal(paper.forward_dynamics(*args), qdd)
    as32 = [x.astype(np.float32) for x in (q, v, tau)]  # converted to float64: the float32 values exactly
    np.testing.assert_array_equal(paper.forward_dynamics(*as32), paper.forward_dynamics(*[x.astype(float) for x in as32]))
    assert len(kernel.signatures) == 1  # one compiled signature; the others were converted


def test_wrong_sizes_raise_before_the_kernel_reads(paper):
    q, v, tau = paper.neutral(), np.zeros(paper.nv), np.zeros(paper.nv)
    with pytest.raises(ValueError, match=r"tau must have nv = 9 values, got shape \(8,\)"):
        paper.forward_dynamics(q, v, tau[:8])
    with pytest.raises(ValueError, match=r"'paper' wants q \(10,\) and v \(9,\); got \(9,\) and \(9,\)"):
        paper.forward_dynamics(q[:9], v, tau)
    with pytest.raises(ValueError, match=r"got \(10,\) and \(10,\)"):
        paper.forward_dynamics(q, np.zeros(10), tau)
    with pytest.raises(ValueError, match=r"got \(1, 10\) and \(9,\)"):
        paper.forward_dynamics(q[None], v, tau)


def test_each_call_returns_a_new_array(paper):
    q, v, tau = next(_states(paper, 1, seed=3))
    a = paper.forward_dynamics(q, v, tau)
    b = paper.forward_dynamics(q, v, 2.0 * tau)
    assert not np.shares_memory(a, b)
    np.testing.assert_array_equal(a, paper.forward_dynamics(q, v, tau))


def test_a_massless_joint_is_an_error_not_a_nan():
    system = urvm.load_system("paper")
    n = system.model.njoints - 1
    args = system.predictor()._args  # the plant packs these arrays on its first evaluation
    args[3][n] = 0.0  # the last link: no rigid inertia ...
    args[4][n] = 0.0  # ... and no added mass
    with pytest.raises(SimulationError, match="not positive definite"):
        system.forward_dynamics(system.neutral(), np.zeros(system.nv), np.zeros(system.nv))


def test_threads_write_their_own_scratch(paper):
    """Four threads evaluating different states at once get what one thread gets."""
    states = list(_states(paper, 8, seed=50))
    expected = [paper.forward_dynamics(*s) for s in states]
    results, errors = {}, []

    def worker(k):
        try:
            for _ in range(300):
                for i, s in enumerate(states[k::4]):
                    results[(k, i)] = paper.forward_dynamics(*s)
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for (k, i), qdd in results.items():
        np.testing.assert_array_equal(qdd, expected[k + 4 * i])


@njit
def _carve(flat, offset, n0, n1, n2):
    return _aba_kernel._view(flat, offset, (n0, n1, n2)).copy()


def test_the_view_intrinsic_is_numpys_reshape():
    flat = np.arange(200.0)
    np.testing.assert_array_equal(_carve(flat, 17, 3, 4, 5), flat[17:77].reshape(3, 4, 5))
    ints = np.arange(50, dtype=np.int64)
    np.testing.assert_array_equal(_carve(ints, 2, 2, 3, 4), ints[2:26].reshape(2, 3, 4))
