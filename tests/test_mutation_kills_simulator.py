"""The simulator's divergence guard (urvm.sim.simulator._check_state), which mutation testing
found unpinned (docs/develop.md, "Mutation testing"): a state past a physical bound stops the
run with a SimulationError naming the quantity; a state inside every bound goes on. The bounds
are the module's constants (MAX_LINEAR_SPEED 50 m/s, MAX_ANGULAR_SPEED 200 rad/s,
MAX_DISTANCE 1e4 m); each case is on one side of one bound.
"""

from __future__ import annotations

import numpy as np
import pytest

from urvm.errors import SimulationError
from urvm.sim.simulator import MAX_ANGULAR_SPEED, MAX_DISTANCE, MAX_LINEAR_SPEED, _check_state

NJ = 3


def _state(position=(0.0, 0.0, 0.0), nu=(0.0,) * 6, joint_speeds=(0.0,) * NJ):
    q = np.r_[position, 0.0, 0.0, 0.0, 1.0, np.zeros(NJ)]
    v = np.r_[nu, joint_speeds].astype(float)
    return q, v


@pytest.mark.parametrize("q, v", [
    _state(nu=(30.0, 0, 0, 0, 0, 0)),  # 30 m/s: past the fast path's half bound, inside 50 m/s
    _state(nu=(0, 0, 0, 150.0, 0, 0)),  # 150 rad/s of roll: an angular speed, not a linear one
    _state(position=(0.0, 0.0, 0.8 * MAX_DISTANCE), nu=(1.0, 0, 0, 0, 0, 0)),
    _state(joint_speeds=(150.0, 0.0, -150.0)),
])
def test_a_state_inside_every_bound_goes_on(q, v):
    assert _check_state(1.0, q, v, NJ) is None


@pytest.mark.parametrize("q, v, what", [
    (*_state(nu=(0.0, 1.2 * MAX_LINEAR_SPEED, 0, 0, 0, 0)), "vehicle linear speed"),
    (*_state(nu=(0, 0, 0, 0, 0, -1.2 * MAX_ANGULAR_SPEED)), "vehicle angular speed"),
    (*_state(joint_speeds=(0.0, 1.2 * MAX_ANGULAR_SPEED, 0.0)), "arm joint speed"),  # one joint of three
    (*_state(position=(0.0, 1.2 * MAX_DISTANCE, 0.0)), "distance from the origin"),  # at rest, far away
])
def test_a_state_past_a_bound_is_named(q, v, what):
    with pytest.raises(SimulationError, match=what):
        _check_state(2.5, q, v, NJ)


def test_a_non_finite_entry_is_named_by_its_index():
    q, v = _state()
    q[2] = np.nan  # only the third entry of q
    with pytest.raises(SimulationError, match=r"q\[2\] is not finite"):
        _check_state(0.5, q, v, NJ)
    q, v = _state()
    v[7] = np.inf
    with pytest.raises(SimulationError, match=r"v\[7\] is not finite"):
        _check_state(0.5, q, v, NJ)


def test_the_actuator_lag_follows_its_closed_form():
    # A first-order lag x' = (c - x) / T from rest under a constant command c: x(t) = c (1 - e^(-t/T))
    # (the linear ODE's solution). The simulator integrates it with RK4 alongside the plant: at
    # h/T = 0.01/0.07 the local error is ~(h/T)^5 / 120, so 1e-6 relative over 0.5 s is ample.
    import urvm
    from urvm.actuators.thrusters import WrenchActuator
    from urvm.sim.simulator import simulate
    from tests.conftest import DATA

    system = urvm.load_system(vehicle=DATA / "box_vehicle.urdf")
    c = np.array([10.0, -5.0, 3.0, 0.5, -0.2, 0.1])
    res = simulate(system, 0.5, dt=0.01, wrench_cmd=c, actuator=WrenchActuator(time_constant=0.07))
    expected = c * (1.0 - np.exp(-res.t / 0.07))[:, None]
    np.testing.assert_allclose(res.actuator_state, expected, rtol=1e-6, atol=1e-6 * np.abs(c).max())


@pytest.mark.parametrize("duration, dt", [(0.0, 0.02), (1.0, 0.0), (-1.0, 0.02)])
def test_a_run_needs_a_positive_duration_and_step(duration, dt):
    import urvm
    from urvm.sim.simulator import simulate
    from tests.conftest import DATA

    with pytest.raises(SimulationError, match="must be a positive"):
        simulate(urvm.load_system(vehicle=DATA / "box_vehicle.urdf"), duration, dt=dt)


