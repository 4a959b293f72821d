"""H-infinity station keeping: mixed-sensitivity LMI synthesis on the hover model, run in discrete time.

Design (the paper's sections 2.2 and 3.2-3.4):

1. the controller's model of the vehicle (:class:`~urvm.control.vehicle_model.VehicleModel`,
   20 % off by default) is linearized about hover (:func:`~urvm.control.linearize.linearize`);
2. the augmented plant of the mixed-sensitivity problem is formed with the paper's weights
   (:func:`~urvm.control.mixsyn.mixed_sensitivity_plant`, :func:`~urvm.control.mixsyn.paper_weights`);
3. the controller is synthesized by LMIs (:func:`~urvm.control.hinf.hinfsyn_lmi`), ``u = K e``
   with ``e = r - y`` (python-control's ``hinfsyn`` / lower-LFT convention, so the loop is
   negative feedback with ``r = eta_d`` and ``y = eta``);
4. ``K`` is discretized at the control period by the bilinear (Tustin) transform.

At run time the controller outputs ``tau = tau_0 + u``: ``tau_0 = g(0)`` is the hover trim of
the linearization (the input about which Eq. 2 is written), ``u`` the output of the discrete
state-space controller. The same runtime runs any linear controller given as a
``control.StateSpace`` (:meth:`HinfController.from_statespace`), which the combined scheme
uses for its outer loop.
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass

import numpy as np

import control

from urvm.control.base import Measurement
from urvm.control.linearize import linearize
from urvm.control.vehicle_model import VehicleModel
from urvm.errors import ControllerError

__all__ = ["HinfController", "HinfDesign", "design_hinf", "discretize", "ControllerRateWarning"]

#: Thruster time constant of the paper's case study (section 4.1), s.
PAPER_THRUSTER_LAG = 0.07


class ControllerRateWarning(UserWarning):
    """The control period is too long for the actuator lag, or the controller has poles too fast for it."""


@dataclass(frozen=True)
class HinfDesign:
    """The continuous-time result of a synthesis: what to report and what to discretize.

    Attributes
    ----------
    K : control.StateSpace
        Continuous controller, input ``e = r - y`` (6), output wrench ``u`` (6).
    G : control.StateSpace
        The linear plant it was designed on.
    P : control.StateSpace
        The augmented plant.
    gamma : float
        Closed-loop H-infinity norm ``||[w_p S; w_r T]||_inf`` of the design.
    report : SynthesisReport
        Solver report of :func:`~urvm.control.hinf.hinfsyn_lmi`.
    """

    K: control.StateSpace
    G: control.StateSpace
    P: control.StateSpace
    gamma: float
    report: object

    @property
    def order(self) -> int:
        return self.K.nstates


def design_hinf(G: control.StateSpace, w_p=None, w_r=None, **lmi_options) -> HinfDesign:
    """Mixed-sensitivity H-infinity synthesis by LMIs on the linear plant ``G``.

    Parameters
    ----------
    G : control.StateSpace
        Square plant, wrench (N, N m) to pose (m, rad).
    w_p, w_r : weights, optional
        Performance and robustness weights (default: the paper's Eq. 14-15).
    **lmi_options
        Passed to :func:`~urvm.control.hinf.hinfsyn_lmi` (``solver``, ``pole_region``, ...).
    """
    from urvm.control.hinf import hinfsyn_lmi
    from urvm.control.mixsyn import mixed_sensitivity_plant, paper_weights

    if w_p is None or w_r is None:
        wp0, wr0 = paper_weights()
        w_p = wp0 if w_p is None else w_p
        w_r = wr0 if w_r is None else w_r
    P = mixed_sensitivity_plant(G, w_p, w_r)
    ny = G.noutputs
    K, _CL, gamma, report = hinfsyn_lmi(P, ny, G.ninputs, **lmi_options)
    return HinfDesign(K=K, G=G, P=P, gamma=float(gamma), report=report)


@functools.lru_cache(maxsize=16)
def _cached_design(G_arrays, lmi_items):
    G = control.StateSpace(*(np.array(m) for m in G_arrays))
    return design_hinf(G, **dict(lmi_items))


def design_hinf_cached(G, w_p=None, w_r=None, **lmi_options) -> HinfDesign:
    """:func:`design_hinf` memoized on the plant's matrices (a synthesis takes seconds).

    Only designs with the paper's weights (``w_p = w_r = None``) and hashable LMI options
    are cached; anything else is synthesized afresh.
    """
    lmi_items = tuple(sorted(lmi_options.items()))
    try:
        hash(lmi_items)
    except TypeError:
        lmi_items = None
    if w_p is not None or w_r is not None or lmi_items is None:
        return design_hinf(G, w_p, w_r, **lmi_options)
    arrays = tuple(tuple(map(tuple, np.asarray(M, dtype=float))) for M in (G.A, G.B, G.C, G.D))
    return _cached_design(arrays, lmi_items)


def discretize(K: control.StateSpace, dt: float, method: str = "tustin") -> control.StateSpace:
    """Discrete controller at period ``dt`` (``"tustin"`` by default; ``"zoh"`` also accepted).

    Tustin maps the left half-plane into the unit disc (a stable controller stays stable) and
    keeps the frequency response up to the warping ``w_d = (2/dt) tan(w dt/2)``, small well
    below the Nyquist frequency ``pi/dt``; it is the emulation method of choice for a
    controller whose output is then held (Franklin, Powell & Workman, *Digital Control of
    Dynamic Systems*, section 6.1). ZOH matches the step response instead.
    """
    if method not in ("tustin", "zoh"):
        raise ControllerError(f"method must be 'tustin' or 'zoh', got {method!r}")
    return control.c2d(K, dt, method=method)


def check_rate(K: control.StateSpace, dt: float, actuator_time_constant: float | None) -> list[str]:
    """Warnings about the control period ``dt`` for the controller ``K`` and the actuator lag."""
    msgs = []
    if actuator_time_constant is not None and actuator_time_constant > 0 and dt > actuator_time_constant:
        msgs.append(
            f"the control period dt = {dt} s is longer than the actuator_time_constant = "
            f"{actuator_time_constant} s: the thrusters follow each held command completely and the "
            "sampled loop loses the phase margin the design assumed; use dt <= actuator_time_constant"
        )
    if K.nstates:
        fastest = float(np.max(np.abs(K.poles())))
        if fastest * dt > 1.0:
            msgs.append(
                f"the controller has a pole at |s| = {fastest:.3g} rad/s, faster than 1/dt = {1 / dt:.3g} rad/s "
                f"(dt = {dt} s): the discretized controller is distorted near the Nyquist frequency; "
                "use a shorter dt or reduce the controller"
            )
    return msgs


class HinfController:
    """A discrete linear controller on the pose error, plus the hover trim.

    ``tau = tau_0 + C x + D e``, ``x+ = A x + B e``, ``e = eta_d - eta`` (the yaw error wrapped to
    (-pi, pi]). Build it with :meth:`design` (the paper's H-infinity controller) or
    :meth:`from_statespace` (any continuous or discrete linear controller).

    Attributes
    ----------
    dt : float
        Control period, s.
    K_d : control.StateSpace
        The discrete controller that runs.
    design_info : HinfDesign or None
        The synthesis (gamma, order, report), when built by :meth:`design`.
    """

    name = "hinf"

    def __init__(self, K_d: control.StateSpace, tau_0=None, eta_d=None, design_info: HinfDesign | None = None):
        if K_d.isctime():
            raise ControllerError("HinfController needs a discrete controller (use from_statespace)")
        if K_d.ninputs != 6 or K_d.noutputs != 6:
            raise ControllerError(f"the controller must have 6 inputs and 6 outputs, got {K_d.ninputs} and {K_d.noutputs}")
        self.K_d = K_d
        self.dt = float(K_d.dt)
        self._A = np.ascontiguousarray(K_d.A, dtype=float)
        self._B = np.ascontiguousarray(K_d.B, dtype=float)
        self._C = np.ascontiguousarray(K_d.C, dtype=float)
        self._D = np.ascontiguousarray(K_d.D, dtype=float)
        # One matrix product per step: [x+; u] = [[A, B], [C, D]] [x; e].
        self._ABCD = np.block([[self._A, self._B], [self._C, self._D]])
        self._n = self._A.shape[0]
        self.tau_0 = np.zeros(6) if tau_0 is None else np.asarray(tau_0, dtype=float).copy()
        self.eta_d = np.zeros(6) if eta_d is None else np.asarray(eta_d, dtype=float).copy()
        self.design_info = design_info
        self._xe = np.zeros(self._n + 6)
        self.reset()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_statespace(cls, K: control.StateSpace, dt: float, *, tau_0=None, eta_d=None, method: str = "tustin",
                        actuator_time_constant: float | None = PAPER_THRUSTER_LAG, design_info=None) -> "HinfController":
        """Run a linear controller ``u = K e`` at period ``dt`` (continuous ``K`` is discretized)."""
        if not (np.isfinite(dt) and dt > 0):
            raise ControllerError(f"dt must be a positive number of seconds, got {dt}")
        if K.isctime():
            for msg in check_rate(K, dt, actuator_time_constant):
                warnings.warn(msg, ControllerRateWarning, stacklevel=3)
            K_d = discretize(K, dt, method)
        else:
            if abs(float(K.dt) - dt) > 1e-12 * dt:
                raise ControllerError(f"the discrete controller has dt = {K.dt}, not {dt}")
            K_d = K
        return cls(K_d, tau_0=tau_0, eta_d=eta_d, design_info=design_info)

    @classmethod
    def design(
        cls,
        system,
        *,
        dt: float = 0.02,
        model: VehicleModel | None = None,
        added_mass_error: float = 0.2,
        damping_error: float = 0.2,
        w_p=None,
        w_r=None,
        method: str = "tustin",
        actuator_time_constant: float | None = PAPER_THRUSTER_LAG,
        eta_d=None,
        cache: bool = True,
        **lmi_options,
    ) -> "HinfController":
        """The paper's H-infinity station-keeping controller for ``system``.

        Parameters
        ----------
        system : System
            The plant; the controller sees only its model (``model``, or
            ``VehicleModel.from_system(system, added_mass_error, damping_error)``).
        dt : float
            Control period, s.
        w_p, w_r : weights, optional
            Default: the paper's ``10 (s + 10) / (1000 s + 1)`` and ``s^2 / 10``.
        method : {"tustin", "zoh"}
            Discretization of the controller.
        actuator_time_constant : float or None
            Thruster lag, s, for the rate check (a :class:`ControllerRateWarning` when
            ``dt`` exceeds it).
        cache : bool
            Reuse a synthesis already made in this process for the same plant and options.
        **lmi_options
            Passed to :func:`~urvm.control.hinf.hinfsyn_lmi` (e.g. ``pole_region``).

        Examples
        --------
        >>> import urvm
        >>> ctrl = HinfController.design(urvm.load_system("paper"))   # doctest: +SKIP
        >>> ctrl.design_info.order, round(ctrl.design_info.gamma, 3)   # doctest: +SKIP
        (18, 0.159)
        """
        if model is None:
            model = VehicleModel.from_system(system, added_mass_error, damping_error)
        G = linearize(model)
        info = (design_hinf_cached if cache else design_hinf)(G, w_p, w_r, **lmi_options)
        return cls.from_statespace(info.K, dt, tau_0=model.trim, eta_d=eta_d, method=method,
                                   actuator_time_constant=actuator_time_constant, design_info=info)

    # ------------------------------------------------------------------ the protocol
    def reset(self) -> None:
        self._xe[:] = 0.0

    def error(self, eta: np.ndarray) -> np.ndarray:
        """``e = eta_d - eta`` with the angle errors wrapped to (-pi, pi]."""
        e = self.eta_d - eta
        e[3:] = np.remainder(e[3:] + np.pi, 2 * np.pi) - np.pi
        return e

    def output(self, e: np.ndarray) -> np.ndarray:
        """Advance the controller by one period with the error ``e``; return ``u`` (no trim)."""
        n = self._n
        xe = self._xe
        xe[n:] = e
        out = self._ABCD @ xe
        xe[:n] = out[:n]
        return out[n:]

    def step(self, m: Measurement) -> np.ndarray:
        return self.tau_0 + self.output(self.error(m.eta))

    @property
    def state(self) -> np.ndarray:
        return self._xe[: self._n].copy()
