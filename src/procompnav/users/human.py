"""A person at a terminal answering the agent's questions (the interactive demo)."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import TextIO

from procompnav.core.types import Answer, Candidate, Question, checked_answer
from procompnav.text import terminal_text
from procompnav.users.tokens import count_tokens

__all__ = ["HumanUser", "parse_yes_no", "short_question"]

_YES = frozenset({"y", "yes"})
_NO = frozenset({"n", "no"})


def parse_yes_no(text: str) -> bool | None:
    """Parse a typed yes/no reply: ``True`` for y/yes, ``False`` for n/no, else ``None``.

    Case, surrounding spaces and a final '.' or '!' are ignored.

    Example:
        >>> parse_yes_no(" Yes. "), parse_yes_no("n"), parse_yes_no("maybe")
        (True, False, None)
    """
    word = text.strip().rstrip(".!").strip().lower()
    if word in _YES:
        return True
    if word in _NO:
        return False
    return None


def short_question(category: str, attribute: str) -> str:
    """The yes/no question about ``attribute`` as a person reads it (the model gets the full prompt).

    Example:
        >>> short_question("pillow", "a red stripe")
        'Does the pillow you mean have this property: a red stripe?'
    """
    return f"Does the {category} you mean have this property: {attribute}?"


class HumanUser:
    r"""Asks a person: writes the question to ``output``, reads the reply from ``input``.

    Yes/no questions are re-asked on anything but y/yes/n/no, up to ``max_reasks`` times; an end of
    input or too many unparsable replies give an :class:`Answer` with ``error`` set (never a default
    yes). Open questions accept any non-empty line. Replies read from something other than a
    terminal (a pipe, a file) are echoed after the prompt, so the transcript reads like a session;
    the end of input is said once, where it happens. Control characters in what is written (an
    escape sequence in a model's question) are shown as ``\xNN`` text, not obeyed by the terminal
    (:func:`procompnav.text.terminal_text`).

    Args:
        input: where replies are read from (default ``sys.stdin``; tests pass ``io.StringIO``).
        output: where questions are written (default ``sys.stdout``).
        show_collages: print the candidates' collage paths when the agent shows them.
        max_reasks: extra prompts after an unparsable yes/no reply.
    """

    def __init__(
        self,
        input: TextIO | None = None,
        output: TextIO | None = None,
        *,
        show_collages: bool = True,
        max_reasks: int = 5,
    ) -> None:
        self.input = input if input is not None else sys.stdin
        self.output = output if output is not None else sys.stdout
        self.show_collages = show_collages
        self.max_reasks = max_reasks
        self._ended = False

    def _say(self, text: str) -> None:
        # a model wrote the questions (and a file may hold the piped replies): an escape sequence
        # in them is shown, not obeyed by the person's terminal
        self.output.write(terminal_text(text) + "\n")
        self.output.flush()

    def _read(self) -> str | None:
        if self._ended:
            self._say("(no input left)")
            return None
        line = self.input.readline()
        if line == "":
            self._ended = True
            self._say("(end of input: this question and any later one go unanswered)")
            return None
        line = line.rstrip("\n")
        isatty = getattr(self.input, "isatty", None)
        if not (callable(isatty) and isatty()):  # a terminal echoes what was typed; a pipe does not
            self._say(line)
        return line

    def show_candidates(self, candidates: Sequence[Candidate]) -> None:
        """Tell the person which candidates the agent is comparing (collage paths, if written)."""
        if not self.show_collages:
            return
        paths = [(c.id, c.collage_path) for c in candidates if c.collage_path]
        if paths:
            self._say("The robot found these candidates (multi-view images):")
            for cid, path in paths:
                self._say(f"  candidate {cid}: {path}")

    def answer(self, question: Question) -> Answer:
        """Ask ``question`` at the terminal and return the person's answer."""
        return checked_answer(question.kind, self._answer(question))

    def _answer(self, question: Question) -> Answer:
        if question.kind == "yes_no":
            # the agents' question text is written for an MLLM user simulator (authors' code §1.18);
            # a person reads the attribute in a short sentence instead
            text = question.text
            if question.attribute:
                text = short_question(question.category, question.attribute)
            self._say(f"Robot: {text}")
            for _ in range(self.max_reasks + 1):
                self.output.write("You (yes/no): ")
                self.output.flush()
                line = self._read()
                if line is None:
                    return Answer(text="", error="input ended before a yes/no answer was given")
                value = parse_yes_no(line)
                if value is not None:
                    text = line.strip()
                    return Answer(text=text, value=value, tokens=count_tokens(text))
                self._say("Please answer 'yes' or 'no'.")
            return Answer(text="", error=f"no yes/no answer after {self.max_reasks + 1} tries")
        self._say(f"Robot: {question.text}")
        for _ in range(self.max_reasks + 1):
            self.output.write("You: ")
            self.output.flush()
            line = self._read()
            if line is None:
                return Answer(text="", error="input ended before an answer was given")
            if line.strip():
                text = line.strip()
                return Answer(text=text, tokens=count_tokens(text))
        return Answer(text="", error=f"no answer after {self.max_reasks + 1} tries")
