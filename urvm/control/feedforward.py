"""Coupling feedforward: cancel the predicted junction wrench (beyond the paper; its ref. [9]).

Any controller's command gets the negative of the wrench the arms are predicted to exert on
the vehicle, moved from each mount to the body origin::

    tau = u - sum_arms [f; m + p_BM x f],    (f, m) = junction wrench of the arm at its mount M

The prediction is the articulated-body computation of the controller's *own* model System
(imperfect added mass and damping): ``qdd = forward_dynamics(q, v, [tau_B; tau_joint])`` from
the measured state and the pilot's commanded joint torques, then
``junction_wrenches(q, v, qdd)`` (Pinocchio's RNEA with every link's hydrodynamics).

The vehicle wrench in that prediction is the command being formed, which itself depends on
the prediction. It is solved for exactly: the feedforward's aim is that the vehicle moves as
the vehicle alone would under ``u``, i.e. with ``nu_dot* = M_v^-1 (u - C_v nu - D_v nu - g_v)``
of the model's vehicle body (:class:`~urvm.control.vehicle_model.VehicleModel` with
``include_arms=False``). The arm rows of the model's equations of motion then give the arm's
accelerations, ``M_aa qdd_a = tau_joint - b_a - M_av nu_dot*``, and the junction wrenches at
``(nu_dot*, qdd_a)`` are the ones that make the vehicle rows hold with
``tau_B = u - sum T w`` (Newton-Euler split at the mounts). That is the hybrid mode of the
compiled articulated-body predictor (:meth:`~urvm.dynamics.articulated.CouplingPredictor.predict_hybrid`):
one call of a few microseconds per step, no iteration. When the model is exact the arm's whole effect is removed, so the
base controller should be built on the vehicle alone (:func:`~urvm.control.registry.make_controller`
does so).
"""

from __future__ import annotations

import numpy as np

from urvm.control.base import Measurement
from urvm.errors import ControllerError
from urvm.hydro.formulas import cross

__all__ = ["CouplingFeedforward", "predicted_coupling"]


def predicted_coupling(model_system, q, v, tau_joint, wrench_B) -> np.ndarray:
    """Sum of the arms' junction wrenches moved to the body origin (body frame), N and N m.

    Parameters
    ----------
    model_system : System
        The model that predicts (its own Pinocchio workspace is used).
    q, v : arrays
        Measured configuration and velocity.
    tau_joint : (n_joints,) array
        Joint torques commanded to the arm, N m.
    wrench_B : (6,) array
        Body wrench on the vehicle assumed in the forward dynamics, body frame about the origin.
    """
    tau = np.empty(model_system.nv)
    tau[:6] = wrench_B
    tau[6:] = tau_joint
    _, W = model_system.predictor().predict(q, v, tau)
    mounts = [model_system.model.frames[arm.mount_frame_id].placement.translation for arm in model_system.arms]
    return _at_body_origin(W, mounts)


def _at_body_origin(W, mounts) -> np.ndarray:
    """Sum of junction wrenches ``W`` (n_arms, 6), each about its mount, moved to the body origin."""
    total = np.zeros(6)
    for p, w in zip(mounts, W):
        f = w[:3]
        total[:3] += f
        total[3:] += w[3:] + cross(p, f)
    return total


class CouplingFeedforward:
    """Wrap a controller: add the negative of the predicted coupling to its command.

    Parameters
    ----------
    controller : Controller
        The base controller (any object with ``dt``, ``reset`` and ``step``).
    model_system : System
        The controller's model of the plant (e.g. ``system.scaled(added_mass=1.2,
        damping=1.2)``); it must have the plant's arms. A private copy is used (its own
        Pinocchio workspace), so it never shares state with the plant.

    Attributes
    ----------
    last_coupling : (6,) array
        The coupling predicted at the last step (body frame, body origin), N and N m.

    Examples
    --------
    >>> import urvm
    >>> from urvm.control.registry import ZeroController
    >>> ff = CouplingFeedforward(ZeroController(0.02), urvm.load_system("paper"))
    >>> ff.name
    'none+ff'
    """

    def __init__(self, controller, model_system):
        from urvm.control.vehicle_model import VehicleModel

        if not model_system.arms:
            raise ControllerError("the model System has no arm: there is no coupling to feed forward")
        if model_system.nq != model_system.nv + 1:
            raise ControllerError("the coupling feedforward needs arm joints with one configuration variable each")
        self.controller = controller
        self.model_system = model_system.copy()
        self.vehicle = VehicleModel.from_system(self.model_system, 0.0, 0.0, include_arms=False)
        self.dt = controller.dt
        self.name = getattr(controller, "name", type(controller).__name__) + "+ff"
        self.last_coupling = np.zeros(6)
        self._mounts = [model_system.model.frames[a.mount_frame_id].placement.translation.copy() for a in model_system.arms]
        self._predictor = self.model_system.predictor()

    def reset(self) -> None:
        self.controller.reset()
        self.last_coupling = np.zeros(6)

    def coupling(self, m: Measurement, u: np.ndarray) -> np.ndarray:
        """The arms' wrench on the vehicle (body origin) when the vehicle moves as if alone under ``u``."""
        q, v = m.q, m.v
        x, y, z, w = q[3:7].tolist()
        e_z = (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y))  # third row of R_NB
        nu_dot = self.vehicle.acceleration_down(e_z, v[:6], u)
        _, W = self._predictor.predict_hybrid(q, v, nu_dot, m.tau_joint)
        return _at_body_origin(W, self._mounts)

    def step(self, m: Measurement) -> np.ndarray:
        u = np.asarray(self.controller.step(m), dtype=float)
        w = self.coupling(m, u)
        self.last_coupling = w
        return u - w
