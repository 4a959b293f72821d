"""The compiled closed loop against its parts and the Python loop, in one process.

Run::

    python -m benchmarks.bench_loop [--quick] [--repeat 5] [--batch 64] [--json]

Measured (CPU time of the process, ``time.process_time``, best of ``--repeat``; the load
average is printed before and after):

* ``pin.aba`` of the paper system (rigid, C++), the plant's ``forward_dynamics`` (one plant
  evaluation, from Python), the compiled engine's right-hand side (the ABA with added mass)
  per state inside one compiled loop, and one compiled closed-loop step (a 60 s run's CPU
  time over its 3 000 steps);
* the real-time factor of the paper scenario's 60 s run (``run_scenario``'s inputs, the
  controller built once and not timed) on the Python and the compiled engine, for smc, hinf,
  smc+hinf and each with the coupling feedforward, with the gap to the limit: the factor a
  step would give if it cost only its four plant evaluations at ``pin.aba``'s price;
* the batch throughput: ``--batch`` 60 s SMC runs (each its own model error and pilot) in one
  ``simulate_batch`` call on 2 threads, runs per minute by the wall clock (the controllers'
  construction timed apart).

The kernels are compiled (or loaded from numba's cache) before any timing, and the compile /
load time is printed. Benchmarks measure and print; nothing is asserted.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

try:
    from benchmarks.bench_plant import _load, best_cpu_us, cycling_calls, random_states
    from benchmarks.machine import header
except ImportError:  # run as a script from the folder
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from bench_plant import _load, best_cpu_us, cycling_calls, random_states
    from machine import header

RUNS = ("smc", "hinf", "smc+hinf", "smc+ff", "hinf+ff", "smc+hinf+ff")


def best_cpu(fn, repeat: int) -> float:
    """Best CPU time of ``fn()`` over ``repeat`` calls, s."""
    out = []
    for _ in range(repeat):
        c0 = time.process_time()
        fn()
        out.append(time.process_time() - c0)
    return min(out)


def run(quick: bool = False, repeat: int = 5, batch: int = 64) -> dict:
    import urvm
    from urvm.sim import compiled
    from urvm.sim import run as R
    from urvm.sim.scenario import load_scenario
    from urvm.sim.simulator import simulate

    if quick:
        repeat, batch = 2, 16
    print(header())
    print(f"load average at the start: {_load()}")
    t0 = time.perf_counter()
    urvm.load_system("paper").warm_up()
    t_dyn = time.perf_counter() - t0
    t0 = time.perf_counter()
    compiled.warm_up()
    t_loop = time.perf_counter() - t0
    kernel = compiled._loop_kernel()
    sc = load_scenario("paper")
    plant = R.build_plant(sc)
    n_states = 200 if quick else 2000
    Q, V, T, QDD = random_states(plant.model, n_states)
    args = plant.predictor()._args
    t0 = time.perf_counter()
    kernel.aba_batch(args, Q[:1], V[:1], T[:1], QDD[:1])
    t_bench_kernel = time.perf_counter() - t0
    print(f"kernels ready: dynamics {t_dyn:.2f} s, closed loop {t_loop:.2f} s, the benchmark's ABA loop {t_bench_kernel:.2f} s "
          "(wall; compilation the first time, numba's cache afterwards)")

    _, aba, fd = cycling_calls(plant, Q, V, T)
    n_calls = 2000 if quick else 20000
    us_aba = best_cpu_us(aba, n_calls, repeat)
    us_fd = best_cpu_us(fd, n_calls, repeat)
    us_rhs = best_cpu(lambda: kernel.aba_batch(args, Q, V, T, QDD), repeat * 3) / n_states * 1e6

    # closed-loop runs
    rows = []
    for name in RUNS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ctrl = R.build_controller(sc, name, plant)
        q0, v0 = R.initial_state(sc, plant)
        kw = dict(dt=sc.dt, controller=ctrl, actuator=R.build_actuator(sc, plant),
                  joint_torque=R._joint_torque(sc, plant), q0=q0, v0=v0)
        cpu = {}
        for engine in ("python", "compiled"):
            simulate(plant, 1.0, engine=engine, **kw)  # first-call costs out of the timing
            cpu[engine] = best_cpu(lambda: simulate(plant, sc.duration, engine=engine, **kw), repeat)
        rows.append((name, cpu["python"], cpu["compiled"]))
    n_steps = int(round(sc.duration / sc.dt))
    limit = sc.duration / (n_steps * 4 * us_aba * 1e-6)

    # batch
    from urvm.control.registry import make_controller

    c0 = time.process_time()
    runs = []
    for b in range(batch):
        ctrl = make_controller("smc", plant.scaled(added_mass=1.0 + 0.4 * b / batch, damping=1.2), dt=sc.dt)
        runs.append(compiled.BatchRun(controller=ctrl, joint_torque=np.array([40.0, 10.0 * (b % 3), 0.0])))
    build = (time.process_time() - c0) / batch
    compiled.simulate_batch(plant, 1.0, runs[:2], dt=sc.dt, threads=2)  # compiled / loaded before the clock
    walls = []
    for _ in range(max(2, repeat // 2)):
        w0, c1 = time.perf_counter(), time.process_time()
        compiled.simulate_batch(plant, sc.duration, runs, dt=sc.dt, threads=2)
        walls.append((time.perf_counter() - w0, time.process_time() - c1))
    wall, cpu_b = min(walls)
    per_min = batch / wall * 60.0
    per_min_built = batch / (wall + build * batch) * 60.0

    print()
    print("| per call (CPU time, best of %d) | µs | × pin.aba |" % repeat)
    print("|---|---:|---:|")
    print(f"| pin.aba (rigid, C++, from Python) | {us_aba:.2f} | 1.0 |")
    print(f"| one plant evaluation, `forward_dynamics` (from Python) | {us_fd:.2f} | {us_fd / us_aba:.1f} |")
    print(f"| the compiled engine's right-hand side (ABA with added mass, in a compiled loop) | {us_rhs:.2f} | {us_rhs / us_aba:.1f} |")
    for name, py, co in rows:
        if name == "smc":
            print(f"| one compiled closed-loop step, smc (60 s run / {n_steps} steps) | {co / n_steps * 1e6:.2f} | "
                  f"{co / n_steps * 1e6 / us_aba:.1f} |")
    print()
    print(f"paper scenario, 60 s, dt {sc.dt} s: real-time factor by CPU time, best of {repeat}; "
          f"the limit = 4 plant evaluations a step at pin.aba's price = {limit:.0f}×")
    print()
    print("| run | python × real time | compiled × real time | compiled / python | compiled / limit |")
    print("|---|---:|---:|---:|---:|")
    figures = {"pin_aba_us": us_aba, "forward_dynamics_us": us_fd, "compiled_rhs_us": us_rhs, "limit_x": limit, "runs": {}}
    for name, py, co in rows:
        rp, rc = sc.duration / py, sc.duration / co
        print(f"| {name} | {rp:.0f} | {rc:.0f} | {rc / rp:.1f} | {rc / limit:.2f} |")
        figures["runs"][name] = {"python_x": rp, "compiled_x": rc, "compiled_step_us": co / n_steps * 1e6}
    print()
    print(f"batch: {batch} SMC runs of 60 s in one simulate_batch call, 2 threads: {wall:.2f} s wall, {cpu_b:.2f} s CPU, "
          f"**{per_min:.0f} runs/min** ({per_min_built:.0f} runs/min with each controller's construction, "
          f"{build * 1e3:.1f} ms a run, on one core)")
    print(f"load average at the end: {_load()}")
    figures.update({"batch_runs": batch, "batch_wall_s": wall, "batch_cpu_s": cpu_b, "batch_runs_per_min": per_min,
                    "batch_runs_per_min_with_build": per_min_built,
                    "compile_or_load_s": {"dynamics": t_dyn, "loop": t_loop, "bench_aba_loop": t_bench_kernel}})
    return figures


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--json", action="store_true", help="print the figures as JSON after the tables")
    args = parser.parse_args(argv)
    figures = run(args.quick, args.repeat, args.batch)
    if args.json:
        print(json.dumps(figures, indent=2))
    return figures


if __name__ == "__main__":
    main()
