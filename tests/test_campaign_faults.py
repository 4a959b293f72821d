"""Campaign faults and the local cluster's security model (issue 14; docs/reliability.md).

* every controller of the registry crosses a process boundary (a pickle round trip, then a
  campaign on worker processes) and gives the numbers it gives in this process;
* a campaign with failed runs says so on its last line and exits 1;
* a part file that is not a valid record of its run is computed again, with a line naming it;
* a lock keeps a second campaign out of a folder in use;
* the local cluster listens on 127.0.0.1 only, over TLS (a client without its temporary
  credentials is refused), serves no HTTP, and ends with urvm, also under SIGKILL;
* an unreachable ``--scheduler`` is one named error line.

The campaigns are 1 s paper runs on two workers. The ones not about the local cluster use a
plain ``LocalCluster`` given by address (a user's scheduler), started once for the module.
"""

from __future__ import annotations

import json
import math
import os
import pickle
import signal
import socket
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

from procnet import alive, descendants, listening, need_proc, wait_until

pytest.importorskip("distributed")
pytest.importorskip("pandas")
pytest.importorskip("pyarrow")

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
BASES = ("none", "smc", "hinf", "smc+hinf")
#: Every controller a run can name: each registry controller, alone and with the coupling feedforward.
CONTROLLERS = [base + ff for ff in ("", "+ff") for base in BASES]


def write_campaign(path: Path, **fields) -> Path:
    data = {"name": "faults", "scenario": "paper", "overrides": ["duration=1"], "controllers": ["smc"], "samples": 1,
            "seed": 3}
    data.update(fields)
    path.write_text(yaml.safe_dump(data))
    return path


# ------------------------------------------------------------------------------ controllers
def measurements(system, n=12):
    """Deterministic states near the neutral pose: moved and turned a little more each step."""
    from urvm.sim.simulator import measure

    q0 = system.neutral()
    out = []
    for k in range(n):
        q = q0.copy()
        q[:3] += 0.05 * k * np.array([1.0, -0.5, 0.3])
        half = 0.02 * k
        q[3:7] = [np.sin(half) * 0.6, np.sin(half) * 0.8, 0.0, np.cos(half)]  # unit quaternion x y z w
        v = np.full(system.model.nv, 0.01 * k)
        out.append(measure(0.02 * k, q, v, np.zeros(system.n_joints)))
    return out


@pytest.fixture(scope="module")
def paper():
    import urvm
    from urvm.sim.run import controller_model
    from urvm.sim.scenario import load_scenario

    scenario = load_scenario("paper")
    plant = urvm.load_system(scenario.system)
    return scenario, plant, controller_model(scenario, plant)


@pytest.mark.parametrize("name", CONTROLLERS)
def test_every_controller_survives_a_pickle_round_trip(name, paper):
    # The reference is the controller itself: a copy must step exactly as the original (pickle
    # keeps every float bit for bit, and a controller's output is a function of its state).
    from urvm.control.registry import make_controller
    from urvm.sim.scenario import parse_controller_name

    scenario, plant, model = paper
    base, ff = parse_controller_name(name)
    original = make_controller(base, model, dt=scenario.control_dt, feedforward=ff)
    copy = pickle.loads(pickle.dumps(original))
    assert type(copy) is type(original) and copy.name == original.name
    original.reset()
    copy.reset()
    for m in measurements(plant):
        assert np.array_equal(copy.step(m), original.step(m)), m.t


@pytest.fixture(scope="module")
def every_controller(cluster, tmp_path_factory):
    from urvm.studies.campaign.runner import run_campaign

    lc, _ = cluster
    out = tmp_path_factory.mktemp("every_controller")
    file = write_campaign(out / "c.yaml", controllers=CONTROLLERS)
    df = run_campaign(file, out / "out", scheduler=lc.scheduler_address, report=False)
    return file, df


@pytest.mark.parametrize("name", CONTROLLERS)
def test_every_controller_runs_in_a_campaign(name, every_controller):
    _, df = every_controller
    row = df[df["controller"] == name].iloc[0]
    assert row["status"] == "ok", row["error"]
    assert math.isfinite(row["position_error.area_m_s"])


@pytest.mark.parametrize("name", ["smc+ff", "smc+hinf+ff"])
def test_a_feedforward_run_on_a_worker_matches_a_bare_run(name, every_controller):
    # Independent computation: the same run in this process, with no cluster and no pickling.
    from urvm.sim.run import run_scenario
    from urvm.studies.campaign.runner import flatten_metrics
    from urvm.studies.campaign.spec import expand_runs, load_campaign

    file, df = every_controller
    run = next(r for r in expand_runs(load_campaign(file)) if r.controller == name)
    _, metrics = run_scenario(run.scenario, run.controller, engine="compiled")  # the campaign's default engine
    row = df.iloc[run.index]
    for key in ("position_error.area_m_s", "orientation_error.area_rad_s", "command.force.rms_N"):
        assert row[key] == flatten_metrics(metrics)[key], key


