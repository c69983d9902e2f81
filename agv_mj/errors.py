"""User-facing errors: one line per problem, all problems at once."""

from __future__ import annotations

from dataclasses import dataclass


def _short(text: str, keep: int = 60) -> str:
    """A value's text cut to one readable line (a 400-digit integer, a megabyte string)."""
    text = text.replace("\n", "\\n")
    return text if len(text) <= keep else f"{text[: keep - 20]}...{text[-12:]} ({len(text)} characters)"


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input file.

    ``path`` is the field path inside the file (``units[2].radius_m``),
    ``value`` the offending value (``None`` when the field is missing).
    """

    file: str
    path: str
    value: object
    message: str
    choices: tuple = ()
    hint: str | None = None

    def __str__(self) -> str:
        where = f"{self.file}: {self.path}" if self.path else self.file
        val = "" if self.value is None else f" = {_short(repr(self.value))}"
        text = f"{where}{val}: {self.message}"
        if self.choices:
            text += "; valid choices: " + ", ".join(str(c) for c in self.choices)
        if self.hint:
            text += f" ({self.hint})"
        return text


class SpecError(Exception):
    """Raised with every problem found in one input file."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class EngineError(Exception):
    """A valid file that a particular engine cannot run (message says why)."""
