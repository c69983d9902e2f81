"""Command-line flags derived from the option declarations (:mod:`agv_mj.formats.options`).

A field declared with ``cli="--flag"`` becomes that flag, its help the
field's doc with the default and the choices. Values are read as text and
checked by the same validation layer as the files, so a bad flag gets the
same one-line message (``command line: --dt = -1.0: must be > 0``).
"""

from __future__ import annotations

import argparse
from typing import get_args

from agv_mj.errors import SpecError
from agv_mj.formats.declare import default_of, file_fields, inner_type, kind_of, to_doc
from agv_mj.formats.reference import fmt_default
from agv_mj.formats.validate import Context, validate

CLI_FILE = "command line"


def _flags(cls, skip=()):
    return [(key, f, d, tp) for key, f, d, tp in file_fields(cls) if d.cli and f.name not in skip]


def add_options(parser: argparse.ArgumentParser, cls, *, title: str | None = None, defaults=None, skip=()) -> None:
    """Add the flags of ``cls`` (but ``skip``); ``defaults`` (an instance) overrides the defaults shown in the help."""
    group = parser.add_argument_group(title or (cls.__doc__ or cls.__name__).strip().splitlines()[0].rstrip("."))
    for key, f, d, tp in _flags(cls, skip):
        kind = kind_of(tp)
        dflt = getattr(defaults, f.name) if defaults is not None else default_of(f)
        shown = "none" if dflt is None else fmt_default(dflt)
        if kind == "choice":
            metavar = "{" + ",".join(get_args(inner_type(tp))) + "}"
        elif kind in ("number", "integer"):
            metavar = key.split("_")[-1].upper() if key.endswith(("_s", "_mps", "_radps")) else "X"
        else:
            metavar = "VALUE"
        group.add_argument(d.cli, dest=f"opt_{f.name}", metavar=metavar, default=None, help=f"{d.doc} (default: {shown})")


def _from_text(text: str, kind: str):
    if kind == "number":
        try:
            return float(text)
        except ValueError:
            return text
    if kind == "integer":
        try:
            return int(text)
        except ValueError:
            return text
    return text


def read_options(cls, args: argparse.Namespace, base=None):
    """An instance of ``cls``: ``base`` (or the defaults) with the flags given on the command line; bad flags raise :class:`SpecError`."""
    base = base if base is not None else cls()
    doc = to_doc(base)
    flag_of = {}
    for key, f, d, tp in _flags(cls):
        flag_of[key] = d.cli
        raw = getattr(args, f"opt_{f.name}", None)
        if raw is not None:
            doc[key] = _from_text(raw, kind_of(tp))
    ctx = Context(CLI_FILE, label=lambda path: flag_of.get(path[0], path[0]) if path else "")
    obj = validate(cls, doc, (), ctx)
    if ctx.problems:
        raise SpecError(ctx.problems)
    return obj


def shipped(kind: str):
    """An argparse ``type``: a path, or the name of a shipped file of ``kind`` (:mod:`agv_mj.formats.shipped`)."""
    from agv_mj.formats.shipped import resolve

    def convert(arg: str) -> str:
        return resolve(arg, kind)

    convert.__name__ = {"models": "vehicle", "compare": "case", "sweeps": "sweep", "paths": "path"}.get(kind, kind)
    return convert
