"""Run a campaign on a Dask cluster: ``run_campaign``.

How a campaign runs (docs/campaigns.md):

1. the campaign is expanded into runs (:func:`urvm.studies.campaign.spec.expand_runs`), each
   with a stable ``run_id``; runs whose part file ``out_dir/parts/<run_id>.json`` exists are
   skipped (resume), so only what is missing is computed; a part that is not a valid record
   of its run (``results.check_part``: an empty object, an ``ok`` without metrics, another
   run's id, truncated JSON) is computed again, with one line saying so. A lock file keeps a
   second campaign out of the folder while this one runs (``results.lock_folder``);
2. the runs go to the study's executor (:func:`urvm.studies.executor.open_executor` with
   ``dask=True``): without ``scheduler`` a local Dask cluster is started
   (``workers`` or one per core single-threaded processes, TLS with temporary credentials,
   127.0.0.1 only, no HTTP server: :mod:`urvm.studies.dask_local`), with one the client
   connects to that scheduler; either way through
   ``Client.get_executor()``, the :class:`concurrent.futures.Executor` shape;
3. **the H-infinity designs are tasks of their own**: runs whose controller has an H-infinity
   part are grouped by :func:`controller_key` (the controller's name and the scenario fields
   that reach it: system, model error factors, control period, actuator, its gains); one
   design task per distinct key builds the controller once on a worker, exactly as a run
   would (``build_controller``); when it is in, every run of the group is submitted with the
   built controller. Each run works on a deep copy. A synthesis is therefore computed once
   per distinct controller model in the whole cluster, not once per run, and not serially
   on the client. (With the compiled engine, a design only one run uses is made in that
   run's batch task instead, by the same function: no round trip through the client;)
4. **the engine** (the campaign's ``engine``, ``compiled`` by default): with ``python`` every
   run is a task (:func:`_execute_run`, ``run_scenario``); with ``compiled`` the runs of one
   :func:`batch_key` go in tasks of :func:`batch_size` runs (:func:`_execute_batch`), each
   prepared and finished as ``run_scenario`` does and simulated together by one
   :func:`urvm.sim.compiled.simulate_batch` call, so equal to the run done alone bit for bit.
   Each run records its ``engine`` and ``engine_used``; a folder holds one engine's runs
   (:class:`EngineMismatch` otherwise);
5. each task is submitted with ``retries=2``; a run that fails (diverged, solver error, bad
   gains, past ``run_timeout_s``) is recorded with its error and does not stop the campaign;
   a run lost to the cluster (worker died more often than Dask allows) is recorded as failed
   but not stored, so a rerun retries it;
6. every finished run is written at once, on the client, as ``parts/<run_id>.json`` (workers
   need no shared file system); at the end the parts are assembled into ``results.parquet``
   (one row per run, :mod:`urvm.studies.campaign.results`) and the report is written
   (:mod:`urvm.studies.campaign.report`).

Every run computes the same numbers wherever it runs (a run is a pure function of its
scenario), so one worker, two workers and a cluster give identical tables.
"""

from __future__ import annotations

import concurrent.futures as cf
import copy
import dataclasses
import hashlib
import json
import math
import os
import platform
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from urvm.errors import SimulationError, UrvmError
from urvm.sim.run import (
    StationTracking, build_controller, build_plant, finish_run, load_scenario_system, prepare_run, run_scenario,
)
from urvm.sim.scenario import Scenario, parse_controller_name, scenario_to_dict
from urvm.studies.campaign.results import (  # noqa: F401  (flatten_metrics, read_results: this module's API too)
    TABLE_SCHEMA, BadPart, assemble_table, flatten_metrics, lock_folder, parts_dir, read_part, read_results, write_part,
    write_table,
)
from urvm.studies.campaign.spec import RunSpec, campaign_to_dict, expand_runs, load_campaign
from urvm.studies.executor import open_executor
from urvm.studies.output import write_json

__all__ = [
    "CampaignProgress",
    "EngineMismatch",
    "TABLE_SCHEMA",
    "batch_key",
    "batch_size",
    "assemble_table",
    "controller_key",
    "flatten_metrics",
    "read_results",
    "run_campaign",
]

#: ``progress(done, total, note)``: runs finished so far, runs to do, and a line with rate and time left.
CampaignProgress = Callable[[int, int, str], None]



