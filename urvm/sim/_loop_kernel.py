"""Compiled kernels of the closed loop (numba; read :mod:`urvm.sim.compiled` first).

One step of :func:`urvm.sim.simulator.simulate` in compiled code, with the same arithmetic in
the same order:

* RKMK4 on the configuration manifold: the free flyer's ``q0 ⊕ δ`` is Pinocchio's
  ``integrate`` of SE(3) (``quaternion::exp6``, the quaternion product, the sign kept on
  ``q0``'s side and ``firstOrderNormalize``, as ``special-euclidean.hxx``), the stages' tangent
  ``δ' = dexp⁻¹_δ(v)`` solves ``Jexp6(δ) δ' = v`` (Pinocchio's ``Jexp6``, ``explog.hxx``), the
  joints are a vector part (revolute and prismatic joints: ``q = q0 + δ``);
* the plant's right-hand side: the articulated-body algorithm with added mass of
  :mod:`urvm.dynamics._aba_kernel` (passes 1-3 of its ``predict``, forward dynamics), on the
  plant's own constants (equal to the plant's Pinocchio path to 1e-13);
* the actuator: a body wrench with a lag per axis (clipped), or thrusters (allocation by the
  pseudo-inverse, direction-preserving saturation, a lag each);
* the controllers: the sliding-mode step (:func:`urvm.control._smc_kernel.smc_step`), the
  discrete H-infinity state space, their sum (the combined scheme, the outer loop at a
  multiple of the inner period), and the coupling feedforward (``predict`` in its feedforward
  mode on the controller's model).

Status codes of :func:`run_block`: 0 ran to the end of the block; 1 a commanded wrench was not
finite; 2 the state left the physical bounds (the caller raises the simulator's error from the
returned state); 3 a mass matrix was not positive definite.

:func:`run_block` releases the interpreter lock (``nogil``): a batch
(:func:`urvm.sim.compiled.simulate_batch`) runs its runs on a pool of threads, one
``run_block`` each, side by side on the cores. (A ``parallel=True`` batch kernel, ``prange``
over the runs, was measured against it and removed: docs/benchmarks.md section 4.)
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from urvm.control._smc_kernel import _wrap, smc_step
from urvm.spatial import quat_rotation_entries
from urvm.dynamics._aba_kernel import (
    _forward,
    _workspace,
    predict,
)

# Taylor-expansion threshold of Pinocchio's exp/Jexp (TaylorSeriesExpansion<double>::precision<3>())
_TS_PREC = float(np.finfo(float).eps) ** 0.25
_EPS = float(np.finfo(float).eps)

# controller kinds
NONE, SMC, HINF, COMBINED = 0, 1, 2, 3
# actuator kinds
WRENCH, THRUSTERS = 0, 1
# status codes
OK, BAD_COMMAND, DIVERGED, NOT_PHYSICAL = 0, 1, 2, 3

MAX_LINEAR_SPEED = 50.0  # m/s, as urvm.sim.simulator
MAX_ANGULAR_SPEED = 200.0  # rad/s
MAX_DISTANCE = 1.0e4  # m


# ------------------------------------------------------------------------------ the manifold
@njit(cache=True)
def integrate(q0, d, out):
    """``out = q0 ⊕ d``: Pinocchio's SE(3) ``integrate`` for the free flyer (q[0:7], d[0:6]) and
    ``q0 + d`` for the joints (one configuration value per velocity)."""
    vx, vy, vz, wx, wy, wz = d[0], d[1], d[2], d[3], d[4], d[5]
    # quaternion::exp6: translation, then exp3 of the angular part
    t2 = wx * wx + wy * wy + wz * wz + _EPS * _EPS
    t = math.sqrt(t2)
    st, ct = math.sin(t), math.cos(t)
    inv_t2 = 1.0 / t2
    if t < _TS_PREC:
        a_wxv = 0.5 - t2 / 24.0
        a_w2 = 1.0 / 6.0 - t2 / 120.0
    else:
        a_wxv = (1.0 - ct) * inv_t2
        a_w2 = (t - st) * inv_t2 / t
    cx, cy, cz = wy * vz - wz * vy, wz * vx - wx * vz, wx * vy - wy * vx  # w x v
    ccx, ccy, ccz = wy * cz - wz * cy, wz * cx - wx * cz, wx * cy - wy * cx  # w x (w x v)
    px = vx + a_wxv * cx + a_w2 * ccx
    py = vy + a_wxv * cy + a_w2 * ccy
    pz = vz + a_wxv * cz + a_w2 * ccz
    n2 = wx * wx + wy * wy + wz * wz  # exp3 (its own t with eps^2, its test on the squared norm)
    tn = math.sqrt(n2 + _EPS * _EPS)
    if n2 > _TS_PREC:
        sh = math.sin(0.5 * tn)  # Eigen's AngleAxis(t, w / t): sin(t/2) (w / t), cos(t/2)
        ex, ey, ez, ew = sh * (wx / tn), sh * (wy / tn), sh * (wz / tn), math.cos(0.5 * tn)
    else:
        t22 = n2 / 4.0
        f = 0.5 * (1.0 - t22 / 6.0 + t22 * t22 / 120.0)
        ex, ey, ez, ew = f * wx, f * wy, f * wz, 1.0 - t22 / 2.0 + t22 * t22 / 24.0
    x, y, z, w = q0[3], q0[4], q0[5], q0[6]
    # quat * p (Eigen's _transformVector: uv = 2 vec x p; p + w uv + vec x uv)
    ux, uy, uz = y * pz - z * py, z * px - x * pz, x * py - y * px
    ux, uy, uz = ux + ux, uy + uy, uz + uz
    out[0] = px + w * ux + (y * uz - z * uy) + q0[0]
    out[1] = py + w * uy + (z * ux - x * uz) + q0[1]
    out[2] = pz + w * uz + (x * uy - y * ux) + q0[2]
    # quat * exp (Eigen's quaternion product), sign on q0's side, first-order normalisation
    rw = w * ew - x * ex - y * ey - z * ez
    rx = w * ex + x * ew + y * ez - z * ey
    ry = w * ey + y * ew + z * ex - x * ez
    rz = w * ez + z * ew + x * ey - y * ex
    if rx * x + ry * y + rz * z + rw * w < 0.0:
        rx, ry, rz, rw = -rx, -ry, -rz, -rw
    alpha = (3.0 - (rx * rx + ry * ry + rz * rz + rw * rw)) / 2.0
    out[3], out[4], out[5], out[6] = rx * alpha, ry * alpha, rz * alpha, rw * alpha
    for i in range(7, q0.shape[0]):
        out[i] = q0[i] + d[i - 1]


@njit(cache=True)
def jexp6(d, J):
    """Pinocchio's ``Jexp6`` of the motion ``d[0:6]`` = [v; w] (the free flyer's ``dIntegrate``
    with respect to the increment) into the 6 x 6 ``J``."""
    w0, w1, w2 = d[3], d[4], d[5]
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    t = math.sqrt(t2)
    if t < _TS_PREC:
        a = 1.0 - t2 / 6.0
        b = -0.5 - t2 / 24.0
        c = 1.0 / 6.0 - t2 / 120.0
        beta = 1.0 / 12.0 + t2 / 720.0
        bdot = 1.0 / 360.0
    else:
        st, ct = math.sin(t), math.cos(t)
        tinv = 1.0 / t
        t2inv = tinv * tinv
        a = st * tinv
        b = -(1.0 - ct) * t2inv
        c = t2inv * (1.0 - a)
        inv_2_2ct = 1.0 / (2.0 * (1.0 - ct))
        beta = t2inv - st * tinv * inv_2_2ct
        bdot = -2.0 * t2inv * t2inv + (1.0 + st * tinv) * t2inv * inv_2_2ct
    w = (w0, w1, w2)
    J[:, :] = 0.0
    # Jexp3 in the two diagonal blocks
    for r in range(3):
        for k in range(3):
            J[3 + r, 3 + k] = c * w[r] * w[k]
        J[3 + r, 3 + r] += a
    J[3, 4] += -b * w2
    J[4, 3] += b * w2
    J[3, 5] += b * w1
    J[5, 3] += -b * w1
    J[4, 5] += -b * w0
    J[5, 4] += b * w0
    for r in range(3):
        for k in range(3):
            J[r, k] = J[3 + r, 3 + k]
    # p = Jexp3^T v; the top right block -Jexp3 Jb
    p0 = J[0, 0] * d[0] + J[1, 0] * d[1] + J[2, 0] * d[2]
    p1 = J[0, 1] * d[0] + J[1, 1] * d[1] + J[2, 1] * d[2]
    p2 = J[0, 2] * d[0] + J[1, 2] * d[1] + J[2, 2] * d[2]
    p = (p0, p1, p2)
    wTp = w0 * p0 + w1 * p1 + w2 * p2
    k1 = bdot * wTp
    k2 = t2 * bdot + 2.0 * beta
    Jb = np.empty((3, 3))
    for r in range(3):
        for k in range(3):
            Jb[r, k] = k1 * w[r] * w[k] - k2 * p[r] * w[k] + beta * w[r] * p[k]
        Jb[r, r] += wTp * beta
    # alphaSkew(0.5, p)
    Jb[0, 1] += -0.5 * p2
    Jb[1, 0] += 0.5 * p2
    Jb[0, 2] += 0.5 * p1
    Jb[2, 0] += -0.5 * p1
    Jb[1, 2] += -0.5 * p0
    Jb[2, 1] += 0.5 * p0
    for r in range(3):
        for k in range(3):
            J[r, 3 + k] = -(J[r, 0] * Jb[0, k] + J[r, 1] * Jb[1, k] + J[r, 2] * Jb[2, k])


@njit(cache=True)
def _solve6(A, b, x):
    """``x = A^-1 b`` for a 6 x 6 ``A`` by Gaussian elimination with partial pivoting (LAPACK's
    ``dgesv`` strategy); ``A`` is overwritten, ``b`` is not."""
    y = np.empty(6)
    for i in range(6):
        y[i] = b[i]
    for k in range(6):
        piv = k
        big = abs(A[k, k])
        for i in range(k + 1, 6):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                piv = i
        if piv != k:
            for c in range(6):
                A[k, c], A[piv, c] = A[piv, c], A[k, c]
            y[k], y[piv] = y[piv], y[k]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, 6):
            f = A[i, k] * inv
            A[i, k] = f
            for c in range(k + 1, 6):
                A[i, c] -= f * A[k, c]
            y[i] -= f * y[k]
    for i in range(5, -1, -1):
        acc = y[i]
        for c in range(i + 1, 6):
            acc -= A[i, c] * x[c]
        x[i] = acc / A[i, i]


@njit(cache=True)
def tangent(d, v, out, J):
    """``δ'`` from the velocity ``v`` at ``q0 ⊕ d``: ``Jexp6(d) δ'[:6] = v[:6]``, the joints as they are."""
    jexp6(d, J)
    _solve6(J, v, out)
    for i in range(6, v.shape[0]):
        out[i] = v[i]


# ------------------------------------------------------------------------------ the plant
@njit(cache=True)
def aba_forward(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, arm_roots, arm_mount,
                n_arms, fluid, q, v, tau, qdd, ws):
    """Accelerations of ``predict(..., mode=0)`` (its passes 1-3, the same arithmetic) without the
    junction wrenches; ``ws``: a ``_workspace`` of the model. False when not physical. The
    plant's own forward dynamics (:func:`urvm.dynamics._aba_kernel._forward`) on the loop's
    argument list."""
    return _forward(topo, axes, place, inertia, added_mass, damping, buoyancy, quad_ptr, quad_mats, fluid, q, v, tau, qdd,
                    ws)


@njit(cache=True)
def _tether(t, q, tether, gust, out):
    """The scenario's tether wrench (:class:`urvm.sim.run.TetherDisturbance`, the same arithmetic)
    into ``out`` (6). ``tether`` = [attach_B (3), tension_N (3), stiffness, anchor_N (3), h]."""
    h = tether[10]
    x = max(t, 0.0) / h
    i = min(int(x), gust.shape[0] - 2)
    f = x - i
    F = np.empty(3)
    for r in range(3):
        F[r] = tether[3 + r] + ((1 - f) * gust[i, r] + f * gust[i + 1, r])
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = _quat(q[3], q[4], q[5], q[6])
    k = tether[6]
    if k:
        a0, a1, a2 = tether[0], tether[1], tether[2]
        d0 = q[0] + (r00 * a0 + r01 * a1 + r02 * a2) - tether[7]
        d1 = q[1] + (r10 * a0 + r11 * a1 + r12 * a2) - tether[8]
        F[0] = F[0] - k * d0
        F[1] = F[1] - k * d1
        F[2] = F[2] - k * 0.0
    f0 = r00 * F[0] + r10 * F[1] + r20 * F[2]
    f1 = r01 * F[0] + r11 * F[1] + r21 * F[2]
    f2 = r02 * F[0] + r12 * F[1] + r22 * F[2]
    a0, a1, a2 = tether[0], tether[1], tether[2]
    out[0], out[1], out[2] = f0, f1, f2
    out[3] = a1 * f2 - a2 * f1
    out[4] = a2 * f0 - a0 * f2
    out[5] = a0 * f1 - a1 * f0


_quat = njit(cache=True, inline="always")(quat_rotation_entries)  # R_NB of (x, y, z, w), urvm.spatial


@njit(cache=True)
def _pilot(t, pilot, nj, out):
    """The pilot's joint torques at ``t``: rows ``[start, stop (inf: none), torque (nj)]`` summed
    over the active segments, as :meth:`urvm.sim.scenario.Scenario.joint_torque`."""
    for j in range(nj):
        out[j] = 0.0
    for s in range(pilot.shape[0]):
        start, stop = pilot[s, 0], pilot[s, 1]
        if t >= start - 1e-12 and (stop == math.inf or t < stop - 1e-12):
            for j in range(nj):
                out[j] += pilot[s, 2 + j]


@njit(cache=True)
def accel(plant, q, v, x, t, act_kind, B, pilot, use_tether, tether, gust, tau, qdd, ws):
    """The simulator's ``accel``: actuator wrench (+ tether) and the pilot's torques into ``tau``,
    then the plant's forward dynamics into ``qdd``. False when not physical."""
    nv = v.shape[0]
    if act_kind == WRENCH:
        for r in range(6):
            tau[r] = x[r]
    else:
        for r in range(6):
            acc = 0.0
            for c in range(x.shape[0]):
                acc += B[r, c] * x[c]
            tau[r] = acc
    if use_tether:
        dist = np.empty(6)
        _tether(t, q, tether, gust, dist)
        for r in range(6):
            tau[r] += dist[r]
    _pilot(t, pilot, nv - 6, tau[6:])
    return aba_forward(*plant, q, v, tau, qdd, ws)


