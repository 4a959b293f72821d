"""Campaign throughput: runs per minute with 1 and 2 workers, and the machinery's overhead per run.

Workload: the paper scenario shortened to ``--duration`` seconds (default 10), ``--samples``
draws (default 6) of the added-mass and drag errors (uniform 0-40 %), controllers ``smc`` and
``hinf``; so ``2 x samples`` runs and ``samples`` H-infinity designs (one per drawn model) per
repetition.

Measured, in this order:

1. **bare loop**: ``run_scenario`` on every run, one after the other, in this process;
2. **campaign, 1 worker** and **campaign, 2 workers**: ``run_campaign(..., scheduler=...)`` on a
   local cluster started beforehand and warmed up (modules imported, system loaded, one
   synthesis done), into a fresh folder, so that the figure is the steady-state throughput
   (the two clusters are up together; the idle one costs little);
3. **cold start**: ``run_campaign(..., workers=2)`` end to end, cluster start included.

The overhead per run is ``(T_campaign_1worker - T_bare) / runs``, relative to the bare loop's
time per run (target: <= 5 %). It is also given in CPU time (this process, which holds the
local scheduler, plus every worker process, against the bare loop's CPU time), and as
**machinery time**: the 1-worker campaign's wall time minus the time spent inside the design
and run functions (the table's ``design_s`` and ``wall_s``), i.e. scheduling, transfers, the
client's bookkeeping and the table, measured within one campaign and so free of the
run-to-run noise of a shared machine. The speed-up is ``T_campaign_1worker /
T_campaign_2workers`` (target: >= 1.8 on two cores; it needs both cores free).

Each figure is summed over ``--repeat`` repetitions (default 3), each with its own campaign
seed; the bare loop and both clusters run the same campaigns (the time of a synthesis
depends on the model), one after the other within a repetition, and the in-process design
cache (``design_hinf_cached``) is emptied before each measurement, here and in the workers,
so that every measurement does all the work. Other jobs on the machine only add time: read
the load average printed with the figures.

``--engine compiled|python`` (default ``python`` for this comparison, as before the engine
choice) is the campaigns' and the bare loop's engine.

**Throughput** (``--throughput``, issue 17's targets): runs per minute of a campaign on a warm
2-worker local cluster, the runs of 60 s (``--duration``) of the paper scenario, each sample
its own model error, thruster lag, pilot torque and current (as the shipped ``robustness``):

* (a) ``smc``, ``--smc-runs`` runs (default 256);
* (b) ``smc+hinf`` with a new H-infinity design per run (the model error differs per sample;
  ``gains.smc+hinf.synthesis=fast``, the Riccati route), ``--hinf-runs`` runs (default 96);

each ``--repeat`` times (best kept, each with its own seed), with the CPU time per run (this
process with the scheduler, plus the workers), which does not depend on what else the machine
runs, and the load average. Example:
``python -m benchmarks.bench_campaign --throughput --engine compiled --repeat 2``.

Run: ``python -m benchmarks.bench_campaign`` (from the repository root). Like any script that
starts a local Dask cluster, it must be run as a file with a ``__main__`` guard.
"""

from __future__ import annotations

import os

# The workers of a Dask cluster run with one BLAS thread (the nanny sets these); so does the
# bare loop here, or the comparison would not be like for like. Set before NumPy is imported.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import contextlib  # noqa: E402
import json  # noqa: E402
import shutil
import tempfile  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from importlib import metadata  # noqa: E402
from pathlib import Path  # noqa: E402

try:
    from benchmarks.machine import header
except ImportError:  # run as a script from the folder
    from machine import header


def workload(duration: float, samples: int, seed: int) -> dict:
    return {
        "name": "bench",
        "scenario": "paper",
        "overrides": [f"duration={duration}"],
        "controllers": ["smc", "hinf"],
        "samples": samples,
        "seed": seed,
        "vary": {"model_error.added_mass": {"distribution": "uniform", "low": 0.0, "high": 0.4},
                 "model_error.damping": {"distribution": "uniform", "low": 0.0, "high": 0.4}},
    }


