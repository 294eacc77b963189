"""One plug-in mechanism for every seam: plain tables of names, resolved lazily where a part is built.

Each seam has a table mapping a plain name to a ``"package.module:Name"`` string (a class or a
function). Wherever a name is accepted (a config field, a CLI flag, a dataset spec), such a
string of your own is accepted too: ``agent.name=my_pkg.agents:MyAgent``. Nothing is imported
or registered when this module (or a table) is read; :func:`load` imports the named object only
where the part is built, i.e. in the worker process, so a plug-in works in spawned workers
(``--workers N``) and on a Ray cluster without any registration step.

Tables, and what the object a name resolves to is called with:

* ``agent`` (:data:`AGENTS`): a class, ``Class(cfg)`` with the run's ``Config``.
* ``user`` (:data:`USERS`): ``factory(user_cfg, episode, simulator, models=..., rng=..., client=...)``.
* ``dataset kind`` (:data:`DATASET_KINDS`): for a spec ``"<kind>:<rest>"``,
  ``loader(rest, episodes_dir=..., cache_dir=..., config=sim_cfg)`` returning a
  :class:`~procompnav.sim.datasets.Dataset`; a plug-in is written ``"pkg.module:loader:<rest>"``.
* ``simulator`` (:data:`SIMULATORS`): named by a dataset's ``simulator``;
  ``factory(sim_cfg, dataset)`` returning a :class:`~procompnav.sim.types.Simulator`.
* ``models.<seam>`` (:data:`MODELS`): a model class per seam, built by
  :mod:`procompnav.backends.factory` (``Class.from_models_config(cfg, seed)`` or ``Class()``).

docs/extending.md has a worked example of each (``examples/plugins/``).

Example:
    >>> resolve("agent", "pooled")
    'procompnav.agents.pooled:PooledMatchingAgent'
    >>> resolve("agent", "my_pkg.agents:MyAgent")
    'my_pkg.agents:MyAgent'
    >>> check("user", "wizard")
    Traceback (most recent call last):
    ...
    procompnav.errors.UnknownPlugin: unknown user 'wizard'; choose one of ['oracle', 'vlm', 'human', 'llm'] or write 'package.module:Name'
"""

from __future__ import annotations

import importlib
import os
import re
import sys
from collections.abc import Mapping
from typing import Any

from procompnav.errors import DependencyNotInstalled, PluginImportError, UnknownPlugin

__all__ = [
    "AGENTS",
    "DATASET_KINDS",
    "MODELS",
    "SIMULATORS",
    "TABLES",
    "USERS",
    "check",
    "choices",
    "is_path",
    "load",
    "load_path",
    "resolve",
    "split_dataset_spec",
]

#: ``agent.name`` / ``--agent``: the paper's method and its baselines (paper Sec. 5.1).
AGENTS: dict[str, str] = {
    "procompnav": "procompnav.agents.procompnav:ProCompNavAgent",
    "aiuta": "procompnav.agents.aiuta:AiutaAgent",
    "pooled": "procompnav.agents.pooled:PooledMatchingAgent",
    "first-detection": "procompnav.agents.first_detection:FirstDetectionAgent",
}

#: ``user.kind`` / ``--user``: who answers the agent's questions.
USERS: dict[str, str] = {
    # answers from the scene graph's ground truth (embedded world default)
    "oracle": "procompnav.users:build_oracle_user",
    # an MLLM that looks at the rendered target image (paper Sec. 5.1, authors' code §4.1)
    "vlm": "procompnav.users:build_vlm_user",
    # a person at a terminal
    "human": "procompnav.users:build_human_user",
    # a text LLM that reads the target's ground-truth description instead of seeing its image
    "llm": "procompnav.users:build_llm_user",
}

#: the ``<kind>`` of a dataset spec ``"<kind>:<rest>"`` (``--dataset``).
DATASET_KINDS: dict[str, str] = {
    "prochouse": "procompnav.sim.datasets:load_prochouse",  # generated splits (cached)
    "coin": "procompnav.sim.habitat.datasets:load_coin",  # CoIN-Bench files (paper Sec. 5.1)
    "textnav": "procompnav.sim.habitat.datasets:load_textnav",  # TextNav files (paper Sec. 5.1)
}

