"""The plant: exact equations of motion of the vehicle-manipulator tree in water.

    M_total(q) qdd = tau - b(q, v)

with ``M_total = M_rigid + sum_j J_j^T M_A,j J_j`` (added mass in the mass matrix, never as a
force of a previous step's acceleration) and

    b = nle_rigid(q, v)  (Coriolis, centripetal, gravity: Pinocchio's RNEA)
        + sum_j J_j^T [ M_A,j (Jdot_j v - nudot_c,j) + C_A(nu_r,j) nu_r,j + D(nu_r,j) nu_r,j - f_buoyancy,j ]

where ``J_j`` is the LOCAL Jacobian of body ``j`` and ``nu_r = nu - nu_c`` its velocity relative to a
uniform current (Fossen 2011, Eq. 10.1 extended body by body). Added mass and linear damping
are summed per Pinocchio body once, at build time, since both transform covariantly with
constant frame changes; quadratic damping and forward-speed damping are applied in each
link's own element frame because ``|nu|`` does not.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from scipy.linalg.lapack import dposv

from urvm.errors import ModelError, SimulationError
from urvm.hydro.formulas import cross, skew
from urvm.model.build import GRAVITY, VEHICLE_JOINT, ArmInfo, SystemModel

LOCAL = pin.ReferenceFrame.LOCAL


@dataclass(frozen=True)
class HydroOptions:
    """Which physical effects the plant includes, and the fluid's state."""

    added_mass: bool = True
    damping: bool = True
    buoyancy: bool = True
    gravity: bool = True
    current_N: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m/s, uniform current in the NED world
    added_mass_scale: float = 1.0  # multiplies every added-mass matrix (controller models)
    damping_scale: float = 1.0  # multiplies every damping matrix (controller models)
    arm_hydrodynamics: bool = True  # False: arm links get no hydrodynamic force at all (a dry-land arm model)


def _coriolis_bilinear(M: np.ndarray) -> np.ndarray:
    """``Q`` (6 x 36) with ``Q vec(nu nu^T) = C_A(nu) nu`` for the added mass ``M`` (Fossen Eq. 6.43).

    Column ``6 i + k`` is ``B(e_i, e_k)`` of the bilinear form
    ``B(x, y) = [y_w x a1; y_v x a1 + y_w x a2]``, ``a = M x``, so ``B(nu, nu) = C_A(nu) nu``.
    With ``e x a = -S(a) e``: the block of ``y_v`` is ``[0; -S(a1)]`` and that of ``y_w`` is
    ``[-S(a1); -S(a2)]``, ``a = M e_i`` the i-th column of ``M``.
    """
    Q = np.zeros((6, 36))
    for i in range(6):
        S1, S2 = skew(M[:3, i]), skew(M[3:, i])
        Q[3:, 6 * i : 6 * i + 3] = -S1
        Q[:3, 6 * i + 3 : 6 * i + 6] = -S1
        Q[3:, 6 * i + 3 : 6 * i + 6] = -S2
    return Q