def warm_up(engine: str = "python") -> int:
    """Import what a run needs, load the system and do one synthesis (on a model no run uses);
    with the compiled engine, load its kernels too."""
    warnings.simplefilter("ignore")
    import urvm
    from urvm.control.registry import make_controller
    from urvm.sim.run import run_scenario  # noqa: F401

    system = urvm.load_system("paper")
    system.warm_up()
    model = system.scaled(added_mass=1.77, damping=1.77)
    make_controller("hinf", model, dt=0.02)
    make_controller("hinf", model, dt=0.02, synthesis="fast")
    make_controller("smc", model, dt=0.02)
    if engine == "compiled":
        from urvm.sim.compiled import warm_up as warm_compiled

        warm_compiled()
    return os.getpid()


def throughput_workload(kind: str, runs: int, duration: float, seed: int) -> dict:
    """(a) ``smc`` or (b) ``smc+hinf`` with a new (fast) design per run: ``runs`` samples of the
    shipped robustness campaign's variations."""
    from urvm.studies.campaign.spec import load_campaign, campaign_to_dict

    robustness = campaign_to_dict(load_campaign("robustness"))
    overrides = [f"duration={duration}"]
    if kind == "smc+hinf":
        overrides.append("gains.smc+hinf.synthesis=fast")
    return {"name": f"throughput-{kind}", "scenario": "paper", "overrides": overrides, "controllers": [kind],
            "samples": runs, "seed": seed, "vary": robustness["vary"]}


def throughput(client, data: dict, engine: str) -> dict:
    """One campaign on the warm cluster: wall, CPU (client + scheduler + workers) and runs/min."""
    from urvm.studies.campaign.runner import run_campaign
    from urvm.studies.campaign.spec import campaign_from_dict

    campaign = campaign_from_dict(data)
    out = Path(tempfile.mkdtemp(prefix="urvm-bench-"))
    try:
        client.run(forget_designs)
        load0 = os.getloadavg()
        w0, c0 = client.run(time.process_time), time.process_time()
        t0 = time.perf_counter()
        df = run_campaign(campaign, out, scheduler=client.scheduler.address, report=False, engine=engine)
        wall = time.perf_counter() - t0
        cpu = time.process_time() - c0 + sum(client.run(time.process_time)[w] - w0[w] for w in w0)
        n = len(df)
        assert (df["status"] == "ok").all(), df["error"].tolist()[:3]
        return {"runs": n, "wall_s": wall, "cpu_s": cpu, "runs_per_min": 60 * n / wall, "cpu_ms_per_run": 1000 * cpu / n,
                "cpu_runs_per_min_per_core": 60 * n / cpu, "batch_size": df.attrs.get("batch_size"),
                "design_s_median": float(df["design_s"].median()) if "design_s" in df else None,
                "engine_used": sorted(set(df["engine_used"])), "load_before": load0, "load_after": os.getloadavg()}
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main_throughput(args) -> dict:
    import dask
    from distributed import Client, LocalCluster

    out = {"engine": args.engine, "duration_s": args.duration, "workers": 2, "repeat": args.repeat, "results": {}}
    with dask.config.set({"distributed.worker.profile.enabled": False}):  # as run_campaign does
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
            with Client(lc, set_as_default=False) as client:
                warm_up(args.engine)
                client.run(warm_up, args.engine)
                for kind, runs in (("smc", args.smc_runs), ("smc+hinf", args.hinf_runs)):
                    trials = []
                    for rep in range(args.repeat):
                        r = throughput(client, throughput_workload(kind, runs, args.duration, 100 + rep), args.engine)
                        trials.append(r)
                        print(f"  {kind:9s} rep {rep}: {r['runs']} runs in {r['wall_s']:.1f} s = {r['runs_per_min']:.0f} "
                              f"runs/min, {r['cpu_ms_per_run']:.0f} ms CPU a run (batch {r['batch_size']}), load "
                              f"{r['load_before'][0]:.1f} -> {r['load_after'][0]:.1f}", flush=True)
                    out["results"][kind] = {"best": max(trials, key=lambda r: r["runs_per_min"]), "trials": trials}
    if args.json:
        print(json.dumps(out, indent=2))
        return out
    print(header())
    print(f"throughput, engine {args.engine}, 2 workers, {args.duration:g} s runs, best of {args.repeat}:")
    targets = {"smc": 1000, "smc+hinf": 300}
    for kind, res in out["results"].items():
        b = res["best"]
        print(f"  {kind:9s} {b['runs_per_min']:7.0f} runs/min by the wall clock (target >= {targets[kind]}); "
              f"{b['cpu_ms_per_run']:.0f} ms CPU a run = {2 * b['cpu_runs_per_min_per_core']:.0f} runs/min on 2 free cores; "
              f"load {b['load_before'][0]:.1f} -> {b['load_after'][0]:.1f}")
    return out


