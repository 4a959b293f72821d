"""The one progress protocol of urvm: ``progress(done, total, note)``.

Every caller that reports progress calls ``progress(done, total, note)``: ``done`` and
``total`` in one unit (simulated seconds for a run, runs for a campaign, trials for a
validation), ``note`` a short text saying what is going on. The protocol itself is
:data:`urvm.sim.run.Progress` (the lowest floor that reports progress); this module holds what
the studies and the command line build on it:

* :class:`ProgressBar` -- a one-line display on stderr (the command line's);
* :class:`StagedProgress` -- one progress over several runs and the stages after them (the
  reproduction's), which reaches ``done == total`` exactly once, at the end;
* :func:`prefixed` -- the same progress with a prefix on every note.
"""

from __future__ import annotations

import sys
import threading
import time
from contextlib import contextmanager

__all__ = ["Progress", "ProgressBar", "StagedProgress", "prefixed", "ticking"]


def __getattr__(name):
    # the protocol's type lives in urvm.sim.run; imported on demand, so that the command line
    # can show its first line before the simulator's libraries are loaded
    if name == "Progress":
        from urvm.sim.run import Progress

        return Progress
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _first_word(note) -> str:
    return (str(note or "").split() or [""])[0]


class ProgressBar:
    """A one-line progress display on stderr: fraction, time elapsed and time left.

    Called as ``bar(done, total, note)``. A call with ``total <= 0`` prints ``note`` on a line
    of its own (a message with nothing to count, e.g. "nothing to run").

    On a terminal the line is redrawn in place (``\\r``), at most four times a second: when
    the fraction moved by 1 %, when the note changed, or once a second (the elapsed time of a
    long stage such as compiling). On a stream that is not a terminal (a log file, a pipe),
    each display is a line of its own, at most one per 10 % of the work, per change of stage
    (the note's first word) or per 5 s, and no carriage returns.
    """

    def __init__(self, label: str, stream=None, enabled: bool = True):
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = enabled
        try:
            self.tty = bool(self.stream.isatty())
        except (AttributeError, ValueError):
            self.tty = False
        self.t0 = time.perf_counter()
        self._last = -1.0
        self._last_wall = -1.0
        self._last_note = None
        self._finished = False

    def _due(self, frac: float, elapsed: float, note: str) -> bool:
        if frac >= 1.0:
            return not self._finished
        since = elapsed - self._last_wall
        if self._last_wall < 0:
            return True
        if self.tty:
            return since >= 1.0 or (since >= 0.25 and (frac - self._last >= 0.01 or note != self._last_note))
        stage_changed = _first_word(note) != _first_word(self._last_note)
        return since >= 5.0 or int(10 * frac) > int(10 * max(self._last, 0.0)) or stage_changed

    def __call__(self, done: float, total: float, note: str = "") -> None:
        if not self.enabled:
            return
        if total <= 0:
            if note:
                print(note, file=self.stream)
            return
        frac = min(max(done / total, 0.0), 1.0)
        elapsed = time.perf_counter() - self.t0
        if not self._due(frac, elapsed, note):
            return
        self._last, self._last_wall, self._last_note = frac, elapsed, note
        self._finished = frac >= 1.0
        left = f"{elapsed * (1 - frac) / frac:5.1f} s left" if frac > 0 else "  ... s left"
        bar = "#" * int(30 * frac)
        msg = f"{self.label} [{bar:<30}] {100 * frac:5.1f}%  {elapsed:6.1f} s elapsed, {left} {note}"[:160]
        if self.tty:
            self.stream.write(f"\r{msg:<160}" if frac < 1.0 else f"\r{msg:<160}\n")
        else:
            self.stream.write(msg + "\n")
        self.stream.flush()

    def close(self) -> None:
        """End a line left open on a terminal (before an error message, say); else nothing."""
        if self.enabled and self.tty and self._last_wall >= 0 and not self._finished:
            self.stream.write("\n")
            self.stream.flush()
            self._finished = True


