"""Reproduce the paper's section 4: every run of a scenario, metrics, figures and a report.

``reproduce(out_dir)`` runs each controller of the ``paper`` scenario under a *reading* of the
paper (:mod:`urvm.studies.readings`; default ``paper``, each choice from the paper's own words:
no control, SMC, H-infinity, SMC + H-infinity), and writes::

    out_dir/
      summary.json          metrics, improvements, rankings, readings, the paper's values (docs/results.md)
      report.md             our figures and numbers next to the paper's, the readings table
      runs/<run>.npz        one time series per run of the selected reading (urvm.sim.result.Result.load)
      runs/<run>.json       that run's metrics
      readings/<reading>/runs/<run>.npz   the runs of the other readings (``readings=``), "/" as "__"
      figures/fig4_junction_wrench.png ... figures/fig10_error_norms.png  (the selected reading)
      replays/<run>.html    optional meshcat replays (``replay=``)

With ``readings=`` several readings run in one study: every run of every reading goes to the
one executor, a run whose inputs are those of a run of another reading (the same system, model
error, pilot, controller and gains) is computed once, and the runs that share an H-infinity
design (the same linear plant and options) go to the same worker, where the design is cached
(:func:`urvm.control.hinf.controller.design_hinf_cached`). The finished designs are also kept
on disk for the next reproduction (:mod:`urvm.control.hinf.design_store`, under a key of
everything they depend on; ``URVM_CACHE_DIR=off`` turns that off): a second ``urvm
reproduce`` loads them instead of synthesizing, and its report says so.

Every number in ``summary.json`` and ``report.md`` is computed from the runs; the paper's
values are quoted beside them and never used in a computation. Runs go to two worker
processes by default (:mod:`urvm.studies.executor`; a Dask cluster with ``scheduler=``), and so
do the figures and replays, each as soon as the runs it shows are in; each is computed by the
same code from the same scenario in either case, so the arrays are identical to a serial run.
Before the workers fork, the kernels the runs call (and only those) are compiled or loaded
once (:func:`_prewarm`), with a progress line that moves while numba compiles.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import time
import warnings
from pathlib import Path

import numpy as np

import urvm
from urvm.errors import ScenarioError, SimulationError
from urvm.sim.metrics import compare_runs
from urvm.sim.result import Result
from urvm.sim.run import Progress, build_plant, run_scenario
from urvm.sim.scenario import Scenario, load_scenario, parse_controller_name, scenario_to_dict
from urvm.studies.executor import open_executor, report
from urvm.studies.output import figure_dir, write_json, write_report
from urvm.studies.progress import StagedProgress, prefixed, ticking
from urvm.studies.readings import get_reading, list_readings, reading_overrides, reading_rows
from urvm.studies.reproduce_report import CLAIMS, PAPER, SUMMARY_SCHEMA, headline, render_report  # noqa: F401 (re-exported)

__all__ = ["PAPER", "SUMMARY_SCHEMA", "AUTO_READING", "CLAIMS", "resolve_reading", "claims", "reading_row", "reproduce", "render_report"]

# ------------------------------------------------------------------------------ runs
def _run_one(scenario: Scenario, name: str, out_dir: str, make_controller, relay: bool, prefix: str = "",
             engine: str = "python"):
    """One run (in a worker or in this process): writes runs/<name>.npz under ``out_dir``,
    returns ``(name, metrics, meta)`` with the parts of the result's meta the summary needs."""
    from urvm.control.hinf import design_store

    with warnings.catch_warnings(), design_store.enabled():
        warnings.simplefilter("ignore")  # kept in the result's meta and listed in report.md
        try:
            result, metrics = run_scenario(scenario, name, out_dir=out_dir,
                                           progress=prefixed(report, prefix) if relay else None,
                                           make_controller=make_controller, engine=engine)
        except SimulationError as exc:
            # a diverged run is a result of its reading (an unstable loop), not a failure of the study
            base, ff = parse_controller_name(name)
            return name, None, {"controller_name": base, "feedforward": ff, "controller_warnings": [],
                                "diverged": {"time_s": exc.time, "message": str(exc)}}
    meta = {k: result.meta.get(k) for k in ("controller_name", "feedforward", "wall_time_s", "controller_build_time_s",
                                            "controller_warnings", "real_time_factor", "hinf", "engine")}
    if name == "hinf" and make_controller is None and meta["hinf"]:
        with design_store.enabled():
            meta["hinf"] = {**meta["hinf"], **_loop_poles(scenario)}
    return name, metrics, meta


