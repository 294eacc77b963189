"""A human study in the browser: participants answer the agent's questions; the answers become records.

``procompnav study --dataset SPEC --out DIR`` serves a local page (:mod:`~procompnav.study.server`)
that plays the dataset's episodes with a person as the agent's user
(:class:`~procompnav.study.user.BrowserUser`). The agent runs in one thread of the server process
(:mod:`~procompnav.study.engine`); the page only shows and collects. Each participant gets a run
directory ``DIR/<participant>/`` with the same per-episode records as ``procompnav eval``, every
answer with its question, response time and participant id, and an answer journal that lets an
interrupted episode resume (:mod:`~procompnav.study.journal`). ``procompnav study compare``
sets a study's answers against a simulated user's (:mod:`~procompnav.study.compare`). The protocol
file is :mod:`~procompnav.study.protocol`; docs/study.md is the manual.
"""

from __future__ import annotations

from procompnav.study.protocol import StudyProtocol, load_protocol

__all__ = ["StudyProtocol", "load_protocol"]
