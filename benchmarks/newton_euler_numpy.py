"""An independent, pure-NumPy Newton-Euler of the vehicle + arm tree in water, for the benchmarks.

It reads a :class:`urvm.System` as *data* only — the Pinocchio model's joint placements, joint
axes, link inertias and gravity, and the hydrodynamic elements' arrays — and implements every
recursion itself, vectorized over a batch of ``N`` states: stacked ``(N, ...)`` arrays, the
constant per-element maps as block-diagonal matrices (one matrix product for all elements and
states), and one Python loop over the joints:

* :meth:`NewtonEulerNumpy.junction_wrenches` — recursive Newton-Euler (Featherstone 2008,
  Table 5.1, with the body-frame spatial algebra of ch. 2) from ``(q, v, qdd)``: the wrench
  each arm exerts on the vehicle, body frame ``B``, about the mount point;
* :meth:`NewtonEulerNumpy.forward_dynamics` — the articulated-body algorithm (Featherstone
  2008, Table 7.1) with each body's added mass in its articulated inertia;
* :meth:`NewtonEulerNumpy.predict` — both: the coupling predicted from the state and the
  commanded generalized forces.

The hydrodynamics are those of docs/physics.md, written per hydrodynamic element (per URDF
link) in the element's own frame, without urvm's per-body block matrix:

    F_e = -M_A (a_e - nudot_c,e) - nu_r,e x* (M_A nu_r,e) - D_lin nu_r,e
          - D_quad (|nu_r,e| o nu_r,e) - u_r,e D_lfs nu_r,e                    (Fossen 2011, Eq. 6.43, 6.59-6.61)

plus the buoyancy ``rho V g`` upward at the centre of buoyancy, and ``x*`` the spatial force
cross product (``nu x* h = [w x h_lin; v x h_lin + w x h_ang]``, which is Fossen's
``C_A(nu) nu``). Conventions: 6-vectors linear first, joint frames LOCAL, the world NED with
gravity along +z (docs/conventions.md). ``tests/test_newton_euler_numpy.py`` checks it against
urvm to 1e-9.
"""

from __future__ import annotations

import numpy as np

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


