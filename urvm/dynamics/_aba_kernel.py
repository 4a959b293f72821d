"""Compiled kernels of :mod:`urvm.dynamics.articulated` (numba; read that module's docstring first).

Conventions are Pinocchio's: spatial vectors ``[linear; angular]`` in each joint's LOCAL frame
about its origin; a joint's placement in its parent ``(R, p)`` maps child coordinates to the
parent's, ``x_parent = R x_child + p``. The motion transform parent -> child is
``X = [[R^T, -R^T [p]x], [0, R^T]]`` and a force goes back child -> parent with ``X^T``.

The arrays of the compiled model (built by :class:`~urvm.dynamics.articulated.CouplingPredictor`):

* ``topo (n+1, 4)`` int: parent, kind, idx_q, idx_v of joint i (row 0, the universe, unused);
* ``axes (n+1, 3)``: joint axis in the joint frame; ``place (n+1, 12)``: placement R (row-major), p;
* per slot s (slot i = the bodies on joint i, slot n+1+k = arm k's links welded to the vehicle,
  the last slot = the vehicle body alone, without those links):
  ``inertia``, ``added_mass``, ``damping`` (6, 6) each, ``buoyancy (4,)`` = [force along the
  world's z, centre of buoyancy];
* quadratic / forward-speed damping elements sorted by slot, ``quad_ptr (n_slots+1)`` their
  ranges and ``quad_mats (m, 3, 6, 6)`` = [X element <- joint, D_quad, D_lfs];
* ``arm_roots (n_arms, r)`` (-1 padded), ``arm_mount (n_arms, 3)``; ``fluid`` = [g_N, v_current_N].

The plant's forward dynamics (:func:`plant_accelerations`, what ``System.forward_dynamics``
calls) reads the same arrays packed in two by :func:`pack_plant` and carves them back with
:func:`_view`, which costs nothing where numba's ``reshape`` costs about 70 ns a view.

Speed notes (measured in docs/benchmarks.md, section 4): numba counts references of every array
view with atomic operations, so the passes first take untracked aliases of their array
arguments (:func:`_untracked`); slice assignments (``a[i] = b``, ``a[0:3] += t``) cost tens of
ns each or allocate, so the hot loops assign element by element. No ``fastmath``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.core.imputils import impl_ret_untracked
from numba.core import config
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

from urvm.spatial import quat_rotation_entries

FREE_FLYER, REVOLUTE, REVOLUTE_UNBOUNDED, PRISMATIC = 0, 1, 2, 3

_quat_rotation = njit(cache=True, inline="always")(quat_rotation_entries)  # R_NB of (x, y, z, w), urvm.spatial


@intrinsic
def _view(typingctx, flat, offset, shape):
    """``flat[offset : offset + prod(shape)].reshape(shape)`` without numba's reshape (a call into
    its C helper, about 70 ns each, where this costs nothing): a C-contiguous view of the 1-D
    C-contiguous ``flat`` sharing its memory. The view holds no reference (no reference counting,
    which costs atomic operations on every view): it lives only inside the kernel that carves it,
    while ``flat``, an argument, is alive, and is never returned. The caller keeps the range
    inside ``flat``."""
    if not (isinstance(flat, types.Array) and flat.ndim == 1 and flat.layout == "C"
            and isinstance(offset, types.Integer) and isinstance(shape, types.UniTuple)
            and isinstance(shape.dtype, types.Integer)):
        return None
    ndim = shape.count
    view_type = types.Array(flat.dtype, ndim, "C")

    def codegen(context, builder, signature, args):
        src = make_array(signature.args[0])(context, builder, args[0])
        out = make_array(view_type)(context, builder)
        intp = context.get_value_type(types.intp)
        dims = [builder.sext(d, intp) if d.type.width < intp.width else d for d in cgutils.unpack_tuple(builder, args[2], ndim)]
        strides = [None] * ndim
        step = src.itemsize
        for k in range(ndim - 1, -1, -1):
            strides[k] = step
            step = builder.mul(step, dims[k])
        populate_array(out, data=builder.gep(src.data, [args[1]]), shape=cgutils.pack_array(builder, dims),
                       strides=cgutils.pack_array(builder, strides), itemsize=src.itemsize, meminfo=None)
        return impl_ret_untracked(context, builder, view_type, out._getvalue())

    return view_type(flat, offset, shape), codegen


@intrinsic
def _untracked(typingctx, a):
    """``a`` itself without its reference: the same array (data, shape, strides) whose views
    cost no reference counting (atomic operations, which dominated the passes' time). For the
    array parameters of a kernel, which the caller keeps alive for the call: the alias and its
    views are used inside the call and never returned."""
    if not isinstance(a, types.Array):
        return None

    def codegen(context, builder, signature, args):
        src = make_array(signature.args[0])(context, builder, args[0])
        out = make_array(signature.return_type)(context, builder)
        populate_array(out, data=src.data, shape=src.shape, strides=src.strides, itemsize=src.itemsize, meminfo=None)
        return impl_ret_untracked(context, builder, signature.return_type, out._getvalue())

    return a(a), codegen


if config.DISABLE_JIT:  # NUMBA_DISABLE_JIT=1 (debugging; the mutation runner's kernel mutants): plain NumPy
    def _view(flat, offset, shape):  # noqa: F811 - the interpreted twin of the intrinsic above
        size = 1
        for d in shape:
            size *= d
        return flat[offset : offset + size].reshape(shape)

    def _untracked(a):  # noqa: F811 - the interpreted twin of the intrinsic above
        return a


@njit(cache=True, inline="always")
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True, inline="always")
def _matvec6(M, x, out):
    for r in range(6):
        acc = 0.0
        for c in range(6):
            acc += M[r, c] * x[c]
        out[r] = acc


@njit(cache=True, inline="always")
def _motion_to_child(R, p, m, out):
    """``X m``: a motion of the parent frame in the child frame."""
    w0, w1, w2 = m[3], m[4], m[5]
    l0 = m[0] - (p[1] * w2 - p[2] * w1)
    l1 = m[1] - (p[2] * w0 - p[0] * w2)
    l2 = m[2] - (p[0] * w1 - p[1] * w0)
    for r in range(3):
        out[r] = R[0, r] * l0 + R[1, r] * l1 + R[2, r] * l2
        out[3 + r] = R[0, r] * w0 + R[1, r] * w1 + R[2, r] * w2


@njit(cache=True, inline="always")
def _force_to_parent_add(R, p, f, out):
    """``out += X^T f``: a force of the child frame added in the parent frame."""
    f0 = R[0, 0] * f[0] + R[0, 1] * f[1] + R[0, 2] * f[2]
    f1 = R[1, 0] * f[0] + R[1, 1] * f[1] + R[1, 2] * f[2]
    f2 = R[2, 0] * f[0] + R[2, 1] * f[1] + R[2, 2] * f[2]
    out[0] += f0
    out[1] += f1
    out[2] += f2
    for r in range(3):
        out[3 + r] += R[r, 0] * f[3] + R[r, 1] * f[4] + R[r, 2] * f[5]
    out[3] += p[1] * f2 - p[2] * f1
    out[4] += p[2] * f0 - p[0] * f2
    out[5] += p[0] * f1 - p[1] * f0


@njit(cache=True)
def _inertia_to_parent_add(R, p, Ia, out, X, T):
    """``out += X^T Ia X`` for a 6 x 6 (articulated) inertia of the child frame (``X``, ``T``: scratch).

    With ``X = diag(R^T, R^T) [[1, -[p]x], [0, 1]]``: first the rotation ``Z = diag(R, R) Ia
    diag(R^T, R^T)`` block by block, then the shift, ``[[1, 0], [[p]x, 1]] Z [[1, -[p]x], [0, 1]]``,
    by cross products (``[p]x M`` crosses ``p`` with each column, ``-M [p]x`` with each row).
    No block is assumed symmetric."""
    R, p, Ia, out, X, T = _untracked(R), _untracked(p), _untracked(Ia), _untracked(out), _untracked(X), _untracked(T)
    # X = Ia diag(R^T, R^T), then T = diag(R, R) X = Z
    for r in range(6):
        for b in range(0, 6, 3):
            i0, i1, i2 = Ia[r, b], Ia[r, b + 1], Ia[r, b + 2]
            for j in range(3):
                X[r, b + j] = i0 * R[j, 0] + i1 * R[j, 1] + i2 * R[j, 2]
    for b in range(0, 6, 3):
        for i in range(3):
            e0, e1, e2 = R[i, 0], R[i, 1], R[i, 2]
            for c in range(6):
                T[b + i, c] = e0 * X[b, c] + e1 * X[b + 1, c] + e2 * X[b + 2, c]
    p0, p1, p2 = p[0], p[1], p[2]
    # top left: A'; bottom left: BL = [p]x A' + C' (columns); top right: B' - A' [p]x (rows)
    for j in range(3):
        a0, a1, a2 = T[0, j], T[1, j], T[2, j]
        X[3, j] = T[3, j] + (p1 * a2 - p2 * a1)
        X[4, j] = T[4, j] + (p2 * a0 - p0 * a2)
        X[5, j] = T[5, j] + (p0 * a1 - p1 * a0)
        b0, b1, b2 = T[0, 3 + j], T[1, 3 + j], T[2, 3 + j]  # [p]x B' column j, kept in X[0:3, 3:6]
        X[0, 3 + j] = p1 * b2 - p2 * b1
        X[1, 3 + j] = p2 * b0 - p0 * b2
        X[2, 3 + j] = p0 * b1 - p1 * b0
    for i in range(3):
        a0, a1, a2 = T[i, 0], T[i, 1], T[i, 2]
        out[i, 0] += a0
        out[i, 1] += a1
        out[i, 2] += a2
        out[i, 3] += T[i, 3] + (p1 * a2 - p2 * a1)
        out[i, 4] += T[i, 4] + (p2 * a0 - p0 * a2)
        out[i, 5] += T[i, 5] + (p0 * a1 - p1 * a0)
        # bottom right: [p]x B' + D' - BL [p]x (rows of BL crossed)
        l0, l1, l2 = X[3 + i, 0], X[3 + i, 1], X[3 + i, 2]
        out[3 + i, 0] += l0
        out[3 + i, 1] += l1
        out[3 + i, 2] += l2
        out[3 + i, 3] += X[i, 3] + T[3 + i, 3] + (p1 * l2 - p2 * l1)
        out[3 + i, 4] += X[i, 4] + T[3 + i, 4] + (p2 * l0 - p0 * l2)
        out[3 + i, 5] += X[i, 5] + T[3 + i, 5] + (p0 * l1 - p1 * l0)


@njit(cache=True)
def _slot_bias(s, V, oR, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, out, work):
    """``out = v x* (I v) - I [g; 0] - F(v, R)`` for slot ``s`` (module docstring of articulated);
    ``work``: 48 floats of scratch.

    Scalar locals and one fused pass over the rows of ``I``, ``M_A`` and ``D``; the element
    transforms ``X`` of quadratic damping are motion transforms, ``[[E, F], [0, E]]``, whose
    zero block is skipped (exactly what the full product gives)."""
    # untracked aliases of the array arguments (the caller holds them): no reference counting
    V, oR, inertia, added_mass = _untracked(V), _untracked(oR), _untracked(inertia), _untracked(added_mass)
    damping, buoyancy = _untracked(damping), _untracked(buoyancy)
    quad_ptr, quad_mats, fluid, out = _untracked(quad_ptr), _untracked(quad_mats), _untracked(fluid), _untracked(out)
    work = _untracked(work)
    I = inertia[s]
    MA = added_mass[s]
    DL = damping[s]
    v0, v1, v2, w0, w1, w2 = V[0], V[1], V[2], V[3], V[4], V[5]
    # gravity on the rigid body, and the current, in body axes
    f0, f1, f2, f3, f4, f5 = fluid[0], fluid[1], fluid[2], fluid[3], fluid[4], fluid[5]
    g0 = oR[0, 0] * f0 + oR[1, 0] * f1 + oR[2, 0] * f2
    g1 = oR[0, 1] * f0 + oR[1, 1] * f1 + oR[2, 1] * f2
    g2 = oR[0, 2] * f0 + oR[1, 2] * f1 + oR[2, 2] * f2
    c0 = oR[0, 0] * f3 + oR[1, 0] * f4 + oR[2, 0] * f5
    c1 = oR[0, 1] * f3 + oR[1, 1] * f4 + oR[2, 1] * f5
    c2 = oR[0, 2] * f3 + oR[1, 2] * f4 + oR[2, 2] * f5
    r0, r1, r2 = v0 - c0, v1 - c1, v2 - c2  # nu_r = [v - v_c; w]
    k0, k1, k2 = w1 * c2 - w2 * c1, w2 * c0 - w0 * c2, w0 * c1 - w1 * c0  # w x v_c
    h = work[0:6]  # I v
    a = work[6:12]  # M_A nu_r
    for r in range(6):
        Ir, Mr, Dr = I[r], MA[r], DL[r]
        h[r] = Ir[0] * v0 + Ir[1] * v1 + Ir[2] * v2 + Ir[3] * w0 + Ir[4] * w1 + Ir[5] * w2
        a[r] = Mr[0] * r0 + Mr[1] * r1 + Mr[2] * r2 + Mr[3] * w0 + Mr[4] * w1 + Mr[5] * w2
        # - I [g; 0] + M_A [w x v_c; 0] + D nu_r
        out[r] = ((Dr[0] * r0 + Dr[1] * r1 + Dr[2] * r2 + Dr[3] * w0 + Dr[4] * w1 + Dr[5] * w2)
                  + (Mr[0] * k0 + Mr[1] * k1 + Mr[2] * k2) - (Ir[0] * g0 + Ir[1] * g1 + Ir[2] * g2))
    # v x* (I v) = [w x h_l; w x h_a + v_l x h_l] and the added-mass Coriolis force
    # C_A(nu_r) nu_r = [w x a_l; w x a_a + v_r,l x a_l], together: w x (h + a) and the two v x terms
    s0, s1, s2, s3, s4, s5 = h[0] + a[0], h[1] + a[1], h[2] + a[2], h[3] + a[3], h[4] + a[4], h[5] + a[5]
    out[0] += w1 * s2 - w2 * s1
    out[1] += w2 * s0 - w0 * s2
    out[2] += w0 * s1 - w1 * s0
    out[3] += (w1 * s5 - w2 * s4) + (v1 * h[2] - v2 * h[1]) + (r1 * a[2] - r2 * a[1])
    out[4] += (w2 * s3 - w0 * s5) + (v2 * h[0] - v0 * h[2]) + (r2 * a[0] - r0 * a[2])
    out[5] += (w0 * s4 - w1 * s3) + (v0 * h[1] - v1 * h[0]) + (r0 * a[1] - r1 * a[0])
    # quadratic and forward-speed damping, each in its element frame: nu = X nu_r,
    # g = (D_q |nu| + D_lfs nu_0) nu, out += X^T g
    nu = work[12:18]
    g = work[18:24]
    for e in range(quad_ptr[s], quad_ptr[s + 1]):
        X = quad_mats[e, 0]
        Dq = quad_mats[e, 1]
        Dl = quad_mats[e, 2]
        for r in range(3):
            Xr = X[r]
            nu[r] = Xr[0] * r0 + Xr[1] * r1 + Xr[2] * r2 + Xr[3] * w0 + Xr[4] * w1 + Xr[5] * w2
            Xa = X[3 + r]
            nu[3 + r] = Xa[3] * w0 + Xa[4] * w1 + Xa[5] * w2
        n0 = nu[0]
        for r in range(6):
            Qr, Lr = Dq[r], Dl[r]
            acc = 0.0
            for c in range(6):
                acc += (Qr[c] * abs(nu[c]) + Lr[c] * n0) * nu[c]
            g[r] = acc
        for c in range(3):
            out[c] += X[0, c] * g[0] + X[1, c] * g[1] + X[2, c] * g[2]
            out[3 + c] += (X[0, 3 + c] * g[0] + X[1, 3 + c] * g[1] + X[2, 3 + c] * g[2]
                           + X[3, 3 + c] * g[3] + X[4, 3 + c] * g[4] + X[5, 3 + c] * g[5])
    # buoyancy at the centre of buoyancy, along the world's -z (NED: up)
    fb = buoyancy[s, 0]
    d0, d1, d2 = oR[2, 0], oR[2, 1], oR[2, 2]
    b0, b1, b2 = buoyancy[s, 1], buoyancy[s, 2], buoyancy[s, 3]
    out[0] -= fb * d0
    out[1] -= fb * d1
    out[2] -= fb * d2
    out[3] -= fb * (b1 * d2 - b2 * d1)
    out[4] -= fb * (b2 * d0 - b0 * d2)
    out[5] -= fb * (b0 * d1 - b1 * d0)


@njit(cache=True, inline="always")
def _placement(kind, axis, pl, q, iq, R, p):
    """Joint i in its parent: placement times the joint's own motion at ``q``."""
    p0 = p1 = p2 = 0.0
    if kind == FREE_FLYER:
        x, y, z, w = q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]
        j00, j01, j02, j10, j11, j12, j20, j21, j22 = _quat_rotation(x, y, z, w)
        p0, p1, p2 = q[iq], q[iq + 1], q[iq + 2]
    elif kind == PRISMATIC:
        j00, j01, j02, j10, j11, j12, j20, j21, j22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        p0, p1, p2 = axis[0] * q[iq], axis[1] * q[iq], axis[2] * q[iq]
    else:
        if kind == REVOLUTE:
            c, s = math.cos(q[iq]), math.sin(q[iq])
        else:
            th = math.atan2(q[iq + 1], q[iq])
            c, s = math.cos(th), math.sin(th)
        a0, a1, a2 = axis[0], axis[1], axis[2]
        k = 1.0 - c  # Rodrigues: R = c I + s [a]x + (1 - c) a a^T
        j00, j01, j02 = c + k * a0 * a0, k * a0 * a1 - s * a2, k * a0 * a2 + s * a1
        j10, j11, j12 = k * a0 * a1 + s * a2, c + k * a1 * a1, k * a1 * a2 - s * a0
        j20, j21, j22 = k * a0 * a2 - s * a1, k * a1 * a2 + s * a0, c + k * a2 * a2
    for r in range(3):
        r0, r1, r2 = pl[3 * r], pl[3 * r + 1], pl[3 * r + 2]  # row r of the placement's rotation
        R[r, 0] = r0 * j00 + r1 * j10 + r2 * j20
        R[r, 1] = r0 * j01 + r1 * j11 + r2 * j21
        R[r, 2] = r0 * j02 + r1 * j12 + r2 * j22
        p[r] = pl[9 + r] + r0 * p0 + r1 * p1 + r2 * p2


