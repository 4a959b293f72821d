"""A fast, visible first run (issue 17, item 4): what ``reproduce`` compiles, the line that moves
while it compiles, and a progress display that stays sane in a log file.

No test here asserts a time: the compile is faked where its duration matters, and the ticker
is checked by what it said, not by when.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from urvm.studies import progress as progress_mod
from urvm.studies.progress import ProgressBar, StagedProgress, ticking

ROOT = Path(__file__).resolve().parents[1]

# The dispatchers of the three kernel modules that hold a compiled version after the code
# below, in a fresh interpreter (numba's cache loaded or compiled; either counts).
_PROBE = r"""
import json, sys, warnings
from numba.core.registry import CPUDispatcher
import urvm.studies.reproduce as R
from urvm.sim.scenario import load_scenario

names = sys.argv[1].split(",")
sc = load_scenario("paper").with_changes(duration=0.1)
R._prewarm([sc], names, None)
if sys.argv[2] == "run":
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for n in names:
            if "hinf" not in n:  # the syntheses compile nothing: skipped for time
                R._run_one(sc, n, sys.argv[3], None, False)
out = {}
for mod in ("urvm.dynamics._aba_kernel", "urvm.control._smc_kernel", "urvm.sim._loop_kernel"):
    m = sys.modules.get(mod)
    for k, v in vars(m).items() if m else ():
        # the entry points only: a kernel's private helpers hold versions after a compile, not after a cache load
        if isinstance(v, CPUDispatcher) and v.__module__ == mod and v.signatures and not k.startswith("_"):
            out[k] = len(v.signatures)