@njit(cache=True, inline="always")
def _act_deriv(act_kind, x, cmd, rate, out):
    if act_kind == WRENCH:
        for i in range(x.shape[0]):
            out[i] = (cmd[i] - x[i]) * rate[i]  # WrenchActuator: times 1/T
    else:
        for i in range(x.shape[0]):
            out[i] = (cmd[i] - x[i]) / rate[i]  # ThrusterArray: divided by T


@njit(cache=True)
def act_command(act_kind, w, limit, B_pinv, f_min, f_max, out):
    """The actuator's channel commands for the commanded wrench ``w``: clipped per axis
    (WrenchActuator) or :func:`urvm.actuators.thrusters.allocate` (ThrusterArray)."""
    if act_kind == WRENCH:
        for i in range(6):
            out[i] = min(max(w[i], -limit[i]), limit[i])
        return
    n = out.shape[0]
    s = 1.0
    for i in range(n):
        acc = 0.0
        for c in range(6):
            acc += B_pinv[i, c] * w[c]
        out[i] = acc
        if acc > f_max[i]:
            r = f_max[i] / acc
        elif acc < f_min[i]:
            r = f_min[i] / acc
        else:
            r = 1.0
        if r < s or r != r:
            s = r
    s = max(s, 0.0)
    for i in range(n):
        out[i] = out[i] * s