def forget_designs() -> None:
    """Empty the in-process H-infinity design cache, so that a repeated measurement does all the work."""
    from urvm.control.hinf import controller as hinf_controller

    cached = getattr(hinf_controller, "_cached_design", None)
    if cached is not None and hasattr(cached, "cache_clear"):
        cached.cache_clear()


def bare_loop(campaign) -> tuple[float, float]:
    """Wall and CPU time (this process) of ``run_scenario`` on every run, one after the other."""
    from urvm.studies.campaign.spec import expand_runs
    from urvm.sim.run import run_scenario

    runs = expand_runs(campaign)
    forget_designs()
    t0, c0 = time.perf_counter(), time.process_time()
    for run in runs:
        run_scenario(run.scenario, run.controller, engine=campaign.engine)
    return time.perf_counter() - t0, time.process_time() - c0


def campaign_on(client, campaign) -> tuple[float, float, dict]:
    """Wall time and CPU time (this process, with the local scheduler, plus every worker) of a campaign."""
    from urvm.studies.campaign.runner import run_campaign

    out = Path(tempfile.mkdtemp(prefix="urvm-bench-"))
    try:
        client.run(forget_designs)
        w0, c0 = client.run(time.process_time), time.process_time()
        t0 = time.perf_counter()
        df = run_campaign(campaign, out, scheduler=client.scheduler.address, report=False)
        wall = time.perf_counter() - t0
        cpu = time.process_time() - c0 + sum(client.run(time.process_time)[w] - w0[w] for w in w0)
        assert (df["status"] == "ok").all(), df["error"].tolist()
        inside = float(df["wall_s"].sum() + df[df["design_key"] != ""].drop_duplicates("design_key")["design_s"].sum())
        return wall, cpu, {**df.attrs, "inside_tasks_s": inside}
    finally:
        shutil.rmtree(out, ignore_errors=True)


