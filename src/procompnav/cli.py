r"""The ``procompnav`` command line: demo, eval, report, benchmark, dataset, doctor and config.

Usage examples::

    procompnav demo                                  # one episode on ProcHouse, oracle user
    procompnav demo --user human --seed 3 --out demo_out
    procompnav demo --rerun                          # + episode.rrd, a Rerun recording
    procompnav view procompnav_demo/episode.rrd      # open it in the Rerun viewer
    procompnav eval --agent procompnav --dataset prochouse:val_seen --episodes 20 --workers 2 \
        --out runs/pcn_seen                          # re-running the same command resumes
    procompnav eval --agent aiuta --dataset prochouse:val_seen --out runs/aiuta_seen
    procompnav eval --agent procompnav --dataset prochouse:val_seen --preset tau_0.7 --out runs/tau07
    procompnav eval --agent procompnav --dataset coin:val_unseen --episodes-dir data/coin \
        --backend ray --ray-address auto --workers 8 --shard 0/4 --out runs/unseen_0
    procompnav report runs/pcn_seen runs/aiuta_seen --out report/ --maps 5
    procompnav benchmark --agents procompnav,pooled,aiuta --splits val_seen,val_unseen \
        --presets paper --episodes 300 --workers 2 --out runs/matrix   # runs/matrix/report/
    procompnav dataset generate --benchmark coin --split val_seen --episodes 50 --seed 0 --out data/ph
    procompnav dataset stats prochouse:val_seen
    procompnav dataset render prochouse:val_seen/0 --out renders/
    procompnav doctor
    procompnav config show --preset paper --set rcj.tau=0.7
    procompnav config presets
    procompnav serve-llm                             # a real LLM on this CPU (the local-llm extra)
    procompnav study --dataset prochouse:val_seen --out study/   # people answer in the browser

Exit codes: 0 success; 1 some episodes errored (``eval``, ``benchmark``), the user answered none
of the questions of a run, or the demo episode errored; 2 a usage, configuration, dataset,
dependency or output error (one ``error:`` line says what to fix; docs/runs.md lists them).
"""

from __future__ import annotations

import argparse
import errno
import logging
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import procompnav
from procompnav import plugins
from procompnav.errors import ProCompNavError, UnknownPlugin, WorkerCrashed
from procompnav.eval.untrusted import terminal_text

__all__ = ["build_parser", "main"]


def _add_run_flags(p: argparse.ArgumentParser, workers_help: str) -> None:
    """``--workers``, ``--user`` and ``--backend`` of ``eval`` and ``benchmark``: aliases of ``--set``."""
    p.add_argument(
        "--workers", type=int, default=None, help=f"{workers_help}: --set eval.workers=N (default 1)"
    )
    user_type, user_names = _plugin_flag("user", exclude=("human",))
    p.add_argument(
        "--user",
        default=None,
        type=user_type,
        metavar="USER",
        help=f"user simulator kind: {user_names} (--set user.kind=USER; llm: a text LLM reading the "
        "target's description)",
    )
    p.add_argument(
        "--backend", default=None, choices=("local", "ray"), help="--set eval.backend=B (default local)"
    )


