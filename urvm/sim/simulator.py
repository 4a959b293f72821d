"""The closed-loop simulator: plant + actuators + an optional controller, integrated together.

Integration is a Runge-Kutta-Munthe-Kaas scheme of order 4 on the configuration manifold:
the configuration is ``q0 ⊕ δ`` (Pinocchio's ``integrate``, the SE(3) exponential for the
free flyer), the stages integrate ``δ' = dexp⁻¹_δ(v)`` with Pinocchio's ``dIntegrate``, so the
quaternion stays a unit quaternion to machine precision and no Euler angle is integrated.
Velocities and actuator states are Euclidean and take the classical RK4 weights.

The controller runs at its own period (a multiple of the integration step); its output is held
between steps (zero-order hold).
"""

from __future__ import annotations

import math
import os
import time
import warnings
from typing import Callable

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dgesv

from urvm.actuators.thrusters import WrenchActuator
from urvm.control.base import Controller, Measurement
from urvm.errors import SimulationError
from urvm.sim.common import (  # noqa: F401  (re-exported: the simulator's names)
    MAX_ANGULAR_SPEED,
    MAX_DISTANCE,
    MAX_LINEAR_SPEED,
    PilotSchedule,
    _check_state,
    control_every,
    run_info,
)
from urvm.sim.result import Result
from urvm.spatial import euler_zyx

ARG1 = pin.ArgumentPosition.ARG1

ENGINES = ("python", "compiled")

#: Largest result a run may allocate, GiB, unless the environment variable URVM_MAX_RUN_GIB says otherwise.
DEFAULT_MAX_RUN_GIB = 2.0


def max_run_bytes() -> int:
    """The memory limit of one run's result, bytes: ``URVM_MAX_RUN_GIB`` (GiB) or 2 GiB."""
    text = os.environ.get("URVM_MAX_RUN_GIB")
    if text is None:
        return int(DEFAULT_MAX_RUN_GIB * 2**30)
    try:
        gib = float(text)
    except ValueError:
        gib = float("nan")
    if not (math.isfinite(gib) and gib > 0):
        raise SimulationError(f"URVM_MAX_RUN_GIB must be a positive number of GiB, got {text!r}")
    return int(gib * 2**30)


def result_bytes(n_records: int, system, n_actuator: int) -> int:
    """Bytes of a result of ``n_records`` samples: float64 ``t, q, v, tau_joint, wrench_cmd,
    wrench_body, actuator_state, junction_wrenches`` (:class:`urvm.sim.result.Result`)."""
    per_sample = 1 + system.nq + system.nv + system.n_joints + 6 + 6 + n_actuator + 6 * len(system.arms)
    return 8 * per_sample * int(n_records)


