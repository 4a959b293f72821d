"""Run a :class:`~urvm.sim.scenario.Scenario` with one controller: ``run_scenario``.

The scenario is turned into the simulator's inputs here and nowhere else:

* the plant: :func:`load_scenario_system` (a shipped name, a URDF or a composition) with the
  scenario's current;
* the controller's model: the same system *without* the current (a controller does not know
  the water's motion), with added mass and drag scaled by ``1 + model_error``;
* the actuator: the paper's body wrench at the centre of mass with a first-order lag, or the
  system's thrusters;
* the pilot's joint torques, the tether-like disturbance (seeded by ``random_seed``), the
  initial state, and the station schedule (waypoints, through :class:`StationTracking`).

Nothing here is random outside the scenario's seed and nothing is kept between runs, so two
runs of one scenario give identical arrays.
"""

from __future__ import annotations

import json
import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

import urvm
from urvm.actuators.thrusters import ThrusterArray, WrenchActuator
from urvm.control.base import Measurement
from urvm.errors import ControllerError, ScenarioError
from urvm.sim.metrics import run_metrics
from urvm.sim.result import Result
from urvm.sim.common import PilotSchedule
from urvm.sim.scenario import Scenario, SystemSpec, parse_controller_name, scenario_to_dict, system_label
from urvm.sim.simulator import check_run_size, simulate
from urvm.spatial import cross, quat_from_euler_zyx, quat_multiply, quat_to_euler_zyx, quat_to_rotation

__all__ = [
    "PreparedRun",
    "Progress",
    "StationTracking",
    "TetherDisturbance",
    "build_actuator",
    "build_controller",
    "build_plant",
    "controller_model",
    "finish_run",
    "hinf_info",
    "initial_state",
    "load_scenario_system",
    "prepare_run",
    "run_scenario",
]

#: ``progress(done, total, note)``: ``done``/``total`` in one unit (simulated seconds for a run),
#: ``note`` says what is running (the run's name).
Progress = Callable[[float, float, str], None]


# ------------------------------------------------------------------------------ station tracking
class StationTracking:
    """Holds a station schedule with any station-keeping controller (a composed controller).

    The dynamics of a vehicle in a uniform gravity field do not change under a translation or
    a rotation about the vertical. So holding the station ``eta_ref = [x y z 0 0 psi]`` is
    holding the origin of a world frame ``S`` placed there: the wrapped controller gets the
    measurement expressed in ``S`` (position ``R_z(psi)^T (p - p_ref)``, attitude
    ``q_ref^-1 q_NB``; body velocities and joint states unchanged) and its body-wrench output
    is passed on as is. Exact for x, y, z and yaw; roll and pitch stations are refused by the
    scenario. (A water current, which the controller does not model anyway, is the one
    thing that is not invariant.)

    Parameters
    ----------
    controller : Controller
        A station-keeping controller that regulates ``eta`` to zero.
    reference : callable ``t -> (6,)``
        The station at time ``t`` (m, rad).
    """

    def __init__(self, controller, reference: Callable[[float], np.ndarray]):
        self.controller = controller
        self.reference = reference
        self.name = getattr(controller, "name", type(controller).__name__)

    @property
    def dt(self) -> float:
        return self.controller.dt

    def design_report(self) -> dict:
        """The station-keeping controller's report (the schedule designs nothing)."""
        return self.controller.design_report()

    def reset(self) -> None:
        self.controller.reset()

    def step(self, m: Measurement) -> np.ndarray:
        ref = np.asarray(self.reference(m.t), dtype=float)
        if not np.any(ref):
            return self.controller.step(m)
        psi = ref[5]
        c, s = math.cos(psi), math.sin(psi)
        Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        q = np.array(m.q, dtype=float)
        q[:3] = Rz.T @ (q[:3] - ref[:3])
        q[3:7] = quat_multiply(np.array([0.0, 0.0, -math.sin(psi / 2), math.cos(psi / 2)]), q[3:7])
        eta = np.concatenate([q[:3], quat_to_euler_zyx(q[3:7])])
        return self.controller.step(Measurement(t=m.t, q=q, v=m.v, eta=eta, nu=m.nu, tau_joint=m.tau_joint))