#: a dataset's ``simulator``: what plays its episodes.
SIMULATORS: dict[str, str] = {
    "prochouse": "procompnav.sim.prochouse.simulator:build_prochouse_simulator",
    "habitat": "procompnav.sim.habitat.adapter:build_habitat_simulator",  # needs habitat-sim
}

#: ``models.<seam>``: seam → name → model class. The paper configuration (Sec. 5.1) is
#: ``zero_shot`` / ``vlm`` / ``llm`` / ``nli`` / ``minilm`` / ``dinov2`` / ``itm``.
MODELS: dict[str, dict[str, str]] = {
    "detector": {
        "ground_truth": "procompnav.backends.offline.detector:GroundTruthDetector",
        "zero_shot": "procompnav.backends.hf.detector:ZeroShotDetector",
    },
    "captioner": {
        "scene_graph": "procompnav.backends.offline.captioner:SceneGraphCaptioner",
        "vlm": "procompnav.backends.remote.llm:VLMCaptioner",
    },
    "proposer": {
        "offline": "procompnav.backends.offline.proposer:OfflineAttributeProposer",
        "llm": "procompnav.backends.remote.llm:LLMAttributeProposer",
    },
    "entailment": {
        "offline": "procompnav.backends.offline.entailment:FactEntailmentModel",
        "nli": "procompnav.backends.hf.nli:TransformersNLI",
    },
    "text_embedder": {
        "hashing": "procompnav.backends.offline.embedders:HashingTextEmbedder",
        "wordllama": "procompnav.backends.offline.embedders:WordLlamaEmbedder",
        "minilm": "procompnav.backends.hf.embedders:SentenceTransformerEmbedder",
    },
    "image_embedder": {
        "color_layout": "procompnav.backends.offline.embedders:ColorLayoutImageEmbedder",
        "dinov2": "procompnav.backends.hf.embedders:DinoV2Embedder",
    },
    "value_scorer": {
        "none": "",  # no image-text matching: the explorer ranks frontiers without a value map
        "itm": "procompnav.backends.hf.value:ITMValueScorer",  # BLIP-2 ITM (authors' code §3.2)
        "clip": "procompnav.backends.hf.value:ITMValueScorer",  # same class, CLIP model (kind="clip")
    },
    "reasoner": {
        "offline": "procompnav.backends.offline.reasoner:OfflineMatchingReasoner",
        "llm": "procompnav.backends.remote.llm:LLMMatchingReasoner",
    },
    "verifier": {
        "offline": "procompnav.backends.offline.verifier:OfflineTextGoalVerifier",
        "llm": "procompnav.backends.remote.llm:LLMTextGoalVerifier",
    },
    # the optional pool candidate check (pool.verification.category_check; not in the paper)
    "category_verifier": {
        "offline": "procompnav.backends.offline.category:OfflineCategoryVerifier",
        "vlm": "procompnav.backends.remote.llm:VLMCategoryVerifier",
    },
}

#: every table by the name errors and the CLI use.
TABLES: dict[str, Mapping[str, str]] = {
    "agent": AGENTS,
    "user": USERS,
    "dataset kind": DATASET_KINDS,
    "simulator": SIMULATORS,
    **{f"models.{seam}": names for seam, names in MODELS.items()},
}

_NAME = r"[A-Za-z_]\w*"
_PATH = re.compile(rf"^{_NAME}(\.{_NAME})*:{_NAME}(\.{_NAME})*$")
_SPEC_PLUGIN = re.compile(rf"^({_NAME}(?:\.{_NAME})*:{_NAME}):(.*)$", re.DOTALL)
_PATH_HINT = "'package.module:Name'"

# the optional packages behind built-in entries, by extra (for the pip hint)
_EXTRA_OF_MODULE = {
    "torch": "models",
    "transformers": "models",
    "sentence_transformers": "models",
    "httpx": "llm",
    "openai": "llm",
    "wordllama": "wordllama",
    "tokenizers": "wordllama",
    "safetensors": "wordllama",
    "habitat_sim": "habitat",
}


def _table(table: str) -> Mapping[str, str]:
    if table not in TABLES:
        raise UnknownPlugin(table="plug-in table", name=table, known=list(TABLES))
    return TABLES[table]


def is_path(value: object) -> bool:
    """Whether ``value`` is written as a ``"package.module:Name"`` path (not a table name)."""
    return isinstance(value, str) and ":" in value