@njit(cache=True, inline="always")
def _subspace(kind, axis, S):
    S[:] = 0.0
    if kind == PRISMATIC:
        S[0:3] = axis
    else:
        S[3:6] = axis


@njit(cache=True)
def _solve_spd6(A, b, x, L, y):
    """``x = A^-1 b`` by Cholesky for a symmetric positive definite 6 x 6 ``A``; False if it is not
    (``L`` 6 x 6 and ``y`` 6: scratch; only its lower triangle is written and read)."""
    for j in range(6):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return False
        L[j, j] = math.sqrt(d)
        for i in range(j + 1, 6):
            acc = A[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / L[j, j]
    for i in range(6):
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * y[k]
        y[i] = acc / L[i, i]
    for i in range(5, -1, -1):
        acc = y[i]
        for k in range(i + 1, 6):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]
    return True


@njit(cache=True)
def _workspace(n):
    """Every per-call array of the kernels, in five allocations (views by leading indices and
    slices, which cost nothing, where reshapes would)."""
    m = n + 1
    rot = np.empty((2, m, 3, 3))
    six6 = np.empty((m + 3, 6, 6))
    six = np.zeros((7, m, 6))  # V, C, P0, P, U, A, F
    vecs = np.empty((8, 6))
    pl = np.empty((m, 3))
    flat = np.empty(2 * m + 51)
    return (rot[0], rot[1], pl, six6[:m], six, flat[0:m], flat[m : 2 * m], flat[2 * m : 2 * m + 48], six6[m:], vecs,
            flat[2 * m + 48 : 2 * m + 51])