class _CountingController:
    """A controller that returns its call count (1, 2, ...) as a surge force, N."""

    name = "counting"

    def __init__(self, dt):
        self.dt, self.calls = dt, 0

    def reset(self):
        self.calls = 0

    def step(self, m):
        self.calls += 1
        return np.array([float(self.calls), 0, 0, 0, 0, 0])


def test_a_slower_controller_is_stepped_every_whole_multiple_and_held():
    # sim step 0.01 s, controller period 0.03 s, 0.09 s: the controller runs at steps 0, 3, 6, 9
    # (4 calls) and its command is held in between (the recorded wrench_cmd)
    import urvm
    from urvm.sim.simulator import simulate
    from tests.conftest import DATA

    ctrl = _CountingController(0.03)
    res = simulate(urvm.load_system(vehicle=DATA / "box_vehicle.urdf"), 0.09, dt=0.01, controller=ctrl)
    assert ctrl.calls == 4
    np.testing.assert_array_equal(res.wrench_cmd[:, 0], [1, 1, 1, 2, 2, 2, 3, 3, 3, 4])
    with pytest.raises(SimulationError, match="not a multiple"):
        simulate(urvm.load_system(vehicle=DATA / "box_vehicle.urdf"), 0.09, dt=0.01, controller=_CountingController(0.025))


def test_progress_is_reported_about_a_hundred_times_and_ends_at_the_duration():
    # simulate's docstring: progress is "called about a hundred times during the run", then once
    # at (duration, duration). 250 steps of 0.002 s: every 250 // 100 = 2 steps, 125 calls, + 1.
    import urvm
    from urvm.sim.simulator import simulate
    from tests.conftest import DATA

    calls = []
    res = simulate(urvm.load_system(vehicle=DATA / "box_vehicle.urdf"), 0.5, dt=0.002,
                   progress=lambda t, d: calls.append((t, d)))
    # the real-time factor is simulated time over wall time
    assert res.meta["real_time_factor"] == pytest.approx(0.5 / res.meta["wall_time_s"], rel=1e-12)
    assert 100 <= len(calls) <= 130
    assert calls[-1] == (0.5, 0.5)
    times = [t for t, _ in calls]
    assert times == sorted(times) and all(d == 0.5 for _, d in calls)


def _box():
    import urvm
    from tests.conftest import DATA

    return urvm.load_system(vehicle=DATA / "box_vehicle.urdf")


def _result_nbytes(res) -> int:
    return sum(getattr(res, name).nbytes for name in ("t", "q", "v", "tau_joint", "wrench_cmd", "wrench_body",
                                                      "actuator_state", "junction_wrenches"))


def test_the_run_size_estimate_is_the_bytes_the_result_holds(box_arm_system, monkeypatch):
    # result_bytes's docstring: the float64 arrays of a Result. The independent count is the
    # result of a real run, summed array by array (numpy's nbytes): 0.1 s at 0.01 s, every 3rd of
    # the 10 steps kept (k = 0, 3, 6, 9: 4 samples), the test vehicle with its two-link arm (one
    # arm, 2 joints: a junction wrench and joint torques in every sample).
    from urvm.sim.simulator import check_run_size, max_run_bytes, result_bytes, simulate

    monkeypatch.delenv("URVM_MAX_RUN_GIB", raising=False)
    assert max_run_bytes() == 2 * 1024**3  # the docstring's default, 2 GiB
    res = simulate(box_arm_system, 0.1, dt=0.01, record_every=3)
    assert len(res.t) == 4
    need = _result_nbytes(res)
    assert result_bytes(4, box_arm_system, res.actuator_state.shape[1]) == need
    # the limit is inclusive and the estimate is made before the run: a limit of exactly the
    # result's bytes lets it run, one byte less refuses it (need / 2**30 is exact in binary)
    monkeypatch.setenv("URVM_MAX_RUN_GIB", repr(need / 2**30))
    assert max_run_bytes() == need
    assert check_run_size(box_arm_system, 0.1, 0.01, 3) == 10
    monkeypatch.setenv("URVM_MAX_RUN_GIB", repr((need - 1) / 2**30))
    with pytest.raises(SimulationError, match="above the limit"):
        check_run_size(box_arm_system, 0.1, 0.01, 3)