print(json.dumps(out))
"""


def _compiled_after(tmp_path, names, run: bool) -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-c", _PROBE, ",".join(names), "run" if run else "warm", str(tmp_path)],
                          capture_output=True, text=True, env=env, cwd=ROOT, timeout=900)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_reproduce_compiles_only_the_kernels_its_runs_call(tmp_path):
    """The paper's runs (none, smc, and the H-infinity ones, whose controllers call no kernel)
    need the plant's three kernels and the sliding-mode step, nothing else: not the predictor
    (7 s of CPU cold, only a feedforward calls it), the batch predictor or the compiled loop.
    After the warm-up *and* the runs each of the four holds one compiled version: the warm-up
    called them with the very types the runs pass (a second version would be a second compile)."""
    expected = {"mass_and_bias": 1, "plant_accelerations": 1, "body_forces": 1, "smc_step": 1}
    assert _compiled_after(tmp_path, ["none", "smc", "hinf", "smc+hinf"], run=False) == expected
    assert _compiled_after(tmp_path, ["none", "smc"], run=True) == expected


def test_a_feedforward_run_also_warms_the_predictor(tmp_path):
    """``+ff`` runs call the coupling predictor (urvm.control.feedforward): its kernel joins the
    warm-up, once, and the run compiles nothing more."""
    got = _compiled_after(tmp_path, ["none", "smc+ff"], run=True)
    assert got == {"mass_and_bias": 1, "plant_accelerations": 1, "body_forces": 1, "predict": 1, "smc_step": 1}


def test_a_line_moves_while_the_kernels_compile(monkeypatch):
    """A fake slow compile (the plant's warm-up blocks until the ticker has spoken three
    times) with the cache reported empty: the progress hears "compiling the dynamics kernels"
    with its elapsed seconds, from the ticker thread, while the compile runs; the kernels' own
    stderr line is replaced by it; nothing is said after the warm-up returned."""
    from urvm.dynamics import articulated
    from urvm.dynamics.plant import System
    from urvm.sim.scenario import load_scenario
    from urvm.studies import reproduce as R

    heard, compiling = [], threading.Event()
    released = threading.Event()

    def say(note):
        heard.append((note, threading.current_thread().name))
        if sum("compiling the dynamics kernels" in n for n, _ in heard) >= 3:
            compiling.set()

    def slow_warm_up(self):
        articulated._notice("urvm: compiling the dynamics kernels (...)")  # what _compile says on an empty cache
        assert compiling.wait(60), f"the ticker said only {heard}"
        released.set()
        return self

    printed = []
    monkeypatch.setattr(articulated, "kernels_cached", lambda groups=("plant",): False)
    monkeypatch.setattr(articulated, "_print_notice", printed.append)
    monkeypatch.setattr(articulated, "_notice", articulated._print_notice)
    monkeypatch.setattr(System, "warm_up", slow_warm_up)
    R._prewarm([load_scenario("paper")], ["none"], None, say)
    assert released.is_set() and printed == []  # the ticker's line, not the bare one
    during = [(n, t) for n, t in heard if "compiling the dynamics kernels" in n]
    assert len(during) >= 3 and all(t == "urvm-progress-ticker" for _, t in during[1:])
    assert during[0][0].endswith("(0 s)") and all(n.rstrip(")").split("(")[-1].endswith(" s") for n, _ in during)
    n_after = len(heard)
    threading.Event().wait(0.6)  # longer than the ticker's period: a live ticker would speak again
    assert len(heard) == n_after


def test_ticking_says_the_note_it_is_given_and_stops():
    seen = []
    with ticking(seen.append, "loading", every=0.01) as t:
        while len(seen) < 2:
            threading.Event().wait(0.01)
        t.note = "compiling"
        while not any(s.startswith("compiling") for s in seen):
            threading.Event().wait(0.01)
    n = len(seen)
    threading.Event().wait(0.05)
    assert len(seen) == n and seen[0] == "loading (0 s)" and seen[-1].startswith("compiling (")
    with ticking(None, "nothing") as t:  # no listener: no thread, nothing said
        assert t.note == "nothing"


class _Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def _bar(monkeypatch, tty: bool):
    clock = _Clock()
    monkeypatch.setattr(progress_mod.time, "perf_counter", clock)

    class Stream(io.StringIO):
        def isatty(self):
            return tty

    stream = Stream()
    return ProgressBar("reproduce", stream=stream), stream, clock


def test_progress_off_a_terminal_is_lines_without_carriage_returns(monkeypatch):
    """In a log file: one line per 10 % (or per stage, or per 5 s), never a ``\\r``, and the
    100 % line once."""
    bar, stream, clock = _bar(monkeypatch, tty=False)
    for i in range(1001):
        clock.t += 0.01
        bar(i / 10, 100.0, "run smc")
    bar(100.0, 100.0, "report")
    text = stream.getvalue()
    lines = text.splitlines()
    assert "\r" not in text and text.endswith("\n")
    assert 10 <= len(lines) <= 12 and sum("100.0%" in line for line in lines) == 1
    clock.t += 1.0
    bar(50.0, 200.0, "compiling the kernels (1 s)")
    assert len(stream.getvalue().splitlines()) == len(lines) + 1  # a new stage: a line at once
    for note in ("", " ", None):  # a run without a note (urvm simulate's bar)
        clock.t += 6.0
        bar(60.0, 200.0, note)
    assert len(stream.getvalue().splitlines()) == len(lines) + 4


def test_progress_on_a_terminal_redraws_one_line_and_moves_while_nothing_counts(monkeypatch):
    """On a terminal: ``\\r`` redraws, one newline at the end; a stage with nothing to count
    (the fraction stays at 0) is still redrawn when its note changes, e.g. its elapsed seconds."""
    bar, stream, clock = _bar(monkeypatch, tty=True)
    for k in range(4):
        clock.t += 0.5
        bar(0.0, 10.0, f"compiling the dynamics kernels ({k} s)")
    assert stream.getvalue().count("\r") == 4 and "\n" not in stream.getvalue()
    assert "compiling the dynamics kernels (3 s)" in stream.getvalue() and "nan" not in stream.getvalue()
    clock.t += 0.5
    bar(10.0, 10.0, "report")
    assert stream.getvalue().endswith("\n") and stream.getvalue().count("\n") == 1
    bar.close()  # already ended: nothing more
    assert stream.getvalue().count("\n") == 1


def test_an_open_line_is_ended_before_anything_else_is_printed(monkeypatch):
    bar, stream, clock = _bar(monkeypatch, tty=True)
    bar(1.0, 10.0, "run smc")
    bar.close()
    assert stream.getvalue().endswith("\n") and stream.getvalue().count("\n") == 1


def test_staged_progress_says_a_note_at_the_progress_so_far():
    events = []
    p = StagedProgress(lambda d, t, n: events.append((d, t, n)), ["a"], 10.0, ["report"])
    p.say("compiling (3 s)")
    p.finished("a")
    p.say("figure fig4")
    assert events[0] == (0.0, 10.5, "compiling (3 s)") and events[-1] == (10.0, 10.5, "figure fig4")


def test_the_command_line_imports_no_simulator_before_its_first_line():
    """``import urvm.cli`` (what the ``urvm`` script runs before ``main``) loads neither
    Pinocchio nor the URDF parser: ``urvm reproduce`` prints its first line before them."""
    code = "import sys, urvm.cli; print(sorted(m for m in ('pinocchio', 'yourdfpy', 'numba', 'urvm.sim.run') if m in sys.modules))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)}, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
    import urvm

    assert urvm.load_system is urvm.system.load_system and "System" in dir(urvm)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        urvm.nothing  # noqa: B018


def test_figure_needs_name_the_runs_each_figure_draws():
    """The figures' runs as :func:`urvm.viz.figures.write_figures` documents them."""
    from urvm.studies.reproduce import figure_needs

    assert figure_needs(["none", "smc", "hinf", "smc+hinf"]) == {
        "fig4": ["smc"], "fig5": ["smc"], "fig6": ["none", "smc"], "fig7": ["hinf"], "fig9": ["smc+hinf"],
        "fig10": ["smc", "hinf", "smc+hinf"]}
    # without smc, Fig. 4 and 5 take the first controlled run that exists: every one is needed
    assert figure_needs(["none", "hinf+ff", "hinf"])["fig4"] == ["hinf+ff", "hinf"]
    assert figure_needs(["none"]) == {}


