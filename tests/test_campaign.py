"""Campaigns: the file format, seeds, the run list, and runs on local Dask clusters.

The tests that start a cluster are marked ``dask`` (deselect with ``-m 'not dask'``). Their
scenarios are shortened to 1-2 s so that the whole file runs in well under three minutes on
two cores. Expected numbers come from independent computations: a bare ``run_scenario`` call
for the metrics of a run, ``scipy.stats.spearmanr`` for the rank correlation, NumPy's
``SeedSequence`` for the sampled values.
"""

from __future__ import annotations

import math
import os
import signal
import zlib

import numpy as np
import pytest

from tests.conftest import need_campaign_extras
import yaml

from urvm.studies.campaign.spec import (
    campaign_from_dict,
    expand_runs,
    list_campaigns,
    load_campaign,
    run_id,
    sample_values,
    yaml_value,
)
from urvm.errors import ScenarioError
from urvm.sim.scenario import load_scenario



def small(**changes) -> dict:
    """A campaign as plain data: 2 s paper scenario, 3 samples of the model error, two controllers."""
    data = {
        "name": "small",
        "scenario": "paper",
        "overrides": ["duration=2"],
        "controllers": ["smc", "hinf"],
        "samples": 3,
        "seed": 5,
        "vary": {"model_error.added_mass": {"distribution": "uniform", "low": 0.0, "high": 0.4},
                 "model_error.damping": {"distribution": "uniform", "low": 0.0, "high": 0.4}},
    }
    data.update(changes)
    return data


# ------------------------------------------------------------------------------ file format
def test_shipped_campaigns_load_and_expand():
    shipped = list_campaigns()
    assert {"robustness", "tiny"} <= set(shipped)
    robust = load_campaign("robustness")
    assert robust.samples == 50 and len(robust.run_controllers()) == 4
    assert len(expand_runs(robust)) == 50 * 4
    assert len(expand_runs(load_campaign("tiny"))) == 3 * 2


def test_yaml_and_toml_files_give_the_same_campaign(tmp_path):
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(small()))
    (tmp_path / "c.toml").write_text(
        'name = "small"\nscenario = "paper"\noverrides = ["duration=2"]\ncontrollers = ["smc", "hinf"]\n'
        "samples = 3\nseed = 5\n"
        '[vary."model_error.added_mass"]\ndistribution = "uniform"\nlow = 0.0\nhigh = 0.4\n'
        '[vary."model_error.damping"]\ndistribution = "uniform"\nlow = 0.0\nhigh = 0.4\n')
    a, b = load_campaign(tmp_path / "c.yaml"), load_campaign(tmp_path / "c.toml")
    assert [r.run_id for r in expand_runs(a)] == [r.run_id for r in expand_runs(b)]
    with pytest.raises(ScenarioError, match=r"c.toml.*unknown campaign key 'sampels'"):
        (tmp_path / "c.toml").write_text("sampels = 3\n")
        load_campaign(tmp_path / "c.toml")


def test_set_reaches_campaign_fields_and_the_base_scenario():
    c = load_campaign("robustness", ["samples=2", "controllers=[smc]", "duration=1", "model_error.damping=0.1"])
    assert c.samples == 2 and c.controllers == ("smc",)
    assert c.overrides == ("duration=1", "model_error.damping=0.1")
    assert c.base_scenario().duration == 1.0
    with pytest.raises(ScenarioError, match="durration"):
        load_campaign("tiny", ["durration=1"])


def test_unknown_top_level_key_is_named():
    with pytest.raises(ScenarioError, match="unknown campaign key 'sample'"):
        campaign_from_dict(small(sample=3))


def test_unknown_variation_key_is_named():
    data = small(vary={"model_error.addedmass": {"distribution": "uniform", "low": 0, "high": 1}})
    with pytest.raises(ScenarioError, match="model_error.addedmass"):
        campaign_from_dict(data)
    with pytest.raises(ScenarioError, match="gains.smc.K_D|unknown scenario key 'gainz'"):
        campaign_from_dict(small(grid={"gainz.smc.K_D": [1, 2]}))
    with pytest.raises(ScenarioError, match="vary.model_error.damping.sigma"):
        campaign_from_dict(small(vary={"model_error.damping": {"distribution": "normal", "mean": 0, "sigma": 1}}))


