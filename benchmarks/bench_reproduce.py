"""Time ``urvm.studies.reproduce.reproduce`` complete: every run, figures, summary and report.

Targets (issue 17): ``urvm reproduce`` warm (numba's cache filled) in at most 5 s, and the
first one after installing (an empty cache) in at most 30 s with a progress line from the
first second. Prints the machine description, the total wall time, and where it went (per
run: controller build, i.e. the H-infinity synthesis, and simulation).

Run: ``python -m benchmarks.bench_reproduce [--workers N] [--serial] [--duration S] [--json]``.
``--serial`` also times ``workers=1`` for comparison. ``--cli`` times the command itself as a
user runs it, in a fresh interpreter (interpreter start and imports included): warm, and with
``--cold`` also once with an empty numba cache (``NUMBA_CACHE_DIR`` a new folder: every
kernel the command uses is compiled), each with the time to its first progress line.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time

try:
    from benchmarks.machine import header
except ImportError:  # run as a script from the folder
    from machine import header


def time_reproduce(workers: int, duration: float | None) -> dict:
    from urvm.studies.reproduce import reproduce

    with tempfile.TemporaryDirectory() as out:
        cpu0 = _cpu()
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        summary = reproduce(out, workers=workers, duration=duration)
        wall = time.perf_counter() - t0
        cpu = _cpu() - cpu0
    runs = {n: {"build_s": r["controller_build_time_s"], "sim_s": r["sim_wall_time_s"]} for n, r in summary["runs"].items()}
    return {"workers": workers, "duration_s": summary["scenario"]["duration"], "wall_s": wall, "cpu_s": cpu,
            "load_before": load0, "runs": runs,
            "hinf": summary["hinf"], "comparison": summary["comparison"]["improvements"]}


def time_cli(cold: bool) -> dict:
    """``urvm reproduce --out <tmp>`` in a fresh interpreter: wall time, time to the first line
    on stderr (the progress display), CPU seconds of the command and its workers."""
    import subprocess

    env = dict(os.environ, MPLBACKEND="Agg")
    with tempfile.TemporaryDirectory() as out, tempfile.TemporaryDirectory() as cache:
        if cold:
            env["NUMBA_CACHE_DIR"] = cache
        load0 = os.getloadavg()[0]
        kids0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "urvm.cli", "reproduce", "--out", out], env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        first = None
        lines = 0
        for _ in proc.stderr:
            lines += 1
            if first is None:
                first = time.perf_counter() - t0
        rc = proc.wait()
        wall = time.perf_counter() - t0
        kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (kids.ru_utime - kids0.ru_utime) + (kids.ru_stime - kids0.ru_stime)
    return {"cache": "empty" if cold else "warm", "exit": rc, "wall_s": wall, "first_line_s": first, "cpu_s": cpu,
            "stderr_lines": lines, "load_before": load0, "load_after": os.getloadavg()[0]}


def _cpu() -> float:
    """CPU seconds of this process and its reaped children (the worker processes)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--serial", action="store_true", help="also time workers=1")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds per run (default: the scenario's 60 s)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--cli", action="store_true", help="time the command `urvm reproduce` itself, warm")
    p.add_argument("--cold", action="store_true", help="with --cli: also once with an empty numba cache")
    args = p.parse_args(argv)
    print(header())
    if args.cli:
        time_cli(False)  # fills the cache (the first run after installing, when it was empty) and the file cache
        rows = ([time_cli(True)] if args.cold else []) + [time_cli(False)]
        for row in rows:
            target = 30.0 if row["cache"] == "empty" else 5.0
            verdict = "within" if row["wall_s"] <= target else "OVER"
            print(f"urvm reproduce, numba cache {row['cache']}: {row['wall_s']:.1f} s wall ({verdict} the {target:g} s target), "
                  f"first progress line after {row['first_line_s']:.2f} s, {row['cpu_s']:.1f} CPU s in all processes, "
                  f"{row['stderr_lines']} lines on stderr (not a terminal); load average {row['load_before']:.2f} before, "
                  f"{row['load_after']:.2f} after")
        if args.json:
            print(json.dumps(rows, indent=2, default=str))
        return 0
    t_import = time.perf_counter()
    import urvm.studies.reproduce  # noqa: F401  (import time is part of what a user waits for, shown apart)

    print(f"import urvm.studies.reproduce: {time.perf_counter() - t_import:.2f} s")
    rows = [time_reproduce(args.workers, args.duration)]
    if args.serial and args.workers != 1:
        rows.append(time_reproduce(1, args.duration))
    for row in rows:
        verdict = "within" if row["wall_s"] <= 5.0 else "OVER"
        print(f"\nreproduce (paper, {row['duration_s']:g} s per run, {row['workers']} worker(s)): "
              f"{row['wall_s']:.1f} s wall — {verdict} the 5 s target (warm, imports not included); {row['cpu_s']:.1f} CPU s in all processes "
              f"(load average {row['load_before']:.2f} before: other jobs on the machine lengthen the wall time)")
        print(f"  {'run':14s} {'build s':>8s} {'sim s':>8s}")
        for name, r in row["runs"].items():
            print(f"  {name:14s} {r['build_s']:8.2f} {r['sim_s']:8.2f}")
    if args.json:
        print(json.dumps(rows, indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
