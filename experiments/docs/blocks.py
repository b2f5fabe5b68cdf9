"""Generated parts of Markdown pages: find them, fill them, say which are stale."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

#: A generator: the repository's root in, the Markdown of its part out.
Generator = Callable[[Path], str]

PART = re.compile(
    r"(?P<open><!-- generated: (?P<name>[\w./:-]+) -->\n)(?P<body>.*?)"
    r"(?P<close><!-- end generated -->)",
    re.S,
)


@dataclass(frozen=True)
class Stale:
    """A page whose generated parts differ from what their generators give."""

    page: Path
    parts: tuple[str, ...]


def parts(text: str) -> Iterator[tuple[str, str]]:
    """(name, body) of each generated part of a page, in order."""
    for match in PART.finditer(text):
        yield match["name"], match["body"]


def fill(text: str, bodies: Mapping[str, str], *, page: Path) -> str:
    """The page with each generated part's body replaced by ``bodies[name]``."""

    def body(match: re.Match[str]) -> str:
        name = match["name"]
        if name not in bodies:
            known = ", ".join(sorted(bodies))
            raise KeyError(f"{page}: no generator {name!r}; known: {known}")
        return match["open"] + bodies[name].rstrip("\n") + "\n" + match["close"]

    return PART.sub(body, text)


def outside(text: str) -> str:
    """The page with its generated parts and code blocks taken out: what was typed."""
    text = PART.sub("", text)
    return re.sub(r"```.*?```", "", text, flags=re.S)


def typed_figures(text: str) -> list[str]:
    """The lines of a page that hold a digit outside its generated parts and code blocks:
    figures typed by hand, which a page generated from stored runs must not have.

    A fenced code block (a command to run) and a generated part are exempt; inline code
    is not, so that a figure cannot hide in backticks.
    """
    return [line.strip() for line in outside(text).splitlines() if re.search(r"\d", line)]
