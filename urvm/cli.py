"""The ``urvm`` command line: a thin parser over the library.

Every command parses its arguments and calls one library function. One error path
(docs/reliability.md): every failure ends in one line ``urvm: error: ...`` on stderr and exit
status 2, without a traceback:

* a :class:`UrvmError` (bad file, bad parameter, diverged run) is printed as it is;
* a bad command line (argparse) likewise, naming the option;
* a missing optional package names the package;
* any other exception is a bug: ``urvm: error: internal error: ...`` and a hint to rerun
  with ``--debug``, which prints the traceback before that line.

Warnings are one line each, ``urvm: warning: ...``. Ctrl-C exits with 130.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import traceback
import warnings
from pathlib import Path

import numpy as np

from urvm.errors import OutputError, ResultError, UrvmError, shorten
from urvm.studies.progress import ProgressBar


def _floats(text: str, option: str = "--torque") -> list[float]:
    try:
        values = [float(x) for x in text.replace(",", " ").split()]
    except ValueError:
        raise UrvmError(f"{option}: expected numbers separated by commas, got {shorten(text)}") from None
    if not all(math.isfinite(x) for x in values):
        raise UrvmError(f"{option}: every value must be a finite number, got {shorten(text)}")
    return values


# --------------------------------------------------------------------------- argument types
def _seconds(text: str) -> float:
    """An argparse type: a positive, finite number of seconds."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number of seconds, got {shorten(text)}")
    return value


