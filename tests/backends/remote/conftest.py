"""A scripted OpenAI-compatible server on httpx.MockTransport for the remote back-end tests."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any

import pytest

httpx = pytest.importorskip("httpx")

from procompnav.backends.remote import ChatClient, ChatEndpointConfig  # noqa: E402


def completion(
    text: str,
    top: list[tuple[str, float]] | None = None,
    completion_tokens: int | None = 2,
    prompt_tokens: int = 50,
) -> dict[str, Any]:
    """A chat-completions body; ``top`` = first-token (token, probability) alternatives."""
    choice: dict[str, Any] = {
        "index": 0,
        "message": {"role": "assistant", "content": text},
        "finish_reason": "stop",
    }
    if top is not None:
        choice["logprobs"] = {
            "content": [
                {
                    "token": top[0][0],
                    "logprob": math.log(top[0][1]),
                    "top_logprobs": [{"token": t, "logprob": math.log(p)} for t, p in top],
                }
            ]
        }
    body: dict[str, Any] = {"id": "x", "object": "chat.completion", "choices": [choice]}
    if completion_tokens is not None:
        body["usage"] = {
            "prompt_tokens": prompt_tokens,
            "completion_tokens": completion_tokens,
            "total_tokens": prompt_tokens + completion_tokens,
        }
    return body


class Script:
    """Replies in order; each item is a dict (200 JSON), an int (status), an exception, or a Response."""

    def __init__(self, *replies: Any) -> None:
        self.replies = list(replies)
        self.requests: list[httpx.Request] = []

    @property
    def bodies(self) -> list[dict[str, Any]]:
        return [json.loads(r.content) for r in self.requests]

    def __call__(self, request: httpx.Request) -> httpx.Response:
        self.requests.append(request)
        if not self.replies:
            raise AssertionError("the client sent more requests than scripted")
        reply = self.replies.pop(0)
        if isinstance(reply, Exception):
            raise reply
        if isinstance(reply, httpx.Response):
            return reply
        if isinstance(reply, int):
            return httpx.Response(reply, text="server error")
        if isinstance(reply, str):
            return httpx.Response(200, text=reply)
        return httpx.Response(200, json=reply)


@pytest.fixture(name="completion")
def completion_fixture() -> Callable[..., dict[str, Any]]:
    """The :func:`completion` body builder."""
    return completion


@pytest.fixture
def make_client() -> Callable[..., tuple[ChatClient, Script, list[float]]]:
    """Build a ChatClient over a scripted transport; returns (client, script, recorded sleeps)."""

    def build(
        *replies: Any, environ: dict[str, str] | None = None, **cfg: Any
    ) -> tuple[ChatClient, Script, list[float]]:
        script = Script(*replies)
        sleeps: list[float] = []
        config = ChatEndpointConfig(base_url="http://llm.test/v1", model="qwen3-vl-8b", backoff_s=0.01, **cfg)
        http = httpx.Client(transport=httpx.MockTransport(script))
        client = ChatClient(config, http_client=http, sleep=sleeps.append, environ=environ or {})
        return client, script, sleeps

    return build
