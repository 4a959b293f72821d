"""The H-infinity design store (urvm.control.hinf.design_store): a second process loads the
design the first synthesized, bit for bit, and says so; any change of what a design depends
on is another key; a broken store costs a synthesis, never a number."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from urvm.control.hinf import design_store

ROOT = Path(__file__).resolve().parents[1]

# one synthesis of the paper's H-infinity controller in a fresh process, with the store on
_PROBE = r"""
import json, warnings
import numpy as np
import urvm
from urvm.control.hinf import design_store
from urvm.sim.run import build_controller
from urvm.sim.scenario import load_scenario
sc = load_scenario("paper")
with warnings.catch_warnings(), design_store.enabled():
    warnings.simplefilter("ignore")
    ctrl = build_controller(sc, "hinf", urvm.load_system("paper"))
K = ctrl.design_info.K
print(json.dumps({"report": ctrl.design_report(), "K": [np.asarray(M).tolist() for M in (K.A, K.B, K.C, K.D)]}))
"""


def _design_in_a_fresh_process(store: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "URVM_CACHE_DIR": str(store), "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, env=env, cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_a_second_process_loads_the_same_design_and_says_so(tmp_path):
    first = _design_in_a_fresh_process(tmp_path)
    assert len(list((tmp_path / "hinf-designs").glob("*.pkl"))) == 1
    second = _design_in_a_fresh_process(tmp_path)
    assert "design_store" not in first["report"]
    assert second["report"].pop("design_store") == "loaded"
    assert second == first  # every matrix of the controller and every number of its report


def test_the_key_changes_with_the_plant_and_the_options():
    G = (((0.0,),), ((1.0,),), ((1.0,),), ((0.0,),))
    G2 = (((-1e-12,),), ((1.0,),), ((1.0,),), ((0.0,),))
    k = design_store.key(G, (("solver", "CLARABEL"),))
    assert k == design_store.key(G, (("solver", "CLARABEL"),))
    assert k != design_store.key(G2, (("solver", "CLARABEL"),))
    assert k != design_store.key(G, (("solver", "SCS"),))


def test_off_means_no_store(monkeypatch):
    monkeypatch.setenv("URVM_CACHE_DIR", "off")
    assert design_store.store_dir() is None
    with design_store.enabled():
        assert not design_store.is_enabled()


def test_the_store_is_off_outside_a_study(monkeypatch, tmp_path):
    monkeypatch.setenv("URVM_CACHE_DIR", str(tmp_path))
    assert not design_store.is_enabled()
    with design_store.enabled():
        assert design_store.is_enabled()
    assert not design_store.is_enabled()


@pytest.mark.parametrize("content", [b"", b"not a pickle", None])
def test_a_broken_or_foreign_entry_is_ignored(monkeypatch, tmp_path, content):
    import pickle

    monkeypatch.setenv("URVM_CACHE_DIR", str(tmp_path))
    folder = tmp_path / "hinf-designs"
    folder.mkdir()
    k = "0" * 64
    # an entry whose stored key is another's (a renamed file) counts as absent too
    (folder / f"{k}.pkl").write_bytes(pickle.dumps(("1" * 64, object())) if content is None else content)
    assert design_store.load(k) is None


def test_an_unwritable_store_is_left_alone(monkeypatch, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("a file where the store's folder would be")
    monkeypatch.setenv("URVM_CACHE_DIR", str(blocker))
    design_store.save("0" * 64, {"any": np.zeros(2)})  # no exception
    assert blocker.read_text().startswith("a file")