def _workers(text: str) -> int:
    """An argparse type: a number of worker processes, at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number of processes >= 1, got {shorten(text)}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1 (one process runs everything in turn), got {value}")
    return value


# --------------------------------------------------------------------------- output paths
def _writable_dir(path: Path, what: str) -> Path:
    """The nearest existing folder at or above ``path``, after checking it can be written; ``what`` names the option."""
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise OutputError(f"{what}: {probe} is a file, not a folder")
    try:  # a real probe: os.access says yes to root on a read-only file system
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as exc:
        raise OutputError(f"{what}: the folder {probe} cannot be written ({exc.strerror})") from None
    return probe


def check_out_dir(path, option: str = "--out", previous: str = "summary.json") -> Path | None:
    """Check an output folder before a run starts; say so (one line) when a previous run is overwritten."""
    if path is None:
        return None
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{option} {path}: exists and is a file, not a folder")
    _writable_dir(path, f"{option} {path}")
    if path.is_dir() and (path / previous).exists():
        print(f"urvm: note: {option} {path} holds a previous run; its files are overwritten", file=sys.stderr)
    return path


def check_out_file(path, option: str) -> Path | None:
    """Check an output file (e.g. an HTML replay) before a run starts."""
    if path is None:
        return None
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{option} {path}: is a folder; give the name of a file to write")
    if path.exists() and not os.access(path, os.W_OK):
        raise OutputError(f"{option} {path}: the file cannot be written (permission denied)")
    _writable_dir(path.parent, f"{option} {path}")
    return path


def _absolute(ref: str) -> str:
    """A file given on the command line made absolute (a result then finds it from anywhere); names kept."""
    path = Path(ref)
    return str(path.resolve()) if ":" not in ref and path.is_file() else ref


def _triples(values, option: str) -> list[tuple[float, float, float]]:
    out = []
    for text in values or []:
        numbers = _floats(text)
        if len(numbers) != 3:
            raise UrvmError(f"{option} needs 3 numbers (x,y,z or roll,pitch,yaw), got '{text}'")
        out.append(tuple(numbers))
    return out


def _cli_arms(args) -> list[dict]:
    """The arms of ``--arm`` with their ``--mount-frame``/``--mount-xyz``/``--mount-rpy`` (once for all, or once per arm)."""
    arms = list(args.arm or [])
    per_arm = {"mount_frame": list(args.mount_frame or []), "xyz": _triples(args.mount_xyz, "--mount-xyz"),
               "rpy": _triples(args.mount_rpy, "--mount-rpy")}
    options = {"mount_frame": "--mount-frame", "xyz": "--mount-xyz", "rpy": "--mount-rpy"}
    for key, values in per_arm.items():
        if values and not arms:
            raise UrvmError(f"{options[key]} needs --arm (it places the arms given with --arm)")
        if len(values) not in (0, 1, len(arms)):
            raise UrvmError(f"{options[key]} is given {len(values)} times for {len(arms)} arms: give it once (for every arm) or once per arm")
    mounts = []
    for i, urdf in enumerate(arms):
        mount = {"urdf": _absolute(urdf), "name": f"arm{i}" if len(arms) > 1 else "arm"}
        for key, values in per_arm.items():
            if values:
                mount[key] = values[i if len(values) > 1 else 0]
        mounts.append(mount)
    return mounts


def _system_given(args) -> bool:
    return bool(args.system or args.arm or args.mount_frame or args.mount_xyz or args.mount_rpy or args.strict_inertia)


def _inertia(args) -> str:
    return "strict" if args.strict_inertia else "repair"


def _load(args):
    """The System of the command line: ``SYSTEM`` (default ``paper``) with the ``--arm`` arms."""
    import urvm

    return urvm.load_system(_absolute(args.system or "paper"), arms=_cli_arms(args), inertia=_inertia(args))


def _scenario_with_cli_system(scenario, args):
    """``scenario`` with its system replaced or completed by ``SYSTEM``, ``--arm``, ``--mount-*``, ``--strict-inertia``.

    ``SYSTEM`` replaces the vehicle (a shipped name or a URDF); ``--arm`` replaces the arms of a
    composed scenario system (or adds arms to a named one, as ``urvm.load_system(name, arms=...)``).
    """
    from urvm.sim.scenario import ArmSpec, SystemSpec

    if not _system_given(args):
        return scenario
    current = scenario.system if isinstance(scenario.system, SystemSpec) else SystemSpec(vehicle=scenario.system)
    vehicle = _absolute(args.system) if args.system else current.vehicle
    arms = current.arms if not args.arm and not args.system else tuple(ArmSpec(**a) for a in _cli_arms(args))
    return scenario.with_changes(system=SystemSpec(vehicle=vehicle, arms=arms,
                                                   inertia="strict" if args.strict_inertia else current.inertia))


# --------------------------------------------------------------------------- model
def cmd_model_list(args) -> int:
    from urvm.model.registry import ROBOT_DATA_ARMS, shipped_systems

    for name, entry in sorted(shipped_systems().items()):
        print(f"{name:20s} {entry.get('description', '')}")
    print("\narms from example-robot-data (mount with --arm example-robot-data:NAME):", ", ".join(sorted(ROBOT_DATA_ARMS)))
    return 0


def cmd_model_show(args) -> int:
    from urvm.model_report import model_report

    system = _load(args)
    if args.write_urdf:
        check_out_file(args.write_urdf, "--write-urdf")
        Path(args.write_urdf).write_text(system.system_model.urdf_xml)
        print(f"composed URDF written to {args.write_urdf}")
    if args.json:
        print(json.dumps(model_report(system, as_dict=True), indent=2))
    else:
        print(model_report(system))
    return 0


def _load_scenario(name, overrides, duration=None):
    """The scenario, refused (not only warned about) when its step does not fit its duration."""
    from urvm.errors import StepWarning
    from urvm.sim.scenario import check_steps, load_scenario

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StepWarning)  # refused below, on one error line
        scenario = load_scenario(name, overrides or [])
    try:
        check_steps(duration or scenario.duration, scenario.dt, scenario.record_every)
    except UrvmError as exc:
        raise type(exc)(f"scenario {name}{' with --set' if overrides else ''}: {exc}") from None
    return scenario


# --------------------------------------------------------------------------- simulate
def cmd_simulate(args) -> int:
    out = check_out_dir(args.out, previous=f"runs/{args.controller or 'smc'}.npz" if args.scenario else "run.npz")
    check_out_file(args.replay, "--replay")
    progress = ProgressBar("simulate", enabled=not args.quiet and not args.json)
    if args.scenario:
        from urvm.sim.run import run_scenario

        for option, value, instead in (("--torque", args.torque, "--set pilot.0.torque=[...]"),
                                       ("--dt", args.dt, "--set dt=... (and control_dt)"),
                                       ("--meshcat", args.meshcat, "--replay FILE.html")):
            if value:
                raise UrvmError(f"{option} is for open-loop runs and cannot be used with --scenario: use {instead}")
        scenario = _scenario_with_cli_system(_load_scenario(args.scenario, args.set, args.duration), args)
        controller = args.controller or "smc"
        result, metrics = run_scenario(scenario, controller, out_dir=out, timeout_s=args.timeout, progress=progress,
                                       duration=args.duration, engine=args.engine)
        summary = {"scenario": args.scenario, "controller": controller, "metrics": metrics, "meta": result.meta}
    else:
        for option, value in (("--set", args.set), ("--controller", args.controller)):
            if value:
                raise UrvmError(f"{option} needs --scenario (an open-loop run has no scenario and no controller)")
        from urvm.sim.scenario import check_steps
        from urvm.sim.simulator import simulate

        check_steps(10.0 if args.duration is None else args.duration, args.dt or 0.05, where="--")

        system = _load(args)
        duration = 10.0 if args.duration is None else args.duration
        torque = np.zeros(system.n_joints)
        if args.torque:
            values = _floats(args.torque)
            if len(values) > system.n_joints:
                raise UrvmError(f"--torque has {len(values)} values but the system has {system.n_joints} joints")
            torque[: len(values)] = values
        viewer = _live_viewer(system, args.meshcat_host) if args.meshcat else None
        try:
            result = simulate(system, duration, dt=args.dt or 0.05, joint_torque=torque, progress=progress,
                              callback=viewer.update if viewer else None, timeout_s=args.timeout, engine=args.engine)
        finally:
            if viewer is not None:
                viewer.close()
        summary = {
            "system": system.name,
            "duration_s": duration,
            "final_position_m": result.position[-1].tolist(),
            "final_euler_deg": np.degrees(result.euler[-1]).tolist(),
            "max_junction_force_N": float(np.abs(result.junction_wrenches[..., :3]).max()) if system.arms else 0.0,
            "real_time_factor": result.meta["real_time_factor"],
        }
        if out:
            out.mkdir(parents=True, exist_ok=True)
            path = result.save(out / "run.npz")
            (out / "summary.json").write_text(json.dumps(summary, indent=2))
            summary["result_file"] = str(path)
    if args.replay:
        _write_replay(result, args.replay, saved=out is not None)
        summary["replay"] = args.replay
    if args.json:
        print(json.dumps(summary, indent=2, default=str))
    elif "metrics" in summary:
        m = summary["metrics"]
        pe, oe, cmd = m["position_error"], m["orientation_error"], m["command"]
        print(f"scenario {summary['scenario']}, controller {summary['controller']}, {m['duration_s']:g} s")
        print(f"  position error:    area {pe['area_m_s']:.4g} m s, peak {pe['peak_m']:.4g} m, final {pe['final_m']:.4g} m")
        print(f"  orientation error: area {oe['area_rad_s']:.4g} rad s, peak {np.degrees(oe['peak_rad']):.3g} deg, "
              f"final {np.degrees(oe['final_rad']):.3g} deg")
        print(f"  commanded wrench:  RMS {cmd['force']['rms_N']:.4g} N, {cmd['moment']['rms_Nm']:.4g} N m")
        for key in ("result_file", "replay"):
            if key in summary:
                print(f"  {key}: {summary[key]}")
    else:
        for key, value in summary.items():
            print(f"{key}: {value}")
    return 0


def _live_viewer(system, host=None):
    """A meshcat server started headless; prints its URL and never waits for a browser.

    Its web server listens on 127.0.0.1 unless ``host`` (``--meshcat-host``) says otherwise."""
    from urvm.viz.live import DEFAULT_HOST, LiveViewer

    try:
        viewer = LiveViewer(system, every=5, host=host or DEFAULT_HOST)
    except RuntimeError as exc:  # the server did not start: its last line says why (e.g. a bad --meshcat-host)
        last = [line for line in str(exc).splitlines() if line.strip()][-1:] or ["no reason given"]
        raise UrvmError(f"--meshcat: the live view's server on {host or DEFAULT_HOST} did not start: "
                        f"{last[0].strip()[:300]}") from None
    print(f"meshcat live view: open {viewer.url}", file=sys.stderr)
    return viewer


def _replay_system(result, source="the result"):
    from urvm.system import system_from_spec

    spec = result.meta.get("system")
    if not isinstance(spec, dict):
        raise ResultError(f"{source}: field 'meta.system' (the system spec a replay is drawn with) is missing")
    try:
        return system_from_spec(spec)
    except (KeyError, TypeError, ValueError) as exc:
        raise ResultError(f"{source}: field 'meta.system' is not a system spec ({type(exc).__name__}: "
                          f"{shorten(str(exc))})") from None


def _write_replay(result, path, ghost=None, ghost_label="ghost", *, source="the result", saved=True) -> None:
    """Write the HTML replay of ``result``; if it fails and the result is saved nowhere, save it first."""
    from urvm.viz.replay import record_replay

    try:
        system = _replay_system(result, source)
        try:
            record_replay(system, result, path, ghost=ghost, ghost_label=ghost_label)
        except ResultError as exc:
            raise ResultError(f"{source}: {exc}") from None
    except Exception as exc:
        if saved:
            raise
        kept = Path(path).with_suffix(".npz")
        result.save(kept)
        note = f"(the run's result is kept in {kept}: urvm replay {kept})"
        if isinstance(exc, UrvmError):
            raise type(exc)(f"{exc} {note}") from exc
        if isinstance(exc, OSError):
            raise OutputError(f"--replay {path}: cannot be written: {exc} {note}") from exc
        print(f"urvm: note: the replay failed; the run's result is kept in {kept}", file=sys.stderr)
        raise
    print(f"replay written to {path}", file=sys.stderr)


def cmd_replay(args) -> int:
    from urvm.sim.result import Result

    check_out_file(args.output, "--output")
    result = Result.load(args.result)
    ghost = label = None
    if args.ghost:
        ghost = Result.load(args.ghost)
        if ghost.q.shape[1] != result.q.shape[1]:
            raise UrvmError(f"{args.ghost}: its system has nq = {ghost.q.shape[1]}, the replayed one {result.q.shape[1]}: "
                            "a ghost must be a run of the same system")
        label = f"ghost: {Path(args.ghost).name}" + (f" ({ghost.meta.get('run')})" if ghost.meta.get("run") else "")
    _write_replay(result, args.output, ghost, label or "ghost", source=f"file {args.result}")
    return 0


# --------------------------------------------------------------------------- reproduce
def _reading_list(text: str):
    """``--readings``: ``all`` or comma-separated names."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    return "all" if names == ["all"] else names