def check_run_size(system, duration: float, dt: float, record_every: int = 1, n_actuator: int = 6) -> int:
    """The number of steps of a run, after refusing one whose result would not fit the memory limit.

    Raises
    ------
    SimulationError
        ``duration`` or ``dt`` not a positive finite number, or a result larger than
        :func:`max_run_bytes` (named with the estimate, before anything is allocated).
    """
    for name, value in (("duration", duration), ("dt", dt)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise SimulationError(f"{name} must be a positive finite number of seconds, got {value}")
    if not (isinstance(record_every, int) and record_every >= 1):
        raise SimulationError(f"record_every must be an integer >= 1, got {record_every}")
    ratio = duration / dt
    if not (math.isfinite(ratio) and ratio <= 1e15):
        raise SimulationError(f"duration / dt = {ratio:.3g} steps: too many to count")
    n_steps = round(ratio)  # 0 when dt > 2 duration: the result is the initial state (a Scenario warns first)
    need, limit = result_bytes(n_steps // record_every + 1, system, n_actuator), max_run_bytes()
    if need > limit:
        raise SimulationError(
            f"duration {duration:g} s at dt {dt:g} s (record_every {record_every}) is {n_steps:.3g} steps, a result of "
            f"{need / 2**30:.3g} GiB, above the limit of {limit / 2**30:.3g} GiB: shorten the run, raise record_every, "
            "or set URVM_MAX_RUN_GIB")
    return int(n_steps)


def _as_function(value, size: int, name: str) -> Callable[[float], np.ndarray]:
    if value is None:
        zero = np.zeros(size)
        return lambda t: zero
    if callable(value):
        return value
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise SimulationError(f"{name} must have {size} values, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise SimulationError(f"{name} must be finite numbers, got {np.array2string(arr, precision=4)}")
    return lambda t: arr


class _Integrator:
    """RKMK4 step of ``(q, v, x)`` with ``v' = a(q, v, x)`` and ``x' = g(x)``."""

    def __init__(self, system, accel, act_deriv):
        self.model = system.model
        self.accel = accel
        self.act_deriv = act_deriv
        self.nv = system.model.nv

    def _tangent(self, q0, delta, v):
        """``δ'`` from the velocity at ``q0 ⊕ δ``: solve ``dIntegrate(q0, δ) δ' = v``."""
        Jd = pin.dIntegrate(self.model, q0, delta, ARG1)
        out = v.copy()
        out[:6] = dgesv(Jd[:6, :6], v[:6])[2]
        return out

    def step(self, q0, v0, x0, h, t0=0.0, a1=None):
        """One step from time ``t0``; ``a1`` is the acceleration at the start when the caller has it already."""
        integ, model = pin.integrate, self.model
        hh, h6 = 0.5 * h, h / 6.0
        if a1 is None:
            a1 = self.accel(q0, v0, x0, t0)
        x1 = self.act_deriv(x0)
        K1 = v0
        d2 = hh * K1
        q2, v2, x2 = integ(model, q0, d2), v0 + hh * a1, x0 + hh * x1
        a2, xd2 = self.accel(q2, v2, x2, t0 + hh), self.act_deriv(x2)
        K2 = self._tangent(q0, d2, v2)
        d3 = hh * K2
        q3, v3, x3 = integ(model, q0, d3), v0 + hh * a2, x0 + hh * xd2
        a3, xd3 = self.accel(q3, v3, x3, t0 + hh), self.act_deriv(x3)
        K3 = self._tangent(q0, d3, v3)
        d4 = h * K3
        q4, v4, x4 = integ(model, q0, d4), v0 + h * a3, x0 + h * xd3
        a4, xd4 = self.accel(q4, v4, x4, t0 + h), self.act_deriv(x4)
        K4 = self._tangent(q0, d4, v4)
        # the classical weights 1/6 (1, 2, 2, 1)
        q = integ(model, q0, h6 * (K1 + K4 + 2.0 * (K2 + K3)))
        v = v0 + h6 * (a1 + a4 + 2.0 * (a2 + a3))
        x = x0 + h6 * (x1 + xd4 + 2.0 * (xd2 + xd3))
        return q, v, x


def measure(t, q, v, tau_joint) -> Measurement:
    """The exact measurement of a state."""
    px, py, pz, x, y, z, w = q[:7].tolist()
    eta = np.array((px, py, pz) + euler_zyx(x, y, z, w))
    return Measurement(t=t, q=q, v=v, eta=eta, nu=v[:6], tau_joint=tau_joint)


def simulate(
    system,
    duration: float,
    *,
    dt: float = 0.02,
    controller: Controller | None = None,
    actuator=None,
    joint_torque=None,
    wrench_cmd=None,
    disturbance=None,
    joint_motion=None,
    q0=None,
    v0=None,
    record_every: int = 1,
    progress: Callable[[float, float], None] | None = None,
    callback: Callable[[float, np.ndarray, np.ndarray], None] | None = None,
    meta: dict | None = None,
    timeout_s: float | None = None,
    engine: str = "python",
) -> Result:
    """Simulate the system for ``duration`` seconds.

    Parameters
    ----------
    system : System
        The plant (its own, true parameters).
    duration : float
        Simulated time, s.
    dt : float
        Integration step, s (RKMK4). The controller period must be a multiple of it.
    controller : Controller, optional
        Closed loop: the controller's commanded wrench goes through ``actuator``.
    actuator : WrenchActuator or ThrusterArray, optional
        Default: the paper's body wrench at the centre of mass with a 0.07 s lag.
    joint_torque : callable ``t -> (nj,)`` or (nj,) array, optional
        Torques of the arm joints (the pilot's command), N m.
    wrench_cmd : callable ``t -> (6,)`` or (6,) array, optional
        Open-loop body-wrench command when there is no controller.
    disturbance : callable ``(t, q, v) -> (6,)``, optional
        An extra body wrench on the vehicle (e.g. a tether), body frame about the body origin.
    joint_motion : callable ``t -> (q_j, qd_j, qdd_j)``, optional
        Prescribed arm motion (e.g. a logged trajectory): the joints follow it exactly and the
        free vehicle responds through the coupled dynamics
        (:meth:`System.forward_dynamics_prescribed`); ``joint_torque`` is then ignored and the
        torques the motion needs are recorded in ``tau_joint``.
    q0, v0 : arrays, optional
        Initial state (default: neutral configuration, at rest).
    record_every : int
        Keep every k-th step in the result.
    progress : callable ``(t, duration)``, optional
        Called about a hundred times during the run.
    callback : callable ``(t, q, v)``, optional
        Called at every recorded step (e.g. a live viewer).
    timeout_s : float, optional
        Wall-clock budget of the run, s: past it the run stops with a :class:`SimulationError`
        that says how far it got (a campaign then records the run as failed and goes on).
        Checked every step; a single step that never returns is not interrupted.
    engine : {"python", "compiled"}
        ``"python"`` (the default): this loop, Pinocchio and the compiled kernels called step by
        step. ``"compiled"``: the whole loop in compiled code (:mod:`urvm.sim.compiled`, equal
        to this one to round-off; its kernels compile on first use). A simulation the compiled
        engine cannot run (:func:`urvm.sim.compiled.unsupported`) runs here, with a
        ``RuntimeWarning`` that names the controller and the reason.
    """
    if timeout_s is not None and not timeout_s > 0:
        raise SimulationError(f"timeout_s must be a positive number of seconds, got {timeout_s}")
    nv, nj = system.nv, system.n_joints
    actuator_given = actuator
    actuator = actuator if actuator is not None else WrenchActuator()
    tau_fn = _as_function(joint_torque, nj, "joint_torque")
    wrench_fn = _as_function(wrench_cmd, 6, "wrench_cmd")
    q = system.neutral() if q0 is None else np.array(q0, dtype=float)
    v = np.zeros(nv) if v0 is None else np.array(v0, dtype=float)
    x = actuator.initial_state()
    n_steps = check_run_size(system, duration, dt, record_every, actuator.n)
    for name, value in (("q0", q), ("v0", v)):
        if not np.all(np.isfinite(value)):
            raise SimulationError(f"the initial state {name} is not finite: {np.array2string(value, precision=4)}")
    if engine not in ENGINES:
        raise SimulationError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    note = None
    if engine == "compiled":
        from urvm.sim import compiled

        reason = compiled.unsupported(system, controller=controller, actuator=actuator_given, joint_torque=joint_torque,
                                      wrench_cmd=wrench_cmd, disturbance=disturbance, joint_motion=joint_motion)
        if reason is None:
            return compiled.simulate_compiled(
                system, duration, dt=dt, controller=controller, actuator=actuator_given, joint_torque=joint_torque,
                wrench_cmd=wrench_cmd, disturbance=disturbance, q0=q0, v0=v0, record_every=record_every,
                progress=progress, callback=callback, meta=meta, timeout_s=timeout_s)
        name = "none" if controller is None else getattr(controller, "name", type(controller).__name__)
        note = f"the compiled engine cannot run controller {name} ({reason}); it runs on the python loop"
        warnings.warn(f"urvm: {note}", RuntimeWarning, stacklevel=2)
    ctrl_every = control_every(controller, dt)

    hold = {"command": actuator.command(np.zeros(6)), "wrench_cmd": np.zeros(6), "tau": tau_fn(0.0), "tau_needed": np.zeros(nj)}
    tau = np.zeros(nv)

    def accel(qs, vs, xs, ts):
        tau[:6] = actuator.wrench(xs)
        if disturbance is not None:
            tau[:6] += disturbance(ts, qs, vs)
        if joint_motion is not None:
            qj, qdj, qddj = joint_motion(ts)
            qs[7:], vs[6:] = qj, qdj
            qdd, hold["tau_needed"] = system.forward_dynamics_prescribed(qs, vs, qddj, tau[:6])
            return qdd
        tau[6:] = tau_fn(ts)  # evaluated at the stage time: a smooth torque keeps 4th order
        return system.forward_dynamics(qs, vs, tau)

    def act_deriv(xs):
        return actuator.derivative(xs, hold["command"])

    integrator = _Integrator(system, accel, act_deriv)
    n_rec = n_steps // record_every + 1
    rec = {
        "t": np.zeros(n_rec), "q": np.zeros((n_rec, system.nq)), "v": np.zeros((n_rec, nv)),
        "tau_joint": np.zeros((n_rec, nj)), "wrench_cmd": np.zeros((n_rec, 6)), "wrench_body": np.zeros((n_rec, 6)),
        "actuator_state": np.zeros((n_rec, actuator.n)), "junction_wrenches": np.zeros((n_rec, len(system.arms), 6)),
    }

    def record(i, t):
        # the acceleration at this state: computed already when the controller's measurement
        # needed the prescribed motion's torques (the same inputs), else now
        qdd = start["a"] if start["a"] is not None else accel(q, v, x, t)
        start["a"] = qdd
        if joint_motion is not None:
            hold["tau"] = hold["tau_needed"]
        rec["t"][i], rec["q"][i], rec["v"][i] = t, q, v
        rec["tau_joint"][i] = hold["tau"]
        rec["wrench_cmd"][i] = hold["wrench_cmd"]
        rec["wrench_body"][i] = actuator.wrench(x)
        rec["actuator_state"][i] = x
        if system.arms:
            rec["junction_wrenches"][i] = system.junction_wrenches(q, v, qdd)
        if callback is not None:
            callback(t, q, v)

    start = {"a": None}  # acceleration at the current state, when record() computed it
    if hasattr(system, "warm_up"):
        system.warm_up()  # compiled kernels loaded (or compiled) before the clock starts
    wall0 = time.perf_counter()
    deadline = math.inf if timeout_s is None else wall0 + timeout_s
    progress_every = max(1, n_steps // 100)
    i_rec = 0
    for k in range(n_steps + 1):
        t = k * dt
        if joint_motion is None:
            hold["tau"] = np.asarray(tau_fn(t), dtype=float)
        else:
            qj, qdj, _ = joint_motion(t)
            q[7:], v[6:] = qj, qdj
            if controller is not None and k % ctrl_every == 0:
                # the controller measures the torques the motion needs now (not the pilot's, which
                # joint_motion overrides, nor a hold from an earlier step)
                start["a"] = accel(q, v, x, t)
                hold["tau"] = hold["tau_needed"]
        if k % ctrl_every == 0:
            if controller is not None:
                w = np.asarray(controller.step(measure(t, q, v, hold["tau"])), dtype=float)
            else:
                w = np.asarray(wrench_fn(t), dtype=float)
            if w.shape != (6,) or not (math.isfinite(w.sum()) or np.all(np.isfinite(w))):
                raise SimulationError(f"the commanded wrench at t = {t:.4f} s is not six finite numbers: {w}", time=t)
            hold["wrench_cmd"] = w
            hold["command"] = actuator.command(w)
        if k % record_every == 0:
            record(i_rec, t)
            i_rec += 1
        if k == n_steps:
            break
        q, v, x = integrator.step(q, v, x, dt, t, start["a"])
        start["a"] = None
        _check_state(t + dt, q, v, nj)
        if time.perf_counter() > deadline:
            raise SimulationError(
                f"the run exceeded its time budget of {timeout_s:g} s of wall clock at t = {t + dt:.4f} s "
                f"of {duration:g} s simulated", time=t + dt, state=(q, v))
        if progress is not None and k % progress_every == 0:
            progress(t, duration)
    wall = time.perf_counter() - wall0
    if progress is not None:
        progress(duration, duration)
    info = run_info(system, dt, duration, controller, actuator, wall, "python")
    if note is not None:
        info["engine_note"] = note
    info.update(meta or {})
    return Result(**{k: val[:i_rec] for k, val in rec.items()}, meta=info)