def _loop_poles(scenario: Scenario) -> dict:
    """The slowest pole of the G-K loop of the H-infinity run's design (without the weights' states).

    The design is the one the run used, rebuilt by the same code from the same inputs: in this
    process its synthesis is in the design cache, so nothing is synthesized again.
    """
    from urvm.sim.run import build_controller

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ctrl = build_controller(scenario, "hinf", build_plant(scenario))
    info = getattr(ctrl, "design_info", None)
    if info is None:
        return {}
    import control  # python-control imports matplotlib: only here, not at import

    loop = control.feedback(info.G * info.K, np.eye(info.G.noutputs))  # u = K e, e = r - y
    poles = np.asarray(loop.poles())
    return {"loop_slowest_pole": float(poles.real.max()), "loop_order": int(len(poles))}


def _run_group(jobs, make_controller, relay: bool, engine: str = "python") -> list:
    """Runs one after the other in one worker (they share an H-infinity design: the second
    finds it in this process's design cache). ``jobs``: ``(uid, scenario, name, out_dir, prefix)``."""
    return [(uid, *_run_one(sc, name, out_dir, make_controller, relay, prefix, engine))
            for uid, sc, name, out_dir, prefix in jobs]


#: Gains of the sliding-mode controller (urvm.control.registry); they enter an H-infinity design
#: only through the inner loop of ``outer_model="smc-loop"`` or the reference form.
_SMC_GAIN_KEYS = ("upsilon", "K_D", "phi", "eta_margin", "uncertainty", "disturbance_bound", "eta_d", "switching_bound")
#: Gains that change how a design is run, not the design.
_RUN_ONLY_KEYS = ("method", "fast_modes", "actuator_time_constant", "cache", "outer_dt")


def run_key(sc: Scenario, name: str) -> str:
    """What a run depends on, as text: two runs with the same key give the same arrays.

    The scenario without its name, description, run list and reference, and with only the
    gains of the run's own controller (a run of ``"none"`` has no controller: no gains and no
    model error either).
    """
    d = scenario_to_dict(sc)
    for k in ("name", "description", "controllers", "reference_controller"):
        d.pop(k, None)
    base, ff = parse_controller_name(name)
    d["gains"] = dict((d.get("gains") or {}).get(base, {})) if base != "none" else {}
    if base == "none" and not ff:
        d.pop("model_error", None)
    return json.dumps([name, d], sort_keys=True, default=str)


def design_key(sc: Scenario, name: str) -> str | None:
    """What the H-infinity design of a run depends on (None: the run has none).

    Only a grouping: runs with one key go to one worker, where the design cache shares the
    synthesis; a key that groups too little costs a synthesis, never a number.
    """
    base, ff = parse_controller_name(name)
    if "hinf" not in base:
        return None
    gains = {k: v for k, v in dict(sc.gains.get(base, {})).items() if k not in _RUN_ONLY_KEYS}
    form = (gains.pop("outer_model", "smc-loop"), gains.pop("combination", "wrench")) if base == "smc+hinf" else ("vehicle", "wrench")
    if form == ("vehicle", "wrench"):  # the open-loop vehicle: the SMC's gains do not enter
        gains = {k: v for k, v in gains.items() if k not in _SMC_GAIN_KEYS}
    d = scenario_to_dict(sc)
    return json.dumps([d["system"], d["model_error"], ff, form, gains], sort_keys=True, default=str)


