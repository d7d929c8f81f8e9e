"""Comma-separated lists given to command-line options (``--methods linear,catmull-rom``), parsed once.

Spaces around a name are dropped, and so are empty items (``linear,`` is ``linear``), but a list
with no name at all (``""``, ``,,``, ``" , "``) is refused: a command given it would otherwise run
on nothing (an empty figure) or fall back to a default the user did not ask for.
"""
from __future__ import annotations


class OptionListError(ValueError):
    """An option's comma-separated list names nothing; the message names the option and the value."""


def comma_separated(text: str, option: str, example: str = "linear,catmull-rom") -> tuple[str, ...]:
    """The names of ``text`` (``"a, b,"`` -> ``("a", "b")``); ``OptionListError`` when there is none."""
    names = tuple(name for name in (part.strip() for part in text.split(",")) if name)
    if not names:
        raise OptionListError(f"{option} {text!r}: names nothing; give one or more, comma-separated (e.g. {option} {example})")
    return names
