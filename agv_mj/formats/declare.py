"""One typed declaration per file field and option, and the one validation layer.

A format is a frozen, keyword-only dataclass whose fields carry their
documentation and bounds (:func:`decl`)::

    @dataclass(frozen=True, kw_only=True)
    class Motor:
        gear_ratio: float = decl(doc="N: motor-shaft to wheel-axle gear ratio.", gt=0)

From that single declaration come the validation of files and flags
(:mod:`agv_mj.formats.validate`), the JSON Schema
(:mod:`agv_mj.formats.schema`), the reference tables in ``docs/``
(:mod:`agv_mj.formats.docs`) and the command-line flags
(``agv_mj.cli.options``). This module holds the declaration itself: the
field metadata, the shapes a type can have, and the way back from a value to
a plain document (:func:`to_doc`).

Types understood in annotations: ``float``, ``int``, ``bool``, ``str``,
``Literal[...]`` (a choice), ``tuple[float, float]`` (two numbers),
``tuple[float, ...]`` / ``tuple[str, ...]`` (non-empty lists), a nested
declared dataclass (a table), ``tuple[<dataclass>, ...]`` (an array of
tables), ``Mapping[str, X]`` (a table of free names), ``X | None`` (optional),
``Annotated[A | B, Tagged(key)]`` (a table whose ``key`` picks the layout,
each member with a ``TAG`` class variable) and :class:`Variants` (one class
whose fields depend on a kind, e.g. wheel units). Values are SI, angles radians;
field names carry their unit as a suffix.
"""

from __future__ import annotations

import collections.abc
import dataclasses
import types
import typing
import weakref
from dataclasses import MISSING, dataclass, field
from typing import Annotated, Any, Literal, Mapping, get_args, get_origin


@dataclass(frozen=True)
class Decl:
    """What a field declares besides its type and default (see :func:`decl`)."""

    doc: str
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    key: str | None = None  # the file key, where it is not the attribute name
    cli: str | None = None  # the command-line flag of an option
    kinds: Mapping[str, bool] | None = None  # Variants: kind -> required
    kind_docs: Mapping[str, str] | None = None
    kind_defaults: Mapping[str, Any] | None = None  # Variants: kind -> default where absent
    increasing: bool = False  # two numbers [min, max]
    min_items: int = 0
    max_items: int | None = None
    pattern: str | None = None  # strings: a regular expression they must match ...
    pattern_text: str = ""  # ... and what it means, for the message
    max_length: int | None = None
    internal: bool = False  # set by the loader, not a file field

    def bounds_text(self) -> str:
        parts = [f"{op} {v:g}" for op, v in ((">", self.gt), (">=", self.ge), ("<", self.lt), ("<=", self.le)) if v is not None]
        return " and ".join(parts)


def decl(default: Any = MISSING, *, doc: str, **kw) -> Any:
    """A declared dataclass field: ``default`` (none: required) and :class:`Decl` ``kw``."""
    meta = {"decl": Decl(doc=doc, **kw)}
    if isinstance(default, (dict, list)):
        return field(default_factory=lambda d=default: type(d)(d), metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True, eq=False)
class Tagged:
    """Marks ``Annotated[A | B, Tagged("model")]``: the key ``model`` selects the member whose ``TAG`` it names."""

    key: str
    doc: str = ""
    refused: Mapping[str, str] = field(default_factory=dict)  # tag -> why it is refused


@dataclass(frozen=True, eq=False)
class Variants:
    """Class variable ``VARIANTS`` of one dataclass whose fields depend on the value of ``key``.

    A field with ``decl(kinds={kind: required})`` exists for those kinds only;
    a field without ``kinds`` exists for every kind.
    """

    key: str
    docs: Mapping[str, str]
    refused: Mapping[str, str] = field(default_factory=dict)


class Scalars(tuple):
    """Annotation for a non-empty list of numbers, strings or booleans (e.g. the values of a sweep parameter)."""


class Scalar:
    """Annotation for one number, string or boolean (e.g. a value that overrides a file field)."""


def is_declared(tp) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


_FIELDS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def file_fields(cls) -> tuple[tuple[str, dataclasses.Field, Decl, Any], ...]:
    """``(file key, field, Decl, resolved type)`` of the declared fields of ``cls`` (internal ones left out).

    Resolved once per class: a frozen declaration does not change, and resolving its string annotations
    (``typing.get_type_hints``) is most of what validating a small table costs."""
    out = _FIELDS.get(cls)
    if out is None:
        hints = typing.get_type_hints(cls, include_extras=True)
        out = tuple(
            (d.key or f.name, f, d, hints[f.name])
            for f in dataclasses.fields(cls)
            if (d := f.metadata.get("decl")) is not None and not d.internal
        )
        _FIELDS[cls] = out
    return out


def is_required(f: dataclasses.Field) -> bool:
    return f.default is MISSING and f.default_factory is MISSING