def cmd_reproduce(args) -> int:
    if not args.list_readings:
        check_out_dir(args.out)
    bar = ProgressBar("reproduce", enabled=not args.quiet and not args.json and not args.list_readings)
    bar(0, 1, "loading urvm")  # within the first second: the libraries below take one or two
    try:
        return _reproduce(args, bar)
    finally:
        bar.close()


def _reproduce(args, bar) -> int:
    from urvm.studies.readings import get_reading, list_readings, reading_overrides
    from urvm.studies.reproduce import AUTO_READING, reproduce, resolve_reading

    if args.list_readings:
        for name in list_readings():
            print(f"{name}: {get_reading(name).description}")
        return 0
    reading = resolve_reading(args.reading or AUTO_READING, args.scenario, args.set or [])
    scenario = _load_scenario(args.scenario, (reading_overrides(reading) if reading else []) + (args.set or []), args.duration)
    replay = {"all": list(scenario.controllers), "reference": True, "none": None}[args.replay]
    given = _system_given(args)  # the scenario's system replaced by the command line's: pass the scenario itself
    summary = reproduce(
        Path(args.out), duration=args.duration, progress=bar,
        replay=replay, scenario=_scenario_with_cli_system(scenario, args) if given else args.scenario,
        overrides=() if given else args.set or (), workers=args.workers, scheduler=args.scheduler,
        reading=reading, readings=args.readings, engine=args.engine,
    )
    if args.json:
        print(json.dumps(summary, indent=2, default=str))
    else:
        print(f"results in {args.out}: summary.json, report.md, figures/, runs/")
        for line in summary.get("headline", []):
            print(line)
    return 0