# ------------------------------------------------------------------------------ tether
class TetherDisturbance:
    """The scenario's tether-like wrench, ``(t, q, v) -> (6,)`` body wrench (B, about its origin).

    Force in the NED world ``F_N = tension_N + gust(t) - stiffness * [dx, dy, 0]`` with
    ``[dx dy dz] = p_A - anchor_N`` and ``p_A = p + R_NB attach_B`` the attachment point; the
    body wrench is ``[R_NB^T F_N, attach_B x R_NB^T F_N]``. The gust is an Ornstein-Uhlenbeck
    process (exact discretisation on a grid of ``gust_time_constant / 20``, at most 0.05 s,
    linear interpolation between), drawn once from ``numpy.random.default_rng(seed)``.
    """

    def __init__(self, tether, duration: float, seed: int):
        self.attach_B = np.asarray(tether.attach_B, dtype=float)
        self.tension_N = np.asarray(tether.tension_N, dtype=float)
        self.k = float(tether.stiffness)
        self.anchor_N = np.asarray(tether.anchor_N, dtype=float)
        tau = float(tether.gust_time_constant)
        self.h = min(tau / 20.0, 0.05)
        n = int(math.ceil(duration / self.h)) + 2
        rng = np.random.default_rng(seed)
        gust = np.zeros((n, 3))
        if tether.gust_std > 0:
            a = math.exp(-self.h / tau)
            noise = rng.standard_normal((n, 3))
            gust[0] = tether.gust_std * noise[0]
            b = tether.gust_std * math.sqrt(1 - a * a)
            for i in range(1, n):
                gust[i] = a * gust[i - 1] + b * noise[i]
        self.gust = gust

    def gust_N(self, t: float) -> np.ndarray:
        """The random part of the pull at time ``t``, N (NED)."""
        x = max(t, 0.0) / self.h
        i = min(int(x), len(self.gust) - 2)
        f = x - i
        return (1 - f) * self.gust[i] + f * self.gust[i + 1]

    def __call__(self, t, q, v) -> np.ndarray:
        R = quat_to_rotation(q[3:7])
        F = self.tension_N + self.gust_N(t)
        if self.k:
            d = q[:3] + R @ self.attach_B - self.anchor_N
            F = F - self.k * np.array([d[0], d[1], 0.0])
        F_B = R.T @ F
        return np.concatenate([F_B, cross(self.attach_B, F_B)])


# ------------------------------------------------------------------------------ parts of a run
def load_scenario_system(system: str | SystemSpec):
    """The System a scenario names: a shipped name, a vehicle URDF, or a :class:`SystemSpec` composition."""
    if isinstance(system, str):
        return urvm.load_system(system)
    return urvm.load_system(**system.load_arguments())


def build_plant(scenario: Scenario):
    """The true plant of the scenario: its system with the scenario's current."""
    system = load_scenario_system(scenario.system)
    if any(scenario.current_N):
        system = system.with_options(current_N=scenario.current_N)
    return system


def controller_model(scenario: Scenario, plant):
    """The controller's model of the plant: no current, added mass and drag scaled by ``1 + e``."""
    return plant.with_options(current_N=(0.0, 0.0, 0.0)).scaled(
        added_mass=1.0 + scenario.model_error.added_mass, damping=1.0 + scenario.model_error.damping
    )


def build_actuator(scenario: Scenario, plant):
    """``WrenchActuator`` (body wrench at the centre of mass) or the system's ``ThrusterArray``."""
    spec = scenario.actuator
    if spec.kind == "wrench":
        return WrenchActuator(time_constant=spec.time_constant, max_wrench=spec.max_wrench)
    if plant.thrusters is None or len(plant.thrusters) == 0:
        raise ScenarioError(f"actuator.kind is 'thrusters' but system '{system_label(scenario.system)}' has none")
    return ThrusterArray(plant.thrusters, time_constant=spec.time_constant)


