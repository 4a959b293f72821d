"""Mutation testing of urvm's core: change one line of physics, see whether a test fails.

Run it (not part of CI, nor of ``python -m benchmarks``)::

    python -m benchmarks.mutation --workers 2             # every module of MODULES, PLAN's share of each: under an hour
    python -m benchmarks.mutation --module urvm/sim/metrics.py --sample 0   # one module, every mutant
    python -m benchmarks.mutation --list urvm/control/smc.py              # the mutants, not run

Why a small runner of its own rather than mutmut or cosmic-ray (docs/develop.md, "Mutation
testing"): mutmut 3 rewrites every function into a trampoline, which ``numba.njit`` cannot
compile (the kernels in ``urvm/dynamics/_aba_kernel.py`` and ``urvm/control/_smc_kernel.py``),
and cosmic-ray edits the source file in place and starts a fresh interpreter for every mutant,
which re-imports Pinocchio, SciPy and numba's cache each time (seconds a mutant on a shared
two-core machine) and has no sampling. This runner

* takes the classic operator set (the one mutmut and cosmic-ray share): flip a comparison
  (``<`` <-> ``<=``, ``>`` <-> ``>=``, ``==`` <-> ``!=``, ``is``/``in`` negated), ``+`` <-> ``-``,
  ``*`` <-> ``/`` (also in ``+=``...), ``**`` -> ``*``, ``A @ B`` -> ``B @ A``, drop a unary minus
  or a ``not``, ``and`` <-> ``or``, a number changed (0 -> 1, 1 -> 0, n -> n + 1 for integers, a
  float negated or 0.0 -> 1.0), ``True`` <-> ``False``, ``min`` <-> ``max``, ``return x`` ->
  ``return None`` (not for ``return False``, which every caller reads with ``if not``).
  Strings, docstrings, annotations, decorators and ``raise`` statements (error messages) are
  not mutated;
* works on a COPY of the repository per worker (``urvm/``, ``tests/``, ``models/``...), so the
  working tree never changes on disk; each mutant is written into the copy (``ast.unparse``) and
  the original put back after it;
* forks each mutant's pytest from a parent that has already imported NumPy, SciPy and Pinocchio
  (never urvm, which every child imports afresh from the copy), so a mutant costs its tests;
* runs each module against only the test files that cover it (:data:`MODULES`), with ``-x``;
* handles numba's cache: each worker has its own ``NUMBA_CACHE_DIR``; the kernel files are copied
  with their times, so an unmutated kernel loads from that cache, and a mutant of a kernel file
  runs with ``NUMBA_DISABLE_JIT=1`` (the mutated source itself runs: no cached compiled path can
  mask it). The reference side (``step_reference``, the reference engine) is plain Python and
  is mutated like any module.

A mutant is *killed* when pytest fails (any non-zero exit) or overruns its time limit
(``timeout``, counted as killed, as both tools do); it *survives* when every test passes. A
survivor is either killed by a new test (``tests/test_mutation_kills_*.py``) or listed in
:data:`EQUIVALENTS` with the reason it cannot change any result. Before a module's mutants, an
unmutated run of the same unparsed source checks that the copy passes (``baseline``); its time
sets the limit (4x + 60 s).
"""

from __future__ import annotations

import argparse
import ast
import copy
import json
import os
import random
import shutil
import signal
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# module -> the test files that cover it, in order of importance (issue 18). Kernel files run
# with NUMBA_DISABLE_JIT=1 (see the module docstring).
MODULES: dict[str, tuple[str, ...]] = {
    "urvm/sim/metrics.py": ("tests/test_metrics.py", "tests/test_mutation_kills_metrics.py"),
    "urvm/control/smc.py": ("tests/test_smc.py", "tests/test_smc_literal_bound.py", "tests/test_mutation_kills_smc.py"),
    "urvm/dynamics/plant.py": ("tests/test_plant.py", "tests/test_articulated.py", "tests/test_prescribed.py",
                               "tests/test_plant_kernel.py", "tests/test_mutation_kills_dynamics.py"),
    "urvm/dynamics/hydro_table.py": ("tests/test_articulated.py", "tests/test_plant.py", "tests/test_mutation_kills_dynamics.py"),
    "urvm/control/hinf/mixed_sensitivity.py": ("tests/test_hinf_lmi.py", "tests/test_hinf_disturbance.py",
                                               "tests/test_mutation_kills_hinf_design.py",
                                               "tests/test_mutation_kills_mixed_sensitivity.py"),
    "urvm/control/combined.py": ("tests/test_combined.py", "tests/test_combined_reference.py",
                                 "tests/test_mutation_kills_combined.py"),
    # the compiled engine's dispatch: one equality run (its kernels compile once into the copy's numba cache)
    "urvm/sim/simulator.py": ("tests/test_plant.py", "tests/test_prescribed.py", "tests/test_mutation_kills_simulator.py",
                              "tests/test_compiled_loop.py::test_open_loop_wrench_and_saturated_wrench_actuator"),
    "urvm/control/hinf/controller.py": ("tests/test_combined.py", "tests/test_readings.py", "tests/test_hinf_disturbance.py",
                                        "tests/test_mutation_kills_hinf_design.py", "tests/test_design_store.py"),
    "urvm/hydro/geometry.py": ("tests/test_geometry.py", "tests/test_mutation_kills_geometry.py"),
    "urvm/studies/validation/metrics.py": ("tests/test_validation.py", "tests/test_mutation_kills_validation.py"),
    "urvm/dynamics/articulated.py": ("tests/test_articulated.py", "tests/test_feedforward.py",
                                     "tests/test_mutation_kills_articulated.py"),
    # the rest of the H-infinity synthesis: the LMI and the Riccati routes on the test problems
    **{f"urvm/control/hinf/{name}.py": ("tests/test_hinf_lmi.py", "tests/test_hinf_fast.py",
                                        "tests/test_mutation_kills_hinf_design.py",
                                        "tests/test_mutation_kills_hinf_partition.py",
                                        "tests/test_mutation_kills_hinf_reduction.py",
                                        "tests/test_mutation_kills_reconstruction.py",
                                        "tests/test_mutation_kills_hinf_synthesis.py")
       for name in ("partition", "lmis", "reconstruction", "synthesis", "riccati", "norms")},
    # the kernels: held equal to their reference implementations
    "urvm/control/_smc_kernel.py": ("tests/test_smc.py::test_compiled_step_equals_the_reference_step",
                                    "tests/test_smc_literal_bound.py::test_compiled_literal_step_equals_the_reference_step"),
    # the feedforward mode is held by tests/test_feedforward.py; the batch test and the closed-loop
    # run take minutes with the kernels interpreted (NUMBA_DISABLE_JIT)
    "urvm/dynamics/_aba_kernel.py": ("tests/test_articulated.py", "tests/test_feedforward.py",
                                     "tests/test_mutation_kills_articulated.py", "tests/test_mutation_kills_kernel.py",
                                     "-k", "not batch and not reduces_the_station_keeping"),
}
KERNELS = ("urvm/control/_smc_kernel.py", "urvm/dynamics/_aba_kernel.py")

# The default run (no ``--sample``): how many mutants of each module, so that every module of
# MODULES is run in about an hour on two cores (``--workers 2``). Each figure is the module's
# mutants times its cost per mutant as measured on this project's runs (docs/develop.md): the
# cheap modules run whole, the costly ones (the H-infinity runtime and synthesis, 13-15 s a
# mutant; the interpreted kernels, 1555 mutants of the ABA) as seeded samples. 0: every mutant.
PLAN: dict[str, int] = {
    "urvm/sim/metrics.py": 0,                     # 2 s a mutant, all of them
    "urvm/studies/validation/metrics.py": 0,      # 4 s a mutant, all of them
    "urvm/control/combined.py": 0,                # 5 s a mutant, all of them
    "urvm/control/smc.py": 60,                    # 5 s a mutant
    "urvm/dynamics/plant.py": 50,                 # 6 s a mutant
    "urvm/dynamics/hydro_table.py": 50,           # 6 s a mutant
    "urvm/sim/simulator.py": 50,                  # 6 s a mutant
    "urvm/dynamics/articulated.py": 80,           # 6 s a mutant
    "urvm/hydro/geometry.py": 80,                 # 6 s a mutant
    "urvm/control/hinf/controller.py": 40,        # 13 s a mutant
    "urvm/control/hinf/mixed_sensitivity.py": 30,  # 13 s a mutant
    "urvm/control/hinf/partition.py": 30,         # 9 s a mutant
    "urvm/control/hinf/reconstruction.py": 30,    # 13 s a mutant
    "urvm/control/hinf/lmis.py": 15,              # about 15 s a mutant
    "urvm/control/hinf/synthesis.py": 15,         # about 15 s a mutant
    "urvm/control/hinf/riccati.py": 15,           # about 15 s a mutant
    "urvm/control/hinf/norms.py": 15,             # about 15 s a mutant
    "urvm/control/_smc_kernel.py": 50,            # 3-4 s a mutant interpreted
    "urvm/dynamics/_aba_kernel.py": 80,           # 3-4 s a mutant interpreted
}

