import subprocess
import sys

import procompnav.core as core

HEAVY = [
    "scipy",
    "sklearn",
    "torch",
    "transformers",
    "PIL",
    "moderngl",
    "matplotlib",
    "httpx",
    "openai",
    "habitat_sim",
    "yaml",
]


def test_core_import_pulls_in_no_heavy_module():
    code = f"import sys, procompnav.core; print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == []


def test_public_api_is_exported():
    assert len(core.__all__) == len(set(core.__all__))
    for name in core.__all__:
        assert getattr(core, name) is not None, name
    for name in ("core_set", "entailment_score", "RecursiveComparativeJudgment", "pre_prune", "TextNavRCJ"):
        assert name in core.__all__
