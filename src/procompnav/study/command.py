"""The ``procompnav study`` command: serve a study until Ctrl-C, or compare its records (``study compare``)."""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Any

from procompnav.errors import ConfigError

__all__ = ["add_parser", "run", "start_study"]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``study`` command (and ``study compare``) to the ``procompnav`` subparsers ``sub``."""
    p: argparse.ArgumentParser = sub.add_parser(
        "study",
        help="a human study in the browser: people answer the robot, the answers become run records",
        description="Serve a local web page on which participants answer the agent's questions, "
        "episode after episode; each participant's answers become the records of a run directory "
        "OUT/<participant>/ that `procompnav report` reads like an eval run. Serves until Ctrl-C; "
        "closing the page or stopping the server loses no answer. See docs/study.md.",
    )
    p.add_argument("--dataset", default=None, help="dataset spec, e.g. prochouse:val_seen (as for eval)")
    p.add_argument("--out", default=None, help="study directory: one run directory per participant")
    p.add_argument("--protocol", default=None, metavar="FILE", help="protocol YAML (docs/study.md)")
    p.add_argument("--port", type=int, default=0, help="TCP port (default: a free one)")
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to bind (default 127.0.0.1, this machine only; another one is reachable from "
        "the network and prints a warning)",
    )
    p.add_argument("--agent", default="procompnav", help="agent (default procompnav): --set agent.name")
    p.add_argument("--seed", type=int, default=0, help="run seed; episode seeds derive from it as in eval")
    p.add_argument("--episodes-dir", default=None, help="episode files of coin:/textnav: datasets")
    p.add_argument("--scenes-dir", default=None, help="scene cache directory")
    p.add_argument(
        "--preset", default=None, help="preset name or YAML path (as for eval; a+b merges presets)"
    )
    p.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="config override"
    )
    ssub = p.add_subparsers(dest="study_command", metavar="ACTION")
    c = ssub.add_parser(
        "compare",
        help="a study's answers, SR and NQ against a simulated user's run on the same episodes",
        description="Answer agreement (yes/no questions both runs asked, by attribute), SR and NQ of "
        "each participant's run directory against each --with run directory (an eval of the same "
        "--dataset, --agent, --seed, --preset and --set), and of all participants pooled.",
    )
    c.add_argument("study_dirs", nargs="+", metavar="PARTICIPANT_DIR")
    c.add_argument(
        "--with",
        dest="simulated",
        action="append",
        required=True,
        metavar="RUN_DIR",
        help="a simulated user's run directory (repeatable)",
    )
    return p


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def start_study(
    dataset: str,
    out: str,
    *,
    protocol_path: str | None = None,
    host: str = "127.0.0.1",
    port: int = 0,
    agent: str = "procompnav",
    seed: int = 0,
    preset: str | None = None,
    overrides: tuple[str, ...] | list[str] = (),
    episodes_dir: str | None = None,
    scenes_dir: str | None = None,
    models_fn: Any = None,
) -> Any:
    """Load everything, start the agent's thread and bind the server (not yet serving).

    Returns:
        The :class:`~procompnav.study.server.StudyServer` (its ``study`` attribute is the state).

    Raises:
        ConfigError: a bad protocol, config or address. DatasetError: the dataset cannot load.
        WorkerSetupFailed: the models or the simulator cannot be built.
    """
    from procompnav.config import load_config
    from procompnav.eval.runner import select_episodes
    from procompnav.eval.worker import dataset_episodes, load_dataset_from_spec
    from procompnav.study.engine import AgentThread
    from procompnav.study.protocol import load_protocol
    from procompnav.study.server import StudyServer
    from procompnav.study.session import Study

    protocol = load_protocol(protocol_path)
    # a person reads the questions (short sentences) and, if the protocol says so, the collages
    defaults = [
        "rcj.question_style=human",
        "user.kind=human",
        f"agent.name={agent}",
        f"agent.write_collages={'true' if protocol.show_collages else 'false'}",
    ]
    cfg = load_config(preset, [*defaults, *overrides])
    ds = load_dataset_from_spec(dataset, episodes_dir, scenes_dir, cfg)
    limit = protocol.episodes if isinstance(protocol.episodes, list) else (protocol.episodes or None)
    episodes = select_episodes(dataset_episodes(ds), limit, None)
    if not episodes:
        raise ConfigError(f"dataset {dataset!r} has no episodes for the study")
    thread = AgentThread(cfg, ds, models_fn=models_fn, probe=episodes[0])
    thread.start()
    study = Study(cfg, ds, episodes, dataset, protocol, out, seed, thread)
    try:
        return StudyServer(study, host, port)
    except BaseException:
        study.close()
        raise


def run(args: argparse.Namespace) -> int:
    """Serve the study until Ctrl-C (or compare its records); the exit status."""
    from procompnav.study.server import is_loopback

    if args.study_command == "compare":
        return _compare(args)
    if not args.dataset or not args.out:
        raise ConfigError(
            "procompnav study needs --dataset SPEC and --out DIR (see `procompnav study --help`)"
        )
    out = sys.stdout
    if not is_loopback(args.host):
        sys.stderr.write(
            f"warning: --host {args.host} makes the study reachable from the network, without a "
            "password; anyone who reaches it can answer. Use it only on a network you trust.\n"
        )
    out.write(f"loading {args.dataset} and the {args.agent} agent ...\n")
    out.flush()
    server = start_study(
        args.dataset,
        args.out,
        protocol_path=args.protocol,
        host=args.host,
        port=args.port,
        agent=args.agent,
        seed=args.seed,
        preset=args.preset,
        overrides=args.overrides,
        episodes_dir=args.episodes_dir,
        scenes_dir=args.scenes_dir,
    )
    study = server.study
    out.write(
        f"study: {len(study.episode_ids)} episodes of {args.dataset} per participant -> {args.out}/<participant>/\n"
        f"open {server.url} in a browser (Ctrl-C stops; no answer is lost)\n"
    )
    out.flush()
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        out.write("stopping the study; every answer is saved, the episode in play starts again next time\n")
    finally:
        server.shutdown()
        study.close()
    return 0


def _compare(args: argparse.Namespace) -> int:
    from procompnav.study.compare import compare_dirs, comparison_table

    sys.stdout.write(comparison_table(compare_dirs(args.study_dirs, args.simulated)) + "\n")
    return 0
