r"""``procompnav serve-llm``: a real language model on this CPU, served on loopback.

Starts llama-cpp-python's OpenAI-compatible server with SmolLM2-135M-Instruct (``bash scripts/setup
local-llm``), another packaged model (``--model gemma-3-270m``) or a GGUF file of your own, prints
the base URL and the ``--set`` lines that point the text roles at it, and keeps serving until
Ctrl-C::

    procompnav serve-llm                       # a free port; prints the --set lines
    procompnav serve-llm --port 8080 --threads 2
    procompnav eval --agent procompnav --dataset prochouse:val_seen --episodes 5 --out runs/llm \
        --set models.proposer=llm --set models.remote.llm.base_url=http://127.0.0.1:8080/v1 \
        --set models.remote.llm.model=smollm2-135m-instruct --set models.remote.llm.max_tokens=64 \
        --set models.remote.llm.timeout_s=600 --set models.remote.llm.prompts=small
"""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Any

from procompnav.backends.prompt_sets import PROMPT_SET_NAMES
from procompnav.backends.remote.gguf import DEFAULT_MODEL, PACKAGED_MODELS

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``serve-llm`` command to the ``procompnav`` subparsers ``sub``."""
    p: argparse.ArgumentParser = sub.add_parser(
        "serve-llm",
        help="serve a language model on this CPU (llama-cpp-python, loopback) for the text roles",
        description="Start llama-cpp-python's OpenAI-compatible server on loopback with "
        "SmolLM2-135M-Instruct (bash scripts/setup local-llm), another packaged model or your GGUF "
        "file; print the base URL and the --set lines for `procompnav eval`; serve until Ctrl-C.",
    )
    p.add_argument(
        "--model",
        default="",
        help=f"GGUF file or packaged model ({', '.join(PACKAGED_MODELS)}; default {DEFAULT_MODEL})",
    )
    p.add_argument("--host", default="127.0.0.1", help="loopback address (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=0, help="TCP port (default: a free one)")
    p.add_argument(
        "--alias",
        default="",
        help="model name the server answers to (default: the model's name or file stem)",
    )
    p.add_argument(
        "--chat-format",
        default="",
        help="llama-cpp-python chat format (default: the GGUF's own template; Gemma 3 270M: gemma)",
    )
    p.add_argument(
        "--prompts",
        choices=PROMPT_SET_NAMES,
        default=None,
        help="prompt set to print in the --set lines (default: the packaged model's; small for a file)",
    )
    p.add_argument("--n-ctx", type=int, default=1536, help="context length in tokens (default 1536)")
    p.add_argument("--threads", type=int, default=0, help="generation threads (default: half the cores)")
    p.add_argument(
        "--no-logprobs",
        action="store_true",
        help="load without all logits: prompts are read faster, but the yes/no roles (verifier, users) "
        "need logprobs and get an error; for models.proposer=llm / models.reasoner=llm alone",
    )
    p.add_argument("--python", default="", help="interpreter with llama_cpp installed (default: this one)")
    p.add_argument("--log", default=None, help="file for the server's output (default: a temp file)")
    p.add_argument("--max-tokens", type=int, default=None, help="generation cap to suggest (default 64)")
    p.add_argument("--startup-timeout", type=float, default=180.0, help="seconds to wait for the server")
    return p


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    """Start the server, print how to use it, serve until interrupted; the server's exit status."""
    from procompnav.backends.remote.llama_server import (
        DEFAULT_MAX_TOKENS,
        LlamaServer,
        LlamaServerConfig,
        endpoint_overrides,
    )

    packaged = PACKAGED_MODELS.get(args.model or DEFAULT_MODEL)
    prompts = args.prompts or (packaged.prompts if packaged else "small")
    cfg = LlamaServerConfig(
        model_path=args.model,
        host=args.host,
        port=args.port,
        model_alias=args.alias,
        chat_format=args.chat_format,
        n_ctx=args.n_ctx,
        n_threads=args.threads,
        logits_all=not args.no_logprobs,
        python=args.python,
        startup_timeout_s=args.startup_timeout,
    )
    server = LlamaServer(cfg, log_path=args.log)
    out = sys.stdout
    what = packaged.summary if packaged else cfg.model_path
    out.write(f"starting llama-cpp-python's server ({what}) ...\n")
    out.flush()
    server.start()
    sets = endpoint_overrides(
        server.base_url, server.config.model_alias, args.max_tokens or DEFAULT_MAX_TOKENS, prompts
    )
    template = server.config.chat_format or "the GGUF's own template"
    out.write(
        f"serving {server.config.model_path} as {server.config.model_alias} (chat format: {template})\n"
        f"base URL: {server.base_url}   (ready after {server.startup_s:.1f} s; log: {server.log_path})\n"
        "use it with procompnav eval / demo, e.g. for the attribute proposer:\n"
        "  --set models.proposer=llm " + " ".join(f"--set {s}" for s in sets) + "\n"
        "text roles: models.proposer=llm, models.reasoner=llm (aiuta/pooled), models.verifier=llm "
        "(TextNav), --user llm (a text user reading the target's description)\n"
        "Ctrl-C stops the server.\n"
    )
    out.flush()
    # SIGTERM (a supervisor stopping us) ends the wait like Ctrl-C, so the server is stopped too
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        code = server.wait()
    except KeyboardInterrupt:
        out.write("stopping the server\n")
        code = 0
    finally:
        server.stop()
    if code:
        sys.stderr.write(f"the server exited with status {code}; its log {server.log_path} ends with:\n")
        sys.stderr.write(server.log_tail() + "\n")
    # a signal's negative status as the shell spells it (128 + signal number)
    return 128 - int(code) if code < 0 else int(code)
