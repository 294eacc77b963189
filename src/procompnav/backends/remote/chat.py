"""One OpenAI-compatible chat-completions client on httpx, with retries, logprobs and usage."""

from __future__ import annotations

import base64
import io
import json
import logging
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from procompnav.backends.remote.config import ChatEndpointConfig
from procompnav.errors import BackendError, BackendTimeout, MalformedResponse, require_package

__all__ = ["ChatClient", "ChatResult", "ChatStats", "Image", "image_data_url"]

logger = logging.getLogger(__name__)

#: HTTP statuses worth retrying: rate limiting and server-side failures.
RETRY_STATUSES = frozenset({408, 409, 425, 429, 500, 502, 503, 504})


@dataclass(frozen=True, eq=False)
class Image:
    """An image to attach to a chat message.

    Attributes:
        pixels: (H, W, 3) uint8 RGB array.
        format: ``"jpeg"`` for camera frames, ``"png"`` for collages (authors' code §0.5).
        data_url: a ready ``data:`` URL of ``pixels`` (see :meth:`encoded`); skips re-encoding
            an image sent many times, such as the user simulator's target image.
    """

    pixels: np.ndarray
    format: Literal["jpeg", "png"] = "jpeg"
    data_url: str | None = None

    def encoded(self, quality: int = 90) -> Image:
        """This image with its data URL computed once."""
        if self.data_url is not None:
            return self
        return Image(self.pixels, self.format, image_data_url(self.pixels, self.format, quality))


def image_data_url(pixels: np.ndarray, fmt: Literal["jpeg", "png"] = "jpeg", quality: int = 90) -> str:
    """Encode an (H, W, 3) uint8 RGB image as a ``data:`` URL.

    Args:
        pixels: (H, W, 3) uint8 RGB.
        fmt: ``"jpeg"`` (quality ``quality``) or ``"png"`` (lossless).
        quality: JPEG quality 1-100 (authors' code §0.5: 90).

    Raises:
        ValueError: ``pixels`` is not an (H, W, 3) uint8 array.
    """
    arr = np.asarray(pixels)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.dtype != np.uint8:
        raise ValueError(f"image must be (H, W, 3) uint8, got shape {arr.shape} dtype {arr.dtype}")
    from PIL import Image as PILImage

    buf = io.BytesIO()
    pil = PILImage.fromarray(np.ascontiguousarray(arr))
    if fmt == "jpeg":
        pil.save(buf, format="JPEG", quality=int(quality))
        mime = "image/jpeg"
    else:
        pil.save(buf, format="PNG")
        mime = "image/png"
    return f"data:{mime};base64,{base64.b64encode(buf.getvalue()).decode('ascii')}"


@dataclass(frozen=True)
class ChatResult:
    """One parsed chat completion.

    Attributes:
        text: the assistant message content (stripped of surrounding whitespace).
        top_logprobs: the first generated token's alternatives as ``(token, logprob)`` pairs,
            best first, when logprobs were requested and the server returned them; else ``None``.
        prompt_tokens: ``usage.prompt_tokens`` (0 when the server sent no usage).
        completion_tokens: ``usage.completion_tokens`` (0 when absent); the paper's RL counts
            these for the user simulator (authors' code §4.3).
        usage_reported: whether the server sent a ``usage`` object at all.
        finish_reason: the server's finish reason (``"stop"``, ``"length"``, ...).
        latency_s: wall time of the successful attempt, seconds.
        attempts: how many HTTP attempts it took (1 = no retry).
    """

    text: str
    top_logprobs: tuple[tuple[str, float], ...] | None = None
    prompt_tokens: int = 0
    completion_tokens: int = 0
    usage_reported: bool = False
    finish_reason: str = ""
    latency_s: float = 0.0
    attempts: int = 1


@dataclass
class ChatStats:
    """Running totals of one client, for the episode record's timings and cost columns."""

    calls: int = 0
    failures: int = 0
    retries: int = 0
    reasks: int = 0
    seconds: float = 0.0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    latencies_s: list[float] = field(default_factory=list)

    def as_dict(self) -> dict[str, float | int]:
        """Plain numbers for a JSON record (no per-call list)."""
        return {
            "calls": self.calls,
            "failures": self.failures,
            "retries": self.retries,
            "reasks": self.reasks,
            "seconds": round(self.seconds, 6),
            "prompt_tokens": self.prompt_tokens,
            "completion_tokens": self.completion_tokens,
        }