def test_the_measurement_is_the_state_read_in_the_controllers_coordinates():
    # Measurement's contract: eta = (x, y, z, roll, pitch, yaw) in the NED world and nu the six
    # body velocities, v[:6]. The independent reading of the orientation is Pinocchio's
    # matrixToRpy of the quaternion's rotation (R = Rz(yaw) Ry(pitch) Rx(roll), the same ZYX
    # convention), 1e-12 rad (round-off of two routes through atan2).
    import pinocchio as pin

    from urvm.sim.simulator import measure

    rpy = np.array([0.3, -0.4, 2.0])
    quat = pin.Quaternion(pin.rpy.rpyToMatrix(rpy))
    q = np.r_[1.0, -2.0, 3.5, quat.coeffs(), 0.7, -0.1]
    v = np.arange(1.0, 9.0)  # six body velocities and two joint speeds
    m = measure(0.25, q, v, np.array([1.0, 2.0]))
    np.testing.assert_allclose(m.eta, np.r_[1.0, -2.0, 3.5, pin.rpy.matrixToRpy(quat.matrix())], rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.eta[3:], rpy, rtol=0, atol=1e-12)
    assert m.nu.shape == (6,)
    np.testing.assert_array_equal(m.nu, v[:6])
    assert m.t == 0.25 and m.q is q and m.v is v


@pytest.mark.parametrize("command, what", [
    (lambda t: np.array([1.0, 0, np.nan, 0, 0, 0]), "nan"),
    (lambda t: np.array([1.0, 0, 0, 0, np.inf, 0]), "inf"),
    (lambda t: np.zeros(5), "5 values"),
    (lambda t: np.zeros(7), "7 values"),
])
def test_a_command_that_is_not_six_finite_numbers_stops_the_run(command, what):
    # the loop's own check of every command (a callable wrench_cmd, as a controller's output, is
    # not checked before the run): a NaN, an infinity or a wrong length stops it at t = 0
    from urvm.sim.simulator import simulate

    with pytest.raises(SimulationError, match="is not six finite numbers") as info:
        simulate(_box(), 0.1, dt=0.01, wrench_cmd=command)
    assert info.value.time == 0.0


@pytest.mark.parametrize("duration, dt, spacing", [(0.5, 0.0025, 0.005), (0.1, 0.01, 0.01)],
                         ids=["200 steps", "10 steps"])
def test_progress_is_called_every_hundredth_of_the_steps_from_the_start(duration, dt, spacing):
    # The docstring's "about a hundred times": every max(1, n // 100) steps from the first, then
    # once at (duration, duration). 200 steps: every 2 steps (k = 0, 2, ..., 198: t = 0, 0.005,
    # ..., 0.495); 10 steps: a hundredth of the run is less than a step, so at every step.
    from urvm.sim.simulator import simulate

    calls = []
    simulate(_box(), duration, dt=dt, progress=lambda t, d: calls.append((t, d)))
    n = round(duration / spacing)
    assert len(calls) == n + 1
    np.testing.assert_allclose([t for t, _ in calls[:-1]], spacing * np.arange(n), rtol=0, atol=1e-12)
    assert calls[-1] == (duration, duration)


class _NamedController(_CountingController):
    name = "counting-for-the-note"


def test_a_run_the_compiled_engine_cannot_take_runs_on_the_python_loop_with_a_note():
    # simulate's docstring (engine): a simulation the compiled engine cannot run (a controller
    # it does not know, a disturbance given as a function) runs on this loop, with a
    # RuntimeWarning naming the controller ("none" without one) and the reason, also kept in
    # meta["engine_note"]; the run is the python engine's, bit for bit. No kernel is compiled.
    from urvm.sim import compiled
    from urvm.sim.simulator import simulate

    system = _box()
    reason = compiled.unsupported(system, controller=_NamedController(0.01))
    assert reason
    with pytest.warns(RuntimeWarning, match=f"cannot run controller counting-for-the-note \\({reason}\\)"):
        fell_back = simulate(system, 0.05, dt=0.01, controller=_NamedController(0.01), engine="compiled")
    python = simulate(system, 0.05, dt=0.01, controller=_NamedController(0.01))
    assert fell_back.meta["engine"] == "python" and "engine_note" not in python.meta
    assert fell_back.meta["engine_note"] == (f"the compiled engine cannot run controller counting-for-the-note "
                                             f"({reason}); it runs on the python loop")
    for name in ("t", "q", "v", "wrench_cmd", "wrench_body", "actuator_state"):
        np.testing.assert_array_equal(getattr(fell_back, name), getattr(python, name))

    def push(t, q, v):
        return np.array([5.0, 0, 0, 0, 0, 0])

    with pytest.warns(RuntimeWarning, match="cannot run controller none ") as record:
        res = simulate(system, 0.05, dt=0.01, disturbance=push, engine="compiled")
    assert "disturbance" in str(record[0].message) and res.meta["engine"] == "python"
    assert res.meta["engine_note"].startswith("the compiled engine cannot run controller none (")