@njit(cache=True)
def _pass1(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, q, v, Rl, pl, oR, V, C, P0,
           work, S, m, t):
    """Joint placements ``Rl, pl``, world rotations ``oR``, twists ``V``, velocity-product
    accelerations ``C`` and the bias forces ``P0`` of the isolated bodies (``_slot_bias``);
    ``work``: scratch; ``S``, ``m``, ``t``: unused, kept for the callers (element-wise loops, no
    temporary arrays)."""
    # untracked aliases of the array arguments (the caller holds them): no reference counting
    topo, axes, place, inertia = _untracked(topo), _untracked(axes), _untracked(place), _untracked(inertia)
    added_mass, damping = _untracked(added_mass), _untracked(damping)
    buoyancy, quad_ptr, quad_mats, fluid = _untracked(buoyancy), _untracked(quad_ptr), _untracked(quad_mats), _untracked(fluid)
    q, v = _untracked(q), _untracked(v)
    Rl, pl, oR, V, C, P0 = _untracked(Rl), _untracked(pl), _untracked(oR), _untracked(V), _untracked(C), _untracked(P0)
    work = _untracked(work)
    n = topo.shape[0] - 1
    for i in range(1, n + 1):
        par, kind, iq, iv = topo[i, 0], topo[i, 1], topo[i, 2], topo[i, 3]
        R = Rl[i]
        _placement(kind, axes[i], place[i], q, iq, R, pl[i])
        oRi = oR[i]
        if par == 0:
            for r in range(3):
                for c in range(3):
                    oRi[r, c] = R[r, c]
        else:
            oRp = oR[par]
            for r in range(3):
                a0, a1, a2 = oRp[r, 0], oRp[r, 1], oRp[r, 2]
                for c in range(3):
                    oRi[r, c] = a0 * R[0, c] + a1 * R[1, c] + a2 * R[2, c]
        Vi, Ci = V[i], C[i]
        if kind == FREE_FLYER:
            for r in range(6):
                Vi[r] = v[iv + r]
                Ci[r] = 0.0
        else:
            _motion_to_child(R, pl[i], V[par], Vi)
            qd = v[iv]
            ax0, ax1, ax2 = axes[i, 0] * qd, axes[i, 1] * qd, axes[i, 2] * qd  # m = S qd
            if kind == PRISMATIC:
                Vi[0] += ax0
                Vi[1] += ax1
                Vi[2] += ax2
                # c = v x (S qd) = [w x m_l; 0]
                Ci[0] = Vi[4] * ax2 - Vi[5] * ax1
                Ci[1] = Vi[5] * ax0 - Vi[3] * ax2
                Ci[2] = Vi[3] * ax1 - Vi[4] * ax0
                Ci[3] = 0.0
                Ci[4] = 0.0
                Ci[5] = 0.0
            else:
                Vi[3] += ax0
                Vi[4] += ax1
                Vi[5] += ax2
                # c = v x (S qd) = [v_l x m_a; w x m_a]
                Ci[0] = Vi[1] * ax2 - Vi[2] * ax1
                Ci[1] = Vi[2] * ax0 - Vi[0] * ax2
                Ci[2] = Vi[0] * ax1 - Vi[1] * ax0
                Ci[3] = Vi[4] * ax2 - Vi[5] * ax1
                Ci[4] = Vi[5] * ax0 - Vi[3] * ax2
                Ci[5] = Vi[3] * ax1 - Vi[4] * ax0
        _slot_bias(i, Vi, oRi, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, P0[i], work)


