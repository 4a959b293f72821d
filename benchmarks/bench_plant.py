"""Plant speed: one evaluation of the full dynamics, and open-loop runs against real time.

Figures are ratios against Pinocchio's own ABA measured in the same process (so they hold on a
noisy machine), plus absolute microseconds. Run: ``python -m benchmarks.bench_plant``
(``--no-loop`` skips the compiled closed loop's right-hand side, whose kernels compile for
minutes when their cache is cold).

The first table splits one plant evaluation of ``paper`` (CPU time, best of 7, the load
average printed): ``pin.aba`` from Python; ``System.forward_dynamics`` from Python; its kernel
called directly with preallocated arrays; numba's dispatch alone (a kernel that returns at
once, same argument types); the kernel per state inside a compiled loop; and the compiled
closed loop's right-hand side per state (``urvm/sim/_loop_kernel.py``'s ``aba_batch``).
MuJoCo's ``mj_forward`` (2.9 µs = 1.9 × ``pin.aba``, issue 17) is quoted, not measured: MuJoCo
is not installed.
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np
import pinocchio as pin

import urvm
from urvm.sim.simulator import simulate

try:
    from benchmarks.machine import header
except ImportError:  # run as a script from the folder
    from machine import header


def best_us(fn, number=2000, repeat=7) -> float:
    """Best CPU time of ``number`` calls over ``repeat`` tries, µs a call (as :func:`best_cpu_us`)."""
    return best_cpu_us(fn, number, repeat)


MUJOCO_FORWARD_OVER_ABA = 1.9  # mj_forward 2.9 us = 1.9 x pin.aba, quoted in issue 17 (not measured here)


def _load() -> str:
    return " / ".join(f"{x:.2f}" for x in os.getloadavg())


def random_states(model, n_states: int):
    """``n_states`` states of ``model`` to time on: random configurations (joints in [-2, 2]),
    speeds of about 0.3 and torques of about 20 (seed 0), and a buffer for accelerations."""
    rng = np.random.default_rng(0)
    Q = np.array([pin.randomConfiguration(model, -2 * np.ones(model.nq), 2 * np.ones(model.nq)) for _ in range(n_states)])
    V = 0.3 * rng.normal(size=(n_states, model.nv))
    T = 20 * rng.normal(size=(n_states, model.nv))
    return Q, V, T, np.empty_like(V)


def cycling_calls(system, Q, V, T):
    """``(nxt, aba, fd)``: the next state's index (round the states), and one ``pin.aba`` or one
    ``system.forward_dynamics`` at the next state: the two calls the benchmarks compare."""
    model, data = system.model, system.model.createData()
    n_states, i = len(Q), [0]

    def nxt():
        i[0] = (i[0] + 1) % n_states
        return i[0]

    def aba():
        k = nxt()
        pin.aba(model, data, Q[k], V[k], T[k])

    def fd():
        k = nxt()
        system.forward_dynamics(Q[k], V[k], T[k])

    return nxt, aba, fd


def best_cpu_us(fn, n: int, repeat: int = 7) -> float:
    """Best CPU time (``time.process_time``) of ``n`` calls of ``fn`` over ``repeat`` tries, µs a call."""
    out = []
    for _ in range(repeat):
        c0 = time.process_time()
        for _ in range(n):
            fn()
        out.append(time.process_time() - c0)
    return min(out) / n * 1e6


def plant_split(name="paper", n_states=2000, n_calls=20000, loop=True) -> dict:
    """One plant evaluation, split: from Python, the kernel alone, dispatch, compiled loops."""
    from numba import njit

    system = urvm.load_system(name).warm_up()
    Q, V, T, QDD = random_states(system.model, n_states)
    kernel, ints, floats, nv = system._plant_kernel()

    @njit
    def dispatch_only(ints, floats, q, v, tau, qdd):
        return 0

    @njit
    def kernel_loop(ints, floats, Q, V, T, QDD):
        for k in range(Q.shape[0]):
            kernel(ints, floats, Q[k], V[k], T[k], QDD[k])

    dispatch_only(ints, floats, Q[0], V[0], T[0], QDD[0])
    kernel_loop(ints, floats, Q[:2], V[:2], T[:2], QDD[:2])
    nxt, aba, fd = cycling_calls(system, Q, V, T)
    qdd = np.empty(nv)

    def kernel_alone():
        k = nxt()
        kernel(ints, floats, Q[k], V[k], T[k], qdd)

    def dispatch():
        k = nxt()
        dispatch_only(ints, floats, Q[k], V[k], T[k], qdd)

    out = {"system": name, "load_start": _load(), "aba_us": best_cpu_us(aba, n_calls), "forward_dynamics_us": best_cpu_us(fd, n_calls),
           "kernel_alone_us": best_cpu_us(kernel_alone, n_calls), "dispatch_us": best_cpu_us(dispatch, n_calls)}
    out["kernel_in_compiled_loop_us"] = best_cpu_us(lambda: kernel_loop(ints, floats, Q, V, T, QDD), 1, 21) / n_states
    if loop:
        from urvm.sim import compiled

        compiled.warm_up()
        lk = compiled._loop_kernel()
        args = system.predictor()._args
        lk.aba_batch(args, Q[:1], V[:1], T[:1], QDD[:1])
        out["loop_rhs_us"] = best_cpu_us(lambda: lk.aba_batch(args, Q, V, T, QDD), 1, 21) / n_states
    out["load_end"] = _load()
    return out


def print_split(r: dict) -> None:
    aba = r["aba_us"]
    print(f"\none plant evaluation of {r['system']} (CPU time, best of 7; load average {r['load_start']} at the start, "
          f"{r['load_end']} at the end)\n")
    print("| per call | µs | × pin.aba |")
    print("|---|---:|---:|")
    rows = [("`pin.aba` (rigid, C++, from Python)", aba),
            ("one plant evaluation, `System.forward_dynamics` (from Python)", r["forward_dynamics_us"]),
            ("its kernel alone (`plant_accelerations`, called directly, preallocated arrays)", r["kernel_alone_us"]),
            ("numba's dispatch alone (same six arguments, a kernel that returns at once)", r["dispatch_us"]),
            ("the kernel per state inside a compiled loop", r["kernel_in_compiled_loop_us"])]
    if "loop_rhs_us" in r:
        rows.append(("the compiled closed loop's right-hand side per state (`_loop_kernel.aba_batch`)", r["loop_rhs_us"]))
    for label, us in rows:
        print(f"| {label} | {us:.2f} | {us / aba:.2f} |")
    print(f"| MuJoCo `mj_forward` (quoted from issue 17, not measured) | | {MUJOCO_FORWARD_OVER_ABA:.1f} |")
    print(f"  Python side of forward_dynamics (method, workspace, output array): {r['forward_dynamics_us'] - r['kernel_alone_us']:.2f} µs")


def plant_eval(name="paper") -> dict:
    system = urvm.load_system(name)
    rng = np.random.default_rng(0)
    q = system.neutral()
    q[7:] = rng.uniform(-1, 1, system.nq - 7)
    v = rng.normal(size=system.nv) * 0.3
    tau = rng.normal(size=system.nv) * 10
    data = system.model.createData()
    reference = system.with_engine("reference")
    system.warm_up()
    aba = best_us(lambda: pin.aba(system.model, data, q, v, tau))
    fd = best_us(lambda: system.forward_dynamics(q, v, tau))
    fd_ref = best_us(lambda: reference.forward_dynamics(q, v, tau))
    qdd = system.forward_dynamics(q, v, tau)
    jw = best_us(lambda: system.junction_wrenches(q, v, qdd), number=1000)
    jw_ref = best_us(lambda: reference.junction_wrenches(q, v, qdd), number=1000)
    return {"system": name, "nv": system.nv, "bodies_with_hydro": len(system.hydro_table.joints), "aba_us": aba, "forward_dynamics_us": fd,
            "ratio_to_aba": fd / aba, "junction_us": jw, "reference_engine_forward_dynamics_us": fd_ref,
            "reference_engine_junction_us": jw_ref, "speed_up_over_reference": fd_ref / fd,
            "engines_max_abs_difference": float(np.abs(reference.forward_dynamics(q, v, tau) - qdd).max())}


def open_loop_run(name="paper", duration=60.0, dt=0.05) -> dict:
    system = urvm.load_system(name).warm_up()
    t0 = time.perf_counter()
    r = simulate(system, duration, dt=dt, joint_torque=[40.0, 0.0, 0.0])
    wall = time.perf_counter() - t0
    ref = simulate(system, duration, dt=dt / 10, joint_torque=[40.0, 0.0, 0.0], record_every=10)
    err_pos = np.abs(r.position - ref.position).max()
    err_euler = np.degrees(np.abs(r.euler - ref.euler).max())
    err_joint = np.abs(r.q[:, 7:] - ref.q[:, 7:]).max()
    return {"system": name, "duration_s": duration, "dt_s": dt, "wall_s": wall, "real_time_factor": duration / wall,
            "max_position_error_vs_dt/10_m": err_pos, "max_euler_error_vs_dt/10_deg": err_euler, "max_joint_error_vs_dt/10_rad": err_joint}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    print(header())
    split = plant_split(loop="--no-loop" not in argv)
    print_split(split)
    rows = [plant_eval(n) for n in ("paper", "workclass-oberon7", "bluerov2-alpha5")]
    print(f"\n{'system':20s} {'nv':>3s} {'aba us':>8s} {'fd us':>8s} {'fd/aba':>7s} {'junction us':>12s}"
          f" {'reference fd us':>16s} {'junction us':>12s} {'speed-up':>9s}")
    for r in rows:
        print(f"{r['system']:20s} {r['nv']:3d} {r['aba_us']:8.2f} {r['forward_dynamics_us']:8.2f} {r['ratio_to_aba']:7.1f} {r['junction_us']:12.1f}"
              f" {r['reference_engine_forward_dynamics_us']:16.1f} {r['reference_engine_junction_us']:12.1f} {r['speed_up_over_reference']:8.1f}x")
    print("  (fd: forward dynamics with all hydrodynamics; reference: System.with_engine('reference'), the Jacobian path)")
    run = open_loop_run()
    print(f"\n60 s open-loop run of paper (pilot torque 40 N m), RKMK4 dt = {run['dt_s']} s: {run['wall_s']:.2f} s wall, "
          f"{run['real_time_factor']:.0f}x real time")
    print(f"  error against dt/10: position {run['max_position_error_vs_dt/10_m']:.2e} m, attitude "
          f"{run['max_euler_error_vs_dt/10_deg']:.2e} deg, joints {run['max_joint_error_vs_dt/10_rad']:.2e} rad")
    if "--json" in argv:
        print(json.dumps({"split": split, "plant": rows, "open_loop": run}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