# ------------------------------------------------------------------------------ failed runs
def test_a_campaign_with_failed_runs_says_so_last_and_exits_1(cluster, tmp_path, capsys):
    from urvm.cli import EXIT_RUNS_FAILED, main

    lc, _ = cluster
    file = write_campaign(tmp_path / "c.yaml", grid={"gains.smc.K_D": [10.0, -1.0]})  # K_D < 0 is refused: a failed run
    code = main(["campaign", str(file), "--out", str(tmp_path / "out"), "--scheduler", lc.scheduler_address, "--quiet"])
    out = capsys.readouterr().out.strip().splitlines()
    assert code == EXIT_RUNS_FAILED == 1
    assert "completed with 1 failed run of 2" in out[-1]
    # All ok: exit 0, and the last line is the summary.
    file = write_campaign(tmp_path / "ok.yaml", controllers=["none"])
    assert main(["campaign", str(file), "--out", str(tmp_path / "ok"), "--scheduler", lc.scheduler_address,
                 "--quiet"]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1].startswith("1 runs (1 ok)")


# ------------------------------------------------------------------------------ part files
def test_bad_part_files_are_recomputed_never_trusted(cluster, tmp_path):
    from urvm.studies.campaign.runner import run_campaign

    lc, _ = cluster
    file = write_campaign(tmp_path / "c.yaml", controllers=["none"], grid={"duration": [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]})
    out = tmp_path / "out"
    first = run_campaign(file, out, scheduler=lc.scheduler_address, report=False)
    assert list(first["status"]) == ["ok"] * 6
    ids = list(first["run_id"])
    parts = [out / "parts" / f"{i}.json" for i in ids]
    good = json.loads(parts[4].read_text())
    no_metrics = {k: v for k, v in json.loads(parts[1].read_text()).items() if k != "metrics"}
    bad = {
        ids[0]: ("{}", "field 'schema'"),
        ids[1]: (json.dumps(no_metrics), "without its 'metrics'"),
        ids[2]: ("[]", "expected a JSON object, got list"),
        ids[3]: (parts[3].read_text()[:40], "not valid JSON"),
        ids[4]: (json.dumps({**good, "run_id": ids[5]}), f"field 'run_id' is '{ids[5]}'"),
        ids[5]: ('{"status": "ok"}', "field 'schema'"),
    }
    for run_id, (text, _) in bad.items():
        (out / "parts" / f"{run_id}.json").write_text(text)
    lines = []
    again = run_campaign(file, out, scheduler=lc.scheduler_address, report=False, notice=lines.append)
    assert again.attrs["new_runs"] == 6 and again.attrs["skipped"] == 0
    assert sorted(again.attrs["redone"]) == sorted(ids)
    assert len(lines) == 6
    for run_id, (_, why) in bad.items():
        line = next(x for x in lines if f"{run_id}.json" in x)
        assert why in line and "computed again" in line, line
    cols = ["run_id", "status", "position_error.area_m_s", "orientation_error.area_rad_s"]
    assert again[cols].equals(first[cols])  # recomputed: the numbers of the first campaign
    # Now valid again: trusted, nothing recomputed, nothing said.
    lines.clear()
    third = run_campaign(file, out, scheduler=lc.scheduler_address, report=False, notice=lines.append)
    assert third.attrs["new_runs"] == 0 and not lines