def cold_start(campaign, workers: int) -> float:
    from urvm.studies.campaign.runner import run_campaign

    out = Path(tempfile.mkdtemp(prefix="urvm-bench-"))
    try:
        t0 = time.perf_counter()
        run_campaign(campaign, out, workers=workers, report=False)
        return time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time per run, s (default 10)")
    parser.add_argument("--samples", type=int, default=6, help="samples (runs = 2 x samples; default 6)")
    parser.add_argument("--repeat", type=int, default=3, help="repetitions, each with its own seed (default 3)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--engine", choices=("python", "compiled"), default=None,
                        help="the runs' engine (default: python for the comparison, compiled with --throughput)")
    parser.add_argument("--throughput", action="store_true",
                        help="only the throughput of (a) smc and (b) smc+hinf with a new design per run (60 s runs)")
    parser.add_argument("--smc-runs", type=int, default=256, help="--throughput: runs of (a) (default 256)")
    parser.add_argument("--hinf-runs", type=int, default=96, help="--throughput: runs of (b) (default 96)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    if args.throughput:
        args.engine = args.engine or "compiled"
        if "--duration" not in (argv if argv is not None else __import__("sys").argv[1:]):
            args.duration = 60.0
        return main_throughput(args)
    args.engine = args.engine or "python"

    import dask
    from distributed import Client, LocalCluster

    from urvm.studies.campaign.spec import campaign_from_dict, expand_runs

    # One seed per repetition; the same campaigns for the bare loop and the clusters (the time
    # of a synthesis depends on the model), and the design caches emptied before each.
    campaigns = [campaign_from_dict({**workload(args.duration, args.samples, seed), "engine": args.engine})
                 for seed in range(1, args.repeat + 1)]
    n = sum(len(expand_runs(c)) for c in campaigns)
    warm_up(args.engine)
    import pandas  # noqa: F401 - the client's first import of pandas/pyarrow is not a per-run cost
    import pyarrow.parquet  # noqa: F401

    # Both clusters up and warm before anything is timed; then, repetition by repetition, the
    # bare loop and the two campaigns one after the other, so that a change of the machine's
    # load spreads over all three.
    t_bare = cpu_bare = 0.0
    timings = {w: {"wall_s": 0.0, "cpu_s": 0.0, "inside_tasks_s": 0.0, "designs": 0} for w in (1, 2)}
    with contextlib.ExitStack() as stack:
        stack.enter_context(dask.config.set({"distributed.worker.profile.enabled": False}))  # as run_campaign does
        clients = {}
        for workers in (1, 2):
            lc = stack.enter_context(LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                  dashboard_address=None))
            clients[workers] = stack.enter_context(Client(lc, set_as_default=False))
            clients[workers].run(warm_up, args.engine)
        for c in campaigns:
            w, cp = bare_loop(c)
            t_bare, cpu_bare = t_bare + w, cpu_bare + cp
            for workers, client in clients.items():
                w, cp, attrs = campaign_on(client, c)
                t = timings[workers]
                t["wall_s"] += w
                t["cpu_s"] += cp
                t["inside_tasks_s"] += attrs["inside_tasks_s"]
                t["designs"] += attrs["designs"]
    t_cold = cold_start(campaign_from_dict({**workload(args.duration, args.samples, 1000), "engine": args.engine}), 2)

    t1, t2 = timings[1]["wall_s"], timings[2]["wall_s"]
    per_run_bare = t_bare / n
    overhead = (t1 - t_bare) / n
    cpu_overhead = (timings[1]["cpu_s"] - cpu_bare) / n
    machinery = (t1 - timings[1]["inside_tasks_s"]) / n  # campaign time outside the design and run functions
    out = {
        "workload": {"runs": n, "designs": timings[1]["designs"], "duration_s": args.duration, "controllers": ["smc", "hinf"],
                     "repetitions": args.repeat},
        "bare_loop": {"wall_s": t_bare, "cpu_s": cpu_bare, "runs_per_min": 60 * n / t_bare, "s_per_run": per_run_bare},
        "campaign_1_worker": {"wall_s": t1, "cpu_s": timings[1]["cpu_s"], "runs_per_min": 60 * n / t1},
        "campaign_2_workers": {"wall_s": t2, "cpu_s": timings[2]["cpu_s"], "runs_per_min": 60 * n / t2},
        "speedup_2_over_1": t1 / t2,
        "overhead_per_run_s": overhead,
        "overhead_pct": 100 * overhead / per_run_bare,
        "cpu_overhead_per_run_s": cpu_overhead,
        "cpu_overhead_pct": 100 * cpu_overhead / (cpu_bare / n),
        "machinery_per_run_s": machinery,
        "machinery_pct": 100 * machinery / (timings[1]["inside_tasks_s"] / n),
        "cold_start_2_workers_s": t_cold,
        "load_average_after": os.getloadavg(),
        "versions": {p: _version(p) for p in ("dask", "distributed", "pyarrow", "pandas")},
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return out
    print(header())
    print("campaign libraries: " + ", ".join(f"{k} {v}" for k, v in out["versions"].items()))
    print(f"workload: {args.repeat} x {n // args.repeat} runs of {args.duration:g} s (smc and hinf on {args.samples} "
          f"model-error draws per seed), {out['workload']['designs']} H-infinity designs in all")
    print(f"  bare loop of run_scenario    {t_bare:7.2f} s  {out['bare_loop']['runs_per_min']:7.1f} runs/min  ({per_run_bare:.3f} s/run)")
    print(f"  campaign, 1 worker           {t1:7.2f} s  {out['campaign_1_worker']['runs_per_min']:7.1f} runs/min")
    print(f"  campaign, 2 workers          {t2:7.2f} s  {out['campaign_2_workers']['runs_per_min']:7.1f} runs/min")
    print(f"  speed-up 2 / 1 workers       {out['speedup_2_over_1']:7.2f} x   (target >= 1.8)")
    print(f"  overhead per run vs bare     {1000 * overhead:7.1f} ms  {out['overhead_pct']:+6.1f} %   (target <= 5 %; wall time)")
    print(f"  CPU overhead per run         {1000 * cpu_overhead:7.1f} ms  {out['cpu_overhead_pct']:+6.1f} %   "
          "(CPU of client, scheduler and workers against the bare loop's)")
    print(f"  machinery time per run       {1000 * machinery:7.1f} ms  {out['machinery_pct']:+6.1f} %   "
          "(1 worker: campaign wall time minus the time inside the design and run functions)")
    print(f"  cold start, 2 workers        {t_cold:7.2f} s  (one more seed; cluster start and first imports included)")
    print(f"load average after: {os.getloadavg()}")
    return out


def _version(pkg: str):
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return None


if __name__ == "__main__":
    main()
