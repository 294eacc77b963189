"""Time a study as a participant feels it: how long the robot keeps them waiting.

A scripted participant (no browser: the page's own HTTP requests) answers at once, so every
second measured is the agent's or the server's. Printed per episode: the wait before the first
question (the robot explores), the waits between questions (``robot_s`` of the later answers),
the round trip from posting an answer to seeing the next question or the result (the last
answer's includes the drive to the chosen candidate), and the wall
time of the episode; then the totals.

Usage: python benchmarks/bench_study.py [--dataset 'prochouse:val_seen?n=3'] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
import urllib.request

from procompnav.eval.records import read_records
from procompnav.study.command import start_study


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", default="prochouse:val_seen?n=3")
    parser.add_argument("--out", default=None, help="study directory (default: a temporary one)")
    args = parser.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="bench_study_")
    t0 = time.perf_counter()
    server = start_study(args.dataset, out)
    server.start()
    setup = time.perf_counter() - t0
    url = server.url

    def state(v: int | None = None) -> dict:
        query = "api/state?page=bench" + ("" if v is None else f"&v={v}")
        with urllib.request.urlopen(url + query, timeout=120) as r:
            return json.load(r)

    def post(path: str, body: dict | None = None) -> None:
        req = urllib.request.Request(
            url + "api/" + path,
            data=json.dumps(body or {}).encode(),
            headers={"Content-Type": "application/json"},
        )
        urllib.request.urlopen(req, timeout=120).read()

    to_question: list[float] = []  # answer -> the next question
    to_result: list[float] = []  # the last answer -> the result (the drive to the choice included)
    started = time.perf_counter()
    post("enter", {"participant": "bench"})
    post("begin")
    s = state()
    k = 0
    sent: float | None = None
    while s["phase"] != "done":
        if s["phase"] == "question" and "question" in s:
            if sent is not None:
                to_question.append(time.perf_counter() - sent)
            sent = time.perf_counter()
            post("answer", {"qid": s["question"]["qid"], "answer": ("yes", "no")[k % 2]})
            k += 1
        elif s["phase"] == "result":
            if sent is not None:
                to_result.append(time.perf_counter() - sent)
            sent = None
            post("next")
        s = state(s["v"])  # the next change (the answer's own one at least)
    total = time.perf_counter() - started
    server.shutdown()
    server.study.close()

    records = read_records(f"{out}/bench")
    print(f"{args.dataset}: {len(records)} episodes, setup (models, simulator) {setup:.1f} s")
    print(f"{'episode':<28} {'questions':>9} {'first wait s':>12} {'between s (max)':>16} {'wall s':>7}")
    between_all = []
    for r in records:
        waits = [float(e["robot_s"]) for e in r["dialogue"]]
        between = waits[1:]
        between_all += between
        shown = f"{max(between):.3f}" if between else "-"
        print(
            f"{r['episode_id']:<28} {len(waits):>9} {waits[0] if waits else float('nan'):>12.2f} "
            f"{shown:>16} {float(r['runtime']['wall_s']):>7.1f}"
        )
    if between_all:
        print(
            f"between questions: median {statistics.median(between_all):.3f} s, max {max(between_all):.3f} s "
            f"over {len(between_all)} waits"
        )
    for name, values in (("answer -> next question", to_question), ("last answer -> result", to_result)):
        if values:
            print(
                f"{name}: median {statistics.median(values):.3f} s, max {max(values):.3f} s over {len(values)}"
            )
    print(f"whole study with instant answers: {total:.1f} s")


if __name__ == "__main__":
    main()