# Surviving mutants that cannot change any result, with why. An entry names its mutant by what
# does not move when lines are added above it: the module, the operator, the mutated expression
# as ``ast.unparse`` shows it (``--list``'s first quoted text) and a piece of its source line;
# ``--check-equivalent`` (and tests/test_mutation_kills_equivalents.py) fails when an entry
# matches another number of mutants than its ``count``.
@dataclass(frozen=True)
class Equivalent:
    path: str
    op: str
    before: str
    line: str  # a substring of the mutated node's (stripped) source line
    reason: str
    count: int = 1  # how many mutants it names (the same line in two methods)
    at: str = ""  # what the line reads from the mutated node on, when ``before`` is there twice
    following: str = ""  # a piece of the next line, when the same line is there twice

    def matches(self, m: "Mutant") -> bool:
        return (m.path == self.path and m.op == self.op and m.before == self.before and self.line in m.source
                and m.rest.startswith(self.at) and self.following in m.following)


EQUIVALENTS: tuple[Equivalent, ...] = (
    Equivalent("urvm/sim/metrics.py", "Add->Sub", "e[:, 3:] + np.pi", "e[:, 3:] = (e[:, 3:] + np.pi)",
               "(e - pi) mod 2 pi = (e + pi) mod 2 pi: the two shifts differ by 2 pi, so the wrapped angle is the same"),
    *(Equivalent("urvm/sim/metrics.py", op, before, "span = float(t[-1] - t[0]) if len(t) > 1 else 0.0",
                 "with one sample t[-1] - t[0] is 0.0, the else's span, and no sample takes the else either way",
                 count=2, at=before + " else")
      for op, before in (("const 1->0", "1"), ("Gt->GtE", "len(t) > 1"))),
    Equivalent("urvm/control/hinf/reconstruction.py", "Lt->LtE", "lam2 < 0", "if Bh is None or not lam2 < 0",
               "< and <= differ only at a largest eigenvalue of exactly 0.0, a float no filter half hits"),
    Equivalent("urvm/control/hinf/reconstruction.py", "const 2.0->-2.0", "2.0", "for f in (1.2, 2.0, 5.0, 20.0, 100.0):",
               "the tried mu are a heuristic set whose every result is checked: any mu > mu_min solves the LMI "
               "(Iwasaki & Skelton 1994), so the four left still give a solution, and the -2 mu_ref one is kept only "
               "if its checked lam is lower; a Theta with lam < 0 either way, only which one (its margin moves by "
               "0.1 to 0.9 % on the state-feedback half of Scherer et al.'s Example 7, not at all on the filter half)"),
    Equivalent("urvm/control/hinf/reconstruction.py", "Lt->LtE", "lam < best_lam", "if lam < best_lam:",
               "< and <= differ only at an exact tie of two candidates' checked lam: either Theta then has the same "
               "margin (the later, larger mu is kept instead of the first), so the same lam < 0 comes out"),
    Equivalent("urvm/control/hinf/reconstruction.py", "const 0->1", "0", "cons = [H1 << -t * np.eye(H1.shape[0])",
               "H1 and H2 are square (cp.bmat of symmetric blocks): shape[1] is shape[0]", count=2, at="0]), "),
    Equivalent("urvm/control/hinf/reconstruction.py", "Lt->LtE", "n_s < n", "if n_s < n:",
               "for a stable K (n_s = n) the branch runs with empty unstable blocks: Q is n x 0 and V = Z, the "
               "orthogonal Schur basis, and balanced truncation of Z'AZ gives the same reduced transfer function "
               "(balanced truncation depends on the transfer function, not on the realization it starts from)"),
    Equivalent("urvm/control/hinf/reconstruction.py", "Gt->GtE", "t.value > 0", "if t.value is None or not t.value > 0",
               "> and >= differ only at an optimal margin of exactly 0.0, a float no interior-point solution "
               "is (an integrator unseen by y, whose optimal margin is 0, gives t = -2e-10)"),
    Equivalent("urvm/control/hinf/reconstruction.py", "const 1.0->-1.0", "1.0", "Si = 1.0 / sv[:r]",
               "Si enters only as Si[:, None] * Mm * Si[None, :]: its sign squares away"),
    Equivalent("urvm/control/hinf/reconstruction.py", "const True->False", "True", "np.linalg.pinv(LPL, rcond=1e-14, hermitian=True)",
               "LPL is symmetrized (_sym) before the call: the pseudo-inverse by eigh or by SVD is the same matrix to round-off"),
    Equivalent("urvm/sim/metrics.py", "const 0.0->1.0", "0.0", "return float(abs(y[-1])) if len(y) else 0.0",
               "an empty signal never gets a result: signal_stats' argmax and wrench_stats' np.max(axis=0) raise on it"),
    Equivalent("urvm/sim/metrics.py", "const 0.0->1.0", "0.0", "float(np.max(norm)) if len(norm) else 0.0",
               "an empty history raises at np.max(np.abs(w), axis=0) in the same dict: the else never escapes"),
    Equivalent("urvm/sim/metrics.py", "const 0.0->1.0", "0.0", '"duration_s": float(t[-1] - t[0]) if len(t) else 0.0',
               "a result with no sample never gets metrics: signal_stats' argmax raises on it in the same dict"),
    Equivalent("urvm/sim/metrics.py", "const 6->7", "6", 'slice(3, 6), "Nm"',
               "a wrench has six columns: slice(3, 7) and slice(3, 6) take the same three"),
    Equivalent("urvm/sim/metrics.py", "GtE->Gt", "t >= float(t_w) - 1e-12", "out[t >= float(t_w) - 1e-12]",
               ">= and > differ only for a sample exactly 1e-12 s before a waypoint, which no time axis holds"),
    Equivalent("urvm/studies/validation/metrics.py", "Add->Sub", "err + np.pi", "return (err + np.pi) % (2 * np.pi) - np.pi",
               "(e - pi) mod 2 pi = (e + pi) mod 2 pi: the same wrapped angle"),
    Equivalent("urvm/studies/validation/metrics.py", "Lt->LtE", "lo < t_pred[0] - 1e-06", "if lo < t_pred[0] - 1e-6",
               "< and <= differ only for a window starting exactly 1e-6 s before the prediction, a float no window hits"),
    Equivalent("urvm/studies/validation/metrics.py", "Gt->GtE", "hi > t_pred[-1] + 1e-06", "or hi > t_pred[-1] + 1e-6",
               "> and >= differ only for a window ending exactly 1e-6 s after the prediction, a float no window hits"),
    *(Equivalent("urvm/dynamics/articulated.py", "const 1->0", "1", line,
                 "max(n_arms, 0) is n_arms, and with no arm the kernels never read the array (their loops run "
                 "over range(n_arms)): the 1 only keeps it non-empty", at=at)
      for line, at in (("arm_roots = np.full((max(n_arms, 1)", "1), max("), ("arm_mount = np.zeros((max(n_arms, 1), 3))", "1), 3)"))),
    Equivalent("urvm/dynamics/articulated.py", "const 1->0", "1", "for a in system.arms], default=1)",
               "the default is taken only with no arm, when the kernels never read arm_roots (range(n_arms))",
               at="1)), -1"),
    Equivalent("urvm/dynamics/articulated.py", "const 6->7", "6", "qdd, W, np.empty(6)):", count=2,
               reason="the scratch W_B of predict and predict_hybrid is thrown away: a seventh entry, never written "
               "nor read by the kernel, changes no result"),
    Equivalent("urvm/dynamics/articulated.py", "const 6->7", "6", "W = np.empty((self.n_arms, 6))",
               "in predict_feedforward W is scratch (only W_B is returned) and the kernel writes its first six columns",
               following="W_B = np.empty(6)"),
    *(Equivalent("urvm/dynamics/articulated.py", op, before, "tau[:6] = 0.0",
                 "predict_hybrid's mode 1 never reads the vehicle's rows of tau (its acceleration is given), and "
                 "tau[6:] is written after, so a seventh zero is overwritten")
      for op, before in (("const 6->7", "6"), ("const 0.0->1.0", "0.0"))),
    Equivalent("urvm/dynamics/articulated.py", "const 1->0", "1", "arm_roots = np.full((max(n_arms, 1)",
               "the padding 0 instead of -1: the kernel no longer stops at it and adds slot 0's force F[0] "
               "moved by Rl[0], pl[0]; F[0] is zero (the workspace's np.zeros, allocated in every call, and "
               "never written: the force passes stop at joint 2), so the term is 0 for any finite Rl[0], pl[0] "
               "(uninitialized np.empty, which no caller can fill: the workspace is the kernel's own)",
               at="1, dtype"),
    Equivalent("urvm/dynamics/articulated.py", "const 2->3", "2", "_NO_ROOT, 2, qdd, W, W_B",
               "the kernel tests mode 0, then 1, else the feedforward mode: 3 takes the same branch as 2"),
    Equivalent("urvm/dynamics/articulated.py", "const 0->1", "0", "F = np.empty((len(self._args[0]), 6))",
               "_args[0] (topo) and _args[1] (axes) both have n + 1 rows: the same length"),
    Equivalent("urvm/dynamics/articulated.py", "const 6->7", "6", "_NO_ROOT = np.zeros(6)",
               "a_root is read only in the hybrid mode, which is passed the caller's nu_dot, never _NO_ROOT"),
    Equivalent("urvm/dynamics/articulated.py", "const 1->0", "1", "for i in range(1, n + 1):",
               "slot 0 (Pinocchio's universe, zero inertia) is never read: every loop of the kernels starts at joint 1",
               at="1, n + 1", following="inertia[i] = model.inertias[i].matrix()"),
    Equivalent("urvm/control/hinf/controller.py", "const True->False", "True", 'if not lmi_options.get("input_disturbance", True):',
               "without the key the filter removes nothing: the options are the same either way"),
    Equivalent("urvm/control/hinf/partition.py", "const True->False", "True", "converged = True",
               "only the early exit goes: a sweep after convergence changes no factor (each f is 1 or fails the "
               "0.95 test), so the same scaling comes out after all sweeps"),
    Equivalent("urvm/control/hinf/partition.py", "const 1.0->-1.0", "1.0", "scale = max(1.0, np.linalg.norm(A, 1))",
               "a tolerance floor: it differs only when ||A||_1 < 1 and an eigenvalue's real part lies between "
               "-1e-9 and -1e-9 ||A||_1, which no test problem (nor any plant) is tuned to"),
    Equivalent("urvm/control/hinf/partition.py", "const 1.0->-1.0", "1.0", "scale = max(1.0, np.linalg.norm(np.hstack([A, B]), 2))",
               "a tolerance floor: it differs only when ||[A B]|| < 1 and the PBH singular value lies between "
               "1e-9 ||[A B]|| and 1e-9, which no test problem (nor any plant) is tuned to"),
    Equivalent("urvm/control/hinf/controller.py", "Sub->Add", "n - n_s", "if n_s else np.zeros((0, n - n_s))",
               "the else is taken only when n_s = 0, where n + n_s = n - n_s"),
    *(Equivalent("urvm/control/hinf/controller.py", "const 0->1", "0", line, "a square matrix: shape[1] is shape[0]")
      for line in ("n = A.shape[0]", "na = Aa.shape[0]", "nk = Ak.shape[0]", "self._n = self._A.shape[0]")),
    Equivalent("urvm/control/hinf/controller.py", "LtE->Lt", "abs(complex(re, im)) <= omega_max", "sort=lambda re, im:",
               "<= and < differ only for a pole of modulus exactly omega_max, a float no design hits"),
    Equivalent("urvm/control/hinf/controller.py", "Gt->GtE", "fastest * dt > 1.0", "if fastest * dt > 1.0:",
               "> and >= differ only when the fastest pole times dt is exactly 1.0, a float no design hits"),
    Equivalent("urvm/control/hinf/controller.py", "Gt->GtE", "abs(float(K.dt) - dt) > 1e-12 * dt",
               "if abs(float(K.dt) - dt) > 1e-12 * dt:",
               "> and >= differ only when the two periods differ by exactly 1e-12 dt, a float no caller hits "
               "(equal periods give 0 > 0 and 0 >= 1e-12 dt, both false)"),
    Equivalent("urvm/control/hinf/controller.py", "GtE->Gt", "ctrl.loop_radius >= 1.0", "if ctrl.loop_radius >= 1.0:",
               ">= 1 and > 1 differ only at a spectral radius of exactly 1.0, which a computed eigenvalue never is"),
    Equivalent("urvm/control/combined.py", "MatMult-swap", "np.asarray(plant.D) @ M_delta", "np.asarray(plant.D) @ M_delta",
               "the outer design's plant (the linearized vehicle, or its SMC loop) is strictly proper: D = 0, so D M = M D = 0"),
    Equivalent("urvm/dynamics/_aba_kernel.py", "Lt->LtE", "root < 0", "if root < 0:",
               "an arm's root joint is never 0 (the universe) nor 1 (the vehicle): '< 0' and '<= 0' stop at the same padding"),
    Equivalent("urvm/dynamics/_aba_kernel.py", "const 1->0", "1", "m[r] = tau[topo[1, 3] + r] - m[r]",
               "topo's universe row is zero and the vehicle's velocity index is 0: topo[0, 3] = topo[1, 3] = 0"),
    Equivalent("urvm/dynamics/_aba_kernel.py", "const 1->0", "1", "m[r] = tau[topo[1, 3] + r] - P[1, r]",
               "topo's universe row is zero and the vehicle's velocity index is 0: topo[0, 3] = topo[1, 3] = 0",
               at="1, 3]"),
    Equivalent("urvm/dynamics/_aba_kernel.py", "const 51->52", "51", "flat[2 * m + 48 : 2 * m + 51])",
               "flat = np.empty(2 * m + 51) has 2m + 51 entries: a slice ending at 2m + 52 stops at its end, "
               "the same three"),
    Equivalent("urvm/dynamics/_aba_kernel.py", "const 1->0", "1", "iv1 = topo[1, 3]",
               "topo's universe row is zero and the vehicle's velocity index is 0: topo[0, 3] = topo[1, 3] = 0 "
               "(the iv1 of _forward, predict, mass_and_bias and body_forces)", count=4),
    Equivalent("urvm/dynamics/_aba_kernel.py", "const 1->0", "1", "S, m = vecs[0], vecs[1]",
               "body_forces' S (the joint loop's motion subspace) and m (the welded slots' bias, all six "
               "entries written by _slot_bias before they are read) are never live at once, and _pass1 "
               "leaves both unused: one scratch vector serves both"),
    Equivalent("urvm/control/hinf/controller.py", "Add->Sub", "e[3:] + np.pi", "e[3:] + np.pi",
               "(e - pi) mod 2 pi = (e + pi) mod 2 pi: the same wrapped angle"),
    Equivalent("urvm/control/combined.py", "Gt->GtE", "abs(ratio - k) > 1e-09 * ratio", "if k < 1 or abs(ratio - k)",
               "> and >= differ only when |ratio - k| equals 1e-9 ratio exactly, a float no pair of periods hits"),
    *(Equivalent("urvm/control/smc.py", "Add->Sub", f"ed[{i}] - {a} + math.pi", f"ed[{i}] - {a} + math.pi",
                 "(x - pi) mod 2 pi = (x + pi) mod 2 pi: the same wrapped angle")
      for i, a in ((3, "phi"), (4, "theta"), (5, "psi"))),
    Equivalent("urvm/control/combined.py", "GtE->Gt", "combined.loop_radius >= 1.0", "if combined.loop_radius >= 1.0",
               ">= 1 and > 1 differ only at a spectral radius of exactly 1.0, which a computed eigenvalue never is"),
    Equivalent("urvm/hydro/geometry.py", "const 0->1", "0", "n[np.argmax(np.abs(n))] < 0",
               "on a coordinate axis the largest entry of the unit vector is exactly +-1.0 (x/|x| is exact, and an "
               "off-axis part small enough for allclose leaves the norm 1.0), so '< 0' and '< 1' decide alike"),
    Equivalent("urvm/dynamics/plant.py", "MatMult-swap", "self.hydro_table.MA[k] @ data.v[j].vector", "MA[k] @ data.v[j]",
               "the hydro table's MA is symmetrized when it is built (0.5 (MA + MA^T)), so v @ MA = MA @ v"),
    Equivalent("urvm/control/smc.py", "FloorDiv->Div", "self._A.shape[0] // 6", "n_e = self._A.shape[0] // 6",
               "A_quad stacks one 6 x 6 block per element (6 n_e rows), and n_e is read only as a truth value: "
               "rows / 6 and rows // 6 are zero together"),
    *(Equivalent("urvm/control/smc.py", "MatMult-swap", before, line, "x @ x swapped is x @ x: the same expression",
                 count=count)
      for before, line, count in (("r @ r", "nr = math.sqrt(r @ r)", 2), ("r_dot @ r_dot", "math.sqrt(r_dot @ r_dot)", 2),
                                  ("nu @ nu", "math.sqrt(nu @ nu)", 2), ("s @ s", "ns = math.sqrt(s @ s)", 1),
                                  ("tau_joint @ tau_joint", "math.sqrt(tau_joint @ tau_joint)", 1))),
    Equivalent("urvm/sim/simulator.py", "const 6->7", "6", 'hold = {"command": actuator.command(np.zeros(6))',
               "the first value of hold['wrench_cmd'] is never read: step k = 0 is a multiple of every control "
               "period, so the loop writes the command before the first record", at='6), "tau"'),
    Equivalent("urvm/sim/simulator.py", "FloorDiv->Div", "n_steps // record_every", "result_bytes(n_steps // record_every + 1",
               "n_steps <= 1e15 < 2**53: the float quotient is within 0.11 / record_every of n / r, less than its "
               "distance to the next integer, so int(n / r + 1) in result_bytes is n // r + 1"),
    Equivalent("urvm/sim/simulator.py", "Gt->GtE", "time.perf_counter() > deadline", "if time.perf_counter() > deadline:",
               "> and >= differ only when the clock reads wall0 + timeout_s to the last bit, a float no run hits"),
    Equivalent("urvm/control/smc.py", "const 0.2->-0.2", "0.2", "DEFAULT_UNCERTAINTY = 0.2",
               "the default is read only through eps = abs(float(u)) (its one use, the uncertainty pair): -0.2 is the same 20 %"),
    Equivalent("urvm/control/smc.py", "Gt->GtE", "self.beta_D > 0", "if self.beta_D > 0:",
               "at beta_D = 0 the branch adds 0 * sigma_D * |r| = 0 (sigma_D finite): the test only skips a product"),
    Equivalent("urvm/control/smc.py", "MatMult-swap", "D @ r", "Dr = D @ r",
               "on this path D is the symmetrized D_lin plus sum_k w_k a_k a_k^T, symmetric: r @ D = D @ r"),
    Equivalent("urvm/control/smc.py", "MatMult-swap", "self._M @ r_dot", "tau = self.K_D @ s + self._M @ r_dot",
               "VehicleModel's M is symmetric (its M_RB and M_A are symmetrized): r_dot @ M = M @ r_dot"),
    Equivalent("urvm/control/smc.py", "const 0->1", "0", "tj = np.zeros(0) if tau_joint is None",
               "one zero torque has the norm of none: d_bar is the same (the pilot term is |tau_joint|)"),
    Equivalent("urvm/control/smc.py", "const 0->1", "0", "w, info = _dsyevd(D, compute_v=0)[::2]",
               "compute_v=1 also returns the eigenvectors, unused; [::2] still picks (w, info): the same largest eigenvalue to round-off"),
    Equivalent("urvm/control/smc.py", "const 0->1", "0", "if info == 0", at="0:",
               reason="success (info 0) then takes the SVD fallback, which gives the largest eigenvalue of a symmetric "
               "positive semi-definite D too: only the speed differs"),
    Equivalent("urvm/dynamics/hydro_table.py", "const 3->4", "3", "S1, S2 = skew(M[:3, i]), skew(M[3:, i])",
               "skew reads the first three entries of its vector only: M[:4, i] gives the same S(a1)", at="3, i]), skew"),
    *(Equivalent("urvm/dynamics/hydro_table.py", op, before, "self.quad_identity = bool(quad) and all(np.allclose(q[1]",
                 "quad_identity only chooses a shortcut of forces(): False applies quad_X itself; a rigid-motion X "
                 "passes the test only with off-diagonal entries below 1e-15 (so cos = 1.0), i.e. the identity, whose "
                 "product gives the same numbers", at=at)
      for op, before, at in (("const 1->0", "1", "1], np.eye"), ("const 1e-15->-1e-15", "1e-15", "1e-15)"))),
    Equivalent("urvm/control/smc.py", "Eq->NotEq", "info == 0", "if info == 0",
               "the SVD fallback of a symmetric positive semi-definite D gives its largest eigenvalue too: only the speed differs"),
    Equivalent("urvm/control/hinf/mixed_sensitivity.py", "Mult->Div", "z_g * W", "z_g * W - z_b * B",
               "z_g = 0 in the test model: z_g W = z_g / W = 0"),
    Equivalent("urvm/control/hinf/mixed_sensitivity.py", "const 1->0", "1", "if den.size == 1:",
               "only the static-gain shortcut goes (a denominator of no entry is refused before): python-control's "
               "ss of a constant num/den is the same empty A (0, 0), B (0, 1), C (1, 0) and D = num/den"),
    Equivalent("urvm/control/combined.py", "AugAdd->Sub", "self._k += 1", "self._k += 1",
               "counting down samples the outer loop at k = 0, -N, -2N...: Python's % makes that every N steps too "
               "(both forms, the wrench and the set-point one)", count=2),
    # the H-infinity norm's bisection (Bruinsma & Steinbuch 1990)
    Equivalent("urvm/control/hinf/norms.py", "Lt->LtE", "np.abs(lam.real) < tol", "wi = np.sort(np.abs(lam[np.abs(lam.real) < tol].imag))",
               "< and <= differ only for an eigenvalue whose real part is exactly 1e-8 max(1, |lambda|), a float no Hamiltonian hits"),
    Equivalent("urvm/control/hinf/norms.py", "const 12->13", "12", "wi = np.unique(np.round(wi, 12))",
               "the rounding only merges the two copies (+-j w) of a crossing: a copy left apart at 13 decimals adds a "
               "frequency within 1e-12 rad/s of one already evaluated (the same sigma_max to round-off)"),
    Equivalent("urvm/control/hinf/norms.py", "const 1->0", "1", "if wi.size == 1:",
               "with one crossing the else branch gives no midpoint (wi[:-1] is empty) and concatenates wi: mids = wi as well"),
    Equivalent("urvm/control/hinf/norms.py", "Gt->GtE", "mids > 0", "mids = np.where(mids > 0, mids",
               "a midpoint is 0 only beside a crossing at w = 0, which needs the level (1 + 2 rtol) gam_lb to be a singular "
               "value of G(0); gam_lb >= sigma_max(G(0)) (w = 0 is a starting frequency), so at most a round-off crossing, "
               "and the interval (0, w1) then lies below the level: its midpoint can raise gam_lb by less than rtol"),
    Equivalent("urvm/control/hinf/norms.py", "Gt->GtE", "g > gam_lb * (1.0 + rtol)", "if g > gam_lb * (1.0 + rtol):",
               "> and >= differ only when sigma_max equals gam_lb (1 + rtol) exactly, a float no frequency hits (with "
               "rtol = 0 it repeats the same level until max_iter: the same result)"),
    Equivalent("urvm/control/hinf/norms.py", "const 0->1", "0", "n = A.shape[0]",
               "a square matrix: shape[1] is shape[0] (in _sigma_max and hinf_norm)", count=2),
    Equivalent("urvm/control/hinf/norms.py", "const 0->1", "0", "mids = np.where(mids > 0, mids",
               "below 1 rad/s the arithmetic mean of two neighbouring crossings replaces the geometric one: both lie in the "
               "same interval between the crossings, so the same intervals are probed and the loop still stops only when "
               "(1 + 2 rtol) gam_lb has no crossing; the result moves within the rtol bound, not beyond it", at="0, mids"),
    # the Riccati route's bisection
    Equivalent("urvm/control/hinf/riccati.py", "const 0.0->1.0", "0.0", "a = np.linalg.norm((np.eye(p.p1) - P12) @ p.D11, 2) if p.D11.size else 0.0",
               "D11 is never empty: _partition requires w and z (0 < ncon < inputs, 0 < nmeas < outputs), and the "
               "regularized plants only add channels"),
    Equivalent("urvm/control/hinf/riccati.py", "Gt->GtE", "hi > 100000000.0 * scale", "if point is not None or hi > 1e8 * scale:",
               "the bracket's levels are max(2 lo, 1e-3 scale) 4^k: 1e-3 4^k is never 1e8 (4^k = 1e11 has no integer k), "
               "and 2 lo 4^k equal to 1e8 scale is a float coincidence; > and >= differ only there"),
    # the LMI stages
    Equivalent("urvm/control/hinf/lmis.py", "Or->And", "R.value is None or g.value is None", "if R.value is None or g.value is None:",
               "verify runs only after an 'optimal' status, when cvxpy has set every variable's value: R.value and "
               "g.value are None together or not at all"),
    Equivalent("urvm/control/hinf/lmis.py", "const 1e-300->-1e-300", "1e-300", "floor = 1e-12 * max(lam.max(), 1e-300)",
               "R is positive definite at every point balanced (the coupling [R, I; I, S] >= 0 of the LMI and Riccati "
               "points gives R >= S^-1 > 0): lam.max() > 1e-300, so the floor is 1e-12 lam.max() either way"),
    Equivalent("urvm/dynamics/_aba_kernel.py", "const 0->1", "0", "g0 = oR[0, 0] * f0 + oR[1, 0] * f1 + oR[2, 0] * f2",
               "the entry multiplies f1, the world gravity's y component, which is 0: the build sets the gravity to "
               "(0, 0, g) in NED (urvm/model/build.py) and gravity=False to zero", at="0] * f1"),
    Equivalent("urvm/dynamics/_aba_kernel.py", "const 1->0", "1", "g1 = oR[0, 1] * f0 + oR[1, 1] * f1 + oR[2, 1] * f2",
               "the entry multiplies f1, the world gravity's y component, which is 0: the build sets the gravity to "
               "(0, 0, g) in NED (urvm/model/build.py) and gravity=False to zero", at="1] * f1"),
    Equivalent("urvm/dynamics/_aba_kernel.py", "Gt->GtE", "d > 0.0", "if not d > 0.0:",
               "> and >= differ only at a pivot of exactly 0.0, an articulated vehicle inertia singular to the last "
               "bit: the loader's inertia checks exclude it (a body of positive mass and a positive semidefinite "
               "added mass give a positive definite one), and any other non-physical inertia misses 0.0 by round-off"),
    Equivalent("urvm/dynamics/_aba_kernel.py", "const 1->0", "1", "for i in range(1, n + 1):",
               "from 0, the loop also fills F[0], the universe's slot, from its zero inertia, bias and acceleration: "
               "+-0.0, which compares and adds as the 0.0 it held (predict: nothing reads it; body_forces: F[0] = 0.0 "
               "just before)", count=2, at="1, n + 1)", following="for r in range(6):"),
    Equivalent("urvm/control/_smc_kernel.py", "MatMult-swap", "tau_joint @ tau_joint",
               "math.sqrt(tau_joint @ tau_joint) if tau_joint.size", "x @ x swapped is x @ x: the same expression"),
    Equivalent("urvm/control/hinf/partition.py", "Lt->LtE", "col * f + row / f < 0.95 * (col + row)",
               "if f != 1.0 and (col * f + row / f) < 0.95 * (col + row):",
               "< and <= differ only when the scaled sum is exactly 0.95 times the unscaled one, a float coincidence "
               "of a power-of-two f; and any accepted f is a diagonal similarity, which leaves the transfer function as it is"),
    Equivalent("urvm/control/smc.py", "IsNot->Is", "self._dq_diag is not None", "if self._dq_diag is not None:",
               "only the shortcut of step_reference: with D_lin taken as written the shortcut's D(nu) is the model's "
               "(test_the_damping_matrix_is_the_models_for_every_damping_structure: 1e-12), so both branches give "
               "the same D r and sigma_D up to the order of the sums",
               following="D^(nu) once"),
    Equivalent("urvm/sim/simulator.py", "const 0.0->1.0", "0.0", '"tau": tau_fn(0.0)',
               "the initial hold's torque is never read: each step sets it before the controller's measurement "
               "(tau_fn(t) at the loop's top; with joint_motion the torques the motion needs) and record() after"),
)