class ChatClient:
    """A synchronous client for ``POST {base_url}/chat/completions``.

    Images go as ``image_url`` parts holding data URLs, before the text part. Sampling defaults
    come from :class:`ChatEndpointConfig` (temperature 0, seed 42). Failures are retried with
    exponential backoff (``backoff_s * 2**k``, capped, honouring ``Retry-After``) on HTTP 408,
    409, 425, 429, 5xx, connection errors, timeouts and 200 replies that are not a chat
    completion (bad JSON, no choices, no content); other 4xx fail at once. Each attempt has a total
    deadline of ``timeout_s`` (a server that drips its reply is cut there, not only a silent one).
    After the last retry the client raises :class:`MalformedResponse` (if the last reply was a
    broken 200), :class:`BackendTimeout` (if the last failure was a timeout) or
    :class:`BackendError`. It never returns a default answer.

    The API key is read from ``os.environ[config.api_key_env]`` when the client is built, sent
    only in the ``Authorization`` header, and kept out of ``repr``, logs, errors and results;
    a server that echoes it (in a 401 body, say) has it replaced by ``[redacted]`` in everything
    the client passes on.

    Args:
        config: the endpoint settings.
        http_client: an ``httpx.Client`` to use (tests pass one over ``httpx.MockTransport``);
            by default one is created with ``config.timeout_s``.
        sleep: the function used to wait between retries (tests inject a recorder).
        environ: where to read the API key from (default ``os.environ``).
    """

    def __init__(
        self,
        config: ChatEndpointConfig,
        http_client: Any | None = None,
        sleep: Callable[[float], None] = time.sleep,
        environ: Mapping[str, str] | None = None,
    ) -> None:
        httpx: Any = require_package("httpx", "llm", "the OpenAI-compatible model client")
        self.config = config
        self._httpx = httpx
        env = os.environ if environ is None else environ
        key = env.get(config.api_key_env, "")
        self._secret = key
        self._headers = {"Content-Type": "application/json"}
        if key:
            self._headers["Authorization"] = f"Bearer {key}"
        self._http = http_client if http_client is not None else httpx.Client(timeout=config.timeout_s)
        self._owns_http = http_client is None
        self._sleep = sleep
        self._url = config.base_url.rstrip("/") + "/chat/completions"
        self.stats = ChatStats()

    def __repr__(self) -> str:
        return f"ChatClient(url={self._url!r}, model={self.config.model!r})"

    def close(self) -> None:
        """Close the HTTP connection pool if this client created it."""
        if self._owns_http:
            self._http.close()

    def __enter__(self) -> ChatClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def build_payload(
        self,
        prompt: str,
        images: Sequence[Image] = (),
        *,
        system: str | None = None,
        max_tokens: int | None = None,
        top_logprobs: int | None = None,
        shots: Sequence[tuple[str, str]] = (),
        reask: int = 0,
    ) -> dict[str, Any]:
        """Return the JSON body of a chat-completions request (exposed for tests and records).

        ``shots`` are worked examples, sent as earlier (user, assistant) turns after the system
        message. ``reask`` > 0 marks a re-ask after an unparseable reply: it is sampled at
        ``config.retry_temperature`` with seed ``config.seed + reask`` (a greedy re-ask of the same
        request would repeat the same reply on a deterministic server).
        """
        cfg = self.config
        content: list[dict[str, Any]] = [
            {
                "type": "image_url",
                "image_url": {
                    "url": img.data_url or image_data_url(img.pixels, img.format, cfg.jpeg_quality)
                },
            }
            for img in images
        ]
        content.append({"type": "text", "text": prompt})
        messages: list[dict[str, Any]] = []
        if system:
            messages.append({"role": "system", "content": system})
        for question, reply in shots:
            messages += [{"role": "user", "content": question}, {"role": "assistant", "content": reply}]
        # A text-only message is sent as a plain string: some servers reject part lists without images.
        messages.append({"role": "user", "content": content if images else prompt})
        body: dict[str, Any] = {
            "model": cfg.model,
            "messages": messages,
            "temperature": cfg.retry_temperature if reask > 0 and cfg.retry_temperature else cfg.temperature,
            "top_p": cfg.top_p,
            "max_tokens": int(max_tokens if max_tokens is not None else cfg.max_tokens),
            "stream": False,
        }
        if cfg.seed is not None:
            body["seed"] = cfg.seed + max(0, int(reask))
        if cfg.frequency_penalty:
            body["frequency_penalty"] = cfg.frequency_penalty
        if cfg.presence_penalty:
            body["presence_penalty"] = cfg.presence_penalty
        if top_logprobs:
            body["logprobs"] = True
            body["top_logprobs"] = int(top_logprobs)
        return body

    def complete(
        self,
        prompt: str,
        images: Sequence[Image] = (),
        *,
        system: str | None = None,
        max_tokens: int | None = None,
        top_logprobs: int | None = None,
        shots: Sequence[tuple[str, str]] = (),
        reask: int = 0,
    ) -> ChatResult:
        """Send one user message and return the parsed completion.

        Args:
            prompt: the user text.
            images: images to attach (JPEG frames / PNG collages).
            system: optional system message.
            max_tokens: overrides ``config.max_tokens``.
            top_logprobs: if set, ask for that many first-token alternatives
                (``logprobs=True, top_logprobs=k``).
            shots: worked examples as (user, assistant) turns before ``prompt``.
            reask: 0 for a first question; k > 0 for the k-th re-ask after an unparseable reply
                (sampled, see :meth:`build_payload`; counted in ``stats.reasks``).

        Raises:
            BackendTimeout: every attempt timed out (or the last one did).
            BackendError: the server kept failing, or refused the request (4xx).
            MalformedResponse: the server's last reply was a 200 whose body is not a completion.
        """
        body = self.build_payload(
            prompt,
            images,
            system=system,
            max_tokens=max_tokens,
            top_logprobs=top_logprobs,
            shots=shots,
            reask=reask,
        )
        if reask > 0:
            self.stats.reasks += 1
        httpx: Any = self._httpx
        attempts = self.config.max_retries + 1
        last_problem = ""
        last_was_timeout = False
        last_malformed: MalformedResponse | None = None
        for attempt in range(attempts):
            if attempt:
                self.stats.retries += 1
            t0 = time.perf_counter()
            retry_after: float | None = None
            last_malformed = None
            try:
                status, headers, raw = self._post(body, t0 + self.config.timeout_s)
            except _DeadlineExceeded as exc:
                last_problem, last_was_timeout = str(exc), True
            except httpx.TimeoutException as exc:
                last_problem, last_was_timeout = f"timed out ({type(exc).__name__})", True
            except httpx.TransportError as exc:
                last_problem, last_was_timeout = f"connection failed ({type(exc).__name__})", False
            else:
                elapsed = time.perf_counter() - t0
                self.stats.seconds += elapsed
                last_was_timeout = False
                if status == 200:
                    try:
                        result = self._parse(raw, elapsed, attempt + 1)
                    except MalformedResponse as exc:  # a broken 200 is a server fault: retried like 5xx
                        last_malformed, last_problem = exc, str(exc)
                    else:
                        self.stats.calls += 1
                        self.stats.prompt_tokens += result.prompt_tokens
                        self.stats.completion_tokens += result.completion_tokens
                        self.stats.latencies_s.append(elapsed)
                        return result
                else:
                    last_problem = f"HTTP {status}: {_short(raw)}"
                    if status not in RETRY_STATUSES:
                        self.stats.failures += 1
                        raise BackendError(
                            f"{self._url} refused the request ({last_problem}); check the model name "
                            f"{self.config.model!r}, the API key variable {self.config.api_key_env!r} "
                            "and the server's multimodal/logprobs support"
                        )
                    retry_after = _retry_after(headers.get("retry-after"))
            if attempt + 1 < attempts:
                delay = min(self.config.backoff_s * (2.0**attempt), self.config.backoff_max_s)
                if retry_after is not None:
                    delay = min(max(delay, retry_after), self.config.backoff_max_s)
                logger.warning(
                    "chat call to %s failed (%s); retry %d/%d in %.2f s",
                    self._url,
                    last_problem,
                    attempt + 1,
                    attempts - 1,
                    delay,
                )
                self._sleep(delay)
        self.stats.failures += 1
        if last_malformed is not None:
            raise MalformedResponse(f"{last_malformed} (after {attempts} attempt(s))", raw=last_malformed.raw)
        message = (
            f"{self._url} failed after {attempts} attempt(s): {last_problem}. "
            "Is the server running and reachable? Raise models timeout/max_retries if it is slow."
        )
        raise (BackendTimeout if last_was_timeout else BackendError)(message)

    def _post(self, body: dict[str, Any], deadline: float) -> tuple[int, Mapping[str, str], str]:
        """One POST, cut at ``deadline`` (``time.perf_counter()`` seconds) however the server paces it.

        httpx's timeout bounds each socket read: a server that sends a byte now and then would
        pass it for ever. So the body is read in chunks against the total deadline, and the read
        timeout of the body is lowered to the time left when the headers arrive.

        Returns:
            ``(status, headers, body text)``, the body with the API key redacted.

        Raises:
            _DeadlineExceeded: the reply was not complete by ``deadline``.
            httpx.TimeoutException, httpx.TransportError: from httpx.
        """
        remaining = max(deadline - time.perf_counter(), 1e-3)
        with self._http.stream(
            "POST", self._url, json=body, headers=self._headers, timeout=remaining
        ) as response:
            timeouts = response.request.extensions.get("timeout")
            if isinstance(timeouts, dict):  # the transport reads it when the body starts streaming
                timeouts["read"] = max(deadline - time.perf_counter(), 1e-3)
            chunks: list[bytes] = []
            for chunk in response.iter_bytes():
                chunks.append(chunk)
                if time.perf_counter() > deadline:
                    received = sum(len(c) for c in chunks)
                    raise _DeadlineExceeded(
                        f"timed out (the reply was not complete within timeout_s={self.config.timeout_s:g} s; "
                        f"{received} bytes received)"
                    )
            raw = b"".join(chunks).decode(response.encoding or "utf-8", errors="replace")
            return response.status_code, response.headers, self._redact(raw)

    def _redact(self, text: str) -> str:
        """``text`` with the API key replaced by ``[redacted]`` (servers echo it in error bodies)."""
        return text.replace(self._secret, "[redacted]") if self._secret else text

    def probe(self, timeout_s: float = 5.0, setting: str = "models.remote.llm") -> int:
        """Check once that a server answers at ``base_url`` (``GET {base_url}/models``), no retries.

        Any HTTP reply counts (a server without ``/models`` still answers 404); only no answer at
        all fails. Call it when a run starts, so a missing server stops the run there instead of
        every question retrying into an error answer.

        Args:
            timeout_s: connect/read timeout of the probe, seconds.
            setting: the config field of this endpoint, named in the error message.

        Returns:
            The HTTP status of the reply.

        Raises:
            BackendError: nothing answers (connection refused, unknown host, timeout); the
                message gives the URL and how to start a server or point the config at one.
        """
        httpx: Any = self._httpx
        url = self.config.base_url.rstrip("/") + "/models"
        try:
            response = self._http.get(url, headers=self._headers, timeout=timeout_s)
        except httpx.TransportError as exc:
            reason = str(exc) or type(exc).__name__
            raise BackendError(
                f"no model server answers at {self.config.base_url} ({reason}). Start an "
                "OpenAI-compatible server there, e.g. `vllm serve "
                f"{self.config.model} --port 8000`, or point the config at yours: "
                f"--set {setting}.base_url=http://HOST:PORT/v1 (`procompnav doctor` checks it)"
            ) from None
        return int(response.status_code)

    def _parse(self, raw: str, elapsed: float, attempts: int) -> ChatResult:
        try:
            data = json.loads(raw)
            choice = data["choices"][0]
            message = choice["message"]
            text = message.get("content")
        except (ValueError, KeyError, IndexError, TypeError, AttributeError) as exc:
            raise MalformedResponse(
                f"{self._url} answered with a body that is not a chat completion ({_short(repr(exc))})",
                raw=raw,
            ) from None
        if isinstance(text, list):  # some servers return content parts
            text = "".join(p.get("text", "") for p in text if isinstance(p, dict))
        if not isinstance(text, str):
            raise MalformedResponse(f"{self._url} returned no message content", raw=raw)
        usage = data.get("usage") if isinstance(data, dict) else None
        usage = usage if isinstance(usage, dict) else None
        return ChatResult(
            text=text.strip(),
            top_logprobs=_first_token_top_logprobs(choice),
            prompt_tokens=_int(usage.get("prompt_tokens")) if usage else 0,
            completion_tokens=_int(usage.get("completion_tokens")) if usage else 0,
            usage_reported=usage is not None,
            finish_reason=str(choice.get("finish_reason") or ""),
            latency_s=elapsed,
            attempts=attempts,
        )


