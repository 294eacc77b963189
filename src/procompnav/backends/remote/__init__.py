"""Back-ends on an OpenAI-compatible chat-completions server (vLLM, llama.cpp, Ollama, hosted APIs).

The user simulators on this client (``VLMUser``, ``TextUser``) live in :mod:`procompnav.users.vlm`.
"""

from procompnav.backends.remote.chat import ChatClient, ChatResult, ChatStats, Image, image_data_url
from procompnav.backends.remote.config import ChatEndpointConfig
from procompnav.backends.remote.llm import (
    LLMAttributeProposer,
    LLMMatchingReasoner,
    LLMTextGoalVerifier,
    ProposerOptions,
    VLMCaptioner,
    VLMCategoryVerifier,
)
from procompnav.backends.remote.parsing import YesNo, parse_attribute_lines, parse_yes_no

__all__ = [
    "ChatClient",
    "ChatEndpointConfig",
    "ChatResult",
    "ChatStats",
    "Image",
    "LLMAttributeProposer",
    "LLMMatchingReasoner",
    "LLMTextGoalVerifier",
    "ProposerOptions",
    "VLMCaptioner",
    "VLMCategoryVerifier",
    "YesNo",
    "image_data_url",
    "parse_attribute_lines",
    "parse_yes_no",
]