def equivalent_reason(m: "Mutant") -> str | None:
    """Why mutant ``m`` cannot change a result, or None when it is not listed."""
    return next((e.reason for e in EQUIVALENTS if e.matches(m)), None)


def check_equivalents() -> list[str]:
    """Each entry of :data:`EQUIVALENTS` against the modules as they are now: the problems (an
    entry that matches no mutant, or several), empty when every entry names one mutant."""
    problems, cache = [], {}
    for e in EQUIVALENTS:
        if e.path not in cache:
            cache[e.path] = mutants_of(e.path) if (ROOT / e.path).exists() else []
        hits = [m for m in cache[e.path] if e.matches(m)]
        if len(hits) != e.count:
            problems.append(f"{e.path} {e.op} {e.before!r} in {e.line!r}: matches {len(hits)} mutants "
                            + ", ".join(f"#{m.index} {m.id}" for m in hits))
    return problems


COPIED = ("urvm", "tests", "models", "benchmarks", "docs", "pyproject.toml", "README.md")


# ---------------------------------------------------------------- the mutants

@dataclass(frozen=True)
class Mutant:
    """One mutation: where, which operator, the line before and after."""

    path: str
    index: int  # the site's index in the module's traversal order
    line: int
    col: int
    op: str
    before: str
    after: str
    span: tuple[int, int] = (0, 0)  # first and last line of the innermost enclosing statement
    source: str = ""  # the (stripped) source line the mutated node starts on
    rest: str = ""  # that line from the node's column on
    following: str = ""  # the next source line (stripped)

    @property
    def id(self) -> str:
        """Where it is now (``path:line:col:op``): for logs; lines move when the file changes."""
        return f"{self.path}:{self.line}:{self.col}:{self.op}"