def _execute(jobs, out_dir, progress: StagedProgress, make_controller, workers, scheduler=None, figure_runs=(),
             warm=None, replays=(), replay_scenario=None, engine: str = "python") -> tuple[dict, dict, dict]:
    """Every run, the figures and the replays of the selected reading:
    ``(uid -> (name, metrics, meta), figure key -> file, run -> replay file)``.

    ``jobs``: ``(uid, scenario, name, out_dir, prefix)``, each run once; ``figure_runs``: the
    selected reading's runs (their uid is their name). With ``workers > 1`` everything goes to
    the study's executor (:mod:`urvm.studies.executor`): the runs that share an H-infinity
    design as one task (:func:`design_key`), longest first; a replay as soon as its run is in,
    and each figure as soon as the runs it draws are in (:func:`figure_needs`), so a worker
    whose runs are done draws while the other still synthesizes. With one worker, the same
    tasks in this process, one after the other. Each run, figure and replay is the same
    computation either way.
    """
    serial = (workers <= 1 or len(jobs) <= 1) and not scheduler
    relay = progress.progress is not None
    groups: dict = {}
    for job in jobs:
        key = design_key(job[1], job[2])
        groups.setdefault(job[0] if key is None else key, []).append(job)
    tasks = list(groups.values())
    if not serial:
        # Longest first (the H-infinity syntheses), so the workers finish together.
        def cost(group):
            return sum(2.0 * ("hinf" in j[2]) + 1.0 * j[2].endswith("+ff") + 0.5 * ("smc" in j[2]) + 1.0 for j in group)
        tasks.sort(key=lambda g: -cost(g))
    figure_runs = list(figure_runs)
    needs = figure_needs(figure_runs) if figure_runs else {}
    waiting_figures, waiting_replays = dict(needs), list(replays)
    done, figures, replay_files = {}, {}, {}
    if figure_runs and not needs:  # no figure these runs can draw: the stage is done at once
        progress.stage("figures", True)
    if serial and warm is not None:
        warm()  # the inline executor calls no warm-up: here, so that compiling shows its line too
        warm = None
    with open_executor(1 if serial else workers, scheduler=scheduler, on_report=progress.run if relay else None,
                       warm=warm) as ex:
        pending = {ex.submit(_run_group, group, make_controller, relay, engine): ("runs", None) for group in tasks}

        def submit_ready(all_runs_in: bool) -> None:
            ran = {n for n in figure_runs if n in done}
            diverged = {n for n in ran if done[n][1] is None}
            for key, need in list(waiting_figures.items()):
                if not set(need) <= ran:
                    continue
                if set(need) & diverged:  # drawn from whatever runs exist, as write_figures picks them
                    if not all_runs_in:
                        continue
                    need = figure_runs
                if len(waiting_figures) == len(needs):
                    progress.stage("figures", False)
                del waiting_figures[key]
                pending[ex.submit(_figures_job, str(out_dir), list(need), (key,))] = ("figure", key)
            for name in [n for n in waiting_replays if n in ran]:
                waiting_replays.remove(name)
                if name in diverged:  # a diverged run has no result to replay
                    continue
                progress.stage(f"replay {name}", False)
                pending[ex.submit(_replay_job, replay_scenario, str(out_dir), name)] = ("replay", name)

        while pending:
            completed, _ = ex.wait(pending)
            for fut in completed:
                kind, what = pending.pop(fut)
                if kind == "runs":
                    for uid, name, m, meta in fut.result():  # a worker's exception is raised here
                        done[uid] = (name, m, meta)
                        progress.finished(uid)  # its last report may still be in the queue's feeder thread
                elif kind == "figure":
                    figures.update(fut.result())
                    progress.say(f"figure {what}")
                    if not waiting_figures and not any(k == "figure" for k, _ in pending.values()):
                        progress.stage("figures", True)
                else:
                    replay_files[what] = fut.result()
                    progress.stage(f"replay {what}", True)
            submit_ready(all_runs_in=not any(k == "runs" for k, _ in pending.values()))
        ex.drain()
    order_keys = [k for group in _FIGURE_GROUPS for k in group]
    return (done, {k: figures[k] for k in order_keys if k in figures},
            {n: replay_files[n] for n in replays if n in replay_files})


#: The paper's figures, in the order of the summary.
_FIGURE_GROUPS = (("fig4", "fig5", "fig6"), ("fig7", "fig9", "fig10"))


def figure_needs(names) -> dict[str, list[str]]:
    """The runs each figure draws (:func:`urvm.viz.figures.write_figures`), for the runs ``names``.

    Fig. 4 and 5 draw ``smc`` (else every controlled run: write_figures picks the first), Fig. 6
    ``none`` and those, Fig. 7 ``hinf``, Fig. 9 ``smc+hinf``, Fig. 10 every controlled run. A
    figure whose run is not among ``names`` is not drawn and not listed.

    >>> figure_needs(["none", "smc", "hinf"])["fig6"]
    ['none', 'smc']
    """
    names = list(names)
    controlled = [n for n in names if n != "none"]
    main = ["smc"] if "smc" in names else controlled
    out = {}
    if main:
        out["fig4"] = out["fig5"] = main
        if "none" in names:
            out["fig6"] = ["none"] + main
    for key, run in (("fig7", "hinf"), ("fig9", "smc+hinf")):
        if run in names:
            out[key] = [run]
    if controlled:
        out["fig10"] = controlled
    return {k: list(v) for k, v in out.items()}


def _figures_job(out_dir: str, names: list[str], keys) -> dict[str, str]:
    """Draw the figures ``keys`` from the saved runs (in a worker or in this process)."""
    from urvm.viz.figures import write_figures  # matplotlib only when figures are drawn

    paths = {n: Path(out_dir) / "runs" / f"{n}.npz" for n in names}
    results = {n: Result.load(p) for n, p in paths.items() if p.is_file()}  # a diverged run wrote none
    written = write_figures(results, figure_dir(out_dir), only=keys)
    return {k: f"figures/{f}" for k, f in written.items()}