class _HeldWrench:
    """A lag whose state starts at ``w0`` (the simulator's actuator interface): commanded ``w0``
    it applies exactly ``w0`` from the first instant (x' = (c - x) / T = 0)."""

    n = 6

    def __init__(self, w0):
        self.w0 = np.asarray(w0, dtype=float)

    def command(self, w):
        return w

    def derivative(self, x, c):
        return (c - x) / 0.07

    def wrench(self, x):
        return x

    def initial_state(self):
        return self.w0.copy()


def test_a_disturbance_is_a_body_wrench_added_to_the_actuators(box_arm_system):
    # simulate's docstring: the disturbance is "an extra body wrench on the vehicle, body frame
    # about the body origin", the frame of the actuator's wrench. So a constant disturbance d
    # with no command (the default lag stays exactly at 0) is the same run as the wrench d
    # applied by an actuator that holds it; the two accelerations differ only by 0 + d vs d,
    # so the runs agree to the last bit. The vehicle carries its two-link arm: the wrench is the
    # vehicle's six rows of the generalized force, not the joints'.
    from urvm.sim.simulator import simulate

    d = np.array([30.0, -20.0, 10.0, 2.0, -3.0, 1.5])
    system = box_arm_system
    pushed = simulate(system, 0.5, dt=0.01, disturbance=lambda t, q, v: d)
    applied = simulate(system, 0.5, dt=0.01, actuator=_HeldWrench(d), wrench_cmd=d)
    np.testing.assert_array_equal(pushed.q, applied.q)
    np.testing.assert_array_equal(pushed.v, applied.v)
    np.testing.assert_array_equal(pushed.wrench_body, np.zeros_like(pushed.wrench_body))  # the actuator applied nothing
    assert np.abs(pushed.v[-1, :6]).max() > 1e-3  # the push moved the vehicle


@pytest.mark.parametrize("text", ["0", "-1", "nan", "inf", "-inf", "lots"])
def test_the_memory_limit_must_be_a_positive_finite_number_of_gib(monkeypatch, text):
    # max_run_bytes' contract (and URVM_MAX_RUN_GIB's message): a positive number of GiB; zero,
    # a negative, a non-finite or a non-number limit is refused, never a limit of 0 bytes or an
    # OverflowError of int(inf)
    from urvm.sim.simulator import max_run_bytes

    monkeypatch.setenv("URVM_MAX_RUN_GIB", text)
    with pytest.raises(SimulationError, match="URVM_MAX_RUN_GIB must be a positive number of GiB"):
        max_run_bytes()


@pytest.mark.parametrize("record_every", [0, -2, 2.0, 1.5])
def test_record_every_must_be_an_integer_of_at_least_one(record_every):
    # check_run_size's contract: "record_every must be an integer >= 1" (2.0 is not an int:
    # the recording loop's k % record_every would keep float steps)
    from urvm.sim.simulator import check_run_size

    with pytest.raises(SimulationError, match="record_every must be an integer >= 1"):
        check_run_size(_box(), 1.0, 0.01, record_every)


def test_the_step_count_limit_is_1e15_inclusive(monkeypatch):
    # check_run_size counts up to 1e15 steps (a float still holds such a count exactly) and
    # refuses more as "too many to count" before any size is computed; 1e15 itself is counted,
    # so its refusal is the memory limit's, which names the steps and the GiB
    from urvm.sim.simulator import check_run_size

    monkeypatch.delenv("URVM_MAX_RUN_GIB", raising=False)
    system = _box()
    with pytest.raises(SimulationError, match="too many to count"):
        check_run_size(system, 2e15, 1.0)
    with pytest.raises(SimulationError, match=r"is 1e\+15 steps, a result of .* GiB, above the limit of 2 GiB"):
        check_run_size(system, 1e15, 1.0)