# ------------------------------------------------------------------------------ controllers
@njit(cache=True)
def _hinf_step(eta, ABCD, eta_d, tau_0, xe, out):
    """``tau_0 + C x + D e`` and ``x+ = A x + B e`` (HinfController.step), ``xe = [x; e]`` in place."""
    n = xe.shape[0] - 6
    for i in range(6):
        e = eta_d[i] - eta[i]
        xe[n + i] = _wrap(e) if i >= 3 else e
    m = ABCD.shape[0]
    res = np.empty(m)
    for r in range(m):
        acc = 0.0
        for c in range(m):
            acc += ABCD[r, c] * xe[c]
        res[r] = acc
    for r in range(n):
        xe[r] = res[r]
    for i in range(6):
        out[i] = tau_0[i] + res[n + i]


@njit(cache=True, inline="always")
def _euler(q, eta):
    """``eta = [p, ZYX angles of q[3:7]]`` (urvm.spatial.euler_zyx)."""
    x, y, z, w = q[3], q[4], q[5], q[6]
    eta[0], eta[1], eta[2] = q[0], q[1], q[2]
    eta[3] = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    eta[4] = math.asin(min(1.0, max(-1.0, 2 * (w * y - z * x))))
    eta[5] = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


@njit(cache=True)
def station_frame(t, q, station, qs):
    """:class:`urvm.sim.run.StationTracking`'s measurement: ``q`` in the frame of the station held
    at ``t`` (rows ``[t_from, eta_ref (6)]``, the first from -inf; the last row whose time has come
    holds). False (and ``qs`` untouched) when the station is the origin (the measurement as it is)."""
    r = 0
    for i in range(station.shape[0]):
        if t >= station[i, 0] - 1e-12:
            r = i
    ref = station[r, 1:7]
    nonzero = False
    for i in range(6):
        if ref[i] != 0.0:
            nonzero = True
    if not nonzero:
        return False
    for i in range(q.shape[0]):
        qs[i] = q[i]
    psi = ref[5]
    c, s = math.cos(psi), math.sin(psi)
    d0, d1, d2 = q[0] - ref[0], q[1] - ref[1], q[2] - ref[2]
    qs[0] = c * d0 + s * d1 + 0.0 * d2
    qs[1] = -s * d0 + c * d1 + 0.0 * d2
    qs[2] = 0.0 * d0 + 0.0 * d1 + 1.0 * d2
    ax, ay, az, aw = 0.0, 0.0, -math.sin(psi / 2), math.cos(psi / 2)
    bx, by, bz, bw = q[3], q[4], q[5], q[6]
    qs[3] = aw * bx + ax * bw + ay * bz - az * by
    qs[4] = aw * by - ax * bz + ay * bw + az * bx
    qs[5] = aw * bz + ax * by - ay * bx + az * bw
    qs[6] = aw * bw - ax * bx - ay * by - az * bz
    return True


