"""Reference tables for ``docs/``, derived from the declarations (see :mod:`agv_mj.formats.docs`)."""

from __future__ import annotations

import dataclasses
from typing import Mapping, get_args

from agv_mj.formats.declare import MISSING, Decl, default_of, file_fields, inner_type, kind_of, tagged_members


def type_text(tp, d: Decl, f: dataclasses.Field | None = None) -> str:
    """Short type, bounds and default for a docs table, e.g. ``number > 0, default 0``."""
    kind = kind_of(tp)
    inner = inner_type(tp)
    words = {
        "number": "number",
        "integer": "integer",
        "boolean": "true/false",
        "string": "text",
        "pair": "[x, y]" if not d.increasing else "[min, max]",
        "numbers": "list of numbers",
        "strings": "list of text",
        "scalars": "list of values",
        "scalar": "value",
        "map": "table of name = value",
        "tables": "array of tables",
        "tagged": "table",
        "variants": "table",
        "table": "table",
    }
    if kind == "choice":
        text = " \\| ".join(f"`{c}`" for c in get_args(inner))
    elif kind == "map":
        vt = get_args(inner)[1]
        text = "table of name = " + ("signal" if tagged_members(vt) else type_text(vt, d))
    else:
        text = words[kind]
    b = d.bounds_text()
    if b and kind != "map":
        text += " " + b
    if f is not None:
        dflt = default_of(f)
        if dflt is MISSING:
            text += ", required"
        elif dflt is not None and not dataclasses.is_dataclass(dflt) and not isinstance(dflt, Mapping):
            text += f", default `{fmt_default(dflt)}`"
    return text


def fmt_default(v) -> str:
    if v == "":
        return '""'
    if isinstance(v, tuple):
        return "[" + ", ".join(fmt_default(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def doc_rows(cls, prefix: str = "", kinds_column: bool = False, flags_column: bool = False) -> list[tuple[str, ...]]:
    """Rows ``(key path, [kinds,] type, meaning)`` of the fields of ``cls`` (the fields of a tagged union's layouts included)."""
    rows: list[tuple[str, ...]] = []
    variants = getattr(cls, "VARIANTS", None)
    for key, f, d, tp in file_fields(cls):
        p = f"{prefix}.{key}" if prefix else key
        if d.kinds is None or variants is None:
            kinds = "all"
        else:
            listed = [k for k in variants.docs if k in d.kinds]
            kinds = ", ".join(listed) + (" (required)" if all(d.kinds[k] for k in listed) else "")
        doc = d.doc
        if variants is not None and f.name == variants.key:
            doc += " " + "; ".join(f"`{k}`: {t}" for k, t in variants.docs.items())
        if d.kind_docs:
            doc += " " + " ".join(f"({k}: {t})" for k, t in d.kind_docs.items())
        if d.kind_defaults:
            doc += " Default " + "; ".join(f"{k}: `{fmt_default(v)}`" for k, v in d.kind_defaults.items()) + "."
        row = (f"`{p}`", kinds, type_text(tp, d, f), doc) if kinds_column else (f"`{p}`", type_text(tp, d, f), doc)
        if flags_column:
            row = (row[0], f"`{d.cli}`" if d.cli else "", *row[1:])
        rows.append(row)
        if kind_of(tp) == "tagged":  # the layouts' fields belong to this table; nested tables get their own
            rows += tagged_rows(inner_type(tp), p, kinds_column)
    return rows


def tagged_rows(tp, prefix: str, kinds_column: bool = False) -> list[tuple[str, ...]]:
    """Rows of a tagged union: its key, then each field once per distinct declaration, with the layouts that have it."""
    members, tag = tagged_members(tp)
    choice = " \\| ".join(f"`{t}`" for t in members)
    key_doc = (tag.doc or "Selects the layout").rstrip(".")
    key_doc += ": " + "; ".join(f"`{t}`: {(m.__doc__ or '').strip().splitlines()[0]}" for t, m in members.items())
    pad = ("",) if kinds_column else ()
    rows = [(f"`{prefix}.{tag.key}`", *pad, choice + ", required", key_doc)]
    seen: dict[tuple, list[str]] = {}
    for t, m in members.items():
        for key, f, d, ftp in file_fields(m):
            seen.setdefault((key, type_text(ftp, d, f), d.doc), []).append(t)
    for (key, text, doc), where in seen.items():
        rows.append((f"`{prefix}.{key}`", *pad, text, doc + ("" if len(where) == len(members) else f" ({', '.join(where)})")))
    return rows


def declared_paths(tp, prefix: str = "") -> set[str]:
    """Every field path below a declared type (``units.motor.gear_ratio``), for checking the reference docs."""
    out: set[str] = set()
    kind = kind_of(tp)
    inner = inner_type(tp)
    if kind in ("table", "variants"):
        for key, _, _, ftp in file_fields(inner):
            p = f"{prefix}.{key}" if prefix else key
            out.add(p)
            out |= declared_paths(ftp, p)
    elif kind == "tables":
        out |= declared_paths(get_args(inner)[0], prefix)
    elif kind == "tagged":
        members, tag = tagged_members(inner)
        out.add(f"{prefix}.{tag.key}")
        for m in members.values():
            out |= declared_paths(m, prefix)
    return out


def markdown_table(header: tuple[str, ...], rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)
