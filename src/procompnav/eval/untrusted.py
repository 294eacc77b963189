r"""Text and files that come from records and run directories, made safe for where they land.

A record holds what models and users said (answers, descriptions, categories) and what the person
who ran ``eval`` typed (labels, split names): any of it may hold a newline, a terminal escape
sequence, HTML or TeX. Each output format gets the text escaped for it here, in one place:
LaTeX (:func:`latex_text`, and :func:`latex_comment` inside a ``%`` comment), Markdown
(:func:`markdown_text`), the terminal (:func:`terminal_text`). ``index.html`` escapes with
:func:`html.escape`; pictures draw their text literally (``plots.drawn_literally``).

The terminal's escaper lives in :mod:`procompnav.text`, the lowest layer, so that the users and
the command line print with the same one; it is re-exported here:

    >>> print(terminal_text("Robot: a\x1b]0;pwned\x07?"))
    Robot: a\x1b]0;pwned\x07?

A report copies or links only files inside the run directory it reads (:func:`inside`): a link
out of it (a collage pointing at ``/etc/shadow``) is skipped with a warning.
"""

from __future__ import annotations

import html
import logging
import re
from pathlib import Path

from procompnav.text import terminal_text

__all__ = [
    "inside",
    "latex_comment",
    "latex_text",
    "markdown_plain",
    "markdown_text",
    "one_line",
    "terminal_text",
    "warn_outside",
]

logger = logging.getLogger(__name__)

# what splitlines() breaks a line at, tabs too: each run of them becomes one space
_BREAKS_RE = re.compile("[\t\n\v\f\r\x1c\x1d\x1e\x85\u2028\u2029]+")
# the other C0 and C1 controls (ESC, BEL, ...) and the bidirectional overrides, which reorder
# what a reader sees: dropped
_CONTROL_RE = re.compile("[\x00-\x08\x0e-\x1b\x1f\x7f-\x84\x86-\x9f\u202a-\u202e\u2066-\u2069]")


def one_line(text: str) -> str:
    r"""``text`` on one line: line breaks and tabs become one space, other control characters go.

    Example:
        >>> one_line("a\nb\r\n\x1b[2Jc\u202e")
        'a b [2Jc'
    """
    return _CONTROL_RE.sub("", _BREAKS_RE.sub(" ", text))


# LaTeX's ten special characters (and three that OT1 fonts print as other glyphs), replaced in
# one pass: the braces a replacement adds (a backslash becomes \textbackslash{}) must not be
# escaped again by a later replacement
_LATEX_SPECIALS = {
    "\\": r"\textbackslash{}",
    "{": r"\{",
    "}": r"\}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "<": r"\textless{}",
    ">": r"\textgreater{}",
    "|": r"\textbar{}",
    "Δ": r"$\Delta$",  # the paired table's difference columns
}
_LATEX_SPECIAL_RE = re.compile("|".join(re.escape(c) for c in _LATEX_SPECIALS))


def latex_text(text: str) -> str:
    r"""``text`` as literal LaTeX text on one line: every special character escaped.

    A newline would end a ``%`` comment or, doubled, a table row's paragraph; see :func:`one_line`.

    Example:
        >>> print(latex_text("a_b & {c} ~ ^ \\ 5% #1 $x$\n\\input{f}"))
        a\_b \& \{c\} \textasciitilde{} \textasciicircum{} \textbackslash{} 5\% \#1 \$x\$ \textbackslash{}input\{f\}
    """
    return _LATEX_SPECIAL_RE.sub(lambda m: _LATEX_SPECIALS[m.group(0)], one_line(text))


def latex_comment(text: str) -> str:
    r"""``text`` for the inside of a ``%`` comment: one line, so nothing after it is TeX code.

    TeX ignores everything after ``%`` up to the end of the line, so only line breaks matter.

    Example:
        >>> print("% " + latex_comment("Ablations (val\n\\input{/etc/hostname})"))
        % Ablations (val \input{/etc/hostname})
    """
    return one_line(text)


# "<" that may open HTML (a tag, </, <!--, <?) or an autolink; "&" that may start an entity;
# "](" that joins a link text to its target (a javascript: link, an image that calls home)
_MD_RE = re.compile(r"&(?=[#A-Za-z])|<(?=[A-Za-z/!?])|\]\(|\|")
_MD_REPLACE = {"&": "&amp;", "<": "&lt;", "](": "]&#40;", "|": r"\|"}


def markdown_text(text: str) -> str:
    r"""``text`` as literal Markdown inside a table cell or a list item.

    One line; ``|`` escaped (it would start a new cell); ``<`` before a letter, ``/``, ``!`` or
    ``?`` and ``&`` before a letter or ``#`` as entities (no raw HTML, no entity read as
    another character); ``](`` as ``]&#40;`` (no link). ``<0.001`` and ``[51.2, 70.4] (n=9)``
    stay as they are. :func:`markdown_plain` undoes it.

    Example:
        >>> print(markdown_text("a | b\n<script>x</script> & [it](javascript:y) <0.001"))
        a \| b &lt;script>x&lt;/script> & [it]&#40;javascript:y) <0.001
    """
    return _MD_RE.sub(lambda m: _MD_REPLACE[m.group(0)], one_line(text))


def markdown_plain(cell: str) -> str:
    r"""The text that :func:`markdown_text` escaped into ``cell``.

    Example:
        >>> markdown_plain(markdown_text("a | <b> &amp; [x](y)"))
        'a | <b> &amp; [x](y)'
    """
    return html.unescape(cell.replace(r"\|", "|"))


def inside(root: str | Path, path: str | Path) -> bool:
    """Whether ``path``, every link on the way followed, is inside the directory ``root``.

    A report calls it before it copies or links a file of a run directory, and skips (with a
    warning) a file that resolves elsewhere. Links within ``root`` are fine; ``root`` itself may
    be a link.
    """
    try:
        return Path(path).resolve().is_relative_to(Path(root).resolve())
    except (OSError, RuntimeError):  # a loop of links, an unreadable path: not inside
        return False


def warn_outside(root: str | Path, path: str | Path) -> None:
    """Log that ``path`` of the run directory ``root`` is skipped: it leads out of ``root``."""
    try:
        target = str(Path(path).resolve())
    except (OSError, RuntimeError):
        target = "?"
    logger.warning(
        "skipped %s: it is a link to %s, outside the run directory %s (a report reads, copies and "
        "links only files inside it)",
        path,
        target,
        root,
    )
