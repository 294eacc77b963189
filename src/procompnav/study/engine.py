"""The agent's thread: builds the models and the simulator once, then plays episodes one at a time.

The simulator's GL context belongs to the thread that created it, so every episode of every
participant runs in this one thread, in the order the jobs arrive; the HTTP server's threads only
show and collect.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from typing import Any

from procompnav.errors import EvaluationError, WorkerSetupFailed

__all__ = ["AgentThread", "Job"]

logger = logging.getLogger(__name__)

#: One piece of work for the agent: called as ``job(models, simulator)`` in the agent's thread.
Job = Callable[[Any, Any], None]


class AgentThread:
    """A daemon thread that owns the models and the simulator and runs :data:`Job` s in order.

    Args:
        cfg: the run config (``build_models(cfg)``, ``dataset.make_simulator(cfg.sim)``).
        dataset: the loaded dataset object.
        models_fn: replaces ``agents.models.build_models`` (tests).
        probe: an episode the simulator resets to once at start-up, so that one that cannot
            render in this thread fails there, before the page is served, not at a participant's
            first episode.
    """

    def __init__(
        self,
        cfg: Any,
        dataset: Any,
        models_fn: Callable[[Any], Any] | None = None,
        probe: Any = None,
    ) -> None:
        self.cfg = cfg
        self.dataset = dataset
        self.models_fn = models_fn
        self.probe = probe
        self._jobs: queue.Queue[Job | None] = queue.Queue()
        self._ready = threading.Event()
        self._error: str | None = None
        self._thread = threading.Thread(target=self._main, name="procompnav-study-agent", daemon=True)

    def start(self) -> None:
        """Start the thread and wait until its models and simulator are built.

        Raises:
            WorkerSetupFailed: they could not be built (the message says why); nothing ran.
        """
        self._thread.start()
        self._ready.wait()
        if self._error is not None:
            raise WorkerSetupFailed(f"the study's agent could not be set up: {self._error}")

    def submit(self, job: Job) -> None:
        """Queue ``job``; it runs after the jobs before it.

        Raises:
            EvaluationError: the thread has stopped.
        """
        if not self._thread.is_alive():
            raise EvaluationError("the study's agent thread has stopped; restart `procompnav study`")
        self._jobs.put(job)

    def stop(self, timeout: float = 30.0) -> None:
        """Let the running job end (it must have been told to), then release the simulator."""
        self._jobs.put(None)
        if self._thread.is_alive():
            self._thread.join(timeout)

    def _main(self) -> None:
        from procompnav.eval.worker import make_simulator

        models = sim = None
        try:
            if self.models_fn is not None:
                models = self.models_fn(self.cfg)
            else:
                from procompnav.agents.models import build_models

                models = build_models(self.cfg)
            sim = make_simulator(self.dataset, self.cfg)
        except Exception as exc:  # reported by start() in the caller's thread
            self._error = f"{type(exc).__name__}: {exc}"
        if self._error is None and self.probe is not None:
            try:
                sim.reset(self.probe, seed=0)
            except Exception as exc:
                self._error = (
                    f"the simulator cannot render in the study's agent thread ({type(exc).__name__}: {exc}); "
                    "ProcHouse keeps one GL context per process, usable only in the thread that made it: "
                    "start the study in a process that has not rendered yet (`procompnav study`)"
                )
        self._ready.set()
        if self._error is not None:
            return
        try:
            while True:
                job = self._jobs.get()
                if job is None:
                    return
                try:
                    job(models, sim)
                except Exception:  # the job reports its own failures; this only keeps the thread alive
                    logger.exception("a study job failed")
        finally:
            close = getattr(sim, "close", None)
            if callable(close):
                close()