_BINOP_SWAP = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult,
               ast.FloorDiv: ast.Div, ast.Mod: ast.FloorDiv, ast.Pow: ast.Mult}
_CMP_SWAP = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt, ast.Eq: ast.NotEq,
             ast.NotEq: ast.Eq, ast.Is: ast.IsNot, ast.IsNot: ast.Is, ast.In: ast.NotIn, ast.NotIn: ast.In}
_MINMAX = {"min": "max", "max": "min", "minimum": "maximum", "maximum": "minimum", "amin": "amax", "amax": "amin"}


def _number_mutation(value):
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return {0: 1, 1: 0}.get(value, value + 1)
    if isinstance(value, float):
        return 1.0 if value == 0.0 else -value
    return None


class _Mutator(ast.NodeTransformer):
    """Walks a module in a fixed order; counts mutation sites, and applies the one numbered
    ``target`` (-1: apply none, only collect)."""

    def __init__(self, target: int = -1, lines: list[str] | None = None):
        self.target = target
        self.lines = lines or []
        self.count = 0
        self.sites: list[tuple] = []  # line, col, op, before, after, span, source line
        self.applied = False
        self._stmt = (0, 0)

    def visit(self, node):
        if isinstance(node, ast.stmt):  # the innermost statement: what a test must execute to reach a site
            outer, self._stmt = self._stmt, (node.lineno, node.end_lineno or node.lineno)
            try:
                return super().visit(node)
            finally:
                self._stmt = outer
        return super().visit(node)

    # regions never mutated
    def visit_Raise(self, node):
        return node

    def visit_JoinedStr(self, node):
        return node

    def visit_FunctionDef(self, node):
        node.body = self._body(node.body)
        return node

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_ClassDef(self, node):
        node.body = self._body(node.body)
        return node

    def visit_Module(self, node):
        node.body = self._body(node.body)
        return node

    def visit_AnnAssign(self, node):
        if node.value is not None:
            node.value = self.visit(node.value)
        return node

    def visit_Assert(self, node):
        return node

    def visit_Expr(self, node):
        if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            return node  # a docstring
        if isinstance(node.value, ast.Call) and _call_name(node.value) in ("warn", "print"):
            return node
        return self.generic_visit(node)

    def _body(self, body):
        out = []
        for stmt in body:
            new = self.visit(stmt)
            out.append(new)
        return out

    def _site(self, node, op: str, make):
        """Register one site; return the mutated node when it is the target, else None."""
        index = self.count
        self.count += 1
        if self.target == -1:
            before = _src(node)
            try:
                after = _src(make(copy.deepcopy(node)))
            except Exception:  # noqa: BLE001 - a site that cannot be shown is still a site
                after = "?"
            line = getattr(node, "lineno", 0)
            raw = self.lines[line - 1] if 0 < line <= len(self.lines) else ""
            col = getattr(node, "col_offset", 0)
            following = self.lines[line].strip() if line < len(self.lines) else ""
            self.sites.append((line, col, op, before, after, self._stmt, raw.strip(), raw.encode()[col:].decode(errors="replace"),
                               following))
            return None
        if index == self.target:
            self.applied = True
            return make(node)
        return None

    def visit_BinOp(self, node):
        node = self.generic_visit(node)
        t = type(node.op)
        if t in _BINOP_SWAP:
            new = self._site(node, f"{t.__name__}->{_BINOP_SWAP[t].__name__}",
                             lambda n: ast.BinOp(left=n.left, op=_BINOP_SWAP[t](), right=n.right))
            if new is not None:
                return ast.copy_location(new, node)
        if t is ast.MatMult:
            new = self._site(node, "MatMult-swap", lambda n: ast.BinOp(left=n.right, op=ast.MatMult(), right=n.left))
            if new is not None:
                return ast.copy_location(new, node)
        return node

    def visit_AugAssign(self, node):
        node = self.generic_visit(node)
        t = type(node.op)
        if t in (ast.Add, ast.Sub, ast.Mult, ast.Div):
            new = self._site(node, f"Aug{t.__name__}->{_BINOP_SWAP[t].__name__}",
                             lambda n: ast.AugAssign(target=n.target, op=_BINOP_SWAP[t](), value=n.value))
            if new is not None:
                return ast.copy_location(new, node)
        return node

    def visit_UnaryOp(self, node):
        node = self.generic_visit(node)
        if isinstance(node.op, (ast.USub, ast.Not)):
            new = self._site(node, f"drop-{type(node.op).__name__}", lambda n: n.operand)
            if new is not None:
                return new
        return node

    def visit_Compare(self, node):
        node = self.generic_visit(node)
        for k, op in enumerate(node.ops):
            t = type(op)
            if t in _CMP_SWAP:
                def make(n, k=k, t=t):
                    ops = list(n.ops)
                    ops[k] = _CMP_SWAP[t]()
                    return ast.Compare(left=n.left, ops=ops, comparators=n.comparators)
                new = self._site(node, f"{t.__name__}->{_CMP_SWAP[t].__name__}", make)
                if new is not None:
                    return ast.copy_location(new, node)
        return node

    def visit_BoolOp(self, node):
        node = self.generic_visit(node)
        other = ast.Or if isinstance(node.op, ast.And) else ast.And
        new = self._site(node, f"{type(node.op).__name__}->{other.__name__}", lambda n: ast.BoolOp(op=other(), values=n.values))
        if new is not None:
            return ast.copy_location(new, node)
        return node

    def visit_Constant(self, node):
        value = _number_mutation(node.value)
        if value is None:
            return node
        new = self._site(node, f"const {node.value!r}->{value!r}", lambda n: ast.Constant(value=value))
        if new is not None:
            return ast.copy_location(new, node)
        return node

    def visit_Call(self, node):
        # decorators and annotations are never visited (visit_FunctionDef walks only the body)
        node = self.generic_visit(node)
        name = _call_name(node)
        if name in _MINMAX:
            def make(n, swap=_MINMAX[name]):
                f = n.func
                f = ast.Name(id=swap, ctx=ast.Load()) if isinstance(f, ast.Name) else ast.Attribute(value=f.value, attr=swap, ctx=ast.Load())
                return ast.Call(func=f, args=n.args, keywords=n.keywords)
            new = self._site(node, f"{name}->{_MINMAX[name]}", make)
            if new is not None:
                return ast.copy_location(new, node)
        return node

    def visit_Return(self, node):
        node = self.generic_visit(node)
        # not ``return None`` itself, nor ``return False``: every caller tests it with ``if not``,
        # so None would be the same answer (the kernels' "not positive definite")
        if node.value is not None and not (isinstance(node.value, ast.Constant) and (node.value.value is None or node.value.value is False)):
            new = self._site(node, "return->None", lambda n: ast.Return(value=ast.Constant(value=None)))
            if new is not None:
                return ast.copy_location(new, node)
        return node


