"""H-infinity station keeping: mixed-sensitivity LMI synthesis on the hover model, run in discrete time.

Design (the paper's sections 2.2 and 3.2-3.4):

1. the controller's model of the vehicle (:class:`~urvm.control.vehicle_model.VehicleModel`,
   20 % off by default) is linearized about hover (:func:`~urvm.control.linearize.linearize`);
2. the augmented plant of the mixed-sensitivity problem is formed with the paper's weights
   (:func:`~urvm.control.hinf.mixed_sensitivity.mixed_sensitivity_plant`, :func:`~urvm.control.hinf.mixed_sensitivity.paper_weights`);
3. the controller is synthesized by LMIs (:func:`~urvm.control.hinf.hinfsyn_lmi`), ``u = K e``
   with ``e = r - y`` (python-control's ``hinfsyn`` / lower-LFT convention, so the loop is
   negative feedback with ``r = eta_d`` and ``y = eta``);
4. the modes of ``K`` faster than ``1/dt`` are removed by singular perturbation
   (:func:`residualize_fast`), and ``K`` is discretized at the control period by the bilinear
   (Tustin) transform; :func:`sampled_loop_radius` checks the sampled loop with the lag.

At run time the controller outputs ``tau = tau_0 + u``: ``tau_0 = g(0)`` is the hover trim of
the linearization (the input about which Eq. 2 is written), ``u`` the output of the discrete
state-space controller. The same runtime runs any linear controller given as a
``control.StateSpace`` (:meth:`HinfController.from_statespace`), which the combined scheme
uses for its outer loop.
"""

from __future__ import annotations

import functools
import logging
import warnings
from dataclasses import dataclass

import numpy as np

import control

from urvm.control import statespace_pickle  # noqa: F401 - registers StateSpace pickling (designs cross processes)
from urvm.control.base import Measurement
from urvm.control.linearize import linearize
from urvm.control.vehicle_model import VehicleModel
from urvm.errors import ControllerError

__all__ = [
    "HinfController", "HinfDesign", "design_hinf", "design_hinf_cached", "discretize", "residualize_fast",
    "sampled_loop_radius", "ControllerRateWarning",
]

_log = logging.getLogger(__name__)

#: Thruster time constant of the paper's case study (section 4.1), s.
PAPER_THRUSTER_LAG = 0.07


