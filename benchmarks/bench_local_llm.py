"""A real LLM proposer on this CPU against the offline proposer, on the same ProcHouse episodes.

    python benchmarks/bench_local_llm.py --episodes 20            # starts Gemma 3 270M itself
    python benchmarks/bench_local_llm.py --base-url http://127.0.0.1:8080/v1 --episodes 50
    python benchmarks/bench_local_llm.py --episodes 5 --set user.kind=llm   # + the text user
    python benchmarks/bench_local_llm.py --skip-offline --offline-run runs/pcn   # reuse an offline run
    python benchmarks/bench_local_llm.py --role verifier --dataset prochouse:textnav --preset textnav
    python benchmarks/bench_local_llm.py --role reasoner --agent aiuta --no-logprobs --episodes 10
    python benchmarks/bench_local_llm.py --role user --episodes 10 --calls calls.jsonl
    python benchmarks/bench_local_llm.py --time-roles 10        # seconds per call and tokens/s of each role

Needs the ``local-llm`` extra (or ``--base-url`` of a running server). Runs the agent (ProCompNav
by default) twice with one worker, once offline and once with one text role on the served model
(``--role``: ``proposer`` = ``models.proposer=llm``, ``verifier`` = ``models.verifier=llm``,
``reasoner`` = ``models.reasoner=llm``, ``user`` = the text user ``--user llm``; everything else
the embedded default or ``--preset``), and prints: per chat call latency (mean, median, p90) and tokens; per episode wall
time and LLM time; SR, NQ and RL with 95% intervals and the paired differences with their
sign-flip p, both from the report's statistics (``eval.tables.Intervals``, ``eval.paired``:
houses resampled; a value a record lacks leaves its pair out, never counts as 0); the proposer's
calls and the share of them with a parsed attribute; and the server's own prompt and generation
speeds (tokens/s) read from llama.cpp's timing lines in the server log. ``--time-roles N`` instead
sends each text role N fixed requests (no episodes) and prints, per role, seconds per call, prompt
and completion tokens, and completion tokens per second. The served model is
SmolLM2-135M-Instruct with the ``small`` prompt set unless ``--set models.remote.llm.prompts=paper``
or another server: it is not Qwen3-VL-8B, and these numbers show that the real path works and
what it costs, not the paper's accuracy.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from procompnav.backends.remote.chat import ChatClient, ChatResult
from procompnav.backends.remote.llama_server import (
    DEFAULT_MODEL_ALIAS,
    LlamaServer,
    LlamaServerConfig,
    endpoint_overrides,
)
from procompnav.config import load_config
from procompnav.core.stats import Interval
from procompnav.eval.paired import paired_metrics
from procompnav.eval.records import read_records
from procompnav.eval.runner import evaluate
from procompnav.eval.tables import Intervals, Run

_PERF = re.compile(
    r"^\s*(?:llama_perf_context_print|llama_print_timings):\s+(prompt eval|eval) time\s*=\s*"
    r"([\d.]+) ms /\s*(\d+) (?:tokens|runs)"
)


def fmt(iv: Interval, scale: float = 1.0, digits: int = 1, sign: str = "") -> str:
    """``61.0 [51.2, 70.4] (n=20, 4 houses)``: an interval as the report's tables print it."""
    iv = iv.scaled(scale)
    ends = f"[{iv.lo:{sign}.{digits}f}, {iv.hi:{sign}.{digits}f}]" if iv.available else "[no CI]"
    houses = f", {iv.clusters} houses" if iv.clusters else ""
    return f"{iv.estimate:{sign}.{digits}f} {ends} (n={iv.n}{houses})"


def as_json(iv: Interval) -> dict[str, float]:
    return {"value": iv.estimate, "lo": iv.lo, "hi": iv.hi, "n": iv.n, "houses": iv.clusters}


_REAL_COMPLETE = ChatClient.complete


def calls_from_file(path: str | None) -> list[ChatResult]:
    """The calls a ``--calls`` file holds (written by :func:`record_calls`), as results."""
    if not path or not Path(path).exists():
        return []
    rows = [json.loads(line) for line in Path(path).read_text(encoding="utf-8").splitlines() if line.strip()]
    return [
        ChatResult(
            text=r["text"],
            prompt_tokens=r["prompt_tokens"],
            completion_tokens=r["completion_tokens"],
            finish_reason=r["finish_reason"],
            latency_s=r["latency_s"],
        )
        for r in rows
    ]