def _plugin_flag(table: str, exclude: tuple[str, ...] = ()) -> tuple[Any, str]:
    """An argparse ``type`` taking a name of the plug-in ``table`` or a ``package.module:Name``, and its help.

    The names come from :mod:`procompnav.plugins` (the same tables the components are built
    from); ``exclude`` leaves out names this command cannot run (e.g. a human user in ``eval``).
    """
    names = [n for n in plugins.choices(table) if n not in exclude]

    def parse(value: str) -> str:
        if value in exclude:
            raise argparse.ArgumentTypeError(
                f"{table} {value!r} cannot be used with this command; choose one of {names} "
                "or write 'package.module:Name'"
            )
        try:
            plugins.check(table, value)
        except UnknownPlugin as exc:
            raise argparse.ArgumentTypeError(str(exc)) from exc
        return value

    parse.__name__ = table  # argparse names the type in its error message
    return parse, f"{' | '.join(names)} | package.module:Name"


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--preset",
        default=None,
        help="preset name (see `procompnav config presets`) or YAML path; a+b merges presets left to right",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config field, e.g. rcj.tau=0.7 (repeatable)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every command (tests and docs use it)."""
    parser = argparse.ArgumentParser(
        prog="procompnav",
        description="ProCompNav: proactive instance navigation with comparative judgment.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Run `procompnav COMMAND --help` for a command's options.",
    )
    parser.add_argument("--version", action="version", version=f"procompnav {procompnav.__version__}")
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="more logging (-v info, -vv debug)"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser(
        "demo",
        help="one ProCompNav episode on ProcHouse, end to end, with pictures",
        description="One ProCompNav episode on ProcHouse, end to end: the dialogue printed live; "
        "target.png, map.png, episode.gif, record.json and collages/ written to --out.",
    )
    user_type, user_names = _plugin_flag("user", exclude=("llm",))
    p.add_argument(
        "--user",
        default="oracle",
        type=user_type,
        metavar="USER",
        help=f"who answers the questions: {user_names} (default: oracle, the ground truth; human: you)",
    )
    p.add_argument("--seed", type=int, default=0, help="picks and seeds the episode (default: 0)")
    p.add_argument("--episode", default=None, help="episode id to play instead of the seed's")
    p.add_argument(
        "--dataset", default="prochouse:val_seen", help="dataset spec (default: prochouse:val_seen)"
    )
    p.add_argument("--out", default="procompnav_demo", help="output directory (default: procompnav_demo)")
    p.add_argument("--no-gif", action="store_true", help="skip the animation (written by default)")
    p.add_argument(
        "--rerun",
        action="store_true",
        help="also write episode.rrd, a Rerun recording of every step (needs procompnav[viz]); "
        "open it with `procompnav view`",
    )
    _add_config_args(p)

    p = sub.add_parser("view", help="open Rerun recordings (.rrd) in the Rerun viewer (procompnav[viz])")
    p.add_argument("files", nargs="+", metavar="FILE.rrd")
    p.add_argument(
        "--web", action="store_true", help="serve the web viewer on localhost instead of opening a window"
    )

    p = sub.add_parser("eval", help="evaluate an agent on a dataset into a resumable run directory")
    agent_type, agent_names = _plugin_flag("agent")
    p.add_argument(
        "--agent",
        required=True,
        type=agent_type,
        metavar="AGENT",
        help=f"{agent_names} (--set agent.name=AGENT)",
    )
    p.add_argument(
        "--dataset",
        required=True,
        help=" | ".join(
            [*(f"{kind}:SPLIT" for kind in plugins.DATASET_KINDS), "DIR", "package.module:loader:REST"]
        ),
    )
    p.add_argument("--episodes", type=int, default=0, help="first N episodes (0: all)")
    p.add_argument("--seed", type=int, default=0, help="run seed; episode seeds derive from it")
    _add_run_flags(p, "parallel workers")
    p.add_argument("--ray-address", default=None, help="Ray cluster address (default: a local Ray instance)")
    p.add_argument(
        "--gpus-per-worker",
        type=float,
        default=None,
        help="GPUs per Ray worker: --set eval.gpus_per_worker=G",
    )
    p.add_argument(
        "--shard", default=None, metavar="I/N", help="run only every N-th episode from I (0-based)"
    )
    p.add_argument("--episodes-dir", default=None, help="episode files of coin:/textnav: datasets")
    p.add_argument("--scenes-dir", default=None, help="scene cache directory")
    p.add_argument("--label", default=None, help="name of this run in reports")
    p.add_argument(
        "--force",
        action="store_true",
        help="in a run dir holding another run (agent, seed, config), move its records to "
        "OUT/replaced-<time>/ and start afresh",
    )
    p.add_argument("--retry-errors", action="store_true", help="run errored episodes again")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--prefix-cache",
        default=None,
        metavar="DIR",
        help="procompnav and pooled: leave each episode's state where their common pool stage ends "
        "in DIR, or play on from one left there by the other (the same records; 10-15 MB a file). "
        "DIR must be owned by you and not writable by others (else exit 2): the files are pickles, "
        "signed with DIR/hmac-key, and one this cache did not write is refused, never loaded",
    )
    p.add_argument("--out", required=True, help="run directory")
    _add_config_args(p)

    p = sub.add_parser(
        "report",
        help="tables, plots and maps from run directories (never re-runs)",
        description="Tables, plots and per-episode maps from run directories; never re-runs an "
        "episode. Settings not given as flags come from each run's saved config.yaml "
        "(eval.maps_limit, eval.step_bin, sim.house), i.e. from the --preset/--set of its "
        "`procompnav eval`.",
    )
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    p.add_argument("--out", required=True, help="report directory")
    p.add_argument("--labels", nargs="+", default=None, help="one label per RUN_DIR")
    p.add_argument(
        "--maps",
        type=int,
        default=None,
        help="per-episode maps per run (0: none; default: each run's eval.maps_limit, as saved in "
        "its config.yaml by `procompnav eval`, 20 unless set)",
    )
    p.add_argument(
        "--step-bin",
        type=int,
        default=None,
        help="termination histogram bin width in steps (default: eval.step_bin saved with the "
        "first RUN_DIR, 100 unless set)",
    )

    _add_paired_args(p)
    _add_benchmark_parser(sub)

    p = sub.add_parser("dataset", help="generate, inspect and render episode datasets")
    dsub = p.add_subparsers(dest="dataset_command", metavar="ACTION")
    g = dsub.add_parser("generate", help="generate a ProcHouse benchmark split")
    g.add_argument("--benchmark", required=True, choices=("coin", "textnav"))
    g.add_argument("--split", required=True)
    g.add_argument("--episodes", type=int, required=True)
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--out", required=True)
    _add_config_args(g)
    s = dsub.add_parser("stats", help="statistics of a dataset")
    s.add_argument("dataset", help="DIR, prochouse:SPLIT, coin:SPLIT or textnav:SPLIT (with --episodes-dir)")
    s.add_argument("--episodes-dir", default=None, help="episode files of coin:/textnav: datasets")
    s.add_argument("--scenes-dir", default=None, help="scene cache directory")
    _add_config_args(s)
    r = dsub.add_parser(
        "render",
        help="a rendered frame and a top-down map of a scene (prochouse-s3) or episode (prochouse:val_seen/0)",
    )
    r.add_argument("target", metavar="SCENE_OR_EPISODE")
    r.add_argument("--out", required=True)
    _add_config_args(r)

    d = sub.add_parser(
        "doctor",
        help="check the installation: extras, renderer, model servers",
        description="Check the installation: extras, renderers, simulators, and whether the "
        "configured model servers (models.remote.llm/.vlm base_url of --preset/--set) answer.",
    )
    _add_config_args(d)

    p = sub.add_parser("config", help="show the resolved configuration or list presets")
    csub = p.add_subparsers(dest="config_command", metavar="ACTION")
    c = csub.add_parser("show", help="print the resolved config as YAML")
    _add_config_args(c)
    csub.add_parser("presets", help="list the shipped presets")

    from procompnav import serve_llm
    from procompnav.study import command as study_command

    serve_llm.add_parser(sub)
    study_command.add_parser(sub)
    _add_verbose(parser)
    return parser


def _add_paired_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--baseline",
        default=None,
        metavar="LABEL",
        help="reference run of the paired table paired.{md,csv,tex} (default: the first run)",
    )


def _csv_list(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


def _add_benchmark_parser(sub: Any) -> None:
    p = sub.add_parser(
        "benchmark",
        help="evaluate a matrix of agents x splits x presets, one run dir per cell, then report it",
        description="Runs `procompnav eval` for every agent x split x preset into "
        "OUT/runs/PRESET/SPLIT/AGENT (re-running resumes every cell), then writes the report of "
        "all cells into OUT/report: one row per agent and preset, splits as columns, intervals, "
        "and paired differences against the first row (or --baseline).",
    )
    p.add_argument("--agents", required=True, type=_csv_list, help="comma-separated, e.g. procompnav,pooled")
    p.add_argument(
        "--splits",
        required=True,
        type=_csv_list,
        help="comma-separated ProcHouse splits (val_seen,val_unseen) or dataset specs",
    )
    p.add_argument(
        "--presets", default=["paper"], type=_csv_list, help="comma-separated presets (default: paper)"
    )
    p.add_argument(
        "--episodes", type=int, default=0, help="first N episodes per split (0: all; >100 generates N)"
    )
    p.add_argument("--seed", type=int, default=0, help="run seed of every cell")
    p.add_argument(
        "--worlds",
        default=None,
        metavar="WORLDS",
        help="run every cell once per ProcHouse world (prochouse:SPLIT?n=N&seed=S): 'test' (this "
        "release's test worlds, derived from its version), 'test:K', 'dev' (the development worlds) "
        "or seeds S1,S2,...; the report pools them and gives each world (docs/evaluation-protocol.md)",
    )
    _add_run_flags(p, "parallel workers per cell")
    p.add_argument("--ray-address", default=None, help="Ray cluster address")
    p.add_argument("--episodes-dir", default=None, help="episode files of coin:/textnav: datasets")
    p.add_argument("--scenes-dir", default=None, help="scene cache directory")
    p.add_argument("--maps", type=int, default=0, help="per-episode maps per row in the report")
    p.add_argument("--no-report", action="store_true", help="run the cells only")
    p.add_argument(
        "--force",
        action="store_true",
        help="a cell holding another run: move its records aside (RUN_DIR/replaced-<time>/) and start afresh",
    )
    p.add_argument("--retry-errors", action="store_true", help="run errored episodes again")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument(
        "--no-share-prefix",
        action="store_true",
        help="play every episode of pooled from its start, not on from procompnav's state where their "
        "common pool stage ends (the same records; pooled then costs about as much as procompnav, not a fifth). "
        "Without it those states go to OUT/prefix-cache/, which must be owned by you and not writable "
        "by others (else exit 2; made 0700)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config field on top of every preset (repeatable)",
    )
    _add_paired_args(p)
    p.add_argument("--out", required=True, help="matrix directory")


def _worlds(text: str | None) -> tuple[int, ...] | None:
    """``--worlds`` as world seeds (None without the flag); prints the seeds a word stands for."""
    if text is None:
        return None
    from procompnav.eval.worlds import parse_worlds

    seeds = parse_worlds(text)
    print(f"worlds {text}: seeds {','.join(map(str, seeds))}", flush=True)
    return seeds


def _cmd_benchmark(args: argparse.Namespace) -> int:
    from procompnav.eval.benchmark import run_matrix

    # the flags that name config fields are --sets on every cell (applied before the explicit ones)
    result = run_matrix(
        args.agents,
        args.splits,
        args.presets,
        args.out,
        episodes=args.episodes or None,
        seed=args.seed,
        overrides=[*_aliases(args), *(args.overrides or [])],
        episodes_dir=args.episodes_dir,
        scenes_dir=args.scenes_dir,
        ray_address=args.ray_address,
        force=args.force,
        retry_errors=args.retry_errors,
        progress=False if args.no_progress else None,
        report=not args.no_report,
        baseline=args.baseline,
        maps=args.maps,
        share_prefix=not args.no_share_prefix,
        worlds=_worlds(args.worlds),
    )
    for cell, summary in result.summaries:
        split = cell.split if cell.world is None else f"{cell.split} @{cell.world}"
        print(
            f"{cell.label:<28} {split:<18} {summary.episodes:>4} episodes  SR {100 * summary.sr:5.1f}  "
            f"SPL {100 * summary.spl:5.1f}  errors {summary.errors}  {summary.run_dir}"
        )
    if result.report_dir is not None:
        from procompnav.eval.html_report import INDEX_FILE

        print(terminal_text((result.report_dir / "tables.md").read_text(encoding="utf-8")))
        print(f"wrote {len(result.report)} files to {result.report_dir}")
        print(f"open: {result.report[INDEX_FILE]}")
    if result.errors:
        print(f"{result.errors} episode(s) errored; see 'error' in the cells' records", file=sys.stderr)
    silent = [(cell, s) for cell, s in result.summaries if s.no_answers]
    for cell, summary in silent:
        print(
            f"{cell.label} on {cell.split}: "
            + _NO_ANSWERS.format(asked=summary.data["user_questions"]).removeprefix("error: "),
            file=sys.stderr,
        )
    return 1 if result.errors or silent else 0


def _add_verbose(parser: argparse.ArgumentParser) -> None:
    """``-v`` after the command as well as before it (``procompnav eval ... -v``)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                sub.add_argument(
                    "-v",
                    "--verbose",
                    action="count",
                    default=argparse.SUPPRESS,
                    help="more logging (-v info, -vv debug)",
                )
                _add_verbose(sub)