@njit(cache=True)
def _pass2(topo, axes, inertia, added_mass, tau, Rl, pl, C, P0, IA, P, U, D, u, S, Ia, pa, X6, T6):
    """Pass 2 of the ABA: articulated inertias ``IA`` and bias forces ``P``, leaves to root (the
    root's stay in ``IA[1]``, ``P[1]``); False when a joint moves no inertia (``D_i <= 0``).
    ``U_i = IA_i S_i`` reads the three columns of the joint's axis (``S_i``'s other entries are zero)."""
    # untracked aliases of the array arguments (the caller holds them): no reference counting
    topo, axes, inertia, added_mass = _untracked(topo), _untracked(axes), _untracked(inertia), _untracked(added_mass)
    tau, Rl = _untracked(tau), _untracked(Rl)
    pl, C, P0, IA, P, U = _untracked(pl), _untracked(C), _untracked(P0), _untracked(IA), _untracked(P), _untracked(U)
    D, u, Ia, pa, X6, T6 = _untracked(D), _untracked(u), _untracked(Ia), _untracked(pa), _untracked(X6), _untracked(T6)
    n = topo.shape[0] - 1
    for i in range(1, n + 1):
        IAi, Ii, Mi = IA[i], inertia[i], added_mass[i]
        for r in range(6):
            P[i, r] = P0[i, r]
            for c in range(6):
                IAi[r, c] = Ii[r, c] + Mi[r, c]
    for i in range(n, 1, -1):
        par, kind, iv = topo[i, 0], topo[i, 1], topo[i, 3]
        IAi, Ui, Pi, Ci = IA[i], U[i], P[i], C[i]
        ax0, ax1, ax2 = axes[i, 0], axes[i, 1], axes[i, 2]
        o = 0 if kind == PRISMATIC else 3  # S = [axis; 0] or [0; axis]
        for r in range(6):
            Ui[r] = IAi[r, o] * ax0 + IAi[r, o + 1] * ax1 + IAi[r, o + 2] * ax2
        Di = ax0 * Ui[o] + ax1 * Ui[o + 1] + ax2 * Ui[o + 2]
        if not Di > 0.0:
            return False
        D[i] = Di
        ui = tau[iv] - (ax0 * Pi[o] + ax1 * Pi[o + 1] + ax2 * Pi[o + 2])
        u[i] = ui
        for r in range(6):
            Ur = Ui[r]
            acc = 0.0
            for c in range(6):
                e = IAi[r, c] - Ur * Ui[c] / Di
                Ia[r, c] = e
                acc += e * Ci[c]
            pa[r] = acc + (Pi[r] + Ur * ui / Di)
        _inertia_to_parent_add(Rl[i], pl[i], Ia, IA[par], X6, T6)
        _force_to_parent_add(Rl[i], pl[i], pa, P[par])
    return True