def _replay_job(sc: Scenario, out_dir: str, name: str) -> str:
    """Write ``replays/<name>.html`` of the saved run ``name`` (in a worker or in this process);
    returns its path relative to ``out_dir``."""
    from urvm.viz import record_replay  # meshcat sits behind urvm.viz

    out = Path(out_dir)
    path = out / "replays" / f"{name}.html"
    record_replay(build_plant(sc), Result.load(out / "runs" / f"{name}.npz"), path, title=f"{sc.name}: {name}")
    return str(path.relative_to(out))


def _smc_runs(names) -> list[str]:
    return [n for n in names if parse_controller_name(n)[0] == "smc"]


def _prewarm(scenarios, names, make_controller, say=None, parallel: bool = False, engine: str = "python") -> None:
    """Compile (or load) the kernels the runs use and import the controllers' libraries, once,
    before the workers fork.

    Forked workers inherit them (the compiled kernels, module imports and the model cache),
    instead of each paying for them. Only what the runs call is compiled: the plant's kernels,
    the sliding-mode step when a run is ``smc``, the coupling predictor when one has a
    feedforward (:data:`urvm.dynamics.articulated.KERNEL_GROUPS`). ``say(note)``: where a
    line that moves goes meanwhile, saying which kernels numba compiles and for how long
    (:func:`urvm.studies.progress.ticking`; None: the kernels' own one line on stderr).
    ``parallel``: when the kernels must be compiled, a second process compiles the bodies'
    forces and the SMC step while this one compiles the forward dynamics (numba's cache on
    disk is shared; each then loads what the other wrote). It changes no number: the model is
    built by the same code from the same files, the kernels from the same source. With
    ``engine="compiled"`` the closed-loop kernels too (:func:`urvm.sim.compiled.warm_up`).
    """
    from urvm.dynamics import articulated

    feedforward = any(parse_controller_name(n)[1] for n in names)
    groups = ("plant", "predict") if feedforward else ("plant",)
    smc = _smc_runs(names) if make_controller is None else []
    notices = articulated.compile_notices(lambda text: None) if say is not None else contextlib.nullcontext()
    cold = not articulated.kernels_cached(groups)
    # forked before the ticker's thread starts (a fork copies no thread, nor a lock one holds)
    helper = _compile_beside(scenarios[0], smc[0] if smc else None) if parallel and cold else None
    with notices, ticking(say, "loading the kernels") as ticker:
        systems = set()
        for sc in scenarios:
            if sc.system not in systems:
                systems.add(sc.system)
                plant = build_plant(sc)
                if not articulated.kernels_cached(groups):
                    ticker.note = ("compiling the dynamics kernels" + (" and the predictor" if feedforward else "")
                                   + (" in two processes" if helper else "") + " (once after installing)")
                try:
                    # the other process compiles the bodies' forces (and the SMC step): here the rest
                    plant.predictor().warm_up(kernels=("mass_and_bias", "plant_accelerations"))
                finally:
                    if helper is not None:
                        helper.join()
                        helper = None
                plant.warm_up()  # what the other process compiled, loaded from the cache
                if feedforward:
                    plant.predictor().warm_up(predict=True)
        if smc:
            _warm_smc(scenarios[0], smc[0], ticker)
        if engine == "compiled":
            from urvm.sim import compiled

            if not compiled.kernels_cached():
                ticker.note = "compiling the closed-loop kernels (once after installing)"
            compiled.warm_up()
        if make_controller is None and any(n != "none" for n in names):
            ticker.note = "loading the controllers' libraries"
            import urvm.control.registry  # noqa: F401
            if any("hinf" in n for n in names):
                # cvxpy is not imported here: the synthesis imports it in the worker that designs,
                # and a design found in the store (urvm.control.hinf.design_store) needs none
                import urvm.control.combined  # noqa: F401
                import urvm.control.hinf.controller  # noqa: F401


def _warm_smc(sc: Scenario, name: str, ticker) -> None:
    """One step of the sliding-mode controller of run ``name``: its compiled step
    (urvm/control/_smc_kernel.py) compiled or loaded now, before the workers fork."""
    from urvm.control import _smc_kernel
    from urvm.dynamics.articulated import numba_cached
    from urvm.sim.run import build_controller
    from urvm.sim.simulator import measure

    plant = build_plant(sc)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        controller = build_controller(sc, name, plant)
    if ticker is not None and not numba_cached(_smc_kernel, ("smc_step",)):
        ticker.note = "compiling the sliding-mode kernel (once after installing)"
    controller.step(measure(0.0, plant.neutral(), np.zeros(plant.nv), np.zeros(plant.n_joints)))


