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
link's own element frame because ``|nu|`` does not (:mod:`urvm.dynamics.hydro_table`).

Model and data apart, as Pinocchio's ``Model`` and ``Data``: a :class:`System` is immutable and
may be shared between threads; what an evaluation writes (Pinocchio's ``data``, the external
forces handed to RNEA) lives in a :class:`Workspace`, one per thread (:meth:`System.workspace`).
"""

from __future__ import annotations

import threading
import warnings
from dataclasses import replace

import numpy as np
import pinocchio as pin

from scipy.linalg.lapack import dposv

from urvm.dynamics.hydro_table import HydroOptions, HydroTable
from urvm.errors import ModelError, SimulationError
from urvm.model.build import VEHICLE_JOINT, ArmInfo, SystemModel
from urvm.spatial import skew

LOCAL = pin.ReferenceFrame.LOCAL

__all__ = ["HydroOptions", "System", "Workspace"]


class Workspace:
    """What one thread's evaluations of a :class:`System` write: Pinocchio's ``data``, the
    external forces handed to RNEA (Pinocchio's ``Data`` beside its ``Model``), and ``plant``,
    the compiled forward dynamics with this thread's copy of its packed arrays (their scratch
    part is written by each call; :meth:`System.forward_dynamics`).

    Made by :meth:`System.workspace`, one per thread; never shared between threads.
    """

    __slots__ = ("data", "fext", "fext_vectors", "plant")

    def __init__(self, model: pin.Model):
        self.data = model.createData()
        self.fext = pin.StdVec_Force()
        for _ in range(model.njoints):
            self.fext.append(pin.Force.Zero())
        self.fext_vectors = [self.fext[j].vector for j in range(model.njoints)]  # views, written in place
        self.plant = None  # (kernel, ints, floats, nv), made on this thread's first forward_dynamics


class System:
    """A vehicle with its arms, in water: the Pinocchio model plus every body's hydrodynamics.

    A System never changes after it is built (setting an attribute raises); :meth:`with_options`
    and :meth:`scaled` return new Systems that share the immutable model. What an evaluation
    writes lives in a :class:`Workspace`, one per thread (:meth:`workspace`), so one System may
    be used from several threads at once.

    Parameters
    ----------
    system_model : SystemModel
        What :func:`urvm.model.build.build` returns.
    options : HydroOptions, optional
        Physical effects to include (all by default).

    Attributes
    ----------
    hydro_table : HydroTable
        The hydrodynamic table of every body with hydro elements (:mod:`urvm.dynamics.hydro_table`).
    arm_fixed_tables : tuple of HydroTable
        Per arm, the table of its links welded to the vehicle (what the vehicle carries along).
    """

    ENGINES = ("compiled", "reference")

    def __init__(self, system_model: SystemModel, options: HydroOptions | None = None, spec: dict | None = None,
                 engine: str = "compiled"):
        if engine not in self.ENGINES:
            raise ValueError(f"engine must be one of {self.ENGINES}, got {engine!r}")
        options = options or HydroOptions()
        model = system_model.model
        if not options.gravity:
            model = pin.Model(model)
            model.gravity = pin.Motion.Zero()
        elements = system_model.elements
        if not options.arm_hydrodynamics:
            elements = tuple(e for e in elements if e.owner == "vehicle")
        table = HydroTable(elements, options)
        arm_joints = {j for arm in system_model.arms for j in arm.joints}
        # -[[I, 0], [-S(p), I]]: minus a wrench about B's origin, moved to the arm's mount point p
        mounts = [np.array(model.frames[arm.mount_frame_id].placement.translation) for arm in system_model.arms]
        fields = {
            "engine": engine,
            "system_model": system_model,
            "options": options,
            "spec": spec or {"name": system_model.name},
            "model": model,
            "hydro_table": table,
            "arm_fixed_tables": tuple(
                HydroTable([system_model.elements[i] for i in arm.fixed_elements] if options.arm_hydrodynamics else [], options)
                for arm in system_model.arms
            ),
            "_zero_v": np.zeros(model.nv),
            "_to_mount": tuple(-np.block([[np.eye(3), np.zeros((3, 3))], [-skew(p), np.eye(3)]]) for p in mounts),
            "_arm_hydro_joints": tuple(j for j in table.joints if j in arm_joints),
            "_local": threading.local(),  # this thread's Workspace
            "_lazy": {},  # the compiled predictor, built once on first use (a pure function of the above)
            "_lazy_lock": threading.Lock(),
        }
        for key, value in fields.items():
            object.__setattr__(self, key, value)

    def __setattr__(self, name, value):
        raise AttributeError(f"a System is immutable (setting {name!r}); use with_options, scaled or with_engine")

    def __delattr__(self, name):
        raise AttributeError(f"a System is immutable (deleting {name!r})")

    def __reduce__(self):
        return (System, (self.system_model, self.options, self.spec, self.engine))

    # ----------------------------------------------------------------- workspace
    def workspace(self) -> Workspace:
        """This thread's :class:`Workspace` (made on the thread's first evaluation)."""
        try:
            return self._local.ws
        except AttributeError:
            ws = self._local.ws = Workspace(self.model)
            return ws

    @property
    def data(self) -> pin.Data:
        """This thread's Pinocchio ``data`` (what the last evaluation on this thread left there)."""
        return self.workspace().data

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
        """An equal System of its own (its own workspaces and compiled predictor)."""
        return System(self.system_model, self.options, self.spec, self.engine)

    def with_engine(self, engine: str) -> "System":
        """The same System computing its fluid share with ``engine``:

        * ``"compiled"`` (the default): :meth:`forward_dynamics` is the compiled articulated-body
          algorithm with added mass of :mod:`urvm.dynamics.articulated` (one call); the mass
          matrix, bias and inverse dynamics are Pinocchio's rigid-body ``crba`` and ``nle``
          plus the fluid's mass matrix and bias from the same module's compiled recursions;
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
        try:
            return self._lazy["fluid"]
        except KeyError:
            pass
        fluid = None
        if self.engine == "compiled":
            try:
                fluid = self.predictor()
            except ModelError:  # a joint type the compiled recursions do not have
                fluid = None
            except ImportError as exc:  # numba missing or broken: the same equations, slower
                warnings.warn(f"urvm: the compiled engine is not available ({exc}); using the reference engine",
                              RuntimeWarning, stacklevel=3)
                fluid = None
        self._lazy["fluid"] = fluid
        return fluid

    def _plant_kernel(self):
        """``(kernel, ints, floats, nv)``: the compiled forward dynamics of :meth:`forward_dynamics`
        (:func:`urvm.dynamics._aba_kernel.plant_accelerations` on the predictor's arrays, packed by
        ``pack_plant``), ``floats`` this thread's copy; ``(None, None, None, nv)`` on the reference
        engine. Made once per thread, kept in its :class:`Workspace`."""
        ws = self.workspace()
        if ws.plant is not None:
            return ws.plant
        if "plant_kernel" not in self._lazy:  # two threads at once build the same arrays: harmless
            self._lazy.setdefault("plant_kernel", self._build_plant_kernel())
        kernel, ints, floats, nv = self._lazy["plant_kernel"]
        ws.plant = (kernel, ints, None if floats is None else floats.copy(), nv)
        return ws.plant

    def _build_plant_kernel(self):
        fluid = self._compiled()
        if fluid is None:
            return None, None, None, self.model.nv
        kernels = fluid._kernels
        a = fluid._args
        ints, floats = kernels.pack_plant(*a[:9], a[12])
        kernel = kernels.plant_accelerations
        # Compile (or load) the one signature it is called with, then no other: an argument of
        # another type (a list, float32, a strided or read-only view) raises TypeError at once,
        # and forward_dynamics converts it, rather than numba compiling a variant for seconds.
        kernel(ints, floats.copy(), pin.neutral(self.model), np.zeros(self.nv), np.zeros(self.nv), np.empty(self.nv))
        if hasattr(kernel, "disable_compile"):  # not under NUMBA_DISABLE_JIT, where the kernel is Python
            kernel.disable_compile()
        return kernel, ints, floats, self.nv

    def warm_up(self) -> "System":
        """Compile (or load from numba's cache) the compiled engine's kernels now rather than at
        the first evaluation: before a timed run or before worker processes fork."""
        fluid = self._compiled()
        if fluid is not None:
            fluid.warm_up()
            self._plant_kernel()
        return self

    def _assemble(self, q, v, data):
        """``(M_total, b)`` at ``(q, v)``; ``M_total``'s upper triangle is the one to read."""
        fluid = self._compiled()
        if fluid is None:
            return self._assemble_reference(q, v, data)
        M = pin.crba(self.model, data, q)  # new arrays, each call (not views of data)
        b = pin.nonLinearEffects(self.model, data, q, v)
        fluid.fluid_terms(q, v, M, b)
        return M, b

    def _kinematics(self, q, v, data):
        """One Pinocchio pass: mass matrix (upper triangle filled), bias ``nle``, Jacobians,
        body velocities and bias accelerations ``Jdot v`` (LOCAL)."""
        pin.computeAllTerms(self.model, data, q, v)
        return data.M, data.nle

    @staticmethod
    def _gather(data, joints, v=None):
        """Twists, accelerations (``data.a``) and rotations of ``joints``; twists from ``J v`` when given."""
        A = np.array([data.a[j].vector for j in joints])
        R = np.array([data.oMi[j].rotation for j in joints])
        if v is None:
            V = np.array([data.v[j].vector for j in joints])
        else:
            V = v
        return V, A, R

    def _hydro(self, v, data):
        """Stacked LOCAL Jacobians ``J`` (6n x nv) and hydro forces ``F`` (n, 6) from ``data``.

        ``F`` holds buoyancy, damping, the added-mass Coriolis force and the added mass times the
        acceleration in ``data.a`` (the bias ``Jdot v`` after :meth:`_kinematics`).
        """
        t, model = self.hydro_table, self.model
        J = np.concatenate([pin.getJointJacobian(model, data, j, LOCAL) for j in t.joints])
        V = (J @ v).reshape(-1, 6)
        return J, t.forces(*self._gather(data, t.joints, V))

    def mass_matrix(self, q) -> np.ndarray:
        """``M_total(q)``: rigid-body plus added mass, nv x nv, symmetric."""
        data = self.workspace().data
        if self._compiled() is not None:
            M, _ = self._assemble(q, self._zero_v, data)
            return np.triu(M) + np.triu(M, 1).T
        M, _ = self._kinematics(q, self._zero_v, data)
        M = np.triu(M) + np.triu(M, 1).T
        if not self.options.added_mass:
            return M
        J = np.concatenate([pin.getJointJacobian(self.model, data, j, LOCAL) for j in self.hydro_table.joints])
        return M + self._added_mass_term(J)

    def _added_mass_term(self, J):
        """``sum_j J_j^T M_A,j J_j`` from the stacked Jacobians."""
        Jb = J.reshape(len(self.hydro_table.joints), 6, -1)
        return J.T @ (self.hydro_table.MA @ Jb).reshape(J.shape)

    def _assemble_reference(self, q, v, data):
        M, nle = self._kinematics(q, v, data)
        J, F = self._hydro(v, data)
        if self.options.added_mass:
            M = M + self._added_mass_term(J)
        return M, nle - J.T @ F.ravel()

    def bias(self, q, v) -> np.ndarray:
        """``b(q, v)``: every generalized force that is not ``M_total qdd`` or the input."""
        return self._assemble(q, v, self.workspace().data)[1]

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """Accelerations ``qdd`` with all hydrodynamics.

        On the compiled engine, one compiled call: the articulated-body algorithm with added
        mass of :mod:`urvm.dynamics.articulated` (the predictor's mode 0, equal to the
        Pinocchio path of the reference engine to round-off, ``tests/test_articulated.py``).
        Float64 arrays go straight in; lists and other dtypes are converted first.

        Parameters
        ----------
        q : (nq,) array
            Configuration (position in N, quaternion x y z w of R_NB, joints).
        v : (nv,) array
            ``[nu_B, joint rates]``.
        tau : (nv,) array
            Generalized input: body wrench on the vehicle (body frame, about its origin) and
            joint torques.

        Raises
        ------
        ValueError
            ``q``, ``v`` or ``tau`` of the wrong size.
        SimulationError
            The mass matrix is not positive definite at ``q`` (a non-physical model).
        """
        try:
            kernel, ints, floats, nv = self._local.ws.plant
        except (AttributeError, TypeError):  # this thread's first evaluation
            kernel, ints, floats, nv = self._plant_kernel()
        if kernel is None:
            return self._forward_dynamics_reference(q, v, tau)
        qdd = np.empty(nv)
        try:
            status = kernel(ints, floats, q, v, tau, qdd)
        except TypeError:  # not three writable 1-D C-contiguous float64 arrays (the one compiled signature)
            q, v, tau = (np.array(x, dtype=float, order="C") for x in (q, v, tau))
            status = kernel(ints, floats, q, v, tau, qdd) if q.ndim == v.ndim == tau.ndim == 1 else 2
        if status:
            self._refuse(q, v, tau, status)
        return qdd

    def _refuse(self, q, v, tau, status):
        """The error of :meth:`forward_dynamics`'s kernel status (2: a size; 1: not physical)."""
        q, v, tau = np.asarray(q), np.asarray(v), np.asarray(tau)
        if status == 2:
            nq, nv = self.model.nq, self.model.nv
            if tau.shape != (nv,):
                raise ValueError(f"tau must have nv = {nv} values, got shape {tau.shape}")
            raise ValueError(f"forward_dynamics of '{self.name}' wants q ({nq},) and v ({nv},); "
                             f"got {np.shape(q)} and {np.shape(v)}")
        raise SimulationError(f"the mass matrix is not positive definite at q = {q}", state=(q, v))

    def _forward_dynamics_reference(self, q, v, tau):
        """:meth:`forward_dynamics` on the reference engine: ``M_total`` and ``b`` from
        Pinocchio's Jacobians, a Cholesky solve."""
        M, b = self._assemble(q, v, self.workspace().data)
        # Cholesky solve reading the upper triangle only (Pinocchio's CRBA fills that one).
        _, qdd, info = dposv(M, tau - b, lower=0)
        if info != 0:
            raise SimulationError(f"the mass matrix is not positive definite (LAPACK dposv info {info}) at q = {q}")
        return qdd

    def inverse_dynamics(self, q, v, qdd) -> np.ndarray:
        """Generalized force that produces ``qdd``: the inverse of :meth:`forward_dynamics`."""
        M, b = self._assemble(q, v, self.workspace().data)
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
        M, b = self._assemble(q, v, self.workspace().data)
        M = np.triu(M) + np.triu(M, 1).T
        qdd_joints = np.asarray(qdd_joints, dtype=float)
        nu_dot = np.linalg.solve(M[:6, :6], wrench_B - b[:6] - M[:6, 6:] @ qdd_joints)
        qdd = np.concatenate([nu_dot, qdd_joints])
        tau_joints = M[6:] @ qdd + b[6:]
        return qdd, tau_joints

    # ----------------------------------------------------------------- coupling
    def body_forces(self, q, v, qdd) -> dict[int, np.ndarray]:
        """Hydrodynamic force on every hydro body (LOCAL), the added mass of the full acceleration included."""
        return self._body_forces(q, v, qdd, self.workspace().data)[0]

    def _body_forces(self, q, v, qdd, data):
        """``({joint: hydro force, LOCAL}, [wrench on each arm's welded links])``.

        The second item is what the vehicle applies to arm k's links welded to it (vehicle
        frame, about its origin) to carry them along: ``I (a_B - g_B) + v_B x* I v_B - F_hydro``.
        """
        t = self.hydro_table
        fluid = self._compiled()
        if fluid is not None:
            F, W_fixed = fluid.hydro_forces(q, v, qdd)
            return {j: F[j] for j in t.joints}, W_fixed
        model = self.model
        pin.forwardKinematics(model, data, q, v, qdd)
        F = t.forces(*self._gather(data, t.joints))
        v_B = data.v[VEHICLE_JOINT]
        a_g = data.a[VEHICLE_JOINT] - data.oMi[VEHICLE_JOINT].actInv(model.gravity)
        W_fixed = []
        for arm, table in zip(self.arms, self.arm_fixed_tables):
            I = arm.fixed_inertia
            w = (I * a_g + v_B.cross(I * v_B)).vector
            W_fixed.append(w - table.forces(*self._gather(data, table.joints))[0] if table.joints else w)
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
        model, ws = self.model, self.workspace()
        data = ws.data
        fext = ws.fext_vectors  # views of the external forces handed to RNEA, written in place
        fluid = self._compiled()
        if fluid is not None:
            F, W_fixed = fluid.hydro_forces(q, v, qdd)
            for j in self._arm_hydro_joints:  # the arms' data.f depend on the arms' external forces only
                fext[j][:] = F[j]
        else:
            forces, W_fixed = self._body_forces(q, v, qdd, data)
            for j, f in forces.items():
                fext[j][:] = f
        pin.rnea(model, data, q, v, qdd, ws.fext)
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
        controller runs inside its loop. Built once, on first use (it holds no state, so it is
        shared between threads).
        """
        try:
            return self._lazy["predictor"]
        except KeyError:
            pass
        with self._lazy_lock:
            if "predictor" not in self._lazy:
                from urvm.dynamics.articulated import CouplingPredictor

                self._lazy["predictor"] = CouplingPredictor(self)
        return self._lazy["predictor"]

    # ----------------------------------------------------------------- energy, momentum
    def kinetic_energy(self, q, v) -> float:
        """Kinetic energy of bodies plus fluid, ``1/2 v^T M_total v``, J."""
        return 0.5 * v @ self.mass_matrix(q) @ v

    def momentum_N(self, q, v) -> np.ndarray:
        """Total spatial momentum (rigid + fluid impulse), world frame about the world origin."""
        model, data = self.model, self.workspace().data
        pin.forwardKinematics(model, data, q, v)
        h = np.zeros(6)
        for j in range(1, model.njoints):
            h += data.oMi[j].act(model.inertias[j] * data.v[j]).vector
        if self.options.added_mass:
            for k, j in enumerate(self.hydro_table.joints):
                h += data.oMi[j].act(pin.Force(self.hydro_table.MA[k] @ data.v[j].vector)).vector
        return h