@njit(cache=True)
def _pass3(topo, axes, Rl, pl, A, C, U, u, D, S, qdd):
    """Pass 3 of the ABA: the joint accelerations ``qdd`` and body accelerations ``A``, root to
    leaves, from the root's ``A[1]`` (already solved) and passes 1-2's ``C``, ``U``, ``u``, ``D``
    (``S``: unused scratch, kept for the callers)."""
    # untracked aliases of the array arguments (the caller holds them): no reference counting
    topo, axes, Rl, pl, A, C = _untracked(topo), _untracked(axes), _untracked(Rl), _untracked(pl), _untracked(A), _untracked(C)
    U, u, D, qdd = _untracked(U), _untracked(u), _untracked(D), _untracked(qdd)
    n = topo.shape[0] - 1
    for i in range(2, n + 1):
        par, kind, iv = topo[i, 0], topo[i, 1], topo[i, 3]
        Ai, Ci, Ui = A[i], C[i], U[i]
        _motion_to_child(Rl[i], pl[i], A[par], Ai)
        acc = 0.0
        for r in range(6):
            Ai[r] += Ci[r]
            acc += Ui[r] * Ai[r]
        qi = (u[i] - acc) / D[i]
        qdd[iv] = qi
        o = 0 if kind == PRISMATIC else 3  # S = [axis; 0] or [0; axis]
        Ai[o] += axes[i, 0] * qi
        Ai[o + 1] += axes[i, 1] * qi
        Ai[o + 2] += axes[i, 2] * qi