def initial_state(scenario: Scenario, plant) -> tuple[np.ndarray, np.ndarray]:
    """``(q0, v0)`` of the scenario's initial state."""
    init = scenario.initial
    q = plant.neutral()
    v = np.zeros(plant.nv)
    q[:3] = init.eta[:3]
    q[3:7] = quat_from_euler_zyx(*init.eta[3:])
    v[:6] = init.nu
    nj = plant.n_joints
    for values, target, what in ((init.joints, q, "initial.joints"), (init.joint_rates, v, "initial.joint_rates")):
        if values is None:
            continue
        if len(values) != nj:
            raise ScenarioError(f"{what} needs {nj} values for {_joints_text(plant)}, got {len(values)}")
        if plant.nq - 7 != nj:
            raise ScenarioError(f"{what}: the arm has joints with more than one configuration value; not supported")
        target[len(target) - nj :] = values
    return q, v


def _joints_text(plant) -> str:
    """The arm joints of ``plant`` for a message: ``arm's joints panda_joint1..7``, or that it has none."""
    names = list(plant.model.names)
    parts = []
    for arm in plant.arms:
        joints = [names[j] for j in arm.joints]
        if joints:
            parts.append(f"{arm.name}'s joints {_joint_range(joints)}")
    return " and ".join(parts) if parts else f"'{plant.name}', which has no arm joints"


def _joint_range(joints: list[str]) -> str:
    """``[j1, j2, j3, f1, f2]`` -> ``j1..3, f1..2``: runs of one stem numbered in order are shortened."""
    groups: list[list[str]] = []
    for joint in joints:
        stem, tail = joint.rstrip("0123456789"), joint[len(joint.rstrip("0123456789")):]
        last = groups[-1] if groups else None
        if (last and tail and last[0].rstrip("0123456789") == stem and last[-1][len(stem):].isdigit()
                and int(last[-1][len(stem):]) + 1 == int(tail)):
            last.append(joint)
        else:
            groups.append([joint])
    return ", ".join(g[0] if len(g) == 1 else f"{g[0]}..{g[-1][len(g[0].rstrip('0123456789')):]}" for g in groups)


def _joint_torque(scenario: Scenario, plant):
    nj = plant.n_joints
    for i, seg in enumerate(scenario.pilot):
        if len(seg.torque) != nj:
            raise ScenarioError(f"pilot.{i}.torque needs {nj} values for {_joints_text(plant)}, got {len(seg.torque)}")
    if not scenario.pilot:
        return np.zeros(nj)
    if len(scenario.pilot) == 1 and scenario.pilot[0].start <= 0 and scenario.pilot[0].stop is None:
        return np.asarray(scenario.pilot[0].torque, dtype=float)
    # the same sum as scenario.joint_torque(t, nj), as segments the compiled engine reads
    return PilotSchedule([(seg.start, seg.stop, seg.torque) for seg in scenario.pilot], nj)


def _registry_factory():
    try:
        from urvm.control.registry import make_controller
    except ImportError as exc:  # the controllers are a separate part of the package
        raise ControllerError(f"the controller registry (urvm.control.registry) is not available: {exc}") from None
    return make_controller