def _finite(x) -> float | None:
    """``float(x)``, or None when it is not finite (JSON has no inf or nan)."""
    x = float(x)
    return x if np.isfinite(x) else None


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
    stored : str or None
        The design store's file it was loaded from (:mod:`urvm.control.hinf.design_store`),
        None when synthesized in this process.
    """

    K: control.StateSpace
    G: control.StateSpace
    P: control.StateSpace
    gamma: float
    report: object
    stored: str | None = None  # the store's file when loaded from it (urvm.control.hinf.design_store)

    @property
    def order(self) -> int:
        return self.K.nstates


def design_hinf(G: control.StateSpace, w_p=None, w_r=None, *, input_disturbance: bool = False, w_d=None,
                synthesis: str = "lmi", **lmi_options) -> HinfDesign:
    """Mixed-sensitivity H-infinity synthesis by LMIs on the linear plant ``G``.

    Parameters
    ----------
    G : control.StateSpace
        Square plant, wrench (N, N m) to pose (m, rad).
    w_p, w_r : weights, optional
        Performance and robustness weights (default: the paper's Eq. 14-15).
    input_disturbance : bool
        Add the input disturbance ``d`` (scaled by ``w_d``) to the exogenous inputs
        (:func:`~urvm.control.hinf.mixed_sensitivity.mixed_sensitivity_plant`); ``gamma`` is then the norm
        from ``[r; d]``. Default ``False`` (the reference alone).
    w_d : number, vector of 6 or matrix, optional
        Scaling of ``d`` in N and N m (default identity); only with ``input_disturbance``.
    synthesis : {"lmi", "riccati", "fast"}
        The synthesis route, ``hinfsyn_lmi(method=synthesis)``: the LMI reference (default)
        or the Riccati route, which reaches the same level within 1 % in a fraction of the
        time and falls back to the LMI with a note (docs/hinf.md, "The Riccati route").
        The registry key is ``gains.hinf.synthesis`` (``method`` there is the
        discretization).
    **lmi_options
        Passed to :func:`~urvm.control.hinf.hinfsyn_lmi` (``solver``, ``pole_region``, ...).
    """
    from urvm.control.hinf.synthesis import hinfsyn_lmi
    from urvm.control.hinf.mixed_sensitivity import mixed_sensitivity_plant, paper_weights

    if w_p is None or w_r is None:
        wp0, wr0 = paper_weights()
        w_p = wp0 if w_p is None else w_p
        w_r = wr0 if w_r is None else w_r
    P = mixed_sensitivity_plant(G, w_p, w_r, input_disturbance=bool(input_disturbance), w_d=w_d)
    ny = G.noutputs
    K, _CL, gamma, report = hinfsyn_lmi(P, ny, G.ninputs, method=synthesis, **lmi_options)
    return HinfDesign(K=K, G=G, P=P, gamma=float(gamma), report=report)


@functools.lru_cache(maxsize=16)
def _cached_design(G_arrays, lmi_items):
    from urvm.control.hinf import design_store

    k = design_store.key(G_arrays, lmi_items) if design_store.is_enabled() else None
    if k is not None:
        found = design_store.load(k)
        if found is not None:
            return found
    G = control.StateSpace(*(np.array(m) for m in G_arrays))
    design = design_hinf(G, **dict(lmi_items))
    if k is not None:
        design_store.save(k, design)
    return design


def design_hinf_cached(G, w_p=None, w_r=None, **lmi_options) -> HinfDesign:
    """:func:`design_hinf` memoized on the plant's matrices (a synthesis takes seconds).

    Only designs with the paper's weights (``w_p = w_r = None``) and hashable LMI options
    are cached; anything else is synthesized afresh. Within
    :func:`urvm.control.hinf.design_store.enabled` (``urvm reproduce``) the finished design is
    also kept on disk, under a key of everything it depends on, for the next process.
    """
    if lmi_options.get("w_d") is not None:
        w_d = np.asarray(lmi_options["w_d"], dtype=float)
        lmi_options = {**lmi_options, "w_d": w_d.item() if w_d.ndim == 0 else
                       tuple(w_d.tolist()) if w_d.ndim == 1 else tuple(map(tuple, w_d.tolist()))}
    if not lmi_options.get("input_disturbance", True):
        lmi_options = {k: v for k, v in lmi_options.items() if k != "input_disturbance"}  # the default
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


def residualize_fast(K: control.StateSpace, omega_max: float) -> tuple[control.StateSpace, int]:
    """Remove the modes of ``K`` faster than ``omega_max`` by singular perturbation.

    The state space is split by an ordered real Schur form into the modes with
    ``|s| <= omega_max`` and the rest, the two blocks are decoupled (Sylvester equation), and
    the fast block is replaced by its steady state ``x_f = -A_f^-1 B_f e``: the DC gain is kept
    exactly and the response below ``omega_max`` nearly so (Kokotovic, Khalil & O'Reilly,
    *Singular Perturbation Methods in Control*, ch. 1; MATLAB's ``modred(..., 'MatchDC')``).

    Returns
    -------
    (control.StateSpace, int)
        The reduced controller and the number of modes removed.
    """
    import scipy.linalg as sla

    A, B, C, D = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    n = A.shape[0]
    if n == 0:
        return K, 0
    T, Z, n_s = sla.schur(A, output="real", sort=lambda re, im: abs(complex(re, im)) <= omega_max)
    if n_s == n:
        return K, 0
    T11, T12, T22 = T[:n_s, :n_s], T[:n_s, n_s:], T[n_s:, n_s:]
    Q = sla.solve_sylvester(T11, -T22, -T12) if n_s else np.zeros((0, n - n_s))
    V = Z @ np.block([[np.eye(n_s), Q], [np.zeros((n - n_s, n_s)), np.eye(n - n_s)]])
    Vi = np.linalg.inv(V)
    Bt, Ct = Vi @ B, C @ V
    Af, Bf, Cf = T22, Bt[n_s:], Ct[:, n_s:]
    D_r = D - Cf @ np.linalg.solve(Af, Bf)
    reduced = control.StateSpace(T11, Bt[:n_s], Ct[:, :n_s], D_r)
    return reduced, n - n_s


def sampled_loop_radius(G: control.StateSpace, K_d: control.StateSpace, *, actuator_time_constant: float | None = None,
                        inner_gain: np.ndarray | None = None) -> float:
    """Spectral radius of the sampled-data loop: ``G`` held by ZOH, the lag, and ``K_d`` on ``e = -y``.

    The plant ``G`` (continuous, wrench to pose) gets a first-order actuator lag per input
    (``actuator_time_constant``, s) and is discretized exactly (ZOH) at ``K_d.dt``; an
    optional static inner feedback ``u_inner = -inner_gain x`` on G's state (the linearized
    sliding-mode loop) adds to the controller's output. Below 1: the linearized loop as it
    runs (sampled, held, lagged) is stable.
    """
    import scipy.linalg as sla

    dt = float(K_d.dt)
    A, B, C = (np.asarray(M, dtype=float) for M in (G.A, G.B, G.C))
    n, m = B.shape
    T = actuator_time_constant
    if T is not None and T > 0:
        # x_a' = (u - x_a) / T, plant driven by x_a
        Aa = np.block([[A, B], [np.zeros((m, n)), -np.eye(m) / T]])
        Ba = np.vstack([np.zeros((n, m)), np.eye(m) / T])
        Ca = np.hstack([C, np.zeros((C.shape[0], m))])
        Fx = np.hstack([np.eye(n), np.zeros((n, m))])
    else:
        Aa, Ba, Ca, Fx = A, B, C, np.eye(n)
    na = Aa.shape[0]
    E = sla.expm(np.block([[Aa, Ba], [np.zeros((m, na + m))]]) * dt)
    Ad, Bd = E[:na, :na], E[:na, na:]
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (K_d.A, K_d.B, K_d.C, K_d.D))
    nk = Ak.shape[0]
    # u = Ck xk + Dk e - Kin x,   e = -Ca xa
    Ku = -Dk @ Ca
    if inner_gain is not None:
        Ku = Ku - inner_gain @ Fx
    p = Ca.shape[0]  # explicit shapes: a static controller (nk = 0) has empty Ak, Bk, Ck
    Acl = np.block([[Ad + Bd @ Ku, Bd @ Ck.reshape(m, nk)], [-Bk.reshape(nk, p) @ Ca, Ak.reshape(nk, nk)]])
    return float(np.max(np.abs(np.linalg.eigvals(Acl))))


def check_rate(K: control.StateSpace, dt: float, actuator_time_constant: float | None) -> list[str]:
    """Warnings about the control period ``dt`` for the controller ``K`` and the actuator lag."""
    msgs = []
    if actuator_time_constant is not None and actuator_time_constant > 0 and dt > actuator_time_constant:
        msgs.append(
            f"the control period dt = {dt} s is longer than the actuator_time_constant = "
            f"{actuator_time_constant} s: the thrusters follow each held command completely and the "
            "sampled loop loses the phase margin the design assumed; use dt <= actuator_time_constant"
        )
    return msgs


class HinfController:
    """A discrete linear controller on the pose error, plus the hover trim.

    ``tau = tau_0 + C x + D e``, ``x+ = A x + B e``, ``e = eta_d - eta`` (the yaw error wrapped to
    [-pi, pi)). Build it with :meth:`design` (the paper's H-infinity controller) or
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
        self.residualized_modes = 0
        self.loop_radius = None
        self.reset()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_statespace(cls, K: control.StateSpace, dt: float, *, tau_0=None, eta_d=None, method: str = "tustin",
                        actuator_time_constant: float | None = PAPER_THRUSTER_LAG, fast_modes: str = "residualize",
                        design_info=None) -> "HinfController":
        """Run a linear controller ``u = K e`` at period ``dt`` (a continuous ``K`` is discretized).

        Parameters
        ----------
        K : control.StateSpace
            Continuous or discrete controller, 6 inputs ``e`` (m, rad), 6 outputs (N, N m).
        dt : float
            Control period, s.
        method : {"tustin", "zoh"}
            Discretization (:func:`discretize`).
        actuator_time_constant : float or None
            Thruster lag, s: a :class:`ControllerRateWarning` when ``dt`` exceeds it.
        fast_modes : {"residualize", "keep"}
            What to do with the modes of ``K`` faster than ``1/dt`` (which a discretization
            at ``dt`` cannot represent: Tustin folds them near ``z = -1``): remove them by
            :func:`residualize_fast` (default; ``residualized_modes`` says how many, and the
            ``urvm.control.hinf.controller`` logger at INFO level), or keep them (with a
            :class:`ControllerRateWarning`).
        """
        if not (np.isfinite(dt) and dt > 0):
            raise ControllerError(f"dt must be a positive number of seconds, got {dt}")
        if fast_modes not in ("residualize", "keep"):
            raise ControllerError(f"fast_modes must be 'residualize' or 'keep', got {fast_modes!r}")
        for msg in check_rate(K, dt, actuator_time_constant):
            warnings.warn(msg, ControllerRateWarning, stacklevel=3)
        removed = 0
        if K.isctime():
            if K.nstates:
                fastest = float(np.max(np.abs(K.poles())))
                if fastest * dt > 1.0:
                    if fast_modes == "residualize":
                        K, removed = residualize_fast(K, 1.0 / dt)
                        _log.info(
                            "the controller had %d modes faster than 1/dt = %.3g rad/s (the fastest at %.3g rad/s, "
                            "dt = %g s); they were residualized (DC gain kept)", removed, 1 / dt, fastest, dt,
                        )
                    else:
                        warnings.warn(
                            f"the controller has a pole at |s| = {fastest:.3g} rad/s, faster than 1/dt = {1 / dt:.3g} "
                            f"rad/s (dt = {dt} s): the discrete controller is distorted near the Nyquist frequency",
                            ControllerRateWarning, stacklevel=3,
                        )
            K_d = discretize(K, dt, method)
        else:
            if abs(float(K.dt) - dt) > 1e-12 * dt:
                raise ControllerError(f"the discrete controller has dt = {K.dt}, not {dt}")
            K_d = K
        ctrl = cls(K_d, tau_0=tau_0, eta_d=eta_d, design_info=design_info)
        ctrl.residualized_modes = removed
        return ctrl

    @classmethod
    def design(
        cls,
        model,
        *,
        dt: float = 0.02,
        w_p=None,
        w_r=None,
        method: str = "tustin",
        actuator_time_constant: float | None = PAPER_THRUSTER_LAG,
        eta_d=None,
        fast_modes: str = "residualize",
        cache: bool = True,
        **lmi_options,
    ) -> "HinfController":
        """The paper's H-infinity station-keeping controller designed on ``model``.

        Parameters
        ----------
        model : VehicleModel or System
            The controller's finished model of the plant (a System is turned into
            ``VehicleModel.from_system(model)``), e.g. ``plant.scaled(added_mass=1.2,
            damping=1.2)`` for the paper's 20 % error.
        dt : float
            Control period, s.
        w_p, w_r : weights, optional
            Default: the paper's ``10 (s + 10) / (1000 s + 1)`` and ``s^2 / 10``.
        method : {"tustin", "zoh"}
            Discretization of the controller.
        actuator_time_constant : float or None
            Thruster lag, s: the rate check (a :class:`ControllerRateWarning` when ``dt``
            exceeds it) and the sampled-loop check (``loop_radius``).
        fast_modes : {"residualize", "keep"}
            Modes of the synthesized controller faster than ``1/dt``
            (:meth:`from_statespace`).
        cache : bool
            Reuse a synthesis already made in this process for the same plant and options.
        **lmi_options
            ``input_disturbance``, ``w_d`` (the input-disturbance channel of
            :func:`design_hinf`) and ``synthesis`` (``"lmi"`` or ``"fast"``); the rest is passed to :func:`~urvm.control.hinf.hinfsyn_lmi`
            (e.g. ``pole_region``).

        Returns
        -------
        HinfController
            With ``design_info`` (gamma, order, report), ``loop_radius`` (spectral radius of
            the linearized sampled-data loop with the lag; a :class:`ControllerRateWarning`
            when it is not below 1) and ``residualized_modes``.

        Examples
        --------
        >>> import urvm
        >>> ctrl = HinfController.design(urvm.load_system("paper").scaled(added_mass=1.2, damping=1.2))  # doctest: +SKIP
        >>> ctrl.design_info.order, round(ctrl.design_info.gamma, 3)   # doctest: +SKIP
        (18, 0.159)
        """
        if not isinstance(model, VehicleModel):
            model = VehicleModel.from_system(model)
        G = linearize(model)
        info = (design_hinf_cached if cache else design_hinf)(G, w_p, w_r, **lmi_options)
        ctrl = cls.from_statespace(info.K, dt, tau_0=model.trim, eta_d=eta_d, method=method,
                                   actuator_time_constant=actuator_time_constant, fast_modes=fast_modes,
                                   design_info=info)
        ctrl.loop_radius = sampled_loop_radius(G, ctrl.K_d, actuator_time_constant=actuator_time_constant)
        if ctrl.loop_radius >= 1.0:
            warnings.warn(
                f"the sampled loop of the linearized vehicle with this controller at dt = {dt} s is unstable "
                f"(spectral radius {ctrl.loop_radius:.6f}); shorten dt", ControllerRateWarning, stacklevel=2,
            )
        return ctrl

    # ------------------------------------------------------------------ the protocol
    def design_report(self) -> dict:
        """What was designed: ``kind`` ``"hinf"``; ``gamma`` and ``order`` of the synthesis (None
        when built by :meth:`from_statespace` from a given controller) with the solver's
        ``gamma_opt``, ``max_pole_real`` (the slowest closed-loop pole), ``solver`` and
        ``total_time`` (s); ``synthesis`` (and ``synthesis_note``) when the Riccati route was
        asked; ``running_order`` (states of the discrete controller that runs),
        ``residualized_modes``, ``loop_radius`` and ``dt``. Non-finite numbers are None."""
        out = {"kind": "hinf", "gamma": None, "order": None}
        info = self.design_info
        if info is not None:
            out["gamma"], out["order"] = _finite(info.gamma), int(info.order)
            if getattr(info, "stored", None):
                out["design_store"] = "loaded"  # the same synthesis, done by an earlier process
            for key in ("gamma_opt", "max_pole_real", "solver", "total_time"):
                val = getattr(info.report, key, None)
                if val is not None:
                    out[key] = val if isinstance(val, str) else _finite(val)
            # The synthesis route, only when it is not the default LMI (so that the default
            # report is unchanged).
            method = getattr(info.report, "method", "lmi")
            note = getattr(info.report, "method_note", None)
            if method != "lmi" or note is not None:
                out["synthesis"] = method
                if note is not None:
                    out["synthesis_note"] = note
        out["running_order"] = int(self.K_d.nstates)
        out["residualized_modes"] = int(self.residualized_modes)
        out["loop_radius"] = None if self.loop_radius is None else _finite(self.loop_radius)
        out["dt"] = self.dt
        return out

    def reset(self) -> None:
        self._xe[:] = 0.0

    def error(self, eta: np.ndarray) -> np.ndarray:
        """``e = eta_d - eta`` with the angle errors wrapped to [-pi, pi) (NumPy's modulo: an
        error of exactly pi is -pi)."""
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