@njit(cache=True)
def control(kind, t, q, v, tau_joint, smc, hinf_ABCD, hinf_eta_d, hinf_tau_0, xe, outer_every, k_ctrl, u_outer,
            use_ff, model, use_station, station, out):
    """One step of the controller; ``u_outer`` (6) holds the combined scheme's outer output; with
    ``use_station``, the controller sees the state in the station's frame (StationTracking)."""
    if use_station:
        qs = np.empty(q.shape[0])
        if station_frame(t, q, station, qs):
            q = qs
    eta = np.empty(6)
    _euler(q, eta)
    nu = v[0:6]
    if kind == NONE:
        for i in range(6):
            out[i] = 0.0
    elif kind == SMC:
        s = np.empty(6)
        smc_step(q, eta, nu, tau_joint, *smc, out, s)
    elif kind == HINF:
        _hinf_step(eta, hinf_ABCD, hinf_eta_d, hinf_tau_0, xe, out)
    else:
        s = np.empty(6)
        u_in = np.empty(6)
        smc_step(q, eta, nu, tau_joint, *smc, u_in, s)
        if k_ctrl % outer_every == 0:
            _hinf_step(eta, hinf_ABCD, hinf_eta_d, hinf_tau_0, xe, u_outer)
        for i in range(6):
            out[i] = u_in[i] + u_outer[i]
    if use_ff:
        nv = v.shape[0]
        tau = np.empty(nv)
        for i in range(6):
            tau[i] = out[i]
        for i in range(6, nv):
            tau[i] = tau_joint[i - 6]
        qdd = np.empty(nv)
        W = np.empty((max(model[11], 1), 6))
        W_B = np.empty(6)
        if not predict(*model, q, v, tau, np.zeros(6), 2, qdd, W, W_B):
            return False
        for i in range(6):
            out[i] = out[i] - W_B[i]
    return True


