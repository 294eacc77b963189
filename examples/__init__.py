"""Worked examples (docs/extending.md); importable as ``examples.*`` from the repository root."""