def build_controller(scenario: Scenario, name: str, plant, *, make_controller=None):
    """The controller of run ``name`` (``None`` for ``"none"``), designed on the controller's model.

    ``make_controller`` has the registry's signature ``(name, model, *, dt, feedforward,
    **gains)``; by default :func:`urvm.control.registry.make_controller`. ``model`` is
    :func:`controller_model`: the scenario's model mismatch is applied there, once, and the
    controller takes the model as it is.
    """
    base, feedforward = parse_controller_name(name)
    if base == "none" and not feedforward:
        return None
    factory = make_controller or _registry_factory()
    gains = dict(scenario.gains.get(base, {}))
    if "hinf" in base and make_controller is None:
        # the H-infinity designs check their rate against the thruster lag they will drive
        gains.setdefault("actuator_time_constant", scenario.actuator.time_constant)
    controller = factory(base, controller_model(scenario, plant), dt=scenario.control_dt, feedforward=feedforward, **gains)
    if scenario.waypoints:
        controller = StationTracking(controller, scenario.reference)
    return controller


#: What a result's ``meta["hinf"]`` keeps of a controller's ``design_report()``, in this order.
HINF_KEYS = ("gamma", "order", "gamma_opt", "max_pole_real", "solver", "total_time", "running_order", "residualized_modes",
             "design_store")


def hinf_info(controller) -> dict:
    """``gamma`` and ``order`` of the H-infinity part of a controller, from its ``design_report()``.

    The keys of :data:`HINF_KEYS` that the report has: ``gamma`` and ``order`` of the synthesis
    (``None`` when the controller was not synthesized here; the report prints "n/a"), the
    solver's ``gamma_opt``, ``max_pole_real`` (the slowest closed-loop pole), ``solver`` and
    ``total_time``, and ``running_order``, the number of states of the discrete controller that
    runs, which can be smaller than the synthesized order when fast modes were removed
    (``residualized_modes``).

    Raises
    ------
    ControllerError
        If the controller has no ``design_report`` (:class:`urvm.control.base.Controller`).
    """
    try:
        design_report = controller.design_report
    except AttributeError:
        raise ControllerError(f"controller {type(controller).__name__} has no design_report() "
                              "(the interface of urvm.control.base.Controller)") from None
    report = design_report()
    info = {"gamma": report.get("gamma"), "order": report.get("order")}
    info.update((key, report[key]) for key in HINF_KEYS[2:] if key in report)
    return info


# ------------------------------------------------------------------------------ run
@dataclass
class PreparedRun:
    """A run of a scenario turned into the simulator's inputs (:func:`prepare_run`), not yet simulated.

    ``inputs`` are the keyword arguments of :func:`urvm.sim.simulator.simulate` after the
    system and the duration (controller, actuator, pilot, disturbance, initial state, steps and
    the run's ``meta``); :func:`run_scenario` is ``prepare_run``, ``simulate`` and
    :func:`finish_run`, and a batch (:func:`urvm.sim.compiled.simulate_batch`) simulates many
    prepared runs in one call and finishes each the same way.
    """

    scenario: Scenario  # with the duration actually simulated
    controller_name: str  # the run's name (registry name, optionally +ff)
    plant: object  # System: the true plant
    inputs: dict  # simulate()'s keyword arguments besides system and duration


def prepare_run(scenario: Scenario, controller_name: str, *, make_controller=None,
                duration: float | None = None) -> PreparedRun:
    """Build a run's plant, actuator, controller (its design), pilot, disturbance and initial state.

    Parameters and errors as :func:`run_scenario`; the controller's warnings are passed on
    (and kept in ``meta["controller_warnings"]``).
    """
    if duration is not None:
        scenario = scenario.with_changes(duration=float(duration))
    plant = build_plant(scenario)
    actuator = build_actuator(scenario, plant)
    check_run_size(plant, scenario.duration, scenario.dt, scenario.record_every, actuator.n)  # before any design
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        controller = build_controller(scenario, controller_name, plant, make_controller=make_controller)
    build_time = time.perf_counter() - t0
    for w in caught:  # passed on, and kept in the result for the report
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    q0, v0 = initial_state(scenario, plant)
    disturbance = TetherDisturbance(scenario.tether, scenario.duration, scenario.random_seed) if scenario.tether else None
    base, feedforward = parse_controller_name(controller_name)
    meta = {
        "run": controller_name,
        "controller_name": base,
        "feedforward": feedforward,
        "scenario": scenario_to_dict(scenario),
        "reference": {"initial": list(scenario.initial.eta), "waypoints": [[w.t, list(w.eta)] for w in scenario.waypoints]},
        "controller_build_time_s": build_time,
        "controller_warnings": [f"{w.category.__name__}: {w.message}" for w in caught],
        "hinf": hinf_info(controller) if "hinf" in base else None,
        "urvm_version": urvm.__version__,
    }
    inputs = dict(dt=scenario.dt, controller=controller, actuator=actuator, joint_torque=_joint_torque(scenario, plant),
                  disturbance=disturbance, q0=q0, v0=v0, record_every=scenario.record_every, meta=meta)
    return PreparedRun(scenario=scenario, controller_name=controller_name, plant=plant, inputs=inputs)