# ------------------------------------------------------------------------------ design grouping
#: Scenario fields that do not reach the controller a run builds: they shape the plant, the
#: pilot, the simulation or the report only (``urvm.sim.run.build_controller`` reads the
#: system, the model error, the control period, the actuator and the controller's gains; the
#: current is removed from the controller's model; the station schedule wraps the built
#: controller per run). Every other field, including any added later, is part of the key:
#: an unknown field can cost a shared design, never give a run the wrong one.
_NOT_CONTROLLER_FIELDS = ("name", "description", "duration", "dt", "record_every", "pilot", "current_N", "tether",
                          "waypoints", "initial", "random_seed", "controllers", "reference_controller", "gains")


def controller_key(scenario: Scenario, controller: str, *, make_controller=None) -> str | None:
    """The key of a run's controller design, or ``None`` when it has no H-infinity part.

    A hash of the controller's name, the factory, and the scenario fields that reach the
    controller: the system, the model error (added-mass and drag factors), the control
    period, the actuator (its lag enters the H-infinity rate check and design) and the gains
    of this controller (``gains[base]``), and any field not known to stay out of it
    (``_NOT_CONTROLLER_FIELDS``). Runs with equal keys share one design.
    """
    base, _ = parse_controller_name(controller)
    if "hinf" not in base:
        return None
    data = {k: v for k, v in scenario_to_dict(scenario).items() if k not in _NOT_CONTROLLER_FIELDS}
    data["gains"] = scenario_to_dict(scenario)["gains"].get(base, {})
    data["controller"] = controller
    data["factory"] = None if make_controller is None else (
        f"{getattr(make_controller, '__module__', '')}.{getattr(make_controller, '__qualname__', repr(make_controller))}")
    text = json.dumps(data, sort_keys=True, default=repr, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass
class _Prepared:
    """A controller built once by a design task (or why it could not be)."""

    key: str
    controller: object = None
    error: str | None = None
    build_s: float = 0.0
    warnings: tuple[str, ...] = ()


def _prepare_controller(key: str, scenario: Scenario, controller: str, make_controller) -> _Prepared:
    """Design task: build the run's controller (the H-infinity synthesis) once, as a run would."""
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            built = build_controller(scenario, controller, build_plant(scenario), make_controller=make_controller)
        except Exception as exc:  # noqa: BLE001 - a failed design is a result of the runs that need it
            return _Prepared(key, error=_error_text(exc), build_s=time.perf_counter() - t0, warnings=_warning_texts(caught))
    if isinstance(built, StationTracking):  # the station schedule is per run: build_controller adds it again
        built = built.controller
    return _Prepared(key, controller=built, build_s=time.perf_counter() - t0, warnings=_warning_texts(caught))


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def _warning_texts(caught) -> tuple[str, ...]:
    out = []
    for w in caught:
        text = f"{w.category.__name__}: {w.message}"
        if text not in out:
            out.append(text)
    return tuple(out)


# ------------------------------------------------------------------------------ the run task
def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except Exception:  # noqa: BLE001 - not in a worker
        return f"{platform.node()}:{os.getpid()}"


def _execute_run(run_id: str, scenario: Scenario, controller: str, make_controller, prepared: _Prepared | None,
                 timeout_s: float | None = None) -> dict:
    """Run task: simulate one run and return its row fragment (status, metrics, timings).

    ``timeout_s`` bounds the simulation's wall clock (the campaign's ``run_timeout_s``): a run
    past it is recorded as failed, with how far it got, and the campaign goes on.
    """
    row, found = _start_row(run_id, prepared, "python")
    t0 = time.perf_counter()
    if prepared is not None and prepared.error is not None:
        row.update(status="failed", error=f"controller design failed: {prepared.error}", wall_s=0.0, warnings=found)
        return row
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result, metrics = run_scenario(scenario, controller, make_controller=_factory(make_controller, prepared),
                                           timeout_s=timeout_s)
        except Exception as exc:  # noqa: BLE001 - a failed run is recorded, the campaign goes on
            row.update(status="failed", error=_error_text(exc), wall_s=time.perf_counter() - t0)
        else:
            row.update(status="ok", error="", wall_s=time.perf_counter() - t0)
            _ok(row, result, metrics)
    _add_warnings(found, caught)
    row["warnings"] = found
    return row


def _start_row(run_id: str, prepared: _Prepared | None, engine: str) -> tuple[dict, list]:
    """A run's row fragment before it runs (who, its design, the engine asked for) and its warnings so far."""
    row = {"run_id": run_id, "worker": _worker_name(), "design_key": None if prepared is None else prepared.key,
           "design_s": None if prepared is None else prepared.build_s, "engine": engine, "engine_used": None}
    return row, list(prepared.warnings) if prepared is not None else []


def _factory(make_controller, prepared: _Prepared | None):
    """The run's controller factory: a deep copy of the design task's controller, else ``make_controller``."""
    if prepared is None:
        return make_controller
    built = prepared.controller

    def factory(*args, **kwargs):  # noqa: ARG001 - the design task already built it from the same arguments
        return copy.deepcopy(built)

    return factory


def _ok(row: dict, result, metrics: dict) -> None:
    """Fill a finished run's row: its metrics, the H-infinity figures and the engine that ran it."""
    meta = result.meta or {}
    row.update(status="ok", error="", metrics=metrics, engine_used=meta.get("engine"))
    if meta.get("batch_size"):
        row["batch_size"] = int(meta["batch_size"])
    hinf = meta.get("hinf") or {}
    row["hinf"] = {"gamma": hinf.get("gamma"), "order": hinf.get("order")} if hinf else None


def _add_warnings(found: list, caught) -> None:
    for text in _warning_texts(caught):
        if text not in found:
            found.append(text)


def _execute_batch(items, make_controller, timeout_s: float | None = None) -> list[dict]:
    """Batch task (the compiled engine): runs of one system and controller kind, simulated by
    one :func:`urvm.sim.compiled.simulate_batch` call; one row fragment per run, as
    :func:`_execute_run` makes it.

    ``items``: ``(run_id, scenario, controller, prepared, design_key)`` per run; ``prepared`` is
    the design task's controller (a design shared by several runs), or None, and then a run
    with an H-infinity part (``design_key``) designs its controller here, with the design
    task's function. Each run is prepared as :func:`urvm.sim.run.run_scenario` prepares it
    (:func:`~urvm.sim.run.prepare_run`) and its metrics computed as it computes them
    (:func:`~urvm.sim.run.finish_run`). A run that fails (its design, its preparation, its
    simulation: diverged, past ``timeout_s``) is recorded as failed and the other runs go on; a
    run the compiled engine cannot run is simulated alone by ``simulate(engine="compiled")``,
    which runs it on the Python loop with a one-line warning, kept in the run's warnings.
    """
    from urvm.sim import compiled
    from urvm.sim.simulator import simulate

    rows: list[dict] = []
    ready = []  # (row, found warnings, PreparedRun, seconds so far)
    for run_id, scenario, controller, prepared, key in items:
        if prepared is None and key is not None:
            prepared = _prepare_controller(key, scenario, controller, make_controller)
        row, found = _start_row(run_id, prepared, "compiled")
        rows.append(row)
        if prepared is not None and prepared.error is not None:
            row.update(status="failed", error=f"controller design failed: {prepared.error}", wall_s=0.0, warnings=found)
            continue
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                run = prepare_run(scenario, controller, make_controller=_factory(make_controller, prepared))
                reason = compiled.unsupported(run.plant, controller=run.inputs["controller"],
                                              actuator=run.inputs["actuator"], joint_torque=run.inputs["joint_torque"],
                                              disturbance=run.inputs["disturbance"])
            except Exception as exc:  # noqa: BLE001 - a failed run is recorded, the campaign goes on
                row.update(status="failed", error=_error_text(exc), wall_s=time.perf_counter() - t0)
                run = None
        _add_warnings(found, caught)
        row["warnings"] = found
        if run is None:
            continue
        if reason is not None:  # alone, on the Python loop, with the engine's note in the warnings
            _simulate_alone(row, run, timeout_s, time.perf_counter() - t0, simulate)
        else:
            ready.append((row, run, time.perf_counter() - t0))
    groups: dict[str, list] = {}  # the runner sends one batch key per task; any other runs make their own batch
    for item in ready:
        groups.setdefault(batch_key(item[1].scenario, item[1].controller_name), []).append(item)
    for group in groups.values():
        first = group[0][1]
        batch = [compiled.BatchRun(controller=r.inputs["controller"], joint_torque=r.inputs["joint_torque"],
                                   q0=r.inputs["q0"], v0=r.inputs["v0"], plant=r.plant, actuator=r.inputs["actuator"],
                                   disturbance=r.inputs["disturbance"], meta=r.inputs["meta"]) for _, r, _ in group]
        try:
            results = compiled.simulate_batch(first.plant, first.scenario.duration, batch, dt=first.scenario.dt,
                                              record_every=first.scenario.record_every, threads=1, timeout_s=timeout_s,
                                              errors="return")
        except SimulationError:  # runs that do not make one batch (e.g. another system in a composition): one by one
            for row, run, spent in group:
                _simulate_alone(row, run, timeout_s, spent, simulate)
            continue
        for (row, run, spent), result in zip(group, results):
            _finish(row, run, result, spent)
    return rows


def _simulate_alone(row: dict, run, timeout_s, spent: float, simulate) -> None:
    """One prepared run on ``simulate(engine="compiled")`` (falling back, with its warning, when it must)."""
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = simulate(run.plant, run.scenario.duration, **run.inputs, timeout_s=timeout_s, engine="compiled")
        except Exception as exc:  # noqa: BLE001 - a failed run is recorded, the campaign goes on
            result = exc
    _add_warnings(row["warnings"], caught)
    _finish(row, run, result, spent + time.perf_counter() - t0, timed=True)


def _finish(row: dict, run, result, spent: float, timed: bool = False) -> None:
    """The row of a simulated run (or of its error): metrics as run_scenario computes them, wall time."""
    if isinstance(result, Exception):  # a batch's failed run carries its simulation's wall time
        row.update(status="failed", error=_error_text(result),
                   wall_s=spent + (0.0 if timed else float(getattr(result, "wall_time_s", 0.0))))
        return
    sim_s = 0.0 if timed else float((result.meta or {}).get("wall_time_s", 0.0))
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            metrics = finish_run(run, result)
        except Exception as exc:  # noqa: BLE001 - a failed run is recorded, the campaign goes on
            row.update(status="failed", error=_error_text(exc), wall_s=spent + sim_s + time.perf_counter() - t0)
            return
    _add_warnings(row["warnings"], caught)
    row["wall_s"] = spent + sim_s + time.perf_counter() - t0
    _ok(row, result, metrics)


# ------------------------------------------------------------------------------ executor
def _note(done: int, total: int, failed: int, t_start: float) -> str:
    elapsed = time.perf_counter() - t_start
    rate = done / elapsed * 60.0 if elapsed > 0 and done else 0.0
    left = (total - done) * elapsed / done if done else math.nan
    left_txt = "?" if not math.isfinite(left) else f"{left:.0f} s"
    return f"{done}/{total} runs, {rate:.1f} runs/min, {left_txt} left, {failed} failed"


# ------------------------------------------------------------------------------ entry point
def run_campaign(path_or_campaign, out_dir, *, workers: int | None = None, scheduler: str | None = None,
                 progress: CampaignProgress | None = None, overrides=(), rerun_failed: bool = False,
                 report: bool = True, make_controller=None, dashboard: bool = False,
                 notice: Callable[[str], None] | None = None, engine: str | None = None):
    """Run every missing run of a campaign on a Dask cluster; return the table of all runs.

    Parameters
    ----------
    path_or_campaign : str, Path or Campaign
        A shipped campaign name (``robustness``, ``tiny``), a YAML/TOML campaign file, or a
        :class:`~urvm.studies.campaign.spec.Campaign`.
    out_dir : path
        Output folder: ``results.parquet``, ``parts/``, ``report.md`` and figures. Rerunning
        with the same folder computes only the runs without a valid part (resume). One
        campaign at a time holds the folder (:func:`~urvm.studies.campaign.results.lock_folder`).
    workers : int, optional
        Local cluster size (default: the number of cores). Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``) to use instead of a local
        cluster: the user's own cluster, inside the user's own trust boundary
        (docs/reliability.md).
    progress : callable ``(done, total, note)``, optional
        Called as runs complete; ``note`` says the rate (runs/min), time left and failures.
    overrides : sequence of str
        ``key=value`` strings (the command line's ``--set``): campaign fields such as
        ``samples=5`` or ``seed=3``, else overrides of the base scenario such as
        ``duration=2`` (:func:`urvm.studies.campaign.spec.load_campaign`).
    rerun_failed : bool
        Also recompute runs whose stored result is a failure.
    report : bool
        Write ``report.md`` and its figures (:func:`urvm.studies.campaign.report.write_report`).
    make_controller : callable, optional
        A controller factory with the registry's signature instead of the registry (it must
        be picklable to the workers).
    dashboard : bool
        The local cluster serves its scheduler's dashboard on ``127.0.0.1:8787``; by default
        it has no HTTP server at all (:mod:`urvm.studies.dask_local`).
    notice : callable ``(line)``, optional
        Receives one line per part file that was not trusted and is computed again (default:
        printed on stderr as ``urvm: warning: ...``).
    engine : {"compiled", "python"}, optional
        The simulator's loop, instead of the campaign's ``engine`` field (default there:
        ``compiled``, batched: docs/campaigns.md, "Engine"). Each run records the engine it was
        computed for (``engine``) and the one that ran it (``engine_used``).

    Returns
    -------
    pandas.DataFrame
        One row per run (docs/campaigns.md); ``attrs`` holds ``new_runs`` (computed now),
        ``skipped`` (found in ``parts/``), ``failed``, ``designs`` (design tasks), ``workers``,
        ``wall_s`` and ``redone`` (the run ids whose part was invalid and was computed again).

    Raises
    ------
    ScenarioError
        A malformed campaign or an unknown key (named).
    FolderInUse
        Another campaign holds ``out_dir`` (named, with its pid).
    EngineMismatch
        ``out_dir`` holds runs of this campaign computed for the other engine (a folder holds
        one engine's results; nothing is computed).
    UrvmError
        ``scheduler`` does not answer within a few seconds.
    """
    t_start = time.perf_counter()
    campaign = load_campaign(path_or_campaign, list(overrides))
    if engine is not None:
        campaign = dataclasses.replace(campaign, engine=engine)  # checked there (ScenarioError)
    runs = expand_runs(campaign)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if notice is None:
        def notice(line):
            print(f"urvm: warning: {line}", file=sys.stderr, flush=True)

    with lock_folder(out):
        fragments: dict[str, dict] = {}
        todo: dict[str, RunSpec] = {}
        redone: list[str] = []
        for run in runs:
            if run.run_id in fragments or run.run_id in todo:
                continue  # two runs with identical inputs: computed once
            try:
                part = read_part(out, run.run_id)
            except BadPart as bad:
                notice(f"part {bad.path} is not a valid record of run {run.run_id} ({bad.why}): it is computed again")
                redone.append(run.run_id)
                part = None
            if part is not None and (part.get("status") == "ok" or not rerun_failed):
                fragments[run.run_id] = part
            else:
                todo[run.run_id] = run
        _check_engine(out, fragments, campaign.engine)
        write_json(out / "campaign.json", {"campaign": campaign_to_dict(campaign), "source": campaign.source,
                                           "scenario_arg": campaign.scenario_path(), "runs": len(runs)})
        skipped = len(fragments)
        stats = {"new_runs": 0, "skipped": skipped, "designs": 0, "workers": 0, "lost": 0, "redone": redone}

        if todo:
            stats.update(_compute(campaign, list(todo.values()), out, fragments, workers, scheduler, progress,
                                  make_controller, dashboard))
        elif progress is not None:
            progress(0, 0, f"nothing to run: all {len(runs)} runs found in {parts_dir(out)}")

        df = assemble_table(runs, fragments, campaign)
        stats["failed"] = int((df["status"] != "ok").sum())
        stats["wall_s"] = time.perf_counter() - t_start
        base = campaign.base_scenario()
        write_table(df, out / "results.parquet", campaign, {"scenario_arg": campaign.scenario_path(),
                                                                "reference_controller": base.reference_controller,
                                                                "last_invocation": stats})
        df.attrs.update(stats)
        df.attrs["scenario_arg"] = campaign.scenario_path()
        df.attrs["campaign_dict"] = campaign_to_dict(campaign)
        if report:
            from urvm.studies.campaign.report import write_report

            write_report(out, df)
    return df


def _compute(campaign, todo, out, fragments, workers, scheduler, progress, make_controller, dashboard=False) -> dict:
    """Submit the design tasks and the runs to the study's executor; collect the runs as they complete.

    The python engine: one task per run; the runs without an H-infinity part are submitted at
    once, the runs of a design as soon as it is in. The compiled engine: tasks of
    :func:`batch_size` runs of one :func:`batch_key` (:func:`_execute_batch`); a design
    shared by several runs is a task of its own as with the python engine, a design used by
    one run only is made in that run's batch task (no round trip through the client). A task
    lost to the cluster (its future raises) has its runs recorded as failed but not stored.
    """
    keys = {run.run_id: controller_key(run.scenario, run.controller, make_controller=make_controller) for run in todo}
    total = len(todo)
    compiled_engine = campaign.engine == "compiled"
    users: dict[str, int] = {}
    for key in keys.values():
        if key is not None:
            users[key] = users.get(key, 0) + 1

    def warm():
        # Compile (or load) the kernels here first: the workers then load them from numba's cache
        # (or inherit them) instead of each compiling them at once on a fresh install.
        load_scenario_system(campaign.base_scenario().system).warm_up()
        if compiled_engine:
            from urvm.sim.compiled import warm_up

            warm_up()

    with open_executor(workers, scheduler=scheduler, dask=True, warm=warm, retries=2, dashboard=dashboard) as ex:
        t_submit = time.perf_counter()
        if progress is not None:
            progress(0, total, f"{total} runs to do on {ex.workers} workers")
        size = batch_size(total, ex.workers, max((r.scenario for r in todo), key=_steps)) if compiled_engine else 1
        waiting: dict[str, list[RunSpec]] = {}  # design key -> its runs, until the design is in
        designs: dict[cf.Future, str] = {}
        for run in todo:  # one design task per distinct controller model (shared by runs, or any with python)
            key = keys[run.run_id]
            if key is None or (compiled_engine and users[key] == 1):
                continue
            if key not in waiting:
                waiting[key] = []
                designs[ex.submit(_prepare_controller, key, run.scenario, run.controller, make_controller)] = key
            waiting[key].append(run)
        tasks: dict[cf.Future, list[RunSpec]] = {}
        queues: dict[str, list[tuple[RunSpec, _Prepared | None]]] = {}  # batch key -> runs ready for a batch

        def submit(run, prepared) -> cf.Future:
            fut = ex.submit(_execute_run, run.run_id, run.scenario, run.controller, make_controller, prepared,
                            campaign.run_timeout_s)
            tasks[fut] = [run]
            return fut

        def submit_batch(group) -> cf.Future:
            items = [(run.run_id, run.scenario, run.controller, prepared,
                      keys[run.run_id] if prepared is None else None) for run, prepared in group]
            fut = ex.submit(_execute_batch, items, make_controller, campaign.run_timeout_s)
            tasks[fut] = [run for run, _ in group]
            return fut

        def queue(run, prepared) -> None:
            queues.setdefault(batch_key(run.scenario, run.controller), []).append((run, prepared))

        def flush(everything: bool) -> set:
            """Full batches (and with ``everything`` the rest) of the ready runs, submitted."""
            new = set()
            for bkey in list(queues):
                q = queues[bkey]
                while len(q) >= size or (everything and q):
                    group, queues[bkey] = q[:size], q[size:]
                    q = queues[bkey]
                    new.add(submit_batch(group))
                if not q:
                    del queues[bkey]
            return new

        for run in todo:
            if keys[run.run_id] is None or (compiled_engine and users[keys[run.run_id]] == 1):
                if compiled_engine:
                    queue(run, None)
                else:
                    submit(run, None)
        pending = set(designs) | set(tasks)
        if compiled_engine:
            pending |= flush(everything=not designs)
        done = failed = lost = 0
        while pending or queues:
            if compiled_engine and queues and (not designs or sum(1 for f in pending if f in tasks) < ex.workers):
                pending |= flush(everything=True)  # no design to wait for, or a worker would idle
            finished, pending = ex.wait(pending, timeout=0.2)
            for fut in finished:
                if fut in designs:
                    group = waiting.pop(designs.pop(fut))
                    try:
                        prepared = fut.result()
                    except Exception as exc:  # noqa: BLE001 - the design task was lost to the cluster
                        for run in group:
                            fragments[run.run_id] = _lost(run, exc)
                            lost += 1
                            done += 1
                            failed += 1
                            if progress is not None:
                                progress(done, total, _note(done, total, failed, t_submit))
                        continue
                    if compiled_engine:
                        for run in group:
                            queue(run, prepared)
                        pending |= flush(everything=not designs)
                    else:
                        pending |= {submit(run, prepared) for run in group}
                    continue
                group = tasks.pop(fut)
                try:
                    result = fut.result()
                except Exception as exc:  # noqa: BLE001 - lost to the cluster (e.g. KilledWorker): not stored
                    rows = [_lost(run, exc) for run in group]
                    lost += len(group)
                else:
                    rows = result if isinstance(result, list) else [result]
                    for fragment in rows:
                        write_part(out, fragment)
                for run, fragment in zip(group, rows):
                    fragments[run.run_id] = fragment
                    done += 1
                    failed += fragment.get("status") != "ok"
                if progress is not None:
                    progress(done, total, _note(done, total, failed, t_submit))
        return {"new_runs": total - lost, "designs": len(set(k for k in keys.values() if k)), "workers": ex.workers,
                "lost": lost, "batch_size": size}


# ------------------------------------------------------------------------------ batches
#: Scenario fields every run of a batch shares (``simulate_batch`` takes one system, duration,
#: step and recording, and controllers of one kind and period); the rest may differ per run.
_BATCH_FIELDS = ("system", "duration", "dt", "record_every", "control_dt")

#: Most runs in one batch task, and most integration steps in one (about 3 s of a core).
MAX_BATCH_RUNS, MAX_BATCH_STEPS = 64, 100_000


def _steps(scenario: Scenario) -> int:
    return max(1, int(round(scenario.duration / scenario.dt)))


def batch_key(scenario: Scenario, controller: str) -> str:
    """Runs with equal keys go into one batch: the controller, the actuator kind and
    :data:`_BATCH_FIELDS` of the scenario."""
    data = scenario_to_dict(scenario)
    key = {k: data[k] for k in _BATCH_FIELDS}
    key.update(controller=controller, actuator=data["actuator"]["kind"])
    return json.dumps(key, sort_keys=True, default=repr, separators=(",", ":"))


def batch_size(runs: int, workers: int, scenario: Scenario) -> int:
    """Runs per batch task: at least four tasks per worker (so that both stay busy to the end
    and the progress moves), at most :data:`MAX_BATCH_RUNS` runs and about
    :data:`MAX_BATCH_STEPS` integration steps (a few seconds of a core) per task."""
    return max(1, min(MAX_BATCH_RUNS, MAX_BATCH_STEPS // _steps(scenario), math.ceil(runs / (4 * max(1, workers)))))


class EngineMismatch(UrvmError):
    """The folder holds runs of the campaign computed for another engine than the one asked for."""


def part_engine(part: dict) -> str:
    """The engine a stored run was computed for (parts written before the engine choice: python)."""
    return part.get("engine") or "python"


def _check_engine(out: Path, fragments: dict[str, dict], engine: str) -> None:
    """Refuse to resume into a folder whose runs were computed for the other engine.

    The two engines agree to 1e-9, not bit for bit, so a table of one campaign holds one
    engine's numbers: a resume that would mix them stops before computing anything.
    """
    other = sorted({part_engine(p) for p in fragments.values()} - {engine})
    if other:
        count = sum(part_engine(p) in other for p in fragments.values())
        raise EngineMismatch(
            f"folder {out}: {count} of its runs were computed with engine {' and '.join(other)}, and this campaign asks for "
            f"engine {engine}; one folder holds one engine's results (they agree to 1e-9, not bit for bit): rerun with "
            f"--engine {other[0]} to resume them, or choose another --out")


def _lost(run: RunSpec, exc: BaseException) -> dict:
    return {"run_id": run.run_id, "status": "failed", "error": f"lost by the cluster: {_error_text(exc)}",
            "wall_s": math.nan, "worker": "", "engine": None, "engine_used": None}