def _call_name(call: ast.Call) -> str | None:
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None


def _src(node) -> str:
    try:
        return ast.unparse(ast.fix_missing_locations(node))[:120]
    except Exception:  # noqa: BLE001
        return "?"


def mutants_of(path: str) -> list[Mutant]:
    """Every mutant of a module, in traversal order."""
    text = (ROOT / path).read_text()
    m = _Mutator(-1, text.splitlines())
    m.visit(ast.parse(text))
    return [Mutant(path, i, *site) for i, site in enumerate(m.sites)]


def mutated_source(path: str, index: int, root: Path = ROOT) -> str:
    """The module's source with mutant ``index`` applied (``index=-1``: only unparsed)."""
    tree = ast.parse((root / path).read_text())
    m = _Mutator(index)
    tree = ast.fix_missing_locations(m.visit(tree))
    if index >= 0 and not m.applied:
        raise RuntimeError(f"{path}: mutant {index} not found")
    return ast.unparse(tree) + "\n"


# ---------------------------------------------------------------- running

def _preload():
    """Import the heavy third-party packages once, in the parent; never urvm."""
    # not numba: it reads NUMBA_DISABLE_JIT and NUMBA_CACHE_DIR when imported, which the children set
    os.environ.setdefault("MPLBACKEND", "Agg")
    for name in ("numpy", "scipy.linalg", "scipy.integrate", "scipy.signal", "scipy.stats", "scipy.optimize",
                 "pinocchio", "pytest", "yaml", "matplotlib.pyplot", "control", "trimesh", "yourdfpy"):
        try:
            __import__(name)
        except Exception:  # noqa: BLE001 - a missing optional package costs only time
            pass


