"""The layering rules: core imports nothing heavy; the base package imports no optional extra."""

import subprocess
import sys
from pathlib import Path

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


# The layers of docs/architecture.md, lowest first: a module may import its own layer and the ones below it.
# cfg and errors sit under everything; config (the whole run's Config) composes every package's
# section, eval's included, so it sits with eval: only eval and cli may load it.
LAYER = {
    "core": 0,
    "cfg": 0,
    "errors": 0,
    "plugins": 0,
    "sim": 1,
    "backends": 2,
    "users": 2,
    "perception": 3,
    "navigation": 3,
    "agents": 4,
    "config": 6,
    "eval": 6,
    "doctor": 6,
    "serve_llm": 6,
    "study": 6,
    "cli": 7,
    "__main__": 7,
}


def _modules() -> list[str]:
    import procompnav

    root = Path(procompnav.__file__).parent
    names = []
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if parts and parts[0] in LAYER:
            names.append(".".join(["procompnav", *parts]))
    return names


def _higher_layers_loaded(*modules: str) -> list[str]:
    """The higher layers that importing ``modules`` (all of one layer) in a fresh interpreter loads."""
    code = (
        "import sys, importlib\n"
        "for name in sys.argv[1:]: importlib.import_module(name)\n"
        "print(' '.join(m for m in sys.modules if m.startswith('procompnav.')))"
    )
    out = subprocess.run([sys.executable, "-c", code, *modules], capture_output=True, text=True, check=True)
    own = max(LAYER[m.split(".")[1]] for m in modules)
    return sorted({m.split(".")[1] for m in out.stdout.split() if LAYER.get(m.split(".")[1], -1) > own})


def test_every_module_loads_no_module_of_a_higher_layer():
    by_package: dict[str, list[str]] = {}
    for m in _modules():
        by_package.setdefault(m.split(".")[1], []).append(m)
    by_package.pop("cli", None), by_package.pop("__main__", None)
    assert sum(map(len, by_package.values())) > 100  # the walk found the package
    # one fresh interpreter per package: its modules are one layer, so whatever any of them loads
    # above that layer is a violation (the message names the package; import its modules one by
    # one to find the culprit)
    bad = {pkg: v for pkg, mods in by_package.items() if (v := _higher_layers_loaded(*mods))}
    assert bad == {}, "packages importing a higher layer: " + ", ".join(f"{p} -> {v}" for p, v in bad.items())


def test_the_layer_check_fails_when_a_higher_import_is_added(tmp_path):
    # a throwaway module in the core layer that imports the agents: the check must see it
    import procompnav.core

    probe = Path(procompnav.core.__file__).parent / "_layer_probe_tmp.py"
    probe.write_text("import procompnav.agents.base\n")
    try:
        assert "agents" in _higher_layers_loaded("procompnav.core._layer_probe_tmp")
    finally:
        probe.unlink()