def _compile_beside(sc: Scenario, smc_name: str | None):
    """A forked process that compiles the plant's ``body_forces`` kernel (and, with
    ``smc_name``, the sliding-mode step) into numba's cache while this process compiles the
    others; None where processes cannot be forked. Its failure costs time, never a number:
    whatever it did not cache, this process compiles."""
    import multiprocessing as mp

    if "fork" not in mp.get_all_start_methods():
        return None
    proc = mp.get_context("fork").Process(target=_compile_job, args=(sc, smc_name), name="urvm-compile", daemon=True)
    proc.start()
    return proc


def _compile_job(sc: Scenario, smc_name: str | None) -> None:
    from urvm.dynamics.articulated import compile_notices

    with compile_notices(lambda text: None):  # the study's line says it
        build_plant(sc).predictor().warm_up(kernels=("body_forces",))
        if smc_name is not None:
            _warm_smc(sc, smc_name, None)


def _spare_core() -> bool:
    """Whether a second compiling process would have a core of its own: more than one core,
    and a load average (the last minute) that leaves one free. On a busy machine the second
    process's extra CPU (the kernels' shared helpers compiled twice) would only slow both."""
    n = os.cpu_count() or 1
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):
        return False
    return n > 1 and load <= n - 1


# ------------------------------------------------------------------------------ machine
def machine_description() -> dict:
    """CPU model, core count, OS and library versions (printed beside timings)."""
    from urvm.machine import describe

    return describe()


# ------------------------------------------------------------------------------ main entry
def _reading_dir(name: str) -> str:
    """Folder of a reading's runs under ``readings/`` ("/" is not allowed in a file name)."""
    return name.replace("/", "__")


#: ``reading=`` default: the ``paper`` reading for the paper's scenario, none for the others
#: (the readings are readings of the paper's case study; another scenario runs as it is written).
AUTO_READING = "auto"


def resolve_reading(reading: str | None, scenario="paper", overrides=()) -> str | None:
    """The reading ``reproduce`` runs: ``reading`` itself, or for :data:`AUTO_READING` ``"paper"``
    when the scenario is the paper's (its name is ``paper``) and None otherwise."""
    if reading != AUTO_READING:
        return reading
    return "paper" if load_scenario(scenario, list(overrides)).name == "paper" else None


def _selected_readings(reading, readings) -> list[str]:
    """The readings to run, the selected one first (``reading=None``: the scenario as given)."""
    if readings is None:
        chosen = []
    elif readings == "all" or (not isinstance(readings, str) and list(readings) == ["all"]):
        chosen = list(list_readings())
    else:
        chosen = [readings] if isinstance(readings, str) else list(readings)
    for name in chosen + ([reading] if reading is not None else []):
        get_reading(name)  # an unknown name is refused before anything runs
    first = [reading] if reading is not None else [None]
    return first + [n for n in dict.fromkeys(chosen) if n != reading]


