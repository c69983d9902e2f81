"""Expanding xacro sources with the ``xacro`` package (ROS's macro expander, from the package index).

A file needs expansion when it declares the xacro namespace, holds xacro
elements, or has ``$(...)`` / ``${...}`` substitutions in its attributes.
``$(find pkg)`` resolves through ``package_paths`` (``name -> folder``), never
through a ROS installation. A failure is one problem per distinct cause.
"""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

from agv_mj.errors import Problem, SpecError

_SUBST = re.compile(r"\$\((\w+)|\$\{")


def _substitutions(tree):
    """(line, kind, text) of every xacro element or ``$(...)``/``${...}`` in an attribute (comments do not count)."""
    for el in tree.iter():
        if not isinstance(el.tag, str):
            continue  # comments, processing instructions
        if el.tag.startswith("{") and "xacro" in el.tag:
            yield el.sourceline, "xacro element", f"<xacro:{el.tag.split('}')[1]}>"
            continue
        for k, v in el.attrib.items():
            for m in _SUBST.finditer(v):
                yield el.sourceline, (f"$({m.group(1)} ...)" if m.group(1) else "${...}"), f"{k}={v!r}"


def needs_expansion(tree) -> bool:
    """Whether the parsed file holds xacro elements or substitutions."""
    return next(_substitutions(tree), None) is not None


def leftover_problems(file: str, tree) -> list[Problem]:
    """Substitutions still in the expanded ``tree``: one problem per distinct kind, with its first line and count."""
    first: dict[str, tuple[int, str]] = {}
    count: dict[str, int] = {}
    for line, kind, what in _substitutions(tree):
        first.setdefault(kind, (line, what))
        count[kind] = count.get(kind, 0) + 1
    return [
        Problem(file, "xacro", first[k][1], f"unexpanded {k} after expansion ({count[k]} in the file)", hint="give the value in the file")
        for k in first
    ]


@contextlib.contextmanager
def _find_from(package_paths: dict[str, str], missing: list):
    """``$(find pkg)`` answered from ``package_paths`` (unknown ones go to ``missing``); restores xacro's own resolver afterwards."""
    from xacro import substitution_args as sa

    def find(pkg):
        if pkg not in package_paths:
            missing.append(pkg)
            raise LookupError(pkg)
        return str(Path(package_paths[pkg]).resolve())

    saved = sa._eval_find
    sa._eval_find = find
    try:
        yield
    finally:
        sa._eval_find = saved


def expand(path: Path, args: dict[str, str] | None = None, package_paths: dict[str, str] | None = None) -> str:
    """The URDF text of the xacro file ``path`` with ``args`` (``name := value``). Raises :class:`SpecError`."""
    import xacro

    file = str(path)
    quiet, missing = io.StringIO(), []
    try:
        with _find_from(dict(package_paths or {}), missing), contextlib.redirect_stderr(quiet), contextlib.redirect_stdout(quiet):
            doc = xacro.process_file(str(path), mappings=dict(args or {}))
            text = doc.toprettyxml(indent="  ")
    except Exception as e:  # xacro raises its own XacroException, NameError, KeyError, XML errors ...
        if missing:
            raise SpecError(
                [
                    Problem(
                        file,
                        "xacro",
                        f"$(find {missing[0]})",
                        "names a package whose folder is not known",
                        hint=f"give it: --package-path {missing[0]}=FOLDER",
                    )
                ]
            ) from None
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        if type(e).__name__ == "ArgException":
            raise SpecError(
                [Problem(file, "xacro", None, f"needs the argument {msg!r}", hint=f"give it: --xacro-arg {msg}:=VALUE")]
            ) from None
        raise SpecError([Problem(file, "xacro", None, f"cannot be expanded: {msg}")]) from None
    return text
