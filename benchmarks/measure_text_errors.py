"""Measured yes/no error rates of a served text model, per attribute kind, on questions agents asked.

    python benchmarks/measure_text_errors.py build --records runs/a runs/b --out docs/measured/questions.jsonl
    python benchmarks/measure_text_errors.py build --base old.jsonl --records runs/c --out new.jsonl  # old ids kept
    python benchmarks/measure_text_errors.py measure --questions docs/measured/questions.jsonl \
        --answers runs/text_errors/answers.jsonl            # starts SmolLM2 itself; resumable
    python benchmarks/measure_text_errors.py table --questions docs/measured/questions.jsonl \
        --answers runs/text_errors/answers.jsonl --json docs/measured/text_errors.json --md docs/measured/text_errors.md

``build`` reads the yes/no questions of eval records (``episodes.jsonl``: each dialogue entry with
an attribute the oracle user could judge), de-duplicates them by (scene, target, attribute), and
writes each with the target's ground-truth description and the oracle user's truth
(:class:`~procompnav.users.knowledge.OracleKnowledge` on the regenerated ProcHouse scene: the
closed-world rule of the oracle user) and its kind: ``relation`` (the phrase names a nearby
object), else the own slot it names (``colour``, ``material``, ``size``, ``shape``), ``mixed`` for
several own slots. Each question names the run it came from (``source``: the run directory) and
the agent that asked it (``agent``: the record's). ``--base`` starts from an earlier question set:
its questions keep their rows and ids, and the records' questions not in it are appended, so that
answers measured on the earlier set stay valid for the larger one.

``measure`` asks each question of two roles on the served model: the text user
(:class:`~procompnav.users.vlm.TextUser`, the target's description in the prompt, the question
as the agents ask it) and the TextNav verifier (:class:`LLMTextGoalVerifier`, description A = "the
[category] has this property: ATTRIBUTE", description B = the target's description). Each reply
is parsed, re-asked when undecidable, and written as it arrives (the run resumes where it
stopped); an undecidable reply is counted as such, never as a yes.

``table`` prints and writes, per role and kind (then per source run, ``all from RUN``): questions, decided, wrong among the decided
(the error rate, with a 95 % interval resampling targets), undecided, and the share of "yes"
answers beside the share of true ones.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from procompnav.backends.offline.facts import Nearby
from procompnav.backends.offline.parsing import parse_claims
from procompnav.eval.records import read_records
from procompnav.sim.prochouse.generator import generate_house, seed_of_scene
from procompnav.users.knowledge import OracleKnowledge

KINDS = ("colour", "material", "size", "shape", "relation", "mixed")
#: kinds counted together: the oracle user's one knob for material, shape and size (user.attribute_error_rate)
POOLED = {"attribute": ("material", "size", "shape")}
_SLOT_KIND = {"color": "colour", "material": "material", "size": "size", "shape": "shape"}
VERIFIER_REFERENCE = "The [{category}] has this property: {attribute}."


def kind_of(attribute: str, category: str) -> str | None:
    """The attribute kind of a phrase, or ``None`` when it makes no claim the oracle can judge."""
    claims = parse_claims(attribute, category)
    if not claims:
        return None
    if any(c.slot == "nearby" and isinstance(c.value, Nearby) for c in claims):
        return "relation"
    kinds = {_SLOT_KIND.get(c.slot, c.slot) for c in claims}
    return kinds.pop() if len(kinds) == 1 else "mixed"


def _key(scene_id: str, target: int, attribute: str) -> tuple[str, int, str]:
    return (scene_id, target, " ".join(str(attribute).lower().split()))


def build(records: list[Path], out: Path, limit: int, base: Path | None = None) -> int:
    """Write the question set of ``records`` to ``out``; returns how many questions it holds.

    With ``base``, the set starts with that file's questions (ids kept) and appends only new ones.
    """
    houses: dict[str, Any] = {}
    rows: list[dict[str, Any]] = _read_jsonl(base) if base is not None else []
    if [r["id"] for r in rows] != list(range(len(rows))):
        raise SystemExit(f"error: the ids of {base} are not 0..{len(rows) - 1} in order")
    seen = {_key(r["scene_id"], int(r["target_id"]), r["attribute"]) for r in rows}
    for run in records:
        for rec in read_records(run):
            scene_id, target = str(rec["scene_id"]), int(rec["target_id"])
            for entry in rec.get("dialogue") or []:
                attribute = entry.get("attribute")
                if entry.get("kind") != "yes_no" or not attribute or entry.get("unanswerable"):
                    continue
                category = str(rec["object_category"])
                key = _key(scene_id, target, attribute)
                kind = kind_of(attribute, category)
                if key in seen or kind is None:
                    continue
                seen.add(key)
                if scene_id not in houses:
                    seed = seed_of_scene(scene_id)
                    if seed is None:
                        raise SystemExit(f"error: {scene_id!r} is not a ProcHouse scene")
                    houses[scene_id] = generate_house(seed).scene_graph
                knowledge = OracleKnowledge(houses[scene_id], target)
                if knowledge.category != category:
                    raise SystemExit(
                        f"error: target {target} of {scene_id} is a {knowledge.category}, not a {category}"
                    )
                rows.append(
                    {
                        "id": len(rows),
                        "scene_id": scene_id,
                        "episode_id": rec["episode_id"],
                        "target_id": target,
                        "category": category,
                        "attribute": str(attribute),
                        "kind": kind,
                        "truth": bool(knowledge.holds(attribute)),
                        "description": knowledge.description(),
                        "source": run.name,
                        "agent": str(rec.get("agent") or ""),
                    }
                )
                if limit and len(rows) >= limit:
                    break
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("".join(json.dumps(r) + "\n" for r in rows), encoding="utf-8")
    return len(rows)


def _read_jsonl(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]


def measure(args: argparse.Namespace) -> None:
    """Ask every question of each role, appending each answer to ``args.answers`` as it arrives."""
    from procompnav.backends.remote import ChatClient, ChatEndpointConfig, LLMTextGoalVerifier
    from procompnav.backends.remote.llama_server import LlamaServer, LlamaServerConfig
    from procompnav.core.types import Question
    from procompnav.errors import MalformedResponse
    from procompnav.users.vlm import TextUser

    questions = [
        q for q in _read_jsonl(Path(args.questions)) if args.first <= q["id"] < (args.last or 1 << 30)
    ]
    answers = Path(args.answers)
    answers.parent.mkdir(parents=True, exist_ok=True)
    done = {(a["role"], a["id"]) for a in _read_jsonl(answers)}
    server = None
    base_url = args.base_url
    if base_url is None:
        server = LlamaServer(
            LlamaServerConfig(model_path=args.model, n_threads=args.threads), log_path=args.server_log
        )
        server.start()
        base_url, alias = server.base_url, server.config.model_alias
        print(f"server {base_url} ({alias}) ready after {server.startup_s:.1f} s", flush=True)
    else:
        alias = args.model_alias
    endpoint = ChatEndpointConfig(
        base_url=base_url, model=alias, timeout_s=600.0, max_retries=1, backoff_s=0.1, prompts=args.prompts
    )
    try:
        with ChatClient(endpoint) as client, answers.open("a", encoding="utf-8") as fh:
            for (
                role
            ) in args.roles:  # one role at a time: its worked examples stay in the server's prompt cache
                verifier = LLMTextGoalVerifier(client)
                for q in questions:
                    if (role, q["id"]) in done:
                        continue
                    t0 = time.perf_counter()
                    before = client.stats.calls
                    row: dict[str, Any] = {"role": role, "id": q["id"], "value": None, "error": None}
                    if role == "user":
                        question = Question(
                            text=f"Does it have {q['attribute']}?",
                            kind="yes_no",
                            category=q["category"],
                            attribute=q["attribute"],
                        )
                        answer = TextUser(client, q["description"]).answer(question)
                        row.update(value=answer.value, error=answer.error, text=answer.text)
                    else:
                        reference = VERIFIER_REFERENCE.format(
                            category=q["category"], attribute=q["attribute"]
                        )
                        try:
                            row["value"] = verifier.verify(reference, q["description"], q["category"])
                            row["p_yes"] = verifier.last_p_yes
                        except MalformedResponse as exc:
                            row.update(error=str(exc), text=exc.raw)
                    row.update(calls=client.stats.calls - before, seconds=round(time.perf_counter() - t0, 3))
                    fh.write(json.dumps(row) + "\n")
                    fh.flush()
                    if args.verbose:
                        print(
                            f"{role} {q['id']} {q['kind']} truth={q['truth']} -> {row['value']} ({row['seconds']} s)",
                            flush=True,
                        )
    finally:
        if server is not None:
            server.stop()


def _cluster_interval(
    wrong: list[tuple[str, int]], resamples: int = 2000, seed: int = 0
) -> tuple[float, float]:
    """95 % percentile bootstrap interval of the error rate, resampling targets (their questions together)."""
    by_target: dict[str, list[int]] = defaultdict(list)
    for target, w in wrong:
        by_target[target].append(w)
    groups = list(by_target.values())
    if len(groups) < 2:
        return (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    sums = np.array([sum(g) for g in groups], float)
    counts = np.array([len(g) for g in groups], float)
    idx = rng.integers(0, len(groups), size=(resamples, len(groups)))
    rates = sums[idx].sum(1) / counts[idx].sum(1)
    lo, hi = np.percentile(rates, [2.5, 97.5])
    return (float(lo), float(hi))


def table(questions: list[dict[str, Any]], answers: list[dict[str, Any]]) -> dict[str, Any]:
    """Per role and kind: counts, error rate among decided answers with its interval, yes shares."""
    by_id = {q["id"]: q for q in questions}
    out: dict[str, Any] = {"questions": len(questions), "roles": {}}
    for role in sorted({a["role"] for a in answers}):
        rows = [a for a in answers if a["role"] == role and a["id"] in by_id]
        per: dict[str, Any] = {}
        # then each source run's questions (the agent that asked them), in the set's order
        sources = [f"all from {s}" for s in dict.fromkeys(q.get("source", "") for q in questions)]
        for kind in (*KINDS, *POOLED, "all", *(sources if len(sources) > 1 else ())):
            members = POOLED.get(kind, (kind,))
            sel = [
                a
                for a in rows
                if kind == "all"
                or by_id[a["id"]]["kind"] in members
                or kind == f"all from {by_id[a['id']].get('source', '')}"
            ]
            if not sel:
                continue
            decided = [a for a in sel if a["value"] is not None]
            wrong = [
                (
                    f"{by_id[a['id']]['scene_id']}/{by_id[a['id']]['target_id']}",
                    int(a["value"] != by_id[a["id"]]["truth"]),
                )
                for a in decided
            ]
            n_wrong = sum(w for _, w in wrong)
            lo, hi = _cluster_interval(wrong)
            truths = [by_id[a["id"]]["truth"] for a in decided]
            # one-sided rates: "yes" among the false questions, "no" among the true ones
            on_false = [w for w, t in zip(wrong, truths, strict=True) if not t]
            on_true = [w for w, t in zip(wrong, truths, strict=True) if t]
            per[kind] = {
                "questions": len(sel),
                "decided": len(decided),
                "undecided": len(sel) - len(decided),
                "wrong": n_wrong,
                "error_rate": n_wrong / len(decided) if decided else math.nan,
                "error_rate_ci": [lo, hi],
                "yes_share": sum(bool(a["value"]) for a in decided) / len(decided) if decided else math.nan,
                "true_share": sum(truths) / len(truths) if truths else math.nan,
                "false_yes": sum(1 for a in decided if a["value"] and not by_id[a["id"]]["truth"]),
                "false_no": sum(1 for a in decided if not a["value"] and by_id[a["id"]]["truth"]),
                "false_yes_rate": sum(w for _, w in on_false) / len(on_false) if on_false else math.nan,
                "false_yes_rate_ci": list(_cluster_interval(on_false)),
                "false_no_rate": sum(w for _, w in on_true) / len(on_true) if on_true else math.nan,
                "false_no_rate_ci": list(_cluster_interval(on_true)),
                "seconds_per_question": float(np.mean([a["seconds"] for a in sel])),
                "calls_per_question": float(np.mean([a["calls"] for a in sel])),
            }
        out["roles"][role] = per
    return out


def _pct(x: float) -> str:
    return "—" if math.isnan(x) else f"{100 * x:.0f} %"


def markdown(result: dict[str, Any], title: str) -> str:
    lines = [
        f"# {title}",
        "",
        f"{result['questions']} questions. Error rate = wrong answers among decided ones (95 % interval, "
        "targets resampled); undecided = no yes/no after the re-asks (never counted as an answer); "
        "yes on false = false yes among the false questions, no on true = false no among the true ones.",
        "",
        "| role | kind | questions | decided | undecided | wrong | error rate [95 % CI] | false yes | false no | yes on false | no on true | answered yes | true | s / question |",
        "|---|---|---:|---:|---:|---:|:---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for role, per in result["roles"].items():
        for kind, r in per.items():
            lo, hi = r["error_rate_ci"]
            ci = (
                f"{100 * r['error_rate']:.1f} [{100 * lo:.1f}, {100 * hi:.1f}]"
                if not math.isnan(lo)
                else f"{100 * r['error_rate']:.1f}"
            )
            lines.append(
                f"| {role} | {kind} | {r['questions']} | {r['decided']} | {r['undecided']} | {r['wrong']} | {ci} | "
                f"{r['false_yes']} | {r['false_no']} | {_pct(r['false_yes_rate'])} | {_pct(r['false_no_rate'])} | "
                f"{100 * r['yes_share']:.0f} % | {100 * r['true_share']:.0f} % | "
                f"{r['seconds_per_question']:.1f} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    sub = ap.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build the question set from eval records")
    b.add_argument("--records", nargs="+", required=True, help="run directories (episodes.jsonl)")
    b.add_argument("--out", required=True, help="question set (JSONL)")
    b.add_argument("--limit", type=int, default=0, help="keep the first N questions (0: all)")
    b.add_argument("--base", default=None, help="an earlier question set to keep first, ids unchanged")
    m = sub.add_parser("measure", help="ask the questions of the served model")
    m.add_argument("--questions", required=True)
    m.add_argument("--answers", required=True, help="answers (JSONL, appended; resumes)")
    m.add_argument("--roles", nargs="+", choices=("user", "verifier"), default=["user", "verifier"])
    m.add_argument("--prompts", default="small", help="prompt set (models.remote.llm.prompts)")
    m.add_argument("--base-url", default=None, help="a running server (default: start the default model)")
    m.add_argument("--model-alias", default="smollm2-135m-instruct")
    m.add_argument("--model", default="", help="GGUF file or packaged model for the server this starts")
    m.add_argument("--threads", type=int, default=0)
    m.add_argument("--server-log", default=None)
    m.add_argument(
        "--first", type=int, default=0, help="first question id to ask (several runs can share the set)"
    )
    m.add_argument("--last", type=int, default=0, help="ask ids below this one (0: to the end)")
    m.add_argument("-v", "--verbose", action="store_true")
    t = sub.add_parser("table", help="error rates per role and kind")
    t.add_argument("--questions", required=True)
    t.add_argument(
        "--answers", nargs="+", required=True, help="answer files (the first answer per role and id counts)"
    )
    t.add_argument("--json", default=None)
    t.add_argument("--md", default=None)
    t.add_argument("--title", default="Measured yes/no error rates")
    args = ap.parse_args(argv)
    if args.command == "build":
        n = build(
            [Path(r) for r in args.records],
            Path(args.out),
            args.limit,
            Path(args.base) if args.base else None,
        )
        qs = _read_jsonl(Path(args.out))
        kinds = {k: sum(q["kind"] == k for q in qs) for k in KINDS}
        print(f"{n} questions -> {args.out}: " + ", ".join(f"{k} {v}" for k, v in kinds.items() if v))
        print(f"true: {sum(q['truth'] for q in qs)} of {n}")
        return 0
    if args.command == "measure":
        measure(args)
        return 0
    merged: dict[tuple[str, int], dict[str, Any]] = {}
    for path in args.answers:
        for a in _read_jsonl(Path(path)):
            merged.setdefault((a["role"], a["id"]), a)
    result = table(_read_jsonl(Path(args.questions)), list(merged.values()))
    text = markdown(result, args.title)
    sys.stdout.write(text)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    if args.md:
        Path(args.md).write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
