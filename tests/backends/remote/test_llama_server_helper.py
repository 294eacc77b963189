"""The llama-server helper without llama.cpp: its command line, checks and process handling.

The process tests stand a small script in for the interpreter: it answers the helper's import
probe, then either exits with a message or serves ``GET /v1/models`` on the given loopback port.
"""

from __future__ import annotations

import struct
import sys
import textwrap
import urllib.request

import pytest

from procompnav.backends.remote.gguf import chat_template, read_metadata
from procompnav.backends.remote.llama_server import (
    LlamaServer,
    LlamaServerConfig,
    endpoint_overrides,
    free_port,
    is_loopback,
    resolve,
    server_command,
)
from procompnav.cli import main
from procompnav.config import load_config
from procompnav.errors import BackendError, ConfigError


def write_gguf(path, metadata: dict) -> str:
    """A GGUF v3 header holding ``metadata`` (strings, ints, a token array) and no tensors."""

    def string(text: str) -> bytes:
        data = text.encode()
        return struct.pack("<Q", len(data)) + data

    out = b"GGUF" + struct.pack("<IQQ", 3, 0, len(metadata) + 1)
    out += string("tokenizer.ggml.tokens") + struct.pack("<IIQ", 9, 8, 3) + b"".join(map(string, "abc"))
    for key, value in metadata.items():
        out += string(key)
        out += (
            struct.pack("<I", 8) + string(value) if isinstance(value, str) else struct.pack("<Ii", 5, value)
        )
    path.write_bytes(out)
    return str(path)


def test_command_uses_the_ggufs_own_template_unless_a_format_is_named():
    argv = server_command(LlamaServerConfig(model_path="/m.gguf", port=8123, n_threads=2), "py")
    assert argv[:3] == ["py", "-m", "llama_cpp.server"]
    pairs = dict(zip(argv[3::2], argv[4::2]))
    assert pairs == {
        "--model": "/m.gguf",
        "--model_alias": "m",
        "--host": "127.0.0.1",
        "--port": "8123",
        "--logits_all": "true",
        "--n_ctx": "1536",
        "--n_threads": "2",
    }
    gemma = server_command(LlamaServerConfig(model_path="/m.gguf", port=1, chat_format="gemma"))
    assert dict(zip(gemma[3::2], gemma[4::2]))["--chat_format"] == "gemma"
    assert "--n_threads" not in server_command(LlamaServerConfig(model_path="/m.gguf", port=1))
    no_logits = server_command(LlamaServerConfig(model_path="/m.gguf", port=1, logits_all=False))
    assert dict(zip(no_logits[3::2], no_logits[4::2]))["--logits_all"] == "false"


def test_only_loopback_hosts_are_served():
    assert is_loopback("127.0.0.1") and is_loopback("127.3.0.1") and is_loopback("::1")
    assert is_loopback("localhost") and not is_loopback("0.0.0.0") and not is_loopback("10.0.0.5")
    with pytest.raises(ConfigError, match="loopback"):
        LlamaServerConfig(host="0.0.0.0")
    with pytest.raises(ConfigError, match="port"):
        LlamaServerConfig(port=70000)
    assert 0 < free_port() < 65536


def test_printed_overrides_are_valid_config_assignments():
    cfg = load_config(None, ["models.proposer=llm", *endpoint_overrides("http://127.0.0.1:8123/v1")])
    llm = cfg.models.remote.llm
    assert (llm.base_url, llm.model, llm.max_tokens) == (
        "http://127.0.0.1:8123/v1",
        "smollm2-135m-instruct",
        64,
    )
    assert llm.timeout_s == 600.0  # a CPU server is slow and timeout_s bounds a whole request
    assert llm.prompts == "small"  # the system line and worked examples for a small model


def test_gguf_metadata_is_read_and_a_model_without_a_template_needs_a_named_format(tmp_path):
    chatml = "{% for m in messages %}<|im_start|>{{ m['role'] }}{% endfor %}"
    with_template = write_gguf(
        tmp_path / "chat.gguf", {"general.name": "tiny", "tokenizer.chat_template": chatml}
    )
    assert read_metadata(with_template) == {"general.name": "tiny", "tokenizer.chat_template": chatml}
    assert chat_template(with_template) == chatml
    assert resolve(LlamaServerConfig(model_path=with_template)).model_alias == "chat"
    base = write_gguf(tmp_path / "base.gguf", {"general.name": "base", "llama.block_count": 30})
    assert read_metadata(base, ["llama.block_count"]) == {"llama.block_count": 30}
    with pytest.raises(ConfigError, match="no chat template.*--chat-format"):
        resolve(LlamaServerConfig(model_path=base))
    assert resolve(LlamaServerConfig(model_path=base, chat_format="chatml")).chat_format == "chatml"
    (tmp_path / "x.gguf").write_bytes(b"GGUF\x03\x00")
    with pytest.raises(ConfigError, match="truncated"):
        chat_template(tmp_path / "x.gguf")
    with pytest.raises(ConfigError, match="neither a GGUF file nor a packaged model"):
        resolve(LlamaServerConfig(model_path=str(tmp_path / "missing.gguf")))