def test_bad_distributions_are_refused():
    with pytest.raises(ScenarioError, match="distribution must be one of"):
        campaign_from_dict(small(vary={"model_error.damping": {"distribution": "beta", "low": 0, "high": 1}}))
    with pytest.raises(ScenarioError, match="log-uniform distribution needs 0 < low"):
        campaign_from_dict(small(vary={"model_error.damping": {"distribution": "log-uniform", "low": 0, "high": 1}}))
    with pytest.raises(ScenarioError, match="needs mean and std"):
        campaign_from_dict(small(vary={"model_error.damping": {"distribution": "normal", "low": 0}}))
    # A value the scenario refuses is caught when the runs are expanded (model error must be > -1).
    with pytest.raises(ScenarioError, match="model_error.damping"):
        expand_runs(campaign_from_dict(small(vary={"model_error.damping": {"distribution": "uniform", "low": -3, "high": -2}})))


def test_yaml_value_round_trips_floats_and_lists():
    for v in (1e-05, 0.1, -2.5e300, 40.0, [1.0, 2e-7, 3.0], "smc"):
        assert yaml.safe_load(yaml_value(v)) == v


# ------------------------------------------------------------------------------ seeds
def test_sampled_values_come_from_the_seed_sequence_of_sample_and_key():
    c = campaign_from_dict(small())
    for i in range(3):
        expected = np.random.default_rng(np.random.SeedSequence(5, spawn_key=(i, zlib.crc32(b"model_error.added_mass"))))
        assert sample_values(c, i)["model_error.added_mass"] == expected.uniform(0.0, 0.4)
    # The i-th spawned child of the campaign's SeedSequence is the root of sample i's streams.
    assert np.random.SeedSequence(5).spawn(3)[2].spawn_key == (2,)


def test_samples_are_stable_under_more_samples_and_other_variations():
    c3 = campaign_from_dict(small())
    c9 = campaign_from_dict(small(samples=9))
    more = campaign_from_dict(small(vary={**small()["vary"], "actuator.time_constant":
                                          {"distribution": "uniform", "low": 0.05, "high": 0.15}}))
    for i in range(3):
        a, b, m = sample_values(c3, i), sample_values(c9, i), sample_values(more, i)
        assert a == b
        assert a["model_error.added_mass"] == m["model_error.added_mass"]
        assert a["model_error.damping"] == m["model_error.damping"]


def test_runs_cross_samples_grid_and_controllers_with_shared_conditions():
    c = campaign_from_dict(small(grid={"gains.smc.K_D": [5.0, 20.0]}))
    runs = expand_runs(c)
    assert len(runs) == 3 * 2 * 2
    assert [r.index for r in runs] == list(range(12))
    by_case = {}
    for r in runs:
        by_case.setdefault((r.sample, r.grid_index), []).append(r)
    for (sample, gi), group in by_case.items():
        assert [r.controller for r in group] == ["smc", "hinf"]
        assert group[0].params == group[1].params
        assert group[0].params["gains.smc.K_D"] == [5.0, 20.0][gi]
        assert group[0].scenario.gains["smc"]["K_D"] == [5.0, 20.0][gi]
    # Each run's --set list rebuilds its scenario exactly (the report's reproduce command).
    for r in runs[:4]:
        assert load_scenario("paper", list(r.overrides)) == r.scenario


def test_run_id_is_stable_and_names_what_is_computed():
    a, b = expand_runs(campaign_from_dict(small())), expand_runs(campaign_from_dict(small(name="renamed")))
    assert [r.run_id for r in a] == [r.run_id for r in b]
    assert len({r.run_id for r in a}) == len(a)
    s = a[0].scenario
    assert run_id(s, "smc") != run_id(s, "hinf")
    assert run_id(s, "smc") == run_id(s.with_changes(description="other words"), "smc")
    assert run_id(s, "smc") != run_id(s.with_changes(duration=3.0), "smc")


def test_current_speed_and_direction_set_current_N():
    c = campaign_from_dict(small(controllers=["none"], vary={
        "current.speed": {"distribution": "uniform", "low": 0.2, "high": 0.4},
        "current.direction": {"distribution": "uniform", "low": -math.pi, "high": math.pi}}))
    for r in expand_runs(c):
        speed, direction = r.params["current.speed"], r.params["current.direction"]
        cx, cy, cz = r.scenario.current_N
        assert math.isclose(math.hypot(cx, cy), speed, rel_tol=1e-12)
        assert math.isclose(math.atan2(cy, cx), direction, abs_tol=1e-12)
        assert cz == 0.0


def test_random_seed_per_sample_only_when_the_run_is_random():
    plain = expand_runs(campaign_from_dict(small()))
    assert "random_seed" not in plain[0].params
    gusty = expand_runs(campaign_from_dict(small(scenario="current", controllers=["none"])))
    seeds = [r.params["random_seed"] for r in gusty]
    assert len(set(seeds)) == 3 and all(r.scenario.random_seed == r.params["random_seed"] for r in gusty)


