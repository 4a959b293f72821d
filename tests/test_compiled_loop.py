"""The compiled closed-loop engine (urvm/sim/compiled.py, urvm/sim/_loop_kernel.py).

References: the Python loop of urvm.sim.simulator.simulate (the engine's definition: the same
equations, steps and controllers, run step by step through Pinocchio), and Pinocchio's own
``integrate`` / ``dIntegrate`` for the manifold primitives.

Tolerances: the two engines differ only by round-off (the plant's ABA against Pinocchio's
crba + nle agree to 1e-13 per evaluation, docs/physics.md), and the closed loops are
stable, so the accumulated difference over a 60 s run stays near 1e-12 of each signal's scale;
the tests hold 1e-9 of the scale (the issue's tolerance). A batch runs the same compiled step
as a single run, so it is held bit for bit.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

from tests.conftest import leaf_numbers

import urvm
from urvm.actuators.thrusters import WrenchActuator
from urvm.control.registry import make_controller
from urvm.errors import SimulationError
from urvm.sim import compiled
from urvm.sim import run as R
from urvm.sim.scenario import load_scenario
from urvm.sim.common import PilotSchedule
from urvm.sim.simulator import simulate

FIELDS = ("t", "q", "v", "tau_joint", "wrench_cmd", "wrench_body", "actuator_state", "junction_wrenches")


@pytest.fixture(scope="module")
def kernel():
    compiled.warm_up()
    return compiled._loop_kernel()


def assert_same_run(a, b, rtol=1e-9):
    """Every recorded array of ``b`` within ``rtol`` of ``a``'s scale (its largest magnitude, at least 1)."""
    for key in FIELDS:
        x, y = getattr(a, key), getattr(b, key)
        assert x.shape == y.shape, key
        scale = max(1.0, float(np.max(np.abs(x), initial=0.0)))
        err = float(np.max(np.abs(x - y), initial=0.0))
        assert err <= rtol * scale, f"{key}: max |difference| {err:.3g} against the scale {scale:.3g}"


def scenario_inputs(sc, name):
    plant = R.build_plant(sc)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        controller = R.build_controller(sc, name, plant)
    q0, v0 = R.initial_state(sc, plant)
    disturbance = R.TetherDisturbance(sc.tether, sc.duration, sc.random_seed) if sc.tether else None
    return plant, dict(dt=sc.dt, controller=controller, actuator=R.build_actuator(sc, plant),
                       joint_torque=R._joint_torque(sc, plant), disturbance=disturbance, q0=q0, v0=v0,
                       record_every=sc.record_every)


# ------------------------------------------------------------------------------ the manifold
def random_tangents(rng, n):
    out = []
    for scale in (0.0, 1e-9, 1e-5, 1e-3, 0.1, 1.0, 3.0):
        for _ in range(n):
            out.append(np.concatenate([rng.normal(size=3), scale * rng.normal(size=3), rng.normal(size=3)]))
    return out


def test_integrate_and_tangent_equal_pinocchio(kernel):
    """``q0 ⊕ d`` and ``Jexp6(d)^-1 v`` against pin.integrate and a solve with pin.dIntegrate (ARG1)."""
    system = urvm.load_system("paper")
    model = system.model
    rng = np.random.default_rng(3)
    J = np.empty((6, 6))
    for d in random_tangents(rng, 4):
        q0 = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        q0[:3] = rng.normal(size=3)
        out = np.empty(model.nq)
        kernel.integrate(q0, d, out)
        ref = pin.integrate(model, q0, d)
        if ref[3:7] @ out[3:7] < 0:  # the same rotation either sign; Pinocchio keeps q0's side, so must we
            pytest.fail(f"quaternion sign differs from Pinocchio's at d = {d}")
        np.testing.assert_allclose(out, ref, rtol=0, atol=2e-15 * (1 + np.abs(ref).max()))
        v = rng.normal(size=model.nv)
        K = np.empty(model.nv)
        kernel.tangent(d, v, K, J)
        Jd = pin.dIntegrate(model, q0, d, pin.ArgumentPosition.ARG1)
        np.testing.assert_allclose(Jd @ K, v, rtol=0, atol=1e-13)


