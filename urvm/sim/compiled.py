"""The compiled closed-loop engine: :func:`simulate` with ``engine="compiled"``, and batches.

The whole step of :func:`urvm.sim.simulator.simulate` (RKMK4 on the manifold, the plant, the
actuator and the controller) runs in compiled code (:mod:`urvm.sim._loop_kernel`, numba); the
recording is preallocated here and filled by the kernel, which runs blocks of steps and returns
to Python between them only for the progress callback, the wall-clock budget and a live
``callback``. The plant's right-hand side is the articulated-body algorithm with added mass of
the plant's own :class:`~urvm.dynamics.articulated.CouplingPredictor` (equal to the plant's
Pinocchio path to 1e-13), so a run equals the Python loop's to round-off:
``tests/test_compiled_loop.py`` holds the two engines equal to 1e-9 over the paper's 60 s runs.

What the engine runs (anything else falls back to the Python loop with a warning that names
the controller and the reason, :func:`unsupported`):

* controllers: none (or an open-loop constant ``wrench_cmd``), :class:`SlidingModeController`
  (its compiled step's case: diagonal ``upsilon``, diagonal quadratic damping),
  :class:`HinfController`, :class:`CombinedController` of the two, each optionally wrapped in
  :class:`CouplingFeedforward` and in :class:`~urvm.sim.run.StationTracking` (a scenario's
  waypoints);
* actuators: :class:`WrenchActuator` and :class:`ThrusterArray`;
* inputs: a constant ``joint_torque`` or a :class:`~urvm.sim.simulator.PilotSchedule`, the
  scenario's :class:`~urvm.sim.run.TetherDisturbance`, the water current (it is in the
  plant's constants); not a general callable, nor ``joint_motion``;
* systems: a free-flyer vehicle with revolute and prismatic joints (one configuration value
  per velocity).

The kernels compile on the first call that asks for this engine (about a minute on a loaded
two-core machine, once; numba caches them beside the source like urvm's other kernels) and
never at ``import urvm``.

Batches: :func:`simulate_batch` runs N runs of one system in one call, in parallel over the
cores (a thread per core; the compiled step releases the interpreter lock), and each equals its
single run bit for bit.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from urvm.errors import SimulationError

__all__ = ["BatchRun", "simulate_batch", "simulate_compiled", "unsupported", "warm_up"]

_kernel = None


def _loop_kernel():
    """The kernels' module, imported (and compiled or loaded from numba's cache) on first use."""
    global _kernel
    if _kernel is None:
        import urvm.sim._loop_kernel as module

        _invalidate_if_stale(module)
        _kernel = module
    return _kernel


def _invalidate_if_stale(module) -> None:
    """Numba's cache of a kernel checks its own file only, not the files of the kernels it calls
    (``_aba_kernel.py``, ``_smc_kernel.py``): a stamp of those sources beside the loop kernels'
    cache, and the loop kernels' cache flushed (so recompiled) when it does not match."""
    import hashlib
    from pathlib import Path

    import urvm.control._smc_kernel as smc_kernel
    import urvm.dynamics._aba_kernel as aba_kernel

    digest = hashlib.sha256(b"".join(Path(m.__file__).read_bytes() for m in (aba_kernel, smc_kernel))).hexdigest()
    try:
        stamp = Path(module.run_block._cache._cache_path) / "_loop_kernel.deps"
    except AttributeError:  # another numba: nothing to check against
        return
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    for obj in vars(module).values():
        cache = getattr(obj, "_cache", None)
        if cache is not None and hasattr(cache, "flush"):
            cache.flush()
    try:
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only cache: numba has none there either
        pass


def _notice(text: str) -> None:
    """The compile line, to whoever hears the dynamics kernels' (a study's progress line, else
    stderr: :func:`urvm.dynamics.articulated.compile_notices`)."""
    from urvm.dynamics import articulated

    articulated._notice(text)


def kernels_cached() -> bool:
    """Whether numba's cache holds the closed-loop kernel (else its first use compiles it)."""
    return _cached(_loop_kernel().run_block)


def _cached(dispatcher) -> bool:
    from urvm.dynamics.articulated import dispatcher_cached

    return dispatcher_cached(dispatcher)