def _make_copy(workdir: Path) -> Path:
    repo = workdir / "repo"
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, repo / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", ".mutation*"))
        elif src.exists():
            shutil.copy2(src, repo / name)
    shared = ROOT.parent / "shared"  # tests read ../shared relative to the repository
    if shared.exists() and not (workdir / "shared").exists():
        (workdir / "shared").symlink_to(shared.resolve())
    return repo


class _LineTrace:
    """A pytest plugin for the baseline run: which lines of one file each test executes.

    coverage.py's C tracer with one dynamic context per test when coverage is installed; else
    ``sys.settrace`` with a global tracer that declines every frame of another file, so only the
    target's own frames are traced line by line. Lines executed outside a test (collection, the
    imports of the test modules) are kept under the test id ``""``."""

    def __init__(self, target: Path):
        self.targets = {str(target), os.path.realpath(target)}
        self.current = ""
        self.lines: dict[str, set[int]] = {}
        self.items: list[str] = []
        self.seconds: dict[str, float] = {}

    def _global(self, frame, event, arg):
        if frame.f_code.co_filename not in self.targets:
            return None
        hit = self.lines.setdefault(self.current, set())
        hit.add(frame.f_lineno)

        def local(frame, event, arg):
            if event == "line":
                hit.add(frame.f_lineno)
            return local
        return local

    def start(self):
        try:  # coverage.py's C tracer, when installed: the same lines, many times faster
            import coverage
        except ImportError:
            coverage = None
        if coverage is not None:
            self._cov = coverage.Coverage(data_file=None, include=sorted(self.targets), branch=False, config_file=False)
            self._cov.start()
            self._cov.switch_context("")
            return
        self._cov = None
        import threading
        sys.settrace(self._global)
        threading.settrace(self._global)

    def stop(self):
        if self._cov is None:
            sys.settrace(None)
            return
        self._cov.stop()
        data = self._cov.get_data()
        for name in data.measured_files():
            if name in self.targets or os.path.realpath(name) in self.targets:
                for line, contexts in (data.contexts_by_lineno(name) or {}).items():
                    for context in contexts:
                        self.lines.setdefault(context, set()).add(line)

    def _switch(self, nodeid: str):
        self.current = nodeid
        if getattr(self, "_cov", None) is not None:
            self._cov.switch_context(nodeid)

    def pytest_collection_finish(self, session):
        self.items = [item.nodeid for item in session.items]

    def pytest_runtest_logstart(self, nodeid, location):
        self._switch(nodeid)  # setup, call and teardown of the item

    def pytest_runtest_logfinish(self, nodeid, location):
        self._switch("")

    def pytest_runtest_logreport(self, report):
        self.seconds[report.nodeid] = self.seconds.get(report.nodeid, 0.0) + report.duration

    def dump(self, path: Path):
        path.write_text(json.dumps(dict(items=self.items, lines={k: sorted(v) for k, v in self.lines.items()},
                                        seconds=self.seconds)))