def test_spearman_matches_scipy():
    stats = pytest.importorskip("scipy.stats")
    from urvm.studies.campaign.report import spearman

    rng = np.random.default_rng(0)
    x = rng.normal(size=40)
    y = x**3 + rng.normal(size=40)
    y[5] = y[6]  # a tie
    assert math.isclose(spearman(x, y), stats.spearmanr(x, y).statistic, rel_tol=1e-12)
    assert math.isnan(spearman(np.ones(5), np.arange(5.0)))


# ------------------------------------------------------------------------------ on a cluster
ID_AND_PARAMS = ["index", "run_id", "sample", "grid_index", "controller", "model_error.added_mass", "actuator.time_constant"]


def metric_columns(df):
    return [c for c in df.attrs["metric_columns"]]


@pytest.fixture(scope="module")
def two_worker_run(tmp_path_factory):
    need_campaign_extras()
    from urvm.studies.campaign.runner import run_campaign

    out = tmp_path_factory.mktemp("campaign2")
    seen = []
    df = run_campaign("tiny", out, workers=2, progress=lambda d, t, n: seen.append((d, t, n)))
    return out, df, seen


@pytest.mark.dask
def test_shipped_tiny_campaign_on_two_workers(two_worker_run):
    out, df, seen = two_worker_run
    assert len(df) == 6 and list(df["status"]) == ["ok"] * 6
    assert list(df["controller"]) == ["smc", "hinf"] * 3
    assert df.columns[: len(ID_AND_PARAMS)].tolist() == ID_AND_PARAMS
    for col in ("position_error.area_m_s", "orientation_error.area_rad_s", "position_error.peak_m", "command.force.rms_N",
                "junction.arm.force.rms_N", "wall_s", "status", "error"):
        assert col in df
    assert df.attrs["new_runs"] == 6 and df.attrs["workers"] == 2
    assert df.attrs["designs"] == 3  # one H-infinity design per distinct model error, not one per run
    assert seen[-1][:2] == (6, 6) and "runs/min" in seen[-1][2]
    assert (out / "results.parquet").is_file() and len(list((out / "parts").glob("*.json"))) == 6
    assert (out / "report.md").is_file() and (out / "fig_error_areas.png").is_file()
    report = (out / "report.md").read_text()
    assert "urvm simulate --scenario paper --controller hinf --set duration=2" in report


@pytest.mark.dask
def test_table_matches_a_bare_run_scenario(two_worker_run):
    from urvm.studies.campaign.runner import flatten_metrics, read_results
    from urvm.sim.run import run_scenario

    out, _, _ = two_worker_run
    df = read_results(out)
    runs = expand_runs(load_campaign("tiny"))
    for run in (runs[0], runs[1]):  # smc, and hinf (whose design a design task built)
        _, metrics = run_scenario(run.scenario, run.controller, engine="compiled")  # the campaign's default engine
        row = df.iloc[run.index]
        for key, value in flatten_metrics(metrics).items():
            assert row[key] == value, key


@pytest.mark.dask
def test_rerun_resumes_with_zero_new_runs(two_worker_run):
    from urvm.studies.campaign.runner import run_campaign

    out, df, _ = two_worker_run
    again = run_campaign("tiny", out, workers=2)
    assert again.attrs["new_runs"] == 0 and again.attrs["skipped"] == 6
    cols = metric_columns(df)
    assert again[cols].equals(df[cols])
    # A lost part is recomputed, and only that one.
    victim = df["run_id"].iloc[3]
    (out / "parts" / f"{victim}.json").unlink()
    third = run_campaign("tiny", out, workers=1, report=False)
    assert third.attrs["new_runs"] == 1 and third.attrs["designs"] == 1
    assert third[cols].equals(df[cols])


@pytest.mark.dask
def test_one_and_two_workers_give_identical_metrics(two_worker_run, tmp_path):
    from urvm.studies.campaign.runner import run_campaign

    _, df2, _ = two_worker_run
    df1 = run_campaign("tiny", tmp_path, workers=1, report=False)
    assert df1.attrs["workers"] == 1
    cols = ID_AND_PARAMS + metric_columns(df2)
    assert df1[cols].equals(df2[cols])


