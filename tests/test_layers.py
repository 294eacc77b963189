"""The layering rules: core imports nothing heavy; the base package imports no optional extra."""

import subprocess
import sys

HEAVY = [
    "torch",
    "transformers",
    "sentence_transformers",
    "openai",
    "httpx",
    "habitat_sim",
    "ray",
    "scipy",
    "sklearn",
    "PIL",
    "moderngl",
    "matplotlib",
    "yaml",
    "gymnasium",
]
EXTRAS = ["torch", "transformers", "sentence_transformers", "openai", "httpx", "habitat_sim", "ray"]


def _imported_after(statement: str, names: list[str]) -> list[str]:
    code = f"import sys; {statement}; print(' '.join(n for n in {names!r} if n in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return out.stdout.split()


def test_core_imports_only_stdlib_and_numpy():
    assert _imported_after("import procompnav.core", HEAVY) == []


def test_package_and_cli_import_no_optional_extra():
    assert _imported_after("import procompnav, procompnav.config, procompnav.cli", EXTRAS) == []
