"""Benchmarks that print figures: kernels (P1, P2), solve, scaling, MUMPS orderings."""
