"""Settings of one OpenAI-compatible chat-completions endpoint (vLLM, llama.cpp server, Ollama, APIs).

Also the ``llm`` attribute proposer's prompt options (:class:`ProposerOptions`, ``models.proposer: llm``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from procompnav.cfg import check_range, one_of, positive, ranged, validate
from procompnav.errors import ConfigError

__all__ = ["PROMPT_SET_NAMES", "ChatEndpointConfig", "ProposerOptions"]

#: the names of the prompt sets (backends/prompt_sets.py holds the sets; a test keeps the two equal)
PROMPT_SET_NAMES: tuple[str, ...] = ("paper", "small")


@dataclass(frozen=True)
class ChatEndpointConfig:
    """Where the LLM/VLM server is and how to sample from it.

    The API key itself is never part of the config (configs are written into episode records):
    only the *name* of the environment variable that holds it. A missing variable means "send no
    Authorization header", which is right for local vLLM / llama.cpp servers.

    Attributes:
        base_url: server root including the API prefix, e.g. ``http://localhost:8000/v1``.
        model: the model name the server expects in ``"model"``.
        api_key_env: name of the environment variable holding the API key.
        timeout_s: per-request timeout (connect, read and write), seconds.
        max_retries: retries after the first attempt on 429, 5xx, connection errors and timeouts.
        backoff_s: first retry delay; doubles each retry (exponential backoff).
        backoff_max_s: cap on one retry delay (also caps a server's ``Retry-After``).
        temperature: sampling temperature; 0 = greedy (paper: deterministic answers; the authors'
            MLLM client uses 0, their text-LLM client leaves the server default, authors' code §0.5).
        top_p: nucleus sampling mass (authors' code §0.5: 1).
        seed: sampling seed sent to the server (authors' code §0.5: 42).
        max_tokens: generation cap per call (authors' code §0.5: 2500).
        frequency_penalty: authors' code §0.5 MLLM client uses 0.6; 0 keeps greedy decoding unbiased.
        presence_penalty: authors' code §0.5 MLLM client uses 0.3; 0 by default for the same reason.
        jpeg_quality: JPEG quality of camera frames sent as data URLs (authors' code §0.5: 90).
        retry_temperature: sampling temperature of a re-ask after an unparseable reply, with seed
            ``seed + k`` for the k-th re-ask: a greedy re-ask of the same request repeats the same
            reply on a deterministic server. 0 = re-ask at ``temperature``.
        prompts: the prompt set of the text roles on this endpoint
            (:data:`~procompnav.backends.prompt_sets.PROMPT_SETS`): ``paper`` = the paper's prompts
            alone (App. H; for served large models); ``small`` = the same prompts after a system
            line and worked examples, for a small instruction-tuned model on a CPU.
    """

    # where the server is and how patiently to wait for it: they change how a run executes, not
    # what the model answers, so a run's identity leaves them out (eval/rundir.py; shards of one
    # run on servers at other ports merge, and a run resumes against a moved server)
    EXECUTION_FIELDS: ClassVar[tuple[str, ...]] = (
        "base_url",
        "api_key_env",
        "timeout_s",
        "max_retries",
        "backoff_s",
        "backoff_max_s",
    )

    base_url: str = "http://localhost:8000/v1"
    model: str = "Qwen/Qwen3-VL-8B-Instruct"  # paper Sec. 5.1: Qwen3-VL-8B as MLLM, LLM, user
    api_key_env: str = "OPENAI_API_KEY"
    timeout_s: float = positive(120.0)
    max_retries: int = ranged(3, 0, 20)
    backoff_s: float = ranged(1.0, 0.0)
    backoff_max_s: float = ranged(30.0, 0.0)
    temperature: float = ranged(0.0, 0.0, 2.0)
    top_p: float = ranged(1.0, 0.0, 1.0)  # authors' code §0.5
    seed: int | None = 42  # authors' code §0.5
    max_tokens: int = ranged(2500, 1)  # authors' code §0.5
    frequency_penalty: float = ranged(0.0, -2.0, 2.0)
    presence_penalty: float = ranged(0.0, -2.0, 2.0)
    jpeg_quality: int = ranged(90, 1, 100)  # authors' code §0.5: numpy frames as JPEG q90
    retry_temperature: float = ranged(0.7, 0.0, 2.0)
    prompts: str = one_of("paper", PROMPT_SET_NAMES)

    def __post_init__(self) -> None:
        validate(self, "")
        if not self.base_url.startswith(("http://", "https://")):
            raise ConfigError(
                f"base_url={self.base_url!r} must start with http:// or https:// "
                "(e.g. http://localhost:8000/v1)"
            )
        if not self.model:
            raise ConfigError("model must name the served model, e.g. 'Qwen/Qwen3-VL-8B-Instruct'")
        if not self.api_key_env.replace("_", "").isalnum():
            raise ConfigError(f"api_key_env={self.api_key_env!r} must be an environment variable name")


@dataclass(frozen=True)
class ProposerOptions:
    """``models.proposer = "llm"``: the prompt options of the LLM attribute proposer (paper App. H).

    Off = the paper's App. H wording; the authors' code adds two lines (§1.6).

    Attributes:
        do_not_use_line: append "DO NOT USE the following properties: [...]" with the attributes
            already asked (authors' code §1.6; the paper's prompt has no such line).
        at_most_line: append "... Extract at most 10 valid shared properties." (authors' code §1.6).
        max_attributes: cap on returned attributes (paper App. H / authors' code §1.6: 10).
    """

    name: ClassVar[str] = "llm"

    do_not_use_line: bool = False
    at_most_line: bool = False
    max_attributes: int = 10

    def __post_init__(self) -> None:
        check_range("max_attributes", self.max_attributes, 1, 100)