def record_calls(path: str | None = None) -> list[ChatResult]:
    """Wrap ChatClient.complete (one worker runs in this process) to keep every result.

    With ``path``, each call is also appended there as it ends (text, tokens, latency, the first
    token's top five), so a run stopped early keeps its calls.
    """
    calls: list[ChatResult] = []
    real = _REAL_COMPLETE

    def complete(self: ChatClient, *args: Any, **kwargs: Any) -> ChatResult:
        result = real(self, *args, **kwargs)
        calls.append(result)
        if path:
            row = {
                "text": result.text,
                "finish_reason": result.finish_reason,
                "prompt_tokens": result.prompt_tokens,
                "completion_tokens": result.completion_tokens,
                "latency_s": result.latency_s,
                "top_logprobs": list(result.top_logprobs[:5]) if result.top_logprobs else None,
            }
            with open(path, "a", encoding="utf-8") as fh:
                fh.write(json.dumps(row) + "\n")
        return result

    ChatClient.complete = complete  # type: ignore[method-assign]
    return calls


def attribute_rounds(records: list[dict]) -> tuple[int, int]:
    """(RCJ rounds that got a discriminative attribute, all rounds) of ``records``.

    A round whose proposals gave none is recorded with no attributes ("no discriminative
    attribute proposed") and ends the comparison in a forced choice.
    """
    rounds = [r for rec in records for r in rec.get("rounds") or []]
    return sum(bool(r.get("attributes")) for r in rounds), len(rounds)


def count_proposals() -> dict[str, int]:
    """Wrap both proposers' ``propose`` (one worker runs in this process) to count calls and empty ones."""
    from procompnav.backends.offline.proposer import OfflineAttributeProposer
    from procompnav.backends.remote.llm import LLMAttributeProposer

    counts = {"calls": 0, "with_attribute": 0}
    for cls in (OfflineAttributeProposer, LLMAttributeProposer):
        real = cls.propose

        def propose(self: Any, *args: Any, _real: Any = real, **kwargs: Any) -> list[str]:
            attrs = _real(self, *args, **kwargs)
            counts["calls"] += 1
            counts["with_attribute"] += bool(attrs)
            return attrs

        cls.propose = propose  # type: ignore[method-assign]
    return counts


def _role_requests() -> dict[str, Any]:
    """Each text role as one call on a client: fixed inputs in ProcHouse's wording (not from an episode)."""
    from procompnav.backends.remote.llm import LLMAttributeProposer, LLMMatchingReasoner, LLMTextGoalVerifier
    from procompnav.core.types import Question
    from procompnav.errors import MalformedResponse
    from procompnav.users.vlm import TextUser

    a = "The cabinet is large, rectangular, brown and wooden. On top of the cabinet there is a white round lamp."
    b = "The cabinet is large, rectangular, brown and wooden. Next to the cabinet there is a green tall plant."

    def guarded(call: Any) -> Any:
        def run(client: ChatClient, i: int) -> Any:
            try:
                return call(client, i)
            except MalformedResponse as exc:  # counted as a call; the reply was not parsed
                return f"unparsed: {exc}"

        return run

    return {
        "proposer": guarded(lambda c, i: LLMAttributeProposer(c).propose([a, b], "cabinet", [])),
        "verifier": guarded(lambda c, i: LLMTextGoalVerifier(c).verify(b, a if i % 2 else b, "cabinet")),
        "reasoner": guarded(
            lambda c, i: LLMMatchingReasoner(c).score(a, "The cabinet is brown." if i % 2 else "", "cabinet")
        ),
        "user": guarded(
            lambda c, i: (
                TextUser(c, a)
                .answer(
                    Question(
                        text="",
                        kind="yes_no",
                        category="cabinet",
                        attribute=("a lamp on top", "green color")[i % 2],
                    )
                )
                .value
            )
        ),
    }