class StagedProgress:
    """One progress for a study: its runs' own progress, then the stages after them.

    Calls ``progress(done, total, note)``. Each run counts for ``run_total`` (in the runs'
    unit, e.g. the simulated seconds of one run); the stages (figures, replays, report) weigh
    5 % of all runs together, and ``done == total`` exactly once, at the end.

    Parameters
    ----------
    progress : callable ``(done, total, note)`` or None
        Where to report (None: nothing is reported).
    names : sequence of str
        The runs.
    run_total : float
        What one run counts for when complete.
    stages : sequence of str
        The stages after the runs.
    """

    def __init__(self, progress: Progress | None, names, run_total: float, stages):
        self.progress = progress
        self.per_run = {n: 0.0 for n in names}
        self.run_total = float(run_total)
        all_runs = len(self.per_run) * self.run_total
        self.unit = 0.05 * all_runs / max(len(stages), 1)
        self.total = all_runs + self.unit * len(stages)
        self.stages_done = 0

    def run(self, done: float, total: float, note: str) -> None:
        """A report from run ``note`` (``done`` of its ``total``); never goes backwards."""
        if self.progress is not None:
            # a worker's last reports can arrive after its run is known finished
            self.per_run[note] = max(self.per_run[note], done)
            self._emit(f"run {note}")

    def finished(self, name: str) -> None:
        """Run ``name`` is complete (its result is in), whatever its reports said so far."""
        self.run(self.run_total, self.run_total, name)

    def stage(self, name: str, finished: bool) -> None:
        """Stage ``name`` starts (``finished=False``) or is done."""
        if self.progress is not None:
            self.stages_done += bool(finished)
            self._emit(name)

    def say(self, note: str) -> None:
        """Report ``note`` at the progress so far (a stage that has nothing to count yet,
        e.g. compiling)."""
        if self.progress is not None:
            self._emit(note)

    def _emit(self, note: str) -> None:
        done = sum(self.per_run.values()) + self.stages_done * self.unit
        self.progress(min(done, self.total), self.total, note)


def prefixed(progress: Progress | None, prefix: str) -> Progress | None:
    """``progress`` with ``prefix`` before every note (None stays None).

    >>> seen = []
    >>> prefixed(lambda d, t, n: seen.append((d, t, n)), "added_mass_off: ")(1, 4, "traj001-0")
    >>> seen
    [(1, 4, 'added_mass_off: traj001-0')]
    """
    if progress is None:
        return None
    return lambda done, total, note="": progress(done, total, f"{prefix}{note}")


class _Ticker:
    """What :func:`ticking` yields: set ``note`` to change what the line says."""

    def __init__(self, note: str):
        self.note = note


@contextmanager
def ticking(say, note: str, every: float = 0.5):
    """Within the block, ``say(f"{note} ({elapsed} s)")`` at once and then every ``every`` s,
    from a thread: a stage that reports nothing itself (numba compiling a kernel) still shows
    a line that moves. Yields an object whose ``note`` can be changed within the block (the
    elapsed time then restarts). ``say`` None: nothing is said.

    The thread gets the interpreter's lock while numba compiles (its type inference is Python
    code, LLVM runs through ctypes, which releases the lock), so the line moves throughout.

    >>> seen = []
    >>> with ticking(seen.append, "compiling", every=10.0) as t:
    ...     t.note = "loading"
    >>> seen
    ['compiling (0 s)']
    """
    ticker = _Ticker(note)
    if say is None:
        yield ticker
        return
    stop = threading.Event()
    start = {"note": note, "t0": time.perf_counter()}

    def tick():
        if ticker.note != start["note"]:
            start.update(note=ticker.note, t0=time.perf_counter())
        say(f"{ticker.note} ({time.perf_counter() - start['t0']:.0f} s)")

    tick()

    def loop():
        while not stop.wait(every):
            tick()

    thread = threading.Thread(target=loop, name="urvm-progress-ticker", daemon=True)
    thread.start()
    try:
        yield ticker
    finally:
        stop.set()
        thread.join()
