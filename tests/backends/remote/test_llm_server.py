"""The remote roles against a real server: llama-cpp-python with SmolLM2-135M-Instruct on loopback.

Marked ``llm_server``; skipped (with the reason) when ``llama_cpp`` or the model package is not
installed (``bash scripts/setup local-llm``), unless ``PROCOMPNAV_REQUIRE_LLM=1`` (set by
``.ci/run``): then a missing package fails the tests, so CI cannot pass without the real path.
The server starts once per session on a free loopback port; the crash test starts its own. A
135M model's answers are not checked for being right, only for being handled as the client
promises: parsed, or recorded as an error; and for the chat template being the model's own.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest

pytest.importorskip("httpx")

from procompnav.backends import prompts as prompts_module  # noqa: E402
from procompnav.backends.remote import (  # noqa: E402
    ChatClient,
    ChatEndpointConfig,
    LLMAttributeProposer,
    LLMMatchingReasoner,
    LLMTextGoalVerifier,
    parse_yes_no,
)
from procompnav.backends.remote.gguf import chat_template  # noqa: E402
from procompnav.backends.remote.llama_server import (  # noqa: E402
    LlamaServer,
    LlamaServerConfig,
    default_model_path,
    endpoint_overrides,
    llama_cpp_available,
    server_command,
)
from procompnav.core.types import Question  # noqa: E402
from procompnav.errors import BackendError, BackendTimeout, DependencyNotInstalled, MalformedResponse  # noqa: E402
from procompnav.users.vlm import TextUser  # noqa: E402

pytestmark = pytest.mark.llm_server

TEST_MAX_TOKENS = 48  # short replies keep the suite in minutes on a CPU
YES_NO_PROMPT = (
    "Is the sky blue on a clear day? Answer strictly with 'yes' or 'no'. Do not say anything else."
)


def _missing(reason: str) -> None:
    """Skip, or fail where the real server is required (CI sets ``PROCOMPNAV_REQUIRE_LLM=1``)."""
    if os.environ.get("PROCOMPNAV_REQUIRE_LLM") == "1":
        pytest.fail(f"PROCOMPNAV_REQUIRE_LLM=1 but {reason}", pytrace=False)
    pytest.skip(reason)


def _model() -> Path:
    if not llama_cpp_available():
        _missing('llama_cpp is not importable: pip install "procompnav[local-llm]"')
    try:
        return default_model_path()
    except DependencyNotInstalled as exc:
        _missing(str(exc))
        raise  # unreachable: _missing skips or fails


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory):
    _model()  # skips (or fails under PROCOMPNAV_REQUIRE_LLM=1) without llama_cpp or the model
    log = tmp_path_factory.mktemp("llama") / "server.log"
    with LlamaServer(LlamaServerConfig(), log_path=log) as srv:  # the default: the packaged SmolLM2
        yield srv


def _client(server: LlamaServer, **cfg) -> ChatClient:
    settings = dict(
        base_url=server.base_url,
        model=server.config.model_alias,
        max_tokens=TEST_MAX_TOKENS,
        backoff_s=0.05,
        max_retries=1,
        timeout_s=600.0,  # a busy 2-core CI machine: llama-cpp-python's logprobs take seconds
        prompts="small",
    )
    settings.update(cfg)
    return ChatClient(ChatEndpointConfig(**settings))


def test_server_lists_its_model_on_loopback(server):
    import httpx

    assert server.base_url.startswith("http://127.0.0.1:") and server.alive()
    models = httpx.get(server.base_url + "/models", timeout=10).json()
    assert [m["id"] for m in models["data"]] == ["smollm2-135m-instruct"]
    # no --chat_format: the server formats chats with the GGUF's own template
    assert "--chat_format" not in server_command(server.config)


def test_the_packaged_gguf_is_smollm2_instruct_with_its_chatml_template():
    """Why serve-llm names no chat format: the shipped GGUF is instruction-tuned and has its template."""
    path = _model()
    import llama_cpp

    meta = llama_cpp.Llama(model_path=str(path), vocab_only=True, verbose=False).metadata
    assert meta["general.basename"] == "smollm2" and meta["general.size_label"] == "135M"
    assert meta["general.finetune"]  # an instruction-tuned export names its finetune
    template = meta["tokenizer.chat_template"]
    assert "<|im_start|>" in template and "<|im_end|>" in template  # ChatML
    assert chat_template(path) == template  # our reader agrees with llama.cpp's


def test_the_small_prompt_set_gets_a_labelled_first_token(server):
    """With its own template and the worked examples the model answers yes/no in its first token."""
    with _client(server) as client:
        verifier = LLMTextGoalVerifier(client, parse_retries=0)
        result = client.complete(
            prompts_module.TEXT_GOAL_MATCHING.format(
                category="cabinet",
                reference_description="a red cabinet next to a lamp",
                candidate_description="A red cabinet. A lamp is next to it.",
            ),
            system=verifier.prompts.verifier.system,
            shots=verifier.prompts.verifier.shots,
            max_tokens=4,
            top_logprobs=20,
        )
    parsed = parse_yes_no(result.text, result.top_logprobs)
    assert parsed.source == "logprobs" and parsed.value is not None, result


def test_first_token_logprobs_and_usage_are_parsed(server):
    with _client(server) as client:
        result = client.complete(YES_NO_PROMPT, max_tokens=4, top_logprobs=5)
    top = result.top_logprobs
    assert top is not None and 1 <= len(top) <= 5
    assert all(isinstance(tok, str) and lp <= 1e-6 and math.isfinite(lp) for tok, lp in top)
    assert [lp for _, lp in top] == sorted((lp for _, lp in top), reverse=True)
    assert sum(math.exp(lp) for _, lp in top) <= 1.0 + 1e-4  # a distribution's top-5
    assert result.usage_reported and result.prompt_tokens > 10
    assert 1 <= result.completion_tokens <= 4
    assert result.finish_reason in ("stop", "length")
    parsed = parse_yes_no(result.text, result.top_logprobs)
    if parsed.source == "logprobs":
        assert parsed.p_yes is not None and 0.0 <= parsed.p_yes <= 1.0


def test_text_user_rl_is_the_servers_completion_tokens(server):
    question = Question(text="Is it red?", kind="yes_no", category="cabinet", attribute="red color")
    with _client(server) as client:
        user = TextUser(
            client, "The cabinet is red, rectangular and wooden. A lamp stands next to it.", parse_retries=0
        )
        answer = user.answer(question)
        stats = client.stats
    if answer.value is None:  # undecidable after the re-asks: an error, never a yes, no RL
        assert answer.error and answer.tokens == 0
    else:
        assert answer.error is None and answer.tokens >= 1
        if stats.calls == 1:  # the accepted reply was the only one: RL = its usage
            assert answer.tokens == stats.completion_tokens


def test_roles_parse_or_raise_never_guess(server):
    with _client(server) as client:
        attrs = LLMAttributeProposer(client).propose(
            ["The cabinet is red and wooden. A lamp is next to it.", "The cabinet is red and metal."],
            "cabinet",
            ["red"],
        )
        assert isinstance(attrs, list) and len(attrs) <= 10 and "red" not in attrs
        assert all(isinstance(a, str) and a == a.lower() and len(a.split()) <= 10 for a in attrs)
        verifier = LLMTextGoalVerifier(client, parse_retries=0)
        try:
            decided = verifier.verify("a red cabinet next to a lamp", "a red cabinet", "cabinet")
        except MalformedResponse as exc:
            assert exc.raw is not None
        else:
            assert isinstance(decided, bool)
            assert verifier.last_p_yes is None or 0.0 <= verifier.last_p_yes <= 1.0
        reasoner = LLMMatchingReasoner(client, parse_retries=0)
        try:
            score = reasoner.score("a red cabinet", "It is red.", "cabinet")
        except MalformedResponse:
            pass
        else:
            assert -1.0 <= score <= 10.0


def test_a_slow_reply_times_out_as_a_typed_error(server):
    with _client(server, timeout_s=0.05, max_retries=0) as client, pytest.raises(BackendTimeout):
        client.complete("Write a long story about a cabinet.", max_tokens=16)


def _eval_overrides(base_url: str, alias: str) -> list[str]:
    return [
        *endpoint_overrides(base_url, alias, TEST_MAX_TOKENS),
        "models.remote.llm.timeout_s=600",
        "models.remote.llm.max_retries=1",
        "models.remote.llm.backoff_s=0.05",
    ]


def test_the_llm_proposer_runs_an_episode_end_to_end(server, tmp_path, monkeypatch):
    from procompnav.config import load_config
    from procompnav.eval.runner import evaluate

    monkeypatch.setenv("PROCOMPNAV_CACHE", os.environ.get("PROCOMPNAV_CACHE", str(tmp_path / "cache")))
    cfg = load_config(
        None,
        [
            *_eval_overrides(server.base_url, server.config.model_alias),
            "models.proposer=llm",
        ],
    )
    out = tmp_path / "run"
    summary = evaluate(cfg, "prochouse:val_seen", "procompnav", out, episodes=1, workers=1, progress=False)
    (record,) = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert summary.episodes == 1
    assert record["termination"] != "error" or record["error"]
    if record["error"]:  # a reply that could not be parsed is recorded as a typed error
        assert "MalformedResponse" in record["error"] or "BackendError" in record["error"]


def test_a_server_killed_mid_episode_is_an_error_record_and_the_run_goes_on(tmp_path, monkeypatch):
    from procompnav.config import load_config
    from procompnav.eval.runner import evaluate

    model = _model()
    monkeypatch.setenv("PROCOMPNAV_CACHE", os.environ.get("PROCOMPNAV_CACHE", str(tmp_path / "cache")))
    srv = LlamaServer(LlamaServerConfig(model_path=str(model)), log_path=tmp_path / "server.log").start()
    assert srv.config.model_alias == model.stem  # a file path is served under its stem
    calls = []
    real_complete = ChatClient.complete

    def complete_then_crash(self, *args, **kwargs):
        result = real_complete(self, *args, **kwargs)
        calls.append(result)
        srv.kill()  # the server dies right after its first answer, mid-episode
        return result

    monkeypatch.setattr(ChatClient, "complete", complete_then_crash)
    try:
        cfg = load_config(
            None, [*_eval_overrides(srv.base_url, srv.config.model_alias), "models.proposer=llm"]
        )
        out = tmp_path / "run"
        summary = evaluate(
            cfg, "prochouse:val_seen", "procompnav", out, episodes=2, workers=1, progress=False
        )
    finally:
        srv.stop()
    records = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert len(records) == 2 and summary.episodes == 2  # the run went on after the crash
    assert len(calls) == 1 and not srv.alive()
    failed = [r for r in records if r["error"]]
    assert failed and summary.errors == len(failed)
    assert all("BackendError" in r["error"] and "failed after 2 attempt(s)" in r["error"] for r in failed)
    assert all(r["termination"] == "error" and not r["success"] for r in failed)
    with pytest.raises(BackendError):  # and nothing answers any more
        real_complete(_client(srv), "hello", max_tokens=2)