# ------------------------------------------------------------------------------ what the kernel gets
def _f(a, shape=None) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=float)
    return a if shape is None else a.reshape(shape)


def _dummy_smc():
    z6, z66 = np.zeros(6), np.zeros((6, 6))
    return (z6, z6.copy(), z66, z66.copy(), np.zeros((1, 6)), np.zeros(1), np.zeros((1, 36)), z66.copy(), np.zeros(8), np.zeros(3))


@dataclass
class _ControllerPlan:
    kind: int = -1  # -1: open loop (no controller)
    smc: tuple = field(default_factory=_dummy_smc)
    ABCD: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))
    eta_d: np.ndarray = field(default_factory=lambda: np.zeros(6))
    tau_0: np.ndarray = field(default_factory=lambda: np.zeros(6))
    xe: np.ndarray = field(default_factory=lambda: np.zeros(6))
    outer_every: int = 1
    ff_model: tuple | None = None
    combined: object = None
    station: np.ndarray | None = None  # StationTracking's schedule: rows [t_from, eta_ref]


def _plan_smc(smc):
    if smc._kernel is None:
        raise _Unsupported("its sliding-mode step has no compiled case (a full upsilon or quadratic damping block)")
    return tuple(_f(a) for a in smc._kernel_args)


def _plan_controller(controller, dt: float, wrench_cmd) -> _ControllerPlan:
    from urvm.control.combined import CombinedController
    from urvm.control.feedforward import CouplingFeedforward
    from urvm.control.hinf.controller import HinfController
    from urvm.control.registry import ZeroController
    from urvm.control.smc import SlidingModeController

    plan = _ControllerPlan()
    if controller is None:
        if wrench_cmd is not None and callable(wrench_cmd):
            raise _Unsupported("a wrench_cmd given as a function of time")
        return plan
    c = controller
    if _is(c, "urvm.sim.run", "StationTracking"):  # by name: the runner imports the simulator, which imports this
        plan.station = _station_rows(c.reference)
        c = c.controller
    if type(c) is CouplingFeedforward:
        plan.ff_model = c._predictor._args
        c = c.controller
    if type(c) is ZeroController:
        plan.kind = 0
    elif type(c) is SlidingModeController:
        plan.kind, plan.smc = 1, _plan_smc(c)
    elif type(c) is HinfController:
        plan.kind = 2
        plan.ABCD, plan.eta_d, plan.tau_0, plan.xe = _f(c._ABCD), _f(c.eta_d), _f(c.tau_0), c._xe
    elif type(c) is CombinedController and type(c.inner) is SlidingModeController and type(c.outer) is HinfController:
        plan.kind, plan.smc = 3, _plan_smc(c.inner)
        o = c.outer
        plan.ABCD, plan.eta_d, plan.tau_0, plan.xe = _f(o._ABCD), _f(o.eta_d), _f(o.tau_0), o._xe
        plan.outer_every = int(c._every)
        plan.combined = c
    else:
        raise _Unsupported(f"the compiled engine has no {type(c).__name__}")
    return plan


class _Unsupported(Exception):
    pass


def _is(obj, module: str, name: str) -> bool:
    """Whether ``obj``'s class is exactly ``module.name`` (not a subclass, which may behave otherwise)."""
    return type(obj).__module__ == module and type(obj).__qualname__ == name


def _station_rows(reference) -> np.ndarray:
    """The schedule of a StationTracking whose reference is a scenario's ``reference`` method."""
    from urvm.sim.scenario import Scenario

    scenario = getattr(reference, "__self__", None)
    if not (isinstance(scenario, Scenario) and getattr(reference, "__func__", None) is Scenario.reference):
        raise _Unsupported("a StationTracking whose reference is not a scenario's station schedule")
    rows = [[-math.inf, *scenario.initial.eta]] + [[w.t, *w.eta] for w in scenario.waypoints]
    return _f(rows)


def _plan_actuator(actuator):
    from urvm.actuators.thrusters import ThrusterArray, WrenchActuator

    if type(actuator) is WrenchActuator:
        eye = np.eye(6)
        return (0, eye, _f(actuator._rate), _f(actuator.max_wrench), eye.copy(), np.zeros(6), np.zeros(6))
    if type(actuator) is ThrusterArray:
        return (1, _f(actuator.B), _f(actuator.time_constant), np.zeros(6), _f(actuator.B_pinv), _f(actuator.f_min),
                _f(actuator.f_max))
    raise _Unsupported(f"the compiled engine has no actuator {type(actuator).__name__}")