def reproduce(out_dir, *, duration: float | None = None, progress: Progress | None = None, replay=None,
              scenario="paper", overrides=(), workers: int = 2, make_controller=None, scheduler: str | None = None,
              reading: str | None = AUTO_READING, readings=None, engine: str = "python") -> dict:
    """Run every controller of a scenario under a reading and write summary, figures and report to ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Output folder (created; files in it are overwritten).
    duration : float, optional
        Simulated time of each run instead of the scenario's (s), e.g. 3 for a smoke test.
    progress : callable ``(done, total, note)``, optional
        One progress for the whole reproduction: ``done``/``total`` are the simulated seconds
        of all runs, plus 5 % for the stages after them; ``note`` says what is going on
        (``"run smc"``, ``"run robust-bound: smc"``, ``"figures"``, ``"replay smc+hinf"``,
        ``"report"``). ``done == total`` exactly once, at the end.
    replay : None, bool, str or sequence of str
        Also write meshcat HTML replays to ``replays/<run>.html``: ``True`` for the
        scenario's ``reference_controller``, or the names of the runs. ``None``/``False``: none.
    scenario : str, Path or Scenario
        The scenario (default the shipped ``paper``).
    overrides : sequence of str
        ``key=value`` scenario overrides (``load_scenario``), applied after the reading's.
    workers : int
        Worker processes for the runs (1: serial in this process).
    make_controller : callable, optional
        Controller factory with the registry's signature (default the registry).
    scheduler : str, optional
        Address of a Dask scheduler whose cluster runs the runs instead of local processes
        (:func:`urvm.studies.executor.open_executor`); the numbers are the same. The runs write
        ``runs/`` and ``figures/`` from the workers: ``out_dir`` must be on a file system the
        workers share.
    reading : str or None
        The selected reading (:func:`urvm.studies.readings.list_readings`): its overrides come
        before ``overrides``; its runs are ``runs/``, the figures and the top-level numbers.
        ``None``: the scenario as given, no reading. Default (:data:`AUTO_READING`): ``paper``
        for the paper's scenario, none for the other scenarios (:func:`resolve_reading`).
    readings : "all", str or sequence of str, optional
        Also run these readings (``"all"``: every one) for the readings table of the summary
        and the report; their runs go to ``readings/<name>/runs/``.
    engine : {"python", "compiled"}
        The simulator's loop for every run (:func:`urvm.sim.run.run_scenario`). ``compiled``
        runs the whole step in compiled code (the arrays equal the Python loop's to 1e-9 of
        their scale, the printed numbers the same); its kernels compile once after installing
        (tens of seconds more on the first run, with a line that says so). Each run's
        ``engine`` in ``summary.json`` says which loop ran it (a run the compiled engine
        cannot do runs on the Python loop).

    Returns
    -------
    dict
        The content of ``summary.json`` (schema ``urvm.reproduce/1``, docs/results.md).
    """
    wall0 = time.perf_counter()
    if engine not in ("python", "compiled"):
        raise ScenarioError(f"engine: {engine!r} is not one of 'python', 'compiled'")
    names_r = _selected_readings(resolve_reading(reading, scenario, overrides), readings)
    out = Path(out_dir)
    scenarios = {}
    for r in names_r:
        sc_r = load_scenario(scenario, (reading_overrides(r) if r is not None else []) + list(overrides))
        if duration is not None:
            sc_r = sc_r.with_changes(duration=float(duration))
        scenarios[r] = sc_r
    sc = scenarios[names_r[0]]
    names = list(sc.controllers)
    replays = _replay_names(replay, sc)
    out.mkdir(parents=True, exist_ok=True)

    # every run of every reading, each distinct run once (run_key), the selected reading's first
    jobs, where, first_of = [], {}, {}
    for i, r in enumerate(names_r):
        run_dir = out if i == 0 else out / "readings" / _reading_dir(r)
        prefix = "" if i == 0 else f"{r}: "
        for n in scenarios[r].controllers:
            key = run_key(scenarios[r], n)
            if key not in first_of:
                uid = f"{prefix}{n}"
                first_of[key] = (uid, r, run_dir)
                jobs.append((uid, scenarios[r], n, str(run_dir), prefix))
            where[(r, n)] = first_of[key]
    overall = StagedProgress(progress, [j[0] for j in jobs], sc.duration,
                             ["figures"] + [f"replay {n}" for n in replays] + ["report"])
    overall.say("starting")
    say = overall.say if progress is not None else None
    done, figures, replay_files = _execute(
        jobs, out, overall, make_controller, workers, scheduler, figure_runs=names, replays=replays, replay_scenario=sc,
        warm=lambda: _prewarm(list(scenarios.values()), [j[2] for j in jobs], make_controller, say,
                              parallel=workers > 1 and not scheduler and _spare_core(), engine=engine),
        engine=engine)
    all_metrics = {n: done[where[(names_r[0], n)][0]][1] for n in names}
    metas = {n: done[where[(names_r[0], n)][0]][2] for n in names}
    metrics = {n: m for n, m in all_metrics.items() if m is not None}  # a diverged run has none
    results = {n: Result.load(out / "runs" / f"{n}.npz") for n in metrics}

    comparison = compare_runs(metrics, sc.reference_controller)
    hinf = _hinf_summary(results)
    if hinf.get("from_run") == "hinf" and (metas.get("hinf") or {}).get("hinf"):
        hinf.update({k: v for k, v in metas["hinf"]["hinf"].items() if k.startswith("loop_")})

    table = []
    for r in names_r:
        if r is None:
            continue
        run_metrics = {n: done[where[(r, n)][0]][1] for n in scenarios[r].controllers}
        run_meta = {n: done[where[(r, n)][0]][2] for n in scenarios[r].controllers}
        files = {}
        for n in scenarios[r].controllers:
            _, r0, run_dir = where[(r, n)]
            files[n] = {"file": str((run_dir / "runs" / f"{n}.npz").relative_to(out)),
                        "computed_for": r0 if r0 is not None else None}
        row = reading_row(r, run_metrics, run_meta, selected=(r == names_r[0]))
        row["run_files"] = files
        row["overrides"] = reading_overrides(r)
        table.append(row)

    summary = {
        "schema": SUMMARY_SCHEMA,
        "urvm_version": urvm.__version__,
        "reading": names_r[0],
        "reading_choices": reading_rows(names_r[0]) if names_r[0] is not None else [],
        "scenario": scenario_to_dict(sc),
        "runs": {
            n: {
                "controller": metas[n].get("controller_name"),
                "feedforward": bool(metas[n].get("feedforward")),
                "file": f"runs/{n}.npz",
                "metrics_file": f"runs/{n}.json",
                "sim_wall_time_s": metas[n].get("wall_time_s"),
                "controller_build_time_s": metas[n].get("controller_build_time_s"),
                "controller_warnings": metas[n].get("controller_warnings") or [],
                "real_time_factor": _finite(metas[n].get("real_time_factor")),
                "metrics": all_metrics[n],
                "diverged": metas[n].get("diverged"),
                "engine": metas[n].get("engine"),
            }
            for n in names
        },
        "hinf": hinf,
        "hinf_integrator": integrator_note(hinf, sc, metrics.get("hinf")),
        "comparison": comparison,
        "agreement": _agreement(comparison, metrics, sc.reference_controller),
        "readings": table,
        "claims": CLAIMS,
        "paper": PAPER,
        "figures": figures,
        "replays": replay_files,
        "machine": machine_description(),
        "workers": int(workers),
        "distinct_runs": len(jobs),
    }
    summary["headline"] = headline(summary)
    overall.stage("report", False)
    summary["wall_time_s"] = time.perf_counter() - wall0
    write_json(out / "summary.json", summary)
    write_report(out / "report.md", render_report(summary))
    overall.stage("report", True)
    return summary