class _DeadlineExceeded(Exception):
    """A reply still arriving when the request's total deadline passed."""


def _first_token_top_logprobs(choice: Mapping[str, Any]) -> tuple[tuple[str, float], ...] | None:
    """Read the first generated token's top alternatives in the OpenAI format (vLLM, llama.cpp)."""
    lp = choice.get("logprobs")
    if not isinstance(lp, dict):
        return None
    content = lp.get("content")
    if not isinstance(content, list) or not content or not isinstance(content[0], dict):
        return None
    first = content[0]
    alternatives = first.get("top_logprobs")
    pairs: list[tuple[str, float]] = []
    if isinstance(alternatives, list):
        for alt in alternatives:
            if isinstance(alt, dict) and isinstance(alt.get("token"), str):
                value = alt.get("logprob")
                if isinstance(value, (int, float)) and not math.isnan(value):
                    pairs.append((alt["token"], float(value)))
    if not pairs and isinstance(first.get("token"), str) and isinstance(first.get("logprob"), (int, float)):
        pairs.append((first["token"], float(first["logprob"])))
    if not pairs:
        return None
    pairs.sort(key=lambda p: -p[1])
    return tuple(pairs)


def _retry_after(value: str | None) -> float | None:
    if not value:
        return None
    try:
        return max(0.0, float(value))
    except ValueError:
        return None


def _int(value: object) -> int:
    return int(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else 0


def _short(text: str, n: int = 200) -> str:
    text = " ".join(text.split())
    return text if len(text) <= n else text[:n] + "..."