def test_a_huge_but_finite_command_passes_the_command_check():
    # "six finite numbers" is about finiteness, not size: a command whose sum overflows to inf
    # (two entries of 1.5e308 N) is six finite numbers, so the command check lets it through;
    # the vehicle it drives is stopped by the divergence guard after the first step instead
    # (the speed past MAX_LINEAR_SPEED or not finite), at t = dt
    from urvm.sim.simulator import simulate

    w = np.array([1.5e308, 1.5e308, 0.0, 0.0, 0.0, 0.0])
    with np.errstate(over="ignore", invalid="ignore"):
        assert np.all(np.isfinite(w)) and not np.isfinite(w.sum())
    with np.errstate(over="ignore", invalid="ignore"), pytest.raises(SimulationError) as info:
        simulate(_box(), 0.1, dt=0.01, wrench_cmd=lambda t: w)
    assert "is not six finite numbers" not in str(info.value)
    assert info.value.time == 0.01


def test_a_diverging_run_stops_at_the_time_of_its_first_bad_state():
    # A surge command of 1e9 N on the 140 kg (with added mass) test vehicle behind the 0.07 s
    # lag: after the first 0.01 s step the speed is ~1e4 m/s, past MAX_LINEAR_SPEED (50 m/s), so
    # the run stops with the state at t = 0.01 s (the end of that step), named in the error
    from urvm.sim.simulator import simulate

    with pytest.raises(SimulationError, match="vehicle linear speed") as info:
        simulate(_box(), 1.0, dt=0.01, wrench_cmd=[1e9, 0, 0, 0, 0, 0])
    assert info.value.time == 0.01
    q, v = info.value.state
    assert np.linalg.norm(v[:3]) > MAX_LINEAR_SPEED


def test_the_recorded_wall_time_lies_within_the_callers_clock():
    # meta["wall_time_s"] is the wall clock the loop took: not negative, and no more than the
    # caller measures around the whole call (the same monotonic clock, time.perf_counter). A
    # bound of what was recorded, not of how fast it ran.
    import time

    from urvm.sim.simulator import simulate

    start = time.perf_counter()
    res = simulate(_box(), 0.2, dt=0.01)
    outside = time.perf_counter() - start
    assert 0.0 <= res.meta["wall_time_s"] <= outside


class _RecordingController(_CountingController):
    """A surge push that grows with each call (so the vehicle moves), keeping every measurement."""

    def __init__(self, dt):
        super().__init__(dt)
        self.seen = []

    def step(self, m):
        self.seen.append((m.t, m.q.copy(), m.v.copy(), np.array(m.tau_joint, dtype=float)))
        return 20.0 * super().step(m)


@pytest.mark.parametrize("ctrl_dt", [0.01, 0.03])
def test_with_a_prescribed_motion_the_controller_measures_the_torques_it_needs_now(box_arm_system, ctrl_dt):
    # simulate's docstring (joint_motion): the joints follow the motion and joint_torque is
    # ignored; the torques recorded are those the motion needs. The controller's measurement
    # of the joints' torques is the same quantity at the state it is given: at every control
    # step tau_joint equals forward_dynamics_prescribed's torque at that state, that time's qdd
    # and the actuators' wrench then, computed here independently (1e-9 relative: the same
    # function at the same inputs, bit for bit in practice), and never the 99 N m of the
    # ignored pilot, not even at t = 0.
    from urvm.sim.simulator import simulate

    system = box_arm_system
    nj = system.nv - 6

    def motion(t):
        w = 2.0 * np.pi * 0.5
        return (0.3 * np.sin(w * t) * np.ones(nj), 0.3 * w * np.cos(w * t) * np.ones(nj),
                -0.3 * w**2 * np.sin(w * t) * np.ones(nj))

    ctrl = _RecordingController(ctrl_dt)
    res = simulate(system, 0.3, dt=0.01, controller=ctrl, joint_motion=motion, joint_torque=np.full(nj, 99.0),
                   actuator=None)
    assert len(ctrl.seen) == round(0.3 / ctrl_dt) + 1
    for k, (t, q, v, tau_seen) in enumerate(ctrl.seen):
        qj, qdj, qddj = motion(t)
        np.testing.assert_array_equal(q[7:], qj)
        np.testing.assert_array_equal(v[6:], qdj)
        i = int(round(t / 0.01))
        wrench = res.wrench_body[i]  # the actuators' wrench at that state (the ideal actuator: its command so far)
        _, tau_needed = system.forward_dynamics_prescribed(q, v, qddj, wrench)
        np.testing.assert_allclose(tau_seen, tau_needed, rtol=1e-9, atol=1e-9 * np.abs(tau_needed).max())
        assert not np.any(tau_seen == 99.0)
        np.testing.assert_allclose(res.tau_joint[i], tau_needed, rtol=1e-9, atol=1e-9 * np.abs(tau_needed).max())
