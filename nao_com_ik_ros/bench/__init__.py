"""Benchmarks and measurement tools: each module runnable with ``python -m``; they print
figures and assert nothing. ``make bench`` runs the solver, motion and node benchmarks."""