def time_roles(base_url: str, alias: str, n: int, overrides: list[str], log: Path | None) -> dict[str, Any]:
    """Send each text role ``n`` requests; print seconds per call and tokens per second, per role."""
    cfg = load_config(None, [*endpoint_overrides(base_url, alias), *overrides])
    out: dict[str, Any] = {}
    for role, call in _role_requests().items():
        calls = record_calls()
        start = len(server_speeds_lines(log))
        with ChatClient(cfg.models.remote.llm) as client:
            for i in range(n):
                call(client, i)
        lat = [c.latency_s for c in calls]
        gen = sum(c.completion_tokens for c in calls)
        speeds = server_speeds(log, skip=start)
        row = {
            "calls": len(calls),
            "seconds_per_call_mean": statistics.fmean(lat),
            "seconds_per_call_median": statistics.median(lat),
            "prompt_tokens_mean": statistics.fmean(c.prompt_tokens for c in calls),
            "completion_tokens_mean": statistics.fmean(c.completion_tokens for c in calls),
            "completion_tok_per_call_s": gen / sum(lat) if sum(lat) else math.nan,
            **speeds,
        }
        out[role] = row
        ChatClient.complete = _REAL_COMPLETE  # type: ignore[method-assign]
        server = (
            f"; llama.cpp: prompt {speeds['prompt_eval_tok_s']:.0f} tok/s, generation {speeds['eval_tok_s']:.1f} tok/s"
            if speeds
            else ""
        )
        print(
            f"{role:9s} {len(calls)} calls: {row['seconds_per_call_mean']:.2f} s per call (median "
            f"{row['seconds_per_call_median']:.2f}), prompt {row['prompt_tokens_mean']:.0f} + completion "
            f"{row['completion_tokens_mean']:.1f} tokens, {row['completion_tok_per_call_s']:.1f} completion tok/s "
            f"of call time{server}",
            flush=True,
        )
    return out


#: the overrides (and user kind) that put one text role on the served model
ROLES: dict[str, tuple[list[str], str | None]] = {
    "proposer": (["models.proposer=llm"], None),
    "verifier": (["models.verifier=llm"], None),
    "reasoner": (["models.reasoner=llm"], None),
    "user": ([], "llm"),
}


def run_arm(
    name: str, overrides: list[str], args: argparse.Namespace, out: Path, user: str | None = None
) -> tuple[list[dict], float]:
    cfg = load_config(args.preset, overrides)
    t0 = time.perf_counter()
    evaluate(
        cfg,
        args.dataset,
        args.agent,
        out / name,
        episodes=args.episodes,
        workers=1,
        seed=args.seed,
        user=user,
        progress=False,
    )
    wall = time.perf_counter() - t0
    return list(read_records(out / name)), wall


def summarize(name: str, records: list[dict], wall: float) -> dict[str, Any]:
    n = len(records)
    ok = [r for r in records if not r.get("error")]
    m = Intervals().of(records)  # SR, SPL, NQ (episodes with a question), RL; houses resampled
    llm = [float((r.get("timings") or {}).get("llm", 0.0)) for r in records]
    total = [float((r.get("timings") or {}).get("total", 0.0)) for r in records]
    print(
        f"{name:8s} {n} episodes ({n - len(ok)} errored) in {wall:.0f} s: "
        f"SR {fmt(m['sr'], 100.0)}  NQ {fmt(m['nq'], digits=2)}  RL {fmt(m['rl'])}  "
        f"episode {statistics.fmean(total):.1f} s (LLM {statistics.fmean(llm):.1f} s)"
    )
    return {
        "episodes": n,
        "errors": n - len(ok),
        **{key: as_json(m[key]) for key in ("sr", "nq", "rl")},
        "episode_s": statistics.fmean(total),
        "llm_s_per_episode": statistics.fmean(llm),
        "wall_s": wall,
    }


#: the paired rows printed, by the report's metric names (eval.paired.METRICS)
PAIRED = {"SR": ("success", 100.0), "NQ (all episodes)": ("nq", 1.0), "RL": ("rl", 1.0)}


