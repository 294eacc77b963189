r"""Text that a model or a file wrote, made safe to print on a person's terminal.

One function, :func:`terminal_text`, at the lowest layer so that every layer that prints what it
did not write (the human user's questions, the demo's lines, the report) escapes it the same way;
:mod:`procompnav.eval.untrusted` re-exports it beside the other formats' escapers.
"""

from __future__ import annotations

import re

__all__ = ["terminal_text"]

# the C0 and C1 controls but tab and newline, the line and paragraph separators, and the
# bidirectional overrides (which reorder what a reader sees)
_TERMINAL_RE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069\u2028\u2029]")


def terminal_text(text: str) -> str:
    r"""``text`` safe to print: control characters but newline and tab shown as ``\xNN`` escapes.

    An escape sequence (``ESC ]0;title BEL`` sets the window title, ``ESC [2J`` clears the
    screen) is then printed as text instead of being obeyed by the terminal.

    Example:
        >>> print(terminal_text("SR 61.0\n\x1b]0;pwned\x07"))
        SR 61.0
        \x1b]0;pwned\x07
    """
    return _TERMINAL_RE.sub(_visible, text)


def _visible(m: re.Match[str]) -> str:
    code = ord(m.group(0))
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"
