"""The ABA coupling prediction: Featherstone's articulated-body algorithm with added mass, compiled.

The controllers predict the junction wrench from the measured state and the commanded joint
torques with their own (imperfect) model, inside the control loop (the paper's ref. [9]; issue
#6 asks for at most 15 microseconds a prediction). Pinocchio's ``aba`` cannot hold an
anisotropic added mass (``pin.Inertia`` is a rigid body's), and a Python loop over
Pinocchio's per-body data costs a microsecond a crossing. So this module runs the
articulated-body algorithm itself, in one compiled call (numba), on the *same* constants as
the plant: the Pinocchio model's tree, joint placements and rigid inertias, and the plant's
hydrodynamic tables (:class:`urvm.dynamics.hydro_table.HydroTable`, read through the System's
public ``hydro_table`` and ``arm_fixed_tables``).

Each body ``i`` obeys, in its LOCAL frame about its joint origin (Pinocchio's order
``[linear; angular]``),

    (I_i + M_A,i) a_i + p_i = f_i - sum_children X^T f_c

    p_i = v_i x* (I_i v_i) - I_i [g_i; 0] - F_i(v_i, R_i)

with ``F_i`` every hydrodynamic force that does not multiply the acceleration: the added-mass
Coriolis force ``-C_A(nu_r) nu_r``, the current's ``-M_A [w x v_c; 0]``, linear, quadratic and
forward-speed damping on the velocity relative to the current, and buoyancy at the centre of
buoyancy (Fossen 2011, Eq. 10.1 body by body; the same force as the plant's). The articulated
inertias are general symmetric 6 x 6 matrices, which the ABA's recursions never assumed rigid
(Featherstone 2008, sec. 7.3): added mass enters exactly, not as a lagged force. The vehicle
is the free-flyer root. Three modes:

* forward dynamics: ``tau = [wrench_B; tau_joints]`` gives every acceleration;
* hybrid: the vehicle's acceleration is given, the arm joints get theirs from their torques;
* feedforward: the vehicle's acceleration is that of the vehicle body alone under a wrench
  (:meth:`CouplingPredictor.predict_feedforward`, the coupling feedforward's aim).

A Newton-Euler backward pass then gives the force each joint transmits, and the junction wrench
of every arm at its mount as the plant defines it (:meth:`urvm.dynamics.plant.System.junction_wrenches`):
the arm's links welded to the vehicle are part of the arm. The results equal the plant's
Pinocchio path to round-off (``tests/test_articulated.py``, 1e-9 relative).

The same kernels give the plant's fluid share (``sum J^T M_A J`` and the hydrodynamic bias,
:meth:`CouplingPredictor.fluid_terms`, with every rigid inertia set to zero) on top of
Pinocchio's ``crba`` and ``nle``: the default engine of :class:`urvm.dynamics.plant.System`.

Supported joints: the free-flyer root, and revolute (aligned, unaligned, unbounded) and
prismatic (aligned, unaligned) joints below it; another joint type raises ``ModelError``.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager

import numpy as np
import pinocchio as pin

from urvm.dynamics.hydro_table import HydroTable
from urvm.errors import ModelError, SimulationError
from urvm.model.build import GRAVITY, VEHICLE_JOINT

# Joint kinds of the compiled model.
FREE_FLYER, REVOLUTE, REVOLUTE_UNBOUNDED, PRISMATIC = 0, 1, 2, 3

_KINDS = {
    "JointModelFreeFlyer": FREE_FLYER,
    "JointModelRX": REVOLUTE, "JointModelRY": REVOLUTE, "JointModelRZ": REVOLUTE,
    "JointModelRevoluteUnaligned": REVOLUTE,
    "JointModelRUBX": REVOLUTE_UNBOUNDED, "JointModelRUBY": REVOLUTE_UNBOUNDED, "JointModelRUBZ": REVOLUTE_UNBOUNDED,
    "JointModelRevoluteUnboundedUnaligned": REVOLUTE_UNBOUNDED,
    "JointModelPX": PRISMATIC, "JointModelPY": PRISMATIC, "JointModelPZ": PRISMATIC,
    "JointModelPrismaticUnaligned": PRISMATIC,
}

_kernels = None


def _print_notice(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


#: Who hears that the kernels are about to be compiled: ``notice(text)``; by default a line on
#: stderr. A study that shows its own progress line replaces it (:func:`compile_notices`).
_notice = _print_notice

#: What :meth:`CouplingPredictor.warm_up` compiles, by group: the plant's kernels (every
#: simulation: the forward dynamics with the fluid's share, and the bodies' hydrodynamic forces
#: for the junction wrench), the predictor's (the controllers that predict the coupling: the
#: feedforward) and the batch predictor (benchmarks and batch users).
KERNEL_GROUPS = {
    "plant": ("mass_and_bias", "plant_accelerations", "body_forces"),
    "predict": ("predict",),
    "batch": ("predict_batch",),
}


@contextmanager
def compile_notices(notice):
    """Within the block, ``notice(text)`` hears that the kernels are about to be compiled
    (instead of a line on stderr): a study that shows its own progress line says it there."""
    global _notice
    previous, _notice = _notice, notice
    try:
        yield
    finally:
        _notice = previous


def _compile():
    """The numba kernels module; numba compiles each kernel on its first call (about 15 s of
    CPU for the plant's, once after installing) and caches it beside the source, so later
    processes load it in a fraction of a second."""
    global _kernels
    if _kernels is None:
        import urvm.dynamics._aba_kernel as _aba_kernel

        if not numba_cached(_aba_kernel):
            _notice("urvm: compiling the dynamics kernels (first use after installing, about 15 s; cached afterwards)")
        _kernels = _aba_kernel
    return _kernels


def numba_cached(module, names=("plant_accelerations",)) -> bool:
    """Whether numba's cache (wherever numba put it: beside the source, or the user-wide cache
    when the package folder is read-only) holds the kernels ``names`` of ``module``."""
    return all(dispatcher_cached(getattr(module, n)) for n in names)


def dispatcher_cached(dispatcher) -> bool:
    """Whether numba's cache holds a compiled version of ``dispatcher`` for this source: an index
    with entries whose stamp matches the file (an index file alone is not enough: a flushed
    cache, or one of an older source, has an index and nothing to load)."""
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except AttributeError:  # another numba: say nothing rather than something wrong
        return True
    except Exception:  # noqa: BLE001 - an unreadable index: numba compiles, so say so
        return False


def kernels_cached(groups=("plant",)) -> bool:
    """Whether a warm-up of ``groups`` (:data:`KERNEL_GROUPS`) loads every kernel from numba's
    cache rather than compiling one (imports the kernels' module, compiles nothing)."""
    import urvm.dynamics._aba_kernel as _aba_kernel

    return numba_cached(_aba_kernel, [n for g in groups for n in KERNEL_GROUPS[g]])


class CouplingPredictor:
    """Articulated-body prediction of accelerations and junction wrenches for one System.

    Parameters
    ----------
    system : urvm.System
        The model that predicts, e.g. a controller's ``plant.scaled(added_mass=1.2, damping=1.2)``.
        Its options (added mass, damping, buoyancy, gravity, current, arm hydrodynamics) are
        those of the prediction.

    Examples
    --------
    >>> import urvm
    >>> system = urvm.load_system("paper")
    >>> predictor = CouplingPredictor(system)
    >>> qdd, W = predictor.predict(system.neutral(), np.zeros(9), np.zeros(9))
    >>> W.shape
    (1, 6)
    """

    def __init__(self, system):
        model = system.model
        n = model.njoints - 1
        name = system.name
        if n < 1 or model.joints[VEHICLE_JOINT].shortname() != "JointModelFreeFlyer" or model.parents[VEHICLE_JOINT] != 0:
            raise ModelError("the coupling predictor needs the vehicle as the free-flyer root joint", file=name, field="joints")
        topo = np.zeros((n + 1, 4), dtype=np.int64)  # parent, kind, idx_q, idx_v
        axes = np.zeros((n + 1, 3))
        place = np.zeros((n + 1, 12))  # joint placement in the parent joint: R (row-major), p
        for i in range(1, n + 1):
            joint = model.joints[i]
            kind = _KINDS.get(joint.shortname())
            if kind is None or (kind == FREE_FLYER) != (i == VEHICLE_JOINT) or model.parents[i] == 0 and i != VEHICLE_JOINT:
                raise ModelError(
                    f"joint '{model.names[i]}' is a {joint.shortname()}, which the coupling predictor does not support "
                    "(free-flyer root; revolute and prismatic joints below it)", file=name, body=model.names[i], field="joint type")
            topo[i] = (model.parents[i], kind, joint.idx_q, joint.idx_v)
            if kind != FREE_FLYER:
                jdata = joint.createData()
                joint.calc(jdata, pin.neutral(model))
                S = np.asarray(jdata.S).reshape(6)
                axes[i] = S[3:] if kind in (REVOLUTE, REVOLUTE_UNBOUNDED) else S[:3]
            M = model.jointPlacements[i]
            place[i, :9], place[i, 9:] = M.rotation.ravel(), M.translation
        n_arms = len(system.arms)
        # slot i: joint i's bodies; slot n + 1 + k: arm k's links welded to the vehicle; the last
        # slot: the vehicle body alone (joint 1's bodies without those arm links)
        n_slots = n + 2 + n_arms
        vehicle_slot = n + 1 + n_arms
        inertia = np.zeros((n_slots, 6, 6))
        for i in range(1, n + 1):
            inertia[i] = model.inertias[i].matrix()
        added_mass = np.zeros((n_slots, 6, 6))
        damping = np.zeros((n_slots, 6, 6))
        buoyancy = np.zeros((n_slots, 4))  # buoyancy force along the world's z, N, and the centre of buoyancy
        quad_slot, quad_mats = [], []
        opts = system.options
        vehicle_table = HydroTable([e for e in system.system_model.elements if e.owner == "vehicle"], opts)
        if any(j != VEHICLE_JOINT for j in vehicle_table.joints):
            raise ModelError("a vehicle link moves relative to the vehicle body", file=name, field="joints")
        tables = ([(system.hydro_table, None)] + [(t, n + 1 + k) for k, t in enumerate(system.arm_fixed_tables)]
                  + [(vehicle_table, vehicle_slot)])
        for table, fixed_slot in tables:
            for k, j in enumerate(table.joints):
                s = j if fixed_slot is None else fixed_slot
                added_mass[s] += float(opts.added_mass) * table.MA[k]
                damping[s] += float(opts.damping) * table.DL[k]
                buoyancy[s, 0] += -float(opts.buoyancy) * table.rhoV[k] * GRAVITY
                buoyancy[s, 1:] = table.cob[k]
            for e, k in enumerate(table.quad_idx):
                s = table.joints[k] if fixed_slot is None else fixed_slot
                quad_slot.append(s)
                quad_mats.append(np.stack([table.quad_X[e], table.quad_Dq[e], table.quad_Dl[e]]))
        arm_roots = np.full((max(n_arms, 1), max([len(a.root_joints) for a in system.arms], default=1)), -1, dtype=np.int64)
        arm_mount = np.zeros((max(n_arms, 1), 3))
        for k, arm in enumerate(system.arms):
            arm_roots[k, : len(arm.root_joints)] = arm.root_joints
            arm_mount[k] = model.frames[arm.mount_frame_id].placement.translation
            inertia[n + 1 + k] = arm.fixed_inertia.matrix()
        inertia[vehicle_slot] = inertia[VEHICLE_JOINT] - inertia[n + 1 : n + 1 + n_arms].sum(axis=0)
        order = np.argsort(quad_slot, kind="stable")
        quad_ptr = np.searchsorted(np.asarray(quad_slot, dtype=np.int64)[order], np.arange(n_slots + 1)).astype(np.int64)
        quad_mats = np.array(quad_mats).reshape(-1, 3, 6, 6)[order]
        fluid = np.concatenate([model.gravity.linear, np.asarray(opts.current_N, dtype=float)])
        self.system = system
        self.nq, self.nv, self.n_arms = model.nq, model.nv, n_arms
        self._args = (
            topo, axes, place, inertia, added_mass, damping, buoyancy,
            quad_ptr, np.ascontiguousarray(quad_mats),
            arm_roots, arm_mount, n_arms, fluid,
        )
        # The fluid's share alone (every rigid inertia zero): the plant adds it to Pinocchio's rigid-body terms.
        fluid_only = np.zeros_like(inertia)
        self._fluid_args = self._args[:3] + (fluid_only,) + self._args[4:9] + (fluid,)
        carried = fluid_only.copy()  # hydro forces on the moving bodies; the welded arm links' rigid inertia kept
        carried[n + 1 : n + 1 + n_arms] = inertia[n + 1 : n + 1 + n_arms]
        self._fluid_forces_args = self._args[:3] + (carried,) + self._args[4:]
        self._kernels = _compile()

    def __getstate__(self) -> dict:
        """Everything but the kernels' module (a module cannot be pickled): a predictor crosses
        process boundaries with the controller that holds it (a campaign's design task)."""
        state = dict(self.__dict__)
        del state["_kernels"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._kernels = _compile()

    def warm_up(self, batch: bool = False, *, predict: bool = False, kernels=None) -> None:
        """Call the plant's kernels once (:data:`KERNEL_GROUPS`), so that each is compiled (or
        loaded from the cache) now: before a timed run, or before worker processes fork.

        Only what a simulation uses: the plant's kernels. ``predict``: also :meth:`predict`'s
        (the coupling prediction of a feedforward; about 7 s of CPU cold); ``batch``: also
        :meth:`predict_batch`'s (about 8 s more cold; only the benchmarks and batch users need
        it). ``kernels``: exactly these kernels (names of :data:`KERNEL_GROUPS`), in this
        order, instead. A kernel not warmed compiles (or loads) on its first call.
        """
        if kernels is None:
            kernels = (KERNEL_GROUPS["predict"] if predict or batch else ()) + (KERNEL_GROUPS["batch"] if batch else ()) \
                + KERNEL_GROUPS["plant"]
        q, v = pin.neutral(self.system.model), np.zeros(self.nv)
        for name in kernels:
            if name == "predict":
                self.predict(q, v, v)
                self.predict_hybrid(q, v, v[:6], v[6:])
                if self.n_arms:
                    self.predict_feedforward(q, v, v[:6], v[6:])
            elif name == "predict_batch":
                self.predict_batch(q[None], v[None], v[None])
            elif name == "body_forces":
                self.hydro_forces(q, v, v)
            elif name == "mass_and_bias":
                self.fluid_terms(q, v, np.zeros((self.nv, self.nv)), v.copy())
            elif name == "plant_accelerations":
                a = self._args  # packed as System.forward_dynamics packs them (the same numba signature)
                ints, floats = self._kernels.pack_plant(*a[:9], a[12])
                self._kernels.plant_accelerations(ints, floats, q, v, v, np.empty(self.nv))
            else:
                raise ValueError(f"no kernel {name!r}; the kernels: {[k for g in KERNEL_GROUPS.values() for k in g]}")

    # ----------------------------------------------------------------- one state
    def _state(self, q, v, tau, n_tau):
        """``q, v, tau`` as float arrays of the right sizes (the kernels do not check bounds)."""
        q, v, tau = np.asarray(q, dtype=float), np.asarray(v, dtype=float), np.asarray(tau, dtype=float)
        if q.shape != (self.nq,) or v.shape != (self.nv,) or tau.shape != (n_tau,):
            raise ValueError(f"'{self.system.name}' wants q ({self.nq},), v ({self.nv},) and an input of ({n_tau},); "
                             f"got {q.shape}, {v.shape}, {tau.shape}")
        return q, v, tau

    def predict(self, q, v, tau) -> tuple[np.ndarray, np.ndarray]:
        """Accelerations and junction wrenches from the state and the generalized input.

        Parameters
        ----------
        q : (nq,) array
            Configuration (position in N, quaternion x y z w of R_NB, joints).
        v : (nv,) array
            ``[nu_B, joint rates]``.
        tau : (nv,) array
            ``[wrench_B, tau_joints]``: body wrench on the vehicle (body frame, about its origin)
            and joint torques.

        Returns
        -------
        qdd : (nv,) array
        wrenches : (n_arms, 6) array
            ``[force, moment]`` each arm exerts on the vehicle, body frame, moment about the
            arm's mount (as :meth:`System.junction_wrenches`).
        """
        q, v, tau = self._state(q, v, tau, self.nv)
        qdd = np.empty(self.nv)
        W = np.empty((self.n_arms, 6))
        if not self._kernels.predict(*self._args, q, v, tau, _NO_ROOT, 0, qdd, W, np.empty(6)):
            self._not_physical(q, v)
        return qdd, W

    def predict_hybrid(self, q, v, nu_dot, tau_joint) -> tuple[np.ndarray, np.ndarray]:
        """As :meth:`predict`, with the vehicle's acceleration ``nu_dot`` (body frame) given.

        The arm joints' accelerations follow from their torques ``tau_joint`` with the vehicle
        moving as given; the wrench on the vehicle that this takes is not needed.
        """
        q, v, tau_joint = self._state(q, v, tau_joint, self.nv - 6)
        nu_dot = np.ascontiguousarray(nu_dot, dtype=float)
        if nu_dot.shape != (6,):
            raise ValueError(f"nu_dot must have 6 values, got shape {nu_dot.shape}")
        qdd = np.empty(self.nv)
        W = np.empty((self.n_arms, 6))
        tau = np.empty(self.nv)
        tau[:6] = 0.0
        tau[6:] = tau_joint
        if not self._kernels.predict(*self._args, q, v, tau, nu_dot, 1, qdd, W, np.empty(6)):
            self._not_physical(q, v)
        return qdd, W

    def predict_feedforward(self, q, v, u, tau_joint) -> np.ndarray:
        """The coupling a feedforward cancels (:class:`~urvm.control.feedforward.CouplingFeedforward`).

        The vehicle is taken to move as the vehicle body alone would under the wrench ``u``
        (body frame, about its origin): ``nu_dot* = M_v^-1 (u - p_v)``, with ``M_v`` the
        vehicle's own rigid inertia plus added mass and ``p_v`` its own velocity, damping,
        weight and buoyancy terms (no arm link). The arms move from their torques with the
        vehicle so (:meth:`predict_hybrid`); the result is the sum of their junction wrenches
        moved to the body origin, ``sum [f; m + p_mount x f]`` (body frame), N and N m.
        """
        q, v, tau_joint = self._state(q, v, tau_joint, self.nv - 6)
        qdd = np.empty(self.nv)
        W = np.empty((self.n_arms, 6))
        W_B = np.empty(6)
        tau = np.empty(self.nv)
        tau[:6] = u
        tau[6:] = tau_joint
        if not self._kernels.predict(*self._args, q, v, tau, _NO_ROOT, 2, qdd, W, W_B):
            self._not_physical(q, v)
        return W_B

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """Accelerations only (as :meth:`System.forward_dynamics`)."""
        return self.predict(q, v, tau)[0]

    # ----------------------------------------------------------------- many states
    def predict_batch(self, Q, V, T) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`predict` for each row of ``Q`` (N, nq), ``V`` (N, nv), ``T`` (N, nv): one compiled loop.

        Returns ``(N, nv)`` accelerations and ``(N, n_arms, 6)`` junction wrenches.
        """
        Q, V, T = (np.ascontiguousarray(x, dtype=float) for x in (Q, V, T))
        if Q.ndim != 2 or Q.shape[1] != self.nq or V.shape != (len(Q), self.nv) or T.shape != V.shape:
            raise ValueError(f"predict_batch wants Q (N, {self.nq}), V and T (N, {self.nv}); got {Q.shape}, {V.shape}, {T.shape}")
        QDD = np.empty((len(Q), self.nv))
        W = np.empty((len(Q), self.n_arms, 6))
        bad = self._kernels.predict_batch(*self._args, Q, V, T, QDD, W)
        if bad >= 0:
            self._not_physical(Q[bad], V[bad], f"row {bad}: ")
        return QDD, W

    # ----------------------------------------------------------------- the plant's fluid share
    def fluid_terms(self, q, v, M, b) -> None:
        """Add the fluid's share of the plant's equations of motion to ``M`` and ``b`` (in place):
        ``M += sum J_i^T M_A,i J_i`` and ``b += -sum J_i^T F_i(v, a_bias,i)``, every hydrodynamic
        force with the bias acceleration (what :class:`System` adds to Pinocchio's ``crba`` and
        ``nle``). ``M`` must be a C-contiguous (nv, nv) float array."""
        self._kernels.mass_and_bias(*self._fluid_args, q, v, M, b)

    def hydro_forces(self, q, v, qdd) -> tuple[np.ndarray, np.ndarray]:
        """What the plant's RNEA junction needs at the accelerations ``qdd``.

        Returns
        -------
        F : (njoints, 6) array
            Hydrodynamic force on the bodies of each joint (LOCAL, about the joint origin), the
            added mass of the full acceleration included (row 0, the universe, zero).
        W_fixed : (n_arms, 6) array
            The wrench the vehicle applies to arm k's links welded to it to carry them along,
            ``I (a_B - g_B) + v_B x* I v_B - F_hydro`` (vehicle frame, about its origin).
        """
        F = np.empty((len(self._args[0]), 6))
        F_fixed = np.empty((self.n_arms, 6))
        self._kernels.body_forces(*self._fluid_forces_args, q, v, qdd, F, F_fixed)
        return F, -F_fixed

    def _not_physical(self, q, v, where=""):
        raise SimulationError(
            f"{where}an articulated inertia of '{self.system.name}' is not positive definite at q = {q}: "
            "the model has a body with no mass, added mass or inertia along a joint's axis", state=(q, v))


_NO_ROOT = np.zeros(6)