def finish_run(prepared: PreparedRun, result: Result, *, out_dir=None) -> dict:
    """The metrics of a simulated run (:func:`urvm.sim.metrics.run_metrics`), and its files in
    ``out_dir/runs/`` when given (as :func:`run_scenario` writes them)."""
    metrics = run_metrics(result)
    if out_dir is not None:
        name = prepared.controller_name
        runs = Path(out_dir) / "runs"
        runs.mkdir(parents=True, exist_ok=True)
        result.save(runs / f"{name}.npz")
        (runs / f"{name}.json").write_text(json.dumps(metrics, indent=2) + "\n")
    return metrics


def run_scenario(scenario: Scenario, controller_name: str, *, out_dir=None, progress: Progress | None = None,
                 make_controller=None, duration: float | None = None,
                 timeout_s: float | None = None, engine: str = "python") -> tuple[Result, dict]:
    """Simulate ``scenario`` with one controller and compute its metrics.

    Parameters
    ----------
    scenario : Scenario
        The run's description (see :func:`urvm.sim.scenario.load_scenario`).
    controller_name : str
        ``none``, ``smc``, ``hinf`` or ``smc+hinf``, optionally with ``+ff`` (coupling
        feedforward). Need not be one of ``scenario.controllers``.
    out_dir : path, optional
        Write ``out_dir/runs/<controller_name>.npz`` (:meth:`Result.save`) and
        ``out_dir/runs/<controller_name>.json`` (the metrics).
    progress : callable ``(done, total, note)``, optional
        Called about a hundred times with ``(t, duration, controller_name)`` (s, s, str).
    make_controller : callable, optional
        A controller factory with the registry's signature (default: the registry).
    duration : float, optional
        Simulated time instead of ``scenario.duration``, s.
    timeout_s : float, optional
        Wall-clock budget of the simulation, s (:func:`urvm.sim.simulator.simulate`); the
        controller's design is not counted.
    engine : {"python", "compiled"}
        The simulator's loop (:func:`urvm.sim.simulator.simulate`): the compiled engine runs
        the whole step in compiled code and falls back to the Python loop, with a warning, for
        what it does not run (waypoints, for one).

    Returns
    -------
    (Result, dict)
        The time series and :func:`urvm.sim.metrics.run_metrics` of it; the result's ``meta``
        holds the scenario, the run's name, the station schedule and, for a run with an
        H-infinity part, :func:`hinf_info` of its controller.

    Examples
    --------
    >>> from urvm.sim.scenario import load_scenario
    >>> result, metrics = run_scenario(load_scenario("paper", ["duration=0.2"]), "none")
    >>> round(metrics["duration_s"], 2)
    0.2
    """
    prepared = prepare_run(scenario, controller_name, make_controller=make_controller, duration=duration)
    scenario = prepared.scenario
    sim_progress = None if progress is None else (lambda t, total: progress(t, total, controller_name))
    result = simulate(prepared.plant, scenario.duration, **prepared.inputs, progress=sim_progress, timeout_s=timeout_s,
                      engine=engine)
    return result, finish_run(prepared, result, out_dir=out_dir)