def test_a_cold_cache_with_a_spare_core_compiles_in_two_processes(monkeypatch, tmp_path):
    """With ``parallel`` and the cache reported empty, a forked process runs the other half of
    the compile (here a stand-in that leaves a file) while this one warms the forward dynamics,
    and is joined before the plant's full warm-up loads what it cached; the line says so."""
    from urvm.dynamics import articulated
    from urvm.dynamics.plant import System
    from urvm.sim.scenario import load_scenario
    from urvm.studies import reproduce as R

    marker = tmp_path / "compiled-beside"
    calls = []
    monkeypatch.setattr(articulated, "kernels_cached", lambda groups=("plant",): False)
    monkeypatch.setattr(R, "_compile_job", lambda sc, smc_name: marker.write_text(f"{sc.name} {smc_name}"))
    heard, said = [], threading.Event()

    def say(note):
        heard.append(note)
        if "in two processes" in note:
            said.set()

    def predictor_warm_up(self, batch=False, *, predict=False, kernels=None):
        calls.append(("predictor", kernels))
        assert said.wait(60), f"the ticker said only {heard}"  # the compile lasts until the line said it

    monkeypatch.setattr(articulated.CouplingPredictor, "warm_up", predictor_warm_up)
    monkeypatch.setattr(System, "warm_up", lambda self: calls.append(("plant", marker.is_file())) or self)
    monkeypatch.setattr(R, "_warm_smc", lambda sc, name, ticker: calls.append(("smc", name)))
    R._prewarm([load_scenario("paper")], ["none", "smc"], None, say, parallel=True)
    assert marker.read_text() == "paper smc"
    assert calls == [("predictor", ("mass_and_bias", "plant_accelerations")), ("plant", True), ("smc", "smc")]
    assert any("in two processes" in n for n in heard)


def test_warm_up_calls_exactly_the_kernels_it_is_given():
    import urvm
    from urvm.dynamics.articulated import KERNEL_GROUPS

    predictor = urvm.load_system("paper").predictor()
    predictor.warm_up(kernels=KERNEL_GROUPS["plant"])
    with pytest.raises(ValueError, match="no kernel 'aba'"):
        predictor.warm_up(kernels=("aba",))


def test_runs_that_draw_no_figure_still_end_the_progress_once(tmp_path):
    """Only the uncontrolled run: no figure has its runs (figure_needs is empty), and the one
    progress still reaches its total exactly once, at the end (the figures' stage counted done)."""
    from urvm.studies.reproduce import reproduce

    events = []
    summary = reproduce(tmp_path, duration=0.2, workers=1, reading=None, replay=None,
                        overrides=["controllers=[none]", "reference_controller=none"],
                        progress=lambda d, t, n: events.append((d, t, n)))
    assert summary["figures"] == {}
    assert [e for e in events if e[0] == e[1]] == [events[-1]] and events[-1][2] == "report"