def test_a_taken_port_is_refused_before_start_not_mistaken_for_the_new_server(tmp_path):
    """Another server on the port answered the readiness check while the new one failed to bind."""
    import socket

    python, model = _fake_python(tmp_path, "sys.exit(3)\n")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        server = LlamaServer(LlamaServerConfig(model_path=model, python=python, port=port))
        with pytest.raises(ConfigError, match=f"port {port} on 127.0.0.1 is in use"):
            server.start()
        assert server.process is None


def test_serve_llm_refuses_a_gguf_without_a_template_in_one_line(capsys, tmp_path):
    base = write_gguf(tmp_path / "base.gguf", {"general.name": "base"})
    python, _ = _fake_python(tmp_path, "sys.exit(3)\n")
    code = main(["serve-llm", "--model", base, "--python", python])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: ") and "--chat-format" in err


def _fake_python(tmp_path, body: str):
    """An executable that answers the import probe (``-c ...``) and otherwise runs ``body``."""
    script = tmp_path / "fake_python"
    script.write_text(
        f"#!{sys.executable}\n"
        + textwrap.dedent(
            """
            import sys
            if sys.argv[1] == "-c":
                sys.exit(0)
            args = dict(zip(sys.argv[3::2], sys.argv[4::2]))
            """
        )
        + textwrap.dedent(body)
    )
    script.chmod(0o755)
    model = write_gguf(tmp_path / "m.gguf", {"tokenizer.chat_template": "{{ messages }}"})
    return str(script), model


def test_a_server_that_dies_at_start_is_a_backend_error_with_its_log(tmp_path):
    python, model = _fake_python(tmp_path, 'print("model load failed: bad magic", flush=True)\nsys.exit(3)\n')
    server = LlamaServer(LlamaServerConfig(model_path=model, python=python), log_path=tmp_path / "s.log")
    with pytest.raises(BackendError, match="exited with status 3") as info:
        server.start()
    assert "bad magic" in str(info.value) and not server.alive()


def test_start_waits_for_the_models_endpoint_and_stop_ends_the_process(tmp_path):
    python, model = _fake_python(
        tmp_path,
        """
        import http.server, json, time
        time.sleep(0.5)  # loading the model
        class H(http.server.BaseHTTPRequestHandler):
            def do_GET(self):
                body = json.dumps({"data": [{"id": args["--model_alias"]}]}).encode()
                self.send_response(200 if self.path == "/v1/models" else 404)
                self.end_headers()
                self.wfile.write(body)
        http.server.HTTPServer((args["--host"], int(args["--port"])), H).serve_forever()
        """,
    )
    with LlamaServer(LlamaServerConfig(model_path=model, python=python)) as server:
        assert server.alive() and server.config.port > 0
        with urllib.request.urlopen(server.base_url + "/models", timeout=5) as response:
            assert b'"id": "m"' in response.read()  # the file's stem
        process = server.process
    assert process is not None and process.poll() is not None and not server.alive()


def test_serve_llm_without_llama_cpp_says_how_to_install(capsys, tmp_path):
    model = write_gguf(tmp_path / "m.gguf", {"tokenizer.chat_template": "{{ messages }}"})
    code = main(["serve-llm", "--model", str(model), "--python", str(tmp_path / "no-such-python")])
    assert code == 2 and 'pip install "procompnav[local-llm]"' in capsys.readouterr().err


def test_serve_llm_no_logprobs_starts_the_server_without_all_logits(capsys, tmp_path):
    python, model = _fake_python(
        tmp_path, 'print("logits_all=" + args["--logits_all"], flush=True)\nsys.exit(3)\n'
    )
    code = main(["serve-llm", "--model", model, "--python", python, "--no-logprobs"])
    captured = capsys.readouterr()
    assert code != 0 and "logits_all=false" in captured.out + captured.err
    code = main(["serve-llm", "--model", model, "--python", python])
    captured = capsys.readouterr()
    assert code != 0 and "logits_all=true" in captured.out + captured.err