def test_plant_rhs_equals_the_plant(kernel):
    """The kernel's right-hand side (the ABA with added mass) against the reference engine's
    forward dynamics (Pinocchio's CRBA and nle with the fluid's Jacobian sums, an independent
    path: the compiled System.forward_dynamics runs the same passes as the kernel), 1e-9 relative."""
    for name, options in (("paper", {}), ("paper", {"current_N": (0.3, 0.1, 0.0)}), ("workclass-oberon7", {})):
        system = urvm.load_system(name)
        if options:
            system = system.with_options(**options)
        args = system.predictor()._args
        reference = system.with_engine("reference")
        ws = kernel._workspace(args[0].shape[0] - 1)
        rng = np.random.default_rng(5)
        for _ in range(20):
            q = pin.randomConfiguration(system.model, -2 * np.ones(system.nq), 2 * np.ones(system.nq))
            v, tau = 0.3 * rng.normal(size=system.nv), 20 * rng.normal(size=system.nv)
            qdd = np.empty(system.nv)
            assert kernel.aba_forward(*args, q, v, tau, qdd, ws)
            ref = reference.forward_dynamics(q, v, tau)
            np.testing.assert_allclose(qdd, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


# ------------------------------------------------------------------------------ full runs
PAPER_RUNS = ["none", "smc", "hinf", "smc+hinf", "smc+ff", "hinf+ff", "smc+hinf+ff"]


@pytest.mark.parametrize("name", PAPER_RUNS)
def test_paper_run_equals_python_loop(kernel, name):
    """The paper's 60 s run (section 4.1), every controller: the two engines to 1e-9."""
    sc = load_scenario("paper")
    plant, kw = scenario_inputs(sc, name)
    a = simulate(plant, sc.duration, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no fallback note: the compiled engine runs it
        b = simulate(plant, sc.duration, engine="compiled", **kw)
    assert a.meta["engine"] == "python" and b.meta["engine"] == "compiled"
    assert_same_run(a, b)


@pytest.mark.parametrize("name", ["smc", "smc+hinf+ff"])
def test_current_tether_and_pilot_schedule(kernel, name):
    """The 'current' scenario: a water current, the tether with gusts, a two-segment pilot schedule."""
    sc = load_scenario("current")
    plant, kw = scenario_inputs(sc, name)
    assert isinstance(kw["joint_torque"], PilotSchedule) and kw["disturbance"] is not None
    assert_same_run(simulate(plant, sc.duration, **kw), simulate(plant, sc.duration, engine="compiled", **kw))


def test_thrusters_saturation_and_record_every(kernel):
    """Thruster allocation with saturation (a 150 N limit the SMC exceeds), recording every 5th step."""
    sc = load_scenario("paper", ["actuator.kind=thrusters", "duration=20", "record_every=5"])
    plant, kw = scenario_inputs(sc, "smc+hinf")
    thr = kw["actuator"]
    thr.f_min, thr.f_max = np.full(thr.n, -150.0), np.full(thr.n, 150.0)
    a = simulate(plant, sc.duration, **kw)
    assert np.abs(a.actuator_state).max() > 140.0  # the limit binds
    assert_same_run(a, simulate(plant, sc.duration, engine="compiled", **kw))


def test_open_loop_wrench_and_saturated_wrench_actuator(kernel):
    plant = urvm.load_system("paper")
    act = WrenchActuator(max_wrench=[50.0, 50.0, 50.0, 20.0, 20.0, 20.0])
    kw = dict(dt=0.02, actuator=act, wrench_cmd=[100.0, 0.0, -30.0, 0.0, 25.0, 1.0], joint_torque=[5.0, -3.0, 1.0])
    assert_same_run(simulate(plant, 10.0, **kw), simulate(plant, 10.0, engine="compiled", **kw))


# ------------------------------------------------------------------------------ fallbacks and errors
@pytest.mark.parametrize("name", ["smc", "smc+hinf+ff"])
def test_waypoints_station_tracking(kernel, name):
    """The 'waypoints' scenario (StationTracking: x, y, z and yaw station changes, a saturated wrench)."""
    sc = load_scenario("waypoints")
    plant, kw = scenario_inputs(sc, name)
    assert type(kw["controller"]).__name__ == "StationTracking"
    assert_same_run(simulate(plant, sc.duration, **kw), simulate(plant, sc.duration, engine="compiled", **kw))


class _Custom:
    """A controller the compiled engine does not know (any object with the interface)."""

    name = "custom-pd"
    dt = 0.02

    def reset(self):
        pass

    def step(self, m):
        return -100.0 * np.concatenate([m.eta[:3], m.eta[3:]]) - 200.0 * m.nu


def test_unknown_controller_falls_back_with_a_note(kernel):
    plant = urvm.load_system("paper")
    kw = dict(dt=0.02, controller=_Custom(), joint_torque=[40.0, 0.0, 0.0])
    with pytest.warns(RuntimeWarning, match="cannot run controller custom-pd"):
        b = simulate(plant, 1.0, engine="compiled", **kw)
    assert b.meta["engine"] == "python" and "_Custom" in b.meta["engine_note"]
    assert_same_run(simulate(plant, 1.0, **kw), b, rtol=0.0)
    tracking = R.StationTracking(make_controller("smc", plant, dt=0.02), lambda t: np.zeros(6))
    assert "station schedule" in compiled.unsupported(plant, controller=tracking)


def test_general_callables_fall_back(kernel):
    plant = urvm.load_system("paper")
    for extra, what in ((dict(joint_torque=lambda t: np.zeros(3)), "joint_torque"),
                        (dict(disturbance=lambda t, q, v: np.zeros(6)), "disturbance")):
        assert what in compiled.unsupported(plant, **extra)
        with pytest.warns(RuntimeWarning, match="cannot run controller none"):
            simulate(plant, 0.1, engine="compiled", **extra)
    with pytest.raises(SimulationError, match="engine must be one of"):
        simulate(plant, 0.1, engine="fast")


def test_divergence_and_bad_command_raise_like_the_python_loop(kernel):
    plant = urvm.load_system("paper")
    kw = dict(dt=0.02, wrench_cmd=[2.0e6, 0, 0, 0, 0, 0])  # pushes the vehicle past 50 m/s
    messages = []
    for engine in ("python", "compiled"):
        with pytest.raises(SimulationError) as info:
            simulate(plant, 30.0, engine=engine, **kw)
        messages.append(str(info.value))
    assert "vehicle linear speed" in messages[0]
    assert messages[0] == messages[1]
    for engine in ("python", "compiled"):  # refused before either loop starts, naming the input
        with pytest.raises(SimulationError, match="wrench_cmd must be finite numbers"):
            simulate(plant, 1.0, engine=engine, wrench_cmd=[np.nan, 0, 0, 0, 0, 0])


def test_progress_callback_and_timeout(kernel):
    sc = load_scenario("paper", ["duration=2"])
    plant, kw = scenario_inputs(sc, "smc")
    seen, calls = [], []
    b = simulate(plant, 2.0, engine="compiled", progress=lambda t, d: calls.append(t),
                 callback=lambda t, q, v: seen.append((t, q.copy())), **kw)
    assert calls[-1] == 2.0 and len(calls) > 10
    assert len(seen) == len(b.t) and all(np.array_equal(q, b.q[i]) for i, (_, q) in enumerate(seen))
    assert_same_run(simulate(plant, 2.0, **kw), b)
    with pytest.raises(SimulationError, match="time budget"):
        simulate(plant, 2.0, engine="compiled", timeout_s=1e-9, **kw)


# ------------------------------------------------------------------------------ batches
def test_batch_equals_single_runs_bit_for_bit(kernel):
    """Eight SMC runs with their own pilots, initial states and models, against their single runs."""
    sc = load_scenario("paper", ["duration=10"])
    plant = R.build_plant(sc)
    rng = np.random.default_rng(11)
    runs = []
    for i in range(8):
        model = plant.scaled(added_mass=1.0 + 0.05 * i, damping=1.2)
        ctrl = make_controller("smc", model, dt=0.02)
        q0 = plant.neutral()
        q0[:3] = 0.1 * rng.normal(size=3)
        tj = rng.normal(size=3) * 30 if i % 2 else PilotSchedule([(0.0, 5.0, [40.0, 0, 0]), (5.0, None, [0, 10.0, 0])], 3)
        runs.append(compiled.BatchRun(controller=ctrl, joint_torque=tj, q0=q0))
    batch = compiled.simulate_batch(plant, sc.duration, runs, dt=0.02, threads=2)
    for run, b in zip(runs, batch):
        single = simulate(plant, sc.duration, dt=0.02, controller=run.controller, joint_torque=run.joint_torque, q0=run.q0,
                          engine="compiled")
        assert_same_run(single, b, rtol=0.0)


def test_batch_with_per_run_current_and_lag(kernel):
    """A campaign's draws: each run its own water current (the plant) and thruster lag (the actuator)."""
    plant = urvm.load_system("paper")
    runs = []
    for i in range(4):
        run_plant = plant.with_options(current_N=(0.05 * i, -0.03 * i, 0.0))
        act = WrenchActuator(time_constant=0.05 + 0.03 * i)
        runs.append(compiled.BatchRun(controller=make_controller("smc", plant.scaled(added_mass=1.2, damping=1.2), dt=0.02),
                                      joint_torque=[40.0, 0.0, 0.0], plant=run_plant, actuator=act))
    batch = compiled.simulate_batch(plant, 5.0, runs, dt=0.02)
    for run, b in zip(runs, batch):
        single = simulate(run.plant, 5.0, dt=0.02, controller=run.controller, actuator=run.actuator,
                          joint_torque=run.joint_torque, engine="compiled")
        assert_same_run(single, b, rtol=0.0)
    assert not np.array_equal(batch[0].q, batch[3].q)
    with pytest.raises(SimulationError, match="more than the water current"):
        compiled.simulate_batch(plant, 1.0, [runs[0], compiled.BatchRun(plant=plant.scaled(added_mass=1.1))])


def test_batch_of_hinf_designs_of_different_orders(kernel):
    """H-infinity runs whose controllers have different orders (padded with zero states in the batch)."""
    plant = urvm.load_system("paper")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the kept fast mode's rate warning
        ctrls = [make_controller("smc+hinf", plant.scaled(added_mass=1.2, damping=1.2), dt=0.02),
                 make_controller("smc+hinf", plant, dt=0.02, fast_modes="keep")]
    assert len({c.outer._ABCD.shape[0] for c in ctrls}) == 2  # 12 and 18 states
    runs = [compiled.BatchRun(controller=c, joint_torque=[40.0, 0, 0]) for c in ctrls]
    batch = compiled.simulate_batch(plant, 5.0, runs, dt=0.02)
    for run, b in zip(runs, batch):
        single = simulate(plant, 5.0, dt=0.02, controller=run.controller, joint_torque=run.joint_torque, engine="compiled")
        assert_same_run(single, b, rtol=0.0)


def test_batch_refuses_mixed_kinds(kernel):
    plant = urvm.load_system("paper")
    runs = [compiled.BatchRun(controller=make_controller(n, plant, dt=0.02)) for n in ("smc", "none")]
    with pytest.raises(SimulationError, match="one kind"):
        compiled.simulate_batch(plant, 1.0, runs)


def test_run_scenario_engine_keyword(kernel):
    """``run_scenario(..., engine="compiled")``: the same metrics as the Python loop (to 1e-9 relative)."""
    sc = load_scenario("paper", ["duration=5"])
    result_py, metrics_py = R.run_scenario(sc, "smc+hinf")
    result_c, metrics_c = R.run_scenario(sc, "smc+hinf", engine="compiled")
    assert result_c.meta["engine"] == "compiled" and result_py.meta["engine"] == "python"
    assert_same_run(result_py, result_c)
    def numbers(tree):
        return leaf_numbers(tree, bools=True)

    compared = dict(numbers(metrics_c))
    for path, value in numbers(metrics_py):
        assert compared[path] == pytest.approx(value, rel=1e-9, abs=1e-9), path
    assert len(compared) > 20
