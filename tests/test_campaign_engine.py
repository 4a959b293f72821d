"""Campaigns on the compiled engine: the engine choice, batched runs, and what a run records.

References (independent computations):

* a batched run against the same run done alone, ``run_scenario(..., engine="compiled")``: the
  batch calls the same compiled step on the same inputs, so the metrics are held **bit for bit**;
* the compiled engine against the Python loop, ``run_scenario(..., engine="python")``: the two
  engines differ by round-off only (docs/benchmarks.md section 4: about 1e-14 relative over a
  60 s run), held within **1e-9 relative** (the issue's tolerance), with an absolute floor of
  1e-12 for metrics that are zero up to round-off;
* the error texts of failed runs are the simulator's own (``urvm.sim.simulator``).

The in-process tests call the batch task itself (``runner._execute_batch``), as a worker
would; the ones marked ``dask`` run small campaigns (1-2 s runs) on a two-worker cluster.
"""

from __future__ import annotations

import json
import warnings

import pytest

from tests.conftest import leaf_numbers
import yaml

from urvm.errors import ScenarioError
from urvm.studies.campaign.spec import campaign_from_dict, campaign_to_dict, expand_runs, load_campaign


def small(**changes) -> dict:
    data = {"name": "engine", "scenario": "paper", "overrides": ["duration=2"], "controllers": ["smc", "smc+hinf"],
            "samples": 3, "seed": 7,
            "vary": {"model_error.added_mass": {"distribution": "uniform", "low": 0.0, "high": 0.4},
                     "actuator.time_constant": {"distribution": "uniform", "low": 0.05, "high": 0.15},
                     "current.speed": {"distribution": "uniform", "low": 0.0, "high": 0.2}}}
    data.update(changes)
    return data


def numbers(tree):
    """Every number of a metrics tree, by its path."""
    return leaf_numbers(tree)


def assert_close_metrics(a: dict, b: dict, rel=1e-9, abs_=1e-12):
    got = dict(numbers(b))
    expected = dict(numbers(a))
    assert got.keys() == expected.keys()
    for path, value in expected.items():
        assert got[path] == pytest.approx(value, rel=rel, abs=abs_), path


# ------------------------------------------------------------------------------ the field
def test_engine_field_defaults_to_compiled_and_is_checked(tmp_path):
    assert campaign_from_dict(small()).engine == "compiled"
    assert load_campaign("tiny").engine == "compiled"
    assert load_campaign("tiny", ["engine=python"]).engine == "python"
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump({**small(), "engine": "python"}))
    c = load_campaign(path)
    assert c.engine == "python" and campaign_to_dict(c)["engine"] == "python"
    toml = tmp_path / "c.toml"
    toml.write_text('scenario = "paper"\ncontrollers = ["smc"]\nengine = "python"\n')
    assert load_campaign(toml).engine == "python"
    with pytest.raises(ScenarioError, match="engine must be one of compiled, python, got 'numba'"):
        campaign_from_dict(small(engine="numba"))
    with pytest.raises(ScenarioError, match="'engine' must be a string"):
        campaign_from_dict(small(engine=1))


def test_batch_size_keeps_workers_busy_and_tasks_short():
    from urvm.sim.scenario import load_scenario
    from urvm.studies.campaign.runner import MAX_BATCH_STEPS, batch_size

    paper = load_scenario("paper")  # 60 s at 0.02 s: 3000 steps
    assert batch_size(200, 2, paper) == 25  # ceil(200 / (4 x 2)): at least four tasks per worker
    assert batch_size(10_000, 2, paper) == MAX_BATCH_STEPS // 3000 == 33  # about 100 000 steps a task
    assert batch_size(3, 2, paper) == 1
    assert batch_size(10_000, 2, paper.with_changes(duration=1.0)) == 64  # at most 64 runs a task


def test_batch_key_separates_what_one_batch_cannot_hold():
    from urvm.studies.campaign.runner import batch_key

    runs = expand_runs(campaign_from_dict(small()))
    smc = {batch_key(r.scenario, r.controller) for r in runs if r.controller == "smc"}
    assert len(smc) == 1  # model error, lag and current differ per sample: one batch
    assert len({batch_key(r.scenario, r.controller) for r in runs}) == 2  # smc, smc+hinf
    base = runs[0].scenario
    assert batch_key(base, "smc") != batch_key(base.with_changes(duration=3.0), "smc")