@njit(cache=True, inline="always")
def _forward(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, q, v, tau, qdd, ws):
    """Accelerations of :func:`predict` in mode 0 (its passes 1-3, the same arithmetic) without
    the junction wrenches; ``ws``: a :func:`_workspace` of the model. False when not physical."""
    Rl, oR, pl, IA, six, D, u, work, mats, vecs, t = ws
    V, C, P0, P, U, A = six[0], six[1], six[2], six[3], six[4], six[5]
    X6, T6, Ia = mats[0], mats[1], mats[2]
    S, m, pa = vecs[0], vecs[1], vecs[2]
    _pass1(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, q, v, Rl, pl, oR, V, C, P0,
           work, S, m, t)
    if not _pass2(topo, axes, inertia, added_mass, tau, Rl, pl, C, P0, IA, P, U, D, u, S, Ia, pa, X6, T6):
        return False
    iv1 = topo[1, 3]
    for r in range(6):
        m[r] = tau[iv1 + r] - P[1, r]
    if not _solve_spd6(IA[1], m, A[1], X6, pa):
        return False
    for r in range(6):
        qdd[iv1 + r] = A[1, r]
    _pass3(topo, axes, Rl, pl, A, C, U, u, D, S, qdd)
    return True


def pack_plant(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid):
    """The model arrays of the kernels in two flat arrays, ``(ints, floats)``, with room for one
    evaluation's scratch at the end of ``floats`` (a :func:`_workspace`): what
    :func:`plant_accelerations` reads. Two arguments for numba's dispatcher to type instead of
    ten, and no allocation per call; ``floats`` is written by every call, so one copy per thread."""
    n = topo.shape[0] - 1
    m = n + 1
    ns, mq = inertia.shape[0], quad_mats.shape[0]
    ints = np.concatenate([np.array([n, ns, mq]), topo.ravel(), quad_ptr]).astype(np.int64)
    floats = np.concatenate([inertia.ravel(), added_mass.ravel(), damping.ravel(), quad_mats.ravel(), axes.ravel(),
                             place.ravel(), buoyancy.ravel(), fluid.ravel(), np.zeros(101 * m + 207)])
    return ints, floats