def _run_child(repo: Path, tests, log: Path, env: dict, timeout: float, trace: tuple[Path, Path] | None = None) -> tuple[str, float]:
    """Fork a pytest run in ``repo``; return (outcome, seconds). ``trace = (target, out)``:
    record which lines of ``target`` each test executes into ``out`` (JSON, :class:`_LineTrace`)."""
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:  # the child
        try:
            fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(fd, 1)
            os.dup2(fd, 2)
            os.setpgid(0, 0)
            os.environ.update(env)
            os.environ["PYTHONPATH"] = str(repo)
            os.chdir(repo)
            sys.path.insert(0, str(repo))
            sys.dont_write_bytecode = True
            import pytest
            plugins = []
            if trace is not None:
                tracer = _LineTrace(trace[0])
                plugins.append(tracer)
                tracer.start()
            rc = pytest.main(["-x", "-q", "-p", "no:cacheprovider", "--no-header", *tests], plugins=plugins)
            if trace is not None:
                tracer.stop()
                tracer.dump(trace[1])
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(int(rc))
        except BaseException:  # noqa: BLE001
            import traceback
            traceback.print_exc()
            sys.stderr.flush()
            os._exit(99)
    deadline = t0 + timeout
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            rc = os.waitstatus_to_exitcode(status)
            return ("survived" if rc == 0 else "killed"), time.monotonic() - t0
        if time.monotonic() > deadline:
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            os.waitpid(pid, 0)
            return "timeout", time.monotonic() - t0
        time.sleep(0.2)


def _split_args(tests) -> tuple[list[str], list[str]]:
    """pytest arguments -> (options such as ``-k EXPR``, test paths and node ids)."""
    options, paths, it = [], [], iter(tests)
    for t in it:
        if t.startswith("-"):
            options.append(t)
            if t in ("-k", "-m"):
                options.append(next(it))
        else:
            paths.append(t)
    return options, paths


def _test_order(site_span, trace: dict) -> list[str] | None:
    """The baseline's tests, those that execute the site's statement first, quickest first (then
    the others, in their order), or None when no test, and no import, executes it."""
    lo, hi = site_span
    reach = lambda lines: any(lo <= n <= hi for n in lines)  # noqa: E731
    if reach(trace["lines"].get("", ())):
        return list(trace["items"])  # import-time code: every test depends on it
    first = [t for t in trace["items"] if reach(trace["lines"].get(t, ()))]
    if not first:
        return None
    seconds = trace.get("seconds", {})
    first.sort(key=lambda t: seconds.get(t, 0.0))  # stable: equal times keep their order
    return first + [t for t in trace["items"] if t not in set(first)]


@dataclass
class ModuleResult:
    path: str
    total: int
    sampled: list[int]
    outcomes: dict[int, str] = field(default_factory=dict)  # mutant index -> outcome
    baseline_s: float = 0.0
    mutants: list[Mutant] = field(default_factory=list)

    def row(self) -> dict:
        return _row(self.path, self.total, {self.mutants[i]: o for i, o in self.outcomes.items()})


def _row(path: str, total: int, outcomes: dict) -> dict:
    """One table row from {Mutant: outcome}."""
    killed = sum(o in ("killed", "timeout") for o in outcomes.values())
    survivors = [m for m, o in outcomes.items() if o in ("survived", "unreached")]
    equivalent = sum(equivalent_reason(m) is not None for m in survivors)
    n = len(outcomes)
    score = (killed / (n - equivalent)) if n - equivalent else 1.0
    return dict(module=path, mutants=n, of=total, killed=killed, equivalent=equivalent,
                survived=len(survivors) - equivalent, unreached=sum(o == "unreached" for o in outcomes.values()),
                score=round(100 * score, 1), sampled=n < total,
                survivors=[f"#{m.index} {m.id}  {m.before!r} -> {m.after!r}" for m in survivors if equivalent_reason(m) is None])


def _choose(total: int, path: str, sample: int, seed: int, only: list[int] | None) -> list[int]:
    """The mutant indices to run: ``only``, a seeded sample of ``sample``, or all."""
    if only is not None:
        return list(only)
    if sample and sample < total:
        return sorted(random.Random(f"{seed}:{path}").sample(range(total), sample))
    return list(range(total))


def run_module_parallel(path: str, workers: int, *, sample: int, seed: int, workdir: Path,
                        only: list[int] | None = None, **options) -> ModuleResult:
    """:func:`run_module` with the chosen mutants dealt out to ``workers`` forked workers, each with
    its own copy (``workdir/worker<k>``) and its own baseline; the outcomes merged."""
    all_mutants = mutants_of(path)
    chosen = _choose(len(all_mutants), path, sample, seed, only)
    if workers <= 1 or len(chosen) < 2:
        return run_module(path, sample=sample, seed=seed, workdir=workdir, only=only, **options)
    pids = []
    for k in range(workers):
        out = workdir / f"worker{k}.json"
        out.unlink(missing_ok=True)
        pid = os.fork()
        if pid == 0:
            code = 1
            try:
                (workdir / f"worker{k}").mkdir(parents=True, exist_ok=True)
                r = run_module(path, sample=0, seed=seed, workdir=workdir / f"worker{k}", only=chosen[k::workers], **options)
                out.write_text(json.dumps(dict(outcomes=r.outcomes, baseline_s=r.baseline_s)))
                code = 0
            except BaseException:  # noqa: BLE001
                import traceback
                traceback.print_exc()
            finally:
                sys.stdout.flush()
                os._exit(code)
        pids.append(pid)
    failed = [k for k, pid in enumerate(pids) if os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) != 0]
    if failed:
        raise RuntimeError(f"{path}: worker(s) {failed} failed (see the log above)")
    result = ModuleResult(path, len(all_mutants), chosen, mutants=all_mutants)
    for k in range(workers):
        data = json.loads((workdir / f"worker{k}.json").read_text())
        result.outcomes.update({int(i): o for i, o in data["outcomes"].items()})
        result.baseline_s = max(result.baseline_s, data["baseline_s"])
    return result


