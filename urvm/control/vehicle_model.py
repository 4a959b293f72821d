"""The controller's model of the vehicle: Fossen's six-DOF equation with the arm frozen.

    M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau          (Fossen 2011, Eq. 7.190;
                                                            the paper's Eq. 1)

``M``, ``C``, ``D`` and ``g`` are those of the *whole* system (vehicle plus arms) with every
arm joint locked at one configuration, as a single rigid body moving with the vehicle: the
composite inertia is the vehicle block of the full mass matrix (rigid plus added mass of
every link), the damping sums every link's damping mapped to the vehicle's twist, and the
restoring wrench is the total weight at the composite centre of mass and the total buoyancy
at the composite centre of buoyancy. What the arm does beyond that frozen picture (its
motion, the pilot's torques) is the disturbance the controllers reject. ``docs/controllers.md``
explains the choice.

The model is built from the controller's finished model of the plant: a
:class:`~urvm.dynamics.plant.System` that already holds what the controller believes (e.g. the
plant :meth:`~urvm.dynamics.plant.System.scaled` by the scenario's model mismatch, applied once
by whoever knows it, ``urvm.sim.run.controller_model``); nothing here scales it again. It
copies what it needs into plain arrays and never evaluates the System again. Every per-step method is a handful of small NumPy operations on
precomputed constant arrays (no loop over bodies).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from urvm.errors import ControllerError
from urvm.model.build import GRAVITY
from urvm.spatial import force_cross

LOCAL = pin.ReferenceFrame.LOCAL

__all__ = ["VehicleModel", "euler_rate_matrix", "restoring_stiffness"]


def euler_rate_matrix(phi: float, theta: float) -> np.ndarray:
    """``T(Theta)`` with ``d/dt [phi theta psi] = T omega_B`` (ZYX angles, Fossen 2011, Eq. 2.41)."""
    sp, cp = np.sin(phi), np.cos(phi)
    ct, tt = np.cos(theta), np.tan(theta)
    return np.array([[1.0, sp * tt, cp * tt], [0.0, cp, -sp], [0.0, sp / ct, cp / ct]])


def restoring_stiffness(net_weight: float, first_moment: np.ndarray) -> np.ndarray:
    """Jacobian ``K = dg/deta`` of the restoring term at ``eta = 0`` (6 x 6).

    With ``g(eta) = -[F e_z; m x e_z]``, ``e_z = R_NB^T [0 0 1] = [-s(theta), c(theta) s(phi),
    c(theta) c(phi)]`` (Fossen 2011, Eq. 4.5-4.6), ``F`` the net weight (weight minus buoyancy,
    N) and ``m = g (W r_g - B r_b)`` the first moment (N m): only the roll and pitch columns
    are non-zero, ``d e_z/d phi = [0 1 0]`` and ``d e_z/d theta = [-1 0 0]``.
    """
    m = np.asarray(first_moment, dtype=float)
    K = np.zeros((6, 6))
    for col, de in ((3, np.array([0.0, 1.0, 0.0])), (4, np.array([-1.0, 0.0, 0.0]))):
        K[:3, col] = -net_weight * de
        K[3:, col] = -np.cross(m, de)
    return K


@dataclass(frozen=True, eq=False)
class VehicleModel:
    """A controller's model of the vehicle with its arms frozen (constant arrays only).

    Build it with :meth:`from_system`. Units: kg, kg m, kg m^2 (inertia); N s/m, N m s/rad
    (linear damping); N s^2/m^2 ... (quadratic damping); N, N m (wrenches). Every 6-vector is
    linear first, in the body frame B, about B's origin (docs/conventions.md).

    Attributes
    ----------
    M : (6, 6) array
        Inertia with added mass, ``M_RB + M_A`` of the frozen system.
    M_A : (6, 6) array
        The added-mass part of ``M``.
    M_inv : (6, 6) array
    D_lin : (6, 6) array
        Linear damping (positive semi-definite).
    net_weight : float
        Weight minus buoyancy of the whole system, N (negative: it floats).
    first_moment : (3,) array
        ``g (sum m_i r_g,i - sum rho V_i r_b,i)``, N m: the restoring moment is ``-m x e_z``.
    arm_config : (n_joints,) array
        The arm joint positions the model is frozen at.
    include_arms : bool
        Whether the arms are part of the model (frozen) or left out (the vehicle alone).
    system : System
        The System the model was made from (without a current; for the coupling
        feedforward). Not used on the per-step path.
    """

    M: np.ndarray
    M_A: np.ndarray
    M_inv: np.ndarray
    D_lin: np.ndarray
    net_weight: float
    first_moment: np.ndarray
    arm_config: np.ndarray
    # Quadratic and forward-speed damping: nu_e = A nu (stacked element twists, 6 n_e x 6).
    A_quad: np.ndarray
    Dq_blocks: np.ndarray  # (n_e, 6, 6) quadratic damping of each element, element frame
    Dq_flat: np.ndarray  # block-diagonal (6 n_e, 6 n_e)
    Dlfs_flat: np.ndarray  # block-diagonal forward-speed damping (6 n_e, 6 n_e)
    lfs_select: np.ndarray  # (6 n_e,) the surge component u_e of its own element, per row
    has_lfs: bool
    include_arms: bool = True
    arm_restoring_bound: float = 0.0  # N m, bound of the change of the arms' restoring moment
    system: object = None

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_system(
        cls,
        system,
        arm_config=None,
        include_arms: bool = True,
    ) -> "VehicleModel":
        """The controller's model from ``system``, the controller's finished model of the plant.

        Parameters
        ----------
        system : System
            What the controller believes the plant is, as it is: for the paper's 20 % error,
            ``plant.scaled(added_mass=1.2, damping=1.2)``. A uniform current of ``system`` is
            not known to the controller (the model has none).
        arm_config : (n_joints,) array, optional
            Arm joint positions at which the arms are frozen (default: all zero, the paper's
            initial configuration), rad or m.
        include_arms : bool
            ``True`` (default): the whole system with the arms frozen. ``False``: the vehicle
            body alone (no arm link's inertia, added mass, damping, weight or buoyancy), the
            model to use when the arms' whole effect is fed forward
            (:class:`~urvm.control.feedforward.CouplingFeedforward`).

        Examples
        --------
        >>> import urvm
        >>> from urvm.control.vehicle_model import VehicleModel
        >>> model = VehicleModel.from_system(urvm.load_system("workclass-rov"))
        >>> round(float(model.M[0, 0]), 2)   # 1862.87 kg + 779.79 kg of added mass
        2642.66
        """
        msys = system
        if any(msys.options.current_N):
            msys = msys.with_options(current_N=(0.0, 0.0, 0.0))
        nj = msys.n_joints
        q0 = msys.neutral()
        if arm_config is not None:
            arm_config = np.asarray(arm_config, dtype=float)
            if arm_config.shape != (nj,):
                raise ControllerError(f"arm_config must have {nj} values, got shape {arm_config.shape}")
            # Joint configurations of revolute joints are (cos, sin) pairs in some models; the
            # shipped arms use 1-DOF revolute joints whose q is the angle.
            if msys.nq != 7 + nj:
                raise ControllerError("arm_config needs arm joints with one configuration variable each")
            q0[7:] = arm_config
        else:
            arm_config = np.zeros(nj)
        model = msys.model
        data = model.createData()
        pin.computeJointJacobians(model, data, q0)
        pin.updateFramePlacements(model, data)
        opts = msys.options
        if include_arms:
            M_RB = msys.with_options(added_mass=False).mass_matrix(q0)[:6, :6]
            elements = msys.system_model.elements
            if not getattr(opts, "arm_hydrodynamics", True):  # the plant's dry-arm variant
                elements = [e for e in elements if e.owner == "vehicle"]
            mass = float(sum(model.inertias[j].mass for j in range(1, model.njoints)))
            mass_moment = mass * np.asarray(pin.centerOfMass(model, data, q0))
        else:
            # The vehicle body alone: the free flyer's body minus the arm links fixed to it
            # (an arm's root link belongs to the arm: the junction wrench acts at its mount).
            body = model.inertias[1]
            M_RB = body.matrix()
            mass = float(body.mass)
            mass_moment = body.mass * np.asarray(body.lever)
            for arm in msys.arms:
                M_RB = M_RB - arm.fixed_inertia.matrix()
                mass -= float(arm.fixed_inertia.mass)
                mass_moment = mass_moment - arm.fixed_inertia.mass * np.asarray(arm.fixed_inertia.lever)
            elements = [e for e in msys.system_model.elements if e.owner == "vehicle"]
        am = float(opts.added_mass) * opts.added_mass_scale
        dmp = float(opts.damping) * opts.damping_scale
        M_A = np.zeros((6, 6))
        D_lin = np.zeros((6, 6))
        A_rows, Dq_list, Dlfs_list = [], [], []
        buoy = 0.0
        moment = np.zeros(3)  # sum m r_g - sum rho V r_b (kg m), body frame
        if opts.gravity:
            moment += mass_moment
        else:
            mass = 0.0
        for e in elements:
            J = pin.getJointJacobian(model, data, e.joint, LOCAL)[:, :6]
            A_e = e.X_ej @ J
            MA_e = 0.5 * (e.added_mass + e.added_mass.T)
            M_A += am * A_e.T @ MA_e @ A_e
            D_lin += dmp * A_e.T @ e.linear_damping @ A_e
            if np.any(e.quadratic_damping) or np.any(e.linear_damping_forward_speed):
                A_rows.append(A_e)
                Dq_list.append(dmp * np.asarray(e.quadratic_damping, dtype=float))
                Dlfs_list.append(dmp * np.asarray(e.linear_damping_forward_speed, dtype=float))
            if opts.buoyancy:
                buoy += e.buoyancy_mass
                moment -= e.buoyancy_mass * data.oMi[e.joint].act(np.asarray(e.cob_j, dtype=float))
        M_A = 0.5 * (M_A + M_A.T)
        M = 0.5 * (M_RB + M_RB.T) + M_A
        weight = mass
        n_e = len(A_rows)
        A_quad = np.vstack(A_rows) if n_e else np.zeros((0, 6))
        Dq_blocks = np.array(Dq_list).reshape(n_e, 6, 6)
        Dlfs_blocks = np.array(Dlfs_list).reshape(n_e, 6, 6)
        from scipy.linalg import block_diag

        Dq_flat = block_diag(*Dq_blocks) if n_e else np.zeros((0, 0))
        Dlfs_flat = block_diag(*Dlfs_blocks) if n_e else np.zeros((0, 0))
        lfs_select = np.repeat(np.arange(n_e) * 6, 6)
        arm_bound = _arm_restoring_bound(msys, data) if include_arms else 0.0
        try:
            M_inv = np.linalg.inv(M)
            np.linalg.cholesky(M)
        except np.linalg.LinAlgError:
            raise ControllerError("the model's inertia matrix is not positive definite") from None
        return cls(
            M=M, M_A=M_A, M_inv=M_inv, D_lin=_symmetric_if_round_off(D_lin),
            net_weight=(weight - buoy) * GRAVITY, first_moment=GRAVITY * moment, arm_config=arm_config.copy(),
            A_quad=A_quad, Dq_blocks=Dq_blocks, Dq_flat=Dq_flat, Dlfs_flat=Dlfs_flat, lfs_select=lfs_select,
            has_lfs=bool(np.any(Dlfs_flat)), include_arms=bool(include_arms), arm_restoring_bound=arm_bound, system=msys,
        )

    # ------------------------------------------------------------------ per-step terms
    def restoring(self, R_NB: np.ndarray) -> np.ndarray:
        """``g(eta)``: minus the restoring wrench of weight and buoyancy, N and N m (Fossen Eq. 4.6)."""
        e_z = R_NB[2]  # the world's z axis in body axes (third row of R_NB)
        m = self.first_moment
        return -np.array(
            [
                self.net_weight * e_z[0],
                self.net_weight * e_z[1],
                self.net_weight * e_z[2],
                m[1] * e_z[2] - m[2] * e_z[1],
                m[2] * e_z[0] - m[0] * e_z[2],
                m[0] * e_z[1] - m[1] * e_z[0],
            ]
        )

    def coriolis_times(self, nu: np.ndarray, r: np.ndarray, M: np.ndarray | None = None) -> np.ndarray:
        """``C(nu) r`` with the skew-symmetric Kirchhoff parametrization of ``M`` (Fossen Eq. 6.43)::

            C(nu) = [[0, -S(a1)], [-S(a1), -S(a2)]],  [a1; a2] = M nu

        ``s^T C(nu) s = 0`` for every ``s`` (used by the sliding-mode proof).
        """
        # [-a1 x r2; -a1 x r1 - a2 x r2] = r x* a, the force cross product of r and a
        return force_cross(r, (self.M if M is None else M) @ nu)

    def element_twists(self, nu: np.ndarray) -> np.ndarray:
        """Stacked twists of the elements with quadratic damping, ``A nu`` (6 n_e,)."""
        return self.A_quad @ nu

    def damping_times(self, nu: np.ndarray, r: np.ndarray, nu_e: np.ndarray | None = None) -> np.ndarray:
        """``D(nu) r = [D_lin + sum_e A_e^T (D_q,e diag|A_e nu| + u_e D_lfs,e) A_e] r``.

        ``D(nu) nu`` is the damping force of the plant (Fossen 2011, Eq. 6.59-6.61 in UUV
        Simulator's form); ``D(nu) r`` is the regressor form of Antonelli's control law.
        """
        out = self.D_lin @ r
        if self.A_quad.shape[0]:
            if nu_e is None:
                nu_e = self.A_quad @ nu
            r_e = self.A_quad @ r
            w = self.Dq_flat @ (np.abs(nu_e) * r_e)
            if self.has_lfs:
                w = w + nu_e[self.lfs_select] * (self.Dlfs_flat @ r_e)
            out = out + self.A_quad.T @ w
        return out

    def damping_matrix(self, nu: np.ndarray) -> np.ndarray:
        """``D(nu)`` as a 6 x 6 matrix (for analysis; the control step uses :meth:`damping_times`)."""
        return np.column_stack([self.damping_times(nu, e) for e in np.eye(6)])

    def acceleration(self, R_NB: np.ndarray, nu: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """``nu_dot`` of the model: ``M^-1 (tau - C(nu) nu - D(nu) nu - g(eta))``.

        Only the third row of ``R_NB`` (the world's z axis in body axes) is read.
        """
        return self.M_inv @ (tau - coriolis_restoring(self.M, nu, nu, R_NB[2], self) - self.damping_times(nu, nu))

    # ------------------------------------------------------------------ linearization data
    @property
    def trim(self) -> np.ndarray:
        """``g(0)``: the wrench that holds the vehicle level at rest (the hover operating point)."""
        return self.restoring(np.eye(3))

    @property
    def K_restoring(self) -> np.ndarray:
        """Restoring stiffness ``dg/deta`` at ``eta = 0`` (:func:`restoring_stiffness`)."""
        return restoring_stiffness(self.net_weight, self.first_moment)


def _arm_restoring_bound(msys, data) -> float:
    """Bound of how much the arms' restoring moment can change from the frozen configuration, N m.

    A point of an arm link lies within its *reach* ``L`` of the arm's root joint whatever
    the joints do (``L`` = the chain of joint offsets from the root joint plus the point's offset
    in its link), so it moves by at most ``2 L``; a weight ``W`` there changes the moment by at most
    ``2 L |W|``. Weight and buoyancy at the same point are taken together (their net); the
    force part of the restoring wrench does not depend on the configuration. ``data`` holds the
    placements at the frozen configuration.
    """
    model = msys.model
    if not msys.arms:
        return 0.0
    opts = msys.options
    total = 0.0
    for arm in msys.arms:
        reach = {}
        for j in arm.joints:  # parents come first in Pinocchio's order
            parent = model.parents[j]
            # a root joint's origin is fixed to the vehicle: distances are measured from it
            reach[j] = reach[parent] + float(np.linalg.norm(model.jointPlacements[j].translation)) if parent in reach else 0.0
        for j in arm.joints:
            I = model.inertias[j]
            w = I.mass if opts.gravity else 0.0
            points = {}
            if w > 0:
                points[tuple(np.round(I.lever, 12))] = w
            for e in msys.system_model.elements:
                if e.joint == j and opts.buoyancy and getattr(opts, "arm_hydrodynamics", True) and e.buoyancy_mass > 0:
                    key = tuple(np.round(e.cob_j, 12))
                    points[key] = points.get(key, 0.0) - e.buoyancy_mass
            for p, net in points.items():
                total += 2.0 * (reach[j] + float(np.linalg.norm(p))) * abs(net) * GRAVITY
    return total


def coriolis_restoring(M, nu, r, e_z, model) -> np.ndarray:
    """``C(nu) r + g(eta)`` in scalar arithmetic (Fossen 2011, Eq. 6.43 and 4.6).

    ``C(nu) r = [-a1 x r2; -a1 x r1 - a2 x r2]`` with ``[a1; a2] = M nu``;
    ``g = -[F e_z; m x e_z]``.
    """
    a0, a1, a2, a3, a4, a5 = (M @ nu).tolist()
    r0, r1, r2, r3, r4, r5 = r.tolist()
    ex, ey, ez = e_z
    F = model.net_weight
    mx, my, mz = model.first_moment.tolist()
    return np.array(
        [
            -(a1 * r5 - a2 * r4) - F * ex,
            -(a2 * r3 - a0 * r5) - F * ey,
            -(a0 * r4 - a1 * r3) - F * ez,
            -(a1 * r2 - a2 * r1) - (a4 * r5 - a5 * r4) - (my * ez - mz * ey),
            -(a2 * r0 - a0 * r2) - (a5 * r3 - a3 * r5) - (mz * ex - mx * ez),
            -(a0 * r1 - a1 * r0) - (a3 * r4 - a4 * r3) - (mx * ey - my * ex),
        ]
    )


def _symmetric_if_round_off(D: np.ndarray) -> np.ndarray:
    """``D`` symmetrized when it is symmetric up to round-off (the sums of ``A_e^T D_e A_e``),
    else as it is: a linear damping written with unsymmetric coupling (a URDF may, as long as
    its symmetric part dissipates) is what the plant applies, so it is the model's too."""
    if np.allclose(D, D.T, rtol=0.0, atol=1e-12 * max(float(np.abs(D).max()), 1e-300)):
        return 0.5 * (D + D.T)
    return D