@njit(cache=True)
def plant_accelerations(ints, floats, q, v, tau, qdd):
    """The plant's forward dynamics, ``qdd`` in place, from :func:`pack_plant`'s arrays: 0; 1 when
    an articulated inertia is not positive definite; 2 when ``q``, ``v``, ``tau`` or ``qdd`` has
    a wrong size (checked here, where it costs nothing, before any is read)."""
    n, ns, mq = ints[0], ints[1], ints[2]
    m = n + 1
    topo = _view(ints, 3, (m, 4))
    quad_ptr = _view(ints, 3 + 4 * m, (ns + 1,))
    kind = topo[n, 1]  # the last joint has the last configuration and velocity entries (Pinocchio's order)
    nq = topo[n, 2] + (7 if kind == FREE_FLYER else 2 if kind == REVOLUTE_UNBOUNDED else 1)
    nv = topo[n, 3] + (6 if kind == FREE_FLYER else 1)
    if q.shape[0] != nq or v.shape[0] != nv or tau.shape[0] != nv or qdd.shape[0] != nv:
        return 2
    # inertia, added mass, damping, quadratic damping; axes, placements, buoyancy, fluid; scratch
    o6 = 36 * ns
    inertia, added_mass, damping = _view(floats, 0, (ns, 6, 6)), _view(floats, o6, (ns, 6, 6)), _view(floats, 2 * o6, (ns, 6, 6))
    o = 3 * o6
    quad_mats = _view(floats, o, (mq, 3, 6, 6))
    o += 108 * mq
    axes = _view(floats, o, (m, 3))
    o += 3 * m
    place = _view(floats, o, (m, 12))
    o += 12 * m
    buoyancy = _view(floats, o, (ns, 4))
    o += 4 * ns
    fluid = _view(floats, o, (6,))
    o += 6
    ws = (_view(floats, o, (m, 3, 3)), _view(floats, o + 9 * m, (m, 3, 3)), _view(floats, o + 18 * m, (m, 3)),
          _view(floats, o + 21 * m, (m, 6, 6)), _view(floats, o + 57 * m, (7, m, 6)), _view(floats, o + 99 * m, (m,)),
          _view(floats, o + 100 * m, (m,)), _view(floats, o + 101 * m, (48,)), _view(floats, o + 101 * m + 48, (3, 6, 6)),
          _view(floats, o + 101 * m + 156, (8, 6)), _view(floats, o + 101 * m + 204, (3,)))
    if not _forward(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, q, v, tau, qdd, ws):
        return 1
    return 0


@njit(cache=True)
def predict(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, arm_roots, arm_mount,
            n_arms, fluid, q, v, tau, a_root, mode, qdd, W, W_B):
    """Accelerations ``qdd``, junction wrenches ``W`` (each about its mount) and their sum about
    the body origin ``W_B``, of one state (in place). The vehicle's acceleration: ``mode`` 0,
    from ``tau`` (forward dynamics); 1, ``a_root`` (hybrid); 2, that of the vehicle body alone
    (the last slot) under ``tau[:6]``. Returns False when an articulated inertia is not positive
    definite (a non-physical model)."""
    n = topo.shape[0] - 1
    Rl, oR, pl, IA, six, D, u, work, mats, vecs, t = _workspace(n)
    V, C, P0, P, U, A, F = six[0], six[1], six[2], six[3], six[4], six[5], six[6]
    X6, T6, Ia = mats[0], mats[1], mats[2]
    S, m, pa, on_arm = vecs[0], vecs[1], vecs[2], vecs[3]
    D[:] = 1.0
    # pass 1: kinematics and the bias forces of the isolated bodies
    _pass1(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, q, v, Rl, pl, oR, V, C, P0,
           work, S, m, t)
    # pass 2: articulated inertias and bias forces, leaves to root
    if not _pass2(topo, axes, inertia, added_mass, tau, Rl, pl, C, P0, IA, P, U, D, u, S, Ia, pa, X6, T6):
        return False
    # the vehicle: solved (forward dynamics) or given (hybrid)
    if mode == 0:
        for r in range(6):
            m[r] = tau[topo[1, 3] + r] - P[1, r]
        if not _solve_spd6(IA[1], m, A[1], X6, pa):
            return False
    elif mode == 1:
        A[1] = a_root
    else:
        vs = inertia.shape[0] - 1
        _slot_bias(vs, V[1], oR[1], inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, m, work)
        for r in range(6):
            m[r] = tau[topo[1, 3] + r] - m[r]
            for c in range(6):
                Ia[r, c] = inertia[vs, r, c] + added_mass[vs, r, c]
        if not _solve_spd6(Ia, m, A[1], X6, pa):
            return False
    iv1 = topo[1, 3]
    qdd[iv1 : iv1 + 6] = A[1]
    # pass 3: accelerations, root to leaves
    _pass3(topo, axes, Rl, pl, A, C, U, u, D, S, qdd)
    # Newton-Euler backward pass: the force each joint transmits, then each arm's at its mount
    for i in range(1, n + 1):
        for r in range(6):
            acc = P0[i, r]
            for c in range(6):
                acc += (inertia[i, r, c] + added_mass[i, r, c]) * A[i, c]
            F[i, r] = acc
    for i in range(n, 1, -1):
        _force_to_parent_add(Rl[i], pl[i], F[i], F[topo[i, 0]])
    for k in range(n_arms):
        s = n + 1 + k
        for r in range(6):
            acc = 0.0
            for c in range(6):
                acc += (inertia[s, r, c] + added_mass[s, r, c]) * A[1, c]
            on_arm[r] = acc
        _slot_bias(s, V[1], oR[1], inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, m, work)
        for r in range(6):
            on_arm[r] += m[r]
        for j in range(arm_roots.shape[1]):
            root = arm_roots[k, j]
            if root < 0:
                break
            _force_to_parent_add(Rl[root], pl[root], F[root], on_arm)
        f = -on_arm[0:3]
        _cross(arm_mount[k], f, t)
        for r in range(3):
            W[k, r] = f[r]
            W[k, 3 + r] = -on_arm[3 + r] - t[r]
    # their sum about the body origin: [f; m + p x f] = -on_arm summed
    W_B[:] = 0.0
    for k in range(n_arms):
        _cross(arm_mount[k], W[k, 0:3], t)
        for r in range(3):
            W_B[r] += W[k, r]
            W_B[3 + r] += W[k, 3 + r] + t[r]
    return True


