"""``reproduce(engine=...)`` / ``urvm reproduce --engine``: the same study on the compiled loop.

The compiled engine is held equal to the Python loop to 1e-9 of each array's scale over full
runs (tests/test_compiled_loop.py); here the study's own numbers: every metric of every run
agrees to 1e-9 relative (the same bound; observed about 1e-14 on stable runs), and each run
says which loop ran it.
"""

from __future__ import annotations

import math

import pytest

from urvm.errors import ScenarioError
from tests.conftest import leaf_numbers
from urvm.studies.reproduce import reproduce

SHORT = ["controllers=[none, smc, hinf]", "reference_controller=smc"]




@pytest.fixture(scope="module")
def both(tmp_path_factory):
    out = {}
    for engine in ("python", "compiled"):
        d = tmp_path_factory.mktemp(engine)
        out[engine] = reproduce(d, duration=3.0, replay=None, overrides=SHORT, workers=1, engine=engine)
    return out


def test_each_run_says_which_loop_ran_it(both):
    for engine, summary in both.items():
        assert {n: r["engine"] for n, r in summary["runs"].items()} == {n: engine for n in ("none", "smc", "hinf")}


def test_the_metrics_agree_to_1e9(both):
    a = dict(leaf_numbers({n: r["metrics"] for n, r in both["python"]["runs"].items()}))
    b = dict(leaf_numbers({n: r["metrics"] for n, r in both["compiled"]["runs"].items()}))
    assert a.keys() == b.keys() and len(a) > 50
    for key, x in a.items():
        y = b[key]
        if math.isnan(x):
            assert math.isnan(y), key
        else:
            assert abs(x - y) <= 1e-9 * max(abs(x), 1e-6), (key, x, y)


def test_an_unknown_engine_is_refused_by_name(tmp_path):
    with pytest.raises(ScenarioError, match="engine: 'fast' is not one of 'python', 'compiled'"):
        reproduce(tmp_path, duration=1.0, engine="fast")
