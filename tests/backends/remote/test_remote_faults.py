"""The chat client against a real fault-injecting HTTP server on loopback (issue 18).

The server runs in a thread on 127.0.0.1 and answers each request with the next scripted fault:
bad JSON, a completion without choices, a reply dripped a few bytes at a time, a 401 whose body
echoes the API key. Every request loop is bounded by ``max_retries``.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import pytest

pytest.importorskip("httpx")

from procompnav.backends.remote import ChatClient, ChatEndpointConfig  # noqa: E402
from procompnav.errors import BackendError, BackendTimeout, MalformedResponse  # noqa: E402
from procompnav.users.vlm import VLMUser  # noqa: E402

SECRET = "sk-loopback-SECRET-4242"


def _completion(text: str) -> bytes:
    body = {
        "id": "x",
        "object": "chat.completion",
        "choices": [{"index": 0, "message": {"role": "assistant", "content": text}, "finish_reason": "stop"}],
        "usage": {"prompt_tokens": 5, "completion_tokens": 1, "total_tokens": 6},
    }
    return json.dumps(body).encode()


class FaultServer(ThreadingHTTPServer):
    """Answers POSTs with ``script`` items in order: ``(status, body bytes, drip seconds per 4 bytes)``."""

    daemon_threads = True

    def __init__(self) -> None:
        super().__init__(("127.0.0.1", 0), _Handler)
        self.script: list[tuple[int, bytes, float]] = []
        self.requests: list[dict[str, Any]] = []
        self.sent: list[int] = []  # body bytes actually written per request

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server_address[1]}/v1"


class _Handler(BaseHTTPRequestHandler):
    server: FaultServer

    def log_message(self, *args: Any) -> None:  # keep the test output quiet
        pass

    def do_POST(self) -> None:
        length = int(self.headers.get("Content-Length", 0))
        self.server.requests.append(
            {"body": json.loads(self.rfile.read(length)), "auth": self.headers.get("Authorization")}
        )
        status, body, drip = self.server.script.pop(0) if self.server.script else (500, b"script empty", 0.0)
        self.send_response(status)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        sent = 0
        try:
            if drip <= 0:
                self.wfile.write(body)
                sent = len(body)
            else:
                for i in range(0, len(body), 4):
                    self.wfile.write(body[i : i + 4])
                    self.wfile.flush()
                    sent += len(body[i : i + 4])
                    time.sleep(drip)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the client hung up: what a deadline does
        self.server.sent.append(sent)


@pytest.fixture
def server() -> Iterator[FaultServer]:
    srv = FaultServer()
    thread = threading.Thread(target=srv.serve_forever, daemon=True)
    thread.start()
    try:
        yield srv
    finally:
        srv.shutdown()
        srv.server_close()
        thread.join(timeout=5)


def _client(server: FaultServer, **cfg: Any) -> ChatClient:
    config = ChatEndpointConfig(
        base_url=server.url, model="m", api_key_env="LOOPBACK_KEY", backoff_s=0.0, **cfg
    )
    return ChatClient(config, sleep=lambda s: None, environ={"LOOPBACK_KEY": SECRET})


def test_malformed_200s_are_retried_then_the_good_reply_is_used(server):
    server.script = [(200, b"{not json", 0.0), (200, b'{"choices": []}', 0.0), (200, _completion("yes"), 0.0)]
    client = _client(server, max_retries=3)
    result = client.complete("q")
    assert result.text == "yes" and result.attempts == 3
    assert len(server.requests) == 3 and client.stats.retries == 2 and client.stats.failures == 0


def test_malformed_replies_are_bounded_and_end_in_malformed_response(server):
    server.script = [(200, b'{"choices": []}', 0.0)] * 3
    client = _client(server, max_retries=2)
    with pytest.raises(MalformedResponse, match="after 3 attempt") as info:
        client.complete("q")
    assert info.value.raw == '{"choices": []}'
    assert len(server.requests) == 3 and client.stats.failures == 1


def test_a_dripping_server_is_cut_at_the_total_deadline(server):
    body = _completion("a reply that arrives four bytes at a time " * 2)
    # 0.05 s between 4-byte pieces: every socket read is far inside the 0.4 s timeout, the whole
    # body (~70 pieces) is not; without a total deadline this request would succeed
    server.script = [(200, body, 0.05)]
    client = _client(server, timeout_s=0.4, max_retries=0)
    with pytest.raises(BackendTimeout, match="not complete within timeout_s=0.4"):
        client.complete("q")
    client.close()
    for _ in range(100):  # wait (bounded) for the server thread to notice the hang-up
        if server.sent:
            break
        time.sleep(0.05)
    assert server.sent and server.sent[0] < len(body)


def test_an_echoed_api_key_is_redacted_from_errors_logs_and_answers(server, caplog):
    echo = json.dumps({"error": {"message": f"Incorrect API key provided: {SECRET}"}}).encode()
    server.script = [(503, echo, 0.0), (401, echo, 0.0)]
    client = _client(server, max_retries=1)
    with caplog.at_level(logging.DEBUG), pytest.raises(BackendError) as info:
        client.complete("q")
    assert server.requests[0]["auth"] == f"Bearer {SECRET}"  # it was sent, in the header only
    assert SECRET not in str(info.value) and "[redacted]" in str(info.value)
    assert SECRET not in caplog.text and "[redacted]" in caplog.text


def test_a_key_echoed_in_a_200_is_redacted_from_the_text_and_raw(server):
    server.script = [(200, _completion(f"your key is {SECRET}"), 0.0), (200, f"oops {SECRET}".encode(), 0.0)]
    client = _client(server, max_retries=0)
    assert client.complete("q").text == "your key is [redacted]"
    with pytest.raises(MalformedResponse) as info:
        client.complete("q")
    assert SECRET not in info.value.raw and SECRET not in str(info.value)


def test_the_vlm_user_records_a_redacted_error_never_the_key(server):
    import dataclasses

    import numpy as np

    from procompnav.core.types import Question

    echo = json.dumps({"error": f"bad key {SECRET}"}).encode()
    server.script = [(401, echo, 0.0)]
    user = VLMUser(_client(server, max_retries=0), np.zeros((8, 8, 3), dtype=np.uint8))
    answer = user.answer(Question("Is it red?", "yes_no", "chair", "red"))
    assert answer.value is None and answer.error and "[redacted]" in answer.error
    assert SECRET not in json.dumps(dataclasses.asdict(answer))