# ------------------------------------------------------------------------------ readings table
def _triplet(runs) -> tuple[str, str, str] | None:
    """The (combined, SMC, H-infinity) runs a reading's claims are judged on: the runs without the
    feedforward when it has them (the paper's control laws), else the ``+ff`` runs."""
    for suffix in ("", "+ff"):
        names = tuple(f"{b}{suffix}" for b in ("smc+hinf", "smc", "hinf"))
        if all(n in runs for n in names):
            return names
    return None


def claims(metrics: dict) -> dict:
    """The paper's three claims (:data:`CLAIMS`) judged on runs' metrics, with the six percentages.

    Parameters
    ----------
    metrics : dict
        Run name -> :func:`urvm.sim.metrics.run_metrics` (at least ``position_error.area_m_s``
        and ``orientation_error.area_rad_s``) of the combined, SMC and H-infinity runs, without
        the feedforward (``smc+hinf``, ``smc``, ``hinf``) or with it (the ``+ff`` names).

    Returns
    -------
    dict
        ``runs`` (the three names), ``improvements``: ``combined_over_smc``,
        ``combined_over_hinf``, ``smc_over_hinf``, each ``{"position_pct", "orientation_pct"}``
        (``100 (1 - area_A / area_B)``, section 4.4); ``holds``: claim -> bool, or None if an
        area is not finite (a run that diverged to NaN).
    """
    trip = _triplet(metrics)
    if trip is None:
        return {"runs": None, "improvements": {}, "holds": {k: None for k in CLAIMS}}
    comb, smc, hinf = trip
    # a diverged run (metrics None) has an unbounded error: its area counts as infinite
    area = {n: {w: (math.inf if metrics[n] is None else float(metrics[n][f"{w}_error"][f"area_{u}_s"]))
                for w, u in (("position", "m"), ("orientation", "rad"))} for n in trip}

    def pct(a, b):
        return {f"{w}_pct": _improvement(area[a][w], area[b][w]) for w in ("position", "orientation")}

    finite = not any(math.isnan(v) for d in area.values() for v in d.values())

    def best(w):
        return area[comb][w] < min(area[smc][w], area[hinf][w]) if finite else None

    holds = {
        "combined_best_position": best("position"),
        "combined_best_orientation": best("orientation"),
        "smc_better_than_hinf": (area[smc]["position"] < area[hinf]["position"]
                                 and area[smc]["orientation"] < area[hinf]["orientation"]) if finite else None,
    }
    return {"runs": list(trip), "areas": area,
            "improvements": {"combined_over_smc": pct(comb, smc), "combined_over_hinf": pct(comb, hinf),
                             "smc_over_hinf": pct(smc, hinf)},
            "holds": holds}


def _improvement(a: float, b: float):
    from urvm.sim.metrics import improvement

    return improvement(a, b)