def paired(offline: list[dict], llm: list[dict]) -> dict[str, Any]:
    """llm - offline on their shared episodes (eval.paired: complete pairs only, houses resampled)."""
    rows, notes = paired_metrics([Run("offline", "", offline), Run("llm", "", llm)], baseline="offline")
    for note in notes:
        print(f"not compared: {note}")
    out: dict[str, Any] = {}
    for row in rows:
        if row.metric not in PAIRED or row.diff is None:
            continue
        key, scale = PAIRED[row.metric]
        print(
            f"llm - offline, paired {key} ({row.split}): {fmt(row.diff, scale, 2, '+')}, sign-flip p {row.p:.3g}"
        )
        out[f"paired_{key}"] = {**as_json(row.diff), "p": row.p, "split": row.split}
    return out


def server_speeds_lines(log: Path | None) -> list[str]:
    """The server log's lines (none without a log)."""
    if log is None or not log.exists():
        return []
    return log.read_text(encoding="utf-8", errors="replace").splitlines()


def server_speeds(log: Path | None, skip: int = 0) -> dict[str, float]:
    """Tokens/s of prompt evaluation and of generation, summed over the server log's timing lines.

    ``skip`` leaves out the log's first lines (those of earlier requests).
    """
    lines = server_speeds_lines(log)[skip:]
    if not lines:
        return {}
    sums = {"prompt eval": [0.0, 0], "eval": [0.0, 0]}
    for line in lines:
        m = _PERF.match(line)
        if m:
            sums[m.group(1)][0] += float(m.group(2))
            sums[m.group(1)][1] += int(m.group(3))
    return {
        f"{k.replace(' ', '_')}_tok_s": (n / (ms / 1000.0) if ms else math.nan) for k, (ms, n) in sums.items()
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--dataset", default="prochouse:val_seen")
    ap.add_argument("--agent", default="procompnav")
    ap.add_argument("--preset", default=None, help="config preset of both arms (e.g. textnav)")
    ap.add_argument("--role", choices=sorted(ROLES), default="proposer", help="the text role on the LLM")
    ap.add_argument("--calls", default=None, help="write every chat call (text, tokens, latency) here")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--base-url", default=None, help="a running server (default: start Gemma 3 270M)")
    ap.add_argument("--model-alias", default=DEFAULT_MODEL_ALIAS)
    ap.add_argument("--server-log", default=None, help="that server's log, for llama.cpp's timing lines")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument(
        "--no-logprobs",
        action="store_true",
        help="serve without all logits (faster prompts; the proposer asks for no logprobs)",
    )
    ap.add_argument("--python", default="", help="interpreter with llama_cpp (default: this one)")
    ap.add_argument("--set", dest="overrides", action="append", default=[], help="extra overrides, both arms")
    ap.add_argument("--skip-offline", action="store_true")
    ap.add_argument("--offline-run", default=None, help="records of an earlier offline run (same seed)")
    ap.add_argument("--skip-llm", action="store_true", help="only the offline arm (no server needed)")
    ap.add_argument("--out", default=None)
    ap.add_argument("--json", default=None, help="also write the numbers here")
    ap.add_argument(
        "--report-only",
        action="store_true",
        help="print the numbers of the records in --out/llm, --calls and --server-log; run nothing",
    )
    ap.add_argument(
        "--time-roles", type=int, default=0, metavar="N", help="only time N fixed calls of each text role"
    )
    args = ap.parse_args()
    out = Path(args.out or tempfile.mkdtemp(prefix="bench_local_llm_"))
    if args.time_roles:
        _time_roles_main(args, out)
        return

    results: dict[str, Any] = {"episodes": args.episodes, "dataset": args.dataset}
    arms: dict[str, list[dict]] = {}
    if not args.skip_offline:  # first, without a server (re-running into the same --out resumes)
        recs, wall = run_arm("offline", list(args.overrides), args, out)
        arms["offline"] = recs
        results["offline"] = summarize("offline", recs, wall)
    if args.skip_llm:
        return
    server = None
    log = None
    if args.report_only:  # the records, calls file and server log of an earlier (stopped) run
        log = Path(args.server_log) if args.server_log else None
        calls = calls_from_file(args.calls)
        proposals = {"calls": 0, "with_attribute": 0}
        arms["llm"] = list(read_records(out / "llm"))
        results["llm"] = summarize("llm", arms["llm"], math.nan)
    elif args.base_url is None:
        log = out / "server.log"
        out.mkdir(parents=True, exist_ok=True)
        server = LlamaServer(
            LlamaServerConfig(n_threads=args.threads, logits_all=not args.no_logprobs, python=args.python),
            log_path=log,
        ).start()
        base_url = server.base_url
        print(f"server {base_url} ready after {server.startup_s:.1f} s (log {log})")
    else:
        base_url = args.base_url
        log = Path(args.server_log) if args.server_log else None
    if not args.report_only:
        calls = record_calls(args.calls)
        proposals = count_proposals()
    try:
        role_sets, user = ROLES[args.role]
        if not args.report_only:
            llm_sets = [*endpoint_overrides(base_url, args.model_alias), *role_sets, *args.overrides]
            recs, wall = run_arm("llm", llm_sets, args, out, user)
            arms["llm"] = recs
            results["llm"] = summarize("llm", recs, wall)
    finally:
        if server is not None:
            server.stop()
    lat = sorted(c.latency_s for c in calls)
    if lat:
        p90 = lat[min(len(lat) - 1, int(0.9 * len(lat)))]
        prompt = statistics.fmean(c.prompt_tokens for c in calls)
        gen = statistics.fmean(c.completion_tokens for c in calls)
        through = sum(c.completion_tokens for c in calls) / sum(lat)
        print(
            f"chat calls {len(lat)}: latency mean {statistics.fmean(lat):.2f} s, median "
            f"{statistics.median(lat):.2f} s, p90 {p90:.2f} s; tokens per call: prompt {prompt:.0f}, "
            f"completion {gen:.0f}; completion tokens per second of call time {through:.1f}"
        )
        results["calls"] = {
            "n": len(lat),
            "latency_mean_s": statistics.fmean(lat),
            "latency_median_s": statistics.median(lat),
            "latency_p90_s": p90,
            "prompt_tokens_mean": prompt,
            "completion_tokens_mean": gen,
            "completion_tok_per_call_s": through,
            "finish_length": sum(c.finish_reason == "length" for c in calls),
        }
    if proposals["calls"]:
        share = proposals["with_attribute"] / proposals["calls"]
        print(
            f"proposer calls {proposals['calls']}: {proposals['with_attribute']} with a parsed attribute ({100 * share:.0f} %)"
        )
        results["proposer_calls"] = dict(proposals)
    speeds = server_speeds(log)
    if speeds:
        print(
            "server (llama.cpp timings): prompt eval {prompt_eval_tok_s:.0f} tok/s, generation "
            "{eval_tok_s:.1f} tok/s".format(**speeds)
        )
        results["server"] = speeds
    earlier = Path(args.offline_run) if args.offline_run else out / "offline"
    if "offline" not in arms and (earlier / "episodes.jsonl").exists():  # an earlier offline arm
        ids = {r["episode_id"] for r in arms["llm"]}
        arms["offline"] = [r for r in read_records(earlier) if r["episode_id"] in ids]
        results["offline"] = summarize("offline", arms["offline"], math.nan)
    for name, recs in arms.items():
        k, n = attribute_rounds(recs)
        if n:
            print(f"{name:8s} rounds with a discriminative attribute: {k} of {n} ({100 * k / n:.0f} %)")
            results.setdefault(name, {})["attribute_rounds"] = [k, n]
    if "offline" in arms:
        results.update(paired(arms["offline"], arms["llm"]))
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2, default=float), encoding="utf-8")
    print(f"records in {out}")


def _time_roles_main(args: argparse.Namespace, out: Path) -> None:
    server = None
    log: Path | None = None
    if args.base_url is None:
        out.mkdir(parents=True, exist_ok=True)
        log = out / "server.log"
        server = LlamaServer(
            LlamaServerConfig(n_threads=args.threads, python=args.python), log_path=log
        ).start()
        base_url, alias = server.base_url, server.config.model_alias
        print(f"server {base_url} ({alias}) ready after {server.startup_s:.1f} s (log {log})", flush=True)
    else:
        base_url, alias = args.base_url, args.model_alias
        log = Path(args.server_log) if args.server_log else None
    try:
        results = time_roles(base_url, alias, args.time_roles, args.overrides, log)
    finally:
        if server is not None:
            server.stop()
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2, default=float), encoding="utf-8")


if __name__ == "__main__":
    main()