def choices(table: str) -> list[str]:
    """The plain names of ``table``, in table order (e.g. for a CLI's help)."""
    return list(_table(table))


def check(table: str, value: object, field: str = "") -> None:
    """Accept a name of ``table`` or a well-formed ``"package.module:Name"``; nothing is imported.

    Args:
        table: a key of :data:`TABLES`.
        value: the name given.
        field: the config field it was given for (``"user.kind"``), for the message.

    Raises:
        UnknownPlugin: ``value`` is neither; the message names the field, the table and its names.
    """
    names = _table(table)
    if isinstance(value, str) and (value in names or _PATH.match(value)):
        return
    raise UnknownPlugin(table=table, name=value, known=list(names), malformed=is_path(value), field=field)


def resolve(table: str, value: str) -> str:
    """The ``"module:Name"`` path of ``value`` in ``table`` (a path is returned as it is).

    Raises:
        UnknownPlugin: see :func:`check`.
    """
    check(table, value)
    return value if is_path(value) else _table(table)[value]


def _import_module(name: str) -> Any:
    """``importlib.import_module``, then once more with the current directory on the path.

    ``python -m`` and scripts put the working directory on ``sys.path``; the ``procompnav``
    console script does not, so ``my_models:MyNLI`` next to the user would not be found. The
    directory is appended (it never shadows an installed package).
    """
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        cwd = os.getcwd()
        top = name.split(".")[0]
        if exc.name != top or cwd in sys.path or "" in sys.path:
            raise
        sys.path.append(cwd)
        return importlib.import_module(name)


def load(table: str, value: str) -> Any:
    """Import the object ``value`` names in ``table`` (a table name or a ``"module:Name"``).

    Raises:
        UnknownPlugin: ``value`` is neither a name of ``table`` nor a well-formed path.
        DependencyNotInstalled: a built-in entry needs an optional package that is not
            installed; the message says which extra to install.
        PluginImportError: the module does not import (also when its own code raises as it
            loads), or has no such attribute.
    """
    return load_path(resolve(table, value), table)


def load_path(path: str, table: str = "plug-in") -> Any:
    """Import the object a ``"package.module:Name"`` path names (``table`` names it in errors).

    Raises:
        UnknownPlugin: ``path`` is not a well-formed path.
        DependencyNotInstalled: see :func:`load`.
        PluginImportError: see :func:`load`.
    """
    if not _PATH.match(path):
        raise UnknownPlugin(table=table, name=path, known=[], malformed=True)
    module_name, _, attr = path.partition(":")
    try:
        module = _import_module(module_name)
    except DependencyNotInstalled:
        raise
    except ImportError as exc:
        missing = (exc.name or module_name).split(".")[0]
        if module_name.startswith("procompnav.") and missing != "procompnav":
            extra = _EXTRA_OF_MODULE.get(missing, "models")
            raise DependencyNotInstalled(
                f"{path} needs the optional package '{missing}', which is not installed. "
                f'Install it with: pip install "procompnav[{extra}]"'
            ) from exc
        raise PluginImportError(table, path, f"cannot import module {module_name!r}: {exc}") from exc
    except Exception as exc:  # a plug-in whose own code fails as it loads: one line, not a traceback
        first = str(exc).splitlines()[0] if str(exc) else ""
        raise PluginImportError(
            table, path, f"importing module {module_name!r} failed: {type(exc).__name__}: {first}"
        ) from exc
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise PluginImportError(table, path, f"module {module_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    return obj


def split_dataset_spec(spec: str) -> tuple[str, str]:
    """``"<kind>:<rest>"`` → ``(kind, rest)``; a plug-in ``"pkg.module:loader:<rest>"`` → ``("pkg.module:loader", rest)``.

    A name of :data:`DATASET_KINDS` wins over the plug-in reading (``"coin:val_seen"`` is the
    ``coin`` kind, never a module ``coin``).

    Raises:
        UnknownPlugin: the spec has no ``":"``, or its kind is unknown.
    """
    kind, sep, rest = spec.partition(":")
    if sep and kind in DATASET_KINDS:
        return kind, rest
    match = _SPEC_PLUGIN.match(spec)
    if match:
        return match.group(1), match.group(2)
    raise UnknownPlugin(table="dataset kind", name=kind if sep else spec, known=list(DATASET_KINDS))
