"""The one validation layer: a document (or command-line values) checked against a declaration.

:func:`validate` builds the declared value, collecting *every* problem as a
:class:`~agv_mj.errors.Problem` (file, field path, value, what is allowed,
the valid choices, a did-you-mean); a table's own ``check()`` adds the
problems that combine its fields. :func:`parse` raises them all at once.
"""

from __future__ import annotations

import difflib
import math
import re
from typing import Mapping, get_args

from agv_mj.errors import Problem, SpecError
from agv_mj.formats.declare import Decl, Tagged, file_fields, inner_type, is_required, kind_of, tagged_members, to_doc, variant_fields

BAD = object()  # marks a value that failed validation


def fmt_path(path: tuple) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def did_you_mean(word: str, known) -> str | None:
    """The one did-you-mean of agv-mj: ``"did you mean 'x'?"`` or None."""
    close = difflib.get_close_matches(str(word), [str(k) for k in known], n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else None


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class Context:
    """Where problems go: the file named in them and the list they are appended to."""

    def __init__(self, file: str, problems: list[Problem] | None = None, label=None):
        self.file = file
        self.problems = problems if problems is not None else []
        self.label = label or fmt_path  # path tuple -> text (the CLI shows flags)

    def add(self, path, value, message, choices=(), hint=None):
        self.problems.append(Problem(self.file, self.label(tuple(path)), value, message, tuple(choices), hint))
        return BAD


def _float_or_inf(x) -> float:
    try:
        return float(x)
    except OverflowError:
        return math.inf


MAGNITUDE_LIMIT = 1e9  # every number of every file: beyond it products overflow or lose all precision


def _number(v, d: Decl, path, ctx, integer=False):
    if integer:
        if not isinstance(v, int) or isinstance(v, bool):
            return ctx.add(path, v, "must be an integer")
        if abs(v) > MAGNITUDE_LIMIT:  # before any float conversion: a huge integer has none
            return ctx.add(path, v, f"is beyond the magnitudes agv-mj computes with: |value| <= {MAGNITUDE_LIMIT:g}")
        x = v
    else:
        if not _is_number(v):
            return ctx.add(path, v, "must be a number")
        try:
            x = float(v)
        except OverflowError:
            return ctx.add(path, v, "must be a finite number (it is beyond the range of a double)")
    if not math.isfinite(x):
        return ctx.add(path, v, "must be a finite number")
    if abs(x) > MAGNITUDE_LIMIT:
        return ctx.add(path, v, f"is beyond the magnitudes agv-mj computes with: |value| <= {MAGNITUDE_LIMIT:g}")
    bad = (
        (d.gt is not None and not x > d.gt)
        or (d.ge is not None and not x >= d.ge)
        or (d.lt is not None and not x < d.lt)
        or (d.le is not None and not x <= d.le)
    )
    if bad:
        return ctx.add(path, v, f"must be {d.bounds_text()}")
    return x


def _string(v, d: Decl, path, ctx):
    if not isinstance(v, str) or not v.strip():
        return ctx.add(path, v, "must be a non-empty string")
    if d.max_length is not None and len(v) > d.max_length:
        return ctx.add(path, v, f"is {len(v)} characters long; at most {d.max_length} are allowed")
    if d.pattern is not None and not re.fullmatch(d.pattern, v):
        return ctx.add(path, v, f"must be {d.pattern_text or 'of the form ' + d.pattern}")
    return v


def validate(tp, value, path: tuple, ctx: Context, d: Decl | None = None):
    """Check ``value`` against the type ``tp``; return the built value, or :data:`BAD` with problems added."""
    d = d or Decl(doc="")
    kind = kind_of(tp)
    tp = inner_type(tp)
    if kind == "number":
        return _number(value, d, path, ctx)
    if kind == "integer":
        return _number(value, d, path, ctx, integer=True)
    if kind == "boolean":
        return value if isinstance(value, bool) else ctx.add(path, value, "must be true or false")
    if kind == "string":
        return _string(value, d, path, ctx)
    if kind == "choice":
        choices = get_args(tp)
        if not isinstance(value, str) or value not in choices:
            return ctx.add(
                path, value, "is not a valid choice", choices=choices, hint=did_you_mean(value, choices) if isinstance(value, str) else None
            )
        return value
    if kind == "pair":
        if not (isinstance(value, list) and len(value) == 2 and all(_is_number(x) for x in value)):
            return ctx.add(path, value, "must be a list of two numbers")
        xs = [_number(x, d, path, ctx) for x in value]
        if any(x is BAD for x in xs):
            return BAD
        if d.increasing and not xs[0] < xs[1]:
            return ctx.add(path, value, "must be [min, max] with min < max")
        return tuple(xs)
    if kind == "scalar":
        if not isinstance(value, (int, float, str, bool)) or (_is_number(value) and not math.isfinite(_float_or_inf(value))):
            return ctx.add(path, value, "must be one finite number, a string or a boolean")
        return value
    if kind == "scalars":
        if not (isinstance(value, list) and value and all(isinstance(x, (int, float, str, bool)) for x in value)):
            return ctx.add(path, value, "must be a non-empty list of numbers, strings or booleans")
        if d.max_items is not None and len(value) > d.max_items:
            return ctx.add(path, f"[{len(value)} entries]", f"has more than {d.max_items} entries")
        bad = [x for x in value if _is_number(x) and not math.isfinite(_float_or_inf(x))]
        if bad:
            return ctx.add(path, bad[0], "must be a finite number")
        return tuple(value)
    if kind in ("numbers", "strings"):
        want = "numbers" if kind == "numbers" else "strings"
        ok = isinstance(value, list) and value and all((_is_number(x) if kind == "numbers" else isinstance(x, str) and x) for x in value)
        if not ok:
            return ctx.add(path, value, f"must be a non-empty list of {want}")
        if d.max_items is not None and len(value) > d.max_items:
            return ctx.add(path, f"[{len(value)} entries]", f"has more than {d.max_items} entries")
        if kind == "numbers":
            xs = [_number(x, Decl(doc=""), path, ctx) for x in value]
            return BAD if any(x is BAD for x in xs) else tuple(xs)
        return tuple(value)
    if kind == "map":
        if not isinstance(value, dict):
            return ctx.add(path, value, "must be a table of name = value")
        if d.max_items is not None and len(value) > d.max_items:
            return ctx.add(path, None, f"has {len(value)} entries; at most {d.max_items} are allowed")
        vt = get_args(tp)[1]
        out = {k: validate(vt, v, path + (k,), ctx, d) for k, v in value.items()}
        return BAD if any(v is BAD for v in out.values()) else out
    if kind == "tables":
        item = get_args(tp)[0]
        if not isinstance(value, list) or not all(isinstance(x, dict) for x in value):
            return ctx.add(path, value, "must be an array of tables ([[...]])")
        if len(value) < d.min_items:
            ctx.add(path, None, f"needs at least {d.min_items} entries")
        if d.max_items is not None and len(value) > d.max_items:
            return ctx.add(path, None, f"has {len(value)} entries; at most {d.max_items} are allowed")
        out = [validate(item, x, path + (i,), ctx) for i, x in enumerate(value)]
        return BAD if any(v is BAD for v in out) or len(value) < d.min_items else tuple(out)
    if kind == "tagged":
        members, tag = tagged_members(tp)
        return _validate_tagged(members, tag, value, path, ctx)
    if kind == "variants":
        return _validate_variants(tp, value, path, ctx)
    return validate_table(tp, value, path, ctx)


def validate_table(cls, value, path: tuple, ctx: Context, *, skip: tuple = (), only: Mapping | None = None, extra: Mapping | None = None):
    """A declared table: unknown keys (did-you-mean), missing required fields, every field's value, then ``cls.check``."""
    if not isinstance(value, dict):
        return ctx.add(path or ("<file>",), value, "must be a table")
    specs = [(k, f, d, t) for k, f, d, t in file_fields(cls) if only is None or f.name in only]
    known = [k for k, *_ in specs] + list(skip)
    for key in value:
        if key not in known:
            ctx.add(path + (key,), None, "is not a known field here", choices=tuple(known), hint=did_you_mean(key, known))
    kw, bad = dict(extra or {}), False
    for key, f, d, tp in specs:
        required = is_required(f) if only is None else only[f.name]
        if key in value:
            v = validate(tp, value[key], path + (key,), ctx, d)
            bad |= v is BAD
            kw[f.name] = v
        elif required:
            ctx.add(path + (key,), None, "is required but missing")
            bad = True
    if bad or any(k in value for k in value if k not in known):
        return BAD
    try:
        obj = cls(**kw)
    except TypeError as e:  # a required field of another kind (Variants) left unset
        return ctx.add(path, None, f"cannot be built: {e}")  # pragma: no cover - a declaration bug
    problems = obj.check() if hasattr(obj, "check") else []
    for sub, v, msg in problems:
        ctx.add(path + tuple(sub), v, msg)
    return BAD if problems else obj


def _tag_of(value, key, choices, refused, path, ctx):
    if not isinstance(value, dict):
        return ctx.add(path or ("<file>",), value, "must be a table")
    tag = value.get(key)
    kpath = path + (key,)
    if tag is None:
        return ctx.add(kpath, None, "is required but missing", choices=choices)
    if isinstance(tag, str) and tag.lower() in refused:
        return ctx.add(kpath, tag, refused[tag.lower()], choices=choices)
    if not isinstance(tag, str) or tag not in choices:
        return ctx.add(
            kpath, tag, "is not a valid choice", choices=choices, hint=did_you_mean(tag, choices) if isinstance(tag, str) else None
        )
    return tag


def _validate_tagged(members, tag: Tagged, value, path, ctx):
    t = _tag_of(value, tag.key, tuple(members), tag.refused, path, ctx)
    if t is BAD:
        return BAD
    return validate_table(members[t], {k: v for k, v in value.items() if k != tag.key}, path, ctx, skip=(tag.key,))


def _validate_variants(cls, value, path, ctx):
    v = cls.VARIANTS
    t = _tag_of(value, v.key, tuple(v.docs), v.refused, path, ctx)
    if t is BAD:
        return BAD
    rest = {k: x for k, x in value.items() if k != v.key}
    extra = {v.key: t}
    for _, f, d, _ in file_fields(cls):
        if d.kind_defaults and t in d.kind_defaults:
            extra[f.name] = d.kind_defaults[t]
    return validate_table(cls, rest, path, ctx, skip=(v.key,), only=variant_fields(cls, t), extra=extra)


def parse(cls, doc, file: str, path: tuple = ()):
    """Validate ``doc`` as ``cls``; raises :class:`~agv_mj.errors.SpecError` with every problem."""
    ctx = Context(file)
    obj = validate(cls, doc, path, ctx)
    if ctx.problems or obj is BAD:
        raise SpecError(ctx.problems)
    return obj


def revalidate(obj, file: str = "options"):
    """Check a dataclass built in Python (not read from a file) against its declaration; raises :class:`SpecError`."""
    return parse(type(obj), to_doc(obj), file)
