"""All model back-ends of a run, built once per worker, and timed per episode.

The container is :class:`procompnav.backends.factory.Models` (one for the whole package); this
module builds it for a run's config and wraps it for an episode's timings.
"""

from __future__ import annotations

import dataclasses
import logging
from typing import Any

from procompnav.agents.timing import Timed, Timer
from procompnav.backends.config import SEAMS
from procompnav.backends.factory import Models, make_models

__all__ = ["COMPONENT_OF", "MODEL_SLOTS", "ModelBundle", "Models", "build_models", "timed"]

log = logging.getLogger(__name__)

# the seams of an agent, in the order the factory builds them
MODEL_SLOTS = SEAMS
# which timing component each seam's calls are added to (EpisodeRecord.timings)
COMPONENT_OF = {
    "detector": "detection",
    "captioner": "captioning",
    "proposer": "llm",
    "entailment": "nli",
    "text_embedder": "embedding",
    "image_embedder": "embedding",
    "value_scorer": "value",
    "reasoner": "llm",
    "verifier": "llm",
    "category_verifier": "llm",  # a VLM call: MLLM/LLM time in the App. I cost table
}


#: The old name of the run's model container; it is :class:`procompnav.backends.factory.Models`.
ModelBundle = Models


def timed(models: Models, timer: Timer) -> Models:
    """A copy of ``models`` whose members add their call times to ``timer`` (see :data:`COMPONENT_OF`)."""
    changes = {
        name: Timed(getattr(models, name), timer, COMPONENT_OF[name])
        for name in MODEL_SLOTS
        if getattr(models, name) is not None
    }
    return dataclasses.replace(models, **changes)


def build_models(cfg: Any) -> Models:
    """Build every back-end named in ``cfg.models`` through ``procompnav.backends.factory``.

    Call once per worker: real models load weights here. With ``user.kind = "vlm"`` the bundle
    also holds the user simulator's chat client (``models.remote.vlm``, else ``models.remote.llm``:
    the authors serve agent and user from one server, authors' code §0.1); with ``user.kind = "llm"``
    (the text user) the client of ``models.remote.llm``.

    Raises:
        ConfigError: an unknown back-end name.
        DependencyNotInstalled: a back-end's extra is missing (the message holds the pip command).
        BackendError: ``user.kind = "vlm"`` and no server answers at its ``base_url``.
    """
    bundle = make_models(cfg.models)
    user_kind = getattr(getattr(cfg, "user", None), "kind", None)
    if user_kind in ("vlm", "llm"):
        from procompnav.backends.remote.chat import ChatClient

        remote = cfg.models.remote
        # the text user ("llm") reads a description: the text LLM's server serves it
        text_user = user_kind == "llm"
        client = ChatClient(remote.llm if text_user else remote.vlm or remote.llm)
        bundle = dataclasses.replace(bundle, user_client=client)
        # a missing server stops the run here, not as an error answer to every question
        client.probe(setting="models.remote.llm" if text_user or not remote.vlm else "models.remote.vlm")
    return bundle