def _plan_pilot(joint_torque, nj: int) -> np.ndarray:
    """Rows ``[start, stop, torque]`` of the kernel's pilot schedule."""
    from urvm.sim.common import PilotSchedule

    if joint_torque is None:
        return np.zeros((0, 2 + nj))
    if isinstance(joint_torque, PilotSchedule):
        return _f(joint_torque.rows(nj))
    if callable(joint_torque):
        raise _Unsupported("a joint_torque given as a general function of time (a PilotSchedule is compiled)")
    arr = np.asarray(joint_torque, dtype=float)
    if arr.shape != (nj,):
        raise SimulationError(f"joint_torque must have {nj} values, got shape {arr.shape}")
    return _f(np.concatenate([[-math.inf, math.inf], arr])[None, :])


def _plan_disturbance(disturbance):
    if disturbance is None:
        return False, np.zeros(11), np.zeros((2, 3))
    if not _is(disturbance, "urvm.sim.run", "TetherDisturbance"):
        raise _Unsupported(f"a disturbance {type(disturbance).__name__} (the scenario's TetherDisturbance is compiled)")
    d = disturbance
    tether = np.concatenate([d.attach_B, d.tension_N, [d.k], d.anchor_N, [d.h]])
    return True, _f(tether), _f(d.gust)


def _plan_system(system):
    model = system.model
    if model.nq != model.nv + 1:
        raise _Unsupported(f"system '{system.name}' has a joint with more than one configuration value")
    try:
        predictor = system.predictor()
    except Exception as exc:  # a joint type the compiled recursions lack (ModelError)
        raise _Unsupported(str(exc)) from None
    return predictor._args


def unsupported(system, *, controller=None, actuator=None, joint_torque=None, wrench_cmd=None, disturbance=None,
                joint_motion=None) -> str | None:
    """Why the compiled engine cannot run this simulation, or None when it can."""
    try:
        _plan_all(system, controller, actuator, joint_torque, wrench_cmd, disturbance, joint_motion, 0.02)
    except _Unsupported as exc:
        return str(exc)
    return None


def _plan_all(system, controller, actuator, joint_torque, wrench_cmd, disturbance, joint_motion, dt):
    from urvm.actuators.thrusters import WrenchActuator

    if joint_motion is not None:
        raise _Unsupported("a prescribed joint_motion")
    plant = _plan_system(system)
    act = _plan_actuator(actuator if actuator is not None else WrenchActuator())
    pilot = _plan_pilot(joint_torque, system.n_joints)
    dist = _plan_disturbance(disturbance)
    ctrl = _plan_controller(controller, dt, wrench_cmd)
    return plant, act, pilot, dist, ctrl


def _controller_name(controller) -> str:
    return "none" if controller is None else getattr(controller, "name", type(controller).__name__)


# ------------------------------------------------------------------------------ one run
def warm_up() -> float:
    """Compile (or load from numba's cache) the loop kernels now; returns the seconds it took.

    The first call after installing compiles them (tens of seconds; a line on stderr says so),
    later processes load them from the cache in a fraction of a second.
    """
    import urvm

    t0 = time.perf_counter()
    system = urvm.load_system("paper")
    simulate_compiled(system, 0.04, dt=0.02, joint_torque=np.zeros(system.n_joints))
    return time.perf_counter() - t0