# --------------------------------------------------------------------------- validate
def cmd_validate(args) -> int:
    from urvm.studies.validation.hinsdale_validate import run_validation

    check_out_dir(args.out)
    summary = run_validation(
        data=args.data, trials=args.trial or None, out_dir=Path(args.out), replay=args.replay,
        progress=ProgressBar("validate", enabled=not args.quiet and not args.json), workers=args.workers,
        scheduler=args.scheduler, system=args.system,
    )
    if args.json:
        print(json.dumps(summary, indent=2, default=str))
    else:
        print(f"results in {args.out}: summary.json, report.md, figures")
        for line in summary.get("headline", []):
            print(line)
    return 0


def cmd_validate_budget(args) -> int:
    from urvm.studies.validation.hinsdale_validate import render_budget, run_error_budget

    check_out_dir(args.out, previous="budget.json")
    budget = run_error_budget(args.data, args.trial or None, args.out, workers=args.workers, scheduler=args.scheduler,
                              progress=ProgressBar("budget", enabled=not args.quiet and not args.json))
    print(json.dumps(budget, indent=2) if args.json else render_budget(budget))
    return 0


def cmd_validate_calibrate(args) -> int:
    from urvm.studies.validation.hinsdale_validate import (
        README_COB, calibrate_trim, calibration_summary, render_calibration,
    )

    cal = calibrate_trim(args.data, start_cob_xy=README_COB[:2] if args.from_readme else None)
    print(json.dumps(calibration_summary(cal), indent=2) if args.json else render_calibration(cal))
    return 0


