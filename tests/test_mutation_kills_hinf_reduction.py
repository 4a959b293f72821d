"""Controller reduction (urvm.control.hinf.reconstruction.reduce_controller), written for the
mutants that survived the suite: closed forms of balanced truncation.

* Truncation to order 0 of a stable controller keeps its feedthrough: ``K = 1/(s + 1) + 0.5``
  becomes the static gain 0.5 (balanced truncation keeps ``D``; Zhou, Doyle & Glover, *Robust
  and Optimal Control*, section 7.2).
* The unstable part is kept whole (the additive decomposition ``K = K_s + K_u`` by a
  block-diagonalizing Sylvester transform): ``K = 1/(s + 1) + 1/(s - 2)`` truncated to one
  state is exactly ``1/(s - 2)``, at every frequency.
* An order outside ``0 .. n``, or below the number of unstable modes, is refused by name.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from urvm.control.hinf import reduce_controller
from urvm.errors import SynthesisError


def test_order_zero_keeps_the_feedthrough_alone():
    K = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.5]])
    Kr, gamma = reduce_controller(K, 0)
    assert Kr.nstates == 0 and gamma is None
    np.testing.assert_allclose(np.asarray(Kr.D), [[0.5]], atol=0.0)


def test_the_unstable_part_is_kept_whole():
    K = control.ss(np.diag([-1.0, 2.0]), [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    Kr, _ = reduce_controller(K, 1)
    assert Kr.nstates == 1
    np.testing.assert_allclose(np.asarray(Kr.poles()).real, [2.0], rtol=1e-12)
    for w in (0.01, 0.3, 1.0, 10.0):
        np.testing.assert_allclose(np.asarray(Kr(1j * w)).ravel(), [1.0 / (1j * w - 2.0)], rtol=1e-12)


@pytest.mark.parametrize("order", [-1, 3])
def test_an_order_outside_the_controller_is_refused(order):
    K = control.ss(np.diag([-1.0, -3.0]), [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    with pytest.raises(SynthesisError, match=f"order = {order} must be in 0 .. 2"):
        reduce_controller(K, order)


def test_an_order_below_the_unstable_modes_is_refused():
    K = control.ss(np.diag([-1.0, 2.0]), [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    with pytest.raises(SynthesisError, match="1 unstable modes; order = 0 cannot keep them"):
        reduce_controller(K, 0)


def test_a_coupled_unstable_mode_is_split_off_by_partial_fractions():
    """A non-normal K (the stable and unstable modes coupled, A = [[-1, 3], [0, 2]], B = [1, 2]',
    C = [1, 1]): by partial fractions K(s) = -1/(s + 1) + 4/(s - 2). Truncated to one state, the
    stable part goes and the unstable part stays exactly: 4/(s - 2)."""
    K = control.ss([[-1.0, 3.0], [0.0, 2.0]], [[1.0], [2.0]], [[1.0, 1.0]], [[0.0]])
    for w in (0.1, 1.0):  # the partial fractions themselves
        np.testing.assert_allclose(np.asarray(K(1j * w)).ravel(), [-1.0 / (1j * w + 1.0) + 4.0 / (1j * w - 2.0)],
                                   rtol=1e-12)
    Kr, _ = reduce_controller(K, 1)
    for w in (0.01, 0.3, 1.0, 10.0):
        np.testing.assert_allclose(np.asarray(Kr(1j * w)).ravel(), [4.0 / (1j * w - 2.0)], rtol=1e-10)


def test_the_coupling_counts_as_singular_relative_to_its_largest_singular_value():
    """_split_coupling's docstring: ``I - X Y`` is singular when its smallest singular value is
    below ``64 eps`` times its largest (at least 1): the singular values 1e6 and 1e-8 (1e-8 <
    64 eps 1e6 = 1.4e-8) are refused although 1e-8 is far above 64 eps; 1e6 and 1e-6 are not."""
    from urvm.control.hinf.reconstruction import _split_coupling

    Y = np.eye(2)
    with pytest.raises(SynthesisError, match="I - X Y is singular"):
        _split_coupling(np.diag([1.0 - 1e6, 1.0 - 1e-8]), Y)
    U, V, s = _split_coupling(np.diag([1.0 - 1e6, 1.0 - 1e-6]), Y)
    np.testing.assert_allclose(U @ np.diag(s) @ V.T, np.diag([1e6, 1e-6]), rtol=1e-9, atol=1e-12)