@njit(cache=True)
def predict_batch(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, arm_roots, arm_mount,
                  n_arms, fluid, Q, V, T, QDD, W):
    """:func:`predict` for each row; returns the index of the first non-physical state, or -1."""
    a_root = np.zeros(6)
    W_B = np.empty(6)
    for k in range(Q.shape[0]):
        ok = predict(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, arm_roots, arm_mount,
                     n_arms, fluid, Q[k], V[k], T[k], a_root, 0, QDD[k], W[k], W_B)
        if not ok:
            return k
    return -1


# ------------------------------------------------------------------------------ the plant's fluid share
@njit(cache=True)
def mass_and_bias(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, q, v, M, b):
    """``M += sum J_i^T (I_i + M_A,i) J_i`` (composite-rigid-body recursion) and ``b +=`` the
    generalized bias force (Newton-Euler at ``qdd = 0``) of the bodies with inertias
    ``I_i + M_A,i`` and the slot bias forces. With every ``I_i = 0`` that is the fluid's share
    of the plant's ``M_total`` and ``b``: its rigid-body share is Pinocchio's."""
    n = topo.shape[0] - 1
    Rl, oR, pl, Ic, six, _, _, work, mats, vecs, t = _workspace(n)
    V, C, F, A = six[0], six[1], six[2], six[3]
    X6, T6 = mats[0], mats[1]
    S, Sj, f, g, m = vecs[0], vecs[1], vecs[2], vecs[3], vecs[4]
    _pass1(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, q, v, Rl, pl, oR, V, C, F,
           work, S, m, t)
    for i in range(1, n + 1):
        if i > 1:
            _motion_to_child(Rl[i], pl[i], A[topo[i, 0]], A[i])
            for r in range(6):
                A[i, r] += C[i, r]
        for r in range(6):
            acc = 0.0
            for c in range(6):
                Ic[i, r, c] = inertia[i, r, c] + added_mass[i, r, c]
                acc += Ic[i, r, c] * A[i, c]
            F[i, r] += acc
    for i in range(n, 1, -1):
        par = topo[i, 0]
        _force_to_parent_add(Rl[i], pl[i], F[i], F[par])
        _inertia_to_parent_add(Rl[i], pl[i], Ic[i], Ic[par], X6, T6)
    iv1 = topo[1, 3]
    for r in range(6):
        b[iv1 + r] += F[1, r]
        for c in range(6):
            M[iv1 + r, iv1 + c] += Ic[1, r, c]
    for i in range(2, n + 1):
        kind, iv = topo[i, 1], topo[i, 3]
        _subspace(kind, axes[i], S)
        acc = 0.0
        for r in range(6):
            acc += S[r] * F[i, r]
        b[iv] += acc
        _matvec6(Ic[i], S, f)
        acc = 0.0
        for r in range(6):
            acc += S[r] * f[r]
        M[iv, iv] += acc
        j = i
        while topo[j, 0] != 1:
            g[:] = 0.0
            _force_to_parent_add(Rl[j], pl[j], f, g)
            f[:] = g
            j = topo[j, 0]
            _subspace(topo[j, 1], axes[j], Sj)
            acc = 0.0
            for r in range(6):
                acc += Sj[r] * f[r]
            jv = topo[j, 3]
            M[jv, iv] += acc
            M[iv, jv] += acc
        g[:] = 0.0
        _force_to_parent_add(Rl[j], pl[j], f, g)
        for r in range(6):
            M[iv1 + r, iv] += g[r]
            M[iv, iv1 + r] += g[r]


@njit(cache=True)
def body_forces(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, arm_roots, arm_mount,
                n_arms, fluid, q, v, qdd, F, F_fixed):
    """Minus the Newton-Euler force of each slot at the accelerations ``qdd``:
    ``F[i] = -((I_i + M_A,i) a_i + P_i)`` for joint i and ``F_fixed[k]`` for arm k's welded links.
    With every ``I_i = 0`` that is the hydrodynamic force on each body, added mass included."""
    n = topo.shape[0] - 1
    Rl, oR, pl, _, six, _, _, work, _, vecs, t = _workspace(n)
    V, C, P, A = six[0], six[1], six[2], six[3]
    S, m = vecs[0], vecs[1]
    _pass1(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, q, v, Rl, pl, oR, V, C, P,
           work, S, m, t)
    iv1 = topo[1, 3]
    A[1] = qdd[iv1 : iv1 + 6]
    for i in range(2, n + 1):
        _motion_to_child(Rl[i], pl[i], A[topo[i, 0]], A[i])
        _subspace(topo[i, 1], axes[i], S)
        for r in range(6):
            A[i, r] += C[i, r] + S[r] * qdd[topo[i, 3]]
    F[0] = 0.0
    for i in range(1, n + 1):
        for r in range(6):
            acc = P[i, r]
            for c in range(6):
                acc += (inertia[i, r, c] + added_mass[i, r, c]) * A[i, c]
            F[i, r] = -acc
    for k in range(n_arms):
        s = n + 1 + k
        _slot_bias(s, V[1], oR[1], inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, m, work)
        for r in range(6):
            acc = m[r]
            for c in range(6):
                acc += (inertia[s, r, c] + added_mass[s, r, c]) * A[1, c]
            F_fixed[k, r] = -acc