class _HydroTable:
    """Constant arrays of the hot path for a set of hydro elements, grouped by Pinocchio body.

    The force on body ``j`` is one linear map of a feature vector,

        F_j = K_j [a_j, nu_r,j, vec(nu_r,j nu_r,j^T), down_j]  +  sum_e K_e [|nu_e| nu_e, u_e nu_e]

    with ``K_j = [-M_A, -D_lin, -Q_A, B]`` (``Q_A`` the bilinear form of ``C_A(nu) nu``, ``B``
    buoyancy at the centre of buoyancy, ``down`` the world's z axis in body axes) and, for the
    quadratic and forward-speed damping of each link in its own element frame ``e``,
    ``K_e = [-X_e^T D_quad, -X_e^T D_lfs]`` with ``nu_e = X_e nu_r,j``. All bodies are evaluated
    by a single block matrix product, which keeps the number of NumPy calls independent of the
    number of bodies.
    """

    N_FEAT = 51  # 6 + 6 + 36 + 3

    def __init__(self, elements, opts: HydroOptions):
        joints = sorted({e.joint for e in elements})
        self.joints = joints
        index = {j: k for k, j in enumerate(joints)}
        n = len(joints)
        MA = np.zeros((n, 6, 6))
        DL = np.zeros((n, 6, 6))
        rhoV = np.zeros(n)
        first_moment = np.zeros((n, 3))
        quad = []
        for e in elements:
            k = index[e.joint]
            X = e.X_ej
            MA[k] += X.T @ e.added_mass @ X
            DL[k] += X.T @ e.linear_damping @ X
            rhoV[k] += e.buoyancy_mass
            first_moment[k] += e.buoyancy_mass * e.cob_j
            if np.any(e.quadratic_damping) or np.any(e.linear_damping_forward_speed):
                quad.append((k, X, e.quadratic_damping, e.linear_damping_forward_speed))
        MA *= opts.added_mass_scale
        self.MA = 0.5 * (MA + MA.transpose(0, 2, 1))
        self.DL = DL * opts.damping_scale
        self.rhoV = rhoV
        self.cob = np.divide(first_moment, rhoV[:, None], out=np.zeros_like(first_moment), where=rhoV[:, None] > 0)
        am, dmp, byc = float(opts.added_mass), float(opts.damping), float(opts.buoyancy)
        nf = self.N_FEAT
        K = np.zeros((6 * n, nf * n + 12 * len(quad)))
        for k in range(n):
            rows = slice(6 * k, 6 * k + 6)
            c0 = nf * k
            K[rows, c0 : c0 + 6] = -am * self.MA[k]
            K[rows, c0 + 6 : c0 + 12] = -dmp * self.DL[k]
            K[rows, c0 + 12 : c0 + 48] = -am * _coriolis_bilinear(self.MA[k])
            f = -byc * rhoV[k] * GRAVITY
            K[rows, c0 + 48 : c0 + 51] = np.vstack([f * np.eye(3), f * skew(self.cob[k])])
        self.quad_idx = np.array([q[0] for q in quad], dtype=int)
        self.quad_X = np.array([q[1] for q in quad]).reshape(-1, 6, 6)
        # Shortcuts of the hot path: element frames that are the joint frames, one per body in order.
        self.quad_identity = bool(quad) and all(np.allclose(q[1], np.eye(6), atol=1e-15) for q in quad)
        self.quad_in_order = np.array_equal(self.quad_idx, np.arange(n))
        # The element-frame quadratic and forward-speed damping as applied (flags and scale in).
        self.quad_Dq = np.array([dmp * opts.damping_scale * q[2] for q in quad]).reshape(-1, 6, 6)
        self.quad_Dl = np.array([dmp * opts.damping_scale * q[3] for q in quad]).reshape(-1, 6, 6)
        for i, (k, X, Dq, Dl) in enumerate(quad):
            c0 = nf * n + 12 * i
            K[6 * k : 6 * k + 6, c0 : c0 + 6] -= dmp * opts.damping_scale * X.T @ Dq
            K[6 * k : 6 * k + 6, c0 + 6 : c0 + 12] -= dmp * opts.damping_scale * X.T @ Dl
        self.K = K
        self.v_c = np.asarray(opts.current_N, dtype=float)
        self.has_current = bool(np.any(self.v_c))
        self.opts = opts

    def forces(self, V, A, R) -> np.ndarray:
        """Hydrodynamic force on each body (n, 6), LOCAL frame, from its twist ``V``, the
        acceleration ``A`` that multiplies the added mass, and its rotation ``R`` in the world.

        ``F = -M_A (A - nudot_c) - C_A(nu_r) nu_r - D(nu_r) nu_r + f_buoyancy``.
        """
        if self.has_current:
            vc = np.einsum("kji,j->ki", R, self.v_c)
            Vr = V - np.concatenate([vc, np.zeros_like(vc)], axis=1)
            # nu_r_dot = nu_dot - nu_c_dot, with d/dt (R^T v_c) = -w x (R^T v_c)
            A = A + np.concatenate([cross(V[:, 3:], vc), np.zeros_like(vc)], axis=1)
        else:
            Vr = V
        n = len(self.joints)
        feats = np.concatenate([A, Vr, (Vr[:, :, None] * Vr[:, None, :]).reshape(n, 36), R[:, 2, :]], axis=1).ravel()
        if self.quad_idx.size:
            nu_e = Vr if self.quad_in_order else Vr[self.quad_idx]
            if not self.quad_identity:
                nu_e = (self.quad_X @ nu_e[:, :, None])[:, :, 0]
            quad = np.concatenate([np.abs(nu_e) * nu_e, nu_e[:, :1] * nu_e], axis=1).ravel()
            feats = np.concatenate([feats, quad])
        return (self.K @ feats).reshape(n, 6)


