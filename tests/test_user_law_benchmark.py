"""The user-law benchmark (pydem_edu/benchmarks/user_law.py) runs and reports its figures (not its speed:
the targets are read off its output, docs/performance.md, never asserted in a timed test)."""

from __future__ import annotations

from pydem_edu.benchmarks import user_law


def test_the_user_law_benchmark_measures_a_compiled_copy_beside_the_built_in(capsys):
    figures = user_law.run(side=4, steps=20, repeats=1)
    assert figures["kernel"] == "compiled"  # the user's copy ran in the compiled loop, not NumPy
    assert figures["N"] == 16 and figures["first_compile_s"] > 0.0 and figures["second_process_s"] > 0.0
    assert figures["ratio"] > 0.0 and len(figures["rates"]["bench_user_cr"]) == 1
    printed = capsys.readouterr().out
    for part in ("first compile", "second process", "ratio", "target >= 0.9"):
        assert part in printed