# ------------------------------------------------------------------------------ scheduler
def test_an_unreachable_scheduler_is_one_named_error(tmp_path):
    with socket.socket() as s:  # a port nothing listens on: bound, then released
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    file = write_campaign(tmp_path / "c.yaml")
    done = subprocess.run([sys.executable, "-m", "urvm.cli", "campaign", str(file), "--out", str(tmp_path / "out"),
                           "--scheduler", address, "--quiet"], cwd=ROOT, env=ENV, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr  # before any kernel is compiled
    assert lines[0].startswith(f"urvm: error: cannot reach the Dask scheduler at {address} within 5 s")


# ------------------------------------------------------------------------------ the local cluster
#: Clients without the cluster's credentials: a plain one, and one with TLS credentials of its own.
PROBE = textwrap.dedent("""
    import sys
    from distributed import Client
    from distributed.security import Security

    for port in sys.argv[1:]:
        for address, security in ((f"tcp://127.0.0.1:{port}", None), (f"tls://127.0.0.1:{port}", Security.temporary())):
            try:
                Client(address, security=security, timeout="3s", set_as_default=False).close()
            except Exception as exc:
                print("refused", address, type(exc).__name__, flush=True)
            else:
                print("connected", address, flush=True)
""")


def probe(ports) -> list[str]:
    done = subprocess.run([sys.executable, "-c", PROBE, *map(str, ports)], env=ENV, capture_output=True, text=True,
                          timeout=300)
    return done.stdout.split("\n")[:-1]


@pytest.fixture(scope="module")
def running(tmp_path_factory):
    """A ``urvm campaign`` on a local cluster of 2 workers, in a process of its own, busy for
    minutes (many runs); its pid, its folder and the sockets of its cluster once all are up."""
    need_proc()
    tmp = tmp_path_factory.mktemp("running")
    # The reference engine and 600 s runs: most of a second of CPU per run, so 2000 runs keep two
    # workers busy for far longer than this module takes (the compiled engine would finish 400
    # short runs in seconds, before the tests below had looked at the campaign).
    file = write_campaign(tmp / "long.yaml", controllers=["none"], samples=2000, overrides=["duration=600"],
                          engine="python",
                          vary={"model_error.added_mass": {"distribution": "uniform", "low": 0.0, "high": 0.4}})
    out = tmp / "out"
    proc = subprocess.Popen([sys.executable, "-m", "urvm.cli", "campaign", str(file), "--out", str(out), "--workers",
                             "2", "--quiet"], cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    def cluster_up():  # scheduler and 2 nannies in urvm, a worker in each of 2 child processes
        own, workers = listening([proc.pid]), [listening([p]) for p in descendants(proc.pid)]
        return (own, [w for w in workers if w]) if len(own) >= 3 and sum(map(bool, workers)) >= 2 else None

    up = wait_until(cluster_up, 180.0, period=0.5)
    if up is None:
        proc.kill()
        pytest.fail(f"the campaign's cluster did not come up: {proc.communicate()[1].decode()[-2000:]}")
    yield proc, file, out, up
    if proc.poll() is None:
        proc.kill()
    proc.wait(timeout=30)


def test_the_local_cluster_listens_on_127_0_0_1_only_and_serves_no_http(running):
    proc, _, _, (own, workers) = running
    every = own + [s for w in workers for s in w]
    assert {addr for addr, _ in every} == {"127.0.0.1"}, every
    assert 8787 not in {port for _, port in every}
    # Exactly the Dask comms: the scheduler and two nannies in urvm, one worker per child; no
    # HTTP server of the scheduler or of a worker (Dask's default starts one in each).
    assert len(own) == 3 and [len(w) for w in workers] == [1, 1], (own, workers)


def test_a_client_without_the_credentials_is_refused(running, cluster):
    proc, _, _, (own, workers) = running
    ports = [port for _, port in own] + [w[0][1] for w in workers]
    results = probe(ports)
    assert len(results) == 2 * len(ports) and all(r.startswith("refused") for r in results), results
    # Control: the same probe connects to a plain Dask scheduler (so a refusal above means something).
    lc, _ = cluster
    plain_port = int(lc.scheduler_address.rsplit(":", 1)[1])
    assert probe([plain_port])[0].startswith("connected")


def test_a_second_campaign_on_the_folder_in_use_fails_at_once(running):
    proc, file, out, _ = running
    assert proc.poll() is None, f"the long campaign ended (exit {proc.returncode}) before this test"
    done = subprocess.run([sys.executable, "-m", "urvm.cli", "campaign", str(file), "--out", str(out), "--workers", "1",
                           "--quiet"], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    line = done.stderr.strip().splitlines()[-1]
    assert line.startswith(f"urvm: error: folder {out}: in use by another campaign (process {proc.pid} ")
    assert proc.poll() is None  # the first one goes on


def test_the_cluster_dies_with_urvm_under_sigkill(running):
    from urvm.studies.campaign.results import lock_folder

    proc, _, out, _ = running
    assert proc.poll() is None, f"the long campaign ended (exit {proc.returncode}) before this test"
    children = descendants(proc.pid)
    assert len(children) >= 2
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    left = wait_until(lambda: not any(alive(p) for p in children), 20.0)
    assert left, f"outlived urvm: {[p for p in children if alive(p)]}"
    with lock_folder(out):  # the kernel released the dead campaign's lock
        pass


def test_a_dashboard_only_when_asked_and_on_127_0_0_1(recwarn):
    # Asked for: the scheduler serves Dask's pages over plain HTTP on 127.0.0.1 (8787, or the
    # next free port when another cluster holds it), and nowhere else.
    import urllib.request

    from distributed import Client

    from urvm.studies.dask_local import local_cluster

    need_proc()
    cluster, security = local_cluster(1, dashboard=True)
    try:
        with Client(cluster, security=security, set_as_default=False) as client:
            port = client.scheduler_info()["services"]["dashboard"]
            assert ("127.0.0.1", port) in listening([os.getpid()])
            assert ("0.0.0.0", port) not in listening([os.getpid()])
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=10) as page:
                assert page.read() == b"ok"
    finally:
        cluster.close()
