"""Worked examples (README "Extending"); importable as ``examples.*`` from the repository root."""