def run_module(path: str, *, sample: int, seed: int, workdir: Path, only: list[int] | None = None,
               tests=None, log=print, order: bool = True, run_unreached: bool = False) -> ModuleResult:
    """Run a module's mutants (a sample, ``only`` these indices, or all) against its tests.

    ``order``: the baseline records which lines each test executes (:class:`_LineTrace`); each
    mutant then runs every test still, with ``-x``, but those that execute its statement first
    (a killed mutant stops at its first failing test). A mutant whose statement no test (and no
    import) executes in the baseline cannot be caught by these tests: it is counted as
    ``unreached`` (a survivor) without a run, unless ``run_unreached``."""
    # pytest arguments: test files (a file not written yet is left out), node ids, -k expressions
    tests = [t for t in (MODULES.get(path, ()) if tests is None else tests)
             if not t.endswith(".py") or (ROOT / t).exists()]
    all_mutants = mutants_of(path)
    chosen = _choose(len(all_mutants), path, sample, seed, only)
    result = ModuleResult(path, len(all_mutants), chosen, mutants=all_mutants)
    repo = workdir / "repo"
    if not repo.exists():
        repo = _make_copy(workdir)
    else:  # a reused copy: the tests as they are now, and any source a stopped run left mutated put back
        shutil.copytree(ROOT / "tests", repo / "tests", dirs_exist_ok=True,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        for src in (ROOT / "urvm").rglob("*.py"):
            dst = repo / src.relative_to(ROOT)
            if not dst.exists() or dst.read_bytes() != src.read_bytes():
                shutil.copy2(src, dst)
    env = {"NUMBA_CACHE_DIR": str(workdir / "numba_cache"), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MPLBACKEND": "Agg"}
    if path in KERNELS:
        env["NUMBA_DISABLE_JIT"] = "1"
    target = repo / path
    original = (ROOT / path).read_text()
    logs = workdir / "logs"
    logs.mkdir(exist_ok=True)
    stem = path.replace("/", "_")
    options, _ = _split_args(tests)
    try:
        unparsed = mutated_source(path, -1)
        target.write_text(unparsed)
        trace_file = logs / f"{stem}.trace.json"
        outcome, seconds = _run_child(repo, tests, logs / f"{stem}.baseline.log", env, timeout=3600,
                                      trace=(target, trace_file) if order else None)
        result.baseline_s = seconds
        log(f"[{path}] baseline {outcome} in {seconds:.0f} s ({len(chosen)} of {len(all_mutants)} mutants)")
        if outcome != "survived":
            raise RuntimeError(f"{path}: the unmutated copy fails its tests, see {logs / (stem + '.baseline.log')}")
        trace = json.loads(trace_file.read_text()) if order else None
        if order:  # the sites' statements in the unparsed copy's lines (the same traversal, other line numbers)
            m = _Mutator(-1)
            m.visit(ast.parse(unparsed))
            spans = [site[5] for site in m.sites]
            if [site[2] for site in m.sites] != [mu.op for mu in all_mutants]:
                raise RuntimeError(f"{path}: the unparsed source has other mutation sites")
        limit = 4 * seconds + 60
        for index in chosen:
            mutant = all_mutants[index]
            run = tests
            if order:
                ordered = _test_order(spans[index], trace)
                if ordered is None and not run_unreached:
                    result.outcomes[index] = "unreached"
                    log(f"  {'unreached':9s} {0:5.0f} s  #{index} {mutant.id}  {mutant.before!r} -> {mutant.after!r}"
                        + (" (equivalent)" if equivalent_reason(mutant) else ""))
                    continue
                run = options + (ordered or trace["items"])
            target.write_text(mutated_source(path, index))
            outcome, seconds = _run_child(repo, run, logs / f"{stem}.{index}.log", env, timeout=limit)
            result.outcomes[index] = outcome
            mark = " (equivalent)" if outcome == "survived" and equivalent_reason(mutant) else ""
            log(f"  {outcome:9s} {seconds:5.0f} s  #{index} {mutant.id}  {mutant.before!r} -> {mutant.after!r}{mark}")
    finally:
        target.write_text(original)
    return result


def table_from_logs(paths, seed: int = 18) -> str:
    """The table of one or more runs' printed logs, a later log's outcome of a mutant replacing
    an earlier one (a first run, then ``--only`` reruns of its survivors with the new tests).
    The mutants are looked up by index in the modules as they are now: the logs must be of the
    current source (a logged id that no longer matches its index is an error)."""
    import re

    line = re.compile(r"^\s+(killed|survived|timeout|unreached)\s+\d+ s\s+#(\d+) (\S+?):(\d+):(\d+):")
    head = re.compile(r"^\[(\S+)\] baseline \w+ in \d+ s \((\d+) of (\d+) mutants\)")
    outcomes: dict[str, dict] = {}
    current: dict[str, list[Mutant]] = {}
    for path in paths:
        for text in Path(path).read_text().splitlines():
            if m := head.match(text):
                current.setdefault(m.group(1), mutants_of(m.group(1)))
            elif m := line.match(text):
                outcome, index, module, ln, col = m.groups()
                mutants = current.setdefault(module, mutants_of(module))
                mutant = mutants[int(index)]
                if (mutant.line, mutant.col) != (int(ln), int(col)):
                    raise RuntimeError(f"{path}: {text.strip()[:80]}... is not mutant #{index} of {module} as it is now")
                outcomes.setdefault(module, {})[mutant] = outcome
    rows = ["| module | mutants | run | killed | equivalent | survived | score | sampled |",
            "|---|---|---|---|---|---|---|---|"]
    left = []
    for module, out in outcomes.items():
        r = _row(module, len(current[module]), out)
        sampled = f"sample (seed {seed})" if r["sampled"] else "full"
        rows.append(f"| {module} | {r['of']} | {r['mutants']} | {r['killed']} | {r['equivalent']} | {r['survived']} "
                    f"| {r['score']:.0f} % | {sampled} |")
        left += r["survivors"]
    return "\n".join(rows) + ("\n\nsurvivors:\n" + "\n".join(left) if left else "")


def _log_line(text: str) -> None:
    """One line of the run's log in one write: the forked workers of ``--workers N`` share the
    stdout, and ``print`` writes the text and its newline apart (two workers' lines would then
    interleave and ``--table`` of the log would miss them)."""
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.mutation", description=__doc__.splitlines()[0])
    parser.add_argument("--module", action="append", help="a module path (repeatable); default: all of MODULES")
    parser.add_argument("--sample", type=int, default=None,
                        help="mutants per module (0: every mutant); default: PLAN's figure for each module")
    parser.add_argument("--seed", type=int, default=18)
    parser.add_argument("--only", type=str, default=None, help="comma-separated mutant indices (one --module)")
    parser.add_argument("--tests", nargs="+", default=None,
                        help="pytest arguments instead of the module's MODULES entry (e.g. one equality test)")
    parser.add_argument("--list", metavar="MODULE", help="print the mutants of MODULE and stop")
    parser.add_argument("--out", type=Path, default=None, help="write the JSON results here")
    parser.add_argument("--workdir", type=Path, default=None, help="where the copy lives (default: a temp dir)")
    parser.add_argument("--table", nargs="+", metavar="LOG", help="print the table of these runs' logs and stop")
    parser.add_argument("--check-equivalent", action="store_true",
                        help="check that every EQUIVALENTS entry names its mutants in the modules as they are now")
    parser.add_argument("--no-order", action="store_true",
                        help="no traced baseline: every mutant runs the module's tests in their order")
    parser.add_argument("--workers", type=int, default=1,
                        help="forked workers per module, each with its own copy and baseline (default 1)")
    parser.add_argument("--run-unreached", action="store_true",
                        help="run the mutants that no test executes too (instead of counting them unreached)")
    args = parser.parse_args(argv)
    if args.check_equivalent:
        problems = check_equivalents()
        for e in EQUIVALENTS:
            hits = [m for m in mutants_of(e.path) if e.matches(m)]
            print(f"{', '.join(f'#{m.index} {m.id}' for m in hits) or 'NO MUTANT'}  {e.before!r}: {e.reason}")
        print("\n".join(problems) or "every entry names its mutants")
        return 1 if problems else 0
    if args.table:
        print(table_from_logs(args.table, args.seed))
        return 0
    if args.list:
        for m in mutants_of(args.list):
            print(f"#{m.index:4d} {m.id}  {m.before!r} -> {m.after!r}")
        return 0
    modules = args.module or list(MODULES)
    only = [int(x) for x in args.only.split(",")] if args.only else None
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    _preload()
    workdir = args.workdir or Path(tempfile.mkdtemp(prefix="urvm-mutation-"))
    workdir.mkdir(parents=True, exist_ok=True)
    rows, survivors = [], []
    for path in modules:
        sample = args.sample if args.sample is not None else PLAN.get(path, 20)
        result = run_module_parallel(path, args.workers, sample=sample, seed=args.seed, workdir=workdir, only=only,
                                     tests=args.tests, log=_log_line, order=not args.no_order,
                                     run_unreached=args.run_unreached)
        row = result.row()
        rows.append(dict(row, outcomes={result.mutants[i].id: o for i, o in result.outcomes.items()}))
        survivors += row["survivors"]
        if args.out:
            args.out.write_text(json.dumps(dict(rows=rows, survivors=survivors, seed=args.seed), indent=1))
    print("\n| module | mutants | run | killed | equivalent | survived | score | sampled |\n|---|---|---|---|---|---|---|---|")
    for r in rows:
        sampled = f"sample (seed {args.seed})" if r["sampled"] else "full"
        print(f"| {r['module']} | {r['of']} | {r['mutants']} | {r['killed']} | {r['equivalent']} | {r['survived']} "
              f"| {r['score']} % | {sampled} |")
    if survivors:
        print("\nsurvivors:\n" + "\n".join(survivors))
    return 0 if all(r["score"] >= 85 for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