# flags that name a config field are aliases of `--set FIELD=VALUE` (benchmark's --agents is a
# list of cells, not one field, so it stays a flag of the matrix)
_FLAG_FIELDS = {
    "eval": {
        "agent": "agent.name",
        "user": "user.kind",
        "workers": "eval.workers",
        "backend": "eval.backend",
        "gpus_per_worker": "eval.gpus_per_worker",
    },
    "demo": {"user": "user.kind"},
    "benchmark": {"user": "user.kind", "workers": "eval.workers", "backend": "eval.backend"},
}


def _aliases(args: argparse.Namespace) -> list[str]:
    """The ``--set FIELD=VALUE`` of each flag of :data:`_FLAG_FIELDS` given on the command line."""
    fields = _FLAG_FIELDS.get(getattr(args, "command", ""), {})
    return [
        f"{field}={getattr(args, flag)}" for flag, field in fields.items() if getattr(args, flag) is not None
    ]


def _config(args: argparse.Namespace, defaults: tuple[str, ...] = ()) -> Any:
    """The run's config: preset, the command's own ``defaults``, its flag aliases, then ``--set``.

    The one place where flags become config fields: a flag of :data:`_FLAG_FIELDS` given on the
    command line is the ``--set FIELD=VALUE`` it names, applied before the explicit ``--set``s.
    """
    from procompnav.config import load_config

    return load_config(args.preset, [*defaults, *_aliases(args), *(args.overrides or [])])


