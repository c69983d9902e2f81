"""JSON Schemas of the file formats (``agv-mj schema``), derived from their declarations."""

from __future__ import annotations

import dataclasses
from typing import Mapping, get_args

from agv_mj.formats.declare import MISSING, Decl, default_of, file_fields, inner_type, is_required, kind_of, tagged_members, variant_fields


def _bounds_schema(d: Decl) -> dict:
    out = {}
    for key, v in (("exclusiveMinimum", d.gt), ("minimum", d.ge), ("exclusiveMaximum", d.lt), ("maximum", d.le)):
        if v is not None:
            out[key] = v
    return out


def _jsonable(v):
    if isinstance(v, tuple):
        return [_jsonable(x) for x in v]
    if dataclasses.is_dataclass(v) or isinstance(v, Mapping):
        return None
    return v


def schema_of(tp, d: Decl | None = None) -> dict:
    d = d or Decl(doc="")
    kind = kind_of(tp)
    tp = inner_type(tp)
    s: dict = {"description": d.doc} if d.doc else {}
    if kind in ("number", "integer"):
        s.update(type=kind, **_bounds_schema(d))
    elif kind == "boolean":
        s.update(type="boolean")
    elif kind == "string":
        s.update(type="string", minLength=1)
        if d.pattern:
            s["pattern"] = f"^(?:{d.pattern})$"
        if d.max_length:
            s["maxLength"] = d.max_length
    elif kind == "choice":
        s.update(enum=list(get_args(tp)))
    elif kind == "pair":
        s.update(type="array", items={"type": "number", **_bounds_schema(d)}, minItems=2, maxItems=2)
    elif kind == "numbers":
        s.update(type="array", items={"type": "number"}, minItems=1)
    elif kind == "strings":
        s.update(type="array", items={"type": "string", "minLength": 1}, minItems=1)
    elif kind == "scalar":
        s.update(type=["number", "string", "boolean"])
    elif kind == "scalars":
        s.update(type="array", items={"type": ["number", "string", "boolean"]}, minItems=1)
    elif kind == "map":
        s.update(
            type="object",
            additionalProperties=schema_of(get_args(tp)[1], Decl(doc="", **{k: getattr(d, k) for k in ("gt", "ge", "lt", "le")})),
        )
        if d.max_items is not None:
            s["maxProperties"] = d.max_items
    elif kind == "tables":
        s.update(type="array", items=schema_of(get_args(tp)[0]), minItems=d.min_items)
    elif kind == "tagged":
        members, tag = tagged_members(tp)
        s["oneOf"] = [table_schema(m, {tag.key: {"const": t}}) for t, m in members.items()]
    elif kind == "variants":
        v = tp.VARIANTS
        s["oneOf"] = [table_schema(tp, {v.key: {"const": k}}, only=variant_fields(tp, k)) for k in v.docs]
    else:
        s.update(table_schema(tp))
    # The validator's limit on entries, for every kind that has entries (validate.py enforces the same).
    if d.max_items is not None and s.get("type") == "array" and kind != "pair":
        s["maxItems"] = d.max_items
    return s


def table_schema(cls, extra: dict | None = None, only: Mapping | None = None) -> dict:
    props, req = {}, []
    for key, f, d, tp in file_fields(cls):
        if only is not None and f.name not in only:
            continue
        if extra and key in extra:
            continue
        props[key] = schema_of(tp, d)
        dflt = _jsonable(default_of(f))
        if dflt is not MISSING and dflt is not None:
            props[key]["default"] = dflt
        if only[f.name] if only is not None else is_required(f):
            req.append(key)
    props.update(extra or {})
    doc = (cls.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ")
    return {"type": "object", "description": doc, "properties": props, "required": req + list(extra or {}), "additionalProperties": False}


def vehicle_schema() -> dict:
    """The JSON Schema (draft 2020-12) of a vehicle file."""
    from agv_mj.formats.vehicle import VehicleSpec

    s = table_schema(VehicleSpec)
    s["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    s["title"] = "agv-mj vehicle file"
    return s
