"""The equivalent mutants of benchmarks/mutation.py still name the mutants they describe.

Each entry of ``EQUIVALENTS`` names its mutant by module, operator, mutated expression and a piece
of its source line (not by line number, which moves when the file changes). When the code of an
entry's line changes, the entry matches no mutant (or another count than it says), and its reason
must be checked again: this test says which (docs/develop.md, "Mutation testing")."""

from __future__ import annotations

from benchmarks.mutation import EQUIVALENTS, check_equivalents, mutants_of


def test_every_equivalent_entry_names_its_mutants():
    assert check_equivalents() == []


def test_an_entry_is_found_again_after_lines_move(tmp_path, monkeypatch):
    # the same function with two lines added above it: the entry still names the mutant, at its new line
    import benchmarks.mutation as mutation

    (tmp_path / "m.py").write_text("def wrap(x):\n    return (x + 3.14) % 6.28 - 3.14\n")
    monkeypatch.setattr(mutation, "ROOT", tmp_path)
    entry = mutation.Equivalent("m.py", "Add->Sub", "x + 3.14", "return (x + 3.14)", "a shift by 2 x 3.14")
    before = [m for m in mutants_of("m.py") if entry.matches(m)]
    (tmp_path / "m.py").write_text("import math\n\n\ndef wrap(x):\n    return (x + 3.14) % 6.28 - 3.14\n")
    after = [m for m in mutants_of("m.py") if entry.matches(m)]
    assert [m.line for m in before] == [2] and [m.line for m in after] == [5]
    assert len(EQUIVALENTS) > 0


def test_the_default_plan_names_every_module_and_no_more_mutants_than_it_has():
    # The default run (no --sample) takes PLAN's figure for each module of MODULES: a module added
    # to MODULES without a figure would silently get another share, a figure above the module's
    # count would promise a sample that is really the whole module.
    from benchmarks.mutation import MODULES, PLAN

    assert set(PLAN) == set(MODULES)
    for path, n in PLAN.items():
        assert n >= 0 and n < len(mutants_of(path)), (path, n)