def _label(args: argparse.Namespace) -> str:
    if args.label:
        return str(args.label)
    parts = [p for p in [args.preset, *args.overrides] if p]
    return f"{args.agent} ({'; '.join(parts)})" if parts else str(args.agent)


def _num(value: Any, fmt: str) -> str:
    """``value`` formatted, or "–" where it has no value (NQ of a run without questions: NaN)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        return "–"
    return "–" if math.isnan(x) else format(x, fmt)


def _pct(value: Any) -> str:
    """A rate (a fraction) as a percentage with one decimal, "–" where undefined."""
    try:
        return _num(100.0 * float(value), ".1f")
    except (TypeError, ValueError):
        return "–"


def _print_eval_header(info: dict[str, Any]) -> None:
    backend = "" if info["backend"] == "local" else f" ({info['backend']})"
    done = f", {info['done']} already done" if info["done"] else ""
    print(
        f"eval {info['agent']} on {info['dataset']}: {info['to_run']} of {info['selected']} episodes to "
        f"run{done}, {info['workers']} worker(s){backend} -> {info['out']}",
        flush=True,
    )


def _cmd_eval(args: argparse.Namespace) -> int:
    from procompnav.eval.runner import evaluate

    cfg = _config(args)  # --agent, --user, --workers, --backend, --gpus-per-worker are in it
    summary = evaluate(
        cfg,
        args.dataset,
        None,
        args.out,
        episodes=args.episodes or None,
        seed=args.seed,
        episodes_dir=args.episodes_dir,
        scenes_dir=args.scenes_dir,
        ray_address=args.ray_address,
        force=args.force,
        shard=args.shard,
        retry_errors=args.retry_errors,
        label=_label(args),
        progress=False if args.no_progress else None,
        on_start=_print_eval_header,
        prefix_cache=args.prefix_cache,
    )
    print(
        f"{summary.episodes} episodes: SR {_pct(summary.sr)}  SPL {_pct(summary.spl)}  "
        f"NQ {_num(summary.nq, '.2f')}  RL {_num(summary.rl, '.1f')}  "
        f"distractor SR {_pct(summary.distractor_sr)}  errors {summary.errors}"
    )
    print(f"records: {Path(args.out) / 'episodes.jsonl'}\nsummary: {Path(args.out) / 'summary.json'}")
    if summary.errors:
        print(
            f"{summary.errors} episode(s) errored; see 'error' in the records (or --retry-errors)",
            file=sys.stderr,
        )
    user_failures = int(summary.data.get("user_failures", 0))
    if user_failures:
        print(
            f"the user failed to answer in {user_failures} episode(s) (timeout or no yes/no after the "
            "retries); those answers were never taken as yes: see 'error' in each record's dialogue",
            file=sys.stderr,
        )
    if summary.no_answers:
        print(_NO_ANSWERS.format(asked=summary.data["user_questions"]), file=sys.stderr)
    return 0 if summary.ok and not summary.no_answers else 1


_NO_ANSWERS = (
    "error: the user answered none of the {asked} question(s) of this run: these results measure a "
    "broken user (server down, or replies that are neither yes nor no), not the method; fix the "
    "user and re-run with --force"
)


def _cmd_report(args: argparse.Namespace) -> int:
    from procompnav.eval.html_report import INDEX_FILE
    from procompnav.eval.report import write_report

    files = write_report(
        args.run_dirs,
        args.out,
        labels=args.labels,
        maps=args.maps,
        step_bin=args.step_bin,
        baseline=args.baseline,
    )
    print(terminal_text((Path(args.out) / "tables.md").read_text(encoding="utf-8")))
    print(f"wrote {len(files)} files to {args.out}")
    print(f"open: {files[INDEX_FILE]}")
    return 0


def _print_event(event: str, payload: dict[str, Any]) -> None:
    # models wrote the questions, answers, reasons and categories: escape sequences are shown
    def say(line: str) -> None:
        print(terminal_text(line), flush=True)

    if event == "episode_start":
        say(f"Episode {payload.get('episode_id')}: find the {payload.get('category')}")
    elif event == "target_image":
        seen = _TARGET_VIEW.get(str(payload.get("user")), f"the {payload.get('user')} user's target")
        say(f"The {payload.get('category')} the user means ({seen}): {payload.get('path')}")
        say(
            f"Exploring the house for every {payload.get('category')} it could be; the questions start "
            "once enough candidates are found ..."
        )
    elif event == "re_explore":
        say(
            f"[step {payload.get('step')}] {payload.get('reason') or 'the answers did not single one out'}; "
            f"exploring for more candidates (pool: {payload.get('pool')})"
        )
    elif event == "question":
        question = " ".join(str(payload.get("question", "")).split())  # prompts span lines
        say(f"[step {payload.get('step')}] Robot: {question}")
    elif event == "answer":
        err = f"  (error: {payload['error']})" if payload.get("error") else ""
        say(f"[step {payload.get('step')}] User:  {payload.get('answer')}{err}")
    elif event == "rcj_start":
        say(f"[step {payload.get('step')}] comparing {len(payload.get('pool') or [])} candidates")
    elif event == "round" and payload.get("belief"):  # rcj.policy=belief: why it asked, what it believes
        from procompnav.eval.demo import belief_line

        say(f"[step {payload.get('step')}] {belief_line(payload['belief'])}")
    elif event == "decision":
        why = f": {payload['reason']}" if payload.get("reason") else ""
        say(
            f"[step {payload.get('step')}] decision: candidate {payload.get('candidate')} "
            f"({payload.get('termination')}{why})"
        )


# who looks at the demo's target.png, by user kind (a plug-in user: its own name)
_TARGET_VIEW = {
    "vlm": "what the VLM user sees and answers from",
    "oracle": "for you; the oracle user answers from the scene's ground truth, not from a picture",
    "human": "look at it to answer the questions",
    "llm": "for you; the LLM user reads the target's description, not a picture",
}


def _print_progress_only(event: str, payload: dict[str, Any]) -> None:
    if event not in ("question", "answer"):
        _print_event(event, payload)


def _cmd_demo(args: argparse.Namespace) -> int:
    from procompnav.eval.demo import run_demo

    # a person reads the demo: short questions, and the collages on disk when a human answers
    defaults: tuple[str, ...] = ("rcj.question_style=human",)
    if args.user == "human":
        defaults += ("agent.write_collages=true",)
    cfg = _config(args, defaults)
    result = run_demo(
        cfg,
        args.out,
        user=args.user,
        seed=args.seed,
        dataset=args.dataset,
        episode_id=args.episode,
        # a human user prints the questions and reads the answers itself
        on_event=_print_event if args.user != "human" else _print_progress_only,
        gif=not args.no_gif,
        rerun=args.rerun,
    )
    r = result.record
    print(
        f"success {bool(r.get('success'))}  SPL {float(r.get('spl') or 0):.2f}  steps {r.get('steps')}  "
        f"NQ {_num(r.get('nq'), 'g')}  RL {_num(r.get('rl'), 'g')}  end: {r.get('termination')}"
    )
    for name, path in result.files.items():
        print(f"{name}: {path}")
    if result.collages:
        print(f"collages: {len(result.collages)} in {Path(args.out) / 'collages'}")
    if r.get("error"):
        print(f"the episode failed:\n{r['error']}", file=sys.stderr)
        return 1
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    from procompnav.eval.recording import viewer_command

    command = viewer_command(args.files, web=args.web)
    print("running: " + " ".join(command), flush=True)
    return run_child(command)


def run_child(command: Sequence[str], grace_s: float = 10.0) -> int:
    """Run ``command`` and return its exit code, taking it down with this process.

    The child runs in a process group of its own; SIGTERM, SIGINT and SIGHUP sent to this
    process go to that whole group (the Rerun viewer's launcher and the viewer it starts), and
    this process waits for the child, killing the group after ``grace_s`` seconds if it does
    not exit. A signal received gives ``128 + signal`` (130 for Ctrl-C), as a shell reports.
    """
    import os
    import signal
    import subprocess

    received: list[int] = []
    started: list[subprocess.Popen[bytes]] = []

    def to_group(signum: int) -> None:
        try:
            os.killpg(started[0].pid, signum)
        except (IndexError, ProcessLookupError, PermissionError):  # not started yet, or gone already
            pass

    def forward(signum: int, _frame: Any) -> None:
        received.append(signum)
        to_group(signum)

    # the handlers come first: a signal that arrives while the child starts is not lost (it is
    # forwarded as soon as the child's group exists), and never interrupts this process midway
    handled = [signal.SIGTERM, signal.SIGINT, signal.SIGHUP]
    previous = {s: signal.signal(s, forward) for s in handled}
    try:
        started.append(subprocess.Popen(list(command), start_new_session=True))
        if received:
            to_group(received[0])
        while True:
            try:
                code = started[0].wait(timeout=grace_s if received else None)
                break
            except subprocess.TimeoutExpired:
                to_group(signal.SIGKILL)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if received:
        to_group(signal.SIGTERM)  # what the launcher started and left behind
        return 128 + received[0]
    return int(code)


def _cmd_dataset(args: argparse.Namespace) -> int:
    from procompnav.sim import datasets

    if args.dataset_command == "generate":
        cfg = _config(args)
        ds = datasets.generate_dataset(
            args.benchmark, args.split, args.episodes, args.seed, args.out, cfg.sim
        )
        print(f"wrote {len(ds.episodes)} {args.benchmark} episodes ({args.split}) to {args.out}")
    elif args.dataset_command == "stats":
        import yaml

        cfg = _config(args)
        ds = datasets.load_dataset(
            args.dataset, episodes_dir=args.episodes_dir, cache_dir=args.scenes_dir, config=cfg.sim
        )
        stats = datasets.dataset_stats(ds)
        print(yaml.safe_dump(stats, sort_keys=False).rstrip())
    elif args.dataset_command == "render":
        from procompnav.eval.render import render_target

        for path in render_target(args.target, args.out, _config(args)):
            print(path)
    else:
        print("usage: procompnav dataset {generate,stats,render} ...", file=sys.stderr)
        return 2
    return 0


def _cmd_config(args: argparse.Namespace) -> int:
    from procompnav.config import available_presets, preset_summary

    if args.config_command == "show":
        import yaml

        print(yaml.safe_dump(_config(args).to_dict(), sort_keys=False).rstrip())
    elif args.config_command == "presets":
        names = available_presets()
        width = max(len(n) for n in names)
        for name in names:
            print(f"{name:<{width}}  {preset_summary(name)}")
    else:
        print("usage: procompnav config {show,presets} ...", file=sys.stderr)
        return 2
    return 0


def _cmd_doctor(args: argparse.Namespace) -> int:
    from procompnav.doctor import doctor_report, format_doctor

    print(format_doctor(doctor_report(config=_config(args))))
    return 0


def _cmd_serve_llm(args: argparse.Namespace) -> int:
    from procompnav.serve_llm import run

    return run(args)


def _cmd_study(args: argparse.Namespace) -> int:
    from procompnav.study.command import run

    return run(args)


COMMANDS = {
    "demo": _cmd_demo,
    "eval": _cmd_eval,
    "report": _cmd_report,
    "benchmark": _cmd_benchmark,
    "dataset": _cmd_dataset,
    "doctor": _cmd_doctor,
    "config": _cmd_config,
    "view": _cmd_view,
    "serve-llm": _cmd_serve_llm,
    "study": _cmd_study,
}


_WRITE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 episodes errored, 2 usage/config error)."""
    parser = build_parser()
    try:
        args = parser.parse_args(list(argv) if argv is not None else None)
    except SystemExit as exc:  # argparse exits 2 on usage errors and 0 for --help/--version
        return int(exc.code or 0)
    level = (logging.WARNING, logging.INFO, logging.DEBUG)[min(args.verbose, 2)]
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    # generating a split on first use takes seconds: say so even without -v
    logging.getLogger("procompnav.sim.datasets").setLevel(min(level, logging.INFO))
    if not args.command:
        parser.print_help()
        return 2
    try:
        return COMMANDS[args.command](args)
    except WorkerCrashed as exc:  # the run itself failed, not its arguments
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except ProCompNavError as exc:  # anything a user can fix: message, no traceback
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        if exc.errno not in _WRITE_ERRNOS:
            raise
        # a write outside the paths that check it themselves (a report's picture on a full disk)
        print(f"error: cannot write {exc.filename or 'a file'}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `procompnav ... | head`: the reader left; not an error
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("interrupted; finished episodes are saved, re-run the same command to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
