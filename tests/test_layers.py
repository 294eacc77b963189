"""The layering rules, read from the source: imports point down, packages form no circle, core is pure.

Every ``import`` and ``from ... import`` statement counts, wherever it stands: at module level,
inside a function (a lazy import is still a dependency) and under ``if TYPE_CHECKING:`` (a type
is one too). A package's ``__init__`` runs when one of its modules is imported; that is not
followed here, so keep those light (lazy re-exports); the subprocess checks at the end keep the
heavy modules and the optional extras out of what really gets loaded.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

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

# The layers of docs/architecture.md, lowest first: a module may import its own layer and the ones below it. "sections"
# are the config dataclass modules of every package (``agents/config.py``, ``sim/prochouse/
# config.py``, ...: light, stdlib-only) and ``config`` is the run's Config composed of them, so
# that any layer may hold the whole run's configuration; core's section is part of core.
LAYER = {
    "errors": 0,
    "cfg": 0,
    "plugins": 0,
    "text": 0,
    "core": 0,
    "": 0,  # procompnav/__init__.py (lazy re-exports)
    "sections": 1,
    "config": 1,
    "sim": 2,
    "backends": 3,
    "users": 4,
    "perception": 4,
    "navigation": 4,
    "agents": 5,
    "eval": 6,
    "doctor": 6,
    "serve_llm": 6,
    "study": 6,
    "cli": 7,
    "__main__": 7,
}
# what a core module may import besides the standard library and its own package
CORE_MAY_IMPORT = ("numpy", "procompnav.core", "procompnav.cfg", "procompnav.errors")


def module_names(root: Path) -> dict[str, Path]:
    """Dotted name -> file of every module under ``root`` (the directory that holds the package)."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def imports_of(name: str, path: Path, known: set[str]) -> set[str]:
    """Every module ``name`` imports, anywhere in its file (``from a import b``: ``a.b`` if a module)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from the package, up level - 1
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join([*base, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            subs = {f"{target}.{alias.name}" for alias in node.names} & known
            out.update(subs or {target})
    return out


def node(module: str) -> str:
    """The layer graph's node of a module of procompnav: its package, or "sections" / "config"."""
    parts = module.split(".")[1:]
    if not parts:
        return ""
    if parts == ["config"]:
        return "config"
    if parts[-1] == "config" and parts[0] != "core" and len(parts) > 1:
        return "sections"
    return parts[0]


def package_graph(root: Path) -> dict[tuple[str, str], list[str]]:
    """(node, node it imports) -> the import statements behind the edge, as "module -> module"."""
    mods = module_names(root)
    known = set(mods)
    edges: dict[tuple[str, str], list[str]] = {}
    for name, path in mods.items():
        for target in imports_of(name, path, known):
            if target.split(".")[0] != "procompnav":
                continue
            if target not in known:  # ``import procompnav.x.Name`` does not exist; its module does
                target = target.rpartition(".")[0]
            a, b = node(name), node(target)
            if a != b:
                edges.setdefault((a, b), []).append(f"{name} -> {target}")
    return edges


def upward(edges: dict[tuple[str, str], list[str]]) -> list[str]:
    """Imports of a higher layer (or of a node the layers do not know)."""
    return [
        why
        for (a, b), whys in sorted(edges.items())
        for why in whys
        if b not in LAYER or a not in LAYER or LAYER[b] > LAYER[a]
    ]


def circles(edges: dict[tuple[str, str], list[str]]) -> list[list[str]]:
    """The strongly connected groups of more than one node (Tarjan), each sorted."""
    graph: dict[str, set[str]] = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def impure_core_imports(root: Path) -> list[str]:
    """Imports of a core module that are neither the standard library nor CORE_MAY_IMPORT."""
    mods = module_names(root)
    bad = []
    for name, path in mods.items():
        if not name.startswith("procompnav.core"):
            continue
        for target in sorted(imports_of(name, path, set(mods))):
            top = target.split(".")[0]
            if top in sys.stdlib_module_names or top == "__future__":
                continue
            if not any(target == ok or target.startswith(ok + ".") for ok in CORE_MAY_IMPORT):
                bad.append(f"{name} -> {target}")
    return bad


# --- the package ------------------------------------------------------------------------------
def test_the_walk_finds_the_package():
    mods = module_names(SRC)
    assert len(mods) > 150 and "procompnav.core.rcj" in mods
    assert {node(m) for m in mods} <= set(LAYER), {node(m) for m in mods} - set(LAYER)


def test_every_import_points_down():
    bad = upward(package_graph(SRC))
    assert bad == [], "imports of a higher layer:\n" + "\n".join(bad)


def test_no_packages_import_each_other():
    edges = package_graph(SRC)
    found = circles(edges)
    details = [
        f"{' <-> '.join(group)}: "
        + "; ".join(w for (a, b), ws in edges.items() if a in group and b in group for w in ws)
        for group in found
    ]
    assert found == [], "package circles:\n" + "\n".join(details)


def test_every_core_module_imports_only_the_standard_library_and_numpy():
    bad = impure_core_imports(SRC)
    assert bad == [], "core modules with other imports:\n" + "\n".join(bad)


def _imported_after(statement: str, names: list[str]) -> list[str]:
    code = f"import sys; {statement}; print(' '.join(n for n in {names!r} if n in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return out.stdout.split()


def test_core_loads_nothing_heavy():
    assert _imported_after("import procompnav.core", HEAVY) == []


def test_package_and_cli_load_no_optional_extra():
    assert _imported_after("import procompnav, procompnav.config, procompnav.cli", EXTRAS) == []


# --- the checks themselves, on a throwaway package in tmp_path (nothing is written into src/) --
def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    for rel, text in {"procompnav/__init__.py": "", **files}.items():
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return tmp_path


def test_the_checks_see_every_kind_of_import(tmp_path):
    root = _tree(
        tmp_path,
        {
            "procompnav/cfg.py": "",
            "procompnav/core/__init__.py": "",
            "procompnav/core/a.py": "def f():\n    import procompnav.agents.base\n",  # function level
            "procompnav/core/b.py": (
                "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from procompnav.eval import runner\n"
            ),
            "procompnav/core/c.py": "from . import a\nimport torch\n",  # relative; a heavy module
            "procompnav/agents/__init__.py": "",
            "procompnav/agents/base.py": "from procompnav.core import a\n",
            "procompnav/agents/config.py": "import procompnav.cfg\n",
            "procompnav/eval/__init__.py": "",
            "procompnav/eval/runner.py": "from procompnav.agents.base import X\n",
        },
    )
    edges = package_graph(root)
    assert sorted(upward(edges)) == [
        "procompnav.core.a -> procompnav.agents.base",
        "procompnav.core.b -> procompnav.eval.runner",
    ]
    assert circles(edges) == [["agents", "core", "eval"]]
    assert ("sections", "cfg") in edges  # a package's config module is a section
    assert impure_core_imports(root) == [
        "procompnav.core.a -> procompnav.agents.base",
        "procompnav.core.b -> procompnav.eval.runner",
        "procompnav.core.c -> torch",
    ]


def test_a_circle_within_one_layer_is_found(tmp_path):
    root = _tree(
        tmp_path,
        {
            "procompnav/backends/__init__.py": "",
            "procompnav/backends/x.py": "import procompnav.users.y\n",
            "procompnav/users/__init__.py": "",
            "procompnav/users/y.py": "from procompnav.backends import x\n",
        },
    )
    assert circles(package_graph(root)) == [["backends", "users"]]