def cmd_validate_dataset(args) -> int:
    from urvm.studies.validation.hinsdale_io import describe_dataset

    print(describe_dataset(args.data, trials=args.trials))
    return 0


# --------------------------------------------------------------------------- identify
def cmd_identify(args) -> int:
    from urvm.studies.identification.report import render_report
    from urvm.studies.identification.study import identify_hinsdale, identify_logs
    from urvm.studies.output import jsonable

    progress = ProgressBar("identify", enabled=not args.quiet and not args.json)
    if args.identify_command == "hinsdale":
        doc = identify_hinsdale(args.data, args.trial, folds=args.folds, out=args.out, quick=args.quick, seed=args.seed,
                                progress=progress, workers=args.workers, position=args.position)
    else:
        doc = identify_logs(args.system, args.log, folds=args.folds, out=args.out, seed=args.seed, progress=progress,
                            workers=args.workers, position=args.position)
    print(json.dumps(doc, indent=2, default=jsonable) if args.json else render_report(doc))
    return 0


def add_identify_parser(sub) -> None:
    """``urvm identify hinsdale|logs`` (docs/identification.md)."""
    p = sub.add_parser("identify", help="identify model parameters from logs, cross-validated by trial")
    isub = p.add_subparsers(dest="identify_command", required=True)
    h = isub.add_parser("hinsdale", help="the Hinsdale 2023 pool trials")
    h.add_argument("--data", metavar="DIR", help="the dataset folder (default: $URVM_HINSDALE_DATA or ../shared/data/hinsdale-2023)")
    h.add_argument("--trial", nargs="+", action="extend", metavar="NAME", help="trials (repeatable; default: the 40 usable)")
    h.add_argument("--quick", action="store_true", help="a short study (4 trials or those given, 4 parameters, 2 folds)")
    lg = isub.add_parser("logs", help="your own logs (docs/identification.md, 'Log format')")
    lg.add_argument("--system", required=True, help="a shipped system name or a URDF with the prior blocks")
    lg.add_argument("--log", nargs="+", action="extend", metavar="DIR", required=True, help="folders or files of *.csv logs")
    for sp, folds in ((h, 5), (lg, 0)):
        sp.add_argument("--folds", type=int, default=folds, help=f"K of the cross-validation by trial (default {folds})")
        sp.add_argument("--out", metavar="DIR", required=True, help="output folder")
        sp.add_argument("--seed", type=int, default=0, help="folds, trial choice of --quick, bootstrap (default 0)")
        sp.add_argument("--workers", type=int, default=2, help="simulations in parallel processes (default 2; 1: none)")
        sp.add_argument("--position", action="store_true", help="fit the mocap position too (and the heave damping)")
        sp.add_argument("--json", action="store_true", help="print params.json instead of the report")
        sp.add_argument("--quiet", action="store_true", help="no progress display")
        sp.set_defaults(func=cmd_identify)


# --------------------------------------------------------------------------- campaign
#: ``urvm campaign``'s exit status when it completed but some runs failed (docs/campaigns.md).
EXIT_RUNS_FAILED = 1


def cmd_campaign(args) -> int:
    """Exit 0 when every run is ok, :data:`EXIT_RUNS_FAILED` (1) when the campaign completed
    with failed runs, 2 on an error (the campaign did not complete). The last line says which."""
    from urvm.studies.campaign.runner import run_campaign

    out = Path(args.out)
    table = run_campaign(args.file, out, workers=args.workers, scheduler=args.scheduler,
                         progress=ProgressBar("campaign", enabled=not args.quiet), overrides=args.set or (),
                         dashboard=args.dashboard, engine=args.engine)
    ok = int((table["status"] == "ok").sum()) if "status" in table else len(table)
    failed = len(table) - ok
    print(f"{len(table)} runs ({ok} ok) in {out / 'results.parquet'}; report in {out / 'report.md'}")
    if failed:
        print(f"urvm: campaign completed with {failed} failed run{'s' if failed != 1 else ''} of {len(table)} "
              f"(see the error column of {out / 'results.parquet'} and report.md)")
        return EXIT_RUNS_FAILED
    return 0