# ------------------------------------------------------------------------------ the batch task
def items_of(runs):
    from urvm.studies.campaign.runner import controller_key

    return [(r.run_id, r.scenario, r.controller, None, controller_key(r.scenario, r.controller)) for r in runs]


def alone(run):
    from urvm.sim.run import run_scenario

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return run_scenario(run.scenario, run.controller, engine="compiled")


def test_a_batched_run_equals_the_same_run_alone_bit_for_bit():
    """Three samples of smc and of smc+hinf (each its own design), as the batch task runs them."""
    from urvm.studies.campaign.runner import _execute_batch, flatten_metrics

    runs = expand_runs(campaign_from_dict(small()))
    for controller in ("smc", "smc+hinf"):
        group = [r for r in runs if r.controller == controller]
        rows = _execute_batch(items_of(group), None)
        assert [row["run_id"] for row in rows] == [r.run_id for r in group]
        for run, row in zip(group, rows):
            assert row["status"] == "ok", row["error"]
            assert row["engine"] == "compiled" and row["engine_used"] == "compiled" and row["batch_size"] == 3
            result, metrics = alone(run)
            assert result.meta["engine"] == "compiled"
            assert flatten_metrics(row["metrics"]) == flatten_metrics(metrics), run.run_id  # bit for bit
            if controller == "smc+hinf":
                assert row["design_key"] and row["design_s"] > 0  # designed in the batch task
                assert row["hinf"]["gamma"] == result.meta["hinf"]["gamma"]


def test_a_new_fast_design_per_run_then_one_batch():
    """smc+hinf with the Riccati synthesis and a model error per sample: each run its own design,
    made in the batch task before the batch is simulated; each run equal to itself alone."""
    from urvm.studies.campaign.runner import _execute_batch, flatten_metrics

    camp = campaign_from_dict(small(controllers=["smc+hinf"], samples=2,
                                    overrides=["duration=2", "gains.smc+hinf.synthesis=fast"]))
    runs = expand_runs(camp)
    rows = _execute_batch(items_of(runs), None)
    assert len({row["design_key"] for row in rows}) == 2  # a new design per run
    for run, row in zip(runs, rows):
        assert row["status"] == "ok" and row["batch_size"] == 2, row["error"]
        result, metrics = alone(run)
        assert result.meta["scenario"]["gains"]["smc+hinf"]["synthesis"] == "fast"
        assert flatten_metrics(row["metrics"]) == flatten_metrics(metrics)
        assert row["hinf"]["gamma"] == result.meta["hinf"]["gamma"]


def test_a_diverged_or_timed_out_run_fails_alone_in_its_batch():
    """A run that leaves the physical bounds (500 m/s: the drag blows the first step up), one past
    its budget and two refused by their gains:
    each recorded with the simulator's (or the controller's) message, the others computed."""
    from urvm.studies.campaign.runner import _execute_batch, flatten_metrics

    camp = campaign_from_dict(small(controllers=["smc"], samples=1, vary={}, overrides=["duration=1"],
                                    grid={"initial.nu": [[0, 0, 0, 0, 0, 0], [500.0, 0, 0, 0, 0, 0]],
                                          "gains.smc.K_D": [10.0, -1.0]}))
    runs = expand_runs(camp)
    long = [r for r in expand_runs(campaign_from_dict(small(controllers=["smc"], samples=1, vary={},
                                                            overrides=["duration=600"])))]
    rows = _execute_batch(items_of(runs + long), None, timeout_s=0.2)
    by_id = {row["run_id"]: row for row in rows}
    status = {(tuple(r.params["initial.nu"]) if "initial.nu" in r.params else "long", r.params.get("gains.smc.K_D")):
              by_id[r.run_id] for r in runs + long}
    ok = status[((0, 0, 0, 0, 0, 0), 10.0)]
    assert ok["status"] == "ok", ok["error"]
    diverged = status[((500.0, 0, 0, 0, 0, 0), 10.0)]
    assert diverged["status"] == "failed" and "SimulationError" in diverged["error"]
    # the simulator's own message (urvm.sim.simulator._check_state), as the run alone gives it
    assert "simulation diverged at t = 0.0200 s: vehicle linear speed" in diverged["error"], diverged["error"]
    for nu in ((0, 0, 0, 0, 0, 0), (500.0, 0, 0, 0, 0, 0)):
        refused = status[(nu, -1.0)]
        assert refused["status"] == "failed" and "ControllerError" in refused["error"] and "K_D" in refused["error"]
    timed_out = status[("long", None)]
    assert timed_out["status"] == "failed" and "time budget of 0.2 s" in timed_out["error"]
    assert "of 600 s simulated" in timed_out["error"]
    # the run that is ok is the run done alone
    _, metrics = alone(next(r for r in runs if r.run_id == ok["run_id"]))
    assert flatten_metrics(ok["metrics"]) == flatten_metrics(metrics)


