"""Coupling feedforward: cancel the predicted junction wrench (beyond the paper; its ref. [9]).

Any controller's command gets the negative of the wrench the arms are predicted to exert on
the vehicle, moved from each mount to the body origin::

    tau = u - sum_arms [f; m + p_BM x f],    (f, m) = junction wrench of the arm at its mount M

The prediction is the articulated-body computation of the controller's *own* model System
(imperfect added mass and damping) from the measured state and the pilot's commanded joint
torques, by the compiled ABA predictor (:mod:`urvm.dynamics.articulated`), with every link's
hydrodynamics.

The vehicle wrench in that prediction is the command being formed, which itself depends on
the prediction. It is solved for exactly: the feedforward's aim is that the vehicle moves as
the vehicle alone would under ``u``, i.e. with ``nu_dot* = M_v^-1 (u - p_v)`` of the model's
vehicle body (its own rigid inertia and added mass ``M_v``; velocity, damping, weight and
buoyancy terms ``p_v``; no arm link: the same body as
:class:`~urvm.control.vehicle_model.VehicleModel` with ``include_arms=False``). The arms then
move from their torques with the vehicle so (the ABA with the root's acceleration given, the
arm rows ``M_aa qdd_a = tau_joint - b_a - M_av nu_dot*``), and the junction wrenches at
``(nu_dot*, qdd_a)`` are the ones that make the vehicle rows hold with
``tau_B = u - sum T w`` (Newton-Euler split at the mounts). One compiled call per step
(:meth:`~urvm.dynamics.articulated.CouplingPredictor.predict_feedforward`), no iteration. When
the model is exact the arm's whole effect is removed, so the base controller should be built on
the vehicle alone (:func:`~urvm.control.registry.make_controller` does so).
"""

from __future__ import annotations

import numpy as np

from urvm.control.base import Measurement
from urvm.errors import ControllerError
from urvm.spatial import cross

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
        if not model_system.arms:
            raise ControllerError("the model System has no arm: there is no coupling to feed forward")
        self.controller = controller
        self.model_system = model_system.copy()
        self.dt = controller.dt
        self.name = getattr(controller, "name", type(controller).__name__) + "+ff"
        self.last_coupling = np.zeros(6)
        self._predictor = self.model_system.predictor()
        self._predictor.warm_up(predict=True)  # its kernels compiled (or loaded) now, not inside a timed run

    def design_report(self) -> dict:
        """The base controller's report, with ``feedforward`` True."""
        return {**self.controller.design_report(), "feedforward": True}

    def reset(self) -> None:
        self.controller.reset()
        self.last_coupling = np.zeros(6)

    def coupling(self, m: Measurement, u: np.ndarray) -> np.ndarray:
        """The arms' wrench on the vehicle (body origin) when the vehicle moves as if alone under ``u``."""
        return self._predictor.predict_feedforward(m.q, m.v, u, m.tau_joint)

    def step(self, m: Measurement) -> np.ndarray:
        u = np.asarray(self.controller.step(m), dtype=float)
        w = self.coupling(m, u)
        self.last_coupling = w
        return u - w