def simulate_compiled(system, duration: float, *, dt: float = 0.02, controller=None, actuator=None, joint_torque=None,
                      wrench_cmd=None, disturbance=None, joint_motion=None, q0=None, v0=None, record_every: int = 1,
                      progress=None, callback=None, meta=None, timeout_s=None, _plan=None):
    """:func:`urvm.sim.simulator.simulate` on the compiled engine (same parameters, same Result).

    Raises
    ------
    SimulationError
        As the Python loop: bad arguments, a non-finite command, a state outside the physical
        bounds, the wall-clock budget; and when the engine cannot run this simulation
        (:func:`unsupported`; :func:`simulate` falls back to the Python loop instead).
    """
    from urvm.actuators.thrusters import WrenchActuator
    from urvm.sim.result import Result
    from urvm.sim.common import _check_state, control_every, run_info

    if duration <= 0 or dt <= 0:
        raise SimulationError(f"duration and dt must be positive (got {duration}, {dt})")
    if timeout_s is not None and not timeout_s > 0:
        raise SimulationError(f"timeout_s must be a positive number of seconds, got {timeout_s}")
    actuator = actuator if actuator is not None else WrenchActuator()
    if _plan is None:
        try:
            _plan = _plan_all(system, controller, actuator, joint_torque, wrench_cmd, disturbance, joint_motion, dt)
        except _Unsupported as exc:
            raise SimulationError(f"the compiled engine cannot run controller {_controller_name(controller)}: {exc}") from None
    plant, act, pilot, (use_tether, tether, gust), ctrl = _plan
    nq, nv, nj = system.nq, system.nv, system.n_joints
    q = system.neutral() if q0 is None else np.array(q0, dtype=float)
    v = np.zeros(nv) if v0 is None else np.array(v0, dtype=float)
    if q.shape != (nq,) or v.shape != (nv,):
        raise SimulationError(f"q0 and v0 must have {nq} and {nv} values, got shapes {q.shape} and {v.shape}")
    x = np.ascontiguousarray(actuator.initial_state(), dtype=float)
    n_steps = int(round(duration / dt))
    ctrl_every = control_every(controller, dt)
    open_wrench = np.zeros(6)
    if controller is None and wrench_cmd is not None:
        open_wrench = _f(wrench_cmd)
        if open_wrench.shape != (6,):
            raise SimulationError(f"wrench_cmd must have 6 values, got shape {open_wrench.shape}")
    cmd = _f(actuator.command(np.zeros(6)))
    wcmd = np.zeros(6)
    n_rec = n_steps // record_every + 1
    n_arms = len(system.arms)
    rec = {
        "t": np.zeros(n_rec), "q": np.zeros((n_rec, nq)), "v": np.zeros((n_rec, nv)),
        "tau_joint": np.zeros((n_rec, nj)), "wrench_cmd": np.zeros((n_rec, 6)), "wrench_body": np.zeros((n_rec, 6)),
        "actuator_state": np.zeros((n_rec, actuator.n)), "junction_wrenches": np.zeros((n_rec, n_arms, 6)),
    }
    a1 = np.zeros(nv)
    ist = np.zeros(2, dtype=np.int64)
    u_outer = np.zeros(6)
    kernel = _loop_kernel()
    if not _cached(kernel.run_block):
        _notice("urvm: compiling the closed-loop kernels (first use of the compiled engine, about a minute; cached afterwards)")
    ff = ctrl.ff_model is not None
    model = ctrl.ff_model if ff else plant
    args_mid = (plant, act[0], act[1], act[2], act[3], act[4], act[5], act[6], pilot, use_tether, tether, gust,
                max(ctrl.kind, -1), ctrl.smc, ctrl.ABCD, ctrl.eta_d, ctrl.tau_0, ctrl.outer_every, ff, model,
                ctrl.station is not None, ctrl.station if ctrl.station is not None else np.zeros((1, 7)), open_wrench,
                q, v, x, cmd, wcmd, a1, ist, ctrl.xe, u_outer,
                rec["t"], rec["q"], rec["v"], rec["tau_joint"], rec["wrench_cmd"], rec["wrench_body"],
                rec["actuator_state"], rec["junction_wrenches"])
    if callback is not None:
        block = record_every
    elif progress is not None or timeout_s is not None:
        block = max(1, n_steps // 100)
    else:
        block = n_steps + 1
    wall0 = time.perf_counter()
    deadline = math.inf if timeout_s is None else wall0 + timeout_s
    k, i_rec = 0, 0
    while k <= n_steps:
        k1 = min(k + block, n_steps + 1)
        i_before = i_rec
        status, k, i_rec = kernel.run_block(k, k1, n_steps, dt, ctrl_every, record_every, i_rec, *args_mid)
        if status == kernel.BAD_COMMAND:
            t = k * dt
            raise SimulationError(f"the commanded wrench at t = {t:.4f} s is not six finite numbers: {wcmd}", time=t)
        if status == kernel.DIVERGED:
            _check_state(k * dt, q, v, nj)  # raises the Python loop's message
            raise SimulationError(f"simulation diverged at t = {k * dt:.4f} s", time=k * dt, state=(q, v))
        if status == kernel.NOT_PHYSICAL:
            raise SimulationError(f"the mass matrix is not positive definite at t = {k * dt:.4f} s, q = {q}", time=k * dt,
                                  state=(q, v))
        if callback is not None:
            for i in range(i_before, i_rec):
                callback(rec["t"][i], rec["q"][i], rec["v"][i])
        if k <= n_steps:
            if time.perf_counter() > deadline:
                raise SimulationError(
                    f"the run exceeded its time budget of {timeout_s:g} s of wall clock at t = {k * dt:.4f} s "
                    f"of {duration:g} s simulated", time=k * dt, state=(q, v))
            if progress is not None:
                progress((k - 1) * dt, duration)
    wall = time.perf_counter() - wall0
    if progress is not None:
        progress(duration, duration)
    if ctrl.combined is not None:  # the composed controller's counters, as its own steps leave them
        ctrl.combined._k = int(ist[1])
        ctrl.combined._u_outer = u_outer.copy()
    info = run_info(system, dt, duration, controller, actuator, wall, "compiled")
    info.update(meta or {})
    return Result(**{key: val[:i_rec] for key, val in rec.items()}, meta=info)


# ------------------------------------------------------------------------------ batches
@dataclass
class BatchRun:
    """One run of a batch: its controller and inputs (the duration and steps are the batch's).

    Attributes
    ----------
    controller : Controller or None
        Every run of a batch has the same kind (none, smc, hinf or smc+hinf, each optionally
        with a scenario's waypoints and the coupling feedforward); H-infinity orders may differ.
    joint_torque : (nj,) array, PilotSchedule or None
        The pilot's torques, N m.
    q0, v0 : arrays, optional
        Initial state (default: neutral, at rest).
    plant : System, optional
        This run's plant instead of the batch's: the same model, its own water current (e.g.
        ``system.with_options(current_N=...)``); nothing else may differ.
    actuator : WrenchActuator or ThrusterArray, optional
        This run's actuator instead of the batch's: the same kind and channels, its own lags and
        limits.
    disturbance : TetherDisturbance, optional
        This run's tether (:class:`urvm.sim.run.TetherDisturbance`, its own seed and gusts).
    meta : dict
        Added to the run's ``Result.meta``.
    """

    controller: object = None
    joint_torque: object = None
    q0: np.ndarray | None = None
    v0: np.ndarray | None = None
    plant: object = None
    actuator: object = None
    disturbance: object = None
    meta: dict = field(default_factory=dict)


def _default_threads() -> int:
    import os

    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def simulate_batch(system, duration: float, runs, *, dt: float = 0.02, actuator=None, record_every: int = 1,
                   threads: int | None = None, timeout_s: float | None = None, errors: str = "raise"):
    """Simulate N runs of one system, in parallel over the cores, each in one compiled call.

    Each run is :func:`simulate_compiled` on its own inputs, with its plan made first for the
    whole batch (so that a run the engine cannot run, or one that does not belong to the batch,
    is refused before anything is simulated); the runs go to a pool of ``threads`` threads, and
    the compiled step releases the interpreter lock (``nogil``), so the threads run on the
    cores side by side. A run therefore equals ``simulate(..., engine="compiled")`` of that run
    bit for bit, by construction: it is the same call.

    Parameters
    ----------
    system : System
        The plant of every run without its own (a run's own differs only in the current).
    duration, dt, record_every :
        As :func:`urvm.sim.simulator.simulate`, the same for every run.
    runs : sequence of BatchRun
        The runs: controllers of one kind (each run's own gains, model and H-infinity design)
        with their pilots, tethers and initial states.
    actuator : WrenchActuator or ThrusterArray, optional
        The runs' actuator unless a run has its own (default: the paper's body wrench with a
        0.07 s lag).
    threads : int, optional
        Threads that run the runs (default: the cores this process may use; 1: one after the
        other in this thread, as a single-threaded campaign worker does).
    timeout_s : float, optional
        Wall-clock budget of each run's simulation, s (as :func:`simulate`'s).
    errors : {"raise", "return"}
        A run that fails (diverged, a non-finite command, past ``timeout_s``): ``"raise"`` its
        :class:`SimulationError` once the batch is done (the first failing run, named);
        ``"return"`` that error in the run's place in the list, the other runs unaffected.

    Returns
    -------
    list of Result (or SimulationError with ``errors="return"``)
        One per run, each equal to ``simulate(..., engine="compiled")`` of that run bit for bit;
        its ``meta`` has ``batch_size``.

    Raises
    ------
    SimulationError
        Runs of different kinds, systems or control periods, a run the compiled engine cannot
        run, or (with ``errors="raise"``) a run that fails.
    """
    from concurrent.futures import ThreadPoolExecutor

    from urvm.actuators.thrusters import WrenchActuator

    if errors not in ("raise", "return"):
        raise SimulationError(f"errors must be 'raise' or 'return', got {errors!r}")
    runs = list(runs)
    if not runs:
        return []
    if duration <= 0 or dt <= 0:
        raise SimulationError(f"duration and dt must be positive (got {duration}, {dt})")
    if timeout_s is not None and not timeout_s > 0:
        raise SimulationError(f"timeout_s must be a positive number of seconds, got {timeout_s}")
    actuator = actuator if actuator is not None else WrenchActuator()
    nq, nv = system.nq, system.nv
    plans = []
    base_plant = base_act = None
    for i, run in enumerate(runs):
        run_system = system if run.plant is None else run.plant
        run_actuator = actuator if run.actuator is None else run.actuator
        if run_system.nq != nq or run_system.nv != nv:
            raise SimulationError(f"batch run {i}: its plant has nq = {run_system.nq}, nv = {run_system.nv}; the batch's "
                                  f"{nq}, {nv}")
        try:
            plan = _plan_all(run_system, run.controller, run_actuator, run.joint_torque, None, run.disturbance, None, dt)
        except _Unsupported as exc:
            raise SimulationError(f"batch run {i}: the compiled engine cannot run controller "
                                  f"{_controller_name(run.controller)}: {exc}") from None
        plant, act = plan[0], plan[1]
        if base_plant is None:
            base_plant, base_act = plant, act
        elif not all(np.array_equal(a, b) for a, b in zip(plant[:12], base_plant[:12])):
            raise SimulationError(f"batch run {i}: its plant differs from the first run's in more than the water current")
        elif act[0] != base_act[0] or act[2].shape != base_act[2].shape or not np.array_equal(act[1], base_act[1]):
            raise SimulationError(f"batch run {i}: its actuator differs from the first run's in kind or channels")
        plans.append(plan)
    kinds = {(p[4].kind, p[4].ff_model is not None) for p in plans}
    if len(kinds) != 1:
        raise SimulationError(f"a batch needs controllers of one kind; got kinds {sorted(kinds)}")
    if len({p[4].outer_every for p in plans}) != 1:
        raise SimulationError("a batch of combined controllers needs one outer period")
    dts = {None if r.controller is None else float(r.controller.dt) for r in runs}
    if len(dts) != 1:
        raise SimulationError(f"a batch needs one control period; got {sorted(d for d in dts if d is not None)}")
    n = len(runs)

    def one(b: int):
        run = runs[b]
        t0 = time.perf_counter()
        try:
            return simulate_compiled(
                system if run.plant is None else run.plant, duration, dt=dt, controller=run.controller,
                actuator=actuator if run.actuator is None else run.actuator, joint_torque=run.joint_torque,
                disturbance=run.disturbance, q0=run.q0, v0=run.v0, record_every=record_every,
                meta={**(run.meta or {}), "batch_size": n}, timeout_s=timeout_s, _plan=plans[b])
        except SimulationError as exc:
            exc.wall_time_s = time.perf_counter() - t0  # s, how long it ran before it failed
            return exc

    threads = _default_threads() if threads is None else max(1, int(threads))
    if threads == 1 or n == 1:
        out = [one(b) for b in range(n)]
    else:
        with ThreadPoolExecutor(min(threads, n), thread_name_prefix="urvm-batch") as pool:
            out = list(pool.map(one, range(n)))
    if errors == "raise":
        for b, item in enumerate(out):
            if isinstance(item, SimulationError):
                raise SimulationError(f"batch run {b} failed: {item}", time=getattr(item, "time", None)) from item
    return out