# ------------------------------------------------------------------------------ spatial algebra
def _cross3(a, b):
    """Row-wise cross product of (..., 3) arrays."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _skew(a):
    """``S(a)`` with ``S(a) b = a x b``, for (..., 3) arrays."""
    S = np.zeros(a.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -a[..., 2], a[..., 1]
    S[..., 1, 0], S[..., 1, 2] = a[..., 2], -a[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -a[..., 1], a[..., 0]
    return S


def _motion_cross(v, m):
    """``v x m`` for twists (..., 6), linear first: ``[w x m_lin + v_lin x m_ang; w x m_ang]``."""
    w, u = v[..., 3:], v[..., :3]
    return np.concatenate([_cross3(w, m[..., :3]) + _cross3(u, m[..., 3:]), _cross3(w, m[..., 3:])], axis=-1)


def _force_cross(v, f):
    """``v x* f`` for a twist and a wrench (..., 6), linear first: ``[w x f_lin; w x f_ang + v_lin x f_lin]``."""
    w, u = v[..., 3:], v[..., :3]
    fl = f[..., :3]
    return np.concatenate([_cross3(w, fl), _cross3(w, f[..., 3:]) + _cross3(u, fl)], axis=-1)


def _motion_cross_matrix(s):
    """``crm(s)`` (6, 6) with ``crm(s) m = s x m`` for twists, linear first."""
    out = np.zeros((6, 6))
    out[:3, :3] = out[3:, 3:] = _skew(s[3:])
    out[:3, 3:] = _skew(s[:3])
    return out


def _to_child(R, p, m):
    """A parent-frame twist (N, 6) in the child frame whose pose in the parent is ``(R, p)``:
    ``w_c = R^T w_p``, ``v_c = R^T (v_p - p x w_p)``."""
    rows = np.empty((len(m), 2, 3))
    rows[:, 0] = m[:, :3] - _cross3(p, m[:, 3:])
    rows[:, 1] = m[:, 3:]
    return (rows @ R).reshape(-1, 6)  # row vectors: x^T R = (R^T x)^T


def _to_parent(R, p, f):
    """A child-frame wrench (N, 6) in the parent frame: ``f_p = R f_c``, ``n_p = R n_c + p x f_p``."""
    out = (f.reshape(-1, 2, 3) @ np.swapaxes(R, 1, 2)).reshape(-1, 6)
    out[:, 3:] += _cross3(p, out[:, :3])
    return out


def _spatial_inertia(mass, com, I_com):
    """6x6 spatial inertia about a frame's origin from mass, centre of mass and inertia about it
    (Featherstone 2008, Eq. 2.63, reordered linear first)."""
    C = _skew(np.asarray(com, dtype=float))
    out = np.zeros((6, 6))
    out[:3, :3] = mass * np.eye(3)
    out[:3, 3:] = -mass * C
    out[3:, :3] = mass * C
    out[3:, 3:] = np.asarray(I_com, dtype=float) - mass * C @ C
    return out


def _motion_transform(R, p):
    """``X`` (..., 6, 6) mapping a parent-frame twist to the child frame whose pose in the parent is ``(R, p)``:
    ``w_c = R^T w_p``, ``v_c = R^T (v_p - p x w_p)``. Wrenches go back with ``X^T``."""
    Rt = np.swapaxes(R, -1, -2)
    X = np.zeros(R.shape[:-2] + (6, 6))
    X[..., :3, :3] = Rt
    X[..., 3:, 3:] = Rt
    X[..., :3, 3:] = -Rt @ _skew(p)
    return X


def _block_diag(blocks):
    """Block-diagonal matrix of a stack of (k, r, c) blocks."""
    k, r, c = blocks.shape
    out = np.zeros((k * r, k * c))
    for i in range(k):
        out[i * r : (i + 1) * r, i * c : (i + 1) * c] = blocks[i]
    return out


def _quat_to_R(quat):
    """Rotation matrices (N, 3, 3) of unit quaternions (N, 4) stored (x, y, z, w)."""
    x, y, z, w = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    R = np.empty((len(quat), 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - z * w)
    R[:, 0, 2] = 2 * (x * z + y * w)
    R[:, 1, 0] = 2 * (x * y + z * w)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - x * w)
    R[:, 2, 0] = 2 * (x * z - y * w)
    R[:, 2, 1] = 2 * (y * z + x * w)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def _axis_rotation(axis, c, s):
    """Rotations (N, 3, 3) by the angle with cosine ``c`` and sine ``s`` about a unit ``axis`` (Rodrigues)."""
    K = _skew(np.asarray(axis, dtype=float))
    return np.eye(3) + s[:, None, None] * K + (1.0 - c)[:, None, None] * (K @ K)


# ------------------------------------------------------------------------------ the tree as data
def _joint_kind(joint):
    """``(kind, axis, nq)`` of an arm joint: kind ``"R"`` (revolute) or ``"P"`` (prismatic)."""
    name = joint.shortname().replace("JointModel", "")
    if name in ("RX", "RY", "RZ", "PX", "PY", "PZ"):
        return name[0], np.array(_AXES[name[1]]), 1
    if name in ("RUBX", "RUBY", "RUBZ"):
        return "R", np.array(_AXES[name[3]]), 2
    if name == "RevoluteUnaligned":
        return "R", np.array(joint.extract().axis, dtype=float), 1
    if name == "RevoluteUnboundedUnaligned":
        return "R", np.array(joint.extract().axis, dtype=float), 2
    if name == "PrismaticUnaligned":
        return "P", np.array(joint.extract().axis, dtype=float), 1
    raise NotImplementedError(f"joint type {name} is not supported by the NumPy Newton-Euler")


class NewtonEulerNumpy:
    """The tree of a :class:`urvm.System` as constant arrays, and its recursions in NumPy.

    Parameters
    ----------
    system : urvm.System
        Read as data (model placements, inertias, gravity, hydrodynamic elements, options);
        never called.

    Examples
    --------
    >>> import numpy as np, urvm
    >>> system = urvm.load_system("paper")
    >>> ne = NewtonEulerNumpy(system)
    >>> q, v = system.neutral(), np.zeros(system.nv)
    >>> w = ne.junction_wrenches(q, v, np.zeros(system.nv))   # at rest: arm weight - buoyancy
    >>> w.shape
    (1, 6)
    """

    def __init__(self, system):
        model, opts = system.model, system.options
        self.nq, self.nv = model.nq, model.nv
        if model.joints[1].shortname() != "JointModelFreeFlyer" or model.parents[1] != 0:
            raise NotImplementedError("the NumPy Newton-Euler needs a free-flyer root as joint 1")
        nb = model.njoints - 1  # bodies, index b = joint id - 1; b = 0 is the vehicle
        self.nb = nb
        self.parent = np.array([model.parents[j] - 1 for j in range(1, model.njoints)])
        self.kind, self.axis, self.iq, self.iv, self.S, self.CS = [None], [None], [None], [None], [None], [None]
        self.R_pl, self.p_pl = [np.eye(3)], [np.zeros(3)]
        for j in range(2, model.njoints):
            kind, axis, nq = _joint_kind(model.joints[j])
            if model.nvs[j] != 1 or model.nqs[j] != nq:
                raise NotImplementedError(f"joint {model.names[j]}: only one-degree-of-freedom arm joints")
            self.kind.append((kind, nq))
            self.axis.append(axis)
            self.iq.append(model.idx_qs[j])
            self.iv.append(model.idx_vs[j])
            self.S.append(np.concatenate([axis, np.zeros(3)]) if kind == "P" else np.concatenate([np.zeros(3), axis]))
            self.CS.append(-_motion_cross_matrix(self.S[-1]).T)  # V @ CS = V x S
            placement = model.jointPlacements[j]
            self.R_pl.append(np.array(placement.rotation))
            self.p_pl.append(np.array(placement.translation))
        if not model.jointPlacements[1].isIdentity():
            raise NotImplementedError("the free flyer must be placed at the world origin")
        self.I6 = np.array([_spatial_inertia(model.inertias[j].mass, model.inertias[j].lever, model.inertias[j].inertia)
                            for j in range(1, model.njoints)])
        self.g_N = np.array(model.gravity.linear)  # m/s^2, world frame (NED: +z down)

        # Hydrodynamic elements, each in its own frame (docs/conventions.md); options applied here.
        am = float(opts.added_mass) * opts.added_mass_scale
        dmp = float(opts.damping) * opts.damping_scale
        byc = float(opts.buoyancy)
        elements = [e for e in system.system_model.elements if opts.arm_hydrodynamics or e.owner == "vehicle"]
        self.v_c = np.asarray(opts.current_N, dtype=float)
        E = self.E = len(elements)
        self.e_body = np.array([e.joint - 1 for e in elements], dtype=int)
        X_e = np.array([e.X_ej for e in elements]).reshape(-1, 6, 6)
        MA_e = am * np.array([0.5 * (e.added_mass + e.added_mass.T) for e in elements]).reshape(-1, 6, 6)
        DL_e = dmp * np.array([e.linear_damping for e in elements]).reshape(-1, 6, 6)
        DQ_e = dmp * np.array([e.quadratic_damping for e in elements]).reshape(-1, 6, 6)
        DF_e = dmp * np.array([e.linear_damping_forward_speed for e in elements]).reshape(-1, 6, 6)
        # N, buoyancy at standard gravity (as in urvm, it stays when the model's gravity is switched off)
        rhoV_g = byc * np.array([e.buoyancy_mass for e in elements]).reshape(-1) * 9.80665
        cob_e = np.array([e.cob_j for e in elements]).reshape(-1, 3)  # m, joint frame
        # The per-element constant maps as block-diagonal matrices acting on all elements' stacked
        # 6-vectors at once (one matrix product per map for the whole batch).
        self.BX = _block_diag(X_e)  # joint-frame twist -> element-frame twist; forces back with f @ BX
        self.BMA, self.BDL = _block_diag(MA_e), _block_diag(DL_e)
        self.BDQ = _block_diag(DQ_e) if np.any(DQ_e) else None
        self.BDF = _block_diag(DF_e) if np.any(DF_e) else None
        # buoyancy -rho V g down at the centre of buoyancy: the joint-frame wrench [f; cob x f] from `down`
        self.Bbuoy = _block_diag(np.array([-w * np.vstack([np.eye(3), _skew(c)]) for w, c in zip(rhoV_g, cob_e)]).reshape(-1, 6, 3))
        self.has_buoyancy = bool(np.any(rhoV_g))
        # element -> body sums, and each body's added mass in its joint frame (X^T M_A X)
        inc = np.zeros((nb, E))
        inc[self.e_body, np.arange(E)] = 1.0
        self.Inc6 = np.kron(inc, np.eye(6))  # (6 nb, 6 E)
        MAj_e = np.einsum("eki,ekl,elj->eij", X_e, MA_e, X_e)
        self.MA_body = np.einsum("be,eij->bij", inc, MAj_e)
        self.BI6 = _block_diag(self.I6)
        self.BItot = _block_diag(self.I6 + self.MA_body)

        # Arms: root bodies, welded (fixed) links, mount points.
        self.arms = []
        for arm in system.arms:
            frame = model.frames[arm.mount_frame_id]
            if frame.parentJoint != 1:
                raise NotImplementedError(f"arm {arm.name}: the mount must be fixed to the vehicle")
            I = arm.fixed_inertia
            fixed = [k for k, e in enumerate(elements) if e.owner == arm.name and e.joint == 1]
            sel = np.zeros((6, 6 * E))
            for k in fixed:
                sel[:, 6 * k : 6 * k + 6] = np.eye(6)
            self.arms.append({
                "roots": [j - 1 for j in arm.root_joints],
                "I_fixed": _spatial_inertia(I.mass, I.lever, I.inertia),
                "select_fixed": sel if fixed else None,  # sums the arm's welded elements
                "MA_fixed": MAj_e[fixed].sum(axis=0) if fixed else np.zeros((6, 6)),
            })
        self.p_mount = np.array([model.frames[a.mount_frame_id].placement.translation for a in system.arms]).reshape(-1, 3)
        self.root_arm = {b: i for i, a in enumerate(self.arms) for b in a["roots"]}

    # ------------------------------------------------------------------ pieces
    @staticmethod
    def _batch(x, size):
        x = np.asarray(x, dtype=float)
        single = x.ndim == 1
        x = x.reshape(-1, size)
        return x, single

    def _kinematics(self, q, v, qdd=None):
        """World rotations ``R_Nb`` (N, nb, 3, 3); each joint's pose in its parent, ``(R_l, p_l)``
        per body; twists ``V`` (N, nb, 6); and accelerations ``A`` (with ``qdd``) or the
        velocity-product accelerations ``C = V x (S qd)`` (without), all in the LOCAL frames."""
        N, nb = len(q), self.nb
        R = np.empty((N, nb, 3, 3))
        V = np.empty((N, nb, 6))
        A = np.empty((N, nb, 6))
        R[:, 0] = _quat_to_R(q[:, 3:7])
        V[:, 0] = v[:, :6]
        A[:, 0] = 0.0 if qdd is None else qdd[:, :6]
        Rl, pl = [None] * nb, [None] * nb
        for b in range(1, nb):
            p = self.parent[b]
            (kind, nq), axis, iq, iv, S = self.kind[b], self.axis[b], self.iq[b], self.iv[b], self.S[b]
            if kind == "R":
                if nq == 1:
                    c, s = np.cos(q[:, iq]), np.sin(q[:, iq])
                else:
                    c, s = q[:, iq], q[:, iq + 1]
                Rl[b] = self.R_pl[b] @ _axis_rotation(axis, c, s)
                pl[b] = self.p_pl[b]
            else:
                Rl[b] = np.broadcast_to(self.R_pl[b], (N, 3, 3))
                pl[b] = self.p_pl[b] + q[:, iq, None] * (self.R_pl[b] @ axis)
            R[:, b] = R[:, p] @ Rl[b]
            qd = v[:, iv, None]
            V[:, b] = _to_child(Rl[b], pl[b], V[:, p]) + qd * S
            c_b = qd * (V[:, b] @ self.CS[b])  # V x (S qd)
            if qdd is None:
                A[:, b] = c_b
            else:
                A[:, b] = _to_child(Rl[b], pl[b], A[:, p]) + qdd[:, iv, None] * S + c_b
        return R, (Rl, pl), V, A

    def _hydro_elements(self, R, V):
        """Force on each element at zero acceleration, in its joint frame, flat (N, 6E):
        buoyancy, damping, the added-mass Coriolis force and the current's ``M_A nudot_c``.
        The full force on a body is this minus its ``X^T M_A X`` times the body's acceleration."""
        N, E = len(R), self.E
        if E == 0:
            return np.zeros((N, 0))
        nu = V[:, self.e_body]  # (N, E, 6), joint frames
        acc = None
        if np.any(self.v_c):
            vc = self.v_c @ R[:, self.e_body]  # R^T v_c: the current in the joint frame
            nu = nu - np.concatenate([vc, np.zeros_like(vc)], axis=-1)
            # nudot_c = [d/dt (R^T v_c); 0] = [-w x R^T v_c; 0], and the added mass acts on a - nudot_c
            acc = np.concatenate([_cross3(V[:, self.e_body, 3:], vc), np.zeros_like(vc)], axis=-1).reshape(N, 6 * E)
        nu_e = nu.reshape(N, 6 * E) @ self.BX.T  # relative twists in the element frames
        h = nu_e @ self.BMA.T
        F_e = -_force_cross(nu_e.reshape(N, E, 6), h.reshape(N, E, 6)).reshape(N, 6 * E) - nu_e @ self.BDL.T
        if acc is not None:
            F_e -= (acc @ self.BX.T) @ self.BMA.T
        if self.BDQ is not None:
            F_e -= (np.abs(nu_e) * nu_e) @ self.BDQ.T
        if self.BDF is not None:
            F_e -= np.repeat(nu_e[:, 0::6], 6, axis=1) * (nu_e @ self.BDF.T)
        F = F_e @ self.BX  # X^T F_e: back to the joint frames
        if self.has_buoyancy:
            F += R[:, self.e_body, 2, :].reshape(N, 3 * E) @ self.Bbuoy.T  # row 2 of R_Nb: world z (down) in the joint frame
        return F

    def _gravity(self, R):
        """Gravity as a LOCAL spatial acceleration of each body, ``[R^T g; 0]`` (N, nb, 6)."""
        G = np.zeros(R.shape[:2] + (6,))
        G[..., :3] = self.g_N @ R
        return G

    def _junction_from_forces(self, f, joints, V0, A0, G0, F0_e):
        """Backward pass: subtree forces ``f`` (N, nb, 6) to each arm's wrench on the vehicle at its mount."""
        N = len(f)
        f = f.copy()
        out = np.zeros((N, len(self.arms), 6))
        for b in range(self.nb - 1, 0, -1):
            fb = _to_parent(joints[0][b], joints[1][b], f[:, b])
            p = self.parent[b]
            if p == 0:
                out[:, self.root_arm[b]] += fb
            else:
                f[:, p] += fb
        for i, arm in enumerate(self.arms):
            I = arm["I_fixed"]
            out[:, i] += (A0 - G0) @ I.T + _force_cross(V0, V0 @ I.T)
            if arm["select_fixed"] is not None:
                out[:, i] -= F0_e @ arm["select_fixed"].T - A0 @ arm["MA_fixed"].T
        out = -out  # the arm on the vehicle
        out[..., 3:] -= _cross3(self.p_mount[None], out[..., :3])
        return out

    # ------------------------------------------------------------------ algorithms
    def junction_wrenches(self, q, v, qdd):
        """Wrench of each arm on the vehicle (body frame ``B``, about the mount point), RNEA.

        Parameters
        ----------
        q, v, qdd : (nq,), (nv,), (nv,) arrays, or (N, nq), (N, nv), (N, nv) batches

        Returns
        -------
        (n_arms, 6) or (N, n_arms, 6) array, ``[force N, moment N m]``.
        """
        q, single = self._batch(q, self.nq)
        v, _ = self._batch(v, self.nv)
        qdd, _ = self._batch(qdd, self.nv)
        R, joints, V, A = self._kinematics(q, v, qdd)
        N, nb = len(q), self.nb
        G = self._gravity(R)
        F0_e = self._hydro_elements(R, V)
        Vf, Af = V.reshape(N, 6 * nb), A.reshape(N, 6 * nb)
        # f = I (a - g) + v x* I v - F_hydro, with F_hydro = F0 - X^T M_A X a
        f = (Af @ self.BItot.T - G.reshape(N, 6 * nb) @ self.BI6.T - F0_e @ self.Inc6.T).reshape(N, nb, 6)
        f += _force_cross(V, (Vf @ self.BI6.T).reshape(N, nb, 6))
        out = self._junction_from_forces(f, joints, V[:, 0], A[:, 0], G[:, 0], F0_e)
        return out[0] if single else out

    def _aba(self, q, v, tau):
        R, joints, V, C = self._kinematics(q, v)
        (Rl, pl), N, nb = joints, len(q), self.nb
        G = self._gravity(R)
        F0_e = self._hydro_elements(R, V)
        Vf = V.reshape(N, 6 * nb)
        # bias force of each body: f = (I + M_A) a + p0
        p0 = (_force_cross(V, (Vf @ self.BI6.T).reshape(N, nb, 6)).reshape(N, 6 * nb)
              - G.reshape(N, 6 * nb) @ self.BI6.T - F0_e @ self.Inc6.T).reshape(N, nb, 6)
        IA = np.broadcast_to(self.I6 + self.MA_body, (N, nb, 6, 6)).copy()
        pA = p0.copy()
        U, D, u = [None] * nb, [None] * nb, [None] * nb
        for b in range(nb - 1, 0, -1):
            S = self.S[b]
            U[b] = IA[:, b] @ S
            D[b] = U[b] @ S
            u[b] = tau[:, self.iv[b]] - pA[:, b] @ S
            Ia = IA[:, b] - U[b][:, :, None] * (U[b] / D[b][:, None])[:, None, :]
            pa = pA[:, b] + (Ia @ C[:, b, :, None])[..., 0] + U[b] * (u[b] / D[b])[:, None]
            p, Xb = self.parent[b], _motion_transform(Rl[b], pl[b])
            IA[:, p] += np.swapaxes(Xb, 1, 2) @ Ia @ Xb
            pA[:, p] += _to_parent(Rl[b], pl[b], pa)
        A = np.empty((N, nb, 6))
        qdd = np.empty((N, self.nv))
        A[:, 0] = np.linalg.solve(IA[:, 0], (tau[:, :6] - pA[:, 0])[:, :, None])[:, :, 0]
        qdd[:, :6] = A[:, 0]
        for b in range(1, nb):
            a = _to_child(Rl[b], pl[b], A[:, self.parent[b]]) + C[:, b]
            qb = (u[b] - np.einsum("ni,ni->n", U[b], a)) / D[b]
            A[:, b] = a + qb[:, None] * self.S[b]
            qdd[:, self.iv[b]] = qb
        return qdd, (joints, V, A, G, F0_e, p0)

    def forward_dynamics(self, q, v, tau):
        """Accelerations ``qdd`` (ABA with added mass), for one state or a batch.

        ``tau`` is ``[body wrench on the vehicle (B, about its origin), joint torques]``.
        """
        q, single = self._batch(q, self.nq)
        v, _ = self._batch(v, self.nv)
        tau, _ = self._batch(tau, self.nv)
        qdd, _ = self._aba(q, v, tau)
        return qdd[0] if single else qdd

    def predict(self, q, v, tau):
        """The coupling predicted from state and inputs: ``(junction wrenches, qdd)``.

        One ABA pass for ``qdd`` and one backward Newton-Euler pass over the arms' subtrees,
        sharing the kinematics and the hydrodynamic forces.
        """
        q, single = self._batch(q, self.nq)
        v, _ = self._batch(v, self.nv)
        tau, _ = self._batch(tau, self.nv)
        qdd, (joints, V, A, G, F0_e, p0) = self._aba(q, v, tau)
        N = len(q)
        f = (A.reshape(N, -1) @ self.BItot.T).reshape(A.shape) + p0
        w = self._junction_from_forces(f, joints, V[:, 0], A[:, 0], G[:, 0], F0_e)
        return (w[0], qdd[0]) if single else (w, qdd)