def reading_row(name: str, metrics: dict, metas: dict, *, selected: bool = False) -> dict:
    """One row of the readings table: the reading's choices, its H-infinity designs and the claims."""
    r = get_reading(name)
    judged = claims(metrics)
    hinf_runs = [n for n in (judged["runs"] or []) if "hinf" in n]

    def design(n):
        info = (metas.get(n) or {}).get("hinf") or {}
        keys = ("gamma", "order", "running_order", "max_pole_real", "gamma_opt", "loop_slowest_pole")
        return {k: info.get(k) for k in keys} if info else None

    return {
        "reading": name,
        "description": r.description,
        "selected": bool(selected),
        "choices": dict(r.selection),
        "hinf": design(hinf_runs[1]) if len(hinf_runs) > 1 else None,
        "combined": design(hinf_runs[0]) if hinf_runs else None,
        **judged,
        "warnings": {n: m.get("controller_warnings") for n, m in metas.items() if m.get("controller_warnings")},
        "diverged": {n: m["diverged"] for n, m in metas.items() if m.get("diverged")},
    }


def integrator_note(hinf: dict, sc: Scenario, hinf_metrics: dict | None) -> dict | None:
    """What the near-integrator of ``w_p`` does over the run, computed from the design.

    ``w_p = 10 (s + 10) / (1000 s + 1)`` (the paper's Eq. 14, unless the scenario sets its own)
    has its pole at ``s = -1/1000``; over the run's ``T`` s a mode at ``s = -a`` keeps
    ``exp(-a T)`` of its value, so a pole with ``a T << 1`` acts as an integrator. The
    slowest closed-loop pole (``hinf.max_pole_real``) says how much of a steady input
    disturbance the closed loop has removed in ``T``: ``1 - exp(max_pole_real T)``.
    """
    if not hinf or hinf.get("gamma") is None:
        return None
    if (sc.gains.get("hinf") or {}).get("w_p") is not None:
        return {"custom_weight": True}
    import control

    from urvm.control.hinf.mixed_sensitivity import paper_weights

    w_p, _ = paper_weights()
    pole = float(np.real(np.asarray(control.poles(w_p))).max())
    T = float(sc.duration)
    out = {"w_p_pole": pole, "w_p_time_constant_s": -1.0 / pole, "duration_s": T,
           "w_p_mode_kept_over_run": math.exp(pole * T),
           "w_p_gain_dc": float(abs(w_p(0))), "w_p_gain_at_1_over_T": float(abs(w_p(1j / T)))}
    slow = hinf.get("max_pole_real")
    if slow is not None:
        out["slowest_closed_loop_pole"] = float(slow)  # of the augmented loop: the weights' states included
    loop = hinf.get("loop_slowest_pole")
    if loop is not None:
        out.update({"loop_slowest_pole": float(loop), "loop_time_constant_s": -1.0 / float(loop) if loop < 0 else None,
                    "loop_mode_settled_over_run": 1.0 - math.exp(float(loop) * T)})
    if hinf_metrics:
        o = hinf_metrics["orientation_error"]
        out.update({"hinf_orientation_peak_rad": o["peak_rad"], "hinf_orientation_final_rad": o["final_rad"],
                    "hinf_orientation_t_peak_s": o["t_peak_s"]})
    return out


def _finite(x):
    return x if isinstance(x, (int, float)) and math.isfinite(x) else None


def _replay_names(replay, sc: Scenario) -> list[str]:
    if replay is None or replay is False:
        return []
    if replay is True:
        names = [sc.reference_controller]
    elif isinstance(replay, str):
        names = [replay]
    else:
        names = list(replay)
    unknown = [n for n in names if n not in sc.controllers]
    if unknown:
        raise ScenarioError(f"replay: no run named {unknown}; runs: {', '.join(sc.controllers)}")
    return names


def _hinf_summary(results: dict) -> dict:
    """gamma and order from the runs that have an H-infinity part (first one that reports them)."""
    for name, r in results.items():
        info = r.meta.get("hinf")
        if info and (info.get("gamma") is not None or info.get("order") is not None):
            return {**info, "from_run": name}
    return {"gamma": None, "order": None, "from_run": None}


def _agreement(comparison: dict, metrics: dict, reference: str) -> dict:
    """Whether the paper's qualitative claims hold in our runs (``None``: the runs are missing)."""
    out = {}
    best = comparison.get("best", {})
    base_runs = [n for n in ("smc", "hinf", "smc+hinf") if n in metrics]
    if "smc+hinf" in metrics and len(base_runs) > 1:
        for w in ("position", "orientation"):
            ranked = [n for n in comparison["ranking"][w] if n in base_runs]
            out[f"combined_best_{w}"] = ranked[0] == "smc+hinf"
    if "smc" in metrics and "hinf" in metrics:
        for w, unit in (("position", "m"), ("orientation", "rad")):
            out[f"smc_better_than_hinf_{w}"] = (
                metrics["smc"][f"{w}_error"][f"area_{unit}_s"] < metrics["hinf"][f"{w}_error"][f"area_{unit}_s"]
            )
    out["best_overall"] = best
    return out