def test_a_run_the_compiled_engine_cannot_run_falls_back_with_its_note():
    """A controller outside the registry's compiled kinds: run on the Python loop, the note kept."""
    from urvm.studies.campaign.runner import _execute_batch

    runs = [r for r in expand_runs(campaign_from_dict(small(samples=2))) if r.controller == "smc"]
    rows = _execute_batch(items_of(runs), _wrapped_factory)
    for row in rows:
        assert row["status"] == "ok", row["error"]
        assert row["engine"] == "compiled" and row["engine_used"] == "python"
        notes = [w for w in row["warnings"] if "compiled engine cannot run" in w]
        assert len(notes) == 1 and "runs on the python loop" in notes[0], row["warnings"]


class _Wrapped:
    """A controller the compiled engine has no case for (a plain wrapper of the registry's)."""

    def __init__(self, inner):
        self.inner, self.name, self.dt = inner, "wrapped-" + inner.name, inner.dt

    def reset(self):
        self.inner.reset()

    def step(self, m):
        return self.inner.step(m)

    def design_report(self):
        return self.inner.design_report()


def _wrapped_factory(name, model, **kwargs):
    from urvm.control.registry import make_controller

    return _Wrapped(make_controller(name, model, **kwargs))


# ------------------------------------------------------------------------------ on a cluster
@pytest.mark.dask
def test_compiled_campaign_agrees_with_python_and_with_runs_alone(cluster, tmp_path):
    from urvm.studies.campaign.runner import flatten_metrics, run_campaign

    lc, _ = cluster
    camp = campaign_from_dict(small())
    compiled_df = run_campaign(camp, tmp_path / "c", scheduler=lc.scheduler_address, report=False)
    python_df = run_campaign(camp, tmp_path / "p", scheduler=lc.scheduler_address, report=False, engine="python")
    assert list(compiled_df["status"]) == ["ok"] * 6 and list(python_df["status"]) == ["ok"] * 6
    assert set(compiled_df["engine"]) == {"compiled"} and set(compiled_df["engine_used"]) == {"compiled"}
    assert set(python_df["engine"]) == {"python"} and set(python_df["engine_used"]) == {"python"}
    assert compiled_df.attrs["batch_size"] == 1  # 6 runs on 2 workers: ceil(6 / 8)
    cols = compiled_df.attrs["metric_columns"]
    for i in range(6):
        for col in cols:
            expected = python_df[col].iloc[i]  # NaN where a run has no such metric (hinf.gamma of smc)
            assert compiled_df[col].iloc[i] == pytest.approx(expected, rel=1e-9, abs=1e-12, nan_ok=True), col
    # a run of the campaign is that run alone on the compiled engine, bit for bit
    runs = expand_runs(camp)
    for run in (runs[0], runs[1]):
        _, metrics = alone(run)
        for key, value in flatten_metrics(metrics).items():
            assert compiled_df[key].iloc[run.index] == value, key
    # each part records the engine it was computed for and the one that ran it
    part = json.loads((tmp_path / "c" / "parts" / f"{runs[1].run_id}.json").read_text())
    assert part["engine"] == "compiled" and part["engine_used"] == "compiled"
    # the report says the engine, and its reproduce commands name it (they give the run's numbers bit for bit)
    from urvm.studies.campaign.report import write_report

    text = write_report(tmp_path / "c", compiled_df).read_text()
    assert "* engine: `compiled`" in text
    assert "urvm simulate --scenario paper --controller smc --set duration=2 --set " in text
    assert text.count("--engine compiled") >= 2


