"""The reference tables in ``docs/`` are generated from the declarations, never typed.

A block in a markdown file::

    <!-- generated: agv_mj.formats.vehicle:Body body -->
    ...
    <!-- end generated -->

is replaced by the table of the declared class ``Body`` with field paths
prefixed ``body``. ``python -m agv_mj.formats.docs --write`` refreshes every
block under ``docs/``; ``--check`` (and a test) fails when one has drifted.
Other generators (``agv_mj.compare.docs:results`` ...) are functions that
return markdown.
"""

from __future__ import annotations

import importlib
import re
import sys
from pathlib import Path

from agv_mj.formats.declare import file_fields, is_declared, tagged_members
from agv_mj.formats.files import write_text
from agv_mj.formats.reference import doc_rows, markdown_table, tagged_rows

BLOCK = re.compile(r"(<!-- generated: (?P<target>\S+?)(?: (?P<prefix>\S+))? -->\n)(?P<body>.*?)(<!-- end generated -->)", re.S)
DOCS = Path(__file__).resolve().parent.parent.parent / "docs"


def render(target: str, prefix: str = "") -> str:
    """Markdown for one block: a declared class's table, or the text a generator function returns."""
    module, _, name = target.partition(":")
    obj = getattr(importlib.import_module(module), name)
    if tagged_members(obj):
        return markdown_table(("key", "type", "meaning"), tagged_rows(obj, prefix)) + "\n"
    if is_declared(obj):
        kinds = getattr(obj, "VARIANTS", None) is not None
        flags = any(d.cli for _, _, d, _ in file_fields(obj))
        header = ("key",) + (("kinds",) if kinds else ()) + (("flag",) if flags else ()) + ("type", "meaning")
        return markdown_table(header, doc_rows(obj, prefix, kinds_column=kinds, flags_column=flags)) + "\n"
    return obj(prefix) if prefix else obj()


def refresh(text: str, skip: tuple[str, ...] = ()) -> str:
    """``text`` with every generated block rendered anew (those whose target is in ``skip`` left as they are)."""

    def one(m):
        if m.group("target") in skip:
            return m.group(0)
        return m.group(1) + render(m.group("target"), m.group("prefix") or "") + m.group(5)

    return BLOCK.sub(one, text)


def stale(folder: Path = DOCS, skip: tuple[str, ...] = ()) -> list[str]:
    """The markdown files whose generated blocks differ from what the declarations give (``skip``: targets not rendered)."""
    return [str(p) for p in sorted(folder.glob("*.md")) if refresh(p.read_text(), skip) != p.read_text()]


def block(text: str, target: str) -> list[str]:
    """The lines of the generated block of ``target`` in ``text`` (empty when there is none)."""
    for m in BLOCK.finditer(text):
        if m.group("target") == target:
            return m.group("body").splitlines()
    return []


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv == ["--write"]:
        for p in sorted(DOCS.glob("*.md")):
            new = refresh(p.read_text())
            if new != p.read_text():
                write_text(p, new)
                print(f"refreshed {p}")
        return 0
    if argv == ["--check"]:
        bad = stale()
        for p in bad:
            print(f"{p}: generated tables are stale; run python -m agv_mj.formats.docs --write")
        return 1 if bad else 0
    print("usage: python -m agv_mj.formats.docs --write | --check", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