class System:
    """A vehicle with its arms, in water: the Pinocchio model plus every body's hydrodynamics.

    A System never changes after it is built; :meth:`with_options` and :meth:`scaled` return
    new Systems that share the immutable model. Each System owns one Pinocchio ``data``
    workspace, so one System must not be used from two threads at once (make one per thread
    with :meth:`copy`).

    Parameters
    ----------
    system_model : SystemModel
        What :func:`urvm.model.build.build` returns.
    options : HydroOptions, optional
        Physical effects to include (all by default).
    """

    ENGINES = ("compiled", "reference")

    def __init__(self, system_model: SystemModel, options: HydroOptions | None = None, spec: dict | None = None,
                 engine: str = "compiled"):
        if engine not in self.ENGINES:
            raise ValueError(f"engine must be one of {self.ENGINES}, got {engine!r}")
        self.engine = engine
        self.system_model = system_model
        self.options = options or HydroOptions()
        self.spec = spec or {"name": system_model.name}
        model = system_model.model
        if not self.options.gravity:
            model = pin.Model(model)
            model.gravity = pin.Motion.Zero()
        self.model = model
        self.data = model.createData()
        elements = system_model.elements
        if not self.options.arm_hydrodynamics:
            elements = tuple(e for e in elements if e.owner == "vehicle")
        self._t = _HydroTable(elements, self.options)
        self._arm_fixed = [
            _HydroTable([system_model.elements[i] for i in arm.fixed_elements] if self.options.arm_hydrodynamics else [], self.options)
            for arm in system_model.arms
        ]
        self._zero_v = np.zeros(model.nv)
        self._predictor = None
        self._fluid = None
        # -[[I, 0], [-S(p), I]]: minus a wrench about B's origin, moved to the arm's mount point p
        mounts = [np.array(model.frames[arm.mount_frame_id].placement.translation) for arm in system_model.arms]
        self._to_mount = [-np.block([[np.eye(3), np.zeros((3, 3))], [-skew(p), np.eye(3)]]) for p in mounts]
        arm_joints = {j for arm in system_model.arms for j in arm.joints}
        self._arm_hydro_joints = [j for j in self._t.joints if j in arm_joints]
        self._fext = pin.StdVec_Force()
        for _ in range(model.njoints):
            self._fext.append(pin.Force.Zero())
        self._fext_vectors = [self._fext[j].vector for j in range(model.njoints)]

    # ----------------------------------------------------------------- descriptors
    @property
    def name(self) -> str:
        return self.system_model.name

    @property
    def visual_model(self) -> pin.GeometryModel:
        return self.system_model.visual_model

    @property
    def collision_model(self) -> pin.GeometryModel:
        return self.system_model.collision_model

    @property
    def arms(self) -> tuple[ArmInfo, ...]:
        return self.system_model.arms

    @property
    def arm_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.system_model.arms)

    @property
    def thrusters(self):
        return self.system_model.thrusters

    @property
    def bodies(self):
        return self.system_model.bodies

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def n_joints(self) -> int:
        """Number of arm joint velocities (``nv - 6``)."""
        return self.model.nv - 6

    def neutral(self) -> np.ndarray:
        """Configuration at the world origin, level, every joint at zero."""
        return pin.neutral(self.model)

    # ----------------------------------------------------------------- variants
    def with_options(self, **changes) -> "System":
        """A System with some :class:`HydroOptions` changed, e.g. ``with_options(damping=False)``.

        ``hydrodynamics=False`` switches added mass, damping and buoyancy off together.
        """
        if "hydrodynamics" in changes:
            flag = changes.pop("hydrodynamics")
            for key in ("added_mass", "damping", "buoyancy"):
                changes.setdefault(key, flag)
        if "current_N" in changes:
            changes["current_N"] = tuple(float(c) for c in changes["current_N"])
        return System(self.system_model, replace(self.options, **changes), self.spec, self.engine)

    def scaled(self, *, added_mass: float = 1.0, damping: float = 1.0) -> "System":
        """A model whose added-mass and damping matrices are scaled (a controller's imperfect model)."""
        return self.with_options(
            added_mass_scale=self.options.added_mass_scale * added_mass, damping_scale=self.options.damping_scale * damping
        )

    def copy(self) -> "System":
        """The same System with its own Pinocchio workspace."""
        return System(self.system_model, self.options, self.spec, self.engine)

    def with_engine(self, engine: str) -> "System":
        """The same System computing its fluid share with ``engine``:

        * ``"compiled"`` (the default): Pinocchio's rigid-body ``crba`` and ``nle``, plus the
          fluid's mass matrix and bias from the compiled recursions of
          :mod:`urvm.dynamics.articulated` (one call);
        * ``"reference"``: Pinocchio's ``computeAllTerms``, its LOCAL Jacobians of every body and
          the hydro forces as one NumPy block product, ``M + sum J^T M_A J`` and ``nle - J^T F``.

        Both compute the same equations (``tests/test_articulated.py`` holds them equal to 1e-9
        relative, observed 1e-13);
        the reference is the slower, more transparent one.
        """
        return System(self.system_model, self.options, self.spec, engine)

    # ----------------------------------------------------------------- hot path
    def _compiled(self):
        """The compiled fluid model, or None on the reference engine (or a joint it lacks)."""
        if self._fluid is None:
            self._fluid = False
            if self.engine == "compiled":
                try:
                    self._fluid = self.predictor()
                    self._fd_kernel = self._fluid.plant_forward_dynamics_kernel()
                except ModelError:  # a joint type the compiled recursions do not have
                    self._fluid = False
                except ImportError as exc:  # numba missing or broken: the same equations, slower
                    warnings.warn(f"urvm: the compiled engine is not available ({exc}); using the reference engine",
                                  RuntimeWarning, stacklevel=3)
                    self._fluid = False
        return self._fluid or None

    def warm_up(self) -> "System":
        """Compile (or load from numba's cache) the compiled engine's kernels now rather than at
        the first evaluation: before a timed run or before worker processes fork."""
        fluid = self._compiled()
        if fluid is not None:
            fluid.warm_up()
        return self

    def _assemble(self, q, v):
        """``(M_total, b)`` at ``(q, v)``; ``M_total``'s upper triangle is the one to read."""
        fluid = self._compiled()
        if fluid is None:
            return self._assemble_reference(q, v)
        M = pin.crba(self.model, self.data, q)  # new arrays, each call (not views of data)
        b = pin.nonLinearEffects(self.model, self.data, q, v)
        fluid.fluid_terms(q, v, M, b)
        return M, b

    def _kinematics(self, q, v):
        """One Pinocchio pass: mass matrix (upper triangle filled), bias ``nle``, Jacobians,
        body velocities and bias accelerations ``Jdot v`` (LOCAL)."""
        pin.computeAllTerms(self.model, self.data, q, v)
        return self.data.M, self.data.nle

    def _gather(self, joints, v=None):
        """Twists, accelerations (``data.a``) and rotations of ``joints``; twists from ``J v`` when given."""
        data = self.data
        A = np.array([data.a[j].vector for j in joints])
        R = np.array([data.oMi[j].rotation for j in joints])
        if v is None:
            V = np.array([data.v[j].vector for j in joints])
        else:
            V = v
        return V, A, R

    def _hydro(self, v):
        """Stacked LOCAL Jacobians ``J`` (6n x nv) and hydro forces ``F`` (n, 6) from ``self.data``.

        ``F`` holds buoyancy, damping, the added-mass Coriolis force and the added mass times the
        acceleration in ``data.a`` (the bias ``Jdot v`` after :meth:`_kinematics`).
        """
        t, model, data = self._t, self.model, self.data
        J = np.concatenate([pin.getJointJacobian(model, data, j, LOCAL) for j in t.joints])
        V = (J @ v).reshape(-1, 6)
        return J, t.forces(*self._gather(t.joints, V))

    def mass_matrix(self, q) -> np.ndarray:
        """``M_total(q)``: rigid-body plus added mass, nv x nv, symmetric."""
        if self._compiled() is not None:
            M, _ = self._assemble(q, self._zero_v)
            return np.triu(M) + np.triu(M, 1).T
        M, _ = self._kinematics(q, self._zero_v)
        M = np.triu(M) + np.triu(M, 1).T
        if not self.options.added_mass:
            return M
        J = np.concatenate([pin.getJointJacobian(self.model, self.data, j, LOCAL) for j in self._t.joints])
        return M + self._added_mass_term(J)

    def _added_mass_term(self, J):
        """``sum_j J_j^T M_A,j J_j`` from the stacked Jacobians."""
        Jb = J.reshape(len(self._t.joints), 6, -1)
        return J.T @ (self._t.MA @ Jb).reshape(J.shape)

    def _assemble_reference(self, q, v):
        M, nle = self._kinematics(q, v)
        J, F = self._hydro(v)
        if self.options.added_mass:
            M = M + self._added_mass_term(J)
        return M, nle - J.T @ F.ravel()

    def bias(self, q, v) -> np.ndarray:
        """``b(q, v)``: every generalized force that is not ``M_total qdd`` or the input."""
        return self._assemble(q, v)[1]

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """Accelerations ``qdd`` with all hydrodynamics.

        Parameters
        ----------
        q : (nq,) array
            Configuration (position in N, quaternion x y z w of R_NB, joints).
        v : (nv,) array
            ``[nu_B, joint rates]``.
        tau : (nv,) array
            Generalized input: body wrench on the vehicle (body frame, about its origin) and
            joint torques.
        """
        if self._compiled() is not None:  # Pinocchio's rigid-body terms; the fluid's share and the solve compiled
            model, data = self.model, self.data
            if len(tau) != model.nv:  # the kernel reads tau without bounds checks
                raise ValueError(f"tau must have nv = {model.nv} values, got {len(tau)}")
            kernel, args = self._fd_kernel
            qdd = np.empty(model.nv)
            if not kernel(*args, q, v, tau, pin.crba(model, data, q), pin.nonLinearEffects(model, data, q, v), qdd):
                raise SimulationError(f"the mass matrix is not positive definite at q = {q}", state=(q, v))
            return qdd
        M, b = self._assemble(q, v)
        # Cholesky solve reading the upper triangle only (Pinocchio's CRBA fills that one).
        _, qdd, info = dposv(M, tau - b, lower=0)
        if info != 0:
            raise SimulationError(f"the mass matrix is not positive definite (LAPACK dposv info {info}) at q = {q}")
        return qdd

    def inverse_dynamics(self, q, v, qdd) -> np.ndarray:
        """Generalized force that produces ``qdd``: the inverse of :meth:`forward_dynamics`."""
        M, b = self._assemble(q, v)
        M = np.triu(M) + np.triu(M, 1).T
        return M @ qdd + b

    def forward_dynamics_prescribed(self, q, v, qdd_joints, wrench_B) -> tuple[np.ndarray, np.ndarray]:
        """Vehicle response to a prescribed arm motion.

        The arm joints follow ``qdd_joints``; the free vehicle obeys the vehicle rows of the
        coupled equations of motion, added mass included:
        ``M_vv nu_dot = wrench_B - b_v - M_va qdd_joints``.

        Returns
        -------
        qdd : (nv,) array
            ``[nu_dot, qdd_joints]``.
        tau_joints : (nj,) array
            The joint torques that the arm's own controller must apply for that motion, N m.
        """
        M, b = self._assemble(q, v)
        M = np.triu(M) + np.triu(M, 1).T
        qdd_joints = np.asarray(qdd_joints, dtype=float)
        nu_dot = np.linalg.solve(M[:6, :6], wrench_B - b[:6] - M[:6, 6:] @ qdd_joints)
        qdd = np.concatenate([nu_dot, qdd_joints])
        tau_joints = M[6:] @ qdd + b[6:]
        return qdd, tau_joints

    # ----------------------------------------------------------------- coupling
    def body_forces(self, q, v, qdd) -> dict[int, np.ndarray]:
        """Hydrodynamic force on every hydro body (LOCAL), the added mass of the full acceleration included."""
        return self._body_forces(q, v, qdd)[0]

    def _body_forces(self, q, v, qdd):
        """``({joint: hydro force, LOCAL}, [wrench on each arm's welded links])``.

        The second item is what the vehicle applies to arm k's links welded to it (vehicle
        frame, about its origin) to carry them along: ``I (a_B - g_B) + v_B x* I v_B - F_hydro``.
        """
        fluid = self._compiled()
        if fluid is not None:
            F, W_fixed = fluid.hydro_forces(q, v, qdd)
            return {j: F[j] for j in self._t.joints}, W_fixed
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v, qdd)
        t = self._t
        F = t.forces(*self._gather(t.joints))
        v_B = data.v[VEHICLE_JOINT]
        a_g = data.a[VEHICLE_JOINT] - data.oMi[VEHICLE_JOINT].actInv(model.gravity)
        W_fixed = []
        for arm, table in zip(self.arms, self._arm_fixed):
            I = arm.fixed_inertia
            w = (I * a_g + v_B.cross(I * v_B)).vector
            W_fixed.append(w - table.forces(*self._gather(table.joints))[0] if table.joints else w)
        return {j: F[k] for k, j in enumerate(t.joints)}, W_fixed

    def junction_wrenches(self, q, v, qdd) -> np.ndarray:
        """The wrench each arm exerts on the vehicle at its mount, from Pinocchio's RNEA.

        The hydrodynamic force of every arm link (added mass of the full acceleration
        included) enters ``pin.rnea`` as an external force; the force each root joint of the arm
        transmits (``data.f``), moved to the vehicle, plus what carries the arm's welded links,
        is the wrench the vehicle applies to the arm.

        Returns
        -------
        (n_arms, 6) array
            ``[force, moment]`` in the vehicle body frame B, the moment about the mount point
            (the origin of the arm's root link).
        """
        model, data = self.model, self.data
        fext = self._fext_vectors  # views of the external forces handed to RNEA, written in place
        fluid = self._compiled()
        if fluid is not None:
            F, W_fixed = fluid.hydro_forces(q, v, qdd)
            for j in self._arm_hydro_joints:  # the arms' data.f depend on the arms' external forces only
                fext[j][:] = F[j]
        else:
            forces, W_fixed = self._body_forces(q, v, qdd)
            for j, f in forces.items():
                fext[j][:] = f
        pin.rnea(model, data, q, v, qdd, self._fext)
        out = np.empty((len(self.arms), 6))
        for i, arm in enumerate(self.arms):
            on_arm = W_fixed[i]  # wrench the vehicle applies to the arm, body frame, about B's origin
            for k in arm.root_joints:
                on_arm = on_arm + data.liMi[k].act(data.f[k]).vector
            out[i] = self._to_mount[i] @ on_arm  # [f; m - p x f] with (f, m) = -on_arm
        return out

    def predictor(self):
        """This System's compiled ABA coupling predictor (:class:`urvm.dynamics.articulated.CouplingPredictor`).

        Same accelerations and junction wrenches as :meth:`forward_dynamics` and
        :meth:`junction_wrenches`, in one compiled call of a few microseconds: what a
        controller runs inside its loop. Built on first use and kept (it holds no state, so
        it may be shared between threads).
        """
        if self._predictor is None:
            from urvm.dynamics.articulated import CouplingPredictor

            self._predictor = CouplingPredictor(self)
        return self._predictor

    # ----------------------------------------------------------------- energy, momentum
    def kinetic_energy(self, q, v) -> float:
        """Kinetic energy of bodies plus fluid, ``1/2 v^T M_total v``, J."""
        return 0.5 * v @ self.mass_matrix(q) @ v

    def momentum_N(self, q, v) -> np.ndarray:
        """Total spatial momentum (rigid + fluid impulse), world frame about the world origin."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        h = np.zeros(6)
        for j in range(1, model.njoints):
            h += data.oMi[j].act(model.inertias[j] * data.v[j]).vector
        if self.options.added_mass:
            for k, j in enumerate(self._t.joints):
                h += data.oMi[j].act(pin.Force(self._t.MA[k] @ data.v[j].vector)).vector
        return h