@pytest.mark.dask
def test_a_killed_worker_loses_nothing(cluster, tmp_path):
    from urvm.studies.campaign.runner import run_campaign

    lc, client = cluster
    camp = campaign_from_dict(small(samples=4))
    killed = []

    def kill_one(done, total, note):
        if done == 1 and not killed:
            busy = {w: ts for w, ts in client.processing().items() if ts}
            victim = max(busy, key=lambda w: len(busy[w]))
            os.kill(client.run(os.getpid, workers=[victim])[victim], signal.SIGKILL)  # the nanny starts a new one
            killed.append((victim, len(busy[victim])))

    df = run_campaign(camp, tmp_path, scheduler=lc.scheduler_address, progress=kill_one, report=False)
    assert killed and killed[0][1] > 0  # it had runs in flight
    assert len(df) == 8 and list(df["status"]) == ["ok"] * 8, df["error"].tolist()
    assert df.attrs["lost"] == 0 and len(list((tmp_path / "parts").glob("*.json"))) == 8
    # The same numbers as a bare run of the same inputs (the worker died, the numbers did not change).
    from urvm.studies.campaign.runner import flatten_metrics
    from urvm.sim.run import run_scenario

    run = expand_runs(camp)[7]
    _, metrics = run_scenario(run.scenario, run.controller, engine="compiled")  # the campaign's default engine
    assert df.iloc[7]["position_error.area_m_s"] == flatten_metrics(metrics)["position_error.area_m_s"]


@pytest.mark.dask
def test_a_failing_run_is_recorded_and_does_not_stop_the_campaign(cluster, tmp_path):
    from urvm.studies.campaign.runner import run_campaign

    lc, _ = cluster
    camp = campaign_from_dict(small(controllers=["smc"], samples=1, vary={}, overrides=["duration=1"],
                                    grid={"gains.smc.K_D": [10.0, -1.0]}))
    df = run_campaign(camp, tmp_path, scheduler=lc.scheduler_address)
    assert list(df["status"]) == ["ok", "failed"]
    assert "ControllerError" in df["error"].iloc[1] and "K_D" in df["error"].iloc[1]
    assert math.isnan(df["position_error.area_m_s"].iloc[1])
    report = (tmp_path / "report.md").read_text()
    assert "## Failed runs" in report and "--set gains.smc.K_D=-1.0" in report
    # A failure is a result: the rerun does not compute it again (unless asked to).
    again = run_campaign(camp, tmp_path, scheduler=lc.scheduler_address, report=False)
    assert again.attrs["new_runs"] == 0
    retried = run_campaign(camp, tmp_path, scheduler=lc.scheduler_address, report=False, rerun_failed=True)
    assert retried.attrs["new_runs"] == 1


@pytest.mark.dask
def test_a_run_past_its_time_budget_fails_and_the_others_finish(cluster, tmp_path):
    # Two runs of the same 1 s case: with no budget it is done in well under a second of wall
    # clock; a 60 s run under a 1e-3 s budget cannot be, so it is recorded as failed with how far
    # it got, and the short one still completes.
    from urvm.studies.campaign.runner import run_campaign

    lc, _ = cluster
    camp = campaign_from_dict(small(controllers=["none"], samples=1, vary={}, overrides=[], run_timeout_s=1e-3,
                                    grid={"duration": [60.0, 1e-3]}))
    assert camp.run_timeout_s == 1e-3
    df = run_campaign(camp, tmp_path, scheduler=lc.scheduler_address, report=False)
    assert list(df["status"]) == ["failed", "ok"], df["error"].tolist()
    assert "time budget of 0.001 s" in df["error"].iloc[0] and "of 60 s simulated" in df["error"].iloc[0]


def test_run_timeout_is_checked_and_settable():
    assert load_campaign("tiny", ["run_timeout_s=30"]).run_timeout_s == 30.0
    assert load_campaign("tiny").run_timeout_s is None
    for bad in (-1, 0, "soon"):
        with pytest.raises(ScenarioError, match="run_timeout_s"):
            campaign_from_dict(small(run_timeout_s=bad))


@pytest.mark.dask
def test_shipped_robustness_campaign_runs_shortened_through_the_command_line(cluster, tmp_path, capsys):
    from urvm.studies.campaign.runner import read_results
    from urvm.cli import main

    lc, _ = cluster
    code = main(["campaign", "robustness", "--out", str(tmp_path), "--scheduler", lc.scheduler_address,
                 "--set", "duration=0.5", "--set", "samples=1", "--quiet"])
    assert code == 0, capsys.readouterr().err
    df = read_results(tmp_path)
    assert len(df) == 4 and list(df["status"]) == ["ok"] * 4, df["error"].tolist()
    assert list(df["controller"]) == ["none", "smc", "hinf", "smc+hinf"]
    assert (tmp_path / "report.md").is_file()

def test_docstring_examples_run():
    import doctest

    from urvm.studies.campaign import report, runner, spec

    for module in (spec, runner, report):
        failures, _ = doctest.testmod(module, verbose=False)
        assert failures == 0, module.__name__