def default_of(f: dataclasses.Field) -> Any:
    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:
        return f.default_factory()
    return MISSING


# --------------------------------------------------------------- type analysis


def optional_of(tp):
    """``(inner, True)`` for ``X | None``, else ``(tp, False)``."""
    args = get_args(tp)
    if (get_origin(tp) in (typing.Union, types.UnionType)) and type(None) in args:
        rest = [a for a in args if a is not type(None)]
        return (rest[0] if len(rest) == 1 else typing.Union[tuple(rest)]), True
    return tp, False


def tagged_members(tp):
    """``(members by tag, Tagged)`` for an ``Annotated[..., Tagged]``, else None."""
    if get_origin(tp) is Annotated:
        base, *extra = get_args(tp)
        for e in extra:
            if isinstance(e, Tagged):
                return {m.TAG: m for m in get_args(base)}, e
    return None


def kind_of(tp) -> str:
    """The shape of a type: number, integer, boolean, string, choice, pair, numbers, strings, table, tables, map, tagged, variants."""
    tp, _ = optional_of(tp)
    if tagged_members(tp):
        return "tagged"
    if get_origin(tp) is Annotated:
        tp = get_args(tp)[0]
    if tp is Scalars:
        return "scalars"
    if tp is Scalar:
        return "scalar"
    if tp is float:
        return "number"
    if tp is bool:
        return "boolean"
    if tp is int:
        return "integer"
    if tp is str:
        return "string"
    if get_origin(tp) is Literal:
        return "choice"
    if is_declared(tp):
        return "variants" if isinstance(getattr(tp, "VARIANTS", None), Variants) else "table"
    origin, args = get_origin(tp), get_args(tp)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            if args[0] is float:
                return "numbers"
            if args[0] is str:
                return "strings"
            return "tables"
        return "pair"
    if origin in (collections.abc.Mapping, dict):
        return "map"
    raise TypeError(f"undeclarable type {tp!r}")  # pragma: no cover - a declaration bug


def inner_type(tp):
    tp, _ = optional_of(tp)
    if get_origin(tp) is Annotated and not tagged_members(tp):
        tp = get_args(tp)[0]
    return tp


# ------------------------------------------------------------- back to a document


def variant_fields(cls, kind: str) -> dict[str, bool]:
    """Attribute name -> required, of the fields that a ``kind`` of a :class:`Variants` class has."""
    out = {}
    for _, f, d, _ in file_fields(cls):
        if f.name == cls.VARIANTS.key:
            continue
        if d.kinds is None:
            out[f.name] = is_required(f)
        elif kind in d.kinds:
            out[f.name] = d.kinds[kind]
    return out


def to_doc(obj, *, skip_defaults: bool = False) -> Any:
    """A declared value back as a plain document (file keys, lists, tags), ready for TOML or :func:`validate`.

    ``skip_defaults`` leaves out the fields that equal their default (a shorter file).
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        cls = type(obj)
        out = {}
        variants = getattr(cls, "VARIANTS", None)
        if variants is not None:
            out[variants.key] = getattr(obj, variants.key)
        elif getattr(cls, "TAG", None) is not None and cls in _TAG_KEYS:
            out[_TAG_KEYS[cls]] = cls.TAG
        for key, f, _, _ in file_fields(cls):
            v = getattr(obj, f.name)
            if v is None or key in out:
                continue
            if skip_defaults and default_of(f) is not MISSING and v == default_of(f):
                continue
            out[key] = to_doc(v, skip_defaults=skip_defaults)
        return out
    if isinstance(obj, tuple):
        return [to_doc(x, skip_defaults=skip_defaults) for x in obj]
    if isinstance(obj, Mapping):
        return {k: to_doc(v, skip_defaults=skip_defaults) for k, v in obj.items()}
    return obj


_TAG_KEYS: dict[type, str] = {}


def register_tagged(tp) -> Any:
    """Record the selecting key of each member of ``Annotated[A | B, Tagged(key)]`` (for :func:`to_doc`); returns ``tp``."""
    members, tag = tagged_members(tp)
    for m in members.values():
        _TAG_KEYS[m] = tag.key
    return tp


def partial_of(cls):
    """A declared dataclass with the fields of ``cls``, every one optional (``None``): an override of some of them."""
    specs = [
        (f.name, tp if optional_of(tp)[1] else tp | None, field(default=None, metadata={"decl": d})) for _, f, d, tp in file_fields(cls)
    ]
    doc = f"Any of the fields of {cls.__name__}, each overriding the value it replaces."
    return dataclasses.make_dataclass(
        f"Partial{cls.__name__}", specs, frozen=True, kw_only=True, namespace={"__doc__": doc, "__module__": cls.__module__}
    )


def overridden(base: dict, partial) -> dict:
    """``base`` (a document) with the fields that a :func:`partial_of` instance sets."""
    return {**base, **to_doc(partial)}