# --------------------------------------------------------------------------- bench
def cmd_bench(args) -> int:
    import runpy

    argv = ["benchmarks"] + (["--quick"] if args.quick else []) + (["--json", args.json] if args.json else [])
    root = Path(__file__).resolve().parent.parent
    if not (root / "benchmarks" / "__main__.py").is_file():
        raise UrvmError("the benchmarks/ folder is not in this installation: run from a source checkout (python -m benchmarks)")
    sys.path.insert(0, str(root))
    old, sys.argv = sys.argv, argv
    try:
        runpy.run_module("benchmarks", run_name="__main__")
    except SystemExit as exc:
        return int(exc.code or 0)
    finally:
        sys.argv = old
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse with urvm's one error line: ``urvm: error: <command>: <message>`` and exit 2."""

    def error(self, message):
        command = self.prog.partition(" ")[2]
        hint = f" (see: {self.prog} --help)"
        print(f"urvm: error: {command + ': ' if command else ''}{_one_line(message)}{hint}", file=sys.stderr)
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="urvm", description="Underwater vehicle-manipulator simulation and control (Pinocchio).")
    p.error = _Parser.error.__get__(p)  # the root's errors in urvm's one line too; every subparser is a _Parser
    p.add_argument("--debug", action="store_true",
                   help="on an error, print the traceback too (also accepted anywhere on the line)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def system_args(sp, positional=True):
        if positional:
            sp.add_argument("system", nargs="?", default=None,
                            help="a shipped system name or a vehicle URDF (default: paper, or the scenario's system)")
        else:
            sp.add_argument("--system", default=None, help="a shipped system name or a vehicle URDF instead of the scenario's")
        sp.add_argument("--arm", action="append", help="an arm URDF to mount (repeatable), or example-robot-data:NAME")
        sp.add_argument("--mount-frame", action="append", metavar="LINK",
                        help="vehicle link that carries the arm (default: arm_mount); once for all arms or once per --arm")
        sp.add_argument("--mount-xyz", action="append", metavar="X,Y,Z",
                        help="the arm's root in the mount frame, m (default 0,0,0); once for all arms or once per --arm")
        sp.add_argument("--mount-rpy", action="append", metavar="R,P,Y",
                        help="the arm's orientation in the mount frame, rad (default: hanging below, docs/own-urdf.md)")
        sp.add_argument("--strict-inertia", action="store_true",
                        help="refuse link inertias that are not physical as written instead of repairing them")

    model = sub.add_parser("model", help="inspect models").add_subparsers(dest="model_command", required=True)
    ml = model.add_parser("list", help="list the shipped systems")
    ml.set_defaults(func=cmd_model_list)
    ms = model.add_parser("show", help="bodies, masses, volumes, buoyancy, and where each coefficient came from")
    system_args(ms)
    ms.add_argument("--json", action="store_true", help="print the report as JSON")
    ms.add_argument("--write-urdf", metavar="FILE", help="also write the composed URDF")
    ms.set_defaults(func=cmd_model_show)

    sim = sub.add_parser("simulate", help="run one simulation (open loop, or a scenario with a controller)")
    system_args(sim)
    sim.add_argument("--scenario", help="a shipped scenario name or a YAML/TOML file")
    sim.add_argument("--controller", default=None, help="none, smc, hinf, smc+hinf (with --scenario, default smc; suffix +ff for coupling feedforward)")
    sim.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario field (repeatable)")
    sim.add_argument("--duration", type=_seconds, default=None, help="simulated time, s (default: 10 open loop, the scenario's with --scenario)")
    sim.add_argument("--dt", type=_seconds, default=None, help="open loop: integration step, s (default 0.05; RKMK4 error ~1e-6 m, see docs/benchmarks.md)")
    sim.add_argument("--torque", help="open loop: joint torques, N m, comma separated (default: zero)")
    sim.add_argument("--out", help="write run.npz and summary.json here")
    sim.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    sim.add_argument("--replay", metavar="HTML", help="write a meshcat replay of the run")
    sim.add_argument("--meshcat", action="store_true", help="stream the run to a headless meshcat server (prints its URL)")
    sim.add_argument("--meshcat-host", metavar="ADDRESS", default=None,
                     help="address the live view's web server listens on (default 127.0.0.1, this machine only; "
                          "0.0.0.0 shows the scene to anyone who reaches this machine)")
    sim.add_argument("--quiet", action="store_true", help="no progress display")
    sim.add_argument("--timeout", type=_seconds, metavar="S", help="stop with an error after S seconds of wall clock")
    sim.add_argument("--engine", choices=("python", "compiled"), default="python",
                     help="the simulator's loop (default python; compiled: the whole step in compiled code, the same "
                          "numbers to 1e-9, about 5x faster; what it cannot run falls back to python with a warning)")
    sim.set_defaults(func=cmd_simulate)

    rep = sub.add_parser("reproduce", help="the paper's case study end to end")
    rep.add_argument("--out", default="urvm-out", help="output folder (default: urvm-out)")
    rep.add_argument("--duration", type=_seconds, default=None, help="shorten the 60 s scenario (s)")
    rep.add_argument("--scenario", default="paper", help="scenario to reproduce (default: paper)")
    rep.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario field (repeatable)")
    rep.add_argument("--reading", metavar="NAME",
                     help="the reading of the paper to run (default: paper, every choice from the paper's words, for "
                          "the paper scenario; other scenarios run as written); --list-readings lists them")
    rep.add_argument("--readings", metavar="NAMES", type=_reading_list,
                     help="also run these readings for the readings table: 'all' or names separated by commas")
    rep.add_argument("--list-readings", action="store_true", help="list the readings and exit")
    system_args(rep, positional=False)
    rep.add_argument("--replay", choices=("all", "reference", "none"), default="all", help="meshcat replays to write (default: one per run)")
    rep.add_argument("--workers", type=_workers, default=2, help="runs in parallel processes (default 2)")
    rep.add_argument("--scheduler", help="address of a Dask scheduler to run on instead, e.g. tcp://host:8786 (shared file system)")
    rep.add_argument("--engine", choices=("python", "compiled"), default="python",
                     help="the simulator's loop for every run (default python; compiled: the whole step in compiled code, "
                          "the same printed numbers, arrays equal to 1e-9; its kernels compile once after installing)")
    rep.add_argument("--json", action="store_true", help="print summary.json on stdout")
    rep.add_argument("--quiet", action="store_true")
    rep.set_defaults(func=cmd_reproduce)

    val = sub.add_parser("validate", help="validation against real trials").add_subparsers(dest="dataset", required=True)

    def dataset_args(sp, runs=True):
        sp.add_argument("--data", help="the dataset folder (default: $URVM_HINSDALE_DATA or ../shared/data/hinsdale-2023)")
        if runs:
            sp.add_argument("--trial", action="append", help="only this trial (repeatable)")
            sp.add_argument("--workers", type=_workers, default=2, help="trials in parallel processes (default 2)")
            sp.add_argument("--scheduler", help="address of a Dask scheduler to run on instead, e.g. tcp://host:8786 (shared file system)")
            sp.add_argument("--quiet", action="store_true")
        if runs is not None:
            sp.add_argument("--json", action="store_true", help="print the result as JSON on stdout")

    vh = val.add_parser("hinsdale", help="BlueROV2 + Reach Alpha 5 pool trials (Hinsdale 2023): the protocol")
    dataset_args(vh)
    vh.add_argument("--out", default="urvm-validation", help="output folder (default: urvm-validation)")
    vh.add_argument("--replay", action="store_true", help="also write meshcat replays")
    vh.add_argument("--system", metavar="FILE", help="predict with this model: a shipped name, a URDF (an identification's "
                    "identified.urdf) or its system/ folder (default: hinsdale-trial)")
    vh.set_defaults(func=cmd_validate)
    vb = val.add_parser("hinsdale-budget", help="the error budget: every trial under each variant (docs/validation.md)")
    dataset_args(vb)
    vb.add_argument("--out", help="also write budget.json, budget.md and budget.png here")
    vb.set_defaults(func=cmd_validate_budget)
    vc = val.add_parser("hinsdale-calibrate", help="the calibrated centre of buoyancy (written in bluerov2_hinsdale.urdf)")
    dataset_args(vc, runs=False)
    vc.add_argument("--from-readme", action="store_true", help="start from the README's centre of buoyancy instead of the URDF's")
    vc.set_defaults(func=cmd_validate_calibrate)
    vd = val.add_parser("hinsdale-dataset", help="the dataset's trials, their problems and the original study's scores")
    dataset_args(vd, runs=None)
    vd.add_argument("--trials", action="store_true", help="list the trials and their problems")
    vd.set_defaults(func=cmd_validate_dataset)

    add_identify_parser(sub)

    camp = sub.add_parser("campaign", help="Monte-Carlo robustness and parameter sweeps on Dask")
    camp.add_argument("file", help="a campaign file (YAML/TOML) or a shipped campaign name")
    camp.add_argument("--out", default="urvm-campaign", help="output folder; rerun to resume (default: urvm-campaign)")
    camp.add_argument("--workers", type=int, default=None, help="local Dask workers (default: one per core)")
    camp.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://host:8786")
    camp.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a campaign field")
    camp.add_argument("--dashboard", action="store_true",
                      help="the local cluster serves its Dask dashboard on 127.0.0.1:8787 (default: no HTTP server)")
    camp.add_argument("--engine", choices=("compiled", "python"), default=None,
                      help="the simulator's loop, instead of the file's engine field (default there: compiled, in batches)")
    camp.add_argument("--quiet", action="store_true")
    camp.set_defaults(func=cmd_campaign)

    bench = sub.add_parser("bench", help="run the benchmarks (from a source checkout)")
    bench.add_argument("--quick", action="store_true")
    bench.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    bench.set_defaults(func=cmd_bench)

    rp = sub.add_parser("replay", help="turn a saved result into a self-contained HTML replay")
    rp.add_argument("result", help="a result file (.npz)")
    rp.add_argument("-o", "--output", default="replay.html")
    rp.add_argument("--ghost", metavar="RESULT", help="another run of the same system (.npz), drawn as a translucent ghost")
    rp.set_defaults(func=cmd_replay)
    return p


#: Longest error line printed, characters.
MAX_ERROR_CHARS = 2000


def _one_line(text) -> str:
    """A message on one line (its lines joined with ' '), at most :data:`MAX_ERROR_CHARS` long."""
    line = " ".join(part.strip() for part in str(text).splitlines() if part.strip())
    if len(line) > MAX_ERROR_CHARS:
        line = f"{line[: MAX_ERROR_CHARS - 40]}… ({len(line)} characters in all)"
    return line


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings as one line each, ``urvm: warning: ...`` (the Python source line is for --debug)."""
    print(f"urvm: warning: {_one_line(message)}", file=sys.stderr)


def main(argv=None) -> int:
    """Run the command line; returns the exit status (0 ok, 2 any error, 130 interrupted)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]
    parser = build_parser()
    args = parser.parse_args(argv)
    args.debug = debug
    old_show = warnings.showwarning
    if not debug:
        warnings.showwarning = _show_warning
    try:
        return args.func(args)
    except UrvmError as exc:
        if debug:
            traceback.print_exc()
        print(f"urvm: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("urvm: interrupted", file=sys.stderr)
        return 130
    except ModuleNotFoundError as exc:
        if debug:
            traceback.print_exc()
        name = (exc.name or "?").split(".")[0]
        if name == "urvm":
            print(f"urvm: error: internal error: {_one_line(exc)} (rerun with --debug for the traceback)", file=sys.stderr)
        else:
            print(f"urvm: error: the Python package '{name}' is not installed and this command needs it "
                  f"(pip install {name})", file=sys.stderr)
        return 2
    except OSError as exc:  # the file system refused (disk full, permissions) after the checks passed
        if debug:
            traceback.print_exc()
        print(f"urvm: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except MemoryError:
        if debug:
            traceback.print_exc()
        print("urvm: error: out of memory (see docs/reliability.md for the limits)", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug: one line, the traceback behind --debug
        if debug:
            traceback.print_exc()
        print(f"urvm: error: internal error: {type(exc).__name__}: {_one_line(exc)} "
              "(a bug in urvm: rerun with --debug for the traceback and report it)", file=sys.stderr)
        return 2
    finally:
        warnings.showwarning = old_show


if __name__ == "__main__":
    sys.exit(main())