@pytest.mark.dask
def test_batches_of_many_runs_on_two_workers(cluster, tmp_path):
    """24 runs on 2 workers: batches of 3 (ceil(24 / 8)), each run equal to itself alone."""
    from urvm.studies.campaign.runner import flatten_metrics, run_campaign

    lc, _ = cluster
    camp = campaign_from_dict(small(controllers=["smc"], samples=24, overrides=["duration=1"]))
    seen = []
    df = run_campaign(camp, tmp_path, scheduler=lc.scheduler_address, report=False,
                      progress=lambda d, t, n: seen.append(d))
    assert list(df["status"]) == ["ok"] * 24 and df.attrs["batch_size"] == 3
    assert seen[-1] == 24 and len(seen) >= 8  # the progress moves batch by batch
    for run in expand_runs(camp)[::7]:
        _, metrics = alone(run)
        for key, value in flatten_metrics(metrics).items():
            assert df[key].iloc[run.index] == value, key


@pytest.mark.dask
def test_a_resume_never_mixes_engines(cluster, tmp_path):
    from urvm.studies.campaign.runner import EngineMismatch, run_campaign

    lc, _ = cluster
    camp = campaign_from_dict(small(controllers=["smc"], samples=2, overrides=["duration=1"]))
    first = run_campaign(camp, tmp_path, scheduler=lc.scheduler_address, report=False, engine="python")
    assert set(first["engine"]) == {"python"}
    with pytest.raises(EngineMismatch, match="2 of its runs were computed with engine python.*--engine python"):
        run_campaign(camp, tmp_path, scheduler=lc.scheduler_address, report=False)  # the default: compiled
    assert len(list((tmp_path / "parts").glob("*.json"))) == 2  # nothing computed, nothing overwritten
    again = run_campaign(camp, tmp_path, scheduler=lc.scheduler_address, report=False, engine="python")
    assert again.attrs["new_runs"] == 0
    # A part from before the engine choice (no engine field) is a python run.
    path = next((tmp_path / "parts").glob("*.json"))
    part = json.loads(path.read_text())
    del part["engine"], part["engine_used"]
    path.write_text(json.dumps(part))
    with pytest.raises(EngineMismatch):
        run_campaign(camp, tmp_path, scheduler=lc.scheduler_address, report=False, engine="compiled")


@pytest.mark.dask
def test_engine_on_the_command_line(cluster, tmp_path, capsys):
    from urvm.cli import main
    from urvm.studies.campaign.runner import read_results

    lc, _ = cluster
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(small(controllers=["smc"], samples=1, overrides=["duration=0.5"])))
    assert main(["campaign", str(path), "--out", str(tmp_path / "o"), "--scheduler", lc.scheduler_address,
                 "--engine", "python", "--quiet"]) == 0
    assert set(read_results(tmp_path / "o")["engine"]) == {"python"}
    capsys.readouterr()
    assert main(["campaign", str(path), "--out", str(tmp_path / "o"), "--scheduler", lc.scheduler_address,
                 "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("urvm: error: folder ") and "--engine python" in err[0]


def test_simulate_engine_flag(tmp_path, capsys):
    from urvm.cli import main

    for engine in ("python", "compiled"):
        assert main(["simulate", "--scenario", "paper", "--set", "duration=0.5", "--engine", engine, "--json",
                     "--quiet"]) == 0
        summary = json.loads(capsys.readouterr().out)
        assert summary["meta"]["engine"] == engine
    with pytest.raises(SystemExit) as exc:
        main(["simulate", "--scenario", "paper", "--engine", "numba"])
    assert exc.value.code == 2 and "invalid choice: 'numba'" in capsys.readouterr().err