# ------------------------------------------------------------------------------ the loop
@njit(cache=True)
def _check(q, v):
    """The simulator's ``_check_state``: True when the state is finite and inside the bounds."""
    vv = 0.0
    for i in range(v.shape[0]):
        vv += v[i] * v[i]
    pp = q[0] * q[0] + q[1] * q[1] + q[2] * q[2]
    qq = 0.0
    for i in range(q.shape[0]):
        qq += q[i] * q[i]
    if vv < (MAX_LINEAR_SPEED / 2) ** 2 and pp < (MAX_DISTANCE / 2) ** 2 and math.isfinite(qq):
        return True
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
    for i in range(v.shape[0]):
        if not math.isfinite(v[i]):
            return False
    if math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) > MAX_LINEAR_SPEED:
        return False
    if math.sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]) > MAX_ANGULAR_SPEED:
        return False
    for i in range(6, v.shape[0]):
        if abs(v[i]) > MAX_ANGULAR_SPEED:
            return False
    return math.sqrt(pp) <= MAX_DISTANCE


@njit(cache=True, nogil=True)
def run_block(k0, k1, n_steps, dt, ctrl_every, rec_every, i_rec,
              plant, act_kind, B, rate, limit, B_pinv, f_min, f_max, pilot, use_tether, tether, gust,
              kind, smc, hinf_ABCD, hinf_eta_d, hinf_tau_0, outer_every, use_ff, model, use_station, station, open_wrench,
              q, v, x, cmd, wcmd, a1, ist, xe, u_outer,
              R_t, R_q, R_v, R_tau, R_wcmd, R_wbody, R_x, R_W):
    """Steps ``k0 .. k1 - 1`` of the simulator's loop (control, record, integrate, check) on the
    state ``q, v, x`` (in place), with the held command ``cmd`` and wrench ``wcmd``, the start
    acceleration ``a1`` when ``ist[0]`` is 1, the controller's step counter ``ist[1]``, the
    H-infinity state ``xe`` and the combined scheme's held outer output. Records rows from
    ``i_rec``. Returns ``(status, k, i_rec)``: the step reached and the next record row."""
    nq, nv, na = q.shape[0], v.shape[0], x.shape[0]
    nj = nv - 6
    hh, h6 = 0.5 * dt, dt / 6.0
    h = dt
    ws = _workspace(plant[0].shape[0] - 1)
    tau = np.empty(nv)
    tj = np.empty(nj)
    w = np.empty(6)
    J = np.empty((6, 6))
    q2, q3, q4 = np.empty(nq), np.empty(nq), np.empty(nq)
    v2, v3, v4 = np.empty(nv), np.empty(nv), np.empty(nv)
    x2, x3, x4 = np.empty(na), np.empty(na), np.empty(na)
    xd1, xd2, xd3, xd4 = np.empty(na), np.empty(na), np.empty(na), np.empty(na)
    a2, a3, a4 = np.empty(nv), np.empty(nv), np.empty(nv)
    d, K2, K3, K4, dsum = np.empty(nv), np.empty(nv), np.empty(nv), np.empty(nv), np.empty(nv)
    W = np.empty((max(plant[11], 1), 6))
    W_B = np.empty(6)
    for k in range(k0, k1):
        t = k * dt
        _pilot(t, pilot, nj, tj)
        if k % ctrl_every == 0:
            if kind < 0:
                for i in range(6):
                    w[i] = open_wrench[i]
            else:
                ok = control(kind, t, q, v, tj, smc, hinf_ABCD, hinf_eta_d, hinf_tau_0, xe, outer_every, ist[1], u_outer,
                             use_ff, model, use_station, station, w)
                ist[1] += 1
                if not ok:
                    return NOT_PHYSICAL, k, i_rec
            for i in range(6):
                if not math.isfinite(w[i]):
                    for c in range(6):
                        wcmd[c] = w[c]
                    return BAD_COMMAND, k, i_rec
                wcmd[i] = w[i]
            act_command(act_kind, w, limit, B_pinv, f_min, f_max, cmd)
        if k % rec_every == 0:
            # the start acceleration and the junction wrenches of the plant (predict: the same passes)
            if act_kind == WRENCH:
                for r in range(6):
                    tau[r] = x[r]
            else:
                for r in range(6):
                    acc = 0.0
                    for c in range(na):
                        acc += B[r, c] * x[c]
                    tau[r] = acc
            for r in range(6):
                R_wbody[i_rec, r] = tau[r]
            if use_tether:
                dist = np.empty(6)
                _tether(t, q, tether, gust, dist)
                for r in range(6):
                    tau[r] += dist[r]
            for j in range(nj):
                tau[6 + j] = tj[j]
            if not predict(*plant, q, v, tau, np.zeros(6), 0, a1, W, W_B):
                return NOT_PHYSICAL, k, i_rec
            ist[0] = 1
            R_t[i_rec] = t
            R_q[i_rec] = q
            R_v[i_rec] = v
            R_tau[i_rec] = tj
            R_wcmd[i_rec] = wcmd
            R_x[i_rec] = x
            for a in range(R_W.shape[1]):
                R_W[i_rec, a] = W[a]
            i_rec += 1
        if k == n_steps:
            return OK, k + 1, i_rec
        # RKMK4 (urvm.sim.simulator._Integrator.step, the same operations in the same order)
        if ist[0] == 0:
            if not accel(plant, q, v, x, t, act_kind, B, pilot, use_tether, tether, gust, tau, a1, ws):
                return NOT_PHYSICAL, k, i_rec
        _act_deriv(act_kind, x, cmd, rate, xd1)
        for i in range(nv):
            d[i] = hh * v[i]
        integrate(q, d, q2)
        for i in range(nv):
            v2[i] = v[i] + hh * a1[i]
        for i in range(na):
            x2[i] = x[i] + hh * xd1[i]
        if not accel(plant, q2, v2, x2, t + hh, act_kind, B, pilot, use_tether, tether, gust, tau, a2, ws):
            return NOT_PHYSICAL, k, i_rec
        _act_deriv(act_kind, x2, cmd, rate, xd2)
        tangent(d, v2, K2, J)
        for i in range(nv):
            d[i] = hh * K2[i]
        integrate(q, d, q3)
        for i in range(nv):
            v3[i] = v[i] + hh * a2[i]
        for i in range(na):
            x3[i] = x[i] + hh * xd2[i]
        if not accel(plant, q3, v3, x3, t + hh, act_kind, B, pilot, use_tether, tether, gust, tau, a3, ws):
            return NOT_PHYSICAL, k, i_rec
        _act_deriv(act_kind, x3, cmd, rate, xd3)
        tangent(d, v3, K3, J)
        for i in range(nv):
            d[i] = h * K3[i]
        integrate(q, d, q4)
        for i in range(nv):
            v4[i] = v[i] + h * a3[i]
        for i in range(na):
            x4[i] = x[i] + h * xd3[i]
        if not accel(plant, q4, v4, x4, t + h, act_kind, B, pilot, use_tether, tether, gust, tau, a4, ws):
            return NOT_PHYSICAL, k, i_rec
        _act_deriv(act_kind, x4, cmd, rate, xd4)
        tangent(d, v4, K4, J)
        for i in range(nv):
            dsum[i] = h6 * (v[i] + K4[i] + 2.0 * (K2[i] + K3[i]))
        integrate(q, dsum, q2)
        for i in range(nq):
            q[i] = q2[i]
        for i in range(nv):
            v[i] = v[i] + h6 * (a1[i] + a4[i] + 2.0 * (a2[i] + a3[i]))
        for i in range(na):
            x[i] = x[i] + h6 * (xd1[i] + xd4[i] + 2.0 * (xd2[i] + xd3[i]))
        ist[0] = 0
        if not _check(q, v):
            return DIVERGED, k + 1, i_rec
    return OK, k1, i_rec


@njit(cache=True)
def aba_batch(plant, Q, V, T, QDD):
    """:func:`aba_forward` for each row (one workspace): the plant's right-hand side per state
    without Python in between (benchmarks/bench_loop.py). Returns the first non-physical row, or -1."""
    ws = _workspace(plant[0].shape[0] - 1)
    for k in range(Q.shape[0]):
        if not aba_forward(*plant, Q[k], V[k], T[k], QDD[k], ws):
            return k
    return -1
